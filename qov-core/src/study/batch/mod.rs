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

use crate::model::Model;
use crate::study::{
    self, ComfortStatistic, Quantity, Selection, Statistic, SuspensionStatistic, TyreStatistic,
};
use crate::system::NumericSystem;
use crate::time::control::{Law, Measurement, SkyhookVariant, Suspension};
use crate::time::integrate::{HoldStep, Rk4Step};
use crate::time::iso2631::WeightingFilter;
use crate::time::road::RoadInput;
use crate::time::simulate::{Integrator, Options, SimulateError, rk4_step_check_within};
use nalgebra::DMatrix;
use std::sync::OnceLock;

/// The lane count the sweep uses (eight f64 lanes: one AVX-512 register, two AVX2 registers).
pub const LANES: usize = 8;

/// The lane count the sweep uses in f32 ([`Plan::run_lanes_in`]): the same two AVX2 registers per
/// entry as [`LANES`] of f64, so the same blocks fit the registers.
pub const LANES_F32: usize = 16;

/// The most road samples (heights and velocities of every channel) a [`Plan`] keeps in its table; a
/// longer run samples its shared road step by step instead.
const ROAD_TABLE_LIMIT: usize = 1 << 21;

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

/// The part of a run's setup that depends only on its parameter values: the step matrix (checked
/// against RK4's stability limit) and the metrics' probes. Runs that share parameters (a sweep over
/// controller gains, say) share one, which the batch then packs with one coefficient for all lanes
/// (and keeps, packed, for the setup's next batches).
#[derive(Debug, Clone)]
pub struct Setup {
    lay: Layout,
    step: DMatrix<f64>,
    probes: DMatrix<f64>,
    /// The tyres' static loads (`None` when the stiffness matrix is singular).
    statics: Option<Vec<f64>>,
    /// The step's and the probes' rows as the batches whose lanes all have this setup pack them.
    packed: ByLanes<Packed<f64, LANES>, Packed<f32, LANES_F32>>,
}

/// A setup's step and probe rows packed for `L` lanes of `T`.
#[derive(Debug)]
struct Packed<T, const L: usize> {
    step: Rows<T, L>,
    probes: Rows<T, L>,
}

/// Values made for the sweep's two lane types ([`LANES`] of f64, [`LANES_F32`] of f32) when a batch
/// first wants them and kept for the next: a [`Setup`]'s packed rows (for a 1000-step run the packing
/// was about 2% of the batch's instructions), the Wk filter's.
#[derive(Debug)]
struct ByLanes<W, N> {
    f64: OnceLock<W>,
    f32: OnceLock<N>,
}

impl<W: 'static, N: 'static> ByLanes<W, N> {
    /// `make()`'s value: with `keep` and X one of the kept types (W or N), made once and kept; else
    /// made into `fresh`.
    fn kept<'a, X: 'static>(
        &'a self,
        keep: bool,
        fresh: &'a mut Option<X>,
        make: impl FnOnce() -> X,
    ) -> &'a X {
        let wide: &dyn std::any::Any = &self.f64;
        let narrow: &dyn std::any::Any = &self.f32;
        match wide
            .downcast_ref::<OnceLock<X>>()
            .or_else(|| narrow.downcast_ref())
        {
            Some(cell) if keep => cell.get_or_init(make),
            _ => fresh.insert(make()),
        }
    }
}

impl<W, N> Default for ByLanes<W, N> {
    fn default() -> Self {
        ByLanes {
            f64: OnceLock::new(),
            f32: OnceLock::new(),
        }
    }
}

impl<W, N> Clone for ByLanes<W, N> {
    /// Empty: a cache, made again when wanted.
    fn clone(&self) -> Self {
        Self::default()
    }
}

// Setups are shared between the sweep's threads: their caches must keep them so.
const _: () = {
    const fn shared<S: Send + Sync>() {}
    shared::<Setup>();
};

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

/// Where a metric's value comes from.
#[derive(Debug, Clone, Copy)]
enum Pick {
    Value(usize, Statistic),
    Acceleration(usize, Statistic),
    Suspension(SuspensionStatistic),
    Comfort(ComfortStatistic),
    Force,
    Tyre(usize, TyreStatistic),
    Undefined,
}

/// The Wk filter's discretisation, its zero entries dropped.
#[derive(Debug, Clone)]
struct Filter {
    /// The filter's order m.
    order: usize,
    /// Its feedthrough.
    d: f64,
    /// One step as rows over [filter state (m), previous input, input]: the m new states, then the
    /// output from the new state (c times the state rows, plus d on the input).
    step: DMatrix<f64>,
    /// The step packed for the sweep's lane types.
    packed: ByLanes<FilterRows<f64, LANES>, FilterRows<f32, LANES_F32>>,
}

impl Filter {
    fn new(f: &WeightingFilter) -> Self {
        let (phi, input0, input1, c, d) = f.parts();
        let m = input0.len();
        let state = |r: usize, k: usize| match k {
            k if k < m => phi[r * m + k],
            k if k == m => input0[r],
            _ => input1[r],
        };
        let step = DMatrix::from_fn(m + 1, m + 2, |r, k| {
            if r < m {
                state(r, k)
            } else {
                (0..m).map(|j| c[j] * state(j, k)).sum::<f64>() + if k == m + 1 { d } else { 0.0 }
            }
        });
        Filter {
            order: m,
            d,
            step,
            packed: ByLanes::default(),
        }
    }
}

/// max(a, b) lane-wise ([`Real::max`]).
#[inline(always)]
fn max<T: Real>(a: T, b: T) -> T {
    a.max(b)
}

/// min(a, b) lane-wise ([`Real::min`]).
#[inline(always)]
fn min<T: Real>(a: T, b: T) -> T {
    a.min(b)
}

/// The road samples of a run at every step's start and middle: point 2i is step i's start, 2i + 1 its
/// middle; point k's nr heights, then its nr velocities, from 2 nr k on.
#[derive(Debug, Clone)]
struct RoadTable {
    points: Vec<f64>,
    /// `points` in f32, made when an f32 batch first wants them.
    narrow: OnceLock<Vec<f32>>,
}

/// The time of road point k (2i: the start of step i, 2i + 1: its middle), as the scalar path computes it.
#[inline]
fn point_time(k: usize, dt: f64) -> f64 {
    let i = k / 2;
    if k % 2 == 1 {
        i as f64 * dt + 0.5 * dt
    } else if i == 0 {
        0.0
    } else {
        (i - 1) as f64 * dt + dt
    }
}

impl RoadTable {
    fn new(road: &RoadInput, steps: usize, dt: f64) -> Self {
        let nr = road.channels();
        let points = 2 * steps + 1;
        let mut table = vec![0.0; 2 * points * nr];
        for (k, point) in table.chunks_exact_mut(2 * nr.max(1)).enumerate() {
            let (heights, rates) = point.split_at_mut(nr);
            road.sample(point_time(k, dt), heights, rates);
        }
        RoadTable {
            points: table,
            narrow: OnceLock::new(),
        }
    }

    /// The points in T (f64's own, f32's converted once), or `None` for another type.
    fn points_in<T: Real>(&self) -> Option<&[T]> {
        let wide: &dyn std::any::Any = &self.points;
        if let Some(p) = wide.downcast_ref::<Vec<T>>() {
            return Some(p);
        }
        let narrow: &dyn std::any::Any = self
            .narrow
            .get_or_init(|| self.points.iter().map(|&v| v as f32).collect());
        narrow.downcast_ref::<Vec<T>>().map(Vec::as_slice)
    }
}

/// A study's selection and options, checked for the batched kernel and turned into probes.
#[derive(Debug)]
pub struct Plan<'m> {
    model: &'m Model,
    options: Options,
    /// The selection's step (the filter's, and the one lift-off times and the VDV are counted in).
    metric_dt: f64,
    values: Vec<usize>,
    accelerations: Vec<usize>,
    suspension: bool,
    comfort: Option<(usize, Filter)>,
    force: bool,
    tyres: Vec<usize>,
    picks: Vec<Pick>,
    road_table: OnceLock<Option<(RoadInput, RoadTable)>>,
}

/// The floating-point type a batch runs in: `f64`, or `f32` for twice the lanes per vector instruction
/// (see [`Plan::run_lanes_in`] for what it costs in accuracy).
pub trait Real:
    Copy
    + PartialOrd
    + std::fmt::Debug
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::AddAssign
    + Send
    + Sync
    + 'static
    + sealed::Sealed
{
    /// Zero.
    const ZERO: Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// Whether the type is narrower than f64, the scalar path's: its running sums are then folded into
    /// f64 every [`FOLD`] samples, and a statistic that is not finite hands the run back (it may be
    /// finite in f64).
    const NARROW: bool;
    /// Whether the state's step rows are packed as their difference from the identity, the state
    /// added back: in f32 a coefficient near 1 would round away most of the step's small part.
    const INCREMENT: bool;
    /// The nearest value of the type.
    fn of(v: f64) -> Self;
    /// The value as an f64 (exact).
    fn get(self) -> f64;
    /// a * b + c, fused.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// The absolute value.
    fn abs(self) -> Self;
    /// The larger of the two (either, for a NaN: a NaN lane is caught by the finiteness check).
    ///
    /// f64 takes `f64::max`, as the scalar reducer does (it can differ from a compare and select only
    /// in the sign of a zero tie and for a NaN); f32 a compare and select, which the compiler turns
    /// into a masked store of the lanes that changed. In paired runs of `examples/sweep_kernel` each
    /// form was the faster for its type (f64 3.39e7-3.50e7 run-steps/s against 3.18e7-3.20e7 with the
    /// select; f32 6.03e7-6.30e7 against 5.41e7-5.64e7 with `f32::max`).
    fn max(self, b: Self) -> Self;
    /// The smaller of the two (as [`Real::max`]).
    fn min(self, b: Self) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn is_finite(self) -> bool;
}

mod sealed {
    /// Only f32 and f64 are [`super::Real`].
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// [`Real`] for a float type: `$of` converts from f64, `$max` and `$min` are its running max and min
/// (see [`Real::max`]).
macro_rules! real {
    ($t:ident, narrow: $narrow:expr, of: $of:expr, max: $max:expr, min: $min:expr) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const INFINITY: Self = $t::INFINITY;
            const NARROW: bool = $narrow;
            const INCREMENT: bool = $narrow;
            #[inline(always)]
            fn of(v: f64) -> Self {
                ($of)(v)
            }
            #[inline(always)]
            fn get(self) -> f64 {
                f64::from(self)
            }
            #[inline(always)]
            fn mul_add(self, b: Self, c: Self) -> Self {
                $t::mul_add(self, b, c)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                $t::abs(self)
            }
            #[inline(always)]
            fn max(self, b: Self) -> Self {
                ($max)(self, b)
            }
            #[inline(always)]
            fn min(self, b: Self) -> Self {
                ($min)(self, b)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
        }
    };
}

real!(f64, narrow: false, of: |v: f64| v, max: f64::max, min: f64::min);
real!(
    f32,
    narrow: true,
    of: |v: f64| v as f32,
    max: |a: f32, b: f32| if a > b { a } else { b },
    min: |a: f32, b: f32| if a < b { a } else { b }
);

/// The samples a narrow [`Real`]'s running sums take before they are folded into f64: few enough
/// that their rounding stays at f32's precision of a sum of 64 terms (about 4e-6 relative at worst).
const FOLD: usize = 64;

/// Adds the lanes' running sums `sums` into `into` (f64) and zeroes them.
#[inline(always)]
fn fold<T: Real, const L: usize>(sums: &mut [T; L], into: &mut [f64; L]) {
    for l in 0..L {
        into[l] += sums[l].get();
        sums[l] = T::ZERO;
    }
}

/// Fused a * b + c where the machine has FMA, else a * b + c.
#[inline(always)]
fn fma<T: Real>(a: T, b: T, c: T) -> T {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

/// One entry of z (or of a matrix) for every lane, aligned to a cache line: a vector load of it never
/// straddles two lines (`Vec` alone aligns to 16 bytes, which splits every other AVX2 load of a row).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
struct Lanes<T, const L: usize>([T; L]);

impl<T, const L: usize> std::ops::Deref for Lanes<T, L> {
    type Target = [T; L];
    #[inline(always)]
    fn deref(&self) -> &[T; L] {
        &self.0
    }
}

impl<T, const L: usize> std::ops::DerefMut for Lanes<T, L> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T; L] {
        &mut self.0
    }
}

/// The most rows a block of [`Rows`] computes together when the lanes' coefficients differ, with
/// entries of two registers (the cap [`block_limit`] takes for them; rows are then spread evenly over
/// the blocks they need): one chain
/// of fused multiply-adds per row and lane vector, enough independent chains to cover the FMA latency,
/// few enough to stay in registers (the coefficients are memory operands): with 8 lanes, 7 rows' 14
/// accumulators and z's column (2) take the sixteen AVX2 registers, 8 rows' 16 spilled. Measured: a `qov sweep` of 10 000
/// runs of distinct parameters (every batch per lane) ran at 3.4e7-3.7e7 run-steps/s with 8 rows,
/// 3.9e7-4.2e7 with 7 and 3.9e7-4.0e7 with 6 (four paired rounds, session 7, before the even spread).
const BLOCK: usize = 7;

/// The most rows a block computes together when every lane has the same coefficients, with entries of
/// two registers (the cap [`block_limit`] takes for them): each coefficient
/// is broadcast into a register of its own, so with 8 lanes (two AVX2 registers) the 6 rows' 12
/// accumulators, the column of z (2) and the broadcast coefficient (1) fit in the sixteen registers.
/// Chosen by that count, not by a measurement of 5, 6 and 7 against each other.
const BLOCK_UNIFORM: usize = 6;

/// The AVX2 registers (32 bytes each) one entry of `L` lanes of `T` takes.
fn vectors<T, const L: usize>() -> usize {
    (L * std::mem::size_of::<T>()).div_ceil(32)
}

/// The most rows a block of [`Rows`] takes with `L` lanes of `T`: its rows' accumulators, z's column
/// and (for shared coefficients) the broadcast coefficient in the sixteen AVX2 registers, as [`BLOCK`]
/// and [`BLOCK_UNIFORM`] are for entries of two registers ([`LANES`] of f64, [`LANES_F32`] of f32);
/// with four (32 f32 lanes), 3 rows with per-lane coefficients, 2 with shared ones. (32 f32 lanes,
/// measured: 13% fewer instructions per run-step on shared setups, but no faster than 16 through
/// `qov sweep`, and slower on per-lane ones, whose coefficients then outgrow the L1 cache.)
fn block_limit<T, const L: usize>(uniform: bool) -> usize {
    let v = vectors::<T, L>();
    let free = 16usize.saturating_sub(v + usize::from(uniform));
    (free / v).clamp(1, if uniform { BLOCK_UNIFORM } else { BLOCK })
}

/// The instructions of one block call of [`Rows`] beside its runs' and columns' (the call, the
/// accumulators' set-up and stores, the dispatch), counted in the compiled block (about 40). The packing
/// merges rows into a block, and bridges gaps between column runs, when that costs fewer instructions:
/// a proxy of the kernel's time, which follows its vector instructions more than its integer ones (see
/// the README's Batched sweeps). The quarter-7dof sweep's count (`benches/instructions.sh`) did not move
/// with this between 40 and 100.
const BLOCK_CALL: usize = 40;

/// The instructions of one run of consecutive columns of a block beside its columns': the run's bounds
/// checks and the set-up, odd column and end of its loop. Chosen by the quarter-7dof sweep's callgrind
/// count: 12 gave 3 245 instructions per 8-lane step, 30 and 60 gave 3 222 (before the copy rows).
const BLOCK_RUN: usize = 30;

/// The instructions of one column of a block beside its loads and multiply-adds: the loop control, which
/// the compiled loop shares between the two columns it takes per turn.
const BLOCK_COLUMN: usize = 2;

/// The instructions one column of a block of `size` rows costs with `L` lanes of `T` (in AVX2 vectors of 32 bytes): its z
/// vectors' loads and, per row, a multiply-add per vector and, for shared coefficients, the
/// coefficient's broadcast.
fn column_cost<T, const L: usize>(size: usize, uniform: bool) -> usize {
    let vectors = vectors::<T, L>();
    BLOCK_COLUMN + vectors + size * (vectors + usize::from(uniform))
}

/// The instructions of a block of `size` rows over `cols` columns in `runs` runs (see [`column_cost`]).
fn block_cost<T, const L: usize>(size: usize, cols: usize, runs: usize, uniform: bool) -> usize {
    BLOCK_CALL + runs * BLOCK_RUN + cols * column_cost::<T, L>(size, uniform)
}

/// The columns of `pattern` (a block's union of nonzero columns) as runs of consecutive columns
/// (first, count): the maximal runs of nonzero columns, joined across a gap of zero columns when the
/// gap's multiply-adds cost fewer instructions than another run.
fn column_runs<T, const L: usize>(
    pattern: &[bool],
    size: usize,
    uniform: bool,
) -> Vec<(usize, usize)> {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for c in (0..pattern.len()).filter(|&c| pattern[c]) {
        match runs.last_mut() {
            Some((first, count))
                if (c - (*first + *count)) * column_cost::<T, L>(size, uniform) < BLOCK_RUN =>
            {
                *count = c + 1 - *first;
            }
            _ => runs.push((c, 1)),
        }
    }
    runs
}

/// The cost of a block of `size` rows over the nonzero columns `pattern` (see [`column_runs`]).
fn pattern_cost<T, const L: usize>(pattern: &[bool], size: usize, uniform: bool) -> usize {
    let runs = column_runs::<T, L>(pattern, size, uniform);
    let cols = runs.iter().map(|&(_, n)| n).sum();
    block_cost::<T, L>(size, cols, runs.len(), uniform)
}

/// One block of [`Rows`]: `size` rows from `row`, over the column runs `runs` (a range of
/// [`Rows::runs`]), its coefficients from `coef` in `coefs` (or `uniform`): the block's row count of
/// them per column, the runs' columns in order. Or, for a row that is z's column `copy` (one
/// coefficient, 1 in every lane, as a controller's velocity sensor is), a copy of that column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Block {
    row: usize,
    size: usize,
    runs: (usize, usize),
    coef: usize,
    copy: Option<usize>,
}

/// `kernel::<L, B>(args)` with the constant B equal to the block size `size`: one of `sizes`, else
/// `largest` (no block is larger).
macro_rules! by_size {
    ($size:expr, [$($n:literal),*], $largest:expr, $kernel:ident $args:tt) => {
        match $size {
            $($n => $kernel::<T, L, $n> $args,)*
            _ => $kernel::<T, L, $largest> $args,
        }
    };
}

/// The rows of a per-lane matrix over z, in blocks of consecutive rows (at most [`block_limit`], grown
/// while the rows share their columns, spread evenly over the blocks needed), each over runs of
/// consecutive columns that cover the columns nonzero in some row of the block and some lane (a short
/// gap of zeros inside a run is multiplied, not skipped): no column indices, so a column costs its
/// loads and multiply-adds and little else. When every lane's matrix is the same (the lanes of one parameter set), one coefficient per entry instead of one per
/// lane: one load per coefficient and row for all the lanes, instead of two.
#[derive(Debug, Clone)]
struct Rows<T, const L: usize> {
    rows: usize,
    blocks: Vec<Block>,
    /// Every block's column runs, (first column, count).
    runs: Vec<(usize, usize)>,
    coefs: Vec<Lanes<T, L>>,
    /// The coefficients when every lane has the same matrix (then `coefs` is empty).
    uniform: Option<Vec<T>>,
    /// Whether the coefficients are the matrices less [I 0], row r's product starting from z's entry r
    /// ([`Rows::pack_state`]).
    increment: bool,
    /// The multiply-adds per lane the rows need: their entries nonzero in some lane (the zeros a block
    /// multiplies, and the copies, not counted).
    fmas: usize,
}

impl<T: Real, const L: usize> Rows<T, L> {
    /// Packs lane l's matrix `lanes[l]` (all of the same shape) lane-wise.
    fn pack(lanes: [&DMatrix<f64>; L]) -> Self {
        Self::pack_as(lanes, false)
    }

    /// Whether every lane has the same matrix (the same one, as a batch of one parameter set has).
    fn same(lanes: &[&DMatrix<f64>; L]) -> bool {
        lanes
            .iter()
            .all(|m| std::ptr::eq(*m, lanes[0]) || *m == lanes[0])
    }

    /// [`Rows::pack`] of a state's step rows (row r's entry r is the state's step from itself), in a
    /// type that asks for it ([`Real::INCREMENT`]) as their difference from [I 0], each row's product
    /// then starting from z's entry of the row instead of from zero: the same product, but a coefficient
    /// near 1 keeps its small part in f32.
    fn pack_state(lanes: [&DMatrix<f64>; L]) -> Self {
        if !T::INCREMENT {
            return Self::pack(lanes);
        }
        debug_assert!(
            lanes.iter().all(|m| m.nrows() <= m.ncols()),
            "a state's step rows have at least as many columns as rows"
        );
        Self::pack_as(lanes, true)
    }

    /// [`Rows::pack`], with `increment` of the matrices less [I 0] (subtracted as the entries are read,
    /// as [`Pairs::pack`] does).
    fn pack_as(lanes: [&DMatrix<f64>; L], increment: bool) -> Self {
        let entry = |m: &DMatrix<f64>, r: usize, c: usize| {
            let v = m[(r, c)];
            if increment && r == c { v - 1.0 } else { v }
        };
        let same = Self::same(&lanes);
        let (rows, width) = lanes[0].shape();
        let limit = block_limit::<T, L>(same);
        let distinct = if same { &lanes[..1] } else { &lanes[..] };
        // Each row's columns nonzero in some lane.
        let patterns: Vec<Vec<bool>> = (0..rows)
            .map(|r| {
                (0..width)
                    .map(|c| distinct.iter().any(|m| entry(m, r, c) != 0.0))
                    .collect()
            })
            .collect();
        let count = |p: &[bool]| p.iter().filter(|&&b| b).count();
        // The column a row copies: its only nonzero, 1 in every lane.
        let copies: Vec<Option<usize>> = (0..rows)
            .map(|r| {
                let p = &patterns[r];
                let c = p.iter().position(|&b| b)?;
                (!increment && count(p) == 1 && distinct.iter().all(|m| m[(r, c)] == 1.0))
                    .then_some(c)
            })
            .collect();
        let mut out = Rows {
            rows,
            blocks: Vec::new(),
            runs: Vec::new(),
            coefs: Vec::new(),
            uniform: same.then(Vec::new),
            increment,
            fmas: 0,
        };
        let mut r0 = 0;
        while r0 < rows {
            if let Some(c) = copies[r0] {
                out.blocks.push(Block {
                    row: r0,
                    size: 1,
                    runs: (out.runs.len(), out.runs.len()),
                    coef: 0,
                    copy: Some(c),
                });
                r0 += 1;
                continue;
            }
            // Grow the block while a row shares enough of its columns: the block with the row (every
            // row of a block runs over all of the block's columns) must cost fewer instructions than
            // the two apart.
            let mut union = patterns[r0].clone();
            let mut size = 1;
            // At most `limit` rows, and rows spread evenly over the blocks that many rows need (14 rows
            // of at most 6 as 5, 5 and 4, not 6, 6 and 2, whose two rows' 4 accumulators would wait on
            // their multiply-adds' latency instead of filling the FMA units).
            let left = rows - r0;
            let even = left.div_ceil(left.div_ceil(limit));
            while r0 + size < rows && size < even && copies[r0 + size].is_none() {
                let next = &patterns[r0 + size];
                let merged: Vec<bool> = union.iter().zip(next).map(|(a, b)| *a || *b).collect();
                if pattern_cost::<T, L>(&merged, size + 1, same)
                    >= pattern_cost::<T, L>(&union, size, same)
                        + pattern_cost::<T, L>(next, 1, same)
                {
                    break;
                }
                union = merged;
                size += 1;
            }
            let first_run = out.runs.len();
            let coef = out.uniform.as_ref().map_or(out.coefs.len(), Vec::len);
            for (first, n) in column_runs::<T, L>(&union, size, same) {
                out.runs.push((first, n));
                for c in first..first + n {
                    for r in r0..r0 + size {
                        match &mut out.uniform {
                            Some(u) => u.push(T::of(entry(lanes[0], r, c))),
                            None => out
                                .coefs
                                .push(Lanes(std::array::from_fn(|l| T::of(entry(lanes[l], r, c))))),
                        }
                    }
                }
            }
            out.fmas += patterns[r0..r0 + size]
                .iter()
                .map(|p| count(p))
                .sum::<usize>();
            out.blocks.push(Block {
                row: r0,
                size,
                runs: (first_run, out.runs.len()),
                coef,
                copy: None,
            });
            r0 += size;
        }
        out
    }

    fn len(&self) -> usize {
        self.rows
    }

    /// The column of z each row copies, when every row is a copy (as a quarter car's velocity
    /// sensors are): then z's entries can be read in place of the product.
    fn copied_columns(&self) -> Option<Vec<usize>> {
        if self.blocks.len() != self.rows {
            return None;
        }
        self.blocks.iter().map(|b| b.copy).collect()
    }

    /// Multiply-adds per lane of one [`Rows::apply`] that its nonzero entries need.
    fn fmas(&self) -> usize {
        self.fmas
    }

    /// Every row times z into `out` (at least as long as the rows); packed less the identity
    /// ([`Rows::pack_state`]), plus z's entry of the row.
    #[inline(always)]
    fn apply(&self, z: &[Lanes<T, L>], out: &mut [Lanes<T, L>]) {
        self.apply_from(z, self.increment.then_some(z), out);
    }

    /// Every row times z plus `init`'s entry of the row (when given and `T` packs increments, see
    /// [`start`]) into `out`.
    #[inline(always)]
    fn apply_from(&self, z: &[Lanes<T, L>], init: Option<&[Lanes<T, L>]>, out: &mut [Lanes<T, L>]) {
        for b in &self.blocks {
            if let Some(c) = b.copy {
                out[b.row] = z[c];
                continue;
            }
            let runs = &self.runs[b.runs.0..b.runs.1];
            let out = &mut out[b.row..b.row + b.size];
            let init = init.and_then(|i| i.get(b.row..b.row + b.size));
            if let Some(u) = &self.uniform {
                let coefs = &u[b.coef..];
                by_size!(
                    b.size,
                    [1, 2, 3, 4, 5],
                    BLOCK_UNIFORM,
                    block_uniform(runs, coefs, z, init, out)
                );
                continue;
            }
            let coefs = &self.coefs[b.coef..];
            by_size!(
                b.size,
                [1, 2, 3, 4, 5, 6],
                BLOCK,
                block(runs, coefs, z, init, out)
            );
        }
    }
}

/// Writes `values` into z's entries `z` (as many as both have), broadcast to every lane.
#[inline(always)]
fn broadcast<T: Real, const L: usize>(z: &mut [Lanes<T, L>], values: &[T]) {
    for (c, &v) in z.iter_mut().zip(values) {
        *c = Lanes([v; L]);
    }
}

/// The columns of the runs `runs` of z with their `B` coefficients each (from the start of `coefs`):
/// `column(coefficients, z's column)` for each, in order.
#[inline(always)]
fn for_columns<'a, V: 'a, C, const B: usize>(
    runs: &[(usize, usize)],
    coefs: &'a [C],
    z: &'a [V],
    mut column: impl FnMut(&'a [C; B], &'a V),
) {
    let mut coefs = coefs;
    for &(first, count) in runs {
        let (Some(zs), Some((cs, rest))) = (
            z.get(first..first + count),
            coefs.split_at_checked(count * B),
        ) else {
            return;
        };
        coefs = rest;
        for (c, v) in cs.chunks_exact(B).zip(zs) {
            if let Ok(c) = <&[C; B]>::try_from(c) {
                column(c, v);
            }
        }
    }
}

/// The accumulators of a block of B rows: `init`'s B entries (only in a type that packs increments,
/// [`Rows::pack_state`]), else zero.
#[inline(always)]
fn start<T: Real, const L: usize, const B: usize>(init: Option<&[Lanes<T, L>]>) -> [[T; L]; B] {
    match init {
        Some(z) if T::INCREMENT && z.len() >= B => std::array::from_fn(|b| z[b].0),
        _ => [[T::ZERO; L]; B],
    }
}

/// One block of B rows times z (plus `init`, when given): `coefs` holds B coefficients per column of
/// `runs`. Not inlined: on its own the compiler keeps the B x L accumulators in registers, one vector
/// load of z and B vector FMAs per column (inlined into the step loop it was measured to shuffle lanes
/// instead).
#[inline(never)]
fn block<T: Real, const L: usize, const B: usize>(
    runs: &[(usize, usize)],
    coefs: &[Lanes<T, L>],
    z: &[Lanes<T, L>],
    init: Option<&[Lanes<T, L>]>,
    out: &mut [Lanes<T, L>],
) {
    let mut acc = start::<T, L, B>(init);
    for_columns::<_, _, B>(runs, coefs, z, |c, v| {
        for b in 0..B {
            for l in 0..L {
                acc[b][l] = fma(c[b][l], v[l], acc[b][l]);
            }
        }
    });
    // One length check for the block (its B rows), not one per row.
    if let Some(out) = out.first_chunk_mut::<B>() {
        for (o, a) in out.iter_mut().zip(acc) {
            o.0 = a;
        }
    }
}

/// [`block`] with one coefficient for every lane (broadcast).
#[inline(never)]
fn block_uniform<T: Real, const L: usize, const B: usize>(
    runs: &[(usize, usize)],
    coefs: &[T],
    z: &[Lanes<T, L>],
    init: Option<&[Lanes<T, L>]>,
    out: &mut [Lanes<T, L>],
) {
    let mut acc = start::<T, L, B>(init);
    for_columns::<_, _, B>(runs, coefs, z, |c, v| {
        for b in 0..B {
            for l in 0..L {
                acc[b][l] = fma(c[b], v[l], acc[b][l]);
            }
        }
    });
    // One length check for the block (its B rows), not one per row.
    if let Some(out) = out.first_chunk_mut::<B>() {
        for (o, a) in out.iter_mut().zip(acc) {
            o.0 = a;
        }
    }
}

/// Rows over z in 2x2 diagonal blocks: row r reads its block's two columns (2k, 2k + 1 for k = r / 2; a
/// last 1x1 block for an odd count) and the `tail` columns (at most [`PAIRS_TAIL`]) that follow the `n`
/// blocked ones (the ISO 2631 filter's state rows over its state, previous and new input). Coefficients are per lane, so a
/// vector of them is a memory operand of its multiply-add (no broadcast), and the columns are implied
/// (no index loads): this is the filter's step in about half the instructions of [`Rows`] blocks.
#[derive(Debug, Clone)]
struct Pairs<T, const L: usize> {
    n: usize,
    tail: usize,

    /// Per row: its two block coefficients, then its `tail` coefficients.
    coefs: Vec<Lanes<T, L>>,
}

/// The longest tail [`Pairs`] takes: its unrolled forms' (a longer one packs as [`Rows`]).
const PAIRS_TAIL: usize = 3;

/// Whether entry (r, c) of an n x n matrix lies in its 2x2 diagonal block.
fn in_block(r: usize, c: usize) -> bool {
    r / 2 == c / 2
}

impl<T: Real, const L: usize> Pairs<T, L> {
    /// Packs the first `n` rows of the lanes' matrices (columns: n blocked, then `tail`), or `None` when
    /// a lane has an entry outside the 2x2 diagonal blocks or the tail is longer than [`PAIRS_TAIL`]. The
    /// rows are a state's step (row r's entry r is the state's step from itself): in a type that asks
    /// for it ([`Real::INCREMENT`]) they are packed less the identity, as [`Rows::pack_state`].
    fn pack(lanes: [&DMatrix<f64>; L], n: usize, tail: usize) -> Option<Self> {
        if n == 0
            || tail > PAIRS_TAIL
            || lanes.iter().any(|m| m.nrows() < n || m.ncols() != n + tail)
        {
            return None;
        }
        for m in lanes {
            for r in 0..n {
                for c in 0..n {
                    if !in_block(r, c) && m[(r, c)] != 0.0 {
                        return None;
                    }
                }
            }
        }
        let mut coefs = Vec::with_capacity(n * (2 + tail));
        let entry = |l: usize, r: usize, c: usize| {
            let v = lanes[l][(r, c)];
            T::of(if T::INCREMENT && r == c { v - 1.0 } else { v })
        };
        for r in 0..n {
            let k = r & !1;
            let other = (k + 1).min(n - 1);
            coefs.push(Lanes(std::array::from_fn(|l| entry(l, r, k))));
            coefs.push(Lanes(std::array::from_fn(|l| {
                if other == k {
                    T::ZERO
                } else {
                    entry(l, r, other)
                }
            })));
            for t in 0..tail {
                coefs.push(Lanes(std::array::from_fn(|l| entry(l, r, n + t))));
            }
        }
        Some(Pairs { n, tail, coefs })
    }

    /// Multiply-adds per lane of one [`Pairs::apply`].
    fn fmas(&self) -> usize {
        self.coefs.len()
    }

    /// The rows times z into `out`.
    #[inline(always)]
    fn apply(&self, z: &[Lanes<T, L>], out: &mut [Lanes<T, L>]) {
        let (n, coefs) = (self.n, &self.coefs[..]);
        match self.tail {
            0 => pairs::<T, L, 2>(coefs, z, n, out),
            1 => pairs::<T, L, 3>(coefs, z, n, out),
            2 => pairs::<T, L, 4>(coefs, z, n, out),
            _ => pairs::<T, L, { 2 + PAIRS_TAIL }>(coefs, z, n, out),
        }
    }
}

/// [`Pairs::apply`] with W = 2 + the tail's length coefficients per row, unrolled, a block's two rows
/// per turn (they read the same two columns; the tail's columns are the same for every row); with
/// `T` packing increments ([`Real::INCREMENT`]), each row's own column of z added.
#[inline(never)]
fn pairs<T: Real, const L: usize, const W: usize>(
    coefs: &[Lanes<T, L>],
    z: &[Lanes<T, L>],
    n: usize,
    out: &mut [Lanes<T, L>],
) {
    let Some(tail) = z.get(n..n + (W - 2)) else {
        return;
    };
    // A function, not a closure: the closure was not inlined in f32.
    #[inline(always)]
    fn row<T: Real, const L: usize, const W: usize>(
        tail: &[Lanes<T, L>],
        c: &[Lanes<T, L>; W],
        q0: &Lanes<T, L>,
        q1: &Lanes<T, L>,
        own: &Lanes<T, L>,
    ) -> [T; L] {
        let mut acc = [T::ZERO; L];
        if T::INCREMENT {
            for l in 0..L {
                acc[l] = fma(c[0][l], q0[l], fma(c[1][l], q1[l], own[l]));
            }
        } else {
            for l in 0..L {
                acc[l] = fma(c[0][l], q0[l], c[1][l] * q1[l]);
            }
        }
        for a in 2..W {
            let v = &tail[a - 2];
            for l in 0..L {
                acc[l] = fma(c[a][l], v[l], acc[l]);
            }
        }
        acc
    }
    let (rows, _) = coefs.as_chunks::<W>();
    let n = n.min(rows.len()).min(out.len());
    let (blocks, last) = rows[..n].as_chunks::<2>();
    let (outs, last_out) = out[..n].as_chunks_mut::<2>();
    let (columns, last_column) = z[..n].as_chunks::<2>();
    for ((c, o), q) in blocks.iter().zip(outs).zip(columns) {
        o[0].0 = row(tail, &c[0], &q[0], &q[1], &q[0]);
        o[1].0 = row(tail, &c[1], &q[0], &q[1], &q[1]);
    }
    // The last 1x1 block of an odd count: its second coefficient is zero.
    if let ([c], [o], [q]) = (last, last_out, last_column) {
        o.0 = row(tail, c, q, q, q);
    }
}

/// The ISO 2631 filter's state rows in a batch: in 2x2 blocks where its realisation has them, else as
/// [`Rows`]; less the identity when `T` asks for it ([`Real::INCREMENT`]).
#[derive(Debug, Clone)]
enum FilterState<T, const L: usize> {
    Pairs(Pairs<T, L>),
    Rows(Rows<T, L>),
}

/// The ISO 2631 filter's step in a batch: its state rows and its output row.
#[derive(Debug, Clone)]
struct FilterRows<T, const L: usize> {
    order: usize,
    state: FilterState<T, L>,
    output: Rows<T, L>,
}

impl<T: Real, const L: usize> FilterRows<T, L> {
    fn pack(f: &Filter) -> Self {
        let m = f.order;
        let state = match Pairs::pack([&f.step; L], m, 2) {
            Some(p) => FilterState::Pairs(p),
            None => FilterState::Rows(Rows::pack_state([&f.step.rows(0, m).into_owned(); L])),
        };
        FilterRows {
            order: m,
            state,
            output: Rows::pack([&f.step.rows(m, 1).into_owned(); L]),
        }
    }

    /// Multiply-adds per lane of one [`FilterRows::apply`].
    fn fmas(&self) -> usize {
        self.output.fmas()
            + match &self.state {
                FilterState::Pairs(p) => p.fmas(),
                FilterState::Rows(r) => r.fmas(),
            }
    }

    /// The filter's new state and output (rows 0..m, then m) from its z.
    #[inline(always)]
    fn apply(&self, z: &[Lanes<T, L>], out: &mut [Lanes<T, L>]) {
        let (states, rest) = out.split_at_mut(self.order.min(out.len()));
        match &self.state {
            FilterState::Pairs(p) => p.apply(z, states),
            FilterState::Rows(r) => r.apply(z, states),
        }
        self.output.apply(z, rest);
    }
}

/// The column layout of z: x, u, the roads and road velocities at the sample, then the step's later
/// road samples (ZOH: the roads at the end; RK4: roads and velocities at the middle, then at the end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Layout {
    n: usize,
    nu: usize,
    nr: usize,
    rk4: bool,
}

impl Layout {
    fn u(&self) -> usize {
        self.n
    }
    fn w(&self) -> usize {
        self.n + self.nu
    }
    fn rate(&self) -> usize {
        self.n + self.nu + self.nr
    }
    fn extra(&self) -> usize {
        self.n + self.nu + 2 * self.nr
    }
    fn width(&self) -> usize {
        self.extra() + if self.rk4 { 4 } else { 1 } * self.nr
    }
}

/// A lane's step matrix over z.
fn step_matrix(numeric: &NumericSystem, lay: Layout, dt: f64) -> (DMatrix<f64>, f64) {
    let (n, nr) = (lay.n, lay.nr);
    let mut s = DMatrix::zeros(n, lay.width());
    let mut put = |col: usize, m: &DMatrix<f64>| {
        if m.ncols() > 0 {
            s.view_mut((0, col), (n, m.ncols())).copy_from(m);
        }
    };
    if lay.rk4 {
        let r = Rk4Step::new(numeric, dt);
        put(0, &r.p);
        put(lay.u(), &r.controls);
        put(lay.w(), &r.roads[0]);
        put(lay.rate(), &r.road_rates[0]);
        put(lay.extra(), &r.roads[1]);
        put(lay.extra() + nr, &r.road_rates[1]);
        put(lay.extra() + 2 * nr, &r.roads[2]);
        put(lay.extra() + 3 * nr, &r.road_rates[2]);
        (s, r.spectral_radius_bound)
    } else {
        let h = HoldStep::new(numeric, dt);
        put(0, &h.phi);
        put(lay.u(), &h.controls);
        put(lay.w(), &h.road0);
        put(lay.extra(), &h.road1);
        (s, 0.0)
    }
}

/// The per-lane law: force = sky_weight * skyhook + ground_weight * groundhook, then the limits.
#[derive(Debug, Clone, Copy)]
struct Gains {
    sky_gain: f64,
    ground_gain: f64,
    sky_weight: f64,
    ground_weight: f64,
    paper: bool,
    semi_active: bool,
    max_force: f64,
}

impl Gains {
    fn of(s: &Suspension) -> Self {
        let (sky_gain, ground_gain, sky_weight, ground_weight, variant) = match *s.law() {
            Law::Passive => (0.0, 0.0, 0.0, 0.0, SkyhookVariant::Classical),
            Law::Skyhook { gain, variant } => (gain, 0.0, 1.0, 0.0, variant),
            Law::Groundhook { gain } => (0.0, gain, 0.0, 1.0, SkyhookVariant::Classical),
            Law::Hybrid {
                sky_gain,
                ground_gain,
                alpha,
                variant,
            } => (sky_gain, ground_gain, alpha, 1.0 - alpha, variant),
        };
        Gains {
            sky_gain,
            ground_gain,
            sky_weight,
            ground_weight,
            paper: variant == SkyhookVariant::Paper,
            semi_active: s.limits().semi_active,
            max_force: s.limits().max_force.unwrap_or(f64::INFINITY),
        }
    }
}

/// A measurement as a row over z.
fn measurement_row(m: &Measurement, lay: Layout, row: &mut [f64]) {
    for &(i, c) in &m.states {
        row[i] += c;
    }
    for &(r, c) in &m.roads {
        if r < lay.nr {
            row[lay.rate() + r] += c;
        }
    }
}

/// The controller's measurements as rows over z: body then wheel velocity, per actuator.
fn sensor_matrix(controller: &Suspension, lay: Layout) -> DMatrix<f64> {
    let width = lay.width();
    let mut m = DMatrix::zeros(2 * lay.nu, width);
    for (a, s) in controller.sensors().iter().enumerate() {
        let mut body = vec![0.0; width];
        let mut wheel = vec![0.0; width];
        measurement_row(&s.body_velocity, lay, &mut body);
        measurement_row(&s.wheel_velocity, lay, &mut wheel);
        for c in 0..width {
            m[(2 * a, c)] = body[c];
            m[(2 * a + 1, c)] = wheel[c];
        }
    }
    m
}

/// The multiply-adds per lane and step that the batched kernel's matrices need: their entries nonzero
/// in some lane (the packed blocks also multiply some zeros, which are not counted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepWork {
    /// The affine step: the state's rows times [x, u, roads].
    pub step: usize,
    /// The metrics' probes.
    pub probes: usize,
    /// The controller's velocity measurements (0 for a passive run).
    pub sensors: usize,
    /// The ISO 2631 Wk filter's step and output (0 without comfort metrics).
    pub filter: usize,
    /// The state's size.
    pub states: usize,
    /// The width of z (state, controls, road samples).
    pub width: usize,
}

/// Running statistics of one probe, per lane.
#[derive(Debug, Clone, Copy)]
struct Stats<T, const L: usize> {
    max: [T; L],
    min: [T; L],
    peak: [T; L],
    sum_sq: [T; L],
}

impl<T: Real, const L: usize> Stats<T, L> {
    fn new() -> Self {
        Stats {
            max: [-T::INFINITY; L],
            min: [T::INFINITY; L],
            peak: [T::ZERO; L],
            sum_sq: [T::ZERO; L],
        }
    }

    /// The statistics in f64 (exact).
    fn widen(&self) -> Stats<f64, L> {
        Stats {
            max: self.max.map(T::get),
            min: self.min.map(T::get),
            peak: self.peak.map(T::get),
            sum_sq: self.sum_sq.map(T::get),
        }
    }
}

impl<'m> Plan<'m> {
    /// Checks that every metric of `selection` has a batched form (see the module documentation) and
    /// prepares its probes, for runs of `model` with `options`.
    pub fn new(
        model: &'m Model,
        selection: &Selection,
        options: Options,
    ) -> Result<Self, Unsupported> {
        let defaults = model.default_values();
        let mut plan = Plan {
            model,
            options,
            metric_dt: selection.dt(),
            values: Vec::new(),
            accelerations: Vec::new(),
            suspension: false,
            comfort: None,
            force: false,
            tyres: Vec::new(),
            picks: Vec::with_capacity(selection.len()),
            road_table: OnceLock::new(),
        };
        let index = |list: &mut Vec<usize>, v: usize| match list.iter().position(|&o| o == v) {
            Some(k) => k,
            None => {
                list.push(v);
                list.len() - 1
            }
        };
        for (name, q) in selection.names().zip(selection.quantities()) {
            let unsupported = |reason| Unsupported {
                metric: name.to_string(),
                reason,
            };
            let pick = match q {
                Quantity::Output {
                    statistic: Statistic::Overshoot | Statistic::SettlingTime,
                    ..
                } => {
                    return Err(unsupported(
                        "overshoot and settling time need the run's static response and, for outputs \
                         other than lengths, a data-dependent record of peaks",
                    ));
                }
                Quantity::Output { output, statistic }
                    if matches!(
                        statistic,
                        Statistic::PeakAcceleration | Statistic::RmsAcceleration
                    ) =>
                {
                    let measure = &model.outputs[output].measure;
                    if study::acceleration_terms(model, &defaults, measure).is_some() {
                        Pick::Acceleration(index(&mut plan.accelerations, output), statistic)
                    } else {
                        Pick::Undefined
                    }
                }
                Quantity::Output { output, statistic } => {
                    Pick::Value(index(&mut plan.values, output), statistic)
                }
                Quantity::Suspension(s) => {
                    plan.suspension = true;
                    Pick::Suspension(s)
                }
                Quantity::Comfort(ComfortStatistic::Mtvv) => {
                    return Err(unsupported(
                        "the MTVV keeps a one-second window of weighted samples per run",
                    ));
                }
                Quantity::Comfort(s) => match (selection.filter(), selection.comfort_dof()) {
                    (Some(f), Some(dof)) => {
                        plan.comfort = Some((dof, Filter::new(f)));
                        Pick::Comfort(s)
                    }
                    _ => Pick::Undefined,
                },
                Quantity::MaxForce => {
                    plan.force = true;
                    Pick::Force
                }
                Quantity::Tyre { element, statistic } => {
                    Pick::Tyre(index(&mut plan.tyres, element), statistic)
                }
            };
            plan.picks.push(pick);
        }
        Ok(plan)
    }

    /// The options the runs are simulated with.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// The multiply-adds per lane and step the kernel does for `run` (its own pattern, one lane).
    pub fn work(&self, run: &Run<'_>) -> StepWork {
        let lay = self.layout(run.numeric);
        let (s, _) = step_matrix(run.numeric, lay, self.options.dt);
        let (p, _) = self.probes(run.numeric, run.values, lay);
        let sensors = if *run.controller.law() == Law::Passive {
            0
        } else {
            Rows::<f64, 1>::pack([&sensor_matrix(run.controller, lay)]).fmas()
        };
        StepWork {
            step: Rows::<f64, 1>::pack([&s]).fmas(),
            probes: Rows::<f64, 1>::pack([&p]).fmas(),
            sensors,
            filter: self
                .comfort
                .as_ref()
                .map_or(0, |(_, f)| FilterRows::<f64, 1>::pack(f).fmas()),
            states: lay.n,
            width: lay.width(),
        }
    }

    fn layout(&self, numeric: &NumericSystem) -> Layout {
        Layout {
            n: numeric.a.nrows(),
            nu: numeric.bu.ncols(),
            nr: numeric.bw.ncols(),
            rk4: self.options.integrator == Integrator::Rk4,
        }
    }

    /// The setup of runs with parameter values `values` and their numeric matrices `numeric`: the step
    /// matrix, RK4's step check (the scalar path's error if the step is beyond RK4's limit) and the
    /// probes. Build it once per parameter set and share it among the lanes that have it.
    pub fn setup(&self, numeric: &NumericSystem, values: &[f64]) -> Result<Setup, SimulateError> {
        self.options.checked_steps()?;
        let dt = self.options.dt;
        let lay = self.layout(numeric);
        let (step, radius) = step_matrix(numeric, lay, dt);
        // RK4's check, with the spectral radius bound the step's powers of hA gave.
        if lay.rk4 {
            rk4_step_check_within(&numeric.a, dt, radius)?;
        }
        let (probes, statics) = self.probes(numeric, values, lay);
        Ok(Setup {
            packed: ByLanes::default(),
            lay,
            step,
            probes,
            statics,
        })
    }

    /// Simulates `runs` (any number, `L` at a time) and gives each its outcome, in order; each run is
    /// set up on its own ([`Plan::setup`]).
    pub fn run<const L: usize>(&self, runs: &[Run<'_>]) -> Vec<Outcome> {
        self.run_in::<f64, L>(runs)
    }

    /// [`Plan::run`] in `T` (see [`Plan::run_lanes_in`]).
    pub fn run_in<T: Real, const L: usize>(&self, runs: &[Run<'_>]) -> Vec<Outcome> {
        const { assert!(L > 0, "a batch needs at least one lane") };
        // The scalar path's checks, in its order: the road's channels, then the step.
        let setups: Vec<Result<Setup, SimulateError>> = runs
            .iter()
            .map(|r| {
                let expected = r.numeric.bw.ncols();
                if r.road.channels() != expected {
                    return Err(SimulateError::RoadChannels {
                        expected,
                        found: r.road.channels(),
                    });
                }
                self.setup(r.numeric, r.values)
            })
            .collect();
        let lanes: Vec<Lane<'_>> = runs
            .iter()
            .zip(&setups)
            .filter_map(|(r, s)| {
                Some(Lane {
                    setup: s.as_ref().ok()?,
                    controller: r.controller,
                    road: r.road,
                })
            })
            .collect();
        let mut done = self.run_lanes_in::<T, L>(&lanes).into_iter();
        setups
            .into_iter()
            .map(|s| match s {
                Ok(_) => done.next().unwrap_or(Outcome::NonFinite),
                Err(e) => Outcome::Failed(e),
            })
            .collect()
    }

    /// Simulates set-up `lanes` (any number, `L` at a time) and gives each its outcome, in order.
    pub fn run_lanes<const L: usize>(&self, lanes: &[Lane<'_>]) -> Vec<Outcome> {
        self.run_lanes_in::<f64, L>(lanes)
    }

    /// [`Plan::run_lanes`] with the state, the matrices and the statistics in `T`.
    ///
    /// In f32 ([`LANES_F32`] lanes, two AVX2 registers per entry as f64's [`LANES`]) a vector
    /// instruction advances twice the runs. The set-up (step matrices, RK4's check) stays in f64; the
    /// state's and the Wk filter's step rows are packed less the identity ([`Real::INCREMENT`]), the
    /// state is advanced by a compensated sum, the running sums are folded into f64 every [`FOLD`]
    /// samples and the lift-off sample is counted in f64, and the metrics are finished in f64. What is
    /// left is f32's rounding of the state, the coefficients and the probes, which the tests hold to 1e-4
    /// of each metric's largest magnitude over the runs (see `tests/batch.rs`; a time to one step,
    /// except where a tyre only grazes zero load, whose first negative sample f32's rounding can move).
    /// A run whose metrics are not all finite in f32 (a statistic that overflows f32's 3.4e38) is
    /// [`Outcome::NonFinite`], for the scalar path.
    pub fn run_lanes_in<T: Real, const L: usize>(&self, lanes: &[Lane<'_>]) -> Vec<Outcome> {
        const { assert!(L > 0, "a batch needs at least one lane") };
        let mut out = Vec::with_capacity(lanes.len());
        for chunk in lanes.chunks(L.max(1)) {
            out.extend(self.batch::<T, L>(chunk));
        }
        out
    }

    /// The road table for `road`, when it is the study's cached road (the first one asked for).
    fn table(&self, road: &RoadInput, steps: usize) -> Option<&RoadTable> {
        let points = (2 * steps + 1).saturating_mul(2 * road.channels());
        let cached = self.road_table.get_or_init(|| {
            (points <= ROAD_TABLE_LIMIT)
                .then(|| (road.clone(), RoadTable::new(road, steps, self.options.dt)))
        });
        match cached {
            Some((r, t)) if r == road => Some(t),
            _ => None,
        }
    }

    /// Up to L set-up lanes as one batch.
    fn batch<T: Real, const L: usize>(&self, runs: &[Lane<'_>]) -> Vec<Outcome> {
        let steps = match self.options.checked_steps() {
            Ok(s) => s,
            Err(e) => return runs.iter().map(|_| Outcome::Failed(e.clone())).collect(),
        };
        let Some(first) = runs.first() else {
            return Vec::new();
        };
        let lay = first.setup.lay;
        let mut outcomes: Vec<Option<Outcome>> = vec![None; runs.len()];
        for (k, run) in runs.iter().enumerate() {
            if run.road.channels() != run.setup.lay.nr {
                outcomes[k] = Some(Outcome::Failed(SimulateError::RoadChannels {
                    expected: run.setup.lay.nr,
                    found: run.road.channels(),
                }));
            } else if run.setup.lay != lay || run.controller.sensors().len() != lay.nu {
                // Not one study; cannot happen from the sweep. Leave it to the scalar path.
                outcomes[k] = Some(Outcome::NonFinite);
            }
        }
        let live: Vec<usize> = (0..runs.len()).filter(|&k| outcomes[k].is_none()).collect();
        if live.is_empty() {
            return outcomes.into_iter().map(|o| o.expect("failed")).collect();
        }
        // Lane l runs live[l]; the lanes beyond are copies of the last live run, their results dropped.
        let lanes: [Lane<'_>; L] = std::array::from_fn(|l| runs[live[l.min(live.len() - 1)]]);
        let metrics = self.simulate::<T, L>(&lanes, lay, steps);
        for (l, &k) in live.iter().enumerate() {
            outcomes[k] = Some(metrics[l].clone());
        }
        outcomes
            .into_iter()
            .map(|o| o.unwrap_or(Outcome::NonFinite))
            .collect()
    }

    /// The probes of a lane: rows over z (see the plan's lists for their order), and the tyres' static
    /// loads (`None` when the stiffness matrix is singular).
    fn probes(
        &self,
        num: &NumericSystem,
        values: &[f64],
        lay: Layout,
    ) -> (DMatrix<f64>, Option<Vec<f64>>) {
        let model = self.model;
        let width = lay.width();
        let mut rows: Vec<Vec<f64>> = Vec::new();
        // [A | Bu | Bw | Bw_rate] row i, scaled, added to `row`.
        let add_dynamics = |row: &mut [f64], i: usize, c: f64| {
            for j in 0..lay.n {
                row[j] += c * num.a[(i, j)];
            }
            for j in 0..lay.nu {
                row[lay.u() + j] += c * num.bu[(i, j)];
            }
            for j in 0..lay.nr {
                row[lay.w() + j] += c * num.bw[(i, j)];
                row[lay.rate() + j] += c * num.bw_rate[(i, j)];
            }
        };
        let output_row = |o: usize| {
            let mut row = vec![0.0; width];
            for j in 0..lay.n {
                row[j] = num.c[(o, j)];
            }
            for j in 0..lay.nu {
                row[lay.u() + j] = num.du[(o, j)];
            }
            for j in 0..lay.nr {
                row[lay.w() + j] = num.dw[(o, j)];
                row[lay.rate() + j] = num.dw_rate[(o, j)];
            }
            row
        };
        for &o in &self.values {
            rows.push(output_row(o));
        }
        for &o in &self.accelerations {
            let mut row = vec![0.0; width];
            let terms = study::acceleration_terms(model, values, &model.outputs[o].measure)
                .unwrap_or_default();
            for (j, c) in terms {
                add_dynamics(&mut row, 2 * j + 1, c);
            }
            rows.push(row);
        }
        if self.suspension {
            let actuators = study::actuator_terms(model, values);
            for a in &actuators {
                let mut row = vec![0.0; width];
                for &(j, c) in &a.up {
                    row[2 * j] += c;
                }
                for &(j, c) in &a.low {
                    row[2 * j] -= c;
                }
                if let Some(r) = a.up_road {
                    row[lay.w() + r] += 1.0;
                }
                if let Some(r) = a.low_road {
                    row[lay.w() + r] -= 1.0;
                }
                rows.push(row);
            }
            if actuators.is_empty()
                && let Some(o) = model.output_index("suspension_deflection")
            {
                rows.push(output_row(o));
            }
        }
        if let Some((dof, _)) = &self.comfort {
            let mut row = vec![0.0; width];
            add_dynamics(&mut row, 2 * dof + 1, 1.0);
            rows.push(row);
        }
        let mut static_loads = None;
        if !self.tyres.is_empty() {
            let q = study::static_deflection(model, values);
            let mut loads = Vec::with_capacity(self.tyres.len());
            for &e in &self.tyres {
                let mut row = vec![0.0; width];
                let t = q
                    .as_ref()
                    .and_then(|q| study::tyre_track(model, values, e, q));
                if let Some(t) = &t {
                    for &(j, c) in &t.terms {
                        row[2 * j] -= t.stiffness * c;
                        row[2 * j + 1] -= t.damping * c;
                    }
                    row[lay.w() + t.road] += t.stiffness;
                    row[lay.rate() + t.road] += t.damping;
                    loads.push(t.static_load);
                }
                rows.push(row);
            }
            if q.is_some() && loads.len() == self.tyres.len() {
                static_loads = Some(loads);
            }
        }
        let count = rows.len();
        let matrix = DMatrix::from_fn(count, width, |r, c| rows[r][c]);
        (matrix, static_loads)
    }

    /// Simulates L lanes (all set up) and reduces their metrics.
    fn simulate<T: Real, const L: usize>(
        &self,
        lanes: &[Lane<'_>; L],
        lay: Layout,
        steps: usize,
    ) -> [Outcome; L] {
        let dt = self.options.dt;
        let rk4 = lay.rk4;
        let (n, nu, nr) = (lay.n, lay.nu, lay.nr);
        let width = lay.width();
        let pack = || Packed {
            step: Rows::<T, L>::pack_state(std::array::from_fn(|l| &lanes[l].setup.step)),
            probes: Rows::<T, L>::pack(std::array::from_fn(|l| &lanes[l].setup.probes)),
        };
        // A batch of one setup packs as the setup's next such batch would: packed once, kept.
        let one_setup = lanes.iter().all(|l| std::ptr::eq(l.setup, lanes[0].setup));
        let mut fresh = None;
        let packed = lanes[0].setup.packed.kept(one_setup, &mut fresh, pack);
        let (step, probes) = (&packed.step, &packed.probes);
        let statics: [&Option<Vec<f64>>; L] = std::array::from_fn(|l| &lanes[l].setup.statics);
        let (nv, na) = (self.values.len(), self.accelerations.len());
        let ns = if self.suspension {
            probes.len() - nv - na - usize::from(self.comfort.is_some()) - self.tyres.len()
        } else {
            0
        };
        let comfort_probe = nv + na + ns;
        let tyre_probe = comfort_probe + usize::from(self.comfort.is_some());
        // Controls: a body and a wheel row per actuator, and the per-lane gains.
        let passive = lanes.iter().all(|r| *r.controller.law() == Law::Passive);
        // One matrix when every lane measures the same (a sweep over gains), then packed as shared.
        let same_sensors = lanes
            .iter()
            .all(|r| r.controller.sensors() == lanes[0].controller.sensors());
        let sensor_mats: Vec<DMatrix<f64>> = lanes
            .iter()
            .take(if same_sensors { 1 } else { L })
            .map(|run| sensor_matrix(run.controller, lay))
            .collect();
        let sensors = Rows::<T, L>::pack(std::array::from_fn(|l| {
            &sensor_mats[l.min(sensor_mats.len() - 1)]
        }));
        // Velocities that are states are read from z, not copied.
        let sensor_columns = sensors.copied_columns();
        let gains: [Gains; L] = std::array::from_fn(|l| Gains::of(lanes[l].controller));
        let lane =
            |f: fn(&Gains) -> f64| -> [T; L] { std::array::from_fn(|l| T::of(f(&gains[l]))) };
        let (sky_gain, ground_gain) = (lane(|g| g.sky_gain), lane(|g| g.ground_gain));
        let (sky_weight, ground_weight) = (lane(|g| g.sky_weight), lane(|g| g.ground_weight));
        let max_force = lane(|g| g.max_force);
        let paper: [bool; L] = std::array::from_fn(|l| gains[l].paper);
        let semi: [bool; L] = std::array::from_fn(|l| gains[l].semi_active);

        // The road.
        let shared = lanes.iter().all(|r| r.road == lanes[0].road);
        let table = if shared {
            self.table(lanes[0].road, steps)
        } else {
            None
        };
        let mut heights = vec![0.0; nr];
        let mut rates = vec![0.0; nr];
        // The table in T, point k's heights then velocities at 2 nr k (converted once per plan), so that
        // a step's samples are broadcasts (`broadcast`, inlined in the step loop; this closure is not).
        let points: Option<&[T]> = table.and_then(RoadTable::points_in::<T>);
        // Writes road point k into z's columns from `col`: its heights, then (with `rates`) its
        // velocities, as the table holds them.
        let mut road_point = |z: &mut [Lanes<T, L>], k: usize, col: usize, with_rates: bool| {
            let rcol = with_rates.then_some(col + nr);
            if let Some(t) = points {
                let count = if with_rates { 2 * nr } else { nr };
                broadcast(&mut z[col..col + count], &t[2 * nr * k..]);
            } else if shared {
                lanes[0]
                    .road
                    .sample(point_time(k, dt), &mut heights, &mut rates);
                for ch in 0..nr {
                    z[col + ch] = Lanes([T::of(heights[ch]); L]);
                    if let Some(rc) = rcol {
                        z[rc + ch] = Lanes([T::of(rates[ch]); L]);
                    }
                }
            } else {
                for (l, run) in lanes.iter().enumerate() {
                    run.road.sample(point_time(k, dt), &mut heights, &mut rates);
                    for ch in 0..nr {
                        z[col + ch][l] = T::of(heights[ch]);
                        if let Some(rc) = rcol {
                            z[rc + ch][l] = T::of(rates[ch]);
                        }
                    }
                }
            }
        };

        // State and trackers.
        let mut z = vec![Lanes([T::ZERO; L]); width];
        let mut next = vec![Lanes([T::ZERO; L]); width];
        // What the compensated state addition lost (only where T packs increments).
        let mut carry = vec![Lanes([T::ZERO; L]); if T::INCREMENT { n } else { 0 }];
        let mut pv = vec![Lanes([T::ZERO; L]); probes.len()];
        let mut sv = vec![Lanes([T::ZERO; L]); 2 * nu];
        let mut value_stats = vec![Stats::<T, L>::new(); nv];
        let mut acc_stats = vec![Stats::<T, L>::new(); na];
        let mut sus = Stats::<T, L>::new();
        let mut tyre_stats = vec![Stats::<T, L>::new(); self.tyres.len()];
        // The static loads in f64 for the metrics, in T for the lift-off test.
        let static_load: Vec<[f64; L]> = (0..self.tyres.len())
            .map(|t| std::array::from_fn(|l| statics[l].as_ref().map_or(f64::INFINITY, |s| s[t])))
            .collect();
        let static_lanes: Vec<[T; L]> = static_load.iter().map(|s| s.map(T::of)).collect();
        // The first lift-off sample, counted in f64 whatever T is (f32 would count exactly only to 2^24).
        let mut lift_off = vec![[f64::INFINITY; L]; self.tyres.len()];
        let mut force = [T::ZERO; L];
        let filter = self.comfort.as_ref().map(|(_, f)| f);
        // The plan's filter packs the same for every batch: once per lane type.
        let mut fresh_filter = None;
        let filter_rows: Option<&FilterRows<T, L>> = filter.map(|f| {
            f.packed
                .kept(true, &mut fresh_filter, || FilterRows::pack(f))
        });
        let filter_d = T::of(filter.map_or(0.0, |f| f.d));
        let fm = filter.map_or(0, |f| f.order);
        // The filter's z: its state, the previous input, the input; and its step's result.
        let mut fz = vec![Lanes([T::ZERO; L]); fm + 2];
        let mut fout = vec![Lanes([T::ZERO; L]); fm + 1];
        let (mut c_sum_sq, mut c_sum_4, mut c_peak) = ([T::ZERO; L], [T::ZERO; L], [T::ZERO; L]);
        // In a narrow T, the running sums folded into f64 every FOLD samples (else unused), so that
        // their rounding does not grow with the run's length.
        let mut value_folded = vec![[0.0f64; L]; nv];
        let mut acc_folded = vec![[0.0f64; L]; na];
        let mut tyre_folded = vec![[0.0f64; L]; self.tyres.len()];
        let (mut c_folded_sq, mut c_folded_4) = ([0.0f64; L], [0.0f64; L]);
        let mut finite = [true; L];

        road_point(&mut z, 0, lay.w(), true);
        for i in 0..=steps {
            // Controls at this sample.
            if !passive {
                if sensor_columns.is_none() {
                    sensors.apply(&z, &mut sv);
                }
                for a in 0..nu {
                    let (vs, vu) = match &sensor_columns {
                        Some(c) => (z[c[2 * a]], z[c[2 * a + 1]]),
                        None => (sv[2 * a], sv[2 * a + 1]),
                    };
                    let mut u = [T::ZERO; L];
                    for l in 0..L {
                        let rate = vs[l] - vu[l];
                        let q = if paper[l] { vu[l] } else { rate };
                        let sky = if vs[l] * q > T::ZERO {
                            sky_gain[l] * vs[l]
                        } else {
                            T::ZERO
                        };
                        let ground = if -vu[l] * rate > T::ZERO {
                            -ground_gain[l] * vu[l]
                        } else {
                            T::ZERO
                        };
                        let mut f = sky_weight[l] * sky + ground_weight[l] * ground;
                        if semi[l] && f * rate < T::ZERO {
                            f = T::ZERO;
                        }
                        u[l] = min(max(f, -max_force[l]), max_force[l]);
                    }
                    z[lay.u() + a] = Lanes(u);
                }
            }
            // The metrics' probes of this sample and the Wk filter's step, then this step, then the
            // statistics: the step's multiply-adds, which do not need the probes, run while the
            // probes' and the filter's chains finish, instead of the statistics waiting on them.
            probes.apply(&z, &mut pv);
            let comfort = if let Some(rows) = filter_rows {
                let a = pv[comfort_probe];
                if i > 0 {
                    fz[fm + 1] = a;
                    rows.apply(&fz, &mut fout);
                } else {
                    fout[fm] = Lanes(std::array::from_fn(|l| filter_d * a[l]));
                }
                Some(a)
            } else {
                None
            };
            let last = i == steps;
            if !last {
                // The step's later road samples, then the step.
                let (mid, end) = (lay.extra(), lay.extra() + 2 * nr);
                match (points, rk4) {
                    (Some(t), true) => {
                        // The middle's and the end's heights and velocities: consecutive in the
                        // table as in z.
                        broadcast(&mut z[mid..end + 2 * nr], &t[2 * nr * (2 * i + 1)..]);
                    }
                    (Some(t), false) => {
                        broadcast(&mut z[mid..mid + nr], &t[2 * nr * (2 * i + 2)..])
                    }
                    (None, true) => {
                        road_point(&mut z, 2 * i + 1, mid, true);
                        road_point(&mut z, 2 * i + 2, end, true);
                    }
                    (None, false) => road_point(&mut z, 2 * i + 2, mid, false),
                }
                // The step writes the new state into the other buffer, which then takes this step's
                // end road samples (the controls are recomputed, the later samples rewritten, next step).
                if T::INCREMENT {
                    // The state's change (with the rounding the last addition lost), then the new
                    // state by a compensated addition (Fast2Sum): the error of x + change, which
                    // in f32 is much of a small step's change, carried to the next step instead of
                    // accumulating (measured: metrics 5e-4 relative of f64's at dt = 1e-4 without).
                    // Fast2Sum's lost part is exact when x's exponent is at least the change's, as a
                    // state's is over its small step; where it is not (a state at or crossing zero)
                    // the part is at most half a unit of the sum's last place off, and the sum itself
                    // is still the rounded x + change: no worse than without the compensation.
                    step.apply_from(&z, Some(&carry), &mut next[..n]);
                    for ((x, new), c) in z[..n].iter().zip(&mut next[..n]).zip(&mut carry) {
                        let (x, d) = (x.0, new.0);
                        let sum: [T; L] = std::array::from_fn(|l| x[l] + d[l]);
                        c.0 = std::array::from_fn(|l| d[l] - (sum[l] - x[l]));
                        new.0 = sum;
                    }
                } else {
                    step.apply(&z, &mut next[..n]);
                }
                if rk4 {
                    // The end's heights and velocities, the next sample's.
                    let end = lay.extra() + 2 * nr;
                    next[lay.w()..lay.extra()].copy_from_slice(&z[end..end + 2 * nr]);
                } else if let Some(t) = points {
                    broadcast(&mut next[lay.w()..lay.extra()], &t[2 * nr * (2 * i + 2)..]);
                } else {
                    road_point(&mut next, 2 * i + 2, lay.w(), true);
                }
            }
            // The statistics of this sample. The probe is read by value, so that the compiler knows the
            // stores below do not alias it: it then vectorises these updates (by reference it did them
            // lane by lane). Each statistic is updated in a copy and stored whole (fewer instructions
            // than the updates in place; how a running max compiles is `Real::max`'s choice).
            for (k, s) in value_stats.iter_mut().enumerate() {
                let v = pv[k].0;
                let mut t = *s;
                for l in 0..L {
                    t.max[l] = max(t.max[l], v[l]);
                    t.min[l] = min(t.min[l], v[l]);
                    t.sum_sq[l] = fma(v[l], v[l], t.sum_sq[l]);
                }
                *s = t;
            }
            for (k, s) in acc_stats.iter_mut().enumerate() {
                let v = pv[nv + k].0;
                let mut t = *s;
                for l in 0..L {
                    t.peak[l] = max(t.peak[l], v[l].abs());
                    t.sum_sq[l] = fma(v[l], v[l], t.sum_sq[l]);
                }
                *s = t;
            }
            for v in &pv[nv + na..nv + na + ns] {
                let v = v.0;
                let mut t = sus;
                for l in 0..L {
                    t.max[l] = max(t.max[l], v[l]);
                    t.min[l] = min(t.min[l], v[l]);
                }
                sus = t;
            }
            if let Some(a) = comfort {
                if i > 0 {
                    for (x, y) in fz[..fm].iter_mut().zip(&fout) {
                        *x = *y;
                    }
                }
                let w = fout[fm].0;
                fz[fm] = a;
                for l in 0..L {
                    let sq = w[l] * w[l];
                    c_sum_sq[l] += sq;
                    c_sum_4[l] = fma(sq, sq, c_sum_4[l]);
                    c_peak[l] = max(c_peak[l], w[l].abs());
                }
            }
            if self.force {
                for a in 0..nu {
                    let u = z[lay.u() + a].0;
                    let mut f = force;
                    for l in 0..L {
                        f[l] = max(f[l], u[l].abs());
                    }
                    force = f;
                }
            }
            let now = i as f64;
            for (t, s) in tyre_stats.iter_mut().enumerate() {
                let d = pv[tyre_probe + t].0;
                let st = static_lanes[t];
                let (mut u, mut lift) = (*s, lift_off[t]);
                for l in 0..L {
                    u.peak[l] = max(u.peak[l], d[l].abs());
                    u.min[l] = min(u.min[l], d[l]);
                    u.sum_sq[l] = fma(d[l], d[l], u.sum_sq[l]);
                    // The first sample with a negative total load (samples count up), as a select.
                    let at = if st[l] + d[l] < T::ZERO {
                        now
                    } else {
                        f64::INFINITY
                    };
                    lift[l] = min(lift[l], at);
                }
                (*s, lift_off[t]) = (u, lift);
            }
            if T::NARROW && (i % FOLD == FOLD - 1 || last) {
                for (s, f) in value_stats.iter_mut().zip(&mut value_folded) {
                    fold(&mut s.sum_sq, f);
                }
                for (s, f) in acc_stats.iter_mut().zip(&mut acc_folded) {
                    fold(&mut s.sum_sq, f);
                }
                for (s, f) in tyre_stats.iter_mut().zip(&mut tyre_folded) {
                    fold(&mut s.sum_sq, f);
                }
                fold(&mut c_sum_sq, &mut c_folded_sq);
                fold(&mut c_sum_4, &mut c_folded_4);
            }
            if last {
                break;
            }
            std::mem::swap(&mut z, &mut next);
            if i % 64 == 63 {
                for x in &z[..n] {
                    for l in 0..L {
                        finite[l] &= x[l].is_finite();
                    }
                }
            }
        }
        for x in &z[..n] {
            for l in 0..L {
                finite[l] &= x[l].is_finite();
            }
        }

        // The metrics, as the scalar reducer finishes them, in f64 (a narrow T's sums all folded).
        let widen = |s: &[Stats<T, L>], folded: &[[f64; L]]| -> Vec<Stats<f64, L>> {
            s.iter()
                .zip(folded)
                .map(|(s, f)| {
                    let mut w = s.widen();
                    if T::NARROW {
                        w.sum_sq = *f;
                    }
                    w
                })
                .collect()
        };
        let value_stats = widen(&value_stats, &value_folded);
        let acc_stats = widen(&acc_stats, &acc_folded);
        let tyre_stats = widen(&tyre_stats, &tyre_folded);
        let sus = sus.widen();
        let (force, c_peak) = (force.map(T::get), c_peak.map(T::get));
        let (c_sum_sq, c_sum_4) = if T::NARROW {
            (c_folded_sq, c_folded_4)
        } else {
            (c_sum_sq.map(T::get), c_sum_4.map(T::get))
        };
        let samples = (steps + 1) as f64;
        let rms = |sum_sq: f64| (sum_sq / samples).sqrt();
        let metric_dt = self.metric_dt;
        std::array::from_fn(|l| {
            if !finite[l] {
                return Outcome::NonFinite;
            }
            let values = self
                .picks
                .iter()
                .map(|pick| match *pick {
                    Pick::Value(k, s) => {
                        let t = &value_stats[k];
                        let (max, min) = (t.max[l], t.min[l]);
                        match s {
                            Statistic::Peak => Some(max.abs().max(min.abs())),
                            Statistic::Max => Some(max),
                            Statistic::Min => Some(min),
                            Statistic::PeakToPeak => Some(max - min),
                            Statistic::Rms => Some(rms(t.sum_sq[l])),
                            _ => None,
                        }
                    }
                    Pick::Acceleration(k, s) => {
                        let t = &acc_stats[k];
                        match s {
                            Statistic::PeakAcceleration => Some(t.peak[l]),
                            Statistic::RmsAcceleration => Some(rms(t.sum_sq[l])),
                            _ => None,
                        }
                    }
                    Pick::Suspension(s) => Some(match s {
                        SuspensionStatistic::Min => sus.min[l],
                        SuspensionStatistic::Max => sus.max[l],
                        SuspensionStatistic::Peak => sus.min[l].abs().max(sus.max[l].abs()),
                        SuspensionStatistic::Range => sus.max[l] - sus.min[l],
                    }),
                    Pick::Comfort(s) => {
                        let a_w = rms(c_sum_sq[l]);
                        Some(match s {
                            ComfortStatistic::AW => a_w,
                            ComfortStatistic::CrestFactor => {
                                if a_w > 0.0 {
                                    c_peak[l] / a_w
                                } else {
                                    0.0
                                }
                            }
                            ComfortStatistic::Vdv => (c_sum_4[l] * metric_dt).powf(0.25),
                            ComfortStatistic::Mtvv => return None,
                        })
                    }
                    Pick::Force => Some(force[l]),
                    Pick::Tyre(k, s) => {
                        statics[l].as_ref()?;
                        let t = &tyre_stats[k];
                        let st = static_load[k][l];
                        let r = rms(t.sum_sq[l]);
                        match s {
                            TyreStatistic::StaticLoad => Some(st),
                            TyreStatistic::MaxDynamicLoad => Some(t.peak[l]),
                            TyreStatistic::RmsDynamicLoad => Some(r),
                            TyreStatistic::MaxLoadRatio => Some(t.peak[l] / st),
                            TyreStatistic::RmsLoadRatio => Some(r / st),
                            TyreStatistic::MinTotalLoad => Some(st + t.min[l]),
                            TyreStatistic::LiftOffTime => {
                                let i = lift_off[k][l];
                                i.is_finite().then_some(i * metric_dt)
                            }
                        }
                    }
                    Pick::Undefined => None,
                })
                .collect::<Vec<Option<f64>>>();
            // A narrow T's statistic can overflow where f64's would not: hand the run back, for the
            // scalar path (in f64) to give its numbers or its error.
            if T::NARROW && values.iter().flatten().any(|v| !v.is_finite()) {
                return Outcome::NonFinite;
            }
            Outcome::Metrics(values)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// z of `columns` entries in 16 f32 lanes, entry (c, l) = `value(c, l)`, and the same values in f64.
    fn f32_z(
        columns: std::ops::Range<usize>,
        value: impl Fn(usize, usize) -> f32,
    ) -> (Vec<Lanes<f32, 16>>, Vec<Lanes<f64, 16>>) {
        let z32: Vec<Lanes<f32, 16>> = columns
            .map(|c| Lanes(std::array::from_fn(|l| value(c, l))))
            .collect();
        let z64 = z32.iter().map(|v| Lanes(v.0.map(f64::from))).collect();
        (z32, z64)
    }

    /// The rows times z, densely, lane by lane.
    fn dense<const L: usize>(m: [&DMatrix<f64>; L], z: &[Lanes<f64, L>]) -> Vec<[f64; L]> {
        (0..m[0].nrows())
            .map(|r| {
                std::array::from_fn(|l| (0..m[l].ncols()).map(|c| m[l][(r, c)] * z[c][l]).sum())
            })
            .collect()
    }

    fn check<const L: usize>(m: [&DMatrix<f64>; L], uniform: bool) -> Rows<f64, L> {
        let width = m[0].ncols();
        let z: Vec<Lanes<f64, L>> = (0..width)
            .map(|c| {
                Lanes(std::array::from_fn(|l| {
                    0.5 + c as f64 * 0.25 - l as f64 * 0.125
                }))
            })
            .collect();
        let rows = Rows::<f64, L>::pack(m);
        assert_eq!(rows.uniform.is_some(), uniform);
        let mut out = vec![Lanes([f64::NAN; L]); rows.len()];
        rows.apply(&z, &mut out);
        assert_like_dense(&out, m, &z);
        rows
    }

    /// `out` is the lanes' matrices `m` times `z`, to 1e-12 relative (or absolute below 1), row by row.
    fn assert_like_dense<const L: usize>(
        out: &[Lanes<f64, L>],
        m: [&DMatrix<f64>; L],
        z: &[Lanes<f64, L>],
    ) {
        let want = dense(m, z);
        assert_eq!(out.len(), want.len());
        for (r, (got, want)) in out.iter().zip(want).enumerate() {
            for l in 0..L {
                assert!(
                    (got[l] - want[l]).abs() <= 1e-12 * want[l].abs().max(1.0),
                    "row {r}"
                );
            }
        }
    }

    #[test]
    fn f32_state_rows_keep_the_small_part_of_a_step_near_the_identity() {
        // A step I + 1e-6 K over [x, u]: in f32 an entry 1 - 1e-6 k keeps the small part to only about
        // 6e-8 / 1e-6 = 6% of itself, its difference from the identity to f32's 6e-8 of itself.
        let small = 1e-6;
        let m = DMatrix::from_fn(6, 8, |r, c| {
            let k = 1.0 + 0.37 * r as f64 - 0.21 * c as f64;
            let k = if (r / 2 == c / 2) || c >= 6 { k } else { 0.0 };
            f64::from(u8::from(r == c)) + small * k
        });
        let (z32, z64) = f32_z(0..8, |c, l| 0.5 + 0.25 * c as f32 - 0.03 * l as f32);
        let want = dense([&m; 16], &z64);
        // The step's coefficients rounded to f32 as they are (not less the identity) give the change
        // to about 6e-8 / 1e-6 of itself: what the packing less the identity avoids.
        let mut rounded = 0.0f64;
        for r in 0..6 {
            for l in 0..16 {
                let got: f64 = (0..8)
                    .map(|c| f64::from(m[(r, c)] as f32) * z64[c][l])
                    .sum::<f64>();
                let change = want[r][l] - z64[r][l];
                rounded = rounded.max((got - z64[r][l] - change).abs() / change.abs());
            }
        }
        assert!(rounded > 1e-3, "{rounded}");
        // Less the identity, the product's sum is the change plus z's entry: compare before that sum.
        let mut changes = vec![Lanes([f32::NAN; 16]); 6];
        let zero = vec![Lanes([0.0f32; 16]); 6];
        Rows::<f32, 16>::pack_state([&m; 16]).apply_from(&z32, Some(&zero), &mut changes);
        let mut worst = 0.0f64;
        for r in 0..6 {
            for l in 0..16 {
                let change = want[r][l] - z64[r][l];
                worst = worst.max((f64::from(changes[r][l]) - change).abs() / change.abs());
            }
        }
        assert!(worst < 1e-5, "the change to {worst} relative");
        // And the whole product, the change added to z's entry, is that to f32's rounding of the sum
        // (one rounding per multiply-add into it, at most 4 columns per row).
        let mut out = vec![Lanes([f32::NAN; 16]); 6];
        Rows::<f32, 16>::pack_state([&m; 16]).apply(&z32, &mut out);
        for r in 0..6 {
            for l in 0..16 {
                let error = (f64::from(out[r][l]) - want[r][l]).abs();
                let bound = 4.0 * f64::from(f32::EPSILON) * want[r][l].abs();
                assert!(error <= bound, "row {r} lane {l}: {error}");
            }
        }
        // In f64 the state rows pack plainly, the product the dense one.
        let packed = Rows::<f64, 16>::pack_state([&m; 16]);
        assert!(!packed.increment);
        let mut out = vec![Lanes([f64::NAN; 16]); 6];
        packed.apply(&z64, &mut out);
        assert_like_dense(&out, [&m; 16], &z64);
        // The Wk filter's pairs in f32, less the identity (the own column added back): the same product,
        // to f32's rounding of it.
        let f = Filter::new(&WeightingFilter::new(&crate::time::iso2631::WK, 1e-4));
        let rows = FilterRows::<f32, 16>::pack(&f);
        assert!(matches!(rows.state, FilterState::Pairs(_)));
        let (fz32, fz64) = f32_z(0..f.order + 2, |c, l| {
            1.0 - 0.1 * c as f32 + 0.01 * l as f32
        });
        let mut fout = vec![Lanes([f32::NAN; 16]); f.order + 1];
        rows.apply(&fz32, &mut fout);
        let want = dense([&f.step; 16], &fz64);
        for r in 0..=f.order {
            for l in 0..16 {
                let scale = want[r][l].abs().max(fz64[r.min(f.order - 1)][l].abs());
                assert!(
                    (f64::from(fout[r][l]) - want[r][l]).abs() <= 1e-6 * scale,
                    "filter row {r}"
                );
            }
        }
    }

    #[test]
    fn f32_state_rows_of_distinct_lanes_and_a_dense_filter_multiply_like_the_dense_rows() {
        // Per-lane matrices near the identity, packed less it: the product to f32's rounding of it.
        let near = |scale: f64| {
            DMatrix::from_fn(5, 7, |r, c| {
                f64::from(u8::from(r == c)) + scale * (0.3 + 0.1 * r as f64 - 0.05 * c as f64)
            })
        };
        let (a, b) = (near(1e-4), near(-2e-4));
        let lanes: [&DMatrix<f64>; 16] = std::array::from_fn(|l| if l % 3 == 0 { &a } else { &b });
        let rows = Rows::<f32, 16>::pack_state(lanes);
        assert!(rows.increment && rows.uniform.is_none());
        let (z32, z64) = f32_z(0..7, |c, l| 0.2 + 0.3 * c as f32 - 0.02 * l as f32);
        let mut out = vec![Lanes([f32::NAN; 16]); 5];
        rows.apply(&z32, &mut out);
        let want = dense(lanes, &z64);
        for r in 0..5 {
            for l in 0..16 {
                let bound = 8.0 * f64::from(f32::EPSILON) * want[r][l].abs();
                assert!(
                    (f64::from(out[r][l]) - want[r][l]).abs() <= bound,
                    "row {r} lane {l}"
                );
            }
        }
        // A filter whose state rows are not block diagonal takes `Rows` for them, less the identity in
        // f32, its output row plain.
        let step = DMatrix::from_fn(4, 5, |r, c| {
            let v = 0.01 * (1.0 + r as f64 + 0.5 * c as f64);
            if r < 3 && r == c { 1.0 - v } else { v }
        });
        let f = Filter {
            order: 3,
            d: 0.25,
            step,
            packed: ByLanes::default(),
        };
        let packed = FilterRows::<f32, 16>::pack(&f);
        let FilterState::Rows(state) = &packed.state else {
            panic!("a dense filter's state rows are not pairs");
        };
        assert!(state.increment && !packed.output.increment);
        let (fz32, fz64) = f32_z(0..5, |c, l| 1.0 - 0.2 * c as f32 + 0.05 * l as f32);
        let mut fout = vec![Lanes([f32::NAN; 16]); 4];
        packed.apply(&fz32, &mut fout);
        let want = dense([&f.step; 16], &fz64);
        for r in 0..4 {
            for l in 0..16 {
                let bound = 8.0 * f64::from(f32::EPSILON) * want[r][l].abs().max(1.0);
                assert!(
                    (f64::from(fout[r][l]) - want[r][l]).abs() <= bound,
                    "row {r} lane {l}"
                );
            }
        }
    }

    #[test]
    fn pairs_multiply_like_the_dense_rows_and_refuse_entries_off_their_blocks() {
        // Five blocked columns (two 2x2 blocks and a last 1x1) and a tail of two.
        let m = DMatrix::from_fn(5, 7, |r, c| {
            if c >= 5 || in_block(r, c) {
                1.0 + 0.5 * r as f64 - 0.25 * c as f64
            } else {
                0.0
            }
        });
        let other = m.map(|v| -3.0 * v);
        let lanes = [&m, &other, &m, &other];
        let z: Vec<Lanes<f64, 4>> = (0..7)
            .map(|c| Lanes(std::array::from_fn(|l| 0.3 + c as f64 - 0.7 * l as f64)))
            .collect();
        let pairs = Pairs::<f64, 4>::pack(lanes, 5, 2).expect("block diagonal");
        assert_eq!(pairs.fmas(), 5 * 4);
        let mut out = vec![Lanes([f64::NAN; 4]); 5];
        pairs.apply(&z, &mut out);
        assert_like_dense(&out, lanes, &z);
        // A tail longer than the unrolled forms take is refused (such rows pack as `Rows`).
        let wide = DMatrix::from_fn(5, 10, |r, c| {
            if c >= 5 || in_block(r, c) {
                0.5 - 0.125 * r as f64 + 0.375 * c as f64
            } else {
                0.0
            }
        });
        assert!(Pairs::<f64, 4>::pack([&wide; 4], 5, 5).is_none());
        // The longest it takes, multiplied like the dense rows.
        let three = wide.columns(0, 5 + PAIRS_TAIL).into_owned();
        let z3: Vec<Lanes<f64, 4>> = (0..three.ncols())
            .map(|c| {
                Lanes(std::array::from_fn(|l| {
                    1.5 - 0.2 * c as f64 + 0.3 * l as f64
                }))
            })
            .collect();
        let pairs = Pairs::<f64, 4>::pack([&three; 4], 5, PAIRS_TAIL).expect("block diagonal");
        let mut out = vec![Lanes([f64::NAN; 4]); 5];
        pairs.apply(&z3, &mut out);
        assert_like_dense(&out, [&three; 4], &z3);
        let mut coupled = m.clone();
        coupled[(1, 2)] = 1e-3;
        assert!(Pairs::<f64, 4>::pack([&m, &coupled, &m, &m], 5, 2).is_none());
        // The Wk filter's partial-fraction realisation is block diagonal: its state rows pack as pairs.
        let f = Filter::new(&WeightingFilter::new(&crate::time::iso2631::WK, 1e-3));
        let packed = FilterRows::<f64, 4>::pack(&f);
        assert!(matches!(packed.state, FilterState::Pairs(_)));
        let z: Vec<Lanes<f64, 4>> = (0..f.order + 2)
            .map(|c| Lanes(std::array::from_fn(|l| 1.0 - 0.1 * c as f64 + l as f64)))
            .collect();
        let mut out = vec![Lanes([f64::NAN; 4]); f.order + 1];
        packed.apply(&z, &mut out);
        assert_like_dense(&out, [&f.step; 4], &z);
    }

    #[test]
    fn rows_pack_shared_and_per_lane_matrices_and_multiply_alike() {
        // A block-diagonal pattern (pairs of rows with their own columns) and a dense last row.
        let m = DMatrix::from_fn(9, 10, |r, c| {
            let pair = r < 8 && (c / 2 == r / 2 || c >= 8);
            if pair || r == 8 {
                1.0 + r as f64 + 0.1 * c as f64
            } else {
                0.0
            }
        });
        // The packing's instruction estimate is below both keeping the pairs apart (4 blocks of 2 rows
        // and the dense row) and every row alone (9 blocks).
        let cost = |rows: &Rows<f64, 4>, uniform: bool| -> usize {
            rows.blocks
                .iter()
                .map(|b| {
                    let runs = &rows.runs[b.runs.0..b.runs.1];
                    let cols = runs.iter().map(|&(_, n)| n).sum();
                    block_cost::<f64, 4>(b.size, cols, runs.len(), uniform)
                })
                .sum()
        };
        let pattern = |r: usize| -> Vec<bool> { (0..10).map(|c| m[(r, c)] != 0.0).collect() };
        let other = m.map(|v| 2.0 * v);
        for (lanes, uniform) in [([&m; 4], true), ([&m, &other, &m, &m], false)] {
            let packed = check::<4>(lanes, uniform);
            let last = pattern_cost::<f64, 4>(&pattern(8), 1, uniform);
            let pairs_apart: usize = (0..4)
                .map(|k| pattern_cost::<f64, 4>(&pattern(2 * k), 2, uniform))
                .sum::<usize>()
                + last;
            let rows_alone: usize = (0..8)
                .map(|r| pattern_cost::<f64, 4>(&pattern(r), 1, uniform))
                .sum::<usize>()
                + last;
            assert!(cost(&packed, uniform) <= pairs_apart.min(rows_alone));
            assert!(packed.blocks.len() < 9, "{:?}", packed.blocks);
            // The multiply-adds counted are the nonzeros, not the zeros a block multiplies.
            let nonzeros: usize = (0..9)
                .map(|r| pattern(r).iter().filter(|&&b| b).count())
                .sum();
            assert_eq!(packed.fmas(), nonzeros);
        }
        // A gap of zero columns inside a block's columns is multiplied when that is cheaper than a
        // second run: two columns for one row (a few instructions each), not for six.
        let gapped = [true, false, false, true];
        assert!(2 * column_cost::<f64, 8>(1, true) < BLOCK_RUN);
        assert!(2 * column_cost::<f64, 8>(6, true) >= BLOCK_RUN);
        assert_eq!(column_runs::<f64, 8>(&gapped, 1, true), vec![(0, 4)]);
        assert_eq!(
            column_runs::<f64, 8>(&gapped, 6, true),
            vec![(0, 1), (3, 1)]
        );
        // Row 3 copies column 4 (its only entry, 1 in every lane): a copy, no multiply-add.
        let mut sparse = DMatrix::zeros(4, 9);
        for (r, c) in [(0, 0), (0, 2), (1, 8), (2, 0), (2, 5)] {
            sparse[(r, c)] = 1.0 + (r + c) as f64;
        }
        sparse[(3, 4)] = 1.0;
        let other_sparse = sparse.map(|v| -0.5 * v);
        // Multiplied like the dense product (`check`), with rows over gapped and joined runs.
        let packed = check::<8>([&sparse; 8], true);
        assert_eq!(packed.fmas(), 5);
        assert_eq!(packed.blocks.last().and_then(|b| b.copy), Some(4));
        check::<8>(
            std::array::from_fn(|l| if l == 3 { &other_sparse } else { &sparse }),
            false,
        );
        // Dense rows share every column: blocks of the most rows.
        let full = DMatrix::from_fn(14, 21, |r, c| (r * 21 + c) as f64 + 1.0);
        let dense_rows = check::<8>([&full; 8], true);
        assert_eq!(dense_rows.blocks.len(), 14usize.div_ceil(BLOCK_UNIFORM));
        assert_eq!(dense_rows.fmas(), 14 * 21);
    }
}
