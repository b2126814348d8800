//! The paper's whole study of a plant as one call.

use super::Plant;
use super::error::Result;
use crate::study::report::{Study, StudyOptions, paper_study};
use crate::system::engine::Registry;

impl<R: Registry> Plant<R> {
    /// The paper's study of this plant as data (see [`crate::study::report`]); `progress` is called with
    /// each section's name as it starts.
    pub fn report_study(
        &self,
        options: &StudyOptions<'_>,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Study> {
        paper_study(self, options, progress)
    }
}
