//! Massless nodes: elements in series against closed forms and against equations written by hand.
//!
//! Tolerances: frequency responses agree to 1e-9 relative to the largest response magnitude of the
//! sweep; symbolic entries agree exactly.

mod common;
use nalgebra::{Complex, DMatrix, DVector};
use qov_core::Plant;
use std::f64::consts::PI;

/// A mass on two springs in series to the ground.
const SERIES_SPRINGS: &str = "
model series \"a mass on two springs in series\"
param m  = 25    kg
param k1 = 10000 N/m
param k2 = 30000 N/m
mass block dof = z mass = m
node mid \"where the springs meet\"
spring k1 block -- mid
spring k2 mid -- ground
";

/// The same mass on one spring of the series stiffness.
const ONE_SPRING: &str = "
model series \"a mass on one spring of the series stiffness\"
param m  = 25    kg
param k1 = 10000 N/m
param k2 = 30000 N/m
mass block dof = z mass = m
spring ks = k1*k2/(k1 + k2) block -- ground
";

#[test]
fn two_springs_in_series_are_one_spring_of_k1_k2_over_k1_plus_k2() {
    let series = common::system(&common::model("series.qov", SERIES_SPRINGS));
    let one = common::system(&common::model("one.qov", ONE_SPRING));
    assert_eq!(series.states, vec!["z", "z_dot"], "the node has no state");
    assert_eq!(series.a, one.a, "A:\n{}\nagainst\n{}", series, one);
    assert_eq!(series.a.get(1, 0).to_text(), "-k1*k2/(k1*m + k2*m)");
    // Numerically: omega^2 = k1 k2 / ((k1 + k2) m).
    let (_, _, numeric, _) = common::at_defaults("series.qov", SERIES_SPRINGS);
    let expected = -10000.0 * 30000.0 / (40000.0 * 25.0);
    assert!((numeric.a[(1, 0)] - expected).abs() <= 1e-12 * expected.abs());
}

/// A wheel between two bodies joined through a node held by three springs: the exact Schur complement.
#[test]
fn a_node_between_three_springs_gives_the_schur_complement_stiffnesses() {
    let text = "
model star
param m1 = 10 kg
param m2 = 20 kg
param ka = 1000 N/m
param kb = 2000 N/m
param kc = 4000 N/m
mass one dof = z1 mass = m1
mass two dof = z2 mass = m2
node hub
spring ka one -- hub
spring kb two -- hub
spring kc hub -- ground
";
    let sys = common::system(&common::model("star.qov", text));
    // K_eff = K_RR - K_RA K_AA^-1 K_AR with K_AA = ka + kb + kc.
    assert_eq!(
        sys.a.get(1, 0).to_text(),
        "-(ka*kb + ka*kc)/(ka*m1 + kb*m1 + kc*m1)"
    );
    assert_eq!(sys.a.get(1, 2).to_text(), "ka*kb/(ka*m1 + kb*m1 + kc*m1)");
    assert_eq!(sys.a.get(3, 0).to_text(), "ka*kb/(ka*m2 + kb*m2 + kc*m2)");
    assert_eq!(
        sys.a.get(3, 2).to_text(),
        "-(ka*kb + kb*kc)/(ka*m2 + kb*m2 + kc*m2)"
    );
}

/// `(-w^2 M + j w C + K) z = (Kw + j w Cw) w`, solved for one road input: the response per unit road.
fn hand_response(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    kw: &[f64],
    cw: &[f64],
    hz: f64,
) -> DVector<Complex<f64>> {
    let w = 2.0 * PI * hz;
    let n = m.nrows();
    let lhs = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(k[(i, j)] - w * w * m[(i, j)], w * c[(i, j)])
    });
    let rhs = DVector::from_fn(n, |i, _| Complex::new(kw[i], w * cw[i]));
    lhs.lu()
        .solve(&rhs)
        .expect("the hand-written system is regular")
}

fn frequencies() -> Vec<f64> {
    (0..60).map(|i| 0.1 * 1.12f64.powi(i)).collect()
}

/// Compares the library's response of output `output` to road `road` with `expected`, relative to
/// the sweep's largest magnitude.
fn assert_response(text: &str, road: &str, output: &str, expected: &dyn Fn(f64) -> Complex<f64>) {
    let plant: Plant = Plant::from_text("model.qov", text).unwrap_or_else(|e| panic!("{e}"));
    let f = frequencies();
    let response = plant
        .frequency_response(road, &f)
        .unwrap_or_else(|e| panic!("{e}"));
    let got = response.output(output).unwrap();
    let want: Vec<Complex<f64>> = f.iter().map(|&hz| expected(hz)).collect();
    let scale = want.iter().map(|z| z.norm()).fold(0.0, f64::max);
    for ((hz, g), w) in f.iter().zip(got).zip(&want) {
        assert!(
            (g - w).norm() <= 1e-9 * scale,
            "{output} at {hz} Hz: library {g}, independent {w}"
        );
    }
}

/// A mass on a Maxwell element (spring k1 in series with damper c) to the road, beside a spring k0.
const MAXWELL: &str = "
model maxwell \"a mass on a Maxwell element and a spring to the road\"
param m  = 300   kg
param k0 = 15000 N/m
param k1 = 40000 N/m
param c  = 2000  N*s/m
mass body dof = z mass = m
node joint \"between the Maxwell element's spring and damper\"
road zr
spring k0 body -- zr
spring k1 body -- joint
damper c joint -- zr
";

#[test]
fn maxwell_transmissibility_is_its_transfer_function() {
    let (m, k0, k1, c) = (300.0, 15000.0, 40000.0, 2000.0);
    // The Maxwell element's impedance k1 c s / (k1 + c s) beside k0: H = G / (m s^2 + G).
    let h = |hz: f64| {
        let s = Complex::new(0.0, 2.0 * PI * hz);
        let g = k0 + k1 * c * s / (k1 + c * s);
        g / (m * s * s + g)
    };
    assert_response(MAXWELL, "zr", "z", &h);
    let model = common::model("maxwell.qov", MAXWELL);
    assert_eq!(model.state_names(), vec!["z", "z_dot", "joint"]);
    assert_eq!(
        model.state_descriptions()[2],
        "displacement of node joint (first-order)"
    );
}

/// A quarter car whose suspension has an inerter in series with a damper (Smith's ISD layout).
const ISD: &str = "
model isd \"quarter car with a series inerter-damper beside the spring\"
param ms = 400    kg
param mu = 40     kg
param ks = 20000  N/m
param b  = 200    kg
param c  = 1500   N*s/m
param kt = 180000 N/m
mass chassis dof = zs mass = ms
mass wheel   dof = zu mass = mu
node isd_node \"between the inerter and the damper\"
road zr
spring ks chassis -- wheel
inerter b chassis -- isd_node
damper c isd_node -- wheel
spring kt wheel -- zr
output strut_force = force(c)
";

#[test]
fn series_inerter_damper_quarter_car_matches_equations_written_by_hand() {
    let model = common::model("isd.qov", ISD);
    assert_eq!(
        model.state_names(),
        vec!["zs", "zs_dot", "zu", "zu_dot", "isd_node_dot"],
        "no spring meets at the node: its velocity is its one state"
    );
    let (ms, mu, ks, b, c, kt) = (400.0, 40.0, 20000.0, 200.0, 1500.0, 180000.0);
    // Coordinates (zs, zu, n): the inerter b (zs'' - n''), the damper c (n' - zu').
    let mass = DMatrix::from_row_slice(3, 3, &[ms + b, 0.0, -b, 0.0, mu, 0.0, -b, 0.0, b]);
    let damping = DMatrix::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 0.0, c, -c, 0.0, -c, c]);
    let stiffness =
        DMatrix::from_row_slice(3, 3, &[ks, -ks, 0.0, -ks, ks + kt, 0.0, 0.0, 0.0, 0.0]);
    let kw = [0.0, kt, 0.0];
    let cw = [0.0; 3];
    let solve = |hz: f64| hand_response(&mass, &damping, &stiffness, &kw, &cw, hz);
    assert_response(ISD, "zr", "zs", &|hz| solve(hz)[0]);
    assert_response(ISD, "zr", "zu", &|hz| solve(hz)[1]);
    // The damper's force on its first end (the node): c (zu' - n').
    assert_response(ISD, "zr", "strut_force", &|hz| {
        let z = solve(hz);
        Complex::new(0.0, 2.0 * PI * hz) * c * (z[1] - z[2])
    });
}

/// A quarter car whose damper reaches the body through a rubber top mount: a spring and a damper in
/// parallel, in series with the main damper.
const BUSHING: &str = "
model bushing \"quarter car with a top mount in series with the damper\"
param ms = 400    kg
param mu = 40     kg
param ks = 20000  N/m
param c  = 1500   N*s/m
param kb = 150000 N/m  \"top mount stiffness\"
param cb = 120    N*s/m \"top mount damping\"
param kt = 180000 N/m
mass chassis dof = zs mass = ms
mass wheel   dof = zu mass = mu
node mount \"the damper's top\"
road zr
spring ks chassis -- wheel
spring kb chassis -- mount
damper cb chassis -- mount
damper c mount -- wheel
spring kt wheel -- zr
output damper_force = force(c)
";

#[test]
fn bushing_in_series_with_a_damper_matches_equations_written_by_hand() {
    let model = common::model("bushing.qov", BUSHING);
    assert_eq!(
        model.state_names().last().map(String::as_str),
        Some("mount")
    );
    let (ms, mu, ks, c, kb, cb, kt) = (400.0, 40.0, 20000.0, 1500.0, 150000.0, 120.0, 180000.0);
    let mass = DMatrix::from_row_slice(3, 3, &[ms, 0.0, 0.0, 0.0, mu, 0.0, 0.0, 0.0, 0.0]);
    let damping = DMatrix::from_row_slice(3, 3, &[cb, 0.0, -cb, 0.0, c, -c, -cb, -c, cb + c]);
    let stiffness =
        DMatrix::from_row_slice(3, 3, &[ks + kb, -ks, -kb, -ks, ks + kt, 0.0, -kb, 0.0, kb]);
    let kw = [0.0, kt, 0.0];
    let cw = [0.0; 3];
    let solve = |hz: f64| hand_response(&mass, &damping, &stiffness, &kw, &cw, hz);
    assert_response(BUSHING, "zr", "zs", &|hz| solve(hz)[0]);
    assert_response(BUSHING, "zr", "zu", &|hz| solve(hz)[1]);
    assert_response(BUSHING, "zr", "damper_force", &|hz| {
        let z = solve(hz);
        Complex::new(0.0, 2.0 * PI * hz) * c * (z[1] - z[2])
    });
}

/// A quarter car with a spring in series with an inerter beside the main spring and damper.
const SPRING_INERTER: &str = "
model spring_inerter \"quarter car with a spring in series with an inerter\"
param ms = 400    kg
param mu = 40     kg
param ks = 20000  N/m
param cs = 1500   N*s/m
param k1 = 60000  N/m
param b  = 150    kg
param kt = 180000 N/m
mass chassis dof = zs mass = ms
mass wheel   dof = zu mass = mu
node tip
road zr
spring ks chassis -- wheel
damper cs chassis -- wheel
spring k1 chassis -- tip
inerter b tip -- wheel
spring kt wheel -- zr
output inerter_force = force(b)
";

#[test]
fn spring_in_series_with_an_inerter_matches_equations_written_by_hand() {
    let model = common::model("spring_inerter.qov", SPRING_INERTER);
    assert_eq!(
        model.state_names()[4..],
        ["tip".to_string(), "tip_dot".to_string()]
    );
    let (ms, mu, ks, cs, k1, b, kt) = (400.0, 40.0, 20000.0, 1500.0, 60000.0, 150.0, 180000.0);
    let mass = DMatrix::from_row_slice(3, 3, &[ms, 0.0, 0.0, 0.0, mu + b, -b, 0.0, -b, b]);
    let damping = DMatrix::from_row_slice(3, 3, &[cs, -cs, 0.0, -cs, cs, 0.0, 0.0, 0.0, 0.0]);
    let stiffness =
        DMatrix::from_row_slice(3, 3, &[ks + k1, -ks, -k1, -ks, ks + kt, 0.0, -k1, 0.0, k1]);
    let kw = [0.0, kt, 0.0];
    let cw = [0.0; 3];
    let solve = |hz: f64| hand_response(&mass, &damping, &stiffness, &kw, &cw, hz);
    assert_response(SPRING_INERTER, "zr", "zs", &|hz| solve(hz)[0]);
    assert_response(SPRING_INERTER, "zr", "zu", &|hz| solve(hz)[1]);
    // The inerter's force on the node: b (zu'' - tip'').
    assert_response(SPRING_INERTER, "zr", "inerter_force", &|hz| {
        let z = solve(hz);
        let w = 2.0 * PI * hz;
        -w * w * b * (z[1] - z[2])
    });
}

#[test]
fn a_node_has_its_force_balance_among_the_equations() {
    let sys = common::system(&common::model("bushing.qov", BUSHING));
    let texts: Vec<&str> = sys.equations.iter().map(|e| e.text.as_str()).collect();
    assert_eq!(
        texts,
        [
            "ms*zs'' = -ks*(zs - zu) - kb*(zs - mount) - cb*(zs' - mount')",
            "mu*zu'' = -ks*(zu - zs) - c*(zu' - mount') - kt*(zu - zr)",
            "0 = -kb*(mount - zs) - cb*(mount' - zs') - c*(mount' - zu')",
        ]
    );
    assert_eq!(sys.equations[2].dof, "mount");
}

#[test]
fn the_static_stiffness_is_condensed_over_the_nodes() {
    use qov_core::assembly::dense;
    let stiffness = |name: &str, text: &str| {
        let model = common::model(name, text);
        let second = dense::assemble(&model, &model.default_values());
        dense::static_stiffness(&model, &second).expect("a regular static stiffness")
    };
    let k = stiffness("series.qov", SERIES_SPRINGS);
    let expected = 10000.0 * 30000.0 / 40000.0;
    assert_eq!(k.shape(), (1, 1));
    assert!((k[(0, 0)] - expected).abs() <= 1e-12 * expected);
    // At rest the top mount, in series with a damper, and the spring in series with an inerter carry
    // nothing: the DOFs feel the main spring and the tyre only. So they do beside a Maxwell element
    // from the body to the ground, whose node no spring ties to a DOF.
    let grounded = format!(
        "{MIXED}param k2 = 5000 N/m\nparam c2 = 800 N*s/m\nnode fa\n\
         damper c2 chassis -- fa\nspring k2 fa -- ground\n"
    );
    let (ks, kt) = (20000.0, 180000.0);
    let want = [[ks, -ks], [-ks, ks + kt]];
    for (name, text) in [
        ("bushing", BUSHING),
        ("mixed", MIXED),
        ("grounded", &grounded),
    ] {
        let k = stiffness(name, text);
        assert_eq!(k.shape(), (2, 2), "{name}");
        for (i, row) in want.iter().enumerate() {
            for (j, w) in row.iter().enumerate() {
                let got = k[(i, j)];
                assert!((got - w).abs() <= 1e-9 * kt, "{name}: K[{i}][{j}] = {got}");
            }
        }
    }
}

/// The dense assembly spans the nodes: its M, C and K equal the symbolic ones entry by entry, and the
/// hand-written ones of the model with two kinds of node.
#[test]
fn the_dense_matrices_over_the_coordinates_equal_the_symbolic_and_the_hand_written_ones() {
    use qov_core::assembly::dense;
    for (name, text) in [
        ("series", SERIES_SPRINGS),
        ("maxwell", MAXWELL),
        ("isd", ISD),
        ("bushing", BUSHING),
        ("spring_inerter", SPRING_INERTER),
        ("mixed", MIXED),
    ] {
        let model = common::model(name, text);
        let sys = common::system(&model);
        let values = model.default_values();
        let value = |p: &str| model.parameter_index(p).map_or(f64::NAN, |i| values[i]);
        let second = dense::assemble(&model, &values);
        for (what, symbolic, numeric) in [
            ("M", &sys.mass, &second.mass),
            ("C", &sys.damping, &second.damping),
            ("K", &sys.stiffness, &second.stiffness),
        ] {
            let exact = symbolic.evaluate(&value);
            let n = model.coordinate_count();
            assert_eq!(exact.shape(), (n, n), "{name} {what}");
            assert_eq!(numeric.shape(), (n, n), "{name} {what}");
            let scale = exact.amax();
            for (x, y) in exact.iter().zip(numeric.iter()) {
                assert!(
                    (x - y).abs() <= 1e-12 * scale,
                    "{name} {what}: {exact} against {numeric}"
                );
            }
        }
    }
    let model = common::model("mixed.qov", MIXED);
    let second = dense::assemble(&model, &model.default_values());
    let (m, c, k) = mixed_matrices();
    for (what, hand, numeric) in [
        ("M", &m, &second.mass),
        ("C", &c, &second.damping),
        ("K", &k, &second.stiffness),
    ] {
        let scale = hand.amax();
        assert!(
            (hand - numeric).amax() <= 1e-12 * scale,
            "{what}: {numeric} against {hand}"
        );
    }
}

/// A quarter car with a node of each order declared in the order first-order, then second-order: a
/// top mount (spring and damper, one state) in series with the damper, and a spring in series with an
/// inerter (two states).
const MIXED: &str = "
model mixed \"quarter car with a top mount on the damper and a spring in series with an inerter\"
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
node mount \"the damper's top\"
node tip   \"between the spring and the inerter\"
road zr
spring ks chassis -- wheel
spring kb chassis -- mount
damper cb chassis -- mount
damper c  mount -- wheel
spring k1 chassis -- tip
inerter b tip -- wheel
spring kt wheel -- zr
role tyre kt
";

/// `MIXED`'s M, C, K over the coordinates (zs, zu, mount, tip), written by hand.
fn mixed_matrices() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (ms, mu, ks, c, kb, cb, k1, b, kt) = MIXED_VALUES;
    #[rustfmt::skip]
    let m = DMatrix::from_row_slice(4, 4, &[
        ms, 0.0, 0.0, 0.0,
        0.0, mu + b, 0.0, -b,
        0.0, 0.0, 0.0, 0.0,
        0.0, -b, 0.0, b,
    ]);
    #[rustfmt::skip]
    let d = DMatrix::from_row_slice(4, 4, &[
        cb, 0.0, -cb, 0.0,
        0.0, c, -c, 0.0,
        -cb, -c, cb + c, 0.0,
        0.0, 0.0, 0.0, 0.0,
    ]);
    #[rustfmt::skip]
    let k = DMatrix::from_row_slice(4, 4, &[
        ks + kb + k1, -ks, -kb, -k1,
        -ks, ks + kt, 0.0, 0.0,
        -kb, 0.0, kb, 0.0,
        -k1, 0.0, 0.0, k1,
    ]);
    (m, d, k)
}

/// `MIXED`'s (ms, mu, ks, c, kb, cb, k1, b, kt).
const MIXED_VALUES: (f64, f64, f64, f64, f64, f64, f64, f64, f64) = (
    400.0, 40.0, 20000.0, 1500.0, 150000.0, 120.0, 60000.0, 150.0, 180000.0,
);

#[test]
fn the_states_of_two_state_nodes_come_before_those_of_one_state_nodes() {
    let model = common::model("mixed.qov", MIXED);
    assert_eq!(
        model.state_names(),
        ["zs", "zs_dot", "zu", "zu_dot", "tip", "tip_dot", "mount"],
        "the pair of `tip` before the one state of `mount`, declared first"
    );
    assert_eq!(
        model.state_descriptions()[4..],
        [
            "displacement of node tip",
            "velocity of node tip",
            "displacement of node mount (first-order)"
        ]
    );
}

#[test]
fn modes_of_a_model_with_a_first_order_node_before_a_second_order_one_are_those_of_its_equations() {
    let plant: Plant = Plant::from_text("mixed.qov", MIXED).unwrap();
    let modes = plant.modes().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        modes.dofs,
        ["zs", "zu", "tip"],
        "shapes over the second-order coordinates"
    );
    let (m, d, k) = mixed_matrices();
    // P(s) = s^2 M + s C + K over (zs, zu, mount, tip); det P has degree 7, one root per state.
    let p = |s: Complex<f64>| {
        DMatrix::from_fn(4, 4, |i, j| {
            s * s * m[(i, j)] + s * d[(i, j)] + Complex::new(k[(i, j)], 0.0)
        })
    };
    let mut count = 0;
    let shapes = modes
        .modes
        .iter()
        .map(|m| (m.eigenvalue, m.shape.clone()))
        .chain(modes.overdamped.iter().map(|m| {
            let shape = m.shape.iter().map(|&x| Complex::new(x, 0.0)).collect();
            (Complex::new(m.eigenvalue, 0.0), shape)
        }));
    for (s, shape) in shapes {
        count += if s.im == 0.0 { 1 } else { 2 };
        let p = p(s);
        let sv = p.clone().svd(false, false).singular_values;
        assert!(sv[3] <= 1e-9 * sv[0], "{s}: singular values {sv}");
        // The shape over (zs, zu, tip), the node without inertia at its least-squares best: P x = 0
        // holds for x = (zs, zu, mount, tip) only if the shape is the null vector's.
        assert_eq!(shape.len(), 3);
        let known = DVector::from_vec(vec![shape[0], shape[1], Complex::new(0.0, 0.0), shape[2]]);
        let rest = &p * &known;
        let column = p.column(2).into_owned();
        let mount = -column.dotc(&rest) / column.dotc(&column);
        let x = DVector::from_vec(vec![shape[0], shape[1], mount, shape[2]]);
        let residual = (&p * &x).norm();
        assert!(
            residual <= 1e-8 * sv[0] * x.norm(),
            "{s}: |P(s) x| = {residual} for the shape {shape:?}"
        );
    }
    assert_eq!(count, 7, "every state's eigenvalue is a mode's");
}

#[test]
fn a_run_of_a_model_with_both_node_orders_has_the_static_load_and_accelerations_of_its_equations() {
    use qov_core::time::controller_spec::ControllerSpec;
    use qov_core::time::metrics::GRAVITY;
    use qov_core::time::road_spec::RoadSpec;
    use qov_core::time::simulate::Options;
    let (ms, mu, ks, c, kb, cb, k1, _, kt) = MIXED_VALUES;
    let plant: Plant = Plant::from_text("mixed.qov", MIXED).unwrap();
    let run = plant
        .simulate(
            RoadSpec::bump(),
            ControllerSpec::passive(),
            Options::default(),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    // At rest the tyre carries the whole weight: nothing in series with a damper or an inerter holds any.
    let load = run.metrics().tyre_load.get("kt").expect("the tyre's load");
    let weight = GRAVITY * (ms + mu);
    assert!(
        (load.static_load - weight).abs() <= 1e-9 * weight,
        "static load {} N, weight {weight} N",
        load.static_load
    );
    // Every recorded DOF acceleration from the force balances written by hand, the states read by name.
    let t = run.trajectory();
    let ns = t.state_names.len();
    let at = |name: &str| t.state_names.iter().position(|s| s == name).unwrap();
    let (izs, ivs, izu, ivu, im, it) = (
        at("zs"),
        at("zs_dot"),
        at("zu"),
        at("zu_dot"),
        at("mount"),
        at("tip"),
    );
    let zs_ddot: Vec<f64> = t.acceleration(0).collect();
    let zu_ddot: Vec<f64> = t.acceleration(1).collect();
    assert_eq!(zs_ddot.len(), t.len());
    let mut want = (Vec::new(), Vec::new());
    for s in 0..t.len() {
        let x = &t.states[s * ns..(s + 1) * ns];
        let (zs, vs, zu, vu, mount, tip) = (x[izs], x[ivs], x[izu], x[ivu], x[im], x[it]);
        let zr = t.roads[s];
        // The mount's balance kb (zs - mount) + cb (zs' - mount') = c (mount' - zu') gives its rate;
        // the tip's, k1 (zs - tip) = b (tip'' - zu''), the inerter's force on the wheel.
        let mount_rate = (kb * (zs - mount) + cb * vs + c * vu) / (cb + c);
        want.0.push(
            (-ks * (zs - zu) - kb * (zs - mount) - cb * (vs - mount_rate) - k1 * (zs - tip)) / ms,
        );
        want.1
            .push((ks * (zs - zu) + c * (mount_rate - vu) + k1 * (zs - tip) - kt * (zu - zr)) / mu);
    }
    for (name, got, want) in [("zs", &zs_ddot, &want.0), ("zu", &zu_ddot, &want.1)] {
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 0.0, "{name}: the bump moves it");
        for (s, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).abs() <= 1e-9 * scale,
                "{name}'' at sample {s}: recorded {g}, by hand {w}"
            );
        }
    }
}

#[test]
fn modes_of_a_model_with_a_first_order_node_solve_the_hand_written_characteristic_equation() {
    let plant: Plant = Plant::from_text("bushing.qov", BUSHING).unwrap();
    let modes = plant.modes().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        modes.dofs,
        ["zs", "zu"],
        "the node's state is in no mode shape"
    );
    let (ms, mu, ks, c, kb, cb, kt) = (400.0, 40.0, 20000.0, 1500.0, 150000.0, 120.0, 180000.0);
    let m = [[ms, 0.0, 0.0], [0.0, mu, 0.0], [0.0, 0.0, 0.0]];
    let d = [[cb, 0.0, -cb], [0.0, c, -c], [-cb, -c, cb + c]];
    let k = [[ks + kb, -ks, -kb], [-ks, ks + kt, 0.0], [-kb, 0.0, kb]];
    // Five states: two oscillatory pairs and one real eigenvalue, each a root of det(s^2 M + s C + K).
    let mut roots: Vec<Complex<f64>> = modes.modes.iter().map(|m| m.eigenvalue).collect();
    roots.extend(
        modes
            .overdamped
            .iter()
            .map(|m| Complex::new(m.eigenvalue, 0.0)),
    );
    assert_eq!(roots.len(), 3);
    for s in roots {
        let p = DMatrix::from_fn(3, 3, |i, j| s * s * m[i][j] + s * d[i][j] + k[i][j]);
        let sv = p.svd(false, false).singular_values;
        assert!(sv[2] <= 1e-9 * sv[0], "{s}: singular values {sv}");
    }
}

#[test]
fn modes_of_a_series_inerter_damper_quarter_car_are_the_roots_of_its_characteristic_equation() {
    let plant: Plant = Plant::from_text("isd.qov", ISD).unwrap();
    let modes = plant.modes().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        modes.dofs,
        ["zs", "zu"],
        "the node's one state is in no shape"
    );
    let (ms, mu, ks, b, c, kt) = (400.0, 40.0, 20000.0, 200.0, 1500.0, 180000.0);
    // Over (zs, zu, n): det(s^2 M + s C + K) = s q(s), q of degree 5, one root per state.
    let m = [[ms + b, 0.0, -b], [0.0, mu, 0.0], [-b, 0.0, b]];
    let d = [[0.0, 0.0, 0.0], [0.0, c, -c], [0.0, -c, c]];
    let k = [[ks, -ks, 0.0], [-ks, ks + kt, 0.0], [0.0, 0.0, 0.0]];
    let mut roots: Vec<Complex<f64>> = modes.modes.iter().map(|m| m.eigenvalue).collect();
    let count = 2 * roots.len() + modes.overdamped.len();
    assert_eq!(count, 5, "every state's eigenvalue is a mode's");
    roots.extend(
        modes
            .overdamped
            .iter()
            .map(|m| Complex::new(m.eigenvalue, 0.0)),
    );
    for s in roots {
        assert!(s.norm() > 1e-6, "{s}: no zero eigenvalue");
        let p = DMatrix::from_fn(3, 3, |i, j| s * s * m[i][j] + s * d[i][j] + k[i][j]);
        let sv = p.svd(false, false).singular_values;
        assert!(sv[2] <= 1e-9 * sv[0], "{s}: singular values {sv}");
    }
}

#[test]
fn the_export_headers_name_and_describe_every_node_state() {
    use qov_core::plant::ExportFormat;
    let plant: Plant = Plant::from_text("mixed.qov", MIXED).unwrap();
    for format in [ExportFormat::Octave, ExportFormat::Python] {
        let text = plant.export(format).unwrap_or_else(|e| panic!("{e}"));
        for (state, name, unit, description) in [
            ("x5", "tip", "m", "displacement of node tip"),
            ("x6", "tip_dot", "m/s", "velocity of node tip"),
            (
                "x7",
                "mount",
                "m",
                "displacement of node mount (first-order)",
            ),
        ] {
            let row = text.lines().find(|l| {
                let words: Vec<&str> = l.split_whitespace().collect();
                words.contains(&state) && words.contains(&name) && words.contains(&unit)
            });
            let row = row.unwrap_or_else(|| panic!("{format:?}: no row for {state}:\n{text}"));
            assert!(row.trim_end().ends_with(description), "{format:?}: {row}");
        }
    }
}
/// A first-order node's row of A is its force balance solved for its rate, exactly and in the
/// parameters' names.
#[test]
fn a_first_order_nodes_row_of_a_is_its_balance_solved_for_its_rate() {
    let row = |name: &str, text: &str, state: &str| {
        let sys = common::system(&common::model(name, text));
        let i = sys.states.iter().position(|s| s == state).unwrap();
        (0..sys.a.cols())
            .map(|j| sys.a.get(i, j).to_text())
            .collect::<Vec<String>>()
    };
    // Maxwell: c (joint' - zr') = k1 (z - joint), the road rate entering through Bw_rate.
    assert_eq!(row("maxwell", MAXWELL, "joint"), ["k1/c", "0", "-k1/c"]);
    let maxwell = common::system(&common::model("maxwell", MAXWELL));
    assert_eq!(maxwell.bw_rate.get(2, 0).to_text(), "1");
    // The top mount: kb (zs - mount) + cb (zs' - mount') = c (mount' - zu').
    let want = [
        "kb/(c + cb)",
        "cb/(c + cb)",
        "0",
        "c/(c + cb)",
        "-kb/(c + cb)",
    ];
    assert_eq!(row("bushing", BUSHING, "mount"), want);
    // The same beside a two-state node, whose columns (tip, tip_dot) do not enter it.
    let mut mixed = want.to_vec();
    mixed.splice(4..4, ["0", "0"]);
    assert_eq!(row("mixed", MIXED, "mount"), mixed);
}
