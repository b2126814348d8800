//! The online reducer: an observer that reduces a run to the selected metrics as it goes.

use crate::model::{Model, Tyre};
use crate::study::metrics::output_is_length;
use crate::study::terms::{
    ActuatorTerms, TyreTerms, acceleration_terms, actuator_terms, static_deflection, tyre_terms,
};
use crate::study::{
    ComfortStatistic, Quantity, Selection, Statistic, SuspensionStatistic, TyreStatistic,
};
use crate::system::NumericSystem;
use crate::system::state_space::{Input, StateSpace};
use crate::time::control::Controller;
use crate::time::iso2631::WeightingFilter;
use crate::time::metrics::{SETTLING_BAND, static_gains};
use crate::time::road::{RoadInput, Transient};
use crate::time::simulate::{Observer, Options, Sample, SimulateError, Simulation};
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
    /// Every actuator's deflection, or the `suspension_deflection` output without an actuator.
    fn new(model: &Model, values: &[f64]) -> Self {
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
        let mut tyres = TyreTracks::default();
        for q in selection.quantities() {
            let pick = match q {
                Quantity::Output { output, statistic } => {
                    let k = track_output(&mut outputs, model, values, output, statistic, || {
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
        let suspension = wants(&|q| matches!(q, Quantity::Suspension(_)))
            .then(|| SuspensionTrack::new(model, values));
        let mtvv = wants(&|q| q == Quantity::Comfort(ComfortStatistic::Mtvv));
        let comfort = match (selection.filter(), selection.comfort_dof()) {
            (Some(f), Some(dof)) => Some(ComfortTrack::new(f, dof, selection.dt(), mtvv)),
            _ => None,
        };
        let needs_output = outputs.iter().any(|t| t.value)
            || suspension.as_ref().is_some_and(|s| s.output.is_some());
        let needs_derivative =
            comfort.is_some() || outputs.iter().any(|t| t.acceleration.is_some());
        Reducer {
            dt: selection.dt(),
            samples: 0,
            output: needs_output.then(|| system.zero_output()),
            derivative: needs_derivative.then(|| system.zero_state()),
            outputs,
            suspension,
            comfort,
            force: wants(&|q| q == Quantity::MaxForce).then_some(0.0),
            tyres: tyres.tracks,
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
                    let static_load = t.load.static_load;
                    let r = rms(t.sum_sq);
                    match s {
                        TyreStatistic::StaticLoad => Some(static_load),
                        TyreStatistic::MaxDynamicLoad => Some(t.max_abs),
                        TyreStatistic::RmsDynamicLoad => Some(r),
                        TyreStatistic::MaxLoadRatio => Some(t.max_abs / static_load),
                        TyreStatistic::RmsLoadRatio => Some(r / static_load),
                        TyreStatistic::MinTotalLoad => Some(static_load + t.min),
                        TyreStatistic::LiftOffTime => t.lift_off.map(|i| i as f64 * self.dt),
                    }
                }),
            })
            .collect()
    }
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
            let load = &t.load;
            let z: f64 = load.terms.iter().map(|&(j, c)| c * x[2 * j]).sum();
            let v: f64 = load.terms.iter().map(|&(j, c)| c * x[2 * j + 1]).sum();
            let w = s.roads[load.road];
            let wr = s.road_rates[load.road];
            let d = load.stiffness * (w - z) + load.damping * (wr - v);
            t.max_abs = t.max_abs.max(d.abs());
            t.min = t.min.min(d);
            t.sum_sq += d * d;
            if t.lift_off.is_none() && load.static_load + d < 0.0 {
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
