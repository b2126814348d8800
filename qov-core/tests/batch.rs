//! The batched sweep kernel against the scalar path, run by run: quarter-7dof and full-car-passenger
//! (24 states, 4 roads, 4 actuators), both integrators, every law with limits, each lane's parameters
//! perturbed differently, every metric the batch supports within 1e-9 relative (or 1e-12 absolute) of
//! `study::simulate`'s; partial batches, shared and per-lane roads, a run going non-finite and a step
//! beyond RK4's limit giving the scalar path's outcome; and the two step propagators against
//! `Rk4::step` and `Hold::step`.

mod common;
use qov_core::model::ParameterSet;
use qov_core::study::batch::{
    LANES, LANES_F32, Lane as BatchLane, Outcome, Plan, Real, Run, Unsupported,
};
use qov_core::study::{self, Selection};
use qov_core::system::NumericSystem;
use qov_core::system::state_space::{Input, RuntimeModel, StateSpace};
use qov_core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov_core::time::integrate::{Hold, HoldStep, Rk4, Rk4Step};
use qov_core::time::road::{Bump, Profile, RoadInput, Sine, SplitMix64};
use qov_core::time::simulate::{Integrator, Options, SimulateError};
use qov_core::{Model, assembly::assemble};

const QUARTER_7DOF: &str = include_str!("../../models/quarter-7dof.qov");
const FULL_CAR_PASSENGER: &str = include_str!("../../models/full-car-passenger.qov");

/// 1e-9 relative or 1e-12 absolute.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-12
}

fn load(text: &str) -> Model {
    common::model("test.qov", text)
}

/// Every metric the batch supports on this model and road.
fn supported(model: &Model, transient: bool, dt: f64) -> Selection {
    let names: Vec<String> = Selection::available(model, true, transient)
        .into_iter()
        .filter(|n| {
            !n.ends_with(".overshoot") && !n.ends_with(".settling_time") && n != "iso2631.mtvv"
        })
        .collect();
    Selection::new(model, &names, None, transient, dt).unwrap()
}

/// One run's inputs, built as the sweep builds them.
struct Lane {
    values: Vec<f64>,
    system: RuntimeModel,
    numeric: NumericSystem,
    controller: Suspension,
    road: RoadInput,
}

struct Case<'a> {
    text: &'a str,
    law: Law,
    limits: Limits,
    options: Options,
    profile: Profile,
    right: Option<Profile>,
    /// Parameters that may be perturbed (all positive ones when empty), and by how much at most.
    perturb: &'a [&'a str],
    spread: f64,
    runs: usize,
    seed: u64,
}

fn lanes(model: &Model, case: &Case<'_>) -> Vec<Lane> {
    let sys = assemble(model).unwrap();
    let mut rng = SplitMix64::new(case.seed);
    (0..case.runs)
        .map(|_| {
            let mut params = ParameterSet::defaults(model);
            let current: Vec<(String, f64)> =
                params.iter().map(|(n, v)| (n.to_string(), v)).collect();
            for (name, v) in current {
                let eligible = if case.perturb.is_empty() {
                    v > 0.0 && name != "speed" && name != "a" && name != "b"
                } else {
                    case.perturb.contains(&name.as_str())
                };
                if eligible {
                    let f = 1.0 + case.spread * (2.0 * rng.next_f64() - 1.0);
                    let _ = params.set(model, &name, v * f);
                }
            }
            let values = params.values().to_vec();
            let system = RuntimeModel::new(&sys, &params);
            let law = match case.law {
                Law::Skyhook { gain, variant } => Law::Skyhook {
                    gain: gain * (0.5 + rng.next_f64()),
                    variant,
                },
                other => other,
            };
            let controller = Suspension::new(model, &values, law, case.limits).unwrap();
            let mut road = RoadInput::for_model(model, &values, case.profile.clone()).unwrap();
            if let Some(r) = &case.right {
                road = road.with_right_track(r.clone()).unwrap();
            }
            Lane {
                numeric: system.numeric(),
                values,
                system,
                controller,
                road,
            }
        })
        .collect()
}

fn runs(lanes: &[Lane]) -> Vec<Run<'_>> {
    lanes
        .iter()
        .map(|l| Run {
            numeric: &l.numeric,
            values: &l.values,
            controller: &l.controller,
            road: &l.road,
        })
        .collect()
}

/// Runs the case through the batch with L lanes and the scalar path; checks every metric of every run.
fn check<const L: usize>(case: &Case<'_>) -> usize {
    check_in::<f64, L>(case, None).0
}

/// [`check`] with the batch in `T`; with `tolerance`, each metric within it times the metric's scale
/// (its largest magnitude over the case's runs; plus 1e-12) of the scalar path's instead of [`close`],
/// and a time within one step. Gives the metrics compared and the largest error relative to the scale.
fn check_in<T: Real, const L: usize>(case: &Case<'_>, tolerance: Option<f64>) -> (usize, f64) {
    let model = load(case.text);
    let transient = case.profile.transient().is_some();
    let selection = supported(&model, transient, case.options.dt);
    let lanes = lanes(&model, case);
    let plan = Plan::new(&model, &selection, case.options).unwrap();
    let batched = plan.run_in::<T, L>(&runs(&lanes));
    assert_eq!(batched.len(), lanes.len());
    let scalar: Vec<Vec<Option<f64>>> = lanes
        .iter()
        .map(|lane| {
            study::simulate(
                &lane.system,
                &model,
                &lane.values,
                &lane.road,
                lane.controller.clone(),
                case.options,
                &selection,
            )
            .unwrap()
        })
        .collect();
    let scale: Vec<f64> = (0..selection.len())
        .map(|m| {
            scalar
                .iter()
                .filter_map(|s| s[m])
                .fold(0.0, |a: f64, v| a.max(v.abs()))
        })
        .collect();
    let (mut compared, mut worst) = (0, 0.0f64);
    for (k, (outcome, scalar)) in batched.iter().zip(&scalar).enumerate() {
        let Outcome::Metrics(metrics) = outcome else {
            panic!("run {k}: {outcome:?}");
        };
        for (m, ((name, s), b)) in selection.names().zip(scalar).zip(metrics).enumerate() {
            match (s, b, tolerance) {
                (None, None, _) => {}
                (Some(s), Some(b), None) => {
                    assert!(close(*s, *b), "run {k} {name}: scalar {s} batched {b}");
                    compared += 1;
                }
                (Some(s), Some(b), Some(tol)) => {
                    let error = (s - b).abs();
                    if name.ends_with("_time") {
                        assert!(
                            error <= case.options.dt * (1.0 + 1e-9),
                            "run {k} {name}: {s} {b}"
                        );
                    } else {
                        // A metric zero in every run (a roll the symmetry keeps at zero) is held to
                        // 1e-12 absolute, as `close` holds it.
                        assert!(
                            error <= tol * scale[m] + 1e-12,
                            "run {k} {name}: scalar {s} batched {b} (scale {})",
                            scale[m]
                        );
                        if scale[m] > 0.0 {
                            worst = worst.max(error / scale[m]);
                        }
                    }
                    compared += 1;
                }
                _ => panic!("run {k} {name}: scalar {s:?} batched {b:?}"),
            }
        }
    }
    (compared, worst)
}

fn rk4(dt: f64) -> Options {
    Options {
        dt,
        duration: 0.6,
        integrator: Integrator::Rk4,
    }
}

fn zoh(dt: f64) -> Options {
    Options {
        integrator: Integrator::Zoh,
        ..rk4(dt)
    }
}

fn skyhook(variant: SkyhookVariant) -> Law {
    Law::Skyhook {
        gain: 5000.0,
        variant,
    }
}

/// A classical hybrid law (alpha 0.3), and the limits of an active damper of 500 N.
const HYBRID: Law = Law::Hybrid {
    sky_gain: 5000.0,
    ground_gain: 2000.0,
    alpha: 0.3,
    variant: SkyhookVariant::Classical,
};
const ACTIVE_500: Limits = Limits {
    semi_active: false,
    max_force: Some(500.0),
};

const LIMITS: Limits = Limits {
    semi_active: true,
    max_force: Some(800.0),
};

#[test]
fn quarter_7dof_skyhook_rk4_partial_batch() {
    // 5 runs in lanes of 8: three padding lanes.
    let n = check::<8>(&Case {
        text: QUARTER_7DOF,
        law: skyhook(SkyhookVariant::Classical),
        limits: LIMITS,
        options: rk4(1e-3),
        profile: Profile::Bump(Bump::default()),
        right: None,
        perturb: &[],
        spread: 0.2,
        runs: 5,
        seed: 1,
    });
    assert!(n > 5 * 20, "{n}");
}

#[test]
fn quarter_7dof_hybrid_paper_zoh_lanes_of_4() {
    check::<4>(&Case {
        text: QUARTER_7DOF,
        law: Law::Hybrid {
            sky_gain: 4000.0,
            ground_gain: 2500.0,
            alpha: 0.6,
            variant: SkyhookVariant::Paper,
        },
        limits: LIMITS,
        options: zoh(2e-3),
        profile: Profile::Sine(Sine::default()),
        right: None,
        perturb: &[],
        spread: 0.3,
        runs: 11,
        seed: 2,
    });
}

#[test]
fn quarter_7dof_passive_and_unlimited_skyhook() {
    for (law, limits) in [
        (Law::Passive, Limits::default()),
        (skyhook(SkyhookVariant::Paper), Limits::default()),
    ] {
        check::<8>(&Case {
            text: QUARTER_7DOF,
            law,
            limits,
            options: rk4(5e-4),
            profile: Profile::Bump(Bump::default()),
            right: None,
            perturb: &[],
            spread: 0.2,
            runs: 8,
            seed: 3,
        });
    }
}

#[test]
fn full_car_groundhook_rk4_shared_road() {
    // Neither speed nor the wheelbase varies, so every lane has the same road (delays included).
    check::<8>(&Case {
        text: FULL_CAR_PASSENGER,
        law: Law::Groundhook { gain: 3000.0 },
        limits: LIMITS,
        options: rk4(1e-3),
        profile: Profile::Bump(Bump::default()),
        right: Some(Profile::Sine(Sine::default())),
        perturb: &["mb", "Ix", "ksp", "csp", "kt", "m1", "k4", "kst", "xd"],
        spread: 0.2,
        runs: 11,
        seed: 4,
    });
}

/// Full-car-passenger with the exact hold over a bump and (right) a sine, the speed and wheelbase among
/// the perturbed parameters, so that the rear wheels' delay, and so the road, differs per lane.
fn full_car_per_lane_roads(law: Law, limits: Limits, runs: usize, seed: u64) -> Case<'static> {
    Case {
        text: FULL_CAR_PASSENGER,
        law,
        limits,
        options: zoh(1e-3),
        profile: Profile::Bump(Bump::default()),
        right: Some(Profile::Sine(Sine::default())),
        perturb: &["speed", "a", "ksp", "csp", "mu", "m2", "c3", "cst"],
        spread: 0.3,
        runs,
        seed,
    }
}

#[test]
fn full_car_skyhook_zoh_per_lane_roads() {
    // The speed varies, so the rear wheels' delay differs per lane: each lane samples its own road.
    check::<8>(&full_car_per_lane_roads(
        skyhook(SkyhookVariant::Classical),
        LIMITS,
        9,
        5,
    ));
}

#[test]
fn full_car_hybrid_rk4_classical() {
    check::<4>(&Case {
        text: FULL_CAR_PASSENGER,
        law: HYBRID,
        limits: ACTIVE_500,
        options: rk4(1e-3),
        profile: Profile::Bump(Bump::default()),
        right: None,
        perturb: &[],
        spread: 0.2,
        runs: 6,
        seed: 6,
    });
}

#[test]
fn a_run_going_non_finite_is_handed_back_and_the_others_are_kept() {
    let model = load(QUARTER_7DOF);
    let selection = supported(&model, true, 1e-3);
    let case = Case {
        text: QUARTER_7DOF,
        law: skyhook(SkyhookVariant::Classical),
        limits: Limits::default(),
        options: zoh(1e-3),
        profile: Profile::Bump(Bump::default()),
        right: None,
        perturb: &[],
        spread: 0.1,
        runs: 3,
        seed: 7,
    };
    let mut lanes = lanes(&model, &case);
    // A tyre so stiff that the hold discretisation's matrix exponential overflows (its entries still
    // within the range the numeric check takes).
    let mut params = ParameterSet::defaults(&model);
    params.set(&model, "kt", 1e90).unwrap();
    lanes[1].system = RuntimeModel::new(&assemble(&model).unwrap(), &params);
    lanes[1].numeric = lanes[1].system.numeric();
    lanes[1].values = params.values().to_vec();
    let plan = Plan::new(&model, &selection, case.options).unwrap();
    let out = plan.run::<8>(&runs(&lanes));
    assert_eq!(out[1], Outcome::NonFinite);
    let scalar = study::simulate(
        &lanes[1].system,
        &model,
        &lanes[1].values,
        &lanes[1].road,
        lanes[1].controller.clone(),
        case.options,
        &selection,
    );
    assert!(
        matches!(scalar, Err(SimulateError::NonFinite { .. })),
        "{scalar:?}"
    );
    for k in [0, 2] {
        assert!(matches!(out[k], Outcome::Metrics(_)), "{:?}", out[k]);
    }
}

#[test]
fn a_step_beyond_rk4s_limit_is_the_scalar_error() {
    let model = load(QUARTER_7DOF);
    let options = rk4(0.05);
    let selection = supported(&model, true, options.dt);
    let case = Case {
        text: QUARTER_7DOF,
        law: Law::Passive,
        limits: Limits::default(),
        options,
        profile: Profile::Bump(Bump::default()),
        right: None,
        perturb: &[],
        spread: 0.1,
        runs: 2,
        seed: 8,
    };
    let lanes = lanes(&model, &case);
    let out = Plan::new(&model, &selection, options)
        .unwrap()
        .run::<8>(&runs(&lanes));
    for (lane, o) in lanes.iter().zip(&out) {
        let scalar = study::simulate(
            &lane.system,
            &model,
            &lane.values,
            &lane.road,
            lane.controller.clone(),
            options,
            &selection,
        )
        .unwrap_err();
        assert!(matches!(scalar, SimulateError::StepTooLarge { .. }));
        assert_eq!(*o, Outcome::Failed(scalar));
    }
}

#[test]
fn unsupported_metrics_are_refused_by_name() {
    let model = load(QUARTER_7DOF);
    for name in ["zsp.settling_time", "zsp.overshoot", "iso2631.mtvv"] {
        let selection = Selection::new(&model, &[name], None, true, 1e-3).unwrap();
        let err: Unsupported = Plan::new(&model, &selection, rk4(1e-3)).unwrap_err();
        assert_eq!(err.metric, name);
        assert!(err.to_string().contains(name), "{err}");
    }
}

/// Random numbers in [-scale, scale].
fn random(rng: &mut SplitMix64, n: usize, scale: f64) -> Vec<f64> {
    (0..n)
        .map(|_| scale * (2.0 * rng.next_f64() - 1.0))
        .collect()
}

fn apply(m: &qov_core::nalgebra::DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    for (r, o) in out.iter_mut().enumerate() {
        for (c, x) in v.iter().enumerate() {
            *o += m[(r, c)] * x;
        }
    }
}

#[test]
fn rk4_propagator_is_rk4_step() {
    for text in [QUARTER_7DOF, FULL_CAR_PASSENGER] {
        let model = load(text);
        let sys = assemble(&model).unwrap();
        let rt = RuntimeModel::new(&sys, &ParameterSet::defaults(&model));
        let numeric = rt.numeric();
        let (n, nu, nr) = (numeric.a.nrows(), numeric.bu.ncols(), numeric.bw.ncols());
        let dt = 1e-3;
        let step = Rk4Step::new(&numeric, dt);
        let mut rng = SplitMix64::new(9);
        let mut rk4 = Rk4::new(&rt);
        for _ in 0..20 {
            let x0 = random(&mut rng, n, 0.05);
            let u = random(&mut rng, nu, 500.0);
            let w: Vec<Vec<f64>> = (0..3).map(|_| random(&mut rng, nr, 0.03)).collect();
            let r: Vec<Vec<f64>> = (0..3).map(|_| random(&mut rng, nr, 0.5)).collect();
            let mut expected = x0.clone();
            let inputs: Vec<Input<'_>> = (0..3)
                .map(|k| Input {
                    controls: &u,
                    roads: &w[k],
                    road_rates: &r[k],
                })
                .collect();
            rk4.step(&rt, &mut expected, [&inputs[0], &inputs[1], &inputs[2]], dt);
            let mut got = vec![0.0; n];
            apply(&step.p, &x0, &mut got);
            apply(&step.controls, &u, &mut got);
            for k in 0..3 {
                apply(&step.roads[k], &w[k], &mut got);
                apply(&step.road_rates[k], &r[k], &mut got);
            }
            let scale = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (e, g) in expected.iter().zip(&got) {
                assert!((e - g).abs() <= 1e-12 * scale, "{e} vs {g}");
            }
        }
        // The bound of the spectral radius bounds every eigenvalue.
        let largest = numeric
            .a
            .clone()
            .complex_eigenvalues()
            .iter()
            .fold(0.0f64, |m, l| m.max(l.norm()));
        assert!(step.spectral_radius_bound >= largest * (1.0 - 1e-12));
    }
}

#[test]
fn hold_propagator_is_hold_step() {
    for text in [QUARTER_7DOF, FULL_CAR_PASSENGER] {
        let model = load(text);
        let sys = assemble(&model).unwrap();
        let rt = RuntimeModel::new(&sys, &ParameterSet::defaults(&model));
        let numeric = rt.numeric();
        let (n, nu, nr) = (numeric.a.nrows(), numeric.bu.ncols(), numeric.bw.ncols());
        let dt = 2e-3;
        let step = HoldStep::new(&numeric, dt);
        let mut hold = Hold::new(&rt, dt);
        let mut rng = SplitMix64::new(10);
        for _ in 0..20 {
            let x0 = random(&mut rng, n, 0.05);
            let u = random(&mut rng, nu, 500.0);
            let w0 = random(&mut rng, nr, 0.03);
            let w1 = random(&mut rng, nr, 0.03);
            let mut expected = x0.clone();
            hold.step(&mut expected, &u, &w0, &w1);
            let mut got = vec![0.0; n];
            apply(&step.phi, &x0, &mut got);
            apply(&step.controls, &u, &mut got);
            apply(&step.road0, &w0, &mut got);
            apply(&step.road1, &w1, &mut got);
            let scale = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (e, g) in expected.iter().zip(&got) {
                assert!((e - g).abs() <= 1e-12 * scale, "{e} vs {g}");
            }
        }
    }
}

#[test]
fn lanes_sharing_their_parameters_agree_with_the_scalar_path() {
    // Only the controller gain differs from lane to lane (as in a sweep over csky), so every lane has
    // the same step and probe matrices and the batch packs one coefficient for all of them.
    for (text, options) in [
        (QUARTER_7DOF, rk4(1e-3)),
        (QUARTER_7DOF, zoh(1e-3)),
        (FULL_CAR_PASSENGER, rk4(1e-3)),
    ] {
        let n = check::<8>(&Case {
            text,
            law: skyhook(SkyhookVariant::Classical),
            limits: LIMITS,
            options,
            profile: Profile::Bump(Bump::default()),
            right: None,
            perturb: &["no parameter has this name"],
            spread: 0.0,
            runs: 13,
            seed: 8,
        });
        assert!(n > 13 * 20, "{n}");
    }
}

/// The f32 batch's tolerance: each metric within 1e-4 of its scale (its largest magnitude over the
/// runs) of the f64 scalar path's. At dt = 1e-4 over 1 s, without the compensated state addition
/// the errors were 5e-4 to 1.1e-3 (measured through `qov sweep --precision f32`), with it 4.9e-5.
const F32_TOLERANCE: f64 = 1e-4;

/// The f32 batch on `case`: every metric within [`F32_TOLERANCE`], and f32's rounding visible (so the
/// batch did run in f32).
fn check_f32(case: &Case<'_>) -> usize {
    let (n, worst) = check_in::<f32, LANES_F32>(case, Some(F32_TOLERANCE));
    assert!(worst > 1e-9, "no f32 rounding: {worst}");
    n
}

#[test]
fn f32_lanes_agree_with_the_scalar_path_to_their_tolerance() {
    // Long runs at a small step (the hardest case for f32: 10 000 steps, each changing the state by
    // little), per-lane parameters, 20 runs (a second, partial batch of 4).
    let long = Options {
        dt: 1e-4,
        duration: 1.0,
        integrator: Integrator::Rk4,
    };
    let n = check_f32(&Case {
        text: QUARTER_7DOF,
        law: skyhook(SkyhookVariant::Classical),
        limits: LIMITS,
        options: long,
        profile: Profile::Bump(Bump::default()),
        right: None,
        perturb: &[],
        spread: 0.2,
        runs: 20,
        seed: 11,
    });
    assert!(n > 20 * 20, "{n}");
    // Lanes sharing their parameters (one coefficient for all lanes), the exact hold, passive.
    for (law, options) in [
        (skyhook(SkyhookVariant::Paper), long),
        (Law::Groundhook { gain: 3000.0 }, zoh(1e-4)),
        (Law::Passive, rk4(1e-3)),
    ] {
        check_f32(&Case {
            text: QUARTER_7DOF,
            law,
            limits: LIMITS,
            options,
            profile: Profile::Bump(Bump::default()),
            right: None,
            perturb: &["no parameter has this name"],
            spread: 0.0,
            runs: 17,
            seed: 12,
        });
    }
}

#[test]
fn f32_lanes_on_the_full_car_agree_with_the_scalar_path() {
    // 24 states, per-lane roads (the speed varies), the hybrid law without semi-active limits.
    check_f32(&full_car_per_lane_roads(HYBRID, ACTIVE_500, 18, 13));
    check_f32(&Case {
        text: FULL_CAR_PASSENGER,
        law: Law::Groundhook { gain: 3000.0 },
        limits: LIMITS,
        options: rk4(1e-3),
        profile: Profile::Bump(Bump::default()),
        right: None,
        perturb: &["mb", "Ix", "ksp", "csp", "kt", "m1", "k4", "kst", "xd"],
        spread: 0.2,
        runs: 16,
        seed: 14,
    });
}

#[test]
fn an_f32_statistic_that_overflows_hands_the_run_back() {
    // A 1e17 m bump: the states (about 1e17) are finite in f32, but the accelerations' squares
    // (about 1e41) overflow f32's 3.4e38, where f64 holds them. The f32 batch hands every run back, for
    // the scalar path; the f64 batch finishes them.
    let model = load(QUARTER_7DOF);
    let case = Case {
        text: QUARTER_7DOF,
        law: skyhook(SkyhookVariant::Classical),
        limits: Limits::default(),
        options: rk4(1e-3),
        profile: Profile::Bump(Bump {
            height: 1e17,
            ..Bump::default()
        }),
        right: None,
        perturb: &[],
        spread: 0.1,
        runs: 3,
        seed: 15,
    };
    let selection = supported(&model, true, 1e-3);
    let lanes = lanes(&model, &case);
    let plan = Plan::new(&model, &selection, case.options).unwrap();
    let f32 = plan.run_in::<f32, LANES_F32>(&runs(&lanes));
    assert!(f32.iter().all(|o| *o == Outcome::NonFinite), "{f32:?}");
    for o in plan.run::<8>(&runs(&lanes)) {
        let Outcome::Metrics(m) = o else {
            panic!("{o:?}");
        };
        assert!(m.iter().flatten().all(|v| v.is_finite()), "{m:?}");
        // A metric whose square (as its running sum of squares holds it) is beyond f32's range.
        assert!(
            m.iter().flatten().any(|v| v * v > f64::from(f32::MAX)),
            "{m:?}"
        );
    }
}

/// The outcomes of `lanes` in batches of L, lane k with setup `setups[k]`.
fn shared_batches<T: Real, const L: usize>(
    plan: &Plan<'_>,
    lanes: &[Lane],
    setups: &[&qov_core::study::batch::Setup],
) -> Vec<Outcome> {
    let batch: Vec<BatchLane<'_>> = lanes
        .iter()
        .zip(setups)
        .map(|(l, s)| BatchLane {
            setup: s,
            controller: &l.controller,
            road: &l.road,
        })
        .collect();
    plan.run_lanes_in::<T, L>(&batch)
}

#[test]
fn a_setups_packed_rows_kept_for_its_next_batches_give_the_same_bits() {
    // 2.5 batches of one setup (the last one partial), then the same runs again (the setup's rows now
    // come from its cache), and with a fresh copy of the setup per run (packed by every batch anew).
    fn check<T: Real, const L: usize>() {
        let model = load(QUARTER_7DOF);
        let case = Case {
            text: QUARTER_7DOF,
            law: skyhook(SkyhookVariant::Classical),
            limits: LIMITS,
            options: rk4(1e-3),
            profile: Profile::Bump(Bump::default()),
            right: None,
            perturb: &["no parameter has this name"],
            spread: 0.0,
            runs: 5 * L / 2,
            seed: 21,
        };
        let other = lanes(
            &model,
            &Case {
                perturb: &["ksp"],
                spread: 0.3,
                runs: 1,
                profile: case.profile.clone(),
                right: None,
                ..case
            },
        );
        let lanes = lanes(&model, &case);
        let plan = Plan::new(&model, &supported(&model, true, 1e-3), case.options).unwrap();
        let setup = plan.setup(&lanes[0].numeric, &lanes[0].values).unwrap();
        let copies: Vec<qov_core::study::batch::Setup> =
            lanes.iter().map(|_| setup.clone()).collect();
        let first = shared_batches::<T, L>(&plan, &lanes, &vec![&setup; lanes.len()]);
        let again = shared_batches::<T, L>(&plan, &lanes, &vec![&setup; lanes.len()]);
        let fresh = shared_batches::<T, L>(&plan, &lanes, &copies.iter().collect::<Vec<_>>());
        assert!(first.iter().all(|o| matches!(o, Outcome::Metrics(_))));
        let bits = |o: &[Outcome]| -> Vec<Vec<Option<u64>>> {
            o.iter()
                .map(|o| match o {
                    Outcome::Metrics(m) => m.iter().map(|v| v.map(f64::to_bits)).collect(),
                    other => panic!("{other:?}"),
                })
                .collect()
        };
        assert_eq!(bits(&first), bits(&again));
        assert_eq!(bits(&first), bits(&fresh));
        // A batch mixing the cached setup (lane 0 and every other lane) with another stiffness's
        // packs its own rows: the same bits as from fresh copies of both setups.
        let b = plan.setup(&other[0].numeric, &other[0].values).unwrap();
        let b_copy = b.clone();
        let mixed: Vec<&qov_core::study::batch::Setup> = (0..lanes.len())
            .map(|k| if k % 2 == 0 { &setup } else { &b })
            .collect();
        let mixed_fresh: Vec<&qov_core::study::batch::Setup> = (0..lanes.len())
            .map(|k| if k % 2 == 0 { &copies[k] } else { &b_copy })
            .collect();
        let cached = shared_batches::<T, L>(&plan, &lanes, &mixed);
        assert_eq!(
            bits(&cached),
            bits(&shared_batches::<T, L>(&plan, &lanes, &mixed_fresh))
        );
        assert_ne!(
            bits(&cached),
            bits(&first),
            "the other stiffness changes the odd lanes"
        );
    }
    check::<f64, LANES>();
    check::<f32, LANES_F32>();
}
