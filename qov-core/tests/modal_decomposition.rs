//! The modes from one eigen decomposition against two independent computations: the closed-form natural
//! frequencies of a uniform fixed-free chain, and an eigenvector per eigenvalue as the null vector of
//! `A - lambda I` (the smallest right singular vector of its SVD, eigenvalues from nalgebra's Schur form),
//! on every model file of `models/` and `tests/models/` and on damped chains.

mod common;

use nalgebra::{Complex, DMatrix, DVector, SVD, Schur};
use qov_core::freq::modal::{Modes, analyse, eigenpairs};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;
use std::f64::consts::PI;

/// A chain of `n` masses `m` in series, the first on a spring `kt` to the road, each pair joined by a
/// spring `k` and a damper `c`.
fn chain(n: usize, m: f64, k: f64, c: f64, kt: f64) -> String {
    let mut text = format!(
        "model chain \"{n} masses in series\"\nparam m = {m} kg\nparam k = {k} N/m\n\
         param c = {c} N*s/m\nparam kt = {kt} N/m\n"
    );
    for i in 1..=n {
        text += &format!("mass m{i} dof = z{i} mass = m\n");
    }
    text += "road zr\nspring tyre = kt m1 -- zr\n";
    for i in 2..=n {
        text += &format!("spring k{i} = k m{} -- m{i}\n", i - 1);
        if c > 0.0 {
            text += &format!("damper c{i} = c m{} -- m{i}\n", i - 1);
        }
    }
    text
}

fn numeric(name: &str, text: &str) -> NumericSystem {
    let model = common::model(name, text);
    let symbolic = common::system(&model);
    NumericSystem::new(&symbolic, &ParameterSet::defaults(&model))
}

#[test]
fn an_undamped_uniform_chain_has_the_closed_form_frequencies() {
    // Fixed-free chain of N equal masses and springs: w_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2N + 1))).
    for n in [1, 2, 7, 40] {
        let (m, k) = (50.0, 1e5);
        let modes = analyse(&numeric("chain.qov", &chain(n, m, k, 0.0, k))).unwrap();
        assert_eq!(modes.modes.len(), n);
        assert!(modes.overdamped.is_empty());
        for (j, mode) in modes.modes.iter().enumerate() {
            let angle = (2 * j + 1) as f64 * PI / (2.0 * (2 * n + 1) as f64);
            let expected = 2.0 * (k / m).sqrt() * angle.sin() / (2.0 * PI);
            let error = (mode.frequency_hz - expected).abs() / expected;
            assert!(error < 1e-9, "N = {n}, mode {}: {error:e}", j + 1);
            assert!(
                mode.damping_ratio.abs() < 1e-9,
                "undamped: {}",
                mode.damping_ratio
            );
            // The shape of mode j is sin((2j - 1) i pi / (2N + 1)) at mass i: real, up to its scale.
            let top = mode.shape.iter().map(|z| z.re.abs()).fold(0.0, f64::max);
            assert_eq!(top, 1.0);
            let exact: Vec<f64> = (1..=n)
                .map(|i| ((2 * j + 1) as f64 * i as f64 * PI / (2 * n + 1) as f64).sin())
                .collect();
            let scale = exact[mode.dominant_index];
            for (z, e) in mode.shape.iter().zip(&exact) {
                assert!(
                    (z.re - e / scale).abs() < 1e-9 && z.im.abs() < 1e-9,
                    "{z} vs {e}"
                );
            }
        }
    }
}

#[test]
fn eigenpairs_of_damped_chains_satisfy_a_v_equals_lambda_v() {
    for n in [3, 30, 60] {
        let sys = numeric("chain.qov", &chain(n, 50.0, 1e5, 300.0, 2e5));
        let a = &sys.a;
        let ac = a.map(|x| Complex::new(x, 0.0));
        let pairs = eigenpairs(a).unwrap();
        let count: usize = pairs
            .iter()
            .map(|(l, _)| if l.im > 0.0 { 2 } else { 1 })
            .sum();
        assert_eq!(count, a.nrows());
        for (lambda, v) in &pairs {
            let v = DVector::from_vec(v.clone());
            assert!((v.norm() - 1.0).abs() < 1e-12);
            // Relative to ||A|| (Frobenius): a backward-stable decomposition leaves about n eps.
            let residual = (&ac * &v - &v * *lambda).norm() / a.norm();
            assert!(residual < 1e-12, "N = {n}, lambda = {lambda}: {residual:e}");
        }
    }
}

/// Each eigenvalue's vector as the null vector of `A - lambda I` (balanced), eigenvalues from nalgebra's
/// Schur form: a computation that shares nothing with faer's.
fn null_vector_pairs(a: &DMatrix<f64>) -> Vec<(Complex<f64>, Vec<Complex<f64>>)> {
    let n = a.nrows();
    let mut balanced = a.clone();
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut balanced);
    let values = Schur::new(balanced.clone()).complex_eigenvalues();
    let bc = balanced.map(|x| Complex::new(x, 0.0));
    let mut out = Vec::new();
    for &lambda in values.iter().filter(|l| l.im >= 0.0) {
        let mut shifted = bc.clone();
        for k in 0..n {
            shifted[(k, k)] -= lambda;
        }
        let svd = SVD::new(shifted, false, true);
        let v_t = svd.v_t.unwrap();
        let smallest = svd.singular_values.imin();
        let v: Vec<Complex<f64>> = (0..n).map(|c| v_t[(smallest, c)].conj() * d[c]).collect();
        out.push((lambda, v));
    }
    out
}

/// A shape normalised as `analyse` does, over the DOF displacement components, but at the DOF `at`: the
/// oracle's vector scaled so that its component at `analyse`'s dominant DOF is 1. (Where several components
/// tie for the largest, as the four wheels of a symmetric car do, which one is picked is decided by the
/// rounding; the shape is the same up to that scale.) Checks that the component at `at` is the largest
/// within 1e-9 of it.
fn shape_at(v: &[Complex<f64>], at: usize) -> Vec<Complex<f64>> {
    let displacement: Vec<Complex<f64>> = v.iter().step_by(2).copied().collect();
    let top = displacement.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let pivot = displacement[at];
    assert!(
        pivot.norm() >= (1.0 - 1e-9) * top,
        "the dominant DOF's component {pivot} is not the largest ({top})"
    );
    displacement.iter().map(|z| z / pivot).collect()
}

fn model_files() -> Vec<(String, String)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["models", "tests/models"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "qov") {
                files.push((
                    path.display().to_string(),
                    std::fs::read_to_string(&path).unwrap(),
                ));
            }
        }
    }
    files.sort();
    assert!(files.len() >= 8, "{files:?}");
    files
}

fn assert_modes_match(what: &str, modes: &Modes, oracle: &[(Complex<f64>, Vec<Complex<f64>>)]) {
    let count = modes.modes.len() + modes.overdamped.len();
    assert_eq!(count, oracle.len(), "{what}");
    for m in &modes.modes {
        let (lambda, v) = oracle
            .iter()
            .min_by(|p, q| {
                (p.0 - m.eigenvalue)
                    .norm()
                    .total_cmp(&(q.0 - m.eigenvalue).norm())
            })
            .unwrap();
        // Eigenvalues to 1e-9 of |lambda|, the damping ratio to 1e-9 (it is Re over |lambda|).
        let scale = lambda.norm();
        assert!(
            (m.eigenvalue - lambda).norm() <= 1e-9 * scale,
            "{what}: {} vs {lambda}",
            m.eigenvalue
        );
        assert!((m.frequency_hz - scale / (2.0 * PI)).abs() <= 1e-9 * m.frequency_hz);
        assert!(
            (m.damping_ratio - (-lambda.re / scale)).abs() <= 1e-9,
            "{what}"
        );
        // Shapes against the dominant component, so to 1e-9 absolute.
        for (z, w) in m.shape.iter().zip(shape_at(v, m.dominant_index)) {
            assert!(
                (z - w).norm() <= 1e-9,
                "{what}: {} Hz: {z} vs {w}",
                m.frequency_hz
            );
        }
    }
    for m in &modes.overdamped {
        let (lambda, v) = oracle
            .iter()
            .filter(|p| p.0.im == 0.0)
            .min_by(|p, q| {
                (p.0.re - m.eigenvalue)
                    .abs()
                    .total_cmp(&(q.0.re - m.eigenvalue).abs())
            })
            .unwrap();
        assert!(
            (m.eigenvalue - lambda.re).abs() <= 1e-9 * lambda.re.abs(),
            "{what}"
        );
        for (z, w) in m.shape.iter().zip(shape_at(v, m.dominant_index)) {
            assert!(
                (z - w.re).abs() <= 1e-9 && w.im.abs() <= 1e-9,
                "{what}: {z} vs {w}"
            );
        }
    }
}

#[test]
fn modes_equal_the_null_vectors_of_a_minus_lambda_i_on_every_model_file() {
    for (path, text) in model_files() {
        let sys = numeric(&path, &text);
        let modes = analyse(&sys).unwrap();
        assert_modes_match(&path, &modes, &null_vector_pairs(&sys.a));
    }
    let sys = numeric("chain.qov", &chain(25, 50.0, 1e5, 300.0, 2e5));
    assert_modes_match(
        "chain of 25",
        &analyse(&sys).unwrap(),
        &null_vector_pairs(&sys.a),
    );
}
