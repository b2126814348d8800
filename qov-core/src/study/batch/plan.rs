//! The plan of a study on the batched kernel: its selection checked and turned into probes, its
//! runs set up and dealt into batches.

use super::cache::ByLanes;
use super::control::sensor_matrix;
use super::filter::{Filter, FilterRows};
use super::float::Real;
use super::pack::Rows;
use super::road::{ROAD_TABLE_LIMIT, RoadTable};
use super::setup::{Layout, Setup, step_matrix};
use super::{Lane, Outcome, Run, Unsupported};
use crate::model::{Model, Tyre};
use crate::study::terms::{acceleration_terms, static_deflection, travel_terms, tyre_terms};
use crate::study::{
    ComfortStatistic, Quantity, Selection, Statistic, SuspensionStatistic, TyreStatistic,
};
use crate::system::NumericSystem;
use crate::time::control::Law;
use crate::time::road::RoadInput;
use crate::time::simulate::{Integrator, Options, SimulateError, rk4_step_check_within};
use nalgebra::DMatrix;
use std::sync::OnceLock;

/// Where a metric's value comes from.
#[derive(Debug, Clone, Copy)]
pub(super) enum Pick {
    Value(usize, Statistic),
    Acceleration(usize, Statistic),
    Suspension(SuspensionStatistic),
    Comfort(ComfortStatistic),
    Force,
    Tyre(usize, TyreStatistic),
    Undefined,
}

/// A study's selection and options, checked for the batched kernel and turned into probes.
#[derive(Debug)]
pub struct Plan<'m> {
    pub(super) model: &'m Model,
    pub(super) options: Options,
    /// The selection's step (the filter's, and the one lift-off times and the VDV are counted in).
    pub(super) metric_dt: f64,
    pub(super) values: Vec<usize>,
    pub(super) accelerations: Vec<usize>,
    pub(super) suspension: bool,
    pub(super) comfort: Option<(usize, Filter)>,
    pub(super) force: bool,
    pub(super) tyres: Vec<Tyre<'m>>,
    pub(super) picks: Vec<Pick>,
    pub(super) road_table: OnceLock<Option<(RoadInput, RoadTable)>>,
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

impl<'m> Plan<'m> {
    /// Checks that every metric of `selection` has a batched form (see the module documentation) and
    /// prepares its probes, for runs of `model` with `options`.
    pub fn new(
        model: &'m Model,
        selection: &Selection,
        options: Options,
    ) -> Result<Self, Unsupported> {
        let defaults = model.default_values();
        let tyres = model.tyres();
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
                    if acceleration_terms(model, &defaults, measure).is_some() {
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
                    match plan.tyres.iter().position(|t| t.spring == element) {
                        Some(k) => Pick::Tyre(k, statistic),
                        None => match tyres.iter().find(|t| t.spring == element) {
                            Some(t) => {
                                plan.tyres.push(t.clone());
                                Pick::Tyre(plan.tyres.len() - 1, statistic)
                            }
                            None => Pick::Undefined,
                        },
                    }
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

    pub(super) fn layout(&self, numeric: &NumericSystem) -> Layout {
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
        numeric.check()?;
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
    pub(super) fn table(&self, road: &RoadInput, steps: usize) -> Option<&RoadTable> {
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
    pub(super) fn batch<T: Real, const L: usize>(&self, runs: &[Lane<'_>]) -> Vec<Outcome> {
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
    pub(super) fn probes(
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
            let terms =
                acceleration_terms(model, values, &model.outputs[o].measure).unwrap_or_default();
            for (j, c) in terms {
                add_dynamics(&mut row, 2 * j + 1, c);
            }
            rows.push(row);
        }
        if self.suspension {
            let (actuators, outputs) = travel_terms(model, values);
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
            for o in outputs {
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
            let q = static_deflection(model, values);
            let mut loads = Vec::with_capacity(self.tyres.len());
            for tyre in &self.tyres {
                let mut row = vec![0.0; width];
                if let Some(q) = &q {
                    let t = tyre_terms(model, values, tyre, q);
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
}
