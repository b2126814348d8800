//! Parameter studies: the run list of a sweep (a grid, or seeded random samples, over parameter ranges),
//! its shards, a parallel driver that keeps the run order, the metrics of a run reduced on the fly, and
//! the study's CSV (one row per run) with the merge of shard files.
//!
//! # Run list
//!
//! A [`Range`] is `NAME=START:STOP:COUNT` (grid) or `NAME=START:STOP` (random sampling).
//!
//! - Grid: COUNT points from START to STOP inclusive, evenly spaced (point i is
//!   `START + (STOP - START) i / (COUNT - 1)`, the last exactly STOP; COUNT = 1 is START alone). The
//!   runs are the cartesian product of the ranges in the order given, the first range varying slowest
//!   (nested loops): run r has the mixed-radix digits of r. A COUNT above [`runs::MATLAB_COUNT`] that
//!   MATLAB would read as START:STEP:STOP (STOP > 0 and COUNT >= START + STOP, e.g. `0:500:5000`) is
//!   refused with both unmistakable spellings: `START:LAST:n=POINTS` for MATLAB's meaning, or
//!   `START:STOP:n=COUNT` for COUNT points (`n=COUNT` is always read as a count).
//! - Random: each varied parameter uniform in [START, STOP], independently. Run r's value of the j-th
//!   of d ranges is `START + u (STOP - START)` with u the (r d + j)-th number (0-based) of the
//!   [`SplitMix64`] stream from the seed, mapped to [0, 1) as [`SplitMix64::next_f64`] does. So a run's
//!   values depend only on the seed and its index, never on the shard or the thread that runs it.
//!
//! # Shards
//!
//! [`Shard`] K/N is the K-th of N contiguous blocks of run indices: runs `floor((K-1) T / N)` up to
//! `floor(K T / N)` (exclusive) of T runs. Contiguous blocks keep each shard's rows in run order, so
//! the merge of shard files is their concatenation (the runs of a study all take the same number of
//! steps, so blocks are as balanced as a round-robin split would be).
//!
//! # Metrics, reduced on the fly
//!
//! [`Reducer`] is an [`Observer`] that keeps only running sums, extremes and, for a few metrics, a small
//! bounded state; no trajectory is stored. Its numbers are the same as [`crate::time::metrics::compute`]
//! computes from a recorded [`crate::time::simulate::Trajectory`] of the same run: the same samples (every
//! step, the initial and the final state) through the same reduction, so they agree to the last bit.
//! [`MetricsReducer`] is the same reduction giving every metric of a single run. Metric names:
//!
//! - `OUTPUT.STAT` for every output of the model (the DOF displacements, named by the DOF, then the
//!   declared outputs), STAT one of `peak`, `max`, `min`, `peak_to_peak`, `rms`, `overshoot` and
//!   `settling_time` (bump or step roads; overshoot for displacements and deflections only),
//!   `peak_acceleration` and `rms_acceleration` (displacements and deflections of bodies).
//!   `settling_time` is tracked as the last sample outside the band. For displacements and
//!   deflections the band (2 % of the bump or step height) is known before the run, so one index is
//!   kept. For other outputs the band is 2 % of the output's own largest deviation, known only at the
//!   end; the reducer keeps the samples whose deviation exceeds every later one and 2 % of the largest
//!   so far (a decreasing stack, usually a few entries per oscillation peak; a response creeping
//!   monotonically towards its final value keeps one entry per sample of the creep).
//! - `suspension.min`, `.max`, `.peak`, `.range` (max - min): the suspension deflection of
//!   [`crate::time::metrics::DeflectionMetrics`], over every deflection declared `role travel` (an
//!   actuator's upper end minus its lower end, or a deflection output).
//! - `iso2631.a_w`, `.crest_factor`, `.mtvv`, `.vdv`: ISO 2631-1 with the Wk filter run online on the
//!   acceleration of the comfort DOF (the first `role comfort`, see [`crate::time::metrics::comfort_dof`]); the
//!   MTVV keeps the last second of weighted samples.
//! - `max_force`: the largest absolute actuator force.
//! - `tyre_load.TYRE.STAT` for every `role tyre` spring: `static_load`, `max_dynamic_load`,
//!   `rms_dynamic_load` (N; not in [`crate::time::metrics::TyreLoad`], it is `rms_load_ratio` times the static
//!   load), `max_load_ratio`, `rms_load_ratio`, `min_total_load`, `lift_off_time`.
//!
//! A metric that is undefined for a run (a settling time when the output has not settled by the end,
//! a lift-off time when the tyre stays on the road) is `None`, an empty CSV field.
//!
//! # CSV
//!
//! `# qov sweep`, `# runs: T` and the caller's comment lines (the study's definition), then the column
//! header `run,<varied names>,<metric names>`, then one row per run in run order. A shard's file has
//! the same header and its own rows, so [`merge_csv`] can check that the shards belong to one study,
//! that together they hold every run exactly once, and join them into the file of the whole study, byte
//! for byte.

pub mod batch;
pub mod compare;
mod csv;
mod driver;
mod merge;
mod metrics;
mod reducer;
pub mod report;
mod runs;
mod setup_cache;
mod shard;
pub mod sweep;
mod terms;

pub use csv::{CSV_MAGIC, csv_header, csv_row, format_number};
pub use driver::run_ordered;
pub use merge::merge_csv;
pub use metrics::{
    ComfortStatistic, Quantity, Selection, Statistic, SuspensionStatistic, TyreStatistic, suggest,
};
pub(crate) use reducer::Reduction;
pub use reducer::{MetricsReducer, Reducer, simulate};
pub use runs::{Design, MAX_RUNS, Range, RunList};
pub use shard::Shard;

/// Why a study could not be set up, or shard files not merged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// A `--vary` range is malformed or unusable.
    #[error("`{text}`: {reason}")]
    BadRange {
        /// The range as given.
        text: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The run list as a whole is unusable (no range, a name twice, too many runs).
    #[error("{0}")]
    BadDesign(String),
    /// A shard is not `K/N` with 1 <= K <= N.
    #[error("shard `{text}`: {reason}")]
    BadShard {
        /// The shard as given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// A metric name the model does not have.
    #[error("unknown metric `{name}` for model `{model}`: {reason}")]
    UnknownMetric {
        /// The name given.
        name: String,
        /// The model's name.
        model: String,
        /// Why, with a suggestion.
        reason: String,
    },
    /// A metric that exists but cannot be computed in this study.
    #[error("metric `{name}`: {reason}")]
    UnusableMetric {
        /// The name given.
        name: String,
        /// Why.
        reason: String,
    },
    /// Shard files that cannot be merged.
    #[error("{0}")]
    Merge(String),
}
