//! The online reducer: the metrics of a run reduced as it goes, one row at a time, with no trajectory
//! stored. [`Reduction`] is the one implementation of the metric math: [`Reducer`] gives a study's
//! selection of it, [`MetricsReducer`] every metric of a single run ([`Metrics`]), and
//! [`crate::time::metrics::compute`] feeds it the rows of a recorded trajectory.

use crate::model::{Model, TravelOf, Tyre};
use crate::study::metrics::output_is_length;
use crate::study::terms::{
    ActuatorTerms, TyreTerms, acceleration_terms, static_deflection, travel_terms, tyre_terms,
};
use crate::study::{
    ComfortStatistic, Quantity, Selection, Statistic, SuspensionStatistic, TyreStatistic,
};
use crate::system::NumericSystem;
use crate::system::state_space::StateSpace;
use crate::time::control::Controller;
use crate::time::iso2631::{self, Evaluation, WK, WeightingFilter};
use crate::time::metrics::{
    self, Comfort, Context, DeflectionMetrics, Metrics, Named, OutputMetrics, SETTLING_BAND,
    TyreLoad, static_gains,
};
use crate::time::road::{RoadInput, Transient};
use crate::time::simulate::{
    Columns, Derive, Observer, Options, Row, RowSink, Sample, SimulateError, Simulation,
};
use std::collections::VecDeque;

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

    /// Overshoot and settling time after `samples` samples `dt` apart, the last at `end`; neither for
    /// a run that ended before the bump or step started.
    fn finish(&self, samples: usize, dt: f64, end: f64) -> (Option<f64>, Option<f64>) {
        if end.partial_cmp(&self.start) != Some(std::cmp::Ordering::Greater) {
            return (None, None);
        }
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

#[derive(Debug, Clone)]
struct SuspensionTrack {
    actuators: Vec<ActuatorTerms>,
    outputs: Vec<usize>,
    /// Each deflection's limit: the actuators' first, then the outputs'.
    limits: Vec<f64>,
    /// Whether every deflection stayed within its own limit.
    within: bool,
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
struct TyreTrack {
    load: TyreTerms,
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

/// The index in `outputs` of output `output`'s track, added if new, made ready for `statistic`:
/// `settling` gives the bump or step and the output's static gain, asked for only when overshoot or
/// settling is first wanted.
fn track_output(
    outputs: &mut Vec<OutputTrack>,
    model: &Model,
    values: &[f64],
    output: usize,
    statistic: Statistic,
    settling: impl FnOnce() -> Option<(Transient, f64)>,
) -> usize {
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
            if let Some((tr, g)) = settling() {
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
        Statistic::PeakAcceleration | Statistic::RmsAcceleration if t.acceleration.is_none() => {
            let terms = acceleration_terms(model, values, measure);
            t.acceleration = terms.map(|terms| Acceleration {
                terms,
                peak: 0.0,
                sum_sq: 0.0,
            });
        }
        _ => {}
    }
    k
}

/// The tyres a reducer tracks, with the model's tyres and the static deflection made when the first
/// tyre metric asks for them.
#[derive(Default)]
struct TyreTracks {
    tracks: Vec<TyreTrack>,
    static_q: Option<Option<nalgebra::DVector<f64>>>,
}

impl TyreTracks {
    /// The index of spring `element`'s track, added if new (`None` when K is singular or the spring
    /// is not a tyre).
    fn track(&mut self, model: &Model, values: &[f64], element: usize) -> Option<usize> {
        if let Some(k) = self.tracks.iter().position(|t| t.load.element == element) {
            return Some(k);
        }
        let q = self
            .static_q
            .get_or_insert_with(|| static_deflection(model, values))
            .as_ref()?;
        let tyre: Tyre<'_> = model.tyres().into_iter().find(|t| t.spring == element)?;
        self.tracks.push(TyreTrack {
            load: tyre_terms(model, values, &tyre, q),
            max_abs: 0.0,
            min: f64::INFINITY,
            sum_sq: 0.0,
            lift_off: None,
        });
        Some(self.tracks.len() - 1)
    }
}

impl SuspensionTrack {
    /// Every deflection with a declared travel limit: actuators' strokes and deflection outputs.
    fn new(model: &Model, values: &[f64]) -> Self {
        let (actuators, outputs) = travel_terms(model, values);
        let travel = &model.roles.travel;
        let limits = travel
            .iter()
            .filter(|t| matches!(t.of, TravelOf::Actuator(_)))
            .chain(
                travel
                    .iter()
                    .filter(|t| matches!(t.of, TravelOf::Output(_))),
            )
            .map(|t| t.limit)
            .collect();
        SuspensionTrack {
            outputs,
            actuators,
            limits,
            within: true,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl ComfortTrack {
    /// ISO 2631 at DOF `dof` with the Wk filter `filter` for step `dt`, keeping the MTVV's one-second
    /// window when `mtvv`.
    fn new(filter: &WeightingFilter, dof: usize, dt: f64, mtvv: bool) -> Self {
        let window = ((1.0 / dt).round() as usize).max(1);
        let mut filter = filter.clone();
        filter.reset();
        ComfortTrack {
            dof,
            filter,
            sum_sq: 0.0,
            sum_4: 0.0,
            peak: 0.0,
            window: mtvv.then(|| (window, VecDeque::with_capacity(window + 1))),
            running: 0.0,
            mtvv: 0.0,
        }
    }

    /// Weighs the acceleration `a` of the next sample (`dt` after the last) and adds it.
    #[inline]
    fn observe(&mut self, a: f64, dt: f64) {
        let w = self.filter.process(a);
        let sq = w * w;
        self.sum_sq += sq;
        self.sum_4 += w.powi(4);
        self.peak = self.peak.max(w.abs());
        if let Some((window, last)) = self.window.as_mut() {
            self.running += sq;
            last.push_back(sq);
            if last.len() > *window
                && let Some(old) = last.pop_front()
            {
                self.running -= old;
            }
            self.mtvv = self
                .mtvv
                .max((self.running.max(0.0) * dt / (*window as f64 * dt)).sqrt());
        }
    }
}

/// The running state of every tracked metric of one run, fed one [`Row`] at a time.
#[derive(Debug, Clone)]
pub(crate) struct Reduction {
    dt: f64,
    samples: usize,
    /// The time of the last row, s.
    end: f64,
    outputs: Vec<OutputTrack>,
    suspension: Option<SuspensionTrack>,
    comfort: Option<ComfortTrack>,
    force: Option<f64>,
    tyres: Vec<TyreTrack>,
}

impl Reduction {
    /// Nothing tracked yet, for rows `dt` apart.
    fn empty(dt: f64) -> Self {
        Reduction {
            dt,
            samples: 0,
            end: f64::NEG_INFINITY,
            outputs: Vec::new(),
            suspension: None,
            comfort: None,
            force: None,
            tyres: Vec::new(),
        }
    }

    /// Every metric of [`Metrics`] of a run of `ctx`'s model with rows `dt` apart.
    pub(crate) fn everything(ctx: &Context<'_>, dt: f64) -> Self {
        let (model, values) = (ctx.model, ctx.values);
        let transient = ctx.transient.filter(|t| t.height != 0.0);
        let gains = static_gains(ctx.numeric);
        let mut r = Reduction::empty(dt);
        for i in 0..model.outputs.len() {
            let gain = gains.as_ref().map(|g| g[i]);
            track_output(
                &mut r.outputs,
                model,
                values,
                i,
                Statistic::Overshoot,
                || transient.zip(gain),
            );
            track_output(
                &mut r.outputs,
                model,
                values,
                i,
                Statistic::PeakAcceleration,
                || None,
            );
        }
        if !model.roles.travel.is_empty() {
            r.suspension = Some(SuspensionTrack::new(model, values));
        }
        let dof = match ctx.comfort_dof {
            Some(name) => model.dof_index(name),
            None => metrics::comfort_dof(model),
        };
        r.comfort = dof
            .filter(|&j| j < model.dof_count())
            .map(|j| ComfortTrack::new(&WeightingFilter::new(&WK, dt), j, dt, true));
        r.force = Some(0.0);
        let mut tyres = TyreTracks::default();
        for t in model.tyres() {
            tyres.track(model, values, t.spring);
        }
        r.tyres = tyres.tracks;
        r
    }

    /// Whether a row must carry the outputs.
    fn needs_outputs(&self) -> bool {
        self.outputs.iter().any(|t| t.value)
            || self
                .suspension
                .as_ref()
                .is_some_and(|s| !s.outputs.is_empty())
    }

    /// Whether a row must carry the DOF accelerations.
    fn needs_accelerations(&self) -> bool {
        self.comfort.is_some() || self.outputs.iter().any(|t| t.acceleration.is_some())
    }

    /// Adds one row (its accelerations and outputs present where [`Reduction::needs_accelerations`]
    /// and [`Reduction::needs_outputs`] say).
    #[inline]
    pub(crate) fn observe(&mut self, row: &Row<'_>) {
        self.samples += 1;
        self.end = row.time;
        let (x, dx, y) = (row.states, row.accelerations, row.outputs);
        for t in &mut self.outputs {
            if t.value {
                let v = y[t.output];
                t.max = t.max.max(v);
                t.min = t.min.min(v);
                t.sum_sq += v * v;
                if let Some(st) = t.settling.as_mut() {
                    st.observe(row.index, v);
                }
            }
            if let Some(acc) = t.acceleration.as_mut() {
                let a = combine(&acc.terms, |j| dx[j]);
                acc.peak = acc.peak.max(a.abs());
                acc.sum_sq += a * a;
            }
        }
        if let Some(sus) = self.suspension.as_mut() {
            for (a, &limit) in sus.actuators.iter().zip(&sus.limits) {
                let mut d = combine(&a.up, |j| x[2 * j]);
                d -= combine(&a.low, |j| x[2 * j]);
                // + 1 * w for a road at the upper end, + (-1) * w at the lower.
                if let Some(r) = a.up_road {
                    d += row.roads[r];
                }
                if let Some(r) = a.low_road {
                    d -= row.roads[r];
                }
                sus.min = sus.min.min(d);
                sus.max = sus.max.max(d);
                sus.within &= d.abs() <= limit;
            }
            let limits = &sus.limits[sus.actuators.len()..];
            for (&o, &limit) in sus.outputs.iter().zip(limits) {
                sus.min = sus.min.min(y[o]);
                sus.max = sus.max.max(y[o]);
                sus.within &= y[o].abs() <= limit;
            }
        }
        if let Some(c) = self.comfort.as_mut() {
            c.observe(dx[c.dof], self.dt);
        }
        if let Some(f) = self.force.as_mut() {
            for u in row.controls {
                *f = f.max(u.abs());
            }
        }
        for t in &mut self.tyres {
            let load = &t.load;
            let z: f64 = load.terms.iter().map(|&(j, c)| c * x[2 * j]).sum();
            let v: f64 = load.terms.iter().map(|&(j, c)| c * x[2 * j + 1]).sum();
            let w = row.roads[load.road];
            let wr = row.road_rates[load.road];
            let d = load.stiffness * (w - z) + load.damping * (wr - v);
            t.max_abs = t.max_abs.max(d.abs());
            t.min = t.min.min(d);
            t.sum_sq += d * d;
            if t.lift_off.is_none() && load.static_load + d < 0.0 {
                t.lift_off = Some(row.index);
            }
        }
    }

    /// The root mean square of values whose squares sum to `sum_sq` over every row.
    fn rms(&self, sum_sq: f64) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            (sum_sq / self.samples as f64).sqrt()
        }
    }

    /// Every statistic of an output's track.
    fn output(&self, t: &OutputTrack) -> OutputMetrics {
        let settle = t
            .settling
            .as_ref()
            .map(|s| s.finish(self.samples, self.dt, self.end));
        let acc = t.acceleration.as_ref();
        OutputMetrics {
            peak: t.max.abs().max(t.min.abs()),
            max: t.max,
            min: t.min,
            peak_to_peak: t.max - t.min,
            rms: self.rms(t.sum_sq),
            overshoot: settle.and_then(|s| s.0),
            settling_time: settle.and_then(|s| s.1),
            peak_acceleration: acc.map(|a| a.peak),
            rms_acceleration: acc.map(|a| self.rms(a.sum_sq)),
        }
    }

    /// a_w, crest factor, MTVV and VDV of the comfort track.
    fn comfort(&self, c: &ComfortTrack) -> [f64; 4] {
        let a_w = self.rms(c.sum_sq);
        let crest = if a_w > 0.0 { c.peak / a_w } else { 0.0 };
        [a_w, crest, c.mtvv, (c.sum_4 * self.dt).powf(0.25)]
    }

    /// A tyre's values, with its RMS dynamic load, N.
    fn tyre(&self, t: &TyreTrack) -> (TyreLoad, f64) {
        let static_load = t.load.static_load;
        let r = self.rms(t.sum_sq);
        let load = TyreLoad {
            static_load,
            max_dynamic_load: t.max_abs,
            max_load_ratio: t.max_abs / static_load,
            rms_load_ratio: r / static_load,
            min_total_load: static_load + t.min,
            leaves_road: t.lift_off.is_some(),
            lift_off_time: t.lift_off.map(|i| i as f64 * self.dt),
        };
        (load, r)
    }

    /// The values of `picks`, in their order (`None` where a metric is undefined for this run).
    fn pick(&self, picks: &[Pick]) -> Vec<Option<f64>> {
        picks
            .iter()
            .map(|pick| match *pick {
                Pick::Output(k, statistic) => {
                    let o = self.output(&self.outputs[k]);
                    match statistic {
                        Statistic::Peak => Some(o.peak),
                        Statistic::Max => Some(o.max),
                        Statistic::Min => Some(o.min),
                        Statistic::PeakToPeak => Some(o.peak_to_peak),
                        Statistic::Rms => Some(o.rms),
                        Statistic::Overshoot => o.overshoot,
                        Statistic::SettlingTime => o.settling_time,
                        Statistic::PeakAcceleration => o.peak_acceleration,
                        Statistic::RmsAcceleration => o.rms_acceleration,
                    }
                }
                Pick::Suspension(s) => self.suspension.as_ref().map(|t| match s {
                    SuspensionStatistic::Min => t.min,
                    SuspensionStatistic::Max => t.max,
                    SuspensionStatistic::Peak => t.min.abs().max(t.max.abs()),
                    SuspensionStatistic::Range => t.max - t.min,
                }),
                Pick::Comfort(s) => self.comfort.as_ref().map(|c| {
                    let [a_w, crest, mtvv, vdv] = self.comfort(c);
                    match s {
                        ComfortStatistic::AW => a_w,
                        ComfortStatistic::CrestFactor => crest,
                        ComfortStatistic::Mtvv => mtvv,
                        ComfortStatistic::Vdv => vdv,
                    }
                }),
                Pick::Force => self.force,
                Pick::Tyre(k, s) => k.map(|k| {
                    let (t, rms) = self.tyre(&self.tyres[k]);
                    match s {
                        TyreStatistic::StaticLoad => Some(t.static_load),
                        TyreStatistic::MaxDynamicLoad => Some(t.max_dynamic_load),
                        TyreStatistic::RmsDynamicLoad => Some(rms),
                        TyreStatistic::MaxLoadRatio => Some(t.max_load_ratio),
                        TyreStatistic::RmsLoadRatio => Some(t.rms_load_ratio),
                        TyreStatistic::MinTotalLoad => Some(t.min_total_load),
                        TyreStatistic::LiftOffTime => t.lift_off_time,
                    }
                })?,
            })
            .collect()
    }

    /// Every metric of a reduction made by [`Reduction::everything`] for `model`.
    pub(crate) fn metrics(&self, model: &Model) -> Metrics {
        let outputs = self
            .outputs
            .iter()
            .map(|t| (model.outputs[t.output].name.clone(), self.output(t)))
            .collect();
        let suspension_deflection = self.suspension.as_ref().map(|s| {
            let measured = model
                .roles
                .travel
                .iter()
                .map(|t| match t.of {
                    TravelOf::Actuator(a) => {
                        let a = &model.actuators[a];
                        format!("{} - {}", a.upper.name, a.lower.name)
                    }
                    TravelOf::Output(o) => model.outputs[o].name.clone(),
                })
                .collect();
            let limit = model.travel_limit().unwrap_or(f64::INFINITY);
            DeflectionMetrics {
                min: s.min,
                max: s.max,
                peak: s.min.abs().max(s.max.abs()),
                limit,
                within_limit: s.within,
                measured,
            }
        });
        let iso2631 = self.comfort.as_ref().map(|c| {
            let [a_w, crest_factor, mtvv, vdv] = self.comfort(c);
            let comfort = iso2631::Comfort::of(a_w);
            let category = comfort
                .iter()
                .map(|c| c.label())
                .collect::<Vec<_>>()
                .join(" / ");
            Comfort {
                location: model.dofs[c.dof].name.clone(),
                evaluation: Evaluation {
                    weighting: "Wk",
                    a_w,
                    crest_factor,
                    basic_method_applies: crest_factor <= 9.0,
                    mtvv,
                    vdv,
                    comfort,
                    category,
                    duration: self.dt * self.samples as f64,
                },
            }
        });
        let tyre_load = self
            .tyres
            .iter()
            .map(|t| (model.elements[t.load.element].name.clone(), self.tyre(t).0))
            .collect();
        Metrics {
            metrics: Named(outputs),
            suspension_deflection,
            iso2631,
            max_force: self.force.unwrap_or(0.0),
            tyre_load: Named(tyre_load),
        }
    }
}

/// An [`Observer`] that reduces a run to the selected metrics as it goes (see the module
/// documentation); [`Reducer::finish`] gives them in the selection's order.
pub struct Reducer<M: StateSpace> {
    reduction: Reduction,
    derive: Derive<M>,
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
        let mut r = Reduction::empty(selection.dt());
        let mut picks = Vec::with_capacity(selection.len());
        let mut tyres = TyreTracks::default();
        for q in selection.quantities() {
            let pick = match q {
                Quantity::Output { output, statistic } => {
                    let k = track_output(&mut r.outputs, model, values, output, statistic, || {
                        transient.zip(gain(output))
                    });
                    Pick::Output(k, statistic)
                }
                Quantity::Suspension(s) => Pick::Suspension(s),
                Quantity::Comfort(s) => Pick::Comfort(s),
                Quantity::MaxForce => Pick::Force,
                Quantity::Tyre { element, statistic } => {
                    Pick::Tyre(tyres.track(model, values, element), statistic)
                }
            };
            picks.push(pick);
        }
        r.tyres = tyres.tracks;
        r.suspension = wants(&|q| matches!(q, Quantity::Suspension(_)))
            .then(|| SuspensionTrack::new(model, values));
        let mtvv = wants(&|q| q == Quantity::Comfort(ComfortStatistic::Mtvv));
        r.comfort = match (selection.filter(), selection.comfort_dof()) {
            (Some(f), Some(dof)) => Some(ComfortTrack::new(f, dof, selection.dt(), mtvv)),
            _ => None,
        };
        r.force = wants(&|q| q == Quantity::MaxForce).then_some(0.0);
        let derive = Derive::new(system, r.needs_accelerations(), r.needs_outputs());
        Reducer {
            reduction: r,
            derive,
            picks,
        }
    }

    /// The metrics, in the selection's order (`None` where a metric is undefined for this run).
    pub fn finish(self) -> Vec<Option<f64>> {
        self.reduction.pick(&self.picks)
    }
}

impl<M: StateSpace> Observer<M> for Reducer<M> {
    #[inline]
    fn observe(&mut self, model: &M, s: &Sample<'_, M::State>) {
        let row = self.derive.row(model, s);
        self.reduction.observe(&row);
    }
}

/// An [`Observer`] that reduces a single run to every metric of [`Metrics`] as it goes, in memory
/// independent of the run's length, and hands every row to a [`RowSink`] (`()` for none).
pub struct MetricsReducer<'a, M: StateSpace, S: RowSink> {
    model: &'a Model,
    reduction: Reduction,
    derive: Derive<M>,
    sink: &'a mut S,
}

impl<'a, M: StateSpace, S: RowSink> MetricsReducer<'a, M, S> {
    /// A reducer for one run of `system` (the model and parameter values of `ctx`) with steps of `dt`;
    /// shows `sink` the columns first.
    pub fn new(system: &M, ctx: &Context<'a>, dt: f64, sink: &'a mut S) -> Self {
        sink.begin(&Columns::of(system));
        MetricsReducer {
            model: ctx.model,
            reduction: Reduction::everything(ctx, dt),
            // The sink sees whole rows.
            derive: Derive::new(system, true, true),
            sink,
        }
    }

    /// Every metric of the run.
    pub fn finish(self) -> Metrics {
        self.reduction.metrics(self.model)
    }
}

impl<M: StateSpace, S: RowSink> Observer<M> for MetricsReducer<'_, M, S> {
    #[inline]
    fn observe(&mut self, model: &M, s: &Sample<'_, M::State>) {
        let row = self.derive.row(model, s);
        self.reduction.observe(&row);
        self.sink.row(&row);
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
