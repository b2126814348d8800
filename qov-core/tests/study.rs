//! Parameter studies: the metrics reduced on the fly against the metrics of the recorded trajectory of
//! the same run (every metric the models offer, on transient and random roads, both integrators, one and
//! several actuators), the run list (grid order, random draws, ranges refused), shards, the ordered
//! parallel driver, and merging shard CSVs back into the whole study's CSV byte for byte.

mod common;
use qov_core::Model;
use qov_core::study::{
    self, Design, Range, Reducer, RunList, Selection, Shard, StudyError, csv_header, csv_row,
    merge_csv, run_ordered,
};
use qov_core::system::state_space::RuntimeModel;
use qov_core::time::control::{
    ActuatorSensors, ControlError, Law, Limits, SkyhookVariant, Suspension,
};
use qov_core::time::metrics::{self, Context};
use qov_core::time::road::{Bump, Iso8608, Profile, RoadClass, RoadInput, Sine, SplitMix64, Step};
use qov_core::time::simulate::{Integrator, Options, Recorder, Simulation};
use serde_json::Value;
use std::sync::Arc;

const QUARTER_7DOF: &str = include_str!("../../models/quarter-7dof.qov");
const QUARTER_2DOF: &str = include_str!("../../models/quarter-2dof.qov");
const HALF_CAR: &str = include_str!("../../models/half-car.qov");
const FULL_CAR_PASSENGER: &str = include_str!("../../models/full-car-passenger.qov");

fn load(text: &str) -> (Model, RuntimeModel, Vec<f64>) {
    let (model, params, _, rt) = common::at_defaults("test.qov", text);
    let values = params.values().to_vec();
    (model, rt, values)
}

fn skyhook(model: &Model, values: &[f64]) -> Suspension {
    Suspension::new(
        model,
        values,
        Law::Skyhook {
            gain: 5000.0,
            variant: SkyhookVariant::default(),
        },
        Limits::default(),
    )
    .unwrap()
}

#[test]
fn a_suspension_on_shared_measurements_is_the_one_that_resolves_them_and_refuses_another_models() {
    // `qov sweep` resolves a parameter set's measurements once and shares them between its runs.
    let (model, _, values) = load(HALF_CAR);
    let law = Law::Skyhook {
        gain: 5000.0,
        variant: SkyhookVariant::default(),
    };
    let sensors: Arc<[ActuatorSensors]> = ActuatorSensors::resolve(&model, &values).into();
    let shared = Suspension::with_sensors(&model, law, Limits::default(), sensors).unwrap();
    assert_eq!(shared, skyhook(&model, &values));
    // The quarter car's one actuator's measurements, for the half car's two: refused.
    let (quarter, _, quarter_values) = load(QUARTER_2DOF);
    let other: Arc<[ActuatorSensors]> = ActuatorSensors::resolve(&quarter, &quarter_values).into();
    let e = Suspension::with_sensors(&model, law, Limits::default(), other).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::ActuatorCount {
                expected: 1,
                found: 2
            }
        ),
        "{e}"
    );
    // And the settings are checked as `Suspension::new` checks them.
    let limits = Limits {
        max_force: Some(-1.0),
        ..Limits::default()
    };
    let sensors: Arc<[ActuatorSensors]> = ActuatorSensors::resolve(&model, &values).into();
    assert!(Suspension::with_sensors(&model, law, limits, sensors).is_err());
}

/// The recorded metrics' value for a sweep metric name (as `qov sim`'s JSON has them).
fn recorded(json: &Value, name: &str) -> Option<f64> {
    let parts: Vec<&str> = name.split('.').collect();
    let v = match parts.as_slice() {
        ["max_force"] => json["max_force"].clone(),
        ["suspension", "range"] => {
            let s = &json["suspension_deflection"];
            Value::from(s["max"].as_f64()? - s["min"].as_f64()?)
        }
        ["suspension", stat] => json["suspension_deflection"][stat].clone(),
        ["iso2631", stat] => json["iso2631"][stat].clone(),
        ["tyre_load", tyre, "rms_dynamic_load"] => {
            let t = &json["tyre_load"][tyre];
            Value::from(t["rms_load_ratio"].as_f64()? * t["static_load"].as_f64()?)
        }
        ["tyre_load", tyre, stat] => json["tyre_load"][tyre][stat].clone(),
        [output, stat] => json["metrics"][output][stat].clone(),
        _ => panic!("unexpected metric name {name}"),
    };
    assert!(
        v.is_null() || v.is_number(),
        "{name}: the recorded metrics have {v}"
    );
    v.as_f64()
}

fn relative(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Runs `model` once with every metric it offers reduced online, and once recorded; compares them.
/// Returns how many metrics were compared.
fn online_equals_recorded(
    text: &str,
    profile: Profile,
    integrator: Integrator,
    controlled: bool,
) -> usize {
    let (model, rt, values) = load(text);
    let options = Options {
        dt: 1e-3,
        duration: 3.0,
        integrator,
    };
    let road = RoadInput::for_model(&model, &values, profile).unwrap();
    let transient = road.profile().transient().is_some();
    let comfort = metrics::comfort_dof(&model).is_some();
    let names = Selection::available(&model, comfort, transient);
    let selection = Selection::new(&model, &names, None, transient, options.dt).unwrap();
    let controller = || {
        if controlled {
            skyhook(&model, &values)
        } else {
            Suspension::new(&model, &values, Law::Passive, Limits::default()).unwrap()
        }
    };

    let online = study::simulate(
        &rt,
        &model,
        &values,
        &road,
        controller(),
        options,
        &selection,
    )
    .unwrap();

    let mut sim = Simulation::new(&rt, &road, controller(), options).unwrap();
    let mut recorder = Recorder::new(&rt, sim.steps(), options.dt, 1);
    sim.run(&mut recorder).unwrap();
    let trajectory = recorder.finish();
    let numeric = qov_core::system::state_space::StateSpace::numeric(&rt);
    let m = metrics::compute(
        &Context {
            model: &model,
            values: &values,
            numeric: &numeric,
            transient: road.profile().transient(),
            comfort_dof: None,
        },
        &trajectory,
    );
    let json = serde_json::to_value(&m).unwrap();

    for (name, got) in selection.names().zip(&online) {
        let want = recorded(&json, name);
        match (got, want) {
            (None, None) => {}
            (Some(g), Some(w)) => {
                // Peak, extremes and RMS are the same operations in the same order: the same bits.
                let exact = [".peak", ".max", ".min", ".rms", ".a_w", "max_force"]
                    .iter()
                    .any(|s| name.ends_with(s));
                let tolerance = if exact { 0.0 } else { 1e-12 };
                assert!(
                    relative(*g, w) <= tolerance,
                    "{}: {name}: online {g:e}, recorded {w:e}",
                    model.name
                );
            }
            _ => panic!("{}: {name}: online {got:?}, recorded {want:?}", model.name),
        }
    }
    online.len()
}

#[test]
fn online_metrics_equal_the_recorded_ones_on_the_paper_bump() {
    let n = online_equals_recorded(
        QUARTER_7DOF,
        Profile::Bump(Bump::default()),
        Integrator::Rk4,
        true,
    );
    // 15 outputs, most with all nine statistics, plus suspension, comfort, force and tyre.
    assert!(n > 100, "{n} metrics");
}

#[test]
fn online_metrics_equal_the_recorded_ones_on_a_step_with_zoh() {
    online_equals_recorded(
        QUARTER_7DOF,
        Profile::Step(Step::default()),
        Integrator::Zoh,
        false,
    );
    online_equals_recorded(
        QUARTER_2DOF,
        Profile::Step(Step {
            height: -0.05,
            start: 0.2,
            rise: 0.1,
        }),
        Integrator::Rk4,
        true,
    );
}

#[test]
fn online_metrics_equal_the_recorded_ones_on_random_and_sine_roads() {
    let iso = Iso8608 {
        class: RoadClass::D,
        speed: 20.0,
        seed: 7,
        length: 80.0,
        ..Iso8608::default()
    };
    online_equals_recorded(
        QUARTER_7DOF,
        Profile::Table(iso.table().unwrap()),
        Integrator::Rk4,
        true,
    );
    online_equals_recorded(
        QUARTER_7DOF,
        Profile::Sine(Sine {
            amplitude: 0.015,
            frequency: 1.3,
            start: 0.0,
        }),
        Integrator::Zoh,
        true,
    );
}

/// A quarter car with massless nodes: a top mount (one state) in series with the damper, declared
/// before a spring in series with an inerter (two states), and an actuator.
const NODES: &str = "
model nodes
param ms = 400    kg
param mu = 40     kg
param ks = 20000  N/m
param c  = 1500   N*s/m
param kb = 150000 N/m
param cb = 120    N*s/m
param k1 = 60000  N/m
param b  = 150    kg
param kt = 180000 N/m
mass chassis dof = zs mass = ms
mass wheel   dof = zu mass = mu
node mount
node tip
road zr
spring ks chassis -- wheel
spring kb chassis -- mount
damper cb chassis -- mount
damper c  mount -- wheel
spring k1 chassis -- tip
inerter b tip -- wheel
spring kt wheel -- zr
actuator fa chassis -- wheel
output travel = deflection(chassis, wheel)
";

#[test]
fn online_metrics_equal_the_recorded_ones_with_massless_nodes() {
    let n = online_equals_recorded(NODES, Profile::Bump(Bump::default()), Integrator::Rk4, true);
    assert!(n > 20, "{n} metrics");
    online_equals_recorded(
        NODES,
        Profile::Step(Step::default()),
        Integrator::Zoh,
        false,
    );
}

#[test]
fn online_metrics_equal_the_recorded_ones_with_several_actuators_and_lever_arms() {
    // The half car and the full car with a passenger: an actuator per corner at lever arms, delayed
    // rear wheels, several tyres.
    online_equals_recorded(
        HALF_CAR,
        Profile::Bump(Bump::default()),
        Integrator::Rk4,
        true,
    );
    online_equals_recorded(
        FULL_CAR_PASSENGER,
        Profile::Bump(Bump::default()),
        Integrator::Zoh,
        true,
    );
}

#[test]
fn settling_of_a_relative_band_needs_only_a_few_samples_kept() {
    // The chassis acceleration after the bump: its band is 2 % of its own largest deviation, known only
    // at the end. The reducer's result is checked against the recorded one above; here, that a long run
    // gives the same settling time as a recorded one.
    let (model, rt, values) = load(QUARTER_7DOF);
    let options = Options {
        dt: 1e-4,
        duration: 6.0,
        integrator: Integrator::Rk4,
    };
    let road = RoadInput::for_model(&model, &values, Profile::Bump(Bump::default())).unwrap();
    let names = ["chassis_acceleration.settling_time", "zsp.settling_time"];
    let selection = Selection::new(&model, &names, None, true, options.dt).unwrap();
    let online = study::simulate(
        &rt,
        &model,
        &values,
        &road,
        skyhook(&model, &values),
        options,
        &selection,
    )
    .unwrap();
    let mut sim = Simulation::new(&rt, &road, skyhook(&model, &values), options).unwrap();
    let mut recorder = Recorder::new(&rt, sim.steps(), options.dt, 1);
    sim.run(&mut recorder).unwrap();
    let numeric = qov_core::system::state_space::StateSpace::numeric(&rt);
    let m = metrics::compute(
        &Context {
            model: &model,
            values: &values,
            numeric: &numeric,
            transient: road.profile().transient(),
            comfort_dof: None,
        },
        &recorder.finish(),
    );
    let rec = [
        m.metrics.get("chassis_acceleration").unwrap().settling_time,
        m.metrics.get("zsp").unwrap().settling_time,
    ];
    assert_eq!(online, rec);
    assert!(
        online.iter().all(|v| v.is_some_and(|t| t > 0.0 && t < 5.5)),
        "{online:?}"
    );
}

#[test]
fn the_reducer_is_an_observer_of_any_run() {
    // Used by hand: Reducer::new with the numeric system given, then Simulation::run.
    let (model, rt, values) = load(QUARTER_2DOF);
    let options = Options {
        dt: 1e-3,
        duration: 2.0,
        integrator: Integrator::Rk4,
    };
    let road = RoadInput::for_model(&model, &values, Profile::Bump(Bump::default())).unwrap();
    let selection =
        Selection::new(&model, &["zsp.peak", "max_force"], None, true, options.dt).unwrap();
    let numeric = qov_core::system::state_space::StateSpace::numeric(&rt);
    let mut reducer = Reducer::new(
        &selection,
        &rt,
        &model,
        &values,
        road.profile().transient(),
        Some(&numeric),
    );
    let mut sim = Simulation::new(&rt, &road, skyhook(&model, &values), options).unwrap();
    sim.run(&mut reducer).unwrap();
    let v = reducer.finish();
    assert!(v[0].unwrap() > 0.01 && v[1].unwrap() > 0.0, "{v:?}");
}

#[test]
fn default_metrics_fit_each_model() {
    let (model, _, _) = load(QUARTER_7DOF);
    let s = Selection::new::<&str>(&model, &[], None, true, 1e-3).unwrap();
    let names: Vec<&str> = s.names().collect();
    assert_eq!(
        names,
        [
            "zsp.peak_acceleration",
            "zsp.rms_acceleration",
            "suspension.min",
            "suspension.max",
            "tyre_load.kt.rms_dynamic_load",
            "iso2631.a_w",
            "max_force"
        ]
    );
    let (model, _, _) = load(FULL_CAR_PASSENGER);
    let s = Selection::new::<&str>(&model, &[], None, false, 1e-3).unwrap();
    assert!(s.names().filter(|n| n.starts_with("tyre_load.")).count() == 4);
}

#[test]
fn metric_names_are_checked_with_a_hint() {
    let (model, _, _) = load(QUARTER_7DOF);
    let err = |names: &[&str], transient: bool| {
        Selection::new(&model, names, None, transient, 1e-3)
            .unwrap_err()
            .to_string()
    };
    let e = err(&["zps.peak"], true);
    assert!(
        e.contains("`zps` is not an output") && e.contains("did you mean `zsp`?"),
        "{e}"
    );
    let e = err(&["zsp.peak_acc"], true);
    assert!(e.contains("did you mean `peak_acceleration`?"), "{e}");
    let e = err(&["zsp.settling_time"], false);
    assert!(e.contains("bump or step"), "{e}");
    let e = err(&["tyre_force.overshoot"], true);
    assert!(e.contains("displacements and deflections"), "{e}");
    let e = err(&["tyre_force.peak_acceleration"], true);
    assert!(e.contains("acceleration"), "{e}");
    let e = err(&["tyre_load.kx.max_load_ratio"], true);
    assert!(e.contains("did you mean `kt`?"), "{e}");
    let e = err(&["iso2631.aw"], true);
    assert!(e.contains("did you mean `a_w`?"), "{e}");
    let e = err(&["zsp.peak", "zsp.peak"], true);
    assert!(e.contains("twice"), "{e}");
    assert!(
        Selection::new(&model, &["iso2631.a_w"], Some("nose"), true, 1e-3).is_err(),
        "an unknown comfort DOF"
    );
}

fn grid(ranges: &[&str]) -> Result<RunList, StudyError> {
    RunList::new(
        ranges
            .iter()
            .map(|r| Range::parse(r))
            .collect::<Result<_, _>>()?,
        Design::Grid,
    )
}

#[test]
fn a_grid_is_the_cartesian_product_with_the_first_range_slowest() {
    let list = grid(&["a=1:3:3", "b=10:20:2"]).unwrap();
    assert_eq!(list.len(), 6);
    let runs: Vec<Vec<f64>> = (0..6).map(|r| list.run_values(r)).collect();
    assert_eq!(
        runs,
        [
            [1.0, 10.0],
            [1.0, 20.0],
            [2.0, 10.0],
            [2.0, 20.0],
            [3.0, 10.0],
            [3.0, 20.0]
        ]
    );
    assert_eq!(list.describe(), "grid 3 x 2");
    // COUNT = 1 is START.
    let list = grid(&["a=5:9:1", "b=0:1:2"]).unwrap();
    assert_eq!(list.run_values(1), [5.0, 1.0]);
    assert_eq!(list.corners(), [vec![5.0, 0.0], vec![5.0, 1.0]]);
}

#[test]
fn random_samples_are_reproducible_and_independent_of_the_order() {
    let ranges = vec![
        Range::parse("csky=1000:8000").unwrap(),
        Range::parse("ksp=15000:30000").unwrap(),
    ];
    let a = RunList::new(
        ranges.clone(),
        Design::Random {
            samples: 1000,
            seed: 9,
        },
    )
    .unwrap();
    let b = RunList::new(
        ranges.clone(),
        Design::Random {
            samples: 10,
            seed: 9,
        },
    )
    .unwrap();
    let c = RunList::new(
        ranges,
        Design::Random {
            samples: 10,
            seed: 10,
        },
    )
    .unwrap();
    // Run 7's values do not depend on how many runs there are (or which shard runs it).
    assert_eq!(a.run_values(7), b.run_values(7));
    assert_ne!(a.run_values(7), c.run_values(7));
    // They are the stream's draws 14 and 15.
    let mut rng = SplitMix64::new(9);
    for _ in 0..14 {
        rng.next_u64();
    }
    assert_eq!(a.run_values(7)[0], 1000.0 + rng.next_f64() * 7000.0);
    // Uniform in the ranges.
    let mut mean = [0.0; 2];
    for r in 0..1000 {
        let v = a.run_values(r);
        assert!((1000.0..=8000.0).contains(&v[0]) && (15000.0..=30000.0).contains(&v[1]));
        mean[0] += v[0] / 1000.0;
        mean[1] += v[1] / 1000.0;
    }
    assert!(
        (mean[0] - 4500.0).abs() < 250.0 && (mean[1] - 22500.0).abs() < 600.0,
        "{mean:?}"
    );
}

#[test]
fn bad_ranges_are_refused_with_the_reason() {
    let e = |r: &[&str]| grid(r).unwrap_err().to_string();
    assert!(e(&["ksp=3:2:3"]).contains("reversed"));
    assert!(e(&["ksp=2:2:3"]).contains("empty"));
    assert!(e(&["ksp=2:3:0"]).contains("COUNT is 0"));
    assert!(e(&["ksp=2:3"]).contains("needs the number of points"));
    assert!(e(&["ksp=2:nan:3"]).contains("finite"));
    assert!(e(&["ksp=2:x:3"]).contains("not a number"));
    assert!(e(&["ksp=2:3:1.5"]).contains("whole number"));
    assert!(e(&["ksp2:3:4"]).contains("no `=`"));
    assert!(e(&["ksp=1:2:3:4"]).contains("4 `:`-separated"));
    assert!(e(&["ksp=1:2:3", "ksp=4:5:2"]).contains("varied twice"));
    assert!(e(&["a=0:1:100000", "b=0:1:100000"]).contains("more than"));
    assert!(
        RunList::new(vec![], Design::Grid)
            .unwrap_err()
            .to_string()
            .contains("nothing is varied")
    );
    let random = |r: &str, samples| {
        RunList::new(
            vec![Range::parse(r).unwrap()],
            Design::Random { samples, seed: 1 },
        )
        .unwrap_err()
        .to_string()
    };
    assert!(random("ksp=1:2:3", 5).contains("without COUNT"));
    assert!(random("ksp=2:2", 5).contains("empty"));
    assert!(random("ksp=1:2", 0).contains("--samples 0"));
}

#[test]
fn the_driver_keeps_the_run_order_and_stops_at_an_error() {
    let mut seen = Vec::new();
    run_ordered(
        3..1000,
        64,
        |r| Ok::<_, String>(r * r),
        |r, v| {
            assert_eq!(v, r * r);
            seen.push(r);
            Ok(())
        },
    )
    .unwrap();
    assert_eq!(seen, (3..1000).collect::<Vec<_>>());
    let result = run_ordered(
        0..1000,
        64,
        |r| {
            if r == 500 {
                Err(format!("run {r}"))
            } else {
                Ok(r)
            }
        },
        |r, _| {
            assert!(r < 500);
            Ok(())
        },
    );
    assert_eq!(result, Err("run 500".to_string()));
}

/// A toy study's CSV for the given shard: rows are functions of the run's values.
fn toy_csv(list: &RunList, shard: Shard) -> String {
    let vary: Vec<String> = list.ranges().iter().map(Range::text).collect();
    let comments = vec![
        "model: toy".to_string(),
        format!("design: {}", list.describe()),
        format!("vary: {}", vary.join(" ")),
    ];
    let names: Vec<&str> = list.names().chain(["m.peak", "m.settling_time"]).collect();
    let mut out = csv_header(list.len(), &comments, names.iter().copied());
    run_ordered(
        shard.runs(list.len()),
        7,
        |r| {
            let v = list.run_values(r);
            let m = [
                Some(v[0] * v[1] / 3.0),
                (r % 3 != 0).then_some(1e-7 * r as f64),
            ];
            Ok::<_, ()>(csv_row(r, &v, &m))
        },
        |_, row| {
            out.push_str(&row);
            Ok(())
        },
    )
    .unwrap();
    out
}

#[test]
fn shards_merged_equal_the_whole_study_byte_for_byte() {
    let list = grid(&["a=0.1:0.7:7", "b=1e-6:3e5:11"]).unwrap();
    let whole = toy_csv(&list, Shard::WHOLE);
    for n in [1, 2, 3, 5, 77, 100] {
        let mut files: Vec<(String, String)> = (1..=n)
            .map(|k| {
                (
                    format!("shard-{k}.csv"),
                    toy_csv(&list, Shard { index: k, count: n }),
                )
            })
            .collect();
        files.reverse();
        assert_eq!(merge_csv(&files).unwrap(), whole, "{n} shards");
    }
    // Random sampling too.
    let list = RunList::new(
        vec![
            Range::parse("a=0:1").unwrap(),
            Range::parse("b=-5:5").unwrap(),
        ],
        Design::Random {
            samples: 50,
            seed: 3,
        },
    )
    .unwrap();
    let whole = toy_csv(&list, Shard::WHOLE);
    let files: Vec<(String, String)> = (1..=4)
        .map(|k| (format!("{k}"), toy_csv(&list, Shard { index: k, count: 4 })))
        .collect();
    assert_eq!(merge_csv(&files).unwrap(), whole);
}

#[test]
fn a_merge_refuses_foreign_duplicate_missing_and_cut_shards() {
    let list = grid(&["a=0:1:4", "b=0:1:5"]).unwrap();
    let shard = |k| toy_csv(&list, Shard { index: k, count: 3 });
    let named = |v: &[(&str, String)]| -> Vec<(String, String)> {
        v.iter().map(|(n, t)| (n.to_string(), t.clone())).collect()
    };
    let e = merge_csv(&named(&[("a", shard(1)), ("b", shard(3))]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing: 6-12"), "{e}");
    let e = merge_csv(&named(&[
        ("a", shard(1)),
        ("b", shard(2)),
        ("c", shard(2)),
        ("d", shard(3)),
    ]))
    .unwrap_err()
    .to_string();
    assert!(e.contains("is in `b`") && e.contains("again in `c`"), "{e}");
    let other = toy_csv(
        &grid(&["a=0:1:4", "b=0:2:5"]).unwrap(),
        Shard { index: 2, count: 3 },
    );
    let e = merge_csv(&named(&[("a", shard(1)), ("b", other), ("c", shard(3))]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not a shard of the same study") && e.contains("b=0:2:5"),
        "{e}"
    );
    let mut cut = shard(2);
    cut.truncate(cut.len() - 3);
    let e = merge_csv(&named(&[("a", shard(1)), ("b", cut), ("c", shard(3))]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`b`") && e.contains("cut short"), "{e}");
    let e = merge_csv(&named(&[("x", "run,a\n0,1\n".into())]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a `qov sweep` CSV"), "{e}");
    assert!(merge_csv(&[]).is_err());
}
