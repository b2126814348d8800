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
//!   (nested loops): run r has the mixed-radix digits of r.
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
//! step, the initial and the final state), the same operations in the same order (so peak, max, min
//! and RMS agree to the last bit, and the others to rounding). Metric names:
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
//!   [`crate::time::metrics::DeflectionMetrics`], over every actuator (upper end minus lower end), or the
//!   model's `suspension_deflection` output when it has no actuator.
//! - `iso2631.a_w`, `.crest_factor`, `.mtvv`, `.vdv`: ISO 2631-1 with the Wk filter run online on the
//!   acceleration of the comfort DOF (the seat by default, see [`crate::time::metrics::comfort_dof`]); the
//!   MTVV keeps the last second of weighted samples.
//! - `max_force`: the largest absolute actuator force.
//! - `tyre_load.TYRE.STAT` for every spring to a road: `static_load`, `max_dynamic_load`,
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
mod setup_cache;
pub mod sweep;

use crate::assembly::dense;
use crate::lang::diagnostic::did_you_mean;
use crate::model::ir::ElementKind;
use crate::model::{DofKind, Kinematics, Measure, Model};
use crate::system::NumericSystem;
use crate::system::state_space::{Input, StateSpace};
use crate::time::control::Controller;
use crate::time::iso2631::{WK, WeightingFilter};
use crate::time::metrics::{GRAVITY, SETTLING_BAND, comfort_dof, static_gains};
use crate::time::road::{RoadInput, SplitMix64, Transient};
use crate::time::simulate::{Observer, Options, Sample, SimulateError, Simulation};
use std::collections::VecDeque;
use std::fmt::Write as _;

/// The most runs a study may have.
pub const MAX_RUNS: usize = 1_000_000_000;

/// SplitMix64's increment: one draw advances the state by this.
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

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

// ---------------------------------------------------------------------------------------------------
// Ranges and the run list
// ---------------------------------------------------------------------------------------------------

/// One varied parameter: `NAME=START:STOP:COUNT` (grid) or `NAME=START:STOP` (random sampling).
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    /// The parameter (or controller setting) varied.
    pub name: String,
    /// First value.
    pub start: f64,
    /// Last value (inclusive).
    pub stop: f64,
    /// Grid points (`None` for random sampling).
    pub count: Option<usize>,
}

impl Range {
    /// Parses `NAME=START:STOP:COUNT` or `NAME=START:STOP`; checks the numbers are finite, not the range
    /// (see [`Range::check`]).
    pub fn parse(text: &str) -> Result<Range, StudyError> {
        let bad = |reason: String| StudyError::BadRange {
            text: text.to_string(),
            reason,
        };
        let form = "expected NAME=START:STOP:COUNT (e.g. `csky=1000:8000:8`), or NAME=START:STOP with --samples";
        let (name, rest) = text
            .split_once('=')
            .ok_or_else(|| bad(format!("no `=`; {form}")))?;
        let name = name.trim();
        if name.is_empty() {
            return Err(bad(format!("no parameter name before `=`; {form}")));
        }
        let parts: Vec<&str> = rest.split(':').map(str::trim).collect();
        if !(2..=3).contains(&parts.len()) {
            return Err(bad(format!(
                "{} `:`-separated fields after `=`; {form}",
                parts.len()
            )));
        }
        let number = |what: &str, s: &str| -> Result<f64, StudyError> {
            let v: f64 = s
                .parse()
                .map_err(|_| bad(format!("{what} `{s}` is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(format!("{what} must be a finite number, found {s}")))
            }
        };
        let start = number("START", parts[0])?;
        let stop = number("STOP", parts[1])?;
        let count = match parts.get(2) {
            None => None,
            Some(s) => Some(s.parse::<usize>().map_err(|_| {
                bad(format!(
                    "COUNT `{s}` is not a whole number of points (e.g. `:10`)"
                ))
            })?),
        };
        Ok(Range {
            name: name.to_string(),
            start,
            stop,
            count,
        })
    }

    /// The range as written.
    pub fn text(&self) -> String {
        match self.count {
            Some(n) => format!("{}={}:{}:{n}", self.name, self.start, self.stop),
            None => format!("{}={}:{}", self.name, self.start, self.stop),
        }
    }

    /// Checks the range for a grid (`random == false`) or for random sampling.
    pub fn check(&self, random: bool) -> Result<(), StudyError> {
        let bad = |reason: String| StudyError::BadRange {
            text: self.text(),
            reason,
        };
        for (what, v) in [("START", self.start), ("STOP", self.stop)] {
            if !v.is_finite() {
                return Err(bad(format!("{what} must be a finite number, found {v}")));
            }
        }
        if self.stop < self.start {
            return Err(bad(format!(
                "the range is reversed (STOP {} < START {}); give the smaller value first",
                self.stop, self.start
            )));
        }
        if random {
            if self.count.is_some() {
                return Err(bad(
                    "--samples draws the points at random: give NAME=START:STOP, without COUNT"
                        .into(),
                ));
            }
            if self.start == self.stop {
                return Err(bad(format!(
                    "the range is empty (START = STOP = {}); widen it, or fix the value with --set",
                    self.start
                )));
            }
        } else {
            match self.count {
                None => {
                    return Err(bad(
                        "a grid needs the number of points: NAME=START:STOP:COUNT (or use --samples N)"
                            .into(),
                    ));
                }
                Some(0) => {
                    return Err(bad(
                        "COUNT is 0, so the range has no points; give COUNT >= 1".into(),
                    ));
                }
                Some(n) if n > 1 && self.start == self.stop => {
                    return Err(bad(format!(
                        "the range is empty (START = STOP = {}) but COUNT = {n} asks for {n} distinct points; \
                         widen it or use COUNT=1",
                        self.start
                    )));
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// The i-th of the grid's points (COUNT = 1: START).
    pub fn point(&self, i: usize) -> f64 {
        let n = self.count.unwrap_or(1);
        if n <= 1 {
            self.start
        } else if i + 1 >= n {
            self.stop
        } else {
            self.start + (self.stop - self.start) * i as f64 / (n - 1) as f64
        }
    }
}

/// How the runs' values are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Design {
    /// The cartesian product of the grid ranges.
    Grid,
    /// `samples` runs, each parameter uniform in its range, reproducible from `seed`.
    Random {
        /// Number of runs.
        samples: usize,
        /// The seed of the SplitMix64 stream.
        seed: u64,
    },
}

/// The runs of a study: which parameters vary, and each run's values.
#[derive(Debug, Clone, PartialEq)]
pub struct RunList {
    ranges: Vec<Range>,
    design: Design,
    total: usize,
}

impl RunList {
    /// Checks the ranges for the design and counts the runs.
    pub fn new(ranges: Vec<Range>, design: Design) -> Result<Self, StudyError> {
        if ranges.is_empty() {
            return Err(StudyError::BadDesign(
                "nothing is varied: give at least one --vary NAME=START:STOP:COUNT".into(),
            ));
        }
        let random = matches!(design, Design::Random { .. });
        for (i, r) in ranges.iter().enumerate() {
            r.check(random)?;
            if ranges[..i].iter().any(|q| q.name == r.name) {
                return Err(StudyError::BadDesign(format!(
                    "`{}` is varied twice; give one --vary per parameter",
                    r.name
                )));
            }
        }
        let total = match design {
            Design::Grid => ranges
                .iter()
                .try_fold(1usize, |n, r| n.checked_mul(r.count.unwrap_or(1)))
                .filter(|&n| n <= MAX_RUNS),
            Design::Random { samples, .. } => {
                if samples == 0 {
                    return Err(StudyError::BadDesign(
                        "--samples 0 asks for no runs; give at least 1".into(),
                    ));
                }
                Some(samples).filter(|&n| n <= MAX_RUNS)
            }
        };
        let total = total.ok_or_else(|| {
            StudyError::BadDesign(format!(
                "the study has more than {MAX_RUNS} runs; use fewer points, or split it into several studies"
            ))
        })?;
        Ok(RunList {
            ranges,
            design,
            total,
        })
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.total
    }

    /// Whether there are no runs (never: a run list has at least one).
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The ranges, in the order given.
    pub fn ranges(&self) -> &[Range] {
        &self.ranges
    }

    /// The design.
    pub fn design(&self) -> Design {
        self.design
    }

    /// The varied names, in the order given.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.ranges.iter().map(|r| r.name.as_str())
    }

    /// Writes run `run`'s value of every range into `out` (one per range).
    pub fn values(&self, run: usize, out: &mut [f64]) {
        debug_assert!(run < self.total && out.len() == self.ranges.len());
        match self.design {
            Design::Grid => {
                let mut rest = run;
                for (r, o) in self.ranges.iter().zip(out.iter_mut()).rev() {
                    let n = r.count.unwrap_or(1).max(1);
                    *o = r.point(rest % n);
                    rest /= n;
                }
            }
            Design::Random { seed, .. } => {
                let d = self.ranges.len() as u64;
                let first = (run as u64).wrapping_mul(d);
                let mut rng = SplitMix64::new(seed.wrapping_add(first.wrapping_mul(GOLDEN_GAMMA)));
                for (r, o) in self.ranges.iter().zip(out.iter_mut()) {
                    let u = rng.next_f64();
                    *o = (r.start + u * (r.stop - r.start)).min(r.stop);
                }
            }
        }
    }

    /// Run `run`'s values.
    pub fn run_values(&self, run: usize) -> Vec<f64> {
        let mut v = vec![0.0; self.ranges.len()];
        self.values(run, &mut v);
        v
    }

    /// The corners of the box the runs lie in (every START/STOP combination; for more than 10 ranges
    /// only the all-START and all-STOP corners), to check settings before the study starts.
    pub fn corners(&self) -> Vec<Vec<f64>> {
        let d = self.ranges.len();
        let ends = |r: &Range| {
            if r.count == Some(1) {
                (r.start, r.start)
            } else {
                (r.start, r.stop)
            }
        };
        if d > 10 {
            return vec![
                self.ranges.iter().map(|r| ends(r).0).collect(),
                self.ranges.iter().map(|r| ends(r).1).collect(),
            ];
        }
        let mut out: Vec<Vec<f64>> = Vec::new();
        for mask in 0..(1usize << d) {
            let c: Vec<f64> = self
                .ranges
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let (a, b) = ends(r);
                    if mask >> k & 1 == 1 { b } else { a }
                })
                .collect();
            if !out.contains(&c) {
                out.push(c);
            }
        }
        out
    }

    /// `grid 100 x 100` or `random, 1000 samples, seed 1`.
    pub fn describe(&self) -> String {
        match self.design {
            Design::Grid => format!(
                "grid {}",
                self.ranges
                    .iter()
                    .map(|r| r.count.unwrap_or(1).to_string())
                    .collect::<Vec<_>>()
                    .join(" x ")
            ),
            Design::Random { samples, seed } => {
                format!("random, {samples} samples, seed {seed} (SplitMix64)")
            }
        }
    }
}

/// The K-th of N contiguous slices of a study's runs (1 <= K <= N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N`.
    pub fn parse(text: &str) -> Result<Shard, StudyError> {
        let bad = |reason: &str| StudyError::BadShard {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. `3/8` for the third of eight slices"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number; expected K/N, e.g. `3/8`"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number; expected K/N, e.g. `3/8`"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(bad(&format!(
                "K must be between 1 and N = {n} (shards are numbered from 1)"
            )));
        }
        Ok(Shard { index: k, count: n })
    }

    /// This shard's run indices out of `total`.
    pub fn runs(&self, total: usize) -> std::ops::Range<usize> {
        let at = |k: usize| (k as u128 * total as u128 / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Runs `job` for every index of `runs` on all cores (rayon's global pool), `chunk` runs at a time,
/// and hands the results to `sink` in run order, so memory stays bounded by one chunk. Stops at the
/// first error of a job or of the sink.
pub fn run_ordered<T, E, J, S>(
    runs: std::ops::Range<usize>,
    chunk: usize,
    job: J,
    mut sink: S,
) -> Result<(), E>
where
    T: Send,
    E: Send,
    J: Fn(usize) -> Result<T, E> + Sync + Send,
    S: FnMut(usize, T) -> Result<(), E>,
{
    use rayon::prelude::*;
    let chunk = chunk.max(1);
    let mut start = runs.start;
    while start < runs.end {
        let end = start.saturating_add(chunk).min(runs.end);
        let results: Vec<T> = (start..end)
            .into_par_iter()
            .map(&job)
            .collect::<Result<_, E>>()?;
        for (k, r) in results.into_iter().enumerate() {
            sink(start + k, r)?;
        }
        start = end;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------------
// Metric selection
// ---------------------------------------------------------------------------------------------------

/// A statistic of one output over the run (see [`crate::time::metrics::OutputMetrics`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// Largest absolute value.
    Peak,
    /// Largest value.
    Max,
    /// Smallest value.
    Min,
    /// max - min.
    PeakToPeak,
    /// Root mean square.
    Rms,
    /// Overshoot as a fraction of the bump or step height.
    Overshoot,
    /// 2 % settling time from the input's start, s.
    SettlingTime,
    /// Largest absolute acceleration.
    PeakAcceleration,
    /// RMS acceleration.
    RmsAcceleration,
}

const STATISTICS: [(&str, Statistic); 9] = [
    ("peak", Statistic::Peak),
    ("max", Statistic::Max),
    ("min", Statistic::Min),
    ("peak_to_peak", Statistic::PeakToPeak),
    ("rms", Statistic::Rms),
    ("overshoot", Statistic::Overshoot),
    ("settling_time", Statistic::SettlingTime),
    ("peak_acceleration", Statistic::PeakAcceleration),
    ("rms_acceleration", Statistic::RmsAcceleration),
];

/// A statistic of the suspension deflection (see [`crate::time::metrics::DeflectionMetrics`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SuspensionStatistic {
    /// Smallest deflection, m.
    Min,
    /// Largest deflection, m.
    Max,
    /// Largest absolute deflection, m.
    Peak,
    /// max - min, m.
    Range,
}

const SUSPENSION: [(&str, SuspensionStatistic); 4] = [
    ("min", SuspensionStatistic::Min),
    ("max", SuspensionStatistic::Max),
    ("peak", SuspensionStatistic::Peak),
    ("range", SuspensionStatistic::Range),
];

/// An ISO 2631-1 value (see [`crate::time::iso2631::Evaluation`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ComfortStatistic {
    /// Overall weighted r.m.s. acceleration, m/s^2.
    AW,
    /// Peak of the weighted signal over a_w.
    CrestFactor,
    /// Maximum transient vibration value, m/s^2.
    Mtvv,
    /// Fourth-power vibration dose value, m/s^1.75.
    Vdv,
}

const COMFORT: [(&str, ComfortStatistic); 4] = [
    ("a_w", ComfortStatistic::AW),
    ("crest_factor", ComfortStatistic::CrestFactor),
    ("mtvv", ComfortStatistic::Mtvv),
    ("vdv", ComfortStatistic::Vdv),
];

/// A tyre-load value (see [`crate::time::metrics::TyreLoad`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TyreStatistic {
    /// Static load under gravity, N.
    StaticLoad,
    /// Largest absolute dynamic load, N.
    MaxDynamicLoad,
    /// RMS dynamic load, N.
    RmsDynamicLoad,
    /// Largest |dynamic| / static.
    MaxLoadRatio,
    /// RMS dynamic / static.
    RmsLoadRatio,
    /// Smallest total load, N.
    MinTotalLoad,
    /// When the total load first goes below zero, s.
    LiftOffTime,
}

const TYRE: [(&str, TyreStatistic); 7] = [
    ("static_load", TyreStatistic::StaticLoad),
    ("max_dynamic_load", TyreStatistic::MaxDynamicLoad),
    ("rms_dynamic_load", TyreStatistic::RmsDynamicLoad),
    ("max_load_ratio", TyreStatistic::MaxLoadRatio),
    ("rms_load_ratio", TyreStatistic::RmsLoadRatio),
    ("min_total_load", TyreStatistic::MinTotalLoad),
    ("lift_off_time", TyreStatistic::LiftOffTime),
];

/// What one metric measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// A statistic of an output (index into [`Model::outputs`]).
    Output {
        /// The output.
        output: usize,
        /// The statistic.
        statistic: Statistic,
    },
    /// A statistic of the suspension deflection.
    Suspension(SuspensionStatistic),
    /// An ISO 2631-1 value at the comfort DOF.
    Comfort(ComfortStatistic),
    /// The largest absolute actuator force, N.
    MaxForce,
    /// A tyre-load value of a spring to a road (index into [`Model::elements`]).
    Tyre {
        /// The spring.
        element: usize,
        /// The value.
        statistic: TyreStatistic,
    },
}

const PREFIXES: [&str; 4] = ["suspension", "iso2631", "max_force", "tyre_load"];

/// `did you mean `x`?` for a near name: within the edit distance of [`did_you_mean`], else two
/// neighbouring characters swapped (`kps` for `ksp`), else the one name the text begins
/// (`peak_acc` for `peak_acceleration`).
pub fn suggest<'a>(what: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let all: Vec<&str> = candidates.into_iter().collect();
    let swapped = |c: &str| {
        let (a, b): (Vec<char>, Vec<char>) = (what.chars().collect(), c.chars().collect());
        a.len() == b.len()
            && (0..a.len().saturating_sub(1)).any(|i| {
                a[i] != a[i + 1]
                    && a[i] == b[i + 1]
                    && a[i + 1] == b[i]
                    && a[..i] == b[..i]
                    && a[i + 2..] == b[i + 2..]
            })
    };
    did_you_mean(what, all.iter().copied())
        .or_else(|| {
            all.iter()
                .find(|c| swapped(c))
                .map(|c| format!("did you mean `{c}`?"))
        })
        .or_else(|| {
            let mut starts = all
                .iter()
                .filter(|c| !what.is_empty() && c.starts_with(what));
            match (starts.next(), starts.next()) {
                (Some(c), None) => Some(format!("did you mean `{c}`?")),
                _ => None,
            }
        })
}

/// `did you mean `x`? (one of a, b, c)`.
fn hint<'a>(what: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let all: Vec<&str> = candidates.collect();
    let h = suggest(what, all.iter().copied())
        .map(|h| format!("{h} "))
        .unwrap_or_default();
    format!("{h}(one of {})", all.join(", "))
}

fn lookup<T: Copy>(table: &[(&'static str, T)], name: &str) -> Option<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

fn names<'a, T>(table: &'a [(&'static str, T)]) -> impl Iterator<Item = &'static str> + 'a {
    table.iter().map(|(n, _)| *n)
}

fn is_length(model: &Model, k: &Kinematics) -> bool {
    k.dofs
        .iter()
        .all(|(j, _)| model.dofs[*j].kind == DofKind::Heave)
}

/// Whether an output is a length (a displacement or deflection of heave DOFs): overshoot applies.
fn output_is_length(model: &Model, measure: &Measure) -> bool {
    match measure {
        Measure::Displacement(p) => is_length(model, &p.kinematics),
        Measure::Deflection(p, q) => {
            is_length(model, &p.kinematics) && is_length(model, &q.kinematics)
        }
        _ => false,
    }
}

/// Whether an output has an acceleration: a displacement or deflection of bodies (no road end).
fn output_has_acceleration(measure: &Measure) -> bool {
    match measure {
        Measure::Displacement(p) => p.kinematics.road.is_none(),
        Measure::Deflection(p, q) => p.kinematics.road.is_none() && q.kinematics.road.is_none(),
        _ => false,
    }
}

/// The springs with one end on a road and the other on a body: the tyres, as in
/// [`crate::time::metrics::compute`].
pub fn tyres(model: &Model) -> Vec<usize> {
    model
        .elements
        .iter()
        .enumerate()
        .filter(|(_, e)| e.kind == ElementKind::Spring)
        .filter(
            |(_, e)| match (e.from.kinematics.road, e.to.kinematics.road) {
                (None, Some(_)) => !e.from.kinematics.is_fixed(),
                (Some(_), None) => !e.to.kinematics.is_fixed(),
                _ => false,
            },
        )
        .map(|(i, _)| i)
        .collect()
}

/// Whether the model has a suspension deflection to measure.
fn has_suspension(model: &Model) -> bool {
    !model.actuators.is_empty() || model.output_index("suspension_deflection").is_some()
}

/// The DOF of the sprung mass: the body on the first actuator's upper end, else the heaviest body.
fn sprung_dof(model: &Model) -> Option<usize> {
    if let Some(a) = model.actuators.first()
        && let Some((j, _)) = a.upper.kinematics.dofs.first()
    {
        return model.bodies[model.dofs[*j].body].dofs.first().copied();
    }
    let values = model.default_values();
    model
        .bodies
        .iter()
        .filter(|b| !b.dofs.is_empty())
        .max_by(|a, b| values[a.mass].total_cmp(&values[b.mass]))
        .and_then(|b| b.dofs.first().copied())
}

/// The metrics of a study: names and what they measure, the comfort DOF, and the Wk filter for the
/// study's step.
#[derive(Debug, Clone)]
pub struct Selection {
    metrics: Vec<(String, Quantity)>,
    comfort_dof: Option<usize>,
    transient: bool,
    dt: f64,
    filter: Option<WeightingFilter>,
}

impl Selection {
    /// The metrics named (the defaults of [`Selection::default_names`] when `names` is empty), for
    /// `model` simulated with step `dt` on a road that is a bump or step (`transient`) or not.
    /// `comfort_at` names the DOF for ISO 2631 (default: [`crate::time::metrics::comfort_dof`]).
    pub fn new<S: AsRef<str>>(
        model: &Model,
        names: &[S],
        comfort_at: Option<&str>,
        transient: bool,
        dt: f64,
    ) -> Result<Self, StudyError> {
        let comfort_dof =
            match comfort_at {
                Some(name) => Some(model.dof_index(name).ok_or_else(|| {
                    StudyError::UnusableMetric {
                        name: "iso2631".into(),
                        reason: format!(
                            "the comfort DOF `{name}` is not a DOF of `{}`; its DOFs are {}",
                            model.name,
                            model
                                .dofs
                                .iter()
                                .map(|d| d.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    }
                })?),
                None => comfort_dof(model),
            }
            .filter(|&j| j < model.dof_count());
        let owned: Vec<String> = if names.is_empty() {
            Self::default_names(model, comfort_dof.is_some())
        } else {
            names
                .iter()
                .map(|s| s.as_ref().trim().to_string())
                .collect()
        };
        let mut metrics: Vec<(String, Quantity)> = Vec::with_capacity(owned.len());
        for name in owned {
            if metrics.iter().any(|(n, _)| *n == name) {
                return Err(StudyError::UnusableMetric {
                    name,
                    reason: "it is asked for twice".into(),
                });
            }
            let q = Self::parse(model, &name, comfort_dof, transient)?;
            metrics.push((name, q));
        }
        let filter = metrics
            .iter()
            .any(|(_, q)| matches!(q, Quantity::Comfort(_)))
            .then(|| WeightingFilter::new(&WK, dt));
        Ok(Selection {
            metrics,
            comfort_dof,
            transient,
            dt,
            filter,
        })
    }

    /// The default metrics: peak and RMS acceleration of the sprung mass, the suspension deflection's
    /// min and max, every tyre's RMS dynamic load, the Wk-weighted RMS acceleration at the comfort DOF
    /// and the largest actuator force (each when the model has what it measures).
    pub fn default_names(model: &Model, comfort: bool) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(j) = sprung_dof(model) {
            let dof = &model.dofs[j].name;
            out.push(format!("{dof}.peak_acceleration"));
            out.push(format!("{dof}.rms_acceleration"));
        }
        if has_suspension(model) {
            out.push("suspension.min".into());
            out.push("suspension.max".into());
        }
        for e in tyres(model) {
            out.push(format!(
                "tyre_load.{}.rms_dynamic_load",
                model.elements[e].name
            ));
        }
        if comfort {
            out.push("iso2631.a_w".into());
        }
        if !model.actuators.is_empty() {
            out.push("max_force".into());
        }
        out
    }

    /// Every metric name the model offers (on a bump or step road when `transient`).
    pub fn available(model: &Model, comfort: bool, transient: bool) -> Vec<String> {
        let mut out = Vec::new();
        for o in &model.outputs {
            for (s, stat) in STATISTICS {
                if Self::statistic_applies(model, &o.measure, stat, transient).is_ok() {
                    out.push(format!("{}.{s}", o.name));
                }
            }
        }
        if has_suspension(model) {
            out.extend(names(&SUSPENSION).map(|s| format!("suspension.{s}")));
        }
        if comfort {
            out.extend(names(&COMFORT).map(|s| format!("iso2631.{s}")));
        }
        if !model.actuators.is_empty() {
            out.push("max_force".into());
        }
        for e in tyres(model) {
            let t = &model.elements[e].name;
            out.extend(names(&TYRE).map(|s| format!("tyre_load.{t}.{s}")));
        }
        out
    }

    fn statistic_applies(
        model: &Model,
        measure: &Measure,
        statistic: Statistic,
        transient: bool,
    ) -> Result<(), String> {
        match statistic {
            Statistic::Overshoot | Statistic::SettlingTime if !transient => Err(
                "overshoot and settling time are measured against a bump or step road (--road bump or step)"
                    .into(),
            ),
            Statistic::Overshoot if !output_is_length(model, measure) => {
                Err("overshoot is defined for displacements and deflections only".into())
            }
            Statistic::PeakAcceleration | Statistic::RmsAcceleration
                if !output_has_acceleration(measure) =>
            {
                Err("only displacements and deflections of bodies have an acceleration here".into())
            }
            _ => Ok(()),
        }
    }

    fn parse(
        model: &Model,
        name: &str,
        comfort: Option<usize>,
        transient: bool,
    ) -> Result<Quantity, StudyError> {
        let unknown = |reason: String| StudyError::UnknownMetric {
            name: name.to_string(),
            model: model.name.clone(),
            reason,
        };
        let unusable = |reason: String| StudyError::UnusableMetric {
            name: name.to_string(),
            reason,
        };
        let (head, tail) = name.split_once('.').unwrap_or((name, ""));
        match head {
            "max_force" => {
                if !tail.is_empty() {
                    return Err(unknown("`max_force` takes no statistic".into()));
                }
                if model.actuators.is_empty() {
                    return Err(unusable("the model has no actuator".into()));
                }
                Ok(Quantity::MaxForce)
            }
            "suspension" => {
                if !has_suspension(model) {
                    return Err(unusable(
                        "the model has neither an actuator nor a `suspension_deflection` output"
                            .into(),
                    ));
                }
                lookup(&SUSPENSION, tail)
                    .map(Quantity::Suspension)
                    .ok_or_else(|| {
                        unknown(format!(
                            "`{tail}` is not a statistic of the suspension deflection; {}",
                            hint(tail, names(&SUSPENSION))
                        ))
                    })
            }
            "iso2631" => {
                if comfort.is_none() {
                    return Err(unusable(
                        "the model has no DOF to evaluate comfort at".into(),
                    ));
                }
                lookup(&COMFORT, tail)
                    .map(Quantity::Comfort)
                    .ok_or_else(|| {
                        unknown(format!(
                            "`{tail}` is not an ISO 2631 value; {}",
                            hint(tail, names(&COMFORT))
                        ))
                    })
            }
            "tyre_load" => {
                let (tyre, stat) = tail.split_once('.').unwrap_or((tail, ""));
                let all = tyres(model);
                let Some(element) = all
                    .iter()
                    .copied()
                    .find(|&e| model.elements[e].name == tyre)
                else {
                    if all.is_empty() {
                        return Err(unusable("the model has no spring to a road".into()));
                    }
                    return Err(unknown(format!(
                        "`{tyre}` is not a tyre (a spring to a road); {}",
                        hint(tyre, all.iter().map(|&e| model.elements[e].name.as_str()))
                    )));
                };
                lookup(&TYRE, stat)
                    .map(|statistic| Quantity::Tyre { element, statistic })
                    .ok_or_else(|| {
                        unknown(format!(
                            "`{stat}` is not a tyre-load value; {}",
                            hint(stat, names(&TYRE))
                        ))
                    })
            }
            output => {
                let Some(index) = model.output_index(output) else {
                    let candidates = model
                        .outputs
                        .iter()
                        .map(|o| o.name.as_str())
                        .chain(PREFIXES);
                    return Err(unknown(format!(
                        "`{output}` is not an output; {}",
                        hint(output, candidates)
                    )));
                };
                let Some(statistic) = lookup(&STATISTICS, tail) else {
                    return Err(unknown(format!(
                        "`{tail}` is not a statistic of an output; write OUTPUT.STAT, STAT {}",
                        hint(tail, names(&STATISTICS))
                    )));
                };
                Self::statistic_applies(model, &model.outputs[index].measure, statistic, transient)
                    .map_err(unusable)?;
                Ok(Quantity::Output {
                    output: index,
                    statistic,
                })
            }
        }
    }

    /// The metric names, in order (the CSV's metric columns).
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.metrics.iter().map(|(n, _)| n.as_str())
    }

    /// The metrics, in order.
    pub fn quantities(&self) -> impl Iterator<Item = Quantity> + '_ {
        self.metrics.iter().map(|(_, q)| *q)
    }

    /// Number of metrics.
    pub fn len(&self) -> usize {
        self.metrics.len()
    }

    /// Whether no metric is selected (never: the defaults are used then).
    pub fn is_empty(&self) -> bool {
        self.metrics.is_empty()
    }

    /// The DOF comfort is evaluated at.
    pub fn comfort_dof(&self) -> Option<usize> {
        self.comfort_dof
    }

    /// The step the selection was made for, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Whether the road is a bump or step (overshoot and settling time are measured).
    pub fn transient(&self) -> bool {
        self.transient
    }

    /// The Wk filter for the study's step (when an ISO 2631 metric is selected).
    pub(crate) fn filter(&self) -> Option<&WeightingFilter> {
        self.filter.as_ref()
    }
}

// ---------------------------------------------------------------------------------------------------
// The reducer
// ---------------------------------------------------------------------------------------------------

/// (state index, coefficient) terms of a place's displacement at the run's parameter values, and its
/// road channel.
pub(crate) fn displacement_terms(
    model: &Model,
    values: &[f64],
    k: &Kinematics,
) -> (Vec<(usize, f64)>, Option<usize>) {
    let lookup = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
    (
        k.dofs
            .iter()
            .map(|(j, c)| (*j, c.evaluate(&lookup)))
            .collect(),
        k.road,
    )
}

/// sum c * v[j] over the terms, from 0 in the terms' order (as the recorded metrics combine series).
#[inline]
fn combine(terms: &[(usize, f64)], v: impl Fn(usize) -> f64) -> f64 {
    let mut out = 0.0;
    for &(j, c) in terms {
        out += c * v(j);
    }
    out
}

/// Overshoot and settling of one output against a bump or step.
#[derive(Debug, Clone)]
struct Settling {
    length: bool,
    reference: f64,
    final_value: f64,
    sign: f64,
    height_abs: f64,
    start: f64,
    beyond: f64,
    largest: f64,
    last_outside: Option<usize>,
    /// (sample, deviation): deviations strictly greater than every later one, and than 2 % of the
    /// largest so far; the last sample outside the final band is among them.
    peaks: Vec<(usize, f64)>,
}

impl Settling {
    #[inline]
    fn observe(&mut self, index: usize, y: f64) {
        let dev = (y - self.final_value).abs();
        self.largest = self.largest.max(dev);
        if self.length {
            self.beyond = self.beyond.max(self.sign * (y - self.reference));
            if dev > SETTLING_BAND * self.height_abs {
                self.last_outside = Some(index);
            }
        } else {
            while self.peaks.last().is_some_and(|&(_, d)| d <= dev) {
                self.peaks.pop();
            }
            if dev > SETTLING_BAND * self.largest {
                self.peaks.push((index, dev));
            }
        }
    }

    fn finish(&self, samples: usize, dt: f64) -> (Option<f64>, Option<f64>) {
        let (overshoot, last) = if self.length {
            (Some(self.beyond / self.height_abs), self.last_outside)
        } else {
            let band = SETTLING_BAND * self.largest;
            (
                None,
                self.peaks
                    .iter()
                    .rev()
                    .find(|(_, d)| *d > band)
                    .map(|(i, _)| *i),
            )
        };
        let settling = match last {
            None => Some(0.0),
            Some(i) if i + 1 == samples => None,
            Some(i) => Some(((i + 1) as f64 * dt - self.start).max(0.0)),
        };
        (overshoot, settling)
    }
}

#[derive(Debug, Clone)]
struct OutputTrack {
    output: usize,
    /// Whether a statistic of the value itself is asked for (not only of its acceleration).
    value: bool,
    max: f64,
    min: f64,
    sum_sq: f64,
    settling: Option<Settling>,
    acceleration: Option<Acceleration>,
}

/// The acceleration of an output: its DOF terms, running peak and sum of squares.
#[derive(Debug, Clone)]
struct Acceleration {
    terms: Vec<(usize, f64)>,
    peak: f64,
    sum_sq: f64,
}

/// The displacement terms of an actuator's two ends: the suspension deflection is up - low.
#[derive(Debug, Clone)]
pub(crate) struct ActuatorTerms {
    /// (DOF, coefficient) of the upper end.
    pub(crate) up: Vec<(usize, f64)>,
    /// The upper end's road channel.
    pub(crate) up_road: Option<usize>,
    /// (DOF, coefficient) of the lower end.
    pub(crate) low: Vec<(usize, f64)>,
    /// The lower end's road channel.
    pub(crate) low_road: Option<usize>,
}

/// Every actuator's end terms at parameter values `values`.
pub(crate) fn actuator_terms(model: &Model, values: &[f64]) -> Vec<ActuatorTerms> {
    model
        .actuators
        .iter()
        .map(|a| {
            let (up, up_road) = displacement_terms(model, values, &a.upper.kinematics);
            let (low, low_road) = displacement_terms(model, values, &a.lower.kinematics);
            ActuatorTerms {
                up,
                up_road,
                low,
                low_road,
            }
        })
        .collect()
}

/// The (DOF, coefficient) terms of an output's acceleration: displacements and deflections of bodies
/// only (`None` for others).
pub(crate) fn acceleration_terms(
    model: &Model,
    values: &[f64],
    measure: &Measure,
) -> Option<Vec<(usize, f64)>> {
    match measure {
        Measure::Displacement(p) if p.kinematics.road.is_none() => {
            Some(displacement_terms(model, values, &p.kinematics).0)
        }
        Measure::Deflection(p, q) if p.kinematics.road.is_none() && q.kinematics.road.is_none() => {
            let mut terms = displacement_terms(model, values, &p.kinematics).0;
            terms.extend(
                displacement_terms(model, values, &q.kinematics)
                    .0
                    .into_iter()
                    .map(|(j, c)| (j, -c)),
            );
            Some(terms)
        }
        _ => None,
    }
}

#[derive(Debug, Clone)]
struct SuspensionTrack {
    actuators: Vec<ActuatorTerms>,
    output: Option<usize>,
    min: f64,
    max: f64,
}

#[derive(Debug, Clone)]
struct ComfortTrack {
    dof: usize,
    filter: WeightingFilter,
    sum_sq: f64,
    sum_4: f64,
    peak: f64,
    /// Squares of the last `window` weighted samples, for the MTVV (when asked for).
    window: Option<(usize, VecDeque<f64>)>,
    running: f64,
    mtvv: f64,
}

/// A tyre's dynamic load k (w - z) + c (w' - v) and its running statistics.
#[derive(Debug, Clone)]
pub(crate) struct TyreTrack {
    element: usize,
    /// (DOF, coefficient) of the body end's displacement.
    pub(crate) terms: Vec<(usize, f64)>,
    /// The road channel.
    pub(crate) road: usize,
    /// The spring's stiffness, N/m.
    pub(crate) stiffness: f64,
    /// Dampers in parallel with it, Ns/m.
    pub(crate) damping: f64,
    /// The static load under gravity, N.
    pub(crate) static_load: f64,
    max_abs: f64,
    min: f64,
    sum_sq: f64,
    lift_off: Option<usize>,
}

/// Where a metric's value comes from.
#[derive(Debug, Clone, Copy)]
enum Pick {
    Output(usize, Statistic),
    Suspension(SuspensionStatistic),
    Comfort(ComfortStatistic),
    Force,
    Tyre(Option<usize>, TyreStatistic),
}

/// An [`Observer`] that reduces a run to the selected metrics as it goes (see the module
/// documentation); [`Reducer::finish`] gives them in the selection's order.
#[derive(Debug, Clone)]
pub struct Reducer<M: StateSpace> {
    dt: f64,
    samples: usize,
    output: Option<M::Output>,
    derivative: Option<M::State>,
    outputs: Vec<OutputTrack>,
    suspension: Option<SuspensionTrack>,
    comfort: Option<ComfortTrack>,
    force: Option<f64>,
    tyres: Vec<TyreTrack>,
    picks: Vec<Pick>,
}

impl<M: StateSpace> Reducer<M> {
    /// A reducer for one run of `system` (the model `model` at parameter values `values`, declaration
    /// order) on a road whose bump or step is `transient`. `numeric` is the system's numeric matrices
    /// (needed for overshoot and settling time; computed from `system` when `None`).
    pub fn new(
        selection: &Selection,
        system: &M,
        model: &Model,
        values: &[f64],
        transient: Option<Transient>,
        numeric: Option<&NumericSystem>,
    ) -> Self {
        let transient = transient.filter(|t| t.height != 0.0);
        let wants = |f: &dyn Fn(Quantity) -> bool| selection.quantities().any(f);
        let mut gains: Option<Option<Vec<f64>>> = None;
        let mut gain = |i: usize| -> Option<f64> {
            gains
                .get_or_insert_with(|| match numeric {
                    Some(n) => static_gains(n),
                    None => static_gains(&system.numeric()),
                })
                .as_ref()
                .map(|g| g[i])
        };
        let mut outputs: Vec<OutputTrack> = Vec::new();
        let mut picks = Vec::with_capacity(selection.len());
        let mut tyres: Vec<TyreTrack> = Vec::new();
        let mut static_q: Option<Option<nalgebra::DVector<f64>>> = None;
        for q in selection.quantities() {
            let pick = match q {
                Quantity::Output { output, statistic } => {
                    let k = match outputs.iter().position(|t| t.output == output) {
                        Some(k) => k,
                        None => {
                            outputs.push(OutputTrack {
                                output,
                                value: false,
                                max: f64::NEG_INFINITY,
                                min: f64::INFINITY,
                                sum_sq: 0.0,
                                settling: None,
                                acceleration: None,
                            });
                            outputs.len() - 1
                        }
                    };
                    let measure = &model.outputs[output].measure;
                    let t = &mut outputs[k];
                    if !matches!(
                        statistic,
                        Statistic::PeakAcceleration | Statistic::RmsAcceleration
                    ) {
                        t.value = true;
                    }
                    match statistic {
                        Statistic::Overshoot | Statistic::SettlingTime if t.settling.is_none() => {
                            if let (Some(tr), Some(g)) = (transient, gain(output)) {
                                t.settling = Some(Settling {
                                    length: output_is_length(model, measure),
                                    reference: g * tr.height,
                                    final_value: g * tr.final_height,
                                    sign: tr.height.signum(),
                                    height_abs: tr.height.abs(),
                                    start: tr.start,
                                    beyond: f64::NEG_INFINITY,
                                    largest: 0.0,
                                    last_outside: None,
                                    peaks: Vec::new(),
                                });
                            }
                        }
                        Statistic::PeakAcceleration | Statistic::RmsAcceleration
                            if t.acceleration.is_none() =>
                        {
                            let terms = acceleration_terms(model, values, measure);
                            t.acceleration = terms.map(|terms| Acceleration {
                                terms,
                                peak: 0.0,
                                sum_sq: 0.0,
                            });
                        }
                        _ => {}
                    }
                    Pick::Output(k, statistic)
                }
                Quantity::Suspension(s) => Pick::Suspension(s),
                Quantity::Comfort(s) => Pick::Comfort(s),
                Quantity::MaxForce => Pick::Force,
                Quantity::Tyre { element, statistic } => {
                    let k = match tyres.iter().position(|t| t.element == element) {
                        Some(k) => Some(k),
                        None => {
                            let q =
                                static_q.get_or_insert_with(|| static_deflection(model, values));
                            q.as_ref().and_then(|q| {
                                tyres.push(tyre_track(model, values, element, q)?);
                                Some(tyres.len() - 1)
                            })
                        }
                    };
                    Pick::Tyre(k, statistic)
                }
            };
            picks.push(pick);
        }
        let suspension = wants(&|q| matches!(q, Quantity::Suspension(_))).then(|| {
            let actuators = actuator_terms(model, values);
            SuspensionTrack {
                output: if actuators.is_empty() {
                    model.output_index("suspension_deflection")
                } else {
                    None
                },
                actuators,
                min: f64::INFINITY,
                max: f64::NEG_INFINITY,
            }
        });
        let comfort = match (&selection.filter, selection.comfort_dof) {
            (Some(f), Some(dof)) => {
                let mtvv = wants(&|q| q == Quantity::Comfort(ComfortStatistic::Mtvv));
                let window = ((1.0 / selection.dt).round() as usize).max(1);
                let mut filter = f.clone();
                filter.reset();
                Some(ComfortTrack {
                    dof,
                    filter,
                    sum_sq: 0.0,
                    sum_4: 0.0,
                    peak: 0.0,
                    window: mtvv.then(|| (window, VecDeque::with_capacity(window + 1))),
                    running: 0.0,
                    mtvv: 0.0,
                })
            }
            _ => None,
        };
        let needs_output = outputs.iter().any(|t| t.value)
            || suspension.as_ref().is_some_and(|s| s.output.is_some());
        let needs_derivative =
            comfort.is_some() || outputs.iter().any(|t| t.acceleration.is_some());
        Reducer {
            dt: selection.dt,
            samples: 0,
            output: needs_output.then(|| system.zero_output()),
            derivative: needs_derivative.then(|| system.zero_state()),
            outputs,
            suspension,
            comfort,
            force: wants(&|q| q == Quantity::MaxForce).then_some(0.0),
            tyres,
            picks,
        }
    }

    /// The metrics, in the selection's order (`None` where a metric is undefined for this run).
    pub fn finish(self) -> Vec<Option<f64>> {
        let n = self.samples;
        let rms = |sum_sq: f64| {
            if n == 0 {
                0.0
            } else {
                (sum_sq / n as f64).sqrt()
            }
        };
        self.picks
            .iter()
            .map(|pick| match *pick {
                Pick::Output(k, statistic) => {
                    let t = &self.outputs[k];
                    let peak = t.max.abs().max(t.min.abs());
                    let settle = t.settling.as_ref().map(|s| s.finish(n, self.dt));
                    let acc = t.acceleration.as_ref();
                    match statistic {
                        Statistic::Peak => Some(peak),
                        Statistic::Max => Some(t.max),
                        Statistic::Min => Some(t.min),
                        Statistic::PeakToPeak => Some(t.max - t.min),
                        Statistic::Rms => Some(rms(t.sum_sq)),
                        Statistic::Overshoot => settle.and_then(|s| s.0),
                        Statistic::SettlingTime => settle.and_then(|s| s.1),
                        Statistic::PeakAcceleration => acc.map(|a| a.peak),
                        Statistic::RmsAcceleration => acc.map(|a| rms(a.sum_sq)),
                    }
                }
                Pick::Suspension(s) => self.suspension.as_ref().map(|t| match s {
                    SuspensionStatistic::Min => t.min,
                    SuspensionStatistic::Max => t.max,
                    SuspensionStatistic::Peak => t.min.abs().max(t.max.abs()),
                    SuspensionStatistic::Range => t.max - t.min,
                }),
                Pick::Comfort(s) => self.comfort.as_ref().map(|c| {
                    let a_w = if n == 0 {
                        0.0
                    } else {
                        (c.sum_sq / n as f64).sqrt()
                    };
                    match s {
                        ComfortStatistic::AW => a_w,
                        ComfortStatistic::CrestFactor => {
                            if a_w > 0.0 {
                                c.peak / a_w
                            } else {
                                0.0
                            }
                        }
                        ComfortStatistic::Mtvv => c.mtvv,
                        ComfortStatistic::Vdv => (c.sum_4 * self.dt).powf(0.25),
                    }
                }),
                Pick::Force => self.force,
                Pick::Tyre(k, s) => k.and_then(|k| {
                    let t = &self.tyres[k];
                    let r = rms(t.sum_sq);
                    match s {
                        TyreStatistic::StaticLoad => Some(t.static_load),
                        TyreStatistic::MaxDynamicLoad => Some(t.max_abs),
                        TyreStatistic::RmsDynamicLoad => Some(r),
                        TyreStatistic::MaxLoadRatio => Some(t.max_abs / t.static_load),
                        TyreStatistic::RmsLoadRatio => Some(r / t.static_load),
                        TyreStatistic::MinTotalLoad => Some(t.static_load + t.min),
                        TyreStatistic::LiftOffTime => t.lift_off.map(|i| i as f64 * self.dt),
                    }
                }),
            })
            .collect()
    }
}

/// The static deflection of the DOFs under gravity, K q = -g m (None if K is singular).
pub(crate) fn static_deflection(model: &Model, values: &[f64]) -> Option<nalgebra::DVector<f64>> {
    let n = model.dof_count();
    let second = dense::assemble(model, values);
    let mut weight = nalgebra::DVector::zeros(n);
    for (j, d) in model.dofs.iter().enumerate() {
        if d.kind == DofKind::Heave {
            weight[j] = -GRAVITY * values[d.inertia];
        }
    }
    second.stiffness.lu().solve(&weight)
}

/// The tyre-load terms of the spring `element` (None when it is not a tyre).
pub(crate) fn tyre_track(
    model: &Model,
    values: &[f64],
    element: usize,
    q_static: &nalgebra::DVector<f64>,
) -> Option<TyreTrack> {
    let e = &model.elements[element];
    let (body, road) = match (e.from.kinematics.road, e.to.kinematics.road) {
        (None, Some(r)) => (&e.from, r),
        (Some(r), None) => (&e.to, r),
        _ => return None,
    };
    let k = values[e.coefficient];
    let (terms, _) = displacement_terms(model, values, &body.kinematics);
    let z_static: f64 = terms.iter().map(|&(j, c)| c * q_static[j]).sum();
    let damping: f64 = model
        .elements
        .iter()
        .filter(|d| {
            d.kind == ElementKind::Damper
                && ((d.from.kinematics == body.kinematics && d.to.kinematics.road == Some(road))
                    || (d.to.kinematics == body.kinematics && d.from.kinematics.road == Some(road)))
        })
        .map(|d| values[d.coefficient])
        .sum();
    Some(TyreTrack {
        element,
        terms,
        road,
        stiffness: k,
        damping,
        static_load: -k * z_static,
        max_abs: 0.0,
        min: f64::INFINITY,
        sum_sq: 0.0,
        lift_off: None,
    })
}

impl<M: StateSpace> Observer<M> for Reducer<M> {
    #[inline]
    fn observe(&mut self, model: &M, s: &Sample<'_, M::State>) {
        self.samples += 1;
        let input = Input {
            controls: s.controls,
            roads: s.roads,
            road_rates: s.road_rates,
        };
        let x = s.state.as_ref();
        if let Some(dx) = self.derivative.as_mut() {
            model.derivative(s.state, &input, dx);
        }
        if let Some(y) = self.output.as_mut() {
            model.outputs(s.state, &input, y);
        }
        let dx = self.derivative.as_ref().map(|d| d.as_ref());
        let y = self.output.as_ref().map(|y| y.as_ref());
        for t in &mut self.outputs {
            if let (true, Some(y)) = (t.value, y) {
                let v = y[t.output];
                t.max = t.max.max(v);
                t.min = t.min.min(v);
                t.sum_sq += v * v;
                if let Some(st) = t.settling.as_mut() {
                    st.observe(s.index, v);
                }
            }
            if let (Some(acc), Some(dx)) = (t.acceleration.as_mut(), dx) {
                let a = combine(&acc.terms, |j| dx[2 * j + 1]);
                acc.peak = acc.peak.max(a.abs());
                acc.sum_sq += a * a;
            }
        }
        if let Some(sus) = self.suspension.as_mut() {
            for a in &sus.actuators {
                let mut d = combine(&a.up, |j| x[2 * j]);
                d -= combine(&a.low, |j| x[2 * j]);
                // As the recorded metrics: + 1 * w for a road at the upper end, + (-1) * w at the lower.
                if let Some(r) = a.up_road {
                    d += s.roads[r];
                }
                if let Some(r) = a.low_road {
                    d -= s.roads[r];
                }
                sus.min = sus.min.min(d);
                sus.max = sus.max.max(d);
            }
            if let (Some(o), Some(y)) = (sus.output, y) {
                sus.min = sus.min.min(y[o]);
                sus.max = sus.max.max(y[o]);
            }
        }
        if let (Some(c), Some(dx)) = (self.comfort.as_mut(), dx) {
            let w = c.filter.process(dx[2 * c.dof + 1]);
            let sq = w * w;
            c.sum_sq += sq;
            c.sum_4 += w.powi(4);
            c.peak = c.peak.max(w.abs());
            if let Some((window, last)) = c.window.as_mut() {
                c.running += sq;
                last.push_back(sq);
                if last.len() > *window
                    && let Some(old) = last.pop_front()
                {
                    c.running -= old;
                }
                c.mtvv = c
                    .mtvv
                    .max((c.running.max(0.0) * self.dt / (*window as f64 * self.dt)).sqrt());
            }
        }
        if let Some(f) = self.force.as_mut() {
            for u in s.controls {
                *f = f.max(u.abs());
            }
        }
        for t in &mut self.tyres {
            let z: f64 = t.terms.iter().map(|&(j, c)| c * x[2 * j]).sum();
            let v: f64 = t.terms.iter().map(|&(j, c)| c * x[2 * j + 1]).sum();
            let w = s.roads[t.road];
            let wr = s.road_rates[t.road];
            let d = t.stiffness * (w - z) + t.damping * (wr - v);
            t.max_abs = t.max_abs.max(d.abs());
            t.min = t.min.min(d);
            t.sum_sq += d * d;
            if t.lift_off.is_none() && t.static_load + d < 0.0 {
                t.lift_off = Some(s.index);
            }
        }
    }
}

/// Runs one simulation of `system` (the model `model` at parameter values `values`) and reduces it to
/// the selected metrics on the fly.
pub fn simulate<M: StateSpace, C: Controller>(
    system: &M,
    model: &Model,
    values: &[f64],
    road: &RoadInput,
    controller: C,
    options: Options,
    selection: &Selection,
) -> Result<Vec<Option<f64>>, SimulateError> {
    let mut sim = Simulation::new(system, road, controller, options)?;
    let mut reducer = Reducer::new(
        selection,
        system,
        model,
        values,
        road.profile().transient(),
        None,
    );
    sim.run(&mut reducer)?;
    Ok(reducer.finish())
}

// ---------------------------------------------------------------------------------------------------
// CSV
// ---------------------------------------------------------------------------------------------------

/// The first line of every study's CSV.
pub const CSV_MAGIC: &str = "# qov sweep";

/// A number for the CSV: the shortest text that reads back to the same `f64` (of two such texts equally
/// near, the one ending in an even digit, in plain notation), in plain notation for magnitudes from 1e-4
/// to 1e15 and in exponent notation (`1.5e-7`) outside; `None` is empty.
pub fn format_number(value: Option<f64>) -> String {
    let mut out = String::new();
    write_number(&mut out, value);
    out
}

/// [`format_number`] appended to `out` (no string of its own).
fn write_number(out: &mut String, value: Option<f64>) {
    // Writing to a String cannot fail.
    let _ = match value {
        None => Ok(()),
        Some(v) if v == 0.0 || !v.is_finite() => write!(out, "{v}"),
        Some(v) if (1e-4..1e15).contains(&v.abs()) => {
            // The shortest round-trip digits by zmij (Schubfach), several times faster than `{v}`,
            // which prints the same digits but for a tie (it rounds up, zmij to even); zmij writes
            // whole numbers with ".0", which `{v}` does not (tested against `{v}`).
            let mut buffer = zmij::Buffer::new();
            let text = buffer.format_finite(v);
            if text.contains('e') {
                write!(out, "{v}")
            } else {
                out.push_str(text.strip_suffix(".0").unwrap_or(text));
                Ok(())
            }
        }
        Some(v) => write!(out, "{v:e}"),
    };
}

/// The CSV header: the magic line, `# runs: T`, one `# ` line per comment, and the column names
/// (`run`, the varied names, the metric names).
pub fn csv_header<'a>(
    runs: usize,
    comments: &[String],
    columns: impl IntoIterator<Item = &'a str>,
) -> String {
    let mut out = format!("{CSV_MAGIC}\n# runs: {runs}\n");
    for c in comments {
        for line in c.lines() {
            let _ = writeln!(out, "# {line}");
        }
    }
    out.push_str("run");
    for c in columns {
        out.push(',');
        out.push_str(c);
    }
    out.push('\n');
    out
}

/// One CSV row: the run index, its varied values, its metrics.
pub fn csv_row(run: usize, values: &[f64], metrics: &[Option<f64>]) -> String {
    // About 24 characters a number (a full-precision f64 and its comma).
    let mut out = String::with_capacity(8 + 24 * (values.len() + metrics.len()));
    let _ = write!(out, "{run}");
    for v in values {
        out.push(',');
        write_number(&mut out, Some(*v));
    }
    for m in metrics {
        out.push(',');
        write_number(&mut out, *m);
    }
    out.push('\n');
    out
}

/// A study's CSV split into its header (every line up to and including the column names) and rows.
struct Parsed<'a> {
    header: &'a str,
    runs: usize,
    columns: usize,
    rows: Vec<(usize, &'a str, usize)>,
}

fn parse_csv<'a>(name: &str, text: &'a str) -> Result<Parsed<'a>, StudyError> {
    let fail = |m: String| StudyError::Merge(format!("`{name}`: {m}"));
    if !text.starts_with(CSV_MAGIC) {
        return Err(fail(format!(
            "not a `qov sweep` CSV (its first line is not `{CSV_MAGIC}`)"
        )));
    }
    let mut offset = 0;
    let mut runs = None;
    let mut header_lines = 0;
    let mut columns = None;
    for line in text.split_inclusive('\n') {
        offset += line.len();
        header_lines += 1;
        let l = line.trim_end_matches(['\n', '\r']);
        if let Some(n) = l.strip_prefix("# runs: ") {
            runs = n.trim().parse::<usize>().ok();
        }
        if !l.starts_with('#') {
            columns = Some(l.split(',').count());
            break;
        }
    }
    let columns = columns
        .ok_or_else(|| fail("the header has no column line (is the file cut short?)".into()))?;
    let runs = runs.ok_or_else(|| fail("the header has no `# runs: N` line".into()))?;
    let header = &text[..offset];
    let mut rows = Vec::new();
    for (k, line) in text[offset..].split_inclusive('\n').enumerate() {
        let number = header_lines + k + 1;
        let l = line.trim_end_matches(['\n', '\r']);
        if l.is_empty() {
            continue;
        }
        if !line.ends_with('\n') {
            return Err(fail(format!(
                "line {number} does not end with a newline (is the file cut short?)"
            )));
        }
        let fields = l.split(',').count();
        if fields != columns {
            return Err(fail(format!(
                "line {number} has {fields} fields but the header has {columns} columns"
            )));
        }
        let first = l.split(',').next().unwrap_or_default();
        let run: usize = first
            .parse()
            .map_err(|_| fail(format!("line {number}: `{first}` is not a run index")))?;
        if run >= runs {
            return Err(fail(format!(
                "line {number}: run {run} is beyond the study's {runs} runs (0 to {})",
                runs.saturating_sub(1)
            )));
        }
        rows.push((run, line, number));
    }
    Ok(Parsed {
        header,
        runs,
        columns,
        rows,
    })
}

/// `0-4, 9, 12-13` (at most `limit` spans, then `...`).
fn spans(indices: &[usize], limit: usize) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        if parts.len() == limit {
            parts.push("...".into());
            break;
        }
        parts.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(", ")
}

/// Joins the CSVs of a study's shards (`(name, text)` pairs, in any order) into the CSV of the whole
/// study: checks that every file has the same header (so the same study), that no run is in two files
/// (or twice in one) and that none of the header's `runs` is missing, and writes the header and the rows
/// in run order, each row as it was.
pub fn merge_csv(files: &[(String, String)]) -> Result<String, StudyError> {
    let Some((first_name, first_text)) = files.first() else {
        return Err(StudyError::Merge(
            "nothing to merge: give the shards' CSV files".into(),
        ));
    };
    let first = parse_csv(first_name, first_text)?;
    let mut seen: Vec<Option<(usize, usize)>> = vec![None; first.runs];
    let mut rows: Vec<Option<&str>> = vec![None; first.runs];
    for (f, (name, text)) in files.iter().enumerate() {
        let parsed = if f == 0 {
            None
        } else {
            Some(parse_csv(name, text)?)
        };
        let p = parsed.as_ref().unwrap_or(&first);
        if p.header != first.header {
            let a: Vec<&str> = first.header.lines().collect();
            let b: Vec<&str> = p.header.lines().collect();
            let at = (0..a.len().max(b.len()))
                .find(|&i| a.get(i) != b.get(i))
                .unwrap_or(0);
            return Err(StudyError::Merge(format!(
                "`{name}` is not a shard of the same study as `{first_name}`: header line {} reads\n  {}\nagainst\n  {}",
                at + 1,
                b.get(at).copied().unwrap_or("(nothing)"),
                a.get(at).copied().unwrap_or("(nothing)"),
            )));
        }
        debug_assert_eq!(p.columns, first.columns);
        for &(run, line, number) in &p.rows {
            if let Some((other, other_line)) = seen[run] {
                return Err(StudyError::Merge(format!(
                    "run {run} is in `{}` (line {other_line}) and again in `{name}` (line {number}); \
                     was a shard given twice?",
                    files[other].0
                )));
            }
            seen[run] = Some((f, number));
            rows[run] = Some(line);
        }
    }
    let missing: Vec<usize> = (0..first.runs).filter(|&r| seen[r].is_none()).collect();
    if !missing.is_empty() {
        return Err(StudyError::Merge(format!(
            "the files hold {} of the study's {} runs; missing: {} (is a shard's file missing?)",
            first.runs - missing.len(),
            first.runs,
            spans(&missing, 8)
        )));
    }
    let mut out = String::with_capacity(files.iter().map(|(_, t)| t.len()).sum());
    out.push_str(first.header);
    for line in rows.into_iter().flatten() {
        out.push_str(line);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_hit_both_ends_exactly() {
        let r = Range::parse("k=1000:8000:8").unwrap();
        let pts: Vec<f64> = (0..8).map(|i| r.point(i)).collect();
        assert_eq!(
            pts,
            [
                1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0
            ]
        );
        let r = Range::parse("k=0.1:0.7:7").unwrap();
        assert_eq!(r.point(6), 0.7);
        assert_eq!(Range::parse("k=3:9:1").unwrap().point(0), 3.0);
    }

    #[test]
    fn shards_partition_the_runs() {
        for total in [0usize, 1, 7, 100, 101] {
            for n in 1..=9 {
                let mut next = 0;
                for k in 1..=n {
                    let r = Shard { index: k, count: n }.runs(total);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        assert!(Shard::parse("0/3").is_err());
        assert!(Shard::parse("4/3").is_err());
        assert!(Shard::parse("1/0").is_err());
        assert!(Shard::parse("2").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }

    #[test]
    fn random_runs_are_draws_of_one_stream() {
        let ranges = vec![
            Range::parse("a=0:1").unwrap(),
            Range::parse("b=10:20").unwrap(),
        ];
        let list = RunList::new(
            ranges,
            Design::Random {
                samples: 5,
                seed: 42,
            },
        )
        .unwrap();
        let mut rng = SplitMix64::new(42);
        for run in 0..5 {
            let v = list.run_values(run);
            assert_eq!(v[0], rng.next_f64());
            assert_eq!(v[1], 10.0 + rng.next_f64() * 10.0);
        }
    }

    #[test]
    fn numbers_read_back_exactly() {
        for v in [0.1, 1.0 / 3.0, 1e-7, -2.5e-12, 6.02e23, 12345.678, -0.0] {
            let t = format_number(Some(v));
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{t}");
        }
        assert_eq!(format_number(Some(1e-7)), "1e-7");
        assert_eq!(format_number(Some(2500.0)), "2500");
        assert_eq!(format_number(None), "");
    }

    /// The CSV's numbers as `{v}` and `{v:e}` print them, but for a tie between two shortest texts in
    /// plain notation, which [`format_number`] rounds to even: for random values of every magnitude and
    /// sign and the values at and around the notation's boundaries and powers of ten.
    #[test]
    fn numbers_print_as_the_standard_formatting_does() {
        let reference = |v: f64| {
            if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
                format!("{v}")
            } else {
                format!("{v:e}")
            }
        };
        let mut values = vec![
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.0,
            -0.0,
            1e-4,
            1e15,
        ];
        for e in -330..=310 {
            let p = 10f64.powi(e);
            for v in [p, p.next_up(), p.next_down(), 3.0 * p, 0.1 * 7.0 * p] {
                values.extend([v, -v]);
            }
        }
        let mut rng = crate::time::road::SplitMix64::new(7);
        for _ in 0..200_000 {
            // Random bits: every exponent equally likely.
            values.push(f64::from_bits(rng.next_u64()));
            // Random values of the magnitudes metrics have.
            values.push((rng.next_f64() - 0.5) * 10f64.powi((rng.next_u64() % 20) as i32 - 8));
            // Whole numbers and short decimals.
            values.push(
                (rng.next_u64() % 100_000) as f64
                    / [1.0, 10.0, 100.0, 1000.0][(rng.next_u64() % 4) as usize],
            );
        }
        let mut ties = 0;
        for v in values {
            let (text, expected) = (format_number(Some(v)), reference(v));
            if text != expected {
                // Only a tie between two shortest texts may differ (zmij rounds it to even, `{v}`
                // up): both read back to v exactly, and they differ in their last digit only, by one,
                // the CSV's even.
                assert_eq!(
                    text.parse::<f64>().map(f64::to_bits),
                    Ok(v.to_bits()),
                    "{text}"
                );
                let (head, last) = text.split_at(text.len() - 1);
                let (expected_head, expected_last) = expected.split_at(expected.len() - 1);
                let digit = |s: &str| s.parse::<u32>().ok();
                let one_below_and_even = digit(last)
                    .zip(digit(expected_last))
                    .is_some_and(|(d, e)| d % 2 == 0 && d + 1 == e);
                assert!(
                    head == expected_head && one_below_and_even,
                    "{v:?}: {text} against {expected}"
                );
                ties += 1;
            }
        }
        println!("{ties} ties printed differently from {{v}}");
        // Some (the random values include ties, which only the zmij path prints differently), few.
        assert!((1..1000).contains(&ties), "{ties}");
    }
}
