//! Assembly: Newton's equations of a validated model, as exact symbolic M, C, K and state-space matrices
//! (and readable equations), and the dense numeric M, C, K at one parameter set.

pub mod dense;
pub mod equations;
mod nodes;
mod symbolic;

pub use symbolic::*;
