//! Time-domain metrics of simulated outputs: peak, overshoot, settling time, RMS, ride and road holding.
//!
//! Definitions (all over the recorded run):
//!
//! - `peak` is the largest absolute value, `peak_to_peak` max - min, `rms` the root mean square.
//! - For a bump or step road of height h starting at t0, every output has a quasi-static reference
//!   g h, with g its static gain to the road (from -C A^-1 Bw + Dw: 1 for a body's displacement, 0 for a
//!   deflection or an acceleration), and a final value g h_final (h for a step, 0 after a bump).
//!   - `overshoot` (displacement and deflection outputs only, in metres of road) is the largest excursion
//!     beyond the reference in the input's direction, as a fraction of h: max s (y - g h) / |h|, s = sign h.
//!     For a step this is the classical overshoot; for a bump it says how far the output rises above
//!     the quasi-static response to the bump's top (negative when it stays below it).
//!   - `settling_time` is the time from t0 after which the output stays within a band around its final
//!     value: 2 % of |h| for displacements and deflections, 2 % of the output's own largest deviation for
//!     other outputs; `null` if it has not settled by the end of the run, 0 if it never left the band.
//!   - For other roads, and for a run that ends before the bump or step starts, both are `null` (the
//!     simulation entry points refuse such a run: [`crate::time::run::check`]).
//! - `peak_acceleration` and `rms_acceleration` are those of the output's own second derivative, for
//!   outputs that are displacements or deflections of bodies (a DOF's displacement gives that DOF's
//!   acceleration); `null` for the others.
//! - `suspension_deflection` is the displacement of each actuator's upper end minus its lower end
//!   (zsp - zu for the quarter models): its range over the run against the +-2.5 cm limit.
//! - Tyre load: every spring with one end on a road is a tyre. Its dynamic load is k (z_road - z_body)
//!   (plus c (v_road - v_body) for a damper between the same two places), compression positive; its
//!   static load is the spring force under gravity (g = 9.80665 m/s^2 on every body's mass), from the
//!   static deflection K q = -M g: for a quarter model this is the total mass times g. The tyre would
//!   leave the road when static + dynamic load < 0 (the linear model itself keeps it attached).
//! - `iso2631` is the ISO 2631-1 Wk evaluation of the seat's vertical acceleration (the body named
//!   `seat`; failing that the body the first actuator's upper end is on, the sprung mass).

use crate::assembly::dense;
use crate::lang::diagnostic::UnknownName;
use crate::model::{DofKind, Kinematics, Measure, Model};
use crate::system::NumericSystem;
use crate::time::iso2631::{self, Evaluation, WK};
use crate::time::road::Transient;
use crate::time::simulate::Trajectory;
use serde::Serialize;
use serde::ser::SerializeMap;

/// Standard gravity, m/s^2.
pub const GRAVITY: f64 = 9.806_65;

/// The suspension deflection limit of the paper's criterion 4, m.
pub const DEFLECTION_LIMIT: f64 = 0.025;

/// The settling band, as a fraction.
pub const SETTLING_BAND: f64 = 0.02;

/// Name-value pairs serialised as a JSON object in their order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Named<T>(pub Vec<(String, T)>);

impl<T> Named<T> {
    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<&T> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
}

impl<T: Serialize> Serialize for Named<T> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// The metrics of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputMetrics {
    /// Largest absolute value.
    pub peak: f64,
    /// Largest value.
    pub max: f64,
    /// Smallest value.
    pub min: f64,
    /// max - min.
    pub peak_to_peak: f64,
    /// Root mean square.
    pub rms: f64,
    /// Overshoot as a fraction of the bump or step height (see the module documentation).
    pub overshoot: Option<f64>,
    /// 2 % settling time from the input's start, s.
    pub settling_time: Option<f64>,
    /// Largest absolute acceleration of the output, m/s^2.
    pub peak_acceleration: Option<f64>,
    /// RMS acceleration of the output, m/s^2.
    pub rms_acceleration: Option<f64>,
}

/// The suspension deflection's range against the limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeflectionMetrics {
    /// Smallest deflection (largest compression), m.
    pub min: f64,
    /// Largest deflection (largest extension), m.
    pub max: f64,
    /// Largest absolute deflection, m.
    pub peak: f64,
    /// The limit, m.
    pub limit: f64,
    /// Whether -limit <= deflection <= limit throughout.
    pub within_limit: bool,
    /// The deflections measured: one per actuator (`upper - lower`), or the model's
    /// `suspension_deflection` output.
    pub measured: Vec<String>,
}

/// Dynamic tyre load against the static load.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TyreLoad {
    /// Static load under gravity, N (compression positive).
    pub static_load: f64,
    /// Largest absolute dynamic load, N.
    pub max_dynamic_load: f64,
    /// Largest |dynamic| / static.
    pub max_load_ratio: f64,
    /// RMS dynamic / static.
    pub rms_load_ratio: f64,
    /// Smallest total (static + dynamic) load, N.
    pub min_total_load: f64,
    /// Whether the total load went below zero: the tyre would leave the road.
    pub leaves_road: bool,
    /// When it first would, s.
    pub lift_off_time: Option<f64>,
}

/// The ISO 2631-1 evaluation and where it was taken.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comfort {
    /// The DOF whose acceleration was weighted.
    pub location: String,
    /// The evaluation.
    #[serde(flatten)]
    pub evaluation: Evaluation,
}

/// Everything measured on one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Per output, in the model's output order.
    pub metrics: Named<OutputMetrics>,
    /// Suspension deflection range; `null` when the model has neither an actuator nor a
    /// `suspension_deflection` output.
    pub suspension_deflection: Option<DeflectionMetrics>,
    /// Comfort at the seat.
    pub iso2631: Option<Comfort>,
    /// Largest absolute actuator force, N.
    pub max_force: f64,
    /// Per tyre (a spring to a road), by element name.
    pub tyre_load: Named<TyreLoad>,
}

impl Metrics {
    /// The metrics of output `name`, or an error naming the outputs there are.
    pub fn output(&self, name: &str) -> Result<&OutputMetrics, UnknownName> {
        self.metrics.get(name).ok_or_else(|| {
            UnknownName::new(
                "output",
                name,
                self.metrics.0.iter().map(|(n, _)| n.as_str()),
            )
        })
    }

    /// The load metrics of tyre `name` (a spring to a road, by element name).
    pub fn tyre(&self, name: &str) -> Result<&TyreLoad, UnknownName> {
        self.tyre_load.get(name).ok_or_else(|| {
            UnknownName::new(
                "tyre",
                name,
                self.tyre_load.0.iter().map(|(n, _)| n.as_str()),
            )
        })
    }
}

/// What the metrics need besides the trajectory.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// The model.
    pub model: &'a Model,
    /// Parameter values in declaration order.
    pub values: &'a [f64],
    /// The numeric system at those values.
    pub numeric: &'a NumericSystem,
    /// The bump or step, if the road is one.
    pub transient: Option<Transient>,
    /// The DOF to evaluate comfort at (default: see the module documentation).
    pub comfort_dof: Option<&'a str>,
}

/// A place's displacement as (state index, coefficient) pairs, and whether it involves a road.
fn displacement_terms(ctx: &Context<'_>, k: &Kinematics) -> (Vec<(usize, f64)>, Option<usize>) {
    let lookup = |name: &str| {
        ctx.model
            .parameter_index(name)
            .map_or(f64::NAN, |i| ctx.values[i])
    };
    (
        k.dofs
            .iter()
            .map(|(j, c)| (*j, c.evaluate(&lookup)))
            .collect(),
        k.road,
    )
}

fn is_length(model: &Model, k: &Kinematics) -> bool {
    k.dofs
        .iter()
        .all(|(j, _)| model.dofs[*j].kind == DofKind::Heave)
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
}

/// Static gain of every output to a unit height on every road channel (None if A is singular).
pub(crate) fn static_gains(numeric: &NumericSystem) -> Option<Vec<f64>> {
    let n = numeric.a.nrows();
    let w = nalgebra::DVector::from_element(numeric.bw.ncols(), 1.0);
    let rhs = -(&numeric.bw * &w);
    let x = if n == 0 {
        nalgebra::DVector::zeros(0)
    } else {
        numeric.a.clone().lu().solve(&rhs)?
    };
    let y = &numeric.c * x + &numeric.dw * w;
    Some(y.iter().copied().collect())
}

fn output_metrics(
    y: &[f64],
    times: &[f64],
    length: bool,
    gain: Option<f64>,
    transient: Option<Transient>,
    acceleration: Option<Vec<f64>>,
) -> OutputMetrics {
    let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = y.iter().copied().fold(f64::INFINITY, f64::min);
    let peak = max.abs().max(min.abs());
    let (mut overshoot, mut settling_time) = (None, None);
    // A run that ends before the bump or step starts has neither (`null`, not a number of it).
    let reached = |tr: &Transient| times.last().is_some_and(|&end| end > tr.start);
    if let (Some(tr), Some(g)) = (transient, gain)
        && tr.height != 0.0
        && reached(&tr)
    {
        let reference = g * tr.height;
        let final_value = g * tr.final_height;
        let sign = tr.height.signum();
        if length {
            let beyond = y
                .iter()
                .map(|v| sign * (v - reference))
                .fold(f64::NEG_INFINITY, f64::max);
            overshoot = Some(beyond / tr.height.abs());
        }
        let largest = y
            .iter()
            .map(|v| (v - final_value).abs())
            .fold(0.0, f64::max);
        let band = if length {
            SETTLING_BAND * tr.height.abs()
        } else {
            SETTLING_BAND * largest
        };
        let last_outside = y.iter().rposition(|v| (v - final_value).abs() > band);
        settling_time = match last_outside {
            None => Some(0.0),
            Some(i) if i + 1 == y.len() => None,
            Some(i) => Some((times[i + 1] - tr.start).max(0.0)),
        };
    }
    let (peak_acceleration, rms_acceleration) = match &acceleration {
        Some(a) => (
            Some(a.iter().fold(0.0f64, |m, v| m.max(v.abs()))),
            Some(rms(a.iter().copied())),
        ),
        None => (None, None),
    };
    OutputMetrics {
        peak,
        max,
        min,
        peak_to_peak: max - min,
        rms: rms(y.iter().copied()),
        overshoot,
        settling_time,
        peak_acceleration,
        rms_acceleration,
    }
}

/// The DOF comfort is evaluated at (see the module documentation).
pub fn comfort_dof(model: &Model) -> Option<usize> {
    if let Some(b) = model.bodies.iter().find(|b| b.name == "seat") {
        return b.dofs.first().copied();
    }
    if let Some(a) = model.actuators.first()
        && let Some((j, _)) = a.upper.kinematics.dofs.first()
    {
        return model.bodies[model.dofs[*j].body].dofs.first().copied();
    }
    model.dofs.iter().position(|d| d.kind == DofKind::Heave)
}

/// Computes every metric of a recorded run.
pub fn compute(ctx: &Context<'_>, trajectory: &Trajectory) -> Metrics {
    let model = ctx.model;
    let times = &trajectory.times;
    let nd = model.dof_count();
    let gains = static_gains(ctx.numeric);
    let dof_series = |j: usize| -> Vec<f64> { trajectory.state(2 * j).collect() };
    let acc_series = |j: usize| -> Vec<f64> { trajectory.acceleration(j).collect() };
    // Linear combination of DOF series.
    let combine = |terms: &[(usize, f64)], series: &dyn Fn(usize) -> Vec<f64>| -> Vec<f64> {
        let mut out = vec![0.0; times.len()];
        for &(j, c) in terms {
            for (o, v) in out.iter_mut().zip(series(j)) {
                *o += c * v;
            }
        }
        out
    };
    let kinematic = |measure: &Measure| -> Option<(Vec<(usize, f64)>, bool)> {
        match measure {
            Measure::Displacement(p) if p.kinematics.road.is_none() => Some((
                displacement_terms(ctx, &p.kinematics).0,
                is_length(model, &p.kinematics),
            )),
            Measure::Deflection(p, q)
                if p.kinematics.road.is_none() && q.kinematics.road.is_none() =>
            {
                let mut terms = displacement_terms(ctx, &p.kinematics).0;
                terms.extend(
                    displacement_terms(ctx, &q.kinematics)
                        .0
                        .into_iter()
                        .map(|(j, c)| (j, -c)),
                );
                Some((
                    terms,
                    is_length(model, &p.kinematics) && is_length(model, &q.kinematics),
                ))
            }
            _ => None,
        }
    };

    let mut metrics = Vec::new();
    for (i, out) in model.outputs.iter().enumerate() {
        let y: Vec<f64> = trajectory.output(i).collect();
        let length = match &out.measure {
            Measure::Displacement(p) => is_length(model, &p.kinematics),
            Measure::Deflection(p, q) => {
                is_length(model, &p.kinematics) && is_length(model, &q.kinematics)
            }
            _ => false,
        };
        let acceleration = kinematic(&out.measure).map(|(terms, _)| combine(&terms, &acc_series));
        let gain = gains.as_ref().map(|g| g[i]);
        metrics.push((
            out.name.clone(),
            output_metrics(&y, times, length, gain, ctx.transient, acceleration),
        ));
    }

    // Suspension deflection.
    let mut deflections: Vec<(String, Vec<f64>)> = Vec::new();
    for a in &model.actuators {
        let (up, up_road) = displacement_terms(ctx, &a.upper.kinematics);
        let (low, low_road) = displacement_terms(ctx, &a.lower.kinematics);
        let mut d = combine(&up, &dof_series);
        for (v, l) in d.iter_mut().zip(combine(&low, &dof_series)) {
            *v -= l;
        }
        for (road, sign) in [(up_road, 1.0), (low_road, -1.0)] {
            if let Some(r) = road {
                for (v, w) in d.iter_mut().zip(trajectory.road(r)) {
                    *v += sign * w;
                }
            }
        }
        deflections.push((format!("{} - {}", a.upper.name, a.lower.name), d));
    }
    if deflections.is_empty()
        && let Some(y) = trajectory.output_by_name("suspension_deflection")
    {
        deflections.push(("suspension_deflection".into(), y));
    }
    let suspension_deflection = (!deflections.is_empty()).then(|| {
        let all = deflections.iter().flat_map(|(_, d)| d.iter().copied());
        let (min, max) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        DeflectionMetrics {
            min,
            max,
            peak: min.abs().max(max.abs()),
            limit: DEFLECTION_LIMIT,
            within_limit: min >= -DEFLECTION_LIMIT && max <= DEFLECTION_LIMIT,
            measured: deflections.iter().map(|(n, _)| n.clone()).collect(),
        }
    });

    // Comfort.
    let comfort_index = match ctx.comfort_dof {
        Some(name) => model.dof_index(name),
        None => comfort_dof(model),
    };
    let iso2631 = comfort_index.filter(|&j| j < nd).map(|j| Comfort {
        location: model.dofs[j].name.clone(),
        evaluation: iso2631::evaluate(&WK, "Wk", &acc_series(j), trajectory.interval),
    });

    let max_force = trajectory
        .controls
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));

    Metrics {
        metrics: Named(metrics),
        suspension_deflection,
        iso2631,
        max_force,
        tyre_load: Named(tyre_loads(ctx, trajectory)),
    }
}

/// Static tyre loads and dynamic load series of every spring to a road.
fn tyre_loads(ctx: &Context<'_>, trajectory: &Trajectory) -> Vec<(String, TyreLoad)> {
    let model = ctx.model;
    let n = model.dof_count();
    let second = dense::assemble(model, ctx.values);
    // Static deflection under gravity: K q = -g m on the heave DOFs, K as the DOFs feel it at rest.
    let mut weight = nalgebra::DVector::zeros(n);
    for (j, d) in model.dofs.iter().enumerate() {
        if d.kind == DofKind::Heave {
            weight[j] = -GRAVITY * ctx.values[d.inertia];
        }
    }
    let Some(q_static) =
        dense::static_stiffness(model, &second).and_then(|k| k.lu().solve(&weight))
    else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for tyre in model.tyres() {
        let (e, road) = (&model.elements[tyre.spring], tyre.road);
        let k = e.coefficient.value(ctx.values);
        let (terms, _) = displacement_terms(ctx, &tyre.body.kinematics);
        let z_static: f64 = terms.iter().map(|&(j, c)| c * q_static[j]).sum();
        let static_load = -k * z_static;
        // A damper alongside adds c (v_road - v_body).
        let damping = tyre.damping(model, ctx.values);
        let ns = trajectory.state_names.len();
        let nr = trajectory.road_names.len();
        let dynamic: Vec<f64> = (0..trajectory.len())
            .map(|s| {
                let x = &trajectory.states[s * ns..(s + 1) * ns];
                let z: f64 = terms.iter().map(|&(j, c)| c * x[2 * j]).sum();
                let v: f64 = terms.iter().map(|&(j, c)| c * x[2 * j + 1]).sum();
                let w = trajectory.roads[s * nr + road];
                let wr = trajectory.road_rates[s * nr + road];
                k * (w - z) + damping * (wr - v)
            })
            .collect();
        let max_dynamic_load = dynamic.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let min_dynamic = dynamic.iter().copied().fold(f64::INFINITY, f64::min);
        let lift_off = dynamic.iter().position(|d| static_load + d < 0.0);
        out.push((
            e.name.clone(),
            TyreLoad {
                static_load,
                max_dynamic_load,
                max_load_ratio: max_dynamic_load / static_load,
                rms_load_ratio: rms(dynamic.iter().copied()) / static_load,
                min_total_load: static_load + min_dynamic,
                leaves_road: lift_off.is_some(),
                lift_off_time: lift_off.map(|i| trajectory.times[i]),
            },
        ));
    }
    out
}
