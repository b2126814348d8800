//! Models: the IR a `.qov` file or a derive declares, units, validation into a [`Model`], and parameter sets.

mod coefficient;
pub mod ir;
pub mod parameter_file;
pub mod parameters;
pub mod units;
pub mod validate;
mod validated;

pub use coefficient::{Coefficient, DerivedInfo};
pub use parameters::{ParameterError, ParameterSet};
pub use validated::*;
