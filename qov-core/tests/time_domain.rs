//! The integrators against closed-form solutions: 1-DOF and 2-DOF step and sine responses for RK4 and the
//! exact hold discretisation, RK4's fourth-order convergence, energy conservation and dissipation, the
//! RK4 stability check, and a non-finite state stopping the run.
//!
//! Every model here is a `.qov` text run through the run-time evaluator; the closed forms are written
//! out below (damped oscillator responses, and for the 2-DOF chain its normal modes, decoupled because
//! its damping is proportional to its stiffness).

use qov_core::model::ParameterSet;
use qov_core::system::state_space::{Input, RuntimeModel, StateSpace};
use qov_core::time::control::{Controller, Law, Limits, Passive, SkyhookVariant, Suspension};
use qov_core::time::integrate::{
    Hold, HoldStep, RK4_SMALLEST_STABILITY_RADIUS, Rk4, Rk4Map, rk4_largest_stable_dt,
    rk4_stability_radius, spectral_radius_bound,
};
use qov_core::time::road::{Profile, RoadInput, Sine, Step};
use qov_core::time::simulate::{
    Integrator, Options, Recorder, SimulateError, Simulation, Trajectory, rk4_step_check,
};
use qov_core::{Model, assembly::dense};

fn build(text: &str) -> (Model, RuntimeModel) {
    let model = qov_core::load("test.qov", text).unwrap_or_else(|d| panic!("{}", d.render()));
    let sys = qov_core::assembly::assemble(&model).unwrap();
    let rt = RuntimeModel::new(&sys, &ParameterSet::defaults(&model));
    (model, rt)
}

/// m z'' = -k (z - zr) - c z' - f: a mass on a spring to the road, a damper to the ground.
const ONE_DOF: &str = "
model one_dof
param m = 10 kg
param k = 4000 N/m
param c = 40 N*s/m
mass body dof = z mass = m
road zr
spring k body -- zr
damper c body -- ground
actuator f body -- ground
";

/// A 2-DOF chain: top on k1 (with c1 = beta k1) to bottom, bottom on k2 (with c2 = beta k2) to the road.
/// Damping proportional to stiffness keeps the normal modes decoupled, so the response is closed-form.
const TWO_DOF: &str = "
model two_dof
param m1 = 50 kg
param m2 = 10 kg
param k1 = 5000 N/m
param k2 = 50000 N/m
param c1 = 10 N*s/m
param c2 = 100 N*s/m
mass top    dof = z1 mass = m1
mass bottom dof = z2 mass = m2
road zr
spring k1 top -- bottom
damper c1 top -- bottom
spring k2 bottom -- zr
damper c2 bottom -- zr
actuator f top -- ground
";
const BETA: f64 = 0.002;

/// Response of q'' + 2 zeta w q' + w^2 q = fs sin(W t) + fc cos(W t) + f0 from rest: q(t).
fn oscillator(w: f64, zeta: f64, big_w: f64, fs: f64, fc: f64, f0: f64, t: f64) -> f64 {
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let decay = (-zeta * w * t).exp();
    // Constant force.
    let q0 = f0 / (w * w);
    let step = q0 * (1.0 - decay * ((wd * t).cos() + zeta * w / wd * (wd * t).sin()));
    // Harmonic force: particular P sin + Q cos, plus the homogeneous part matching q(0) = q'(0) = 0.
    let (d, e) = (w * w - big_w * big_w, 2.0 * zeta * w * big_w);
    let p = (d * fs + e * fc) / (d * d + e * e);
    let q = (d * fc - e * fs) / (d * d + e * e);
    let a = -q;
    let b = (zeta * w * a - p * big_w) / wd;
    let harmonic = p * (big_w * t).sin()
        + q * (big_w * t).cos()
        + decay * (a * (wd * t).cos() + b * (wd * t).sin());
    step + harmonic
}

/// Normal modes of the 2-DOF chain: (w_i, phi_i, modal mass).
fn two_dof_modes() -> [(f64, [f64; 2], f64); 2] {
    let (m1, m2, k1, k2): (f64, f64, f64, f64) = (50.0, 10.0, 5000.0, 50000.0);
    // det(K - l M) = m1 m2 l^2 - (k1 m2 + (k1 + k2) m1) l + k1 k2 = 0.
    let (a, b, c) = (m1 * m2, -(k1 * m2 + (k1 + k2) * m1), k1 * k2);
    let disc = (b * b - 4.0 * a * c).sqrt();
    [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)].map(|l: f64| {
        let phi = [k1, k1 - l * m1];
        let mass = m1 * phi[0] * phi[0] + m2 * phi[1] * phi[1];
        (l.sqrt(), phi, mass)
    })
}

/// A controller that applies a constant force.
struct Constant(f64);

impl Controller for Constant {
    fn forces(&mut self, _t: f64, _x: &[f64], _r: &[f64], u: &mut [f64]) {
        u.fill(self.0);
    }
}

fn simulate<C: Controller>(
    rt: &RuntimeModel,
    profile: Profile,
    controller: C,
    integrator: Integrator,
    dt: f64,
    duration: f64,
) -> Trajectory {
    let road = RoadInput::new(profile, vec![0.0]).unwrap();
    let options = Options {
        dt,
        duration,
        integrator,
    };
    let mut sim = Simulation::new(rt, &road, controller, options).unwrap();
    let mut rec = Recorder::new(rt, sim.steps(), dt, 1);
    sim.run(&mut rec).unwrap();
    rec.finish()
}

/// Largest |simulated - exact| of state `state` over the run.
fn max_error(t: &Trajectory, state: usize, exact: impl Fn(f64) -> f64) -> f64 {
    t.times
        .iter()
        .zip(t.state(state))
        .map(|(&time, v)| (v - exact(time)).abs())
        .fold(0.0, f64::max)
}

const W1: f64 = 20.0; // sqrt(4000 / 10)
const ZETA1: f64 = 0.1; // 40 / (2 * 10 * 20)

#[test]
fn one_dof_step_and_sine_match_their_closed_forms() {
    let (_, rt) = build(ONE_DOF);
    let h = 0.03;
    let step = Profile::Step(Step {
        height: h,
        start: 0.0,
        rise: 0.0,
    });
    let exact_step = |t: f64| oscillator(W1, ZETA1, 1.0, 0.0, 0.0, W1 * W1 * h, t);
    let (a, f) = (0.015, 3.0);
    let big_w = 2.0 * std::f64::consts::PI * f;
    let sine = Profile::Sine(Sine {
        amplitude: a,
        frequency: f,
        start: 0.0,
    });
    let exact_sine = |t: f64| oscillator(W1, ZETA1, big_w, W1 * W1 * a, 0.0, 0.0, t);
    // Tolerances relative to the input amplitude: RK4 at dt = 1e-3 is good to ~5e-8 here; the hold
    // integrator is exact for a constant road, and for the sine it is off by the linear interpolation
    // of the road, (W dt)^2 / 8 = 4.4e-5 of the amplitude at 3 Hz, times the oscillator's gain near its
    // resonance (~3): measured 1.4e-4.
    let cases = [
        (
            Integrator::Rk4,
            &step,
            &exact_step as &dyn Fn(f64) -> f64,
            h,
            1e-7,
        ),
        (Integrator::Zoh, &step, &exact_step, h, 1e-12),
        (Integrator::Rk4, &sine, &exact_sine, a, 1e-7),
        (Integrator::Zoh, &sine, &exact_sine, a, 3e-4),
    ];
    for (integrator, profile, exact, scale, tol) in cases {
        let t = simulate(&rt, profile.clone(), Passive, integrator, 1e-3, 3.0);
        let e = max_error(&t, 0, exact) / scale;
        println!(
            "1-DOF {} {:?}: max error / amplitude = {e:.3e}",
            profile.describe(),
            integrator
        );
        assert!(e < tol, "{integrator:?} {}: {e:e}", profile.describe());
    }
}

#[test]
fn two_dof_step_force_and_sine_road_match_the_modal_solution() {
    let (_, rt) = build(TWO_DOF);
    let modes = two_dof_modes();
    // Step force: the actuator pushes the top down with F from t = 0.
    let force = 200.0;
    let exact_force = |dof: usize, t: f64| {
        modes
            .iter()
            .map(|&(w, phi, mass)| {
                let f0 = phi[0] * -force / mass;
                phi[dof] * oscillator(w, 0.5 * BETA * w, 1.0, 0.0, 0.0, f0, t)
            })
            .sum::<f64>()
    };
    // Sine road through k2 and c2 = beta k2: modal force phi2 k2 (zr + beta zr') / modal mass.
    let (a, f) = (0.01, 2.0);
    let big_w = 2.0 * std::f64::consts::PI * f;
    let exact_sine = |dof: usize, t: f64| {
        modes
            .iter()
            .map(|&(w, phi, mass)| {
                let g = phi[1] * 50000.0 * a / mass;
                phi[dof] * oscillator(w, 0.5 * BETA * w, big_w, g, g * BETA * big_w, 0.0, t)
            })
            .sum::<f64>()
    };
    let sine = Profile::Sine(Sine {
        amplitude: a,
        frequency: f,
        start: 0.0,
    });
    let static_top = force / 5000.0 + force / 50000.0;
    for (integrator, tol_force, tol_sine) in [
        (Integrator::Rk4, 1e-6, 1e-6),
        (Integrator::Zoh, 1e-11, 1e-3),
    ] {
        let t = simulate(&rt, Profile::Flat, Constant(force), integrator, 1e-3, 3.0);
        let t2 = simulate(&rt, sine.clone(), Passive, integrator, 1e-3, 3.0);
        for dof in 0..2 {
            let e = max_error(&t, 2 * dof, |time| exact_force(dof, time)) / static_top;
            let e2 = max_error(&t2, 2 * dof, |time| exact_sine(dof, time)) / a;
            println!(
                "2-DOF z{} {integrator:?}: step force {e:.3e}, sine road {e2:.3e}",
                dof + 1
            );
            assert!(e < tol_force, "{integrator:?} step z{}: {e:e}", dof + 1);
            assert!(e2 < tol_sine, "{integrator:?} sine z{}: {e2:e}", dof + 1);
        }
    }
}

#[test]
fn rk4_converges_at_fourth_order() {
    let (_, rt) = build(ONE_DOF);
    let (a, f) = (0.015, 3.0);
    let big_w = 2.0 * std::f64::consts::PI * f;
    let sine = Profile::Sine(Sine {
        amplitude: a,
        frequency: f,
        start: 0.0,
    });
    let exact = |t: f64| oscillator(W1, ZETA1, big_w, W1 * W1 * a, 0.0, 0.0, t);
    let errors: Vec<f64> = [8e-3, 4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&dt| {
            max_error(
                &simulate(&rt, sine.clone(), Passive, Integrator::Rk4, dt, 2.0),
                0,
                exact,
            )
        })
        .collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        println!("RK4 error ratio as dt halves: {ratio:.2}");
        assert!(
            (14.0..18.5).contains(&ratio),
            "ratio {ratio}, errors {errors:?}"
        );
    }
    // The hold integrator with the road interpolated linearly is second-order in the road.
    let errors: Vec<f64> = [8e-3, 4e-3, 2e-3]
        .iter()
        .map(|&dt| {
            max_error(
                &simulate(&rt, sine.clone(), Passive, Integrator::Zoh, dt, 2.0),
                0,
                exact,
            )
        })
        .collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        println!("hold error ratio as dt halves: {ratio:.2}");
        assert!(
            (3.5..4.5).contains(&ratio),
            "ratio {ratio}, errors {errors:?}"
        );
    }
}

/// Mechanical energy 1/2 v'M v + 1/2 q'K q of every sample.
fn energies(model: &Model, t: &Trajectory) -> Vec<f64> {
    let second = dense::assemble(model, &model.default_values());
    let n = model.dof_count();
    t.states
        .chunks_exact(2 * n)
        .map(|x| {
            let q = nalgebra::DVector::from_iterator(n, x.iter().step_by(2).copied());
            let v = nalgebra::DVector::from_iterator(n, x.iter().skip(1).step_by(2).copied());
            0.5 * (v.dot(&(&second.mass * &v)) + q.dot(&(&second.stiffness * &q)))
        })
        .collect()
}

fn free_run<C: Controller>(
    model: &Model,
    rt: &RuntimeModel,
    x0: &[f64],
    controller: C,
    integrator: Integrator,
    dt: f64,
    duration: f64,
) -> Vec<f64> {
    let road = RoadInput::for_model(model, &model.default_values(), Profile::Flat).unwrap();
    let options = Options {
        dt,
        duration,
        integrator,
    };
    let mut sim = Simulation::new(rt, &road, controller, options).unwrap();
    sim.set_state(x0).unwrap();
    let mut rec = Recorder::new(rt, sim.steps(), dt, 1);
    sim.run(&mut rec).unwrap();
    energies(model, &rec.finish())
}

#[test]
fn an_undamped_model_conserves_energy_and_a_damped_one_never_gains_it() {
    let undamped = TWO_DOF
        .replace("param c1 = 10", "param c1 = 0")
        .replace("param c2 = 100", "param c2 = 0");
    let (model, rt) = build(&undamped);
    let x0 = [0.01, 0.0, -0.002, 0.0];
    // RK4 loses energy at (w dt)^6 / 72 per step for a mode of frequency w (its amplification factor on
    // the imaginary axis); at dt = 1e-3 over 10 s the fast mode (~77 rad/s) loses ~3e-5 of its share.
    let e = free_run(&model, &rt, &x0, Passive, Integrator::Rk4, 1e-3, 10.0);
    let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max) / e[0];
    println!("undamped 2-DOF, RK4 dt = 1e-3, 10 s: relative energy drift {drift:.2e}");
    assert!(drift < 5e-5, "{drift}");
    assert!(e.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-14)));
    let e = free_run(&model, &rt, &x0, Passive, Integrator::Zoh, 1e-3, 10.0);
    let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max) / e[0];
    println!("undamped 2-DOF, exact hold, 10 s: relative energy drift {drift:.2e}");
    assert!(drift < 1e-10, "{drift}");

    // The damped passive 7-DOF quarter vehicle, released from a displaced chassis: energy never rises.
    let b = "../models/quarter-7dof.qov";
    let text = std::fs::read_to_string(b).unwrap();
    let (model, rt) = build(&text);
    let mut x0 = vec![0.0; 14];
    x0[10] = 0.02; // zsp
    x0[12] = -0.01; // zu
    for integrator in [Integrator::Rk4, Integrator::Zoh] {
        let e = free_run(&model, &rt, &x0, Passive, integrator, 1e-4, 3.0);
        let worst = e
            .windows(2)
            .map(|w| (w[1] - w[0]) / e[0])
            .fold(f64::NEG_INFINITY, f64::max);
        println!(
            "damped 7-DOF {integrator:?}: largest step-to-step energy change {worst:.2e} of E0"
        );
        assert!(
            worst <= 1e-13,
            "{integrator:?}: energy rose by {worst:e} of E0"
        );
        assert!(e.last().unwrap() < &(0.01 * e[0]));
    }
    // With the semi-active constraint a skyhook damper can only take energy out too.
    let params = ParameterSet::defaults(&model);
    let sky = Suspension::new(
        &model,
        params.values(),
        Law::Skyhook {
            gain: 5000.0,
            variant: SkyhookVariant::Paper,
        },
        Limits {
            semi_active: true,
            max_force: None,
        },
    )
    .unwrap();
    let e = free_run(&model, &rt, &x0, sky, Integrator::Zoh, 1e-4, 3.0);
    // The force is held over a step, so within a step its power may change sign: allow O(dt^2).
    let worst = e
        .windows(2)
        .map(|w| (w[1] - w[0]) / e[0])
        .fold(f64::NEG_INFINITY, f64::max);
    println!("semi-active skyhook 7-DOF: largest step-to-step energy change {worst:.2e} of E0");
    assert!(worst <= 1e-6, "{worst:e}");
}

#[test]
fn rk4_refuses_an_unstable_step_and_names_the_largest_stable_one() {
    let (_, rt) = build(ONE_DOF);
    let limit = rk4_largest_stable_dt(&rt.numeric().a).unwrap().unwrap();
    // The eigenvalues are -zeta w +- i w sqrt(1 - zeta^2): |lambda| = w.
    let angle = limit.eigenvalue.im.atan2(limit.eigenvalue.re);
    let expected = rk4_stability_radius(angle).unwrap() / W1;
    assert!((limit.largest_stable_dt - expected).abs() < 1e-12);
    assert!((limit.eigenvalue.norm() - W1).abs() < 1e-9);
    // Just inside the limit the free response decays; just outside it grows.
    for (factor, grows) in [(0.98, false), (1.02, true)] {
        let dt = factor * limit.largest_stable_dt;
        let mut rk4 = Rk4::new(&rt);
        let mut x = vec![0.01, 0.0];
        let zero = Input {
            controls: &[0.0],
            roads: &[0.0],
            road_rates: &[0.0],
        };
        for _ in 0..2000 {
            rk4.step(&rt, &mut x, [&zero, &zero, &zero], dt);
        }
        assert_eq!(x[0].abs() > 0.01, grows, "factor {factor}: {x:?}");
    }
    let road = RoadInput::new(Profile::Flat, vec![0.0]).unwrap();
    let options = Options {
        dt: 0.2,
        duration: 1.0,
        integrator: Integrator::Rk4,
    };
    let err = Simulation::new(&rt, &road, Passive, options).err().unwrap();
    match &err {
        SimulateError::StepTooLarge {
            largest_stable_dt, ..
        } => assert!((largest_stable_dt - limit.largest_stable_dt).abs() < 1e-15),
        other => panic!("{other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.contains(&format!("{:.4e}", limit.largest_stable_dt)),
        "{text}"
    );
    // The exact hold integrator takes any step.
    let options = Options {
        integrator: Integrator::Zoh,
        ..options
    };
    assert!(Simulation::new(&rt, &road, Passive, options).is_ok());
}

/// RK4's step check decides as A's eigenvalues do: at the largest step its spectral radius bound passes
/// without them (against the eigenvalues' limit, computed apart), for the 7-DOF quarter vehicle and for
/// modes in every direction of the left half-plane, including near RK4's narrowest direction
/// (about 123 degrees); and at steps from 1e-5 s to 0.1 s, at the limit and just past it.
#[test]
fn the_rk4_step_check_decides_as_the_eigenvalues_do() {
    // A mode lambda = r e^(i theta) as the 2x2 block [[Re, Im], [-Im, Re]] (normal: its powers' norms
    // are near r^k, so the bound is nearly the radius and the shortcut reaches close to the limit).
    let mut cases: Vec<nalgebra::DMatrix<f64>> = (0..=45)
        .map(|k| {
            let theta = (90.0 + 2.0 * k as f64).to_radians();
            let (re, im) = (50.0 * theta.cos(), 50.0 * theta.sin());
            nalgebra::DMatrix::from_row_slice(2, 2, &[re, im, -im, re])
        })
        .collect();
    let text = std::fs::read_to_string("../models/quarter-7dof.qov").unwrap();
    let (_, rt) = build(&text);
    cases.push(rt.numeric().a);
    for a in &cases {
        let limit = rk4_largest_stable_dt(a)
            .expect("the entries are in range")
            .expect("damped modes limit the step")
            .largest_stable_dt;
        let radius = a
            .clone()
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        // The largest step the bound passes alone: below the limit, and passed.
        let bound = spectral_radius_bound(a, 1e-3);
        assert!(bound >= radius * (1.0 - 1e-12), "{bound} < {radius}");
        let edge = RK4_SMALLEST_STABILITY_RADIUS / bound;
        assert!(
            spectral_radius_bound(a, edge) * edge <= RK4_SMALLEST_STABILITY_RADIUS * (1.0 + 1e-12)
        );
        assert!(
            edge <= limit,
            "the bound passes {edge} s beyond the limit {limit} s"
        );
        assert!(rk4_step_check(a, edge * (1.0 - 1e-9)).is_ok());
        // Beyond the bound, the eigenvalues decide: at the limit, just past it, and a grid.
        assert!(rk4_step_check(a, limit).is_ok());
        assert!(rk4_step_check(a, limit * (1.0 + 1e-9)).is_err());
        for k in 0..=60 {
            let dt = 1e-5 * 10f64.powf(k as f64 / 15.0);
            assert_eq!(rk4_step_check(a, dt).is_ok(), dt <= limit, "dt {dt}");
        }
    }
    // The quarter vehicle's usual steps (1e-3 s, 1e-4 s) take the shortcut.
    let a = &cases[cases.len() - 1];
    for dt in [1e-3, 1e-4] {
        assert!(spectral_radius_bound(a, dt) * dt <= RK4_SMALLEST_STABILITY_RADIUS);
    }
}

/// A controller that goes haywire at 0.1 s.
struct Haywire;

impl Controller for Haywire {
    fn forces(&mut self, t: f64, _x: &[f64], _r: &[f64], u: &mut [f64]) {
        u.fill(if t >= 0.1 { f64::NAN } else { 0.0 });
    }
}

#[test]
fn a_non_finite_state_stops_the_run_naming_time_and_state() {
    let (_, rt) = build(ONE_DOF);
    let road = RoadInput::new(Profile::Flat, vec![0.0]).unwrap();
    for integrator in [Integrator::Rk4, Integrator::Zoh] {
        let options = Options {
            dt: 1e-3,
            duration: 1.0,
            integrator,
        };
        let mut sim = Simulation::new(&rt, &road, Haywire, options).unwrap();
        let err = sim.run(&mut ()).unwrap_err();
        match &err {
            SimulateError::NonFinite { time, state, .. } => {
                assert!((time - 0.101).abs() < 1e-9, "{time}");
                assert!(state == "z" || state == "z_dot", "{state}");
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().contains("t = 0.101"), "{err}");
    }
}

#[test]
fn the_rk4_map_is_the_staged_rk4_step_and_the_hold_is_its_matrices() {
    // The two-DOF chain has a damper to the road, so the road velocities enter too. Inputs vary every
    // step (a force and a road that are not constant): the affine RK4 map against the four-stage step,
    // and the exact hold against its matrices applied with nalgebra, for 2000 steps.
    let (_, rt) = build(TWO_DOF);
    let numeric = rt.numeric();
    let dt = 1e-3;
    let mut staged = Rk4::new(&rt);
    let mut map = Rk4Map::from_numeric(&numeric, dt);
    let mut hold = Hold::from_numeric(&numeric, rt.zero_state(), dt);
    let m = HoldStep::new(&numeric, dt);
    let (mut xa, mut xb, mut xh) = (rt.zero_state(), rt.zero_state(), rt.zero_state());
    let road = |t: f64| (0.01 * (7.0 * t).sin(), 0.07 * (7.0 * t).cos());
    let (mut largest, mut worst_rk4, mut worst_hold) = (0.0_f64, 0.0_f64, 0.0_f64);
    for i in 0..2000 {
        let t = i as f64 * dt;
        let u = [100.0 * (0.37 * i as f64).sin()];
        let at = [road(t), road(t + 0.5 * dt), road(t + dt)];
        let w = at.map(|(h, _)| [h]);
        let r = at.map(|(_, v)| [v]);
        let input = |k: usize| Input {
            controls: &u,
            roads: &w[k],
            road_rates: &r[k],
        };
        staged.step(&rt, &mut xa, [&input(0), &input(1), &input(2)], dt);
        map.step(&mut xb, &u, [&w[0], &w[1], &w[2]], [&r[0], &r[1], &r[2]]);
        let before = nalgebra::DVector::from_column_slice(&xh);
        let expected = &m.phi * before
            + &m.controls * nalgebra::DVector::from_column_slice(&u)
            + &m.road0 * nalgebra::DVector::from_column_slice(&w[0])
            + &m.road1 * nalgebra::DVector::from_column_slice(&w[2]);
        hold.step(&mut xh, &u, &w[0], &w[2]);
        for (((a, b), h), e) in xa.iter().zip(&xb).zip(&xh).zip(expected.iter()) {
            largest = largest.max(a.abs()).max(h.abs());
            worst_rk4 = worst_rk4.max((a - b).abs());
            worst_hold = worst_hold.max((h - e).abs());
        }
        // The hold's matrices are compared step by step from the same state.
        xh.copy_from_slice(expected.as_slice());
    }
    assert!(largest > 1e-4, "the inputs moved the model: {largest}");
    assert!(
        worst_rk4 <= 1e-12 * largest,
        "RK4 map vs stages {worst_rk4:e} of {largest:e}"
    );
    assert!(
        worst_hold <= 1e-14 * largest,
        "hold vs its matrices {worst_hold:e} of {largest:e}"
    );
}

#[test]
fn a_recorder_reusing_an_earlier_trajectory_records_the_same_run() {
    // The storage of a longer run of another model (other widths, leftover samples) must not leak into
    // the new recording: the same run recorded fresh and into reused storage is the same trajectory.
    let (_, one) = build(ONE_DOF);
    let (_, two) = build(TWO_DOF);
    let road = RoadInput::new(Profile::Step(Step::default()), vec![0.0]).unwrap();
    let options = |duration| Options {
        dt: 1e-3,
        duration,
        integrator: Integrator::Rk4,
    };
    let mut sim = Simulation::new(&one, &road, Passive, options(0.5)).unwrap();
    let mut rec = Recorder::new(&one, sim.steps(), 1e-3, 1);
    sim.run(&mut rec).unwrap();
    let old = rec.finish();
    let record = |storage| {
        let mut sim = Simulation::new(&two, &road, Passive, options(0.2)).unwrap();
        let mut rec = Recorder::reusing(&two, sim.steps(), 1e-3, 1, storage);
        sim.run(&mut rec).unwrap();
        rec.finish()
    };
    let fresh = record(Trajectory::default());
    let reused = record(old);
    assert_eq!(fresh.len(), 201);
    assert_eq!(reused, fresh);
}
