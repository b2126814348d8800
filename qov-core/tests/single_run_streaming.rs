//! A single run measured as it goes, keeping nothing ([`Plant::stream_plan`], [`Plant::simulate_summary`]),
//! against the same run recorded ([`Plant::simulate_plan`]): the metrics against passes over the recorded
//! arrays written here from the definitions of `time::metrics` (an independent computation), every metric
//! bit for bit; the rows handed on against the recorded rows, bit for bit; and the recorded path's own
//! metrics against the streamed ones.

use qov_core::Plant;
use qov_core::assembly::dense;
use qov_core::model::{DofKind, Kinematics, Measure, Model};
use qov_core::system::NumericSystem;
use qov_core::time::controller_spec::ControllerSpec;
use qov_core::time::iso2631::{self, WK};
use qov_core::time::metrics::{
    self, Comfort, DEFLECTION_LIMIT, DeflectionMetrics, GRAVITY, Metrics, Named, OutputMetrics,
    SETTLING_BAND, TyreLoad,
};
use qov_core::time::road::Transient;
use qov_core::time::road_spec::RoadSpec;
use qov_core::time::simulate::{Columns, Integrator, Options, Row, RowSink, Trajectory};
use serde_json::Value;

const QUARTER_7DOF: &str = include_str!("../../models/quarter-7dof.qov");
const QUARTER_2DOF: &str = include_str!("../../models/quarter-2dof.qov");

// ---- The reference: every metric by passes over the recorded arrays -------------------------------

fn terms(model: &Model, values: &[f64], k: &Kinematics) -> Vec<(usize, f64)> {
    let lookup = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
    k.dofs
        .iter()
        .map(|(j, c)| (*j, c.evaluate(&lookup)))
        .collect()
}

fn is_length(model: &Model, k: &Kinematics) -> bool {
    k.dofs
        .iter()
        .all(|(j, _)| model.dofs[*j].kind == DofKind::Heave)
}

fn rms(values: &[f64]) -> f64 {
    let sum = values.iter().fold(0.0, |s, v| s + v * v);
    if values.is_empty() {
        0.0
    } else {
        (sum / values.len() as f64).sqrt()
    }
}

fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// sum of c * series(j), from 0 in the terms' order.
fn combine(n: usize, terms: &[(usize, f64)], series: &dyn Fn(usize) -> Vec<f64>) -> Vec<f64> {
    let mut out = vec![0.0; n];
    for &(j, c) in terms {
        for (o, v) in out.iter_mut().zip(series(j)) {
            *o += c * v;
        }
    }
    out
}

/// -C A^-1 Bw 1 + Dw 1: every output's static gain to a unit height on every road.
fn static_gains(n: &NumericSystem) -> Option<Vec<f64>> {
    let w = nalgebra::DVector::from_element(n.bw.ncols(), 1.0);
    let x = n.a.clone().lu().solve(&-(&n.bw * &w))?;
    Some((&n.c * x + &n.dw * w).iter().copied().collect())
}

fn output(
    y: &[f64],
    times: &[f64],
    length: bool,
    gain: Option<f64>,
    transient: Option<Transient>,
    acceleration: Option<Vec<f64>>,
) -> OutputMetrics {
    let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = y.iter().copied().fold(f64::INFINITY, f64::min);
    let (mut overshoot, mut settling_time) = (None, None);
    if let (Some(tr), Some(g)) = (transient, gain)
        && tr.height != 0.0
        && times.last().is_some_and(|&end| end > tr.start)
    {
        let (reference, final_value) = (g * tr.height, g * tr.final_height);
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
        let band = SETTLING_BAND * if length { tr.height.abs() } else { largest };
        settling_time = match y.iter().rposition(|v| (v - final_value).abs() > band) {
            None => Some(0.0),
            Some(i) if i + 1 == y.len() => None,
            Some(i) => Some((times[i + 1] - tr.start).max(0.0)),
        };
    }
    OutputMetrics {
        peak: max.abs().max(min.abs()),
        max,
        min,
        peak_to_peak: max - min,
        rms: rms(y),
        overshoot,
        settling_time,
        peak_acceleration: acceleration.as_deref().map(max_abs),
        rms_acceleration: acceleration.as_deref().map(rms),
    }
}

/// Every metric of `t`, a recorded run of `plant`, from its arrays.
fn reference(plant: &Plant, transient: Option<Transient>, t: &Trajectory) -> Metrics {
    let (model, values) = (plant.model(), plant.parameters().values());
    let n = t.len();
    let gains = static_gains(&plant.numeric());
    let dof = |j: usize| -> Vec<f64> { t.state(2 * j).collect() };
    let acc = |j: usize| -> Vec<f64> { t.acceleration(j).collect() };
    let mut outputs = Vec::new();
    for (i, o) in model.outputs.iter().enumerate() {
        let y: Vec<f64> = t.output(i).collect();
        let (length, acceleration) = match &o.measure {
            Measure::Displacement(p) => (
                is_length(model, &p.kinematics),
                p.kinematics
                    .road
                    .is_none()
                    .then(|| combine(n, &terms(model, values, &p.kinematics), &acc)),
            ),
            Measure::Deflection(p, q) => {
                let mut both = terms(model, values, &p.kinematics);
                both.extend(
                    terms(model, values, &q.kinematics)
                        .into_iter()
                        .map(|(j, c)| (j, -c)),
                );
                (
                    is_length(model, &p.kinematics) && is_length(model, &q.kinematics),
                    (p.kinematics.road.is_none() && q.kinematics.road.is_none())
                        .then(|| combine(n, &both, &acc)),
                )
            }
            _ => (false, None),
        };
        let gain = gains.as_ref().map(|g| g[i]);
        let m = output(&y, &t.times, length, gain, transient, acceleration);
        outputs.push((o.name.clone(), m));
    }
    let mut deflections: Vec<(String, Vec<f64>)> = Vec::new();
    for a in &model.actuators {
        let up = combine(n, &terms(model, values, &a.upper.kinematics), &dof);
        let low = combine(n, &terms(model, values, &a.lower.kinematics), &dof);
        let mut d: Vec<f64> = up.iter().zip(&low).map(|(u, l)| u - l).collect();
        for (road, sign) in [
            (a.upper.kinematics.road, 1.0),
            (a.lower.kinematics.road, -1.0),
        ] {
            if let Some(r) = road {
                for (v, w) in d.iter_mut().zip(t.road(r)) {
                    *v += sign * w;
                }
            }
        }
        deflections.push((format!("{} - {}", a.upper.name, a.lower.name), d));
    }
    if deflections.is_empty()
        && let Some(y) = t.output_by_name("suspension_deflection")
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
    let iso2631 = metrics::comfort_dof(model).map(|j| Comfort {
        location: model.dofs[j].name.clone(),
        evaluation: iso2631::evaluate(&WK, "Wk", &acc(j), t.interval),
    });
    Metrics {
        metrics: Named(outputs),
        suspension_deflection,
        iso2631,
        max_force: max_abs(&t.controls),
        tyre_load: Named(tyres(plant, t)),
    }
}

fn tyres(plant: &Plant, t: &Trajectory) -> Vec<(String, TyreLoad)> {
    let (model, values) = (plant.model(), plant.parameters().values());
    let mut weight = nalgebra::DVector::zeros(model.dof_count());
    for (j, d) in model.dofs.iter().enumerate() {
        if d.kind == DofKind::Heave {
            weight[j] = -GRAVITY * values[d.inertia];
        }
    }
    let stiffness = dense::assemble(model, values).stiffness;
    let q = stiffness.lu().solve(&weight).expect("K is regular");
    let (ns, nr) = (t.state_names.len(), t.road_names.len());
    let mut out = Vec::new();
    for tyre in model.tyres() {
        let e = &model.elements[tyre.spring];
        let k = e.coefficient.value(values);
        let body = terms(model, values, &tyre.body.kinematics);
        let static_load = -k * body.iter().map(|&(j, c)| c * q[j]).sum::<f64>();
        let damping = tyre.damping(model, values);
        let dynamic: Vec<f64> = (0..t.len())
            .map(|s| {
                let x = &t.states[s * ns..(s + 1) * ns];
                let z: f64 = body.iter().map(|&(j, c)| c * x[2 * j]).sum();
                let v: f64 = body.iter().map(|&(j, c)| c * x[2 * j + 1]).sum();
                let (w, wr) = (
                    t.roads[s * nr + tyre.road],
                    t.road_rates[s * nr + tyre.road],
                );
                k * (w - z) + damping * (wr - v)
            })
            .collect();
        let max_dynamic_load = max_abs(&dynamic);
        let lift_off = dynamic.iter().position(|d| static_load + d < 0.0);
        out.push((
            e.name.clone(),
            TyreLoad {
                static_load,
                max_dynamic_load,
                max_load_ratio: max_dynamic_load / static_load,
                rms_load_ratio: rms(&dynamic) / static_load,
                min_total_load: static_load + dynamic.iter().copied().fold(f64::INFINITY, f64::min),
                leaves_road: lift_off.is_some(),
                lift_off_time: lift_off.map(|i| t.times[i]),
            },
        ));
    }
    out
}

// ---- Comparison ------------------------------------------------------------------------------------

/// Panics at the first place where `a` and `b` differ, numbers compared bit for bit; returns how many
/// numbers were compared.
fn same_bits(path: &str, a: &Value, b: &Value) -> usize {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert_eq!(x.to_bits(), y.to_bits(), "{path}: {x:e} against {y:e}");
            1
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys = |m: &serde_json::Map<String, Value>| m.keys().cloned().collect::<Vec<_>>();
            assert_eq!(keys(x), keys(y), "{path}: keys");
            x.iter()
                .map(|(k, v)| same_bits(&format!("{path}.{k}"), v, &y[k]))
                .sum()
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: lengths");
            x.iter()
                .zip(y)
                .enumerate()
                .map(|(i, (u, v))| same_bits(&format!("{path}[{i}]"), u, v))
                .sum()
        }
        _ => {
            assert_eq!(a, b, "{path}");
            0
        }
    }
}

fn json(m: &Metrics) -> Value {
    serde_json::to_value(m).unwrap()
}

/// Keeps every row handed on, flat, as a trajectory keeps them.
#[derive(Default)]
struct Rows {
    columns: Option<Columns>,
    index: Vec<usize>,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl RowSink for Rows {
    fn begin(&mut self, columns: &Columns) {
        assert!(self.columns.is_none(), "begin is called once");
        self.columns = Some(columns.clone());
    }

    fn row(&mut self, r: &Row<'_>) {
        self.index.push(r.index);
        self.times.push(r.time);
        for part in [
            r.roads,
            r.road_rates,
            r.states,
            r.accelerations,
            r.controls,
            r.outputs,
        ] {
            self.values.extend_from_slice(part);
        }
    }
}

fn plant(text: &str) -> Plant {
    Plant::from_text("model.qov", text).unwrap()
}

/// Runs `road` with `controller` recorded and streamed, and checks every metric and row; returns the
/// number of values compared.
fn check(text: &str, road: RoadSpec, controller: ControllerSpec, options: Options) -> usize {
    let plant = plant(text);
    let plan = plant.run_plan(&road, &controller, options).unwrap();
    let transient = plan.road.profile().transient();
    let (recorded, _) = plant.simulate_plan(&plan, Trajectory::default()).unwrap();
    let t = &recorded.trajectory;
    let mut rows = Rows::default();
    let (streamed, _) = plant.stream_plan(&plan, &mut rows).unwrap();
    let what = format!("{} {road} {controller:?}", plant.model().name);

    // The rows handed on are the recorded rows.
    assert_eq!(rows.columns, Some(t.columns()), "{what}: columns");
    assert_eq!(rows.index, (0..t.len()).collect::<Vec<_>>(), "{what}");
    let mut flat = Vec::new();
    for i in 0..t.len() {
        let r = t.row(i);
        assert_eq!(
            rows.times[i].to_bits(),
            r.time.to_bits(),
            "{what}: time {i}"
        );
        for part in [
            r.roads,
            r.road_rates,
            r.states,
            r.accelerations,
            r.controls,
            r.outputs,
        ] {
            flat.extend_from_slice(part);
        }
    }
    assert_eq!(flat.len(), rows.values.len());
    for (k, (a, b)) in flat.iter().zip(&rows.values).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "{what}: value {k}");
    }

    // Every metric, bit for bit, against the passes over the arrays and the recorded path's own.
    let want = json(&reference(&plant, transient, t));
    let n = same_bits(&what, &want, &json(&streamed.metrics));
    same_bits(&what, &json(&recorded.metrics), &json(&streamed.metrics));
    let summary = plant.simulate_summary(road, controller, options).unwrap();
    same_bits(&what, &want, &json(summary.metrics()));
    n
}

fn options(duration: f64, dt: f64, integrator: Integrator) -> Options {
    Options {
        dt,
        duration,
        integrator,
    }
}

#[test]
fn quarter_7dof_over_the_bump_streamed_equals_recorded_bit_for_bit() {
    for controller in [ControllerSpec::passive(), ControllerSpec::skyhook(5000.0)] {
        let n = check(
            QUARTER_7DOF,
            RoadSpec::bump(),
            controller,
            options(3.0, 1e-3, Integrator::Rk4),
        );
        // 15 outputs of nine values each, the deflection, comfort, the force and the tyre.
        assert!(n > 130, "{n} values");
    }
}

#[test]
fn quarter_7dof_on_a_random_road_streamed_equals_recorded_bit_for_bit() {
    let road = RoadSpec::iso8608().with("class", "D").unwrap();
    for controller in [ControllerSpec::passive(), ControllerSpec::skyhook(5000.0)] {
        check(
            QUARTER_7DOF,
            road.clone(),
            controller,
            options(2.0, 1e-3, Integrator::Zoh),
        );
    }
}

#[test]
fn a_step_that_settles_and_a_tyre_that_lifts_off_streamed_equal_recorded() {
    // A 10 cm step with a fast rise: outputs settle (relative bands included) and the tyre leaves the
    // road, so settling and lift-off times are numbers.
    let road = RoadSpec::step()
        .with("height", 0.1)
        .unwrap()
        .with("rise", 0.005)
        .unwrap();
    let plant = plant(QUARTER_2DOF);
    let summary = plant
        .simulate_summary(
            road.clone(),
            ControllerSpec::passive(),
            options(4.0, 1e-3, Integrator::Rk4),
        )
        .unwrap();
    let m = summary.metrics();
    assert!(
        m.metrics
            .0
            .iter()
            .any(|(_, o)| o.settling_time.is_some_and(|t| t > 0.0))
    );
    assert!(
        m.tyre_load.0.iter().any(|(_, t)| t.lift_off_time.is_some()),
        "{m:?}"
    );
    check(
        QUARTER_2DOF,
        road,
        ControllerSpec::skyhook(3000.0),
        options(4.0, 1e-3, Integrator::Zoh),
    );
    check(
        QUARTER_2DOF,
        RoadSpec::step()
            .with("height", 0.1)
            .unwrap()
            .with("rise", 0.005)
            .unwrap(),
        ControllerSpec::passive(),
        options(4.0, 1e-3, Integrator::Rk4),
    );
}
