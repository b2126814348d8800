//! Every generated step and evaluation agrees with the run-time path (`qov::Plant`, what `qov sim`
//! runs) over the bump, to 1e-9 of each series' largest magnitude: `...Rk4::step`, `rk4_step`, `hold`,
//! `rk4_affine` (where generated), `derivative_into`, `derivative`, `outputs_into`, the `StateSpace`
//! implementation run by `Simulation`, and the numeric and symbolic matrices. The models exercise the
//! terms the built-in models do not: a damper to a road (road velocities enter the derivative and the
//! outputs), an actuator to the ground and one to a road, a rigid body with pitch and roll, springs and
//! dampers to roads at lever arms, inerters between bodies and to the ground, massless nodes of every
//! kind, and parameters named after Rust keywords.

use qov::core::time::road::RoadInput;
use qov::core::time::run::simulate_on;
use qov::core::time::simulate::Trajectory;
use qov::{Controller, Integrator, Options, Plant, Road};

/// The agreement asked of every series, relative to its largest magnitude over the run.
const TOL: f64 = 1e-9;
/// The step and the duration of every run: the bump starts at 0.5 s and lasts 0.25 s.
const DT: f64 = 1e-4;
const DURATION: f64 = 1.5;

/// Row-major series (`width` values a sample) `got` within `TOL` of `expected`, column by column,
/// relative to each expected column's largest magnitude; every column must move.
fn assert_series_close(what: &str, got: &[f64], expected: &[f64], width: usize, names: &[String]) {
    assert_eq!(got.len(), expected.len(), "{what}: lengths");
    assert!(
        width > 0 && !expected.is_empty(),
        "{what}: nothing to compare"
    );
    for j in 0..width {
        let column = |v: &[f64]| v.chunks_exact(width).map(|r| r[j]).collect::<Vec<_>>();
        let (g, e) = (column(got), column(expected));
        let scale = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let name = names.get(j).map_or("?", String::as_str);
        assert!(scale > 0.0, "{what} `{name}`: the reference never moves");
        let (worst, at) = g
            .iter()
            .zip(&e)
            .enumerate()
            .map(|(i, (a, b))| ((a - b).abs(), i))
            .fold((0.0f64, 0), |m, x| if x.0 > m.0 { x } else { m });
        assert!(
            worst <= TOL * scale,
            "{what} `{name}`: off by {worst:e} at sample {at} (scale {scale:e}, relative {:e}): {} vs {}",
            worst / scale,
            g[at],
            e[at]
        );
    }
}

/// The largest magnitude of column `j` of a row-major series.
fn peak(series: &[f64], width: usize, j: usize) -> f64 {
    series
        .chunks_exact(width)
        .fold(0.0f64, |m, r| m.max(r[j].abs()))
}

/// A run-time run of `text` over the bump: its trajectory, its road input and the plant.
struct Reference {
    plant: Plant,
    controller: Controller,
    road: RoadInput,
    rk4: Trajectory,
    zoh: Trajectory,
}

impl Reference {
    fn new(name: &str, text: &str, controller: Controller) -> Reference {
        let plant = Plant::from_text(name, text).expect("the model loads");
        let run = |integrator| {
            let options = Options {
                dt: DT,
                duration: DURATION,
                integrator,
            };
            let run = plant
                .simulate(Road::bump(), controller, options)
                .expect("the run-time run");
            assert_eq!(
                run.engine(),
                qov::Engine::Runtime,
                "{name}: the run-time path"
            );
            run.trajectory().clone()
        };
        let (rk4, zoh) = (run(Integrator::Rk4), run(Integrator::Zoh));
        let road = plant
            .run_plan(&Road::bump(), &controller, options(Integrator::Rk4))
            .expect("a plan")
            .road;
        Reference {
            plant,
            controller,
            road,
            rk4,
            zoh,
        }
    }

    /// The road heights and velocities at time `t`.
    fn road_at<const NR: usize>(&self, t: f64) -> ([f64; NR], [f64; NR]) {
        let (mut w, mut r) = ([0.0; NR], [0.0; NR]);
        self.road.sample(t, &mut w, &mut r);
        (w, r)
    }

    /// The roads and road velocities at the start, middle and end of step `k`, as `Simulation` reads them.
    fn step_roads<const NR: usize>(&self, k: usize) -> ([[f64; NR]; 3], [[f64; NR]; 3]) {
        let t = k as f64 * DT;
        let (a, b, c) = (
            self.road_at(t),
            self.road_at(t + 0.5 * DT),
            self.road_at(t + DT),
        );
        ([a.0, b.0, c.0], [a.1, b.1, c.1])
    }
}

fn options(integrator: Integrator) -> Options {
    Options {
        dt: DT,
        duration: DURATION,
        integrator,
    }
}

/// Row `k` of a row-major series as an array.
fn row<const W: usize>(series: &[f64], k: usize) -> [f64; W] {
    std::array::from_fn(|j| series[k * W + j])
}

/// Checks every generated item of the type `$ty` (its `...System` from `Default`) against the run-time
/// reference of the same model. `rates` when road velocities enter (the RK4 steps and `derivative`
/// take them; no `rk4_affine`), `no_rates` otherwise.
macro_rules! check_generated {
    ($ty:ty, $reference:expr, $kind:ident) => {{
        const N: usize = <$ty>::STATES;
        const NU: usize = <$ty>::CONTROLS;
        const NR: usize = <$ty>::ROADS;
        const NO: usize = <$ty>::OUTPUTS;
        let reference: &Reference = $reference;
        let system = <$ty>::default().system();
        let steps = reference.rk4.len() - 1;
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let state_names = names(&<$ty>::STATE_NAMES);
        let output_names = names(&<$ty>::OUTPUT_NAMES);
        assert_eq!(state_names, reference.rk4.state_names);
        assert_eq!(output_names, reference.rk4.output_names);
        assert_eq!(
            <$ty>::PARAMETER_NAMES.to_vec(),
            reference
                .plant
                .model()
                .parameters
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
        );
        assert_eq!(<$ty>::ROAD_RATES, check_generated!(@rates $kind));

        // The numeric matrices and the symbolic nonzeros are the run-time ones.
        let (ours, theirs) = (
            qov::core::system::state_space::StateSpace::numeric(&system),
            reference.plant.numeric(),
        );
        for (what, a, b) in [
            ("A", &ours.a, &theirs.a),
            ("Bu", &ours.bu, &theirs.bu),
            ("Bw", &ours.bw, &theirs.bw),
            ("Bw_rate", &ours.bw_rate, &theirs.bw_rate),
            ("C", &ours.c, &theirs.c),
            ("Du", &ours.du, &theirs.du),
            ("Dw", &ours.dw, &theirs.dw),
            ("Dw_rate", &ours.dw_rate, &theirs.dw_rate),
        ] {
            assert_eq!(a.shape(), b.shape(), "{what}");
            for (p, q) in a.iter().zip(b.iter()) {
                // The same expressions evaluated in another order: rounding only.
                assert!((p - q).abs() <= 1e-12 * q.abs(), "{what}: {p} vs {q}");
            }
        }
        let symbolic = reference.plant.symbolic();
        let text = |m: &qov::SymMatrix| {
            m.nonzeros()
                .map(|(r, c, e)| (r, c, e.to_text()))
                .collect::<Vec<_>>()
        };
        let generated = |m: &[(usize, usize, &str)]| {
            m.iter()
                .map(|&(r, c, e)| (r, c, e.to_string()))
                .collect::<Vec<_>>()
        };
        assert_eq!(generated(<$ty>::A_SYMBOLIC), text(&symbolic.a));
        assert_eq!(generated(<$ty>::BW_RATE_SYMBOLIC), text(&symbolic.bw_rate));
        assert_eq!(generated(<$ty>::DW_RATE_SYMBOLIC), text(&symbolic.dw_rate));

        // RK4: the `...Rk4` type and `rk4_step`, replaying the run's controls and roads.
        let traj = &reference.rk4;
        let rk4 = system.rk4(DT);
        let (mut fast, mut plain) = ([0.0; N], [0.0; N]);
        let (mut fast_states, mut plain_states) = (fast.to_vec(), plain.to_vec());
        for k in 0..steps {
            let u: [f64; NU] = row(&traj.controls, k);
            let (w, w_rate) = reference.step_roads::<NR>(k);
            check_generated!(@rk4 $kind, rk4, system, fast, plain, u, w, w_rate);
            fast_states.extend_from_slice(&fast);
            plain_states.extend_from_slice(&plain);
        }
        assert_series_close("Rk4::step", &fast_states, &traj.states, N, &state_names);
        assert_series_close("rk4_step", &plain_states, &traj.states, N, &state_names);
        check_generated!(@affine $kind, system, traj, steps, reference, state_names);

        // The exact hold step against the run-time ZOH run.
        let zoh = &reference.zoh;
        let hold = system.hold(DT);
        let mut x = [0.0; N];
        let mut held = x.to_vec();
        for k in 0..steps {
            let u: [f64; NU] = row(&zoh.controls, k);
            let (w, _) = reference.step_roads::<NR>(k);
            hold.step(&mut x, &u, &w[0], &w[2]);
            held.extend_from_slice(&x);
        }
        assert_series_close("hold", &held, &zoh.states, N, &state_names);

        // The derivative and the outputs at every recorded sample of the RK4 run.
        let (mut accelerations, mut velocities, mut outputs) = (vec![], vec![], vec![]);
        for k in 0..traj.len() {
            let x: [f64; N] = row(&traj.states, k);
            let u: [f64; NU] = row(&traj.controls, k);
            let w: [f64; NR] = row(&traj.roads, k);
            let w_rate: [f64; NR] = row(&traj.road_rates, k);
            let mut dx = [0.0; N];
            system.derivative_into(&x, &u, &w, &w_rate, &mut dx);
            let short = check_generated!(@derivative $kind, system, x, u, w, w_rate);
            assert_eq!(short, dx, "derivative equals derivative_into");
            // The DOFs' pairs; the massless nodes' states follow them.
            accelerations.extend(dx.chunks_exact(2).take(<$ty>::DOFS).map(|p| p[1]));
            velocities.extend(dx.chunks_exact(2).take(<$ty>::DOFS).map(|p| p[0]));
            let mut y = [0.0; NO];
            system.outputs_into(&x, &u, &w, &w_rate, &mut y);
            outputs.extend_from_slice(&y);
        }
        let nd = <$ty>::DOFS;
        let dofs: Vec<String> = state_names.iter().take(2 * nd).step_by(2).cloned().collect();
        assert_series_close("derivative_into", &accelerations, &traj.accelerations, nd, &dofs);
        let state_velocities: Vec<f64> = traj
            .states
            .chunks_exact(N)
            .flat_map(|x| x[..2 * nd].chunks_exact(2).map(|p| p[1]))
            .collect();
        assert_series_close("derivative_into (rates)", &velocities, &state_velocities, nd, &dofs);
        assert_series_close("outputs_into", &outputs, &traj.outputs, NO, &output_names);

        // The `StateSpace` implementation as `Simulation` runs it (its fixed-size steps where it has them).
        for (integrator, expected) in [(Integrator::Rk4, &reference.rk4), (Integrator::Zoh, &reference.zoh)] {
            let plan = reference
                .plant
                .run_plan(&Road::bump(), &reference.controller, options(integrator))
                .expect("a plan");
            let run = simulate_on(&system, &plan, Trajectory::default()).expect("the generated run");
            let t = &run.trajectory;
            let what = format!("Simulation of the generated type, {integrator:?}");
            assert_series_close(&format!("{what}: states"), &t.states, &expected.states, N, &state_names);
            assert_series_close(&format!("{what}: outputs"), &t.outputs, &expected.outputs, NO, &output_names);
            assert_series_close(&format!("{what}: accelerations"), &t.accelerations, &expected.accelerations, nd, &dofs);
        }
    }};
    (@rates rates) => { true };
    (@rates no_rates) => { false };
    (@rk4 rates, $rk4:ident, $system:ident, $fast:ident, $plain:ident, $u:ident, $w:ident, $w_rate:ident) => {
        $rk4.step(&mut $fast, &$u, &$w, &$w_rate);
        $system.rk4_step(&mut $plain, &$u, &$w, &$w_rate, DT);
    };
    (@rk4 no_rates, $rk4:ident, $system:ident, $fast:ident, $plain:ident, $u:ident, $w:ident, $w_rate:ident) => {
        let _ = &$w_rate;
        $rk4.step(&mut $fast, &$u, &$w);
        $system.rk4_step(&mut $plain, &$u, &$w, DT);
    };
    (@derivative rates, $system:ident, $x:ident, $u:ident, $w:ident, $w_rate:ident) => {
        $system.derivative(&$x, &$u, &$w, &$w_rate)
    };
    (@derivative no_rates, $system:ident, $x:ident, $u:ident, $w:ident, $w_rate:ident) => {
        $system.derivative(&$x, &$u, &$w)
    };
    (@affine rates, $system:ident, $traj:ident, $steps:ident, $reference:ident, $names:ident) => {};
    (@affine no_rates, $system:ident, $traj:ident, $steps:ident, $reference:ident, $names:ident) => {{
        let affine = $system.rk4_affine(DT);
        let mut x = [0.0; N];
        let mut states = x.to_vec();
        for k in 0..$steps {
            let u: [f64; NU] = row(&$traj.controls, k);
            let (w, _) = $reference.step_roads::<NR>(k);
            affine.step(&mut x, &u, &w);
            states.extend_from_slice(&x);
        }
        assert_series_close("rk4_affine", &states, &$traj.states, N, &$names);
    }};
}

mod seat_on_floor {
    use super::*;

    qov::model!("tests/generated/seat-on-floor.qov");

    /// The same network as `tests/generated/seat-on-floor.qov`, declared by attributes.
    #[derive(Debug, Clone, Copy, PartialEq, qov::Model)]
    #[qov(road floor)]
    #[qov(mass seat   dof = zs mass = ms)]
    #[qov(mass pelvis dof = zp mass = mp)]
    #[qov(mass head   dof = zh mass = mh)]
    #[qov(spring ks seat   -- floor)]
    #[qov(damper cs seat   -- floor)]
    #[qov(spring kp pelvis -- seat)]
    #[qov(damper cp pelvis -- seat)]
    #[qov(spring kh head   -- pelvis)]
    #[qov(damper ch head   -- pelvis)]
    #[qov(actuator fa seat -- floor)]
    #[qov(output head_acceleration = acceleration(head))]
    #[qov(output seat_damper_force = force(cs))]
    #[qov(output floor_velocity    = velocity(floor))]
    #[qov(output seat_deflection   = deflection(seat, floor))]
    struct SeatDerived {
        #[qov(15 kg)]
        ms: f64,
        #[qov(30000 N/m)]
        ks: f64,
        #[qov(1200 N*s/m)]
        cs: f64,
        #[qov(35 kg)]
        mp: f64,
        #[qov(60000 N/m)]
        kp: f64,
        #[qov(2000 N*s/m)]
        cp: f64,
        #[qov(6 kg)]
        mh: f64,
        #[qov(50000 N/m)]
        kh: f64,
        #[qov(400 N*s/m)]
        ch: f64,
    }

    fn reference() -> Reference {
        Reference::new(
            "seat-on-floor.qov",
            SeatOnFloor::SOURCE,
            Controller::skyhook(800.0),
        )
    }

    #[test]
    fn a_damper_to_the_floor_through_model_macro_agrees_with_the_runtime_path() {
        let reference = reference();
        // The floor velocity matters here: the head's peak with it and without it differ.
        let system = SeatOnFloor::default().system();
        let head = SeatOnFloor::STATES / 2;
        assert_eq!(SeatOnFloor::OUTPUT_NAMES[head], "head_acceleration");
        let peak_head = peak(&reference.rk4.outputs, SeatOnFloor::OUTPUTS, head);
        assert!(peak_head > 1.0, "{peak_head}");
        let mut without_rates = [0.0; 6];
        let mut peak_without = 0.0f64;
        for k in 0..reference.rk4.len() - 1 {
            let u: [f64; 1] = row(&reference.rk4.controls, k);
            let (w, _) = reference.step_roads::<1>(k);
            system.rk4_step(&mut without_rates, &u, &w, &[[0.0]; 3], DT);
            let mut y = [0.0; 7];
            let t = (k + 1) as f64 * DT;
            let (w1, _) = reference.road_at::<1>(t);
            system.outputs_into(&without_rates, &u, &w1, &[0.0], &mut y);
            peak_without = peak_without.max(y[head].abs());
        }
        assert!(
            (peak_without - peak_head).abs() > 0.1 * peak_head,
            "the floor velocity changes the head's peak: {peak_without} vs {peak_head}"
        );
        check_generated!(SeatOnFloor, &reference, rates);
    }

    #[test]
    fn a_damper_to_the_floor_through_derive_agrees_with_the_runtime_path() {
        check_generated!(SeatDerived, &reference(), rates);
    }
}

mod series_nodes {
    use super::*;

    qov::model!("tests/generated/series-nodes.qov");

    #[test]
    fn massless_nodes_of_every_kind_agree_with_the_runtime_path() {
        let reference = Reference::new(
            "series-nodes.qov",
            SeriesNodes::SOURCE,
            Controller::skyhook(800.0),
        );
        // Two states per DOF, then the nodes': tip's two, then the one-state nodes in declaration
        // order, mount (first-order) and isd's velocity, and none for the eliminated tyre patch.
        assert_eq!(
            reference.plant.model().state_names(),
            [
                "zs", "zs_dot", "zu", "zu_dot", "tip", "tip_dot", "mount", "isd_dot"
            ]
        );
        assert_eq!(SeriesNodes::STATES, 8);
        check_generated!(SeriesNodes, &reference, no_rates);
    }
}

mod body_on_roads {
    use super::*;

    qov::model!("tests/generated/body-on-roads.qov");

    #[test]
    fn a_pitching_rolling_body_tied_to_roads_at_lever_arms_agrees_with_the_runtime_path() {
        let reference = Reference::new(
            "body-on-roads.qov",
            BodyOnRoads::SOURCE,
            Controller::skyhook(1500.0),
        );
        // The terms this model is for are there: road velocities through lever arms, inerters (a full
        // mass matrix), actuators to the ground, and outputs of road velocities.
        let symbolic = reference.plant.symbolic();
        assert!(
            symbolic.bw_rate.nonzero_count() >= 6,
            "rates on pitch, roll and heave"
        );
        assert!(symbolic.dw_rate.nonzero_count() > 0);
        let controls = &reference.rk4.controls;
        for j in 0..BodyOnRoads::CONTROLS {
            assert!(
                peak(controls, BodyOnRoads::CONTROLS, j) > 1.0,
                "actuator {j} pushes"
            );
        }
        check_generated!(BodyOnRoads, &reference, rates);
    }
}

mod keywords {
    use super::*;

    qov::model!("tests/generated/keywords.qov");

    /// Part of the same network by attributes, its fields raw identifiers.
    #[derive(Debug, Clone, Copy, PartialEq, qov::Model)]
    #[qov(mass body  dof = z mass = r#fn)]
    #[qov(road r#in)]
    #[qov(spring r#gen body -- r#in)]
    #[qov(damper r#type body -- r#in)]
    #[qov(output r#if = acceleration(body))]
    struct Derived {
        #[qov(40 kg)]
        r#fn: f64,
        #[qov(20000 N/m)]
        r#gen: f64,
        #[qov(1500 N*s/m)]
        r#type: f64,
    }

    #[test]
    fn parameters_named_after_rust_keywords_compile_and_give_the_runtime_numbers() {
        let reference = Reference::new(
            "keywords.qov",
            Keywords::SOURCE,
            Controller::skyhook(3000.0),
        );
        check_generated!(Keywords, &reference, rates);
        // The fields: raw where Rust has a raw form, `NAME_` where it has none; the names are the
        // parameters' own everywhere else.
        let mut p = Keywords::default();
        assert_eq!(
            (p.self_, p.r#gen, p.r#type, p.Self_, p.crate_, p.super_),
            (400.0, 20000.0, 1500.0, 180000.0, 200.0, 5000.0)
        );
        assert_eq!((p.__, p.r#move, p.r#union), (1.0, 1.0, 1.0));
        p.set("self", 450.0).expect("a mass");
        p.set("gen", 21000.0).expect("a stiffness");
        assert!(
            p.set("type", -1.0).is_err(),
            "a damping coefficient is not negative"
        );
        assert_eq!((p.self_, p.r#gen), (450.0, 21000.0));
        let json = serde_json::to_string(&p).expect("serialises");
        assert!(
            json.contains("\"self\":450.0") && json.contains("\"gen\":21000.0"),
            "{json}"
        );
        assert!(
            json.contains("\"Self\":") && json.contains("\"_\":") && !json.contains("self_"),
            "{json}"
        );
        assert_eq!(Keywords::PARAMETER_NAMES[..3], ["self", "gen", "type"]);
        assert_eq!(Keywords::STATE_NAMES, ["let", "let_dot", "for", "for_dot"]);

        let text = "model derived\nparam fn = 40 kg\nparam gen = 20000 N/m\nparam type = 1500 N*s/m\n\
                    mass body dof = z mass = fn\nroad in\nspring gen body -- in\ndamper type body -- in\n\
                    output if = acceleration(body)\n";
        check_generated!(
            Derived,
            &Reference::new("derived.qov", text, Controller::passive()),
            rates
        );
    }
}

mod body_on_springs {
    use super::*;

    qov::model!("tests/generated/body-on-springs.qov");

    #[test]
    fn a_pitching_rolling_body_on_springs_to_roads_at_lever_arms_agrees_with_the_runtime_path() {
        let reference = Reference::new(
            "body-on-springs.qov",
            BodyOnSprings::SOURCE,
            Controller::skyhook(1500.0),
        );
        // Springs reach the roads through lever arms; road velocities enter an output only.
        let symbolic = reference.plant.symbolic();
        assert_eq!(symbolic.bw_rate.nonzero_count(), 0);
        assert!(
            symbolic.bw.nonzero_count() >= 6,
            "roads on pitch, roll and heave"
        );
        assert!(symbolic.dw_rate.nonzero_count() > 0);
        check_generated!(BodyOnSprings, &reference, no_rates);
    }
}
