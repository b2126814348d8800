//! A batched kernel for sweeps: `L` runs of one study advanced together, lanes innermost, every lane
//! with its own parameters, and their metrics reduced on the fly.
//!
//! # Why one kernel serves both integrators
//!
//! The models are linear and the control force is held over each step, so one step of either integrator
//! is an affine map of the state and of the step's inputs:
//!
//! - the exact hold ([`Integrator::Zoh`]): x1 = phi x0 + Gu u + G0 w0 + G1 w1 ([`HoldStep`]);
//! - RK4 as [`crate::time::integrate::Rk4::step`] takes it: x1 = P x0 + Gu u + the road heights and velocities
//!   at the step's start, middle and end, each times its matrix ([`Rk4Step`]).
//!
//! So a step is z -> S z with z = [x, u, w, w', the step's later road samples] and S one `n x width`
//! matrix per lane. The batch keeps z structure-of-arrays, `[f64; L]` per entry with the lanes
//! innermost (aligned to a cache line), and S as `[f64; L]` per entry, in blocks of rows over runs of
//! consecutive columns that cover the entries nonzero in some lane (the union of the lanes' patterns; a
//! short gap of zeros inside a run is multiplied, not indexed around; a row that copies one entry of z
//! is a copy); when every lane has the same S (one [`Setup`] shared by runs that differ only in their
//! controllers), one `f64` per entry, broadcast. Every inner loop is `for l in 0..L` over such arrays,
//! which the compiler turns into vector (fused) multiply-adds.
//!
//! # A step of the batch
//!
//! 1. Control forces per lane from the state: every law of [`crate::time::control`] (passive, skyhook of
//!    either variant, groundhook, hybrid) is alpha_sky * skyhook + alpha_ground * groundhook with
//!    per-lane weights, the switching and the [`crate::time::control::Limits`] done as selects, branch-free.
//! 2. The metrics' probes: every metric the batch supports is a statistic of a "probe", a linear
//!    combination of (x, u, w, w') (an output row of C/D, a DOF acceleration row of A/B, an actuator's
//!    deflection, a tyre's dynamic load), so only the probes the selection needs are evaluated; and the
//!    ISO 2631 Wk filter's step, lane-wise.
//! 3. Road samples: when every lane's [`RoadInput`] is equal, the road is sampled once per study (a
//!    table of every start and mid-step sample, cached in the [`Plan`], in f32 too when an f32 batch
//!    wants it) and broadcast; else each lane
//!    samples its own. The sample times are the scalar path's expressions (`i dt + dt`, `i dt + dt/2`),
//!    so the road values are the same to the bit. Then the affine step.
//! 4. The statistics: running max/min/sums per lane of the probes, the filtered acceleration and
//!    `max_force` from u (after the step, whose multiply-adds do not wait for the probes). The samples
//!    are those of [`crate::study::Reducer`]: the initial state, every step and the final state, the
//!    controls computed at each.
//!
//! # What the batch does not do
//!
//! Overshoot and settling time (`OUTPUT.overshoot`, `OUTPUT.settling_time`: a static solve per run and,
//! for outputs other than lengths, a data-dependent stack of peaks) and `iso2631.mtvv` (a one-second
//! window per lane) have no batched form: [`Plan::new`] refuses a selection with them and the study runs
//! through the scalar path. Everything else of [`Selection`] is supported.
//!
//! # In f32
//!
//! The kernel is generic over [`Real`]: in f32 ([`Plan::run_lanes_in`], [`LANES_F32`] lanes) a vector
//! instruction advances twice the runs, the set-up and the metrics' finish staying in f64; see
//! [`Plan::run_lanes_in`] for what keeps its rounding small and how it is tested.
//!
//! # Agreement with the scalar path (f64)
//!
//! The same samples and definitions, but the operations are ordered differently (the step is one matrix
//! product instead of four derivative evaluations, fused multiply-adds where the machine has them), so the
//! metrics agree with [`crate::study::simulate`]'s to rounding, not to the bit (the tests hold them to
//! 1e-9 relative). A lane whose state stops being finite is reported as [`Outcome::NonFinite`], for the
//! caller to run again on the scalar path, which stops at the first non-finite state with its
//! [`SimulateError`]. Setup errors (times, road channels, RK4's step limit) are the scalar path's, by the
//! same functions.

// The lane loops index several arrays by the lane on purpose: that is the form the compiler turns
// into one vector operation per statement.
#![allow(clippy::needless_range_loop)]

mod block;
mod cache;
mod control;
mod cost;
mod filter;
mod float;
mod kernel;
mod pack;
mod pairs;
mod plan;
mod road;
mod setup;
mod stats;
#[cfg(test)]
mod tests;

pub use float::Real;
pub use plan::{Plan, StepWork};
pub use setup::Setup;

use crate::system::NumericSystem;
use crate::time::control::Suspension;
use crate::time::road::RoadInput;
use crate::time::simulate::SimulateError;

/// The lane count the sweep uses (eight f64 lanes: one AVX-512 register, two AVX2 registers).
pub const LANES: usize = 8;

/// The lane count the sweep uses in f32 ([`Plan::run_lanes_in`]): the same two AVX2 registers per
/// entry as [`LANES`] of f64, so the same blocks fit the registers.
pub const LANES_F32: usize = 16;

/// Why a study cannot run on the batched kernel.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("metric `{metric}` has no batched form ({reason}); use the scalar kernel")]
pub struct Unsupported {
    /// The metric's name.
    pub metric: String,
    /// Why.
    pub reason: &'static str,
}

/// One run of a batch: what the sweep builds for it.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// The run's numeric matrices.
    pub numeric: &'a NumericSystem,
    /// The run's parameter values (declaration order).
    pub values: &'a [f64],
    /// The run's controller.
    pub controller: &'a Suspension,
    /// The run's road.
    pub road: &'a RoadInput,
}

/// One lane of a batch: a run whose parameter setup is done.
#[derive(Debug, Clone, Copy)]
pub struct Lane<'a> {
    /// The run's parameter setup ([`Plan::setup`]).
    pub setup: &'a Setup,
    /// The run's controller.
    pub controller: &'a Suspension,
    /// The run's road.
    pub road: &'a RoadInput,
}

/// What one run of a batch gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The metrics, in the selection's order (`None` where undefined, as [`crate::study::Reducer`]).
    Metrics(Vec<Option<f64>>),
    /// The run could not start (the scalar path's error for it).
    Failed(SimulateError),
    /// The state stopped being finite; run it on the scalar path for its error.
    NonFinite,
}
