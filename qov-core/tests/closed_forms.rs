//! Closed forms and an independent numeric path against the symbolic assembly.
//!
//! Tolerances: eigenvalue checks are relative to the frequency; the symbolic-versus-dense comparisons are
//! entrywise, relative to the largest magnitude in the same row of the same matrix (so that an entry that
//! is a small difference of large terms, e.g. `a*kf - b*kr`, is judged on the scale of those terms).

mod common;
use nalgebra::DMatrix;
use qov_core::Model;
use qov_core::assembly::dense;
use qov_core::assembly::{SymMatrix, SymbolicSystem};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;

const QUARTER_2DOF: &str = include_str!("../../models/quarter-2dof.qov");
const QUARTER_3DOF: &str = include_str!("../../models/quarter-3dof.qov");
const QUARTER_7DOF: &str = include_str!("../../models/quarter-7dof.qov");

const BUILT_INS: [(&str, &str); 3] = [
    ("quarter-2dof", QUARTER_2DOF),
    ("quarter-3dof", QUARTER_3DOF),
    ("quarter-7dof", QUARTER_7DOF),
];

/// One mass on a spring to ground.
const ONE_DOF: &str = "
model oscillator \"a mass on a spring to ground\"
param m = 25    kg
param k = 10000 N/m
mass block dof = z mass = m
spring k block -- ground
";

/// A rigid body in heave and pitch with the wheels at lever arms `a` (front) and `-b` (rear).
const HALF_CAR: &str = "
model half_car \"rigid body in heave and pitch on two wheels\"
param mb  = 650    kg
param iy  = 1100   kg*m^2
param a   = 1.2    m
param b   = 1.5    m
param kf  = 20000  N/m
param kr  = 22000  N/m
param cf  = 1500   N*s/m
param cr  = 1600   N*s/m
param muf = 40     kg
param mur = 45     kg
param kt  = 180000 N/m
param ct  = 100    N*s/m   \"tyre damping, so that the road velocity enters\"
param wheelbase = 2.7 m
param speed = 20 m/s

rigid body heave = zb mass = mb pitch = theta pitch_inertia = iy
point front on body x = a
point rear  on body x = -b
mass front_wheel dof = zuf mass = muf
mass rear_wheel  dof = zur mass = mur
road zrf
road zrr delay = wheelbase / speed

spring kf front -- front_wheel
damper cf front -- front_wheel
spring kr rear  -- rear_wheel
damper cr rear  -- rear_wheel
spring ktf = kt front_wheel -- zrf
spring ktr = kt rear_wheel  -- zrr
damper ctf = ct front_wheel -- zrf
damper ctr = ct rear_wheel  -- zrr
actuator ff front -- front_wheel
actuator fr rear  -- rear_wheel
";

/// Appended to HALF_CAR: inerters at both lever arms couple heave, pitch and both wheels in M.
const HALF_CAR_INERTERS: &str = "
param bi = 30 kg
inerter bf = bi front -- front_wheel
inerter br = bi rear  -- rear_wheel
";

/// Two masses with an inerter between them: M is not diagonal.
const INERTER: &str = "
model inerter_quarter \"quarter car with an inerter in the suspension\"
param ms = 300    kg
param mu = 40     kg
param b  = 50     kg
param ks = 20000  N/m
param cs = 1500   N*s/m
param kt = 180000 N/m
mass body  dof = zs mass = ms
mass wheel dof = zu mass = mu
road zr
spring ks body -- wheel
damper cs body -- wheel
inerter b body -- wheel
spring kt wheel -- zr
actuator fd body -- wheel
";

use common::{model as load, system};

fn half_car_with_inerters() -> String {
    format!("{HALF_CAR}{HALF_CAR_INERTERS}")
}

/// Every model of this file with its name.
fn all_models() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = BUILT_INS
        .iter()
        .map(|(n, t)| (n.to_string(), t.to_string()))
        .collect();
    v.push(("half_car".into(), HALF_CAR.into()));
    v.push(("half_car_inerters".into(), half_car_with_inerters()));
    v.push(("inerter".into(), INERTER.into()));
    v
}

fn relative_close(actual: f64, expected: f64, tolerance: f64) -> bool {
    (actual - expected).abs() <= tolerance * expected.abs()
}

/// The imaginary parts > 0 of the eigenvalues of A, ascending, with the largest |real part| seen.
fn oscillation_frequencies(a: &DMatrix<f64>) -> (Vec<f64>, f64) {
    let eig = a.complex_eigenvalues();
    let mut w: Vec<f64> = eig.iter().filter(|z| z.im > 0.0).map(|z| z.im).collect();
    w.sort_by(f64::total_cmp);
    let max_re = eig.iter().map(|z| z.re.abs()).fold(0.0, f64::max);
    (w, max_re)
}

#[test]
fn one_dof_eigenvalues_are_plus_minus_i_sqrt_k_over_m() {
    let model = load("oscillator", ONE_DOF);
    let sys = system(&model);
    let a = NumericSystem::new(&sys, &ParameterSet::defaults(&model)).a;
    let expected = (10000.0_f64 / 25.0).sqrt();
    let (w, max_re) = oscillation_frequencies(&a);
    assert_eq!(
        w.len(),
        1,
        "one conjugate pair expected, eigenvalues {:?}",
        a.complex_eigenvalues()
    );
    assert!(
        relative_close(w[0], expected, 1e-12),
        "omega = {}, expected {expected}",
        w[0]
    );
    assert!(
        max_re <= 1e-12 * expected,
        "undamped, yet a real part of {max_re}"
    );
}

#[test]
fn two_dof_undamped_frequencies_solve_the_characteristic_equation() {
    let model = load("quarter-2dof", QUARTER_2DOF);
    let sys = system(&model);
    let mut params = ParameterSet::defaults(&model);
    params.set(&model, "csp", 0.0).expect("csp may be 0");
    let v = |n: &str| params.get(n).expect("a parameter of the 2-DOF model");
    let (ms, mu, ksp, kt) = (v("ms"), v("mu"), v("ksp"), v("kt"));
    // det(K - w^2 M) = 0 with K = [[ksp, -ksp], [-ksp, ksp + kt]], M = diag(ms, mu):
    // ms*mu*w^4 - (ms*(ksp + kt) + mu*ksp)*w^2 + ksp*kt = 0.
    let (qa, qb, qc) = (ms * mu, ms * (ksp + kt) + mu * ksp, ksp * kt);
    let high = (qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    let low = qc / (qa * high); // Vieta: the product of the roots is qc/qa, without cancellation.
    let expected = [low.sqrt(), high.sqrt()];
    let a = NumericSystem::new(&sys, &params).a;
    let (w, max_re) = oscillation_frequencies(&a);
    assert_eq!(
        w.len(),
        2,
        "two conjugate pairs expected, eigenvalues {:?}",
        a.complex_eigenvalues()
    );
    for (got, want) in w.iter().zip(expected) {
        assert!(
            relative_close(*got, want, 1e-10),
            "omega = {got}, expected {want} (all: {w:?})"
        );
    }
    assert!(
        max_re <= 1e-10 * expected[1],
        "undamped, yet a real part of {max_re}"
    );
    // The sprung and wheel-hop modes sit where paper-model.md says: about 1-1.5 Hz and 10 Hz.
    let hz: Vec<f64> = w.iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect();
    assert!(
        (1.0..1.5).contains(&hz[0]) && (9.0..12.0).contains(&hz[1]),
        "{hz:?} Hz"
    );
}

#[test]
fn mass_damping_and_stiffness_are_symmetric_and_m_is_positive_definite() {
    for (name, text) in all_models() {
        let model = load(&name, &text);
        let sys = system(&model);
        assert!(sys.stiffness.is_symmetric(), "{name}: K is not symmetric");
        assert!(sys.damping.is_symmetric(), "{name}: C is not symmetric");
        assert!(sys.mass.is_symmetric(), "{name}: M is not symmetric");
        let params = ParameterSet::defaults(&model);
        let m = sys.mass.evaluate(&params.lookup());
        assert!(
            m.clone().cholesky().is_some(),
            "{name}: M is not positive definite:\n{m}"
        );
    }
}

#[test]
fn half_car_stiffness_follows_the_lever_arms() {
    // z_front = zb + a*theta, z_rear = zb - b*theta (pitch nose up positive).
    let model = load("half_car", HALF_CAR);
    let sys = system(&model);
    let p = ParameterSet::defaults(&model);
    let v = |n: &str| p.get(n).unwrap();
    let (a, b, kf, kr, kt) = (v("a"), v("b"), v("kf"), v("kr"), v("kt"));
    let k = sys.stiffness.evaluate(&p.lookup());
    let (zb, th, zuf, zur) = (0, 1, 2, 3);
    assert_eq!(model.state_names()[2 * th], "theta");
    let expected = [
        ((zb, zb), kf + kr),
        ((zb, th), a * kf - b * kr),
        ((th, th), a * a * kf + b * b * kr),
        ((zb, zuf), -kf),
        ((zb, zur), -kr),
        ((th, zuf), -a * kf),
        ((th, zur), b * kr),
        ((zuf, zuf), kf + kt),
        ((zur, zur), kr + kt),
        ((zuf, zur), 0.0),
    ];
    for ((i, j), want) in expected {
        let tol = 1e-12 * want.abs().max(1.0);
        assert!(
            (k[(i, j)] - want).abs() <= tol,
            "K[{i},{j}] = {}, expected {want}",
            k[(i, j)]
        );
    }
    // The road enters the wheel rows only: Bw(zuf row, zrf) = kt/muf.
    let bw = sys.bw.evaluate(&p.lookup());
    assert!(relative_close(bw[(2 * zuf + 1, 0)], kt / v("muf"), 1e-12));
    assert!(relative_close(bw[(2 * zur + 1, 1)], kt / v("mur"), 1e-12));
    assert_eq!(sys.bw.nonzero_count(), 2);
    // Tyre dampers to the road: the road velocity enters, ct/mu.
    let bwr = sys.bw_rate.evaluate(&p.lookup());
    assert!(relative_close(
        bwr[(2 * zuf + 1, 0)],
        v("ct") / v("muf"),
        1e-12
    ));
    assert_eq!(sys.bw_rate.nonzero_count(), 2);
}

#[test]
fn inerter_block_inverse_matches_the_closed_form() {
    // M = [[ms + b, -b], [-b, mu + b]], M^-1 = [[mu + b, b], [b, ms + b]] / det, det = ms*mu + b*(ms + mu).
    let model = load("inerter", INERTER);
    let sys = system(&model);
    let p = ParameterSet::defaults(&model);
    let v = |n: &str| p.get(n).unwrap();
    let (ms, mu, b, ks, kt) = (v("ms"), v("mu"), v("b"), v("ks"), v("kt"));
    let det = ms * mu + b * (ms + mu);
    let a = sys.a.evaluate(&p.lookup());
    let bw = sys.bw.evaluate(&p.lookup());
    let bu = sys.bu.evaluate(&p.lookup());
    // K = [[ks, -ks], [-ks, ks + kt]]; A(zs'' row) = -(M^-1 K) row 0.
    let minv_k = [
        ((mu + b) * ks - b * ks) / det,
        (-(mu + b) * ks + b * (ks + kt)) / det,
        (b * ks - (ms + b) * ks) / det,
        (-b * ks + (ms + b) * (ks + kt)) / det,
    ];
    for (idx, want) in minv_k.iter().enumerate() {
        let (i, j) = (idx / 2, idx % 2);
        let got = -a[(2 * i + 1, 2 * j)];
        assert!(
            relative_close(got, *want, 1e-12),
            "(M^-1 K)[{i},{j}] = {got}, expected {want}"
        );
    }
    assert!(relative_close(bw[(1, 0)], b * kt / det, 1e-12));
    assert!(relative_close(bw[(3, 0)], (ms + b) * kt / det, 1e-12));
    // The actuator: -fd on the body, +fd on the wheel: M^-1 [-1, 1].
    assert!(relative_close(bu[(1, 0)], (-(mu + b) + b) / det, 1e-12));
    assert!(relative_close(bu[(3, 0)], (-b + (ms + b)) / det, 1e-12));
}

/// A small deterministic generator (SplitMix64), so that failures reproduce.
struct SplitMix(u64);

impl SplitMix {
    fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A factor in [0.5, 2], log-uniform.
    fn factor(&mut self) -> f64 {
        (0.5f64.ln() + self.next_unit() * 4f64.ln()).exp()
    }
}

/// The first entry where a symbolic matrix evaluated at `params` differs from a dense one by more than
/// 1e-12 of the row's scale (the largest magnitude in that row of either matrix).
fn mismatch(
    what: &str,
    symbolic: &SymMatrix,
    params: &ParameterSet,
    numeric: &DMatrix<f64>,
) -> Option<String> {
    let s = symbolic.evaluate(&params.lookup());
    if s.shape() != numeric.shape() {
        return Some(format!(
            "{what}: shapes {:?} and {:?} differ",
            s.shape(),
            numeric.shape()
        ));
    }
    for r in 0..s.nrows() {
        let scale = (0..s.ncols())
            .map(|c| s[(r, c)].abs().max(numeric[(r, c)].abs()))
            .fold(0.0, f64::max);
        for c in 0..s.ncols() {
            let (x, y) = (s[(r, c)], numeric[(r, c)]);
            if (x - y).abs() > 1e-12 * scale || !x.is_finite() {
                return Some(format!(
                    "{what}[{r},{c}]: symbolic {x} ({}), dense {y}; parameters {:?}",
                    symbolic.get(r, c).to_text(),
                    params.iter().collect::<Vec<_>>()
                ));
            }
        }
    }
    None
}

fn assert_matches(what: &str, symbolic: &SymMatrix, params: &ParameterSet, numeric: &DMatrix<f64>) {
    if let Some(why) = mismatch(what, symbolic, params, numeric) {
        panic!("{why}");
    }
}

fn compare_with_dense(name: &str, model: &Model, sys: &SymbolicSystem, params: &ParameterSet) {
    let second = dense::assemble(model, params.values());
    assert_matches(&format!("{name} M"), &sys.mass, params, &second.mass);
    assert_matches(&format!("{name} C"), &sys.damping, params, &second.damping);
    assert_matches(
        &format!("{name} K"),
        &sys.stiffness,
        params,
        &second.stiffness,
    );
    let ss = dense::state_space(&second).unwrap_or_else(|| panic!("{name}: M is singular"));
    assert_matches(&format!("{name} A"), &sys.a, params, &ss.a);
    assert_matches(&format!("{name} Bu"), &sys.bu, params, &ss.bu);
    assert_matches(&format!("{name} Bw"), &sys.bw, params, &ss.bw);
    assert_matches(
        &format!("{name} Bw_rate"),
        &sys.bw_rate,
        params,
        &ss.bw_rate,
    );
}

#[test]
fn symbolic_equals_dense_at_defaults_and_perturbed_parameters() {
    let mut rng = SplitMix(0x5EED_0F0C_0F0C);
    for (name, text) in all_models() {
        let model = load(&name, &text);
        let sys = system(&model);
        let defaults = ParameterSet::defaults(&model);
        compare_with_dense(&name, &model, &sys, &defaults);
        for _ in 0..50 {
            let mut params = defaults.clone();
            for (p, value) in defaults.iter() {
                params
                    .set(&model, p, value * rng.factor())
                    .expect("a scaled valid value stays valid");
            }
            compare_with_dense(&name, &model, &sys, &params);
        }
    }
}

#[test]
fn the_comparison_detects_a_wrong_entry() {
    // The check above is not vacuous: a perturbed dense A fails it.
    let model = load("quarter-2dof", QUARTER_2DOF);
    let sys = system(&model);
    let params = ParameterSet::defaults(&model);
    let mut ss = dense::state_space(&dense::assemble(&model, params.values())).unwrap();
    assert_eq!(mismatch("A", &sys.a, &params, &ss.a), None);
    ss.a[(1, 0)] *= 1.0 + 1e-9;
    assert!(mismatch("A", &sys.a, &params, &ss.a).is_some());
}
