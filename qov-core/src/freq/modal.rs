//! Modal analysis: natural frequencies, damping ratios and mode shapes from the eigenvalues of A.
//!
//! The eigenvalues come from the real Schur form of the balanced state matrix (nalgebra's `Schur`, after a
//! Parlett-Reinsch diagonal balancing by powers of two, which changes no eigenvalue and leaves the
//! eigenvectors exactly recoverable). Each eigenvector is the null vector of `A - lambda I`: the right
//! singular vector of its smallest singular value (for a cluster of k equal eigenvalues, the k smallest, so
//! a repeated eigenvalue of a diagonalisable A gets k independent vectors). The eigenvalue is then refined
//! by the Rayleigh quotient of that vector.
//!
//! A complex pair `lambda = -zeta w_n +- j w_n sqrt(1 - zeta^2)` is one oscillatory [`Mode`]: natural
//! frequency `|lambda| / 2 pi`, damping ratio `-Re(lambda) / |lambda|`. A real eigenvalue is an
//! [`OverdampedMode`] with time constant `-1 / lambda`. Mode shapes are the eigenvector's DOF displacement
//! components (states `q_i`, not their rates), scaled so that the largest in magnitude is exactly `1 + 0j`;
//! that DOF is the mode's dominant one. (Rotations of rigid bodies enter in rad beside displacements in m, so
//! for a pitching or rolling body the dominant DOF depends on that choice of units, as any such comparison
//! does.)

use crate::system::NumericSystem;
use crate::system::numeric::{NumericError, check_finite};
use nalgebra::{Complex, DMatrix, DVector, SVD, Schur};
use std::f64::consts::PI;

/// Why the modes could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalError {
    /// The numbers of the state space cannot be computed with, or its passive plant is not stable.
    #[error(transparent)]
    Numbers(Box<NumericError>),
    /// The Schur iteration did not converge.
    #[error("the eigenvalue iteration did not converge for a {size} x {size} state matrix")]
    NoConvergence {
        /// The matrix size.
        size: usize,
    },
    /// The states do not start with a pair (q1, q1'), named `q1`, `q1_dot`.
    #[error(
        "a model's state vector starts with two states per DOF, `q` and `q_dot`; found {states} states and no such pair"
    )]
    OddStateCount {
        /// The number of states.
        states: usize,
    },
}

/// An oscillatory mode: one complex-conjugate pair of eigenvalues (the one with positive imaginary part).
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// The eigenvalue with positive imaginary part, 1/s.
    pub eigenvalue: Complex<f64>,
    /// Undamped natural frequency `|lambda| / 2 pi`, Hz.
    pub frequency_hz: f64,
    /// Damped natural frequency `Im(lambda) / 2 pi`, Hz.
    pub damped_frequency_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|` (negative for an unstable mode).
    pub damping_ratio: f64,
    /// Index into the DOFs of the largest shape component.
    pub dominant_index: usize,
    /// Its name.
    pub dominant: String,
    /// The DOF displacement components, the dominant one exactly `1 + 0j`.
    pub shape: Vec<Complex<f64>>,
    /// The whole state eigenvector (displacements and rates), scaled like `shape`.
    pub vector: Vec<Complex<f64>>,
}

/// A non-oscillatory mode: one real eigenvalue.
#[derive(Debug, Clone, PartialEq)]
pub struct OverdampedMode {
    /// The eigenvalue, 1/s.
    pub eigenvalue: f64,
    /// `-1 / lambda`, s: the decay time constant (negative for a growing mode, `None` for lambda = 0).
    pub time_constant_s: Option<f64>,
    /// Index into the DOFs of the largest shape component.
    pub dominant_index: usize,
    /// Its name.
    pub dominant: String,
    /// The DOF displacement components, the dominant one exactly 1.
    pub shape: Vec<f64>,
    /// The whole state eigenvector, scaled like `shape`.
    pub vector: Vec<f64>,
}

/// The modes of a model at one parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// DOF names (then those of nodes with two states), the order of every shape.
    pub dofs: Vec<String>,
    /// Oscillatory modes, by increasing natural frequency.
    pub modes: Vec<Mode>,
    /// Real-eigenvalue modes, by increasing |lambda| (decreasing time constant).
    pub overdamped: Vec<OverdampedMode>,
}

impl Modes {
    /// The natural frequencies (Hz) of the oscillatory modes, increasing.
    pub fn natural_frequencies(&self) -> Vec<f64> {
        self.modes.iter().map(|m| m.frequency_hz).collect()
    }

    /// The oscillatory mode whose dominant DOF is `dof`, the lowest in frequency if several.
    pub fn dominated_by(&self, dof: &str) -> Option<&Mode> {
        self.modes.iter().find(|m| m.dominant == dof)
    }
}

/// The modes of a numeric system whose states are (q1, q1', q2, q2', ...), named `q`, `q_dot`, as
/// `assemble` builds them, then any first-order states of massless nodes (in the eigenvalues, not in
/// the mode shapes).
pub fn analyse(system: &NumericSystem) -> Result<Modes, ModalError> {
    let states = system.states.len();
    let paired = paired_states(&system.states);
    if paired == 0 && states > 0 {
        return Err(ModalError::OddStateCount { states });
    }
    system.check()?;
    let dofs: Vec<String> = system.states[..paired].iter().step_by(2).cloned().collect();
    let pairs = eigenpairs(&system.a)?;
    check_pairs(&pairs, &dofs, resolution(&system.a))?;
    let mut modes = Vec::new();
    let mut overdamped = Vec::new();
    for (lambda, v) in pairs {
        let displacement: Vec<Complex<f64>> = v[..paired].iter().step_by(2).copied().collect();
        let dominant_index = argmax_norm(&displacement);
        let scale = displacement[dominant_index];
        let normalise = |z: &Complex<f64>| {
            if scale == Complex::ZERO {
                *z
            } else {
                z / scale
            }
        };
        let mut shape: Vec<Complex<f64>> = displacement.iter().map(normalise).collect();
        let mut vector: Vec<Complex<f64>> = v.iter().map(normalise).collect();
        if scale != Complex::ZERO {
            // Exactly 1 + 0j, not 1 within rounding.
            shape[dominant_index] = Complex::new(1.0, 0.0);
            vector[2 * dominant_index] = Complex::new(1.0, 0.0);
        }
        let dominant = dofs[dominant_index].clone();
        if lambda.im == 0.0 {
            overdamped.push(OverdampedMode {
                eigenvalue: lambda.re,
                time_constant_s: (lambda.re != 0.0).then(|| -1.0 / lambda.re),
                dominant_index,
                dominant,
                shape: shape.iter().map(|z| z.re).collect(),
                vector: vector.iter().map(|z| z.re).collect(),
            });
        } else {
            let magnitude = lambda.norm();
            modes.push(Mode {
                eigenvalue: lambda,
                frequency_hz: magnitude / (2.0 * PI),
                damped_frequency_hz: lambda.im / (2.0 * PI),
                // `+ 0.0` turns the -0 of an undamped mode into 0.
                damping_ratio: -lambda.re / magnitude + 0.0,
                dominant_index,
                dominant,
                shape,
                vector,
            });
        }
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    overdamped.sort_by(|a, b| a.eigenvalue.abs().total_cmp(&b.eigenvalue.abs()));
    Ok(Modes {
        dofs,
        modes,
        overdamped,
    })
}

/// The number of leading states that come in pairs `q`, `q_dot` (the DOFs' and the second-order
/// nodes'); the first-order states of massless nodes follow them, in the eigenvalues but not the shapes.
fn paired_states(states: &[String]) -> usize {
    2 * states
        .chunks_exact(2)
        .take_while(|p| p[1] == format!("{}_dot", p[0]))
        .count()
}

fn argmax_norm(v: &[Complex<f64>]) -> usize {
    let mut best = 0;
    for (i, z) in v.iter().enumerate() {
        if z.norm() > v[best].norm() {
            best = i;
        }
    }
    best
}

/// All eigenvalues of a real square matrix, conjugate pairs adjacent (positive imaginary part first),
/// from the real Schur form of the balanced matrix. Real eigenvalues have an imaginary part of exactly 0.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, ModalError> {
    Ok(checked_eigenvalues(a)?)
}

/// [`eigenvalues`], its error the numeric one: an entry out of range, or the iteration's bound reached.
pub(crate) fn checked_eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, NumericError> {
    check_finite("A", a, &[], &[])?;
    let (balanced, _) = balance(a);
    schur_eigenvalues(&balanced)
}

/// How far from zero (1/s) an eigenvalue of `a` must be to be told from the rounding of the others: a
/// thousand times the backward error `eps ||A_b||` of the Schur iteration on the balanced matrix.
pub fn resolution(a: &DMatrix<f64>) -> f64 {
    let (balanced, _) = balance(a);
    1e3 * f64::EPSILON * balanced.norm()
}

/// The tolerance (1/s) on the real part of an eigenvalue `lambda` of a stable matrix: the resolution
/// and a relative part for the rounding of `lambda` itself.
fn growth_tolerance(lambda: Complex<f64>, resolution: f64) -> f64 {
    resolution + 1e-9 * lambda.norm()
}

/// Checks that a passive plant's eigenpairs are those of a stable system whose every mode is resolved:
/// no eigenvalue with a real part above its tolerance, none within the resolution of zero. `dofs` names
/// the DOFs (states two per DOF).
fn check_pairs(pairs: &[Eigenpair], dofs: &[String], resolution: f64) -> Result<(), NumericError> {
    let dof = |v: &[Complex<f64>]| {
        let displacement: Vec<Complex<f64>> =
            v.iter().take(2 * dofs.len()).step_by(2).copied().collect();
        dofs.get(argmax_norm(&displacement))
            .cloned()
            .unwrap_or_default()
    };
    // The growing modes first: they are the worse news, and each one is also unresolved when small.
    for (lambda, v) in pairs {
        let tolerance = growth_tolerance(*lambda, resolution);
        if lambda.re > tolerance {
            return Err(NumericError::Unstable {
                eigenvalue: *lambda,
                dof: dof(v),
                tolerance,
            });
        }
    }
    for (lambda, v) in pairs {
        if lambda.norm() <= resolution {
            return Err(NumericError::Unresolved {
                eigenvalue: *lambda,
                dof: dof(v),
                resolution,
            });
        }
    }
    Ok(())
}

/// Checks that the passive plant of `system` (its A: actuator forces are inputs, no controller) is stable
/// and its every mode resolved, as [`analyse`] does; the error names the mode's eigenvalue and DOF.
pub fn check_stability(system: &NumericSystem) -> Result<(), NumericError> {
    system.check()?;
    let a = &system.a;
    let resolution = resolution(a);
    let values = checked_eigenvalues(a)?;
    let bad = values
        .iter()
        .any(|l| l.re > growth_tolerance(*l, resolution) || l.norm() <= resolution);
    if !bad {
        return Ok(());
    }
    // Only now the eigenvectors, for the DOF the offending mode lives on.
    let paired = paired_states(&system.states);
    let dofs: Vec<String> = system.states[..paired].iter().step_by(2).cloned().collect();
    let pairs = eigenpairs(a).map_err(|e| match e {
        ModalError::Numbers(n) => *n,
        _ => NumericError::NoConvergence {
            routine: "the eigenvector computation (SVD)",
            size: a.nrows(),
            iterations: iteration_bound(a.nrows()),
        },
    })?;
    check_pairs(&pairs, &dofs, resolution)
}

/// The iteration bound of the Schur and SVD iterations for an `n` x `n` matrix (they take a few
/// iterations per eigenvalue when they converge).
pub fn iteration_bound(n: usize) -> usize {
    1000 * n.max(10)
}

/// An eigenvalue and its eigenvector over the states.
pub type Eigenpair = (Complex<f64>, Vec<Complex<f64>>);

/// Every eigenvalue with a non-negative imaginary part (one of each conjugate pair, every real one), with
/// its eigenvector (unit 2-norm, arbitrary phase), over the state vector of `a`.
pub fn eigenpairs(a: &DMatrix<f64>) -> Result<Vec<Eigenpair>, ModalError> {
    check_finite("A", a, &[], &[])?;
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let (balanced, d) = balance(a);
    let values = schur_eigenvalues(&balanced)?;
    let upper: Vec<Complex<f64>> = values.into_iter().filter(|l| l.im >= 0.0).collect();
    let norm = balanced.norm();
    let bc: DMatrix<Complex<f64>> = balanced.map(|x| Complex::new(x, 0.0));

    // Clusters of (numerically) equal eigenvalues share one SVD and take its smallest singular vectors.
    let tolerance = |l: Complex<f64>| 1e-7 * l.norm() + 1e3 * f64::EPSILON * norm;
    let mut assigned = vec![false; upper.len()];
    let mut out = Vec::with_capacity(upper.len());
    for i in 0..upper.len() {
        if assigned[i] {
            continue;
        }
        let cluster: Vec<usize> = (i..upper.len())
            .filter(|&j| !assigned[j] && (upper[j] - upper[i]).norm() <= tolerance(upper[i]))
            .collect();
        let centre = cluster.iter().map(|&j| upper[j]).sum::<Complex<f64>>() / cluster.len() as f64;
        let mut shifted = bc.clone();
        for k in 0..n {
            shifted[(k, k)] -= centre;
        }
        let svd = SVD::try_new(shifted, false, true, f64::EPSILON, iteration_bound(n))
            .ok_or(ModalError::NoConvergence { size: n })?;
        let v_t = svd
            .v_t
            .as_ref()
            .ok_or(ModalError::NoConvergence { size: n })?;
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&p, &q| svd.singular_values[p].total_cmp(&svd.singular_values[q]));
        for (slot, &j) in cluster.iter().enumerate() {
            assigned[j] = true;
            // Right singular vector = conjugate of a row of V^H.
            let row = order[slot];
            let vb = DVector::from_iterator(n, (0..n).map(|c| v_t[(row, c)].conj()));
            // Rayleigh quotient on the balanced matrix: exact for an exact eigenvector.
            let av = &bc * &vb;
            let mut lambda = vb.dotc(&av) / vb.dotc(&vb);
            if upper[j].im == 0.0 {
                lambda.im = 0.0;
            }
            // Undo the balancing: A = D Ab D^-1, so v = D vb.
            let mut v: Vec<Complex<f64>> = (0..n).map(|k| vb[k] * d[k]).collect();
            let length = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            if length > 0.0 {
                for z in &mut v {
                    *z /= length;
                }
            }
            if upper[j].im == 0.0 {
                // A real eigenvalue has a real eigenvector: rotate it real (largest component's phase).
                let k = argmax_norm(&v);
                let phase = v[k] / v[k].norm();
                for z in &mut v {
                    *z = Complex::new((*z / phase).re, 0.0);
                }
            }
            out.push((lambda, v));
        }
    }
    Ok(out)
}

/// `D^-1 A D` balanced by powers of two, and the diagonal of D.
pub(crate) fn balance(a: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    // nalgebra's balancing squares the row and column norms: past 1e150 they overflow to infinity and
    // its scaling loop never ends. Such a matrix is left as it is (balancing only helps the accuracy).
    if a.iter().any(|v| v.is_nan() || v.abs() > 1e150) {
        return (a.clone(), DVector::from_element(a.nrows(), 1.0));
    }
    let mut balanced = a.clone();
    let d = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut balanced);
    (balanced, d)
}

fn schur_eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, NumericError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let schur = Schur::try_new(a.clone(), f64::EPSILON, iteration_bound(n)).ok_or(
        NumericError::NoConvergence {
            routine: "the Schur eigenvalue iteration",
            size: n,
            iterations: iteration_bound(n),
        },
    )?;
    let (_, t) = schur.unpack();
    let mut out = Vec::with_capacity(n);
    let mut m = 0;
    while m < n {
        if m + 1 == n || t[(m + 1, m)] == 0.0 {
            out.push(Complex::new(t[(m, m)], 0.0));
            m += 1;
            continue;
        }
        // A 2x2 diagonal block: its eigenvalues, real or a conjugate pair.
        let (p, q, r, s) = (t[(m, m)], t[(m, m + 1)], t[(m + 1, m)], t[(m + 1, m + 1)]);
        let half = 0.5 * (p - s);
        let discriminant = q * r + half * half;
        let mean = 0.5 * (p + s);
        if discriminant >= 0.0 {
            let root = discriminant.sqrt();
            out.push(Complex::new(mean + root, 0.0));
            out.push(Complex::new(mean - root, 0.0));
        } else {
            let root = (-discriminant).sqrt();
            out.push(Complex::new(mean, root));
            out.push(Complex::new(mean, -root));
        }
        m += 2;
    }
    Ok(out)
}

impl From<NumericError> for ModalError {
    fn from(e: NumericError) -> Self {
        ModalError::Numbers(Box::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_eigenvalues_get_independent_vectors() {
        // Two identical, uncoupled oscillators: every eigenvalue is double.
        let (k, c, m) = (100.0, 2.0, 1.0);
        let mut a = DMatrix::zeros(4, 4);
        for i in 0..2 {
            a[(2 * i, 2 * i + 1)] = 1.0;
            a[(2 * i + 1, 2 * i)] = -k / m;
            a[(2 * i + 1, 2 * i + 1)] = -c / m;
        }
        let pairs = eigenpairs(&a).unwrap();
        assert_eq!(pairs.len(), 2);
        let expected = Complex::new(-c / (2.0 * m), (k / m - (c / (2.0 * m)).powi(2)).sqrt());
        let ac = a.map(|x| Complex::new(x, 0.0));
        for (lambda, v) in &pairs {
            assert!(
                (lambda - expected).norm() < 1e-12 * expected.norm(),
                "{lambda}"
            );
            let v = DVector::from_vec(v.clone());
            let residual = (&ac * &v - &v * *lambda).norm();
            assert!(residual < 1e-12 * a.norm(), "{residual}");
        }
        let (v0, v1) = (
            DVector::from_vec(pairs[0].1.clone()),
            DVector::from_vec(pairs[1].1.clone()),
        );
        // Independent: the 2x2 Gram matrix is far from singular.
        let g = v0.dotc(&v1).norm();
        assert!(g < 0.999, "the two vectors are parallel: |<v0, v1>| = {g}");
    }

    fn one_dof(a: DMatrix<f64>) -> NumericSystem {
        NumericSystem {
            states: vec!["x".into(), "x_dot".into()],
            controls: vec![],
            roads: vec![],
            outputs: vec![],
            a,
            bu: DMatrix::zeros(2, 0),
            bw: DMatrix::zeros(2, 0),
            bw_rate: DMatrix::zeros(2, 0),
            c: DMatrix::zeros(0, 2),
            du: DMatrix::zeros(0, 0),
            dw: DMatrix::zeros(0, 0),
            dw_rate: DMatrix::zeros(0, 0),
        }
    }

    #[test]
    fn a_growing_mode_is_an_error_naming_its_eigenvalue_and_dof() {
        // x'' - 0.5 x' + 4 x = 0: lambda = 0.25 +- j sqrt(4 - 0.0625).
        let system = one_dof(DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.5]));
        let expected = Complex::new(0.25, (4.0f64 - 0.0625).sqrt());
        for e in [
            analyse(&system).unwrap_err(),
            ModalError::from(check_stability(&system).unwrap_err()),
        ] {
            match &e {
                ModalError::Numbers(n) if matches!(**n, NumericError::Unstable { .. }) => {
                    let NumericError::Unstable {
                        eigenvalue, dof, ..
                    } = &**n
                    else {
                        unreachable!()
                    };
                    assert!((eigenvalue - expected).norm() < 1e-12, "{eigenvalue}");
                    assert_eq!(dof, "x");
                }
                other => panic!("{other}"),
            }
            assert!(e.to_string().contains("DOF `x`"), "{e}");
        }
        // A positive real eigenvalue: x'' - 4 x = 0, lambda = +-2.
        let saddle = one_dof(DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 4.0, 0.0]));
        match check_stability(&saddle).unwrap_err() {
            NumericError::Unstable { eigenvalue, .. } => {
                assert!(
                    (eigenvalue - Complex::new(2.0, 0.0)).norm() < 1e-12,
                    "{eigenvalue}"
                );
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn stable_modes_pass_the_stability_check_undamped_ones_too() {
        for damping in [0.0, 1.0, 4.0, 40.0] {
            let system = one_dof(DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -damping]));
            assert!(check_stability(&system).is_ok(), "c = {damping}");
            assert!(analyse(&system).is_ok(), "c = {damping}");
        }
    }

    #[test]
    fn a_mode_within_the_rounding_of_a_is_unresolved() {
        // Two uncoupled DOFs: one at 1e-10 rad/s, one at 1e10 rad/s. The slow mode's |lambda| is far below
        // 1e3 eps ||A|| ~ 2e-3 1/s.
        let mut a = DMatrix::zeros(4, 4);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -1e-20;
        a[(1, 1)] = -1e-11;
        a[(2, 3)] = 1.0;
        a[(3, 2)] = -1e20;
        a[(3, 3)] = -1e9;
        let mut system = one_dof(a);
        system.states = ["slow", "slow_dot", "fast", "fast_dot"]
            .map(String::from)
            .to_vec();
        system.bu = DMatrix::zeros(4, 0);
        system.bw = DMatrix::zeros(4, 0);
        system.bw_rate = DMatrix::zeros(4, 0);
        system.c = DMatrix::zeros(0, 4);
        match check_stability(&system).unwrap_err() {
            NumericError::Unresolved { dof, .. } => assert_eq!(dof, "slow"),
            NumericError::Unstable { dof, .. } => assert_eq!(dof, "slow"),
            other => panic!("{other}"),
        }
    }

    #[test]
    fn a_real_pair_is_overdamped() {
        // x'' + 5 x' + 4 x = 0: eigenvalues -1 and -4.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -5.0]);
        let mut values = eigenvalues(&a).unwrap();
        values.sort_by(|p, q| p.re.total_cmp(&q.re));
        assert_eq!(values[0].im, 0.0);
        assert!((values[0].re + 4.0).abs() < 1e-13 && (values[1].re + 1.0).abs() < 1e-13);
    }
}
