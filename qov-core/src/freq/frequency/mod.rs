//! Linear frequency response of any input-output pair: transmissibility, magnitude and phase.
//!
//! For x' = A x + B u + B_rate u', y = C x + D u + D_rate u' (the rate terms are the road-velocity matrices
//! `Bw_rate`, `Dw_rate`, present when a damper ends on a road), the response of the outputs to a unit
//! harmonic input `u = e^{j w t}` is
//!
//! ```text
//! H(jw) = C (jw I - A)^-1 (B + jw B_rate) + D + jw D_rate
//! ```
//!
//! A is reduced once ([`LinearResponse::new`]): balanced by powers of two (`A_b = T^-1 A T`, `T` diagonal)
//! and brought to upper Hessenberg form by an orthogonal similarity (`A_b = Q H Q^T`). Then
//! `(jw I - A)^-1 = T Q (jw I - H)^-1 Q^T T^-1`, so `B~ = Q^T T^-1 B` and `C~ = C T Q` are formed once and each
//! frequency costs one Hessenberg solve, Gaussian elimination with partial pivoting that only ever compares
//! two rows: O(n^2) instead of the O(n^3) of a dense complex LU. [`LinearResponse::sweep`] solves
//! [`LANES`] frequencies at once, lane by lane the same operations, so their dependency chains overlap.
//! The Hessenberg form is used rather than the eigen decomposition because it needs no assumption on A: it
//! is backward stable for defective or nearly defective A, where an eigenvector basis is ill-conditioned.
//!
//! [`LinearResponse::road_profile_sweep`] gives the response to the road *profile*: every road channel
//! driven at once, each delayed by its own delay, `sum_c H_c(jw) e^(-jw tau_c)` (what the controller-in-the-
//! loop sine sweep of [`crate::freq::sine_sweep`] drives, and what [`crate::freq::spectral`] integrates).
//!
//! A [`FrequencyResponse`] holds the complex responses of every output; [`Transmissibility`] is its
//! magnitude (and phase) view, which is also what a simulated sine sweep produces, so the criteria of
//! [`crate::freq::criteria`] work on either.

mod batch;
mod grid;
mod linear;
mod result;
mod rows;
mod solve;

pub use batch::{BatchWorkspace, LANES};
pub use grid::{MAX_FREQUENCY_HZ, Spacing, check_frequencies, grid};
pub use linear::{InputChannel, LinearResponse, Workspace};
pub use result::{FrequencyResponse, Transmissibility, phase_deg};
pub use rows::OutputRow;

/// Why a frequency response could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrequencyError {
    /// No input of this name.
    #[error("unknown input `{name}`; the model's inputs are: {available}")]
    UnknownInput {
        /// The name given.
        name: String,
        /// The inputs, comma-separated.
        available: String,
    },
    /// A control and a road share the name.
    #[error("input name `{name}` is both a control and a road input")]
    AmbiguousInput {
        /// The name.
        name: String,
    },
    /// No output of this name.
    #[error("unknown output `{name}`; the outputs are: {available}")]
    UnknownOutput {
        /// The name given.
        name: String,
        /// The outputs, comma-separated.
        available: String,
    },
    /// A frequency is negative, NaN or infinite.
    #[error("frequency {value} Hz is not a finite, non-negative number")]
    BadFrequency {
        /// The value.
        value: f64,
    },
    /// A frequency above the highest one the response is computed at.
    #[error(
        "frequency {value:e} Hz is above {max:e} Hz, the highest at which the response is computed (beyond it 2*pi*f squared overflows f64); use a lower frequency"
    )]
    AboveLimit {
        /// The value.
        value: f64,
        /// The limit, [`MAX_FREQUENCY_HZ`].
        max: f64,
    },
    /// jw is an eigenvalue of A (an undamped model exactly at resonance): the response is infinite.
    #[error(
        "the response is infinite at {frequency_hz} Hz: j*2*pi*f is an eigenvalue of A (an undamped resonance)"
    )]
    Singular {
        /// The frequency.
        frequency_hz: f64,
    },
    /// The numbers of the state space cannot be computed with, or its passive plant is not stable.
    #[error(transparent)]
    Numbers(Box<crate::system::numeric::NumericError>),
    /// A grid cannot be built from these settings.
    #[error("{0}")]
    Grid(String),
    /// The road delays do not match the road channels.
    #[error("{found} road delays given for {expected} road channels")]
    DelayCount {
        /// The model's road channels.
        expected: usize,
        /// Delays given.
        found: usize,
    },
}

impl From<crate::system::numeric::NumericError> for FrequencyError {
    fn from(e: crate::system::numeric::NumericError) -> Self {
        FrequencyError::Numbers(Box::new(e))
    }
}
