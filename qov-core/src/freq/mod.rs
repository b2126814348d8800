//! The frequency domain: linear response, modal analysis, the controller-in-the-loop sine sweep,
//! random-road RMS from spectral densities, and the paper's criteria.

pub mod criteria;
pub mod frequency;
pub mod modal;
pub mod sine_sweep;
pub mod spectral;
pub mod study;
