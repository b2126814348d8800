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
