//! Modal analysis against the characteristic equation of the undamped 2-DOF quarter car, and eigenpair
//! residuals, trace and determinant identities for every model file under `models/`.

use nalgebra::{Complex, DMatrix, DVector};
use qov_core::assembly::assemble;
use qov_core::freq::modal::{analyse, eigenpairs, eigenvalues};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;
use std::f64::consts::PI;

fn system(name: &str, text: &str, sets: &[&str]) -> (NumericSystem, ParameterSet) {
    let model = qov_core::load(name, text).unwrap_or_else(|d| panic!("{}", d.render()));
    let mut params = ParameterSet::defaults(&model);
    for s in sets {
        params.assign(&model, s).expect("valid assignment");
    }
    (
        NumericSystem::new(&assemble(&model).unwrap(), &params),
        params,
    )
}

#[test]
fn undamped_two_dof_frequencies_solve_the_characteristic_equation() {
    let text = include_str!("../../models/quarter-2dof.qov");
    for sets in [
        &["csp=0"][..],
        &["csp=0", "ksp=30000", "mu=60", "kt=250000"][..],
    ] {
        let (sys, params) = system("quarter-2dof.qov", text, sets);
        let p = |n: &str| params.get(n).unwrap();
        let (ms, mu, ks, kt) = (p("ms"), p("mu"), p("ksp"), p("kt"));
        // det(K - w^2 M) = 0:  ms mu w^4 - (ms (ks + kt) + mu ks) w^2 + ks kt = 0.
        let (qa, qb, qc) = (ms * mu, -(ms * (ks + kt) + mu * ks), ks * kt);
        let root = (qb * qb - 4.0 * qa * qc).sqrt();
        // The two roots in w^2, each by the cancellation-free formula.
        let w2_high = (-qb + root) / (2.0 * qa);
        let w2_low = qc / (qa * w2_high);
        let expected = [w2_low.sqrt() / (2.0 * PI), w2_high.sqrt() / (2.0 * PI)];

        let modes = analyse(&sys).unwrap();
        assert_eq!(modes.modes.len(), 2, "{sets:?}: two oscillatory modes");
        assert!(modes.overdamped.is_empty());
        for (m, f) in modes.modes.iter().zip(expected) {
            assert!(
                (m.frequency_hz - f).abs() < 1e-10 * f,
                "{sets:?}: {} vs {f}",
                m.frequency_hz
            );
            assert!(
                m.damping_ratio.abs() < 1e-10,
                "undamped: zeta = {}",
                m.damping_ratio
            );
            // Undamped: the shape is real. The body mode is the sprung mass's, wheel hop the wheel's.
            assert!(m.shape.iter().all(|z| z.im.abs() < 1e-9), "{:?}", m.shape);
        }
        assert_eq!(modes.modes[0].dominant, "zsp");
        assert_eq!(modes.modes[1].dominant, "zu");
        // Mode shape of an undamped 2-DOF: (ks - ms w^2) Zs = ks Zu, so Zu/Zs = (ks - ms w^2)/ks.
        let body = &modes.modes[0];
        let w2 = (2.0 * PI * body.frequency_hz).powi(2);
        let ratio = (ks - ms * w2) / ks;
        assert!(
            (body.shape[1].re - ratio).abs() < 1e-9,
            "{} vs {ratio}",
            body.shape[1].re
        );
        assert_eq!(body.shape[0], Complex::new(1.0, 0.0));
    }
}

#[test]
fn damped_one_dof_has_the_textbook_frequency_and_damping_ratio() {
    let text = "param m = 2 kg\nparam k = 800 N/m\nparam c = 12 N*s/m\nmass body dof = x mass = m\n\
                spring k body -- ground\ndamper c body -- ground\n";
    let (sys, _) = system("one.qov", text, &[]);
    let modes = analyse(&sys).unwrap();
    let wn = (800.0_f64 / 2.0).sqrt();
    let zeta = 12.0 / (2.0 * (800.0_f64 * 2.0).sqrt());
    let m = &modes.modes[0];
    assert!((m.frequency_hz - wn / (2.0 * PI)).abs() < 1e-12 * wn);
    assert!((m.damping_ratio - zeta).abs() < 1e-12);
    assert!(
        (m.damped_frequency_hz - wn * (1.0 - zeta * zeta).sqrt() / (2.0 * PI)).abs() < 1e-12 * wn
    );

    // Overdamped: c > 2 sqrt(k m) gives two real eigenvalues -c/2m +- sqrt((c/2m)^2 - k/m).
    let (sys, _) = system("one.qov", text, &["c=200"]);
    let modes = analyse(&sys).unwrap();
    assert!(modes.modes.is_empty());
    let (h, k_m) = (200.0 / 4.0, 400.0_f64);
    let mut expected = [-h + (h * h - k_m).sqrt(), -h - (h * h - k_m).sqrt()];
    expected.sort_by(|a: &f64, b| a.abs().total_cmp(&b.abs()));
    for (m, l) in modes.overdamped.iter().zip(expected) {
        assert!(
            (m.eigenvalue - l).abs() < 1e-12 * l.abs(),
            "{} vs {l}",
            m.eigenvalue
        );
        assert!((m.time_constant_s.unwrap() + 1.0 / l).abs() < 1e-12 / l.abs());
        assert_eq!(m.shape, [1.0]);
    }
}

fn builtin_files() -> Vec<(String, String)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("models/ exists")
        .filter_map(|e| {
            let path = e.ok()?.path();
            (path.extension()? == "qov").then(|| {
                (
                    path.display().to_string(),
                    std::fs::read_to_string(&path).unwrap(),
                )
            })
        })
        .collect();
    files.sort();
    assert!(files.len() >= 3);
    files
}

#[test]
fn eigenpairs_of_every_builtin_satisfy_a_v_equals_lambda_v() {
    for (path, text) in builtin_files() {
        let (sys, _) = system(&path, &text, &[]);
        let a = &sys.a;
        let n = a.nrows();
        let ac = a.map(|x| Complex::new(x, 0.0));
        let pairs = eigenpairs(a).unwrap();
        // Every eigenvalue once: the pairs with Im > 0 count twice.
        let count: usize = pairs
            .iter()
            .map(|(l, _)| if l.im > 0.0 { 2 } else { 1 })
            .sum();
        assert_eq!(count, n, "{path}");
        let mut worst = 0.0_f64;
        for (lambda, v) in &pairs {
            let v = DVector::from_vec(v.clone());
            let residual = (&ac * &v - &v * *lambda).norm() / (a.norm() * v.norm());
            assert!(
                residual < 1e-12,
                "{path}: lambda = {lambda}: residual {residual:e}"
            );
            worst = worst.max(residual);
        }
        // Trace and determinant: sum and product of all eigenvalues (conjugates included), computed
        // independently of any eigen solver.
        let all = eigenvalues(a).unwrap();
        let trace: Complex<f64> = all.iter().sum();
        assert!(
            (trace.re - a.trace()).abs() < 1e-10 * a.norm() && trace.im.abs() < 1e-9 * a.norm()
        );
        let product: Complex<f64> = all.iter().product();
        let det = a.clone().lu().determinant();
        assert!(
            (product.re - det).abs() < 1e-8 * det.abs() && product.im.abs() < 1e-8 * det.abs(),
            "{path}: prod = {product}, det = {det}"
        );
        // The modes' shapes are normalised: the largest |component| is exactly 1 + 0j at the dominant DOF.
        let modes = analyse(&sys).unwrap();
        for m in &modes.modes {
            assert_eq!(m.shape[m.dominant_index], Complex::new(1.0, 0.0));
            assert!(m.shape.iter().all(|z| z.norm() <= 1.0 + 1e-12));
            assert_eq!(m.dominant, modes.dofs[m.dominant_index]);
        }
        let frequencies = modes.natural_frequencies();
        assert!(frequencies.windows(2).all(|w| w[0] <= w[1]), "sorted");
        eprintln!("{path}: {n} states, worst residual {worst:e}");
    }
}

#[test]
fn a_non_finite_matrix_is_an_error() {
    let mut a = DMatrix::<f64>::identity(3, 3);
    a[(1, 2)] = f64::NAN;
    assert!(eigenvalues(&a).unwrap_err().to_string().contains("(1, 2)"));
}

#[test]
fn a_matrix_with_huge_entries_has_its_eigenvalues() {
    // Balancing squares row norms: entries past 1e154 used to overflow them and never return.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e300, -1.0]);
    let values = eigenvalues(&a).unwrap();
    assert_eq!(values.len(), 2);
    // lambda^2 + lambda + 1e300 = 0: lambda = -1/2 +- j sqrt(1e300 - 1/4).
    for l in values {
        assert!((l.im.abs() - 1e150).abs() <= 1e-12 * 1e150, "{l}");
    }
}
