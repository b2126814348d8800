//! Half and full cars from the same generator: symbolic snapshots, and closed forms that the lever-arm
//! kinematics must reproduce — decoupled modes of symmetric cars equal quarter cars with equivalent masses,
//! and the passenger car seated at the centre of mass reduces to quarter-7dof scaled by four.

use nalgebra::{Complex, DMatrix, DVector};
use qov_models::{FullCar, FullCarPassenger, HalfCar, Quarter2Dof, Quarter7Dof, builtin};

fn table(name: &str) -> String {
    let b = builtin(name).unwrap();
    let model = qov_core::load(b.file, b.text).unwrap();
    let sys = qov_core::assembly::assemble(&model).unwrap();
    let x: Vec<String> = (1..=sys.states.len()).map(|i| format!("x{i}")).collect();
    format!(
        "states: {}\nA:\n{}\nBu ({}):\n{}\nBw ({}):\n{}",
        sys.states.join(" "),
        sys.a.to_table(&x),
        sys.controls.join(", "),
        sys.bu.to_table(&sys.controls),
        sys.roads.join(", "),
        sys.bw.to_table(&sys.roads)
    )
}

#[test]
fn half_car_symbolic_a() {
    insta::assert_snapshot!(table("half-car"));
}

#[test]
fn full_car_symbolic_a() {
    insta::assert_snapshot!(table("full-car"));
}

/// Eigenvalues sorted by imaginary part, then real part.
fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut e: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|x, y| x.im.total_cmp(&y.im).then(x.re.total_cmp(&y.re)));
    e
}

fn dense<const R: usize, const C: usize>(m: nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

/// A 2-DOF quarter car with the given sprung mass and Table 1 corner values.
fn quarter(ms: f64, ksp: f64, csp: f64, mu: f64, kt: f64) -> Vec<Complex<f64>> {
    let mut q = Quarter2Dof::default();
    for (n, v) in [
        ("ms", ms),
        ("ksp", ksp),
        ("csp", csp),
        ("mu", mu),
        ("kt", kt),
    ] {
        q.set(n, v).unwrap();
    }
    eigenvalues(&dense(q.a()))
}

fn assert_same_spectrum(mut got: Vec<Complex<f64>>, mut expected: Vec<Complex<f64>>, tol: f64) {
    assert_eq!(got.len(), expected.len());
    let key =
        |x: &Complex<f64>, y: &Complex<f64>| x.im.total_cmp(&y.im).then(x.re.total_cmp(&y.re));
    got.sort_by(key);
    expected.sort_by(key);
    for (g, e) in got.iter().zip(&expected) {
        assert!(
            (g - e).norm() <= tol * e.norm().max(1.0),
            "eigenvalue {g} vs closed form {e}"
        );
    }
}

#[test]
fn symmetric_half_car_splits_into_heave_and_pitch_quarter_cars() {
    // a = b and equal corners: heave sees mb/2 per corner, pitch an equivalent mass Iy/(2 a^2).
    let mut h = HalfCar::default();
    h.set("b", h.a).unwrap();
    let (ksp, csp, mu, kt) = (h.kspf, h.cspf, h.muf, h.ktf);
    let got = eigenvalues(&dense(h.a()));
    let mut expected = quarter(h.mb / 2.0, ksp, csp, mu, kt);
    expected.extend(quarter(h.Iy / (2.0 * h.a * h.a), ksp, csp, mu, kt));
    assert_same_spectrum(got, expected, 1e-9);
}

#[test]
fn half_car_with_a_kf_equal_b_kr_has_uncoupled_body_stiffness() {
    // a*kf = b*kr removes the heave-pitch stiffness coupling; with near-rigid tyres the body modes are then
    // the textbook sqrt((kf + kr)/m) and sqrt((a^2 kf + b^2 kr)/Iy).
    let mut h = HalfCar::default();
    let kr = h.a * h.kspf / h.b;
    h.set("kspr", kr).unwrap();
    h.set("cspf", 0.0).unwrap();
    h.set("cspr", 0.0).unwrap();
    let a = h.a();
    assert!(
        a[(1, 2)].abs() < 1e-12,
        "heave row, pitch column: {}",
        a[(1, 2)]
    );
    assert!(
        a[(3, 0)].abs() < 1e-12,
        "pitch row, heave column: {}",
        a[(3, 0)]
    );
    h.set("ktf", 1e12).unwrap();
    h.set("ktr", 1e12).unwrap();
    let mut freqs: Vec<f64> = eigenvalues(&dense(h.a()))
        .iter()
        .filter(|e| e.im > 0.0)
        .map(|e| e.im)
        .collect();
    freqs.sort_by(f64::total_cmp);
    let heave = ((h.kspf + kr) / h.mb).sqrt();
    let pitch = ((h.a * h.a * h.kspf + h.b * h.b * kr) / h.Iy).sqrt();
    let mut body = [heave, pitch];
    body.sort_by(f64::total_cmp);
    // Tyres of 1e12 N/m move the body modes by about ksp/kt = 2e-8 relative.
    assert!(
        (freqs[0] - body[0]).abs() < 1e-6 * body[0],
        "{} vs {}",
        freqs[0],
        body[0]
    );
    assert!(
        (freqs[1] - body[1]).abs() < 1e-6 * body[1],
        "{} vs {}",
        freqs[1],
        body[1]
    );
}

#[test]
fn symmetric_full_car_splits_into_heave_pitch_roll_and_warp() {
    let f = FullCar::default();
    assert_eq!(f.a, f.b, "the default full car is front/rear symmetric");
    let (ksp, csp, mu, kt) = (f.ksp, f.csp, f.mu, f.kt);
    let got = eigenvalues(&dense(f.a()));
    let mut expected = quarter(f.mb / 4.0, ksp, csp, mu, kt);
    expected.extend(quarter(f.Iy / (4.0 * f.a * f.a), ksp, csp, mu, kt));
    expected.extend(quarter(f.Ix / (4.0 * f.w * f.w), ksp, csp, mu, kt));
    // Warp (left-front and right-rear up, the others down) leaves the body still: each wheel on ksp + kt.
    let warp = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -(ksp + kt) / mu, -csp / mu]);
    expected.extend(eigenvalues(&warp));
    assert_same_spectrum(got, expected, 1e-9);
}

/// H(jw) of every output to the sum of all road inputs (the same profile under every wheel, no delay),
/// by a dense complex solve.
fn equal_road_response(
    a: &DMatrix<f64>,
    bw: &DMatrix<f64>,
    c: &DMatrix<f64>,
    dw: &DMatrix<f64>,
    w: f64,
) -> DVector<Complex<f64>> {
    let n = a.nrows();
    let ones = DVector::from_element(bw.ncols(), 1.0);
    let b = (bw * &ones).map(|v| Complex::new(v, 0.0));
    let m = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(-a[(i, j)], if i == j { w } else { 0.0 })
    });
    let x = m
        .lu()
        .solve(&b)
        .expect("jwI - A is regular off the imaginary-axis eigenvalues");
    c.map(|v| Complex::new(v, 0.0)) * x + (dw * &ones).map(|v| Complex::new(v, 0.0))
}

#[test]
fn full_car_on_an_equal_road_heaves_like_the_quarter_car() {
    let f = FullCar::default();
    let mut q = Quarter2Dof::default();
    for (n, v) in [
        ("ms", f.mb / 4.0),
        ("ksp", f.ksp),
        ("csp", f.csp),
        ("mu", f.mu),
        ("kt", f.kt),
    ] {
        q.set(n, v).unwrap();
    }
    let zb = FullCar::OUTPUT_NAMES
        .iter()
        .position(|n| *n == "zb")
        .unwrap();
    let zsp = Quarter2Dof::OUTPUT_NAMES
        .iter()
        .position(|n| *n == "zsp")
        .unwrap();
    for hz in [0.2, 1.0, 1.3, 3.0, 9.5, 15.0, 30.0] {
        let w = 2.0 * std::f64::consts::PI * hz;
        let full = equal_road_response(
            &dense(f.a()),
            &dense(f.bw()),
            &dense(f.c()),
            &dense(f.dw()),
            w,
        );
        let quarter = equal_road_response(
            &dense(q.a()),
            &dense(q.bw()),
            &dense(q.c()),
            &dense(q.dw()),
            w,
        );
        // The full car's road inputs are four unit inputs together: heave per unit road.
        assert!(
            (full[zb] - quarter[zsp]).norm() < 1e-10 * quarter[zsp].norm(),
            "{hz} Hz: {} vs {}",
            full[zb],
            quarter[zsp]
        );
    }
}

#[test]
fn passenger_car_seated_at_the_centre_is_quarter_7dof_scaled_by_four() {
    let mut f = FullCarPassenger::default();
    f.set("xd", 0.0).unwrap();
    f.set("yd", 0.0).unwrap();
    let mut q = Quarter7Dof::default();
    // The full car's four corners in parallel under one body of 4 x 325 kg: msp, ksp, csp, mu, kt times four.
    for (n, v) in [
        ("msp", f.mb),
        ("ksp", 4.0 * f.ksp),
        ("csp", 4.0 * f.csp),
        ("mu", 4.0 * f.mu),
        ("kt", 4.0 * f.kt),
    ] {
        q.set(n, v).unwrap();
    }
    for (full_name, quarter_name) in [
        ("z1", "z1"),
        ("z2", "z2"),
        ("z3", "z3"),
        ("z4", "z4"),
        ("zst", "zst"),
        ("zb", "zsp"),
    ] {
        let i = FullCarPassenger::OUTPUT_NAMES
            .iter()
            .position(|n| *n == full_name)
            .unwrap();
        let j = Quarter7Dof::OUTPUT_NAMES
            .iter()
            .position(|n| *n == quarter_name)
            .unwrap();
        for hz in [0.3, 1.2, 2.5, 4.0, 6.0, 10.0, 20.0] {
            let w = 2.0 * std::f64::consts::PI * hz;
            let full = equal_road_response(
                &dense(f.a()),
                &dense(f.bw()),
                &dense(f.c()),
                &dense(f.dw()),
                w,
            );
            let quarter = equal_road_response(
                &dense(q.a()),
                &dense(q.bw()),
                &dense(q.c()),
                &dense(q.dw()),
                w,
            );
            assert!(
                (full[i] - quarter[j]).norm() < 1e-9 * quarter[j].norm().max(1e-12),
                "{full_name} at {hz} Hz: {} vs {}",
                full[i],
                quarter[j]
            );
        }
    }
}

#[test]
fn each_corner_controller_measures_the_body_velocity_at_its_corner() {
    use qov_core::time::control::ActuatorSensors;
    // Heave plus lever arm times pitch (and roll) rate, per actuator, from the model's geometry.
    for name in ["half-car", "full-car"] {
        let b = builtin(name).unwrap();
        let model = qov_core::load(b.file, b.text).unwrap();
        let values = model.default_values();
        let sensors = ActuatorSensors::resolve(&model, &values);
        assert_eq!(sensors.len(), model.actuators.len());
        let n = model.state_count();
        let x: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64 + 1.0)).collect();
        let value = |p: &str| values[model.parameter_index(p).unwrap()];
        let rate = |dof: &str| x[2 * model.dof_index(dof).unwrap() + 1];
        for s in &sensors {
            let r = s.read(&x, &[]);
            let (lever_x, lever_y) = match s.name.as_str() {
                "fdf" => (value("a"), 0.0),
                "fdr" => (-value("b"), 0.0),
                "fd_fl" => (value("a"), value("w")),
                "fd_fr" => (value("a"), -value("w")),
                "fd_rl" => (-value("b"), value("w")),
                "fd_rr" => (-value("b"), -value("w")),
                other => panic!("unexpected actuator {other}"),
            };
            let roll = if name == "full-car" {
                lever_y * rate("phi")
            } else {
                0.0
            };
            let expected = rate("zb") + lever_x * rate("theta") + roll;
            assert!(
                (r.body_velocity - expected).abs() < 1e-12,
                "{name} {}: {} vs {expected}",
                s.name,
                r.body_velocity
            );
            let wheel = model
                .actuators
                .iter()
                .find(|a| a.name == s.name)
                .unwrap()
                .lower
                .kinematics
                .dofs[0]
                .0;
            assert_eq!(r.wheel_velocity, x[2 * wheel + 1]);
        }
    }
}
