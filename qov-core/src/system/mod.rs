//! State spaces to compute with: the trait simulation and analysis are generic over, the run-time model
//! that evaluates the symbolic system, numeric matrices, and the fixed-size steps generated models use.

pub mod engine;
pub mod fixed_step;
pub mod numeric;
pub mod runtime;
pub mod state_space;

pub use numeric::NumericSystem;
