//! The paper's whole study of a plant as one call.

use super::Plant;
use super::error::Result;
use crate::study::report::{ModelStudyOptions, Study, StudyOptions, model_study, paper_study};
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

    /// The study of this plant's own model as data (see [`crate::study::report::model_study`]): its
    /// time response, criteria of its declared roles, transmissibility, modes, ISO 2631 at its comfort
    /// points and, with a controller, a gain study; `progress` is called with each section's name.
    pub fn model_study(
        &self,
        options: &ModelStudyOptions,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Study> {
        model_study(self, options, progress)
    }
}
