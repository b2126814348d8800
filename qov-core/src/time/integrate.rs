//! Fixed-step integration of any [`StateSpace`] model, allocation-free once the workspace exists.
//!
//! Two integrators:
//!
//! - [`Rk4`], the classical fourth-order Runge-Kutta step, with the inputs evaluated at the start, middle
//!   and end of the step. It is conditionally stable: [`rk4_largest_stable_dt`] finds the largest step for
//!   which every mode of A stays inside RK4's stability region.
//! - [`Hold`], the exact discretisation of the linear system with the control force held constant over
//!   the step (zero-order hold) and the road interpolated linearly between the step's ends (first-order
//!   hold), from one matrix exponential per parameter set and step. It is exact for any step size when the
//!   inputs really are like that, so it is unconditionally stable.
//!
//! Why a first-order hold for the road: a road held constant over the step lags the true road by half a
//! step and makes the discretisation only first-order accurate in the road input, while the linear
//! interpolation is second-order accurate for any smooth road and exact for piecewise-linear profiles
//! (CSV tables and the sampled ISO 8608 profile are interpolated linearly, so they are reproduced
//! exactly when their samples fall on step boundaries). It also makes the road *velocity* that dampers
//! to the road need consistent with the road itself: constant over the step, (w1 - w0) / dt. The control
//! force is held (zero-order) because that is what a digital controller sampling at dt does.

use crate::system::NumericSystem;
use crate::system::numeric::NumericError;
use crate::system::state_space::{Input, StateSpace};
use nalgebra::Complex;
use nalgebra::DMatrix;

/// Scratch space for the classical fourth-order Runge-Kutta step; create once, step many times.
#[derive(Debug, Clone)]
pub struct Rk4<S> {
    k1: S,
    k2: S,
    k3: S,
    k4: S,
    stage: S,
}

#[inline]
fn axpy(out: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    for ((o, xi), ki) in out.iter_mut().zip(x).zip(k) {
        *o = xi + a * ki;
    }
}

impl<S: Clone + AsRef<[f64]> + AsMut<[f64]>> Rk4<S> {
    /// A workspace sized for `model`.
    pub fn new<M: StateSpace<State = S>>(model: &M) -> Self {
        let z = model.zero_state();
        Rk4 {
            k1: z.clone(),
            k2: z.clone(),
            k3: z.clone(),
            k4: z.clone(),
            stage: z,
        }
    }

    /// Advances `x` by `dt` with the inputs at the start, middle and end of the step.
    pub fn step<M: StateSpace<State = S>>(
        &mut self,
        model: &M,
        x: &mut S,
        inputs: [&Input<'_>; 3],
        dt: f64,
    ) {
        model.derivative(x, inputs[0], &mut self.k1);
        axpy(self.stage.as_mut(), x.as_ref(), 0.5 * dt, self.k1.as_ref());
        model.derivative(&self.stage, inputs[1], &mut self.k2);
        axpy(self.stage.as_mut(), x.as_ref(), 0.5 * dt, self.k2.as_ref());
        model.derivative(&self.stage, inputs[1], &mut self.k3);
        axpy(self.stage.as_mut(), x.as_ref(), dt, self.k3.as_ref());
        model.derivative(&self.stage, inputs[2], &mut self.k4);
        let (k1, k2, k3, k4) = (
            self.k1.as_ref(),
            self.k2.as_ref(),
            self.k3.as_ref(),
            self.k4.as_ref(),
        );
        for (i, xi) in x.as_mut().iter_mut().enumerate() {
            *xi += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

/// RK4's amplification factor R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 for the test equation x' = lambda x,
/// z = lambda dt.
pub fn rk4_amplification(z: Complex<f64>) -> Complex<f64> {
    let one = Complex::new(1.0, 0.0);
    one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0)))
}

/// The distance from the origin to RK4's stability boundary |R(z)| = 1 along the ray of angle `angle`
/// (radians, measured from the positive real axis), for rays into the left half-plane
/// (|angle| >= pi/2). On the negative real axis it is 2.7853; on the imaginary axis 2 sqrt 2 = 2.8284.
/// Returns `None` for rays into the right half-plane, where the exact solution itself grows.
pub fn rk4_stability_radius(angle: f64) -> Option<f64> {
    let (s, c) = angle.sin_cos();
    if c > 1e-12 {
        return None;
    }
    let unstable = |r: f64| rk4_amplification(Complex::new(r * c, r * s)).norm_sqr() > 1.0;
    // Scan outwards for the first unstable radius, then bisect. RK4's region ends before |z| = 3 on
    // every left-half-plane ray, and no ray crosses an unstable sliver narrower than the scan step (the
    // region is star-shaped about the origin), so a coarse scan is enough; it runs once per simulation.
    let step = 1e-2;
    let mut r = step;
    while r < 4.0 && !unstable(r) {
        r += step;
    }
    let (mut lo, mut hi) = (r - step, r);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(lo)
}

/// The step-size limit of RK4 for a model: the mode that binds it and the largest stable step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityLimit {
    /// The largest step (s) for which RK4 keeps every mode of A inside its stability region.
    pub largest_stable_dt: f64,
    /// The eigenvalue of A (1/s) that sets the limit.
    pub eigenvalue: Complex<f64>,
}

/// RK4's largest stable step for x' = A x: the minimum over A's eigenvalues lambda (with Re lambda <= 0)
/// of the boundary radius along lambda's direction divided by |lambda|. `None` when A has no nonzero
/// eigenvalue in the closed left half-plane (nothing limits the step). An error when an entry of A is not
/// finite ([`crate::system::numeric::check_finite`]) or the eigenvalue iteration reaches
/// its bound ([`crate::freq::modal::iteration_bound`]).
pub fn rk4_largest_stable_dt(a: &DMatrix<f64>) -> Result<Option<StabilityLimit>, NumericError> {
    if a.nrows() == 0 {
        return Ok(None);
    }
    crate::system::numeric::check_finite("A", a, &[], &[])?;
    let bound = crate::freq::modal::iteration_bound(a.nrows());
    let eigenvalues = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, bound)
        .ok_or(NumericError::NoConvergence {
            routine: "the Schur eigenvalue iteration of RK4's step limit",
            size: a.nrows(),
            iterations: bound,
        })?
        .complex_eigenvalues();
    let mut best: Option<StabilityLimit> = None;
    for lambda in eigenvalues.iter() {
        let magnitude = lambda.norm();
        if magnitude == 0.0 || !magnitude.is_finite() {
            continue;
        }
        let Some(radius) = rk4_stability_radius(lambda.im.atan2(lambda.re)) else {
            continue;
        };
        let dt = radius / magnitude;
        if best.is_none_or(|b| dt < b.largest_stable_dt) {
            best = Some(StabilityLimit {
                largest_stable_dt: dt,
                eigenvalue: *lambda,
            });
        }
    }
    Ok(best)
}

/// The hold discretisation of x' = A x + Bz z + Bf f over one step `dt`, with z held constant and f
/// interpolated linearly from f0 to f1: x1 = phi x0 + gamma_zoh z + gamma_foh0 f0 + gamma_foh1 f1.
///
/// One matrix exponential of the block matrix [[A dt, Bz dt, Bf dt, 0], [0, 0, 0, 0], [0, 0, 0, I],
/// [0, 0, 0, 0]] gives phi, the zero-order-hold integral and the two first-order-hold integrals
/// (Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, section 6.3, "triangle hold").
#[derive(Debug, Clone)]
pub struct HoldMatrices {
    /// e^(A dt).
    pub phi: DMatrix<f64>,
    /// Coefficient of the held input z.
    pub gamma_zoh: DMatrix<f64>,
    /// Coefficient of the interpolated input at the start of the step.
    pub gamma_foh0: DMatrix<f64>,
    /// Coefficient of the interpolated input at the end of the step.
    pub gamma_foh1: DMatrix<f64>,
}

/// The largest 1-norm of the scaled block matrix whose exponential [`hold_matrices`] computes: the Pade
/// approximation's degree and scaling come from norms of its powers up to the tenth, which overflow f64
/// beyond it (and then the number of squarings would have no bound).
pub const HOLD_NORM_LIMIT: f64 = 1e30;

/// Discretises x' = A x + Bz z + Bf f for a step `dt` (see [`HoldMatrices`]). When the block matrix's
/// 1-norm is above [`HOLD_NORM_LIMIT`] (or not a number) every matrix is NaN, so that a run on them
/// stops at its first step with a non-finite state instead of the exponential never ending.
pub fn hold_matrices(
    a: &DMatrix<f64>,
    b_zoh: &DMatrix<f64>,
    b_foh: &DMatrix<f64>,
    dt: f64,
) -> HoldMatrices {
    let n = a.nrows();
    let nz = b_zoh.ncols();
    let nf = b_foh.ncols();
    let size = n + nz + 2 * nf;
    let mut m = DMatrix::zeros(size, size);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    m.view_mut((0, n), (n, nz)).copy_from(&(b_zoh * dt));
    m.view_mut((0, n + nz), (n, nf)).copy_from(&(b_foh * dt));
    for i in 0..nf {
        m[(n + nz + i, n + nz + nf + i)] = 1.0;
    }
    let norm = (0..size)
        .map(|c| m.column(c).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, |a: f64, b| if b > a || b.is_nan() { b } else { a });
    if norm.is_nan() || norm > HOLD_NORM_LIMIT {
        let nan = |c: usize| DMatrix::from_element(n, c, f64::NAN);
        return HoldMatrices {
            phi: nan(n),
            gamma_zoh: nan(nz),
            gamma_foh0: nan(nf),
            gamma_foh1: nan(nf),
        };
    }
    let e = m.exp();
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma_zoh = e.view((0, n), (n, nz)).into_owned();
    // x1 = phi x0 + g1 f0 + g2 (f1 - f0) with g1 the plain hold integral and g2 the ramp integral.
    let g1 = e.view((0, n + nz), (n, nf)).into_owned();
    let g2 = e.view((0, n + nz + nf), (n, nf)).into_owned();
    HoldMatrices {
        phi,
        gamma_foh0: &g1 - &g2,
        gamma_foh1: g2,
        gamma_zoh,
    }
}

/// One step of [`Hold`] as an affine map: x1 = phi x0 + controls u + road0 w0 + road1 w1 (the road
/// velocities (w1 - w0) / dt folded into the two road matrices).
#[derive(Debug, Clone)]
pub struct HoldStep {
    /// e^(A dt).
    pub phi: DMatrix<f64>,
    /// Coefficient of the held control forces.
    pub controls: DMatrix<f64>,
    /// Coefficient of the road heights at the start of the step.
    pub road0: DMatrix<f64>,
    /// Coefficient of the road heights at the end of the step.
    pub road1: DMatrix<f64>,
}

impl HoldStep {
    /// The hold step of the numeric system for steps of `dt`.
    pub fn new(numeric: &NumericSystem, dt: f64) -> Self {
        let (n, nu, nr) = (numeric.a.nrows(), numeric.bu.ncols(), numeric.bw.ncols());
        // Held inputs: the controls and (when a damper ends on a road) the road velocities.
        let mut held = DMatrix::zeros(n, nu + nr);
        held.view_mut((0, 0), (n, nu)).copy_from(&numeric.bu);
        held.view_mut((0, nu), (n, nr)).copy_from(&numeric.bw_rate);
        let h = hold_matrices(&numeric.a, &held, &numeric.bw, dt);
        // The road velocity over the step is (w1 - w0) / dt.
        let rate = h.gamma_zoh.view((0, nu), (n, nr)) / dt;
        HoldStep {
            road0: &h.gamma_foh0 - &rate,
            road1: &h.gamma_foh1 + &rate,
            controls: h.gamma_zoh.view((0, 0), (n, nu)).into_owned(),
            phi: h.phi,
        }
    }
}

/// One step of [`Rk4::step`] of x' = A x + Bu u + Bw w + Bw_rate w' as an affine map, the control held
/// and the roads taken at the step's start (0), middle (m, used by k2 and k3) and end (1):
///
/// x1 = P x0 + h/6 [M0 b0 + Mm bm + b1], b = Bu u + Bw w + Bw_rate w',
///
/// with P = I + hA + h²A²/2 + h³A³/6 + h⁴A⁴/24 (RK4's amplification polynomial),
/// M0 = I + hA + h²A²/2 + h³A³/4 and Mm = 4I + 2hA + h²A²/2. (Expand k1 = A x0 + b0,
/// k2 = A (x0 + h/2 k1) + bm, k3 = A (x0 + h/2 k2) + bm, k4 = A (x0 + h k3) + b1 and collect.)
#[derive(Debug, Clone)]
pub struct Rk4Step {
    /// The amplification polynomial P(hA).
    pub p: DMatrix<f64>,
    /// Coefficient of the held controls: h/6 (M0 + Mm + I) Bu.
    pub controls: DMatrix<f64>,
    /// Coefficients of the road heights at the start, middle and end: h/6 M0 Bw, h/6 Mm Bw, h/6 Bw.
    pub roads: [DMatrix<f64>; 3],
    /// Coefficients of the road velocities at the start, middle and end (the same with Bw_rate).
    pub road_rates: [DMatrix<f64>; 3],
    /// An upper bound of the spectral radius of A, 1/s: the smallest of ||A^k||^(1/k) (infinity norm,
    /// k = 1, 2, 3, 4).
    pub spectral_radius_bound: f64,
}

/// The infinity norm (largest absolute row sum).
fn infinity_norm(m: &DMatrix<f64>) -> f64 {
    // Row sums accumulated column by column (the storage order), each over its columns in order.
    let mut sums = vec![0.0; m.nrows()];
    for column in m.as_slice().chunks_exact(m.nrows().max(1)) {
        for (s, v) in sums.iter_mut().zip(column) {
            *s += v.abs();
        }
    }
    // NaN propagates (f64::max would drop it): a NaN entry gives a NaN norm, not a small one.
    sums.into_iter()
        .fold(0.0, |m: f64, s| if s > m || s.is_nan() { s } else { m })
}

/// An upper bound of the spectral radius of M from its first four powers: the smallest of
/// ||M^k||^(1/k) (infinity norm; for a finite M every such root bounds the spectral radius). NaN when
/// an entry is not finite.
fn radius_bound([m1, m2, m3, m4]: [&DMatrix<f64>; 4]) -> f64 {
    [
        infinity_norm(m1),
        infinity_norm(m2).sqrt(),
        infinity_norm(m3).cbrt(),
        infinity_norm(m4).sqrt().sqrt(),
    ]
    .into_iter()
    .fold(
        f64::INFINITY,
        |b: f64, r| if r < b || r.is_nan() { r } else { b },
    )
}

/// An upper bound (1/s) of the spectral radius of `a`, from the powers of `a dt` as in [`Rk4Step`].
pub fn spectral_radius_bound(a: &DMatrix<f64>, dt: f64) -> f64 {
    let ha = a * dt;
    let ha2 = &ha * &ha;
    let ha3 = &ha2 * &ha;
    let ha4 = &ha3 * &ha;
    radius_bound([&ha, &ha2, &ha3, &ha4]) / dt
}

impl Rk4Step {
    /// The RK4 step of the numeric system for steps of `dt`.
    pub fn new(numeric: &NumericSystem, dt: f64) -> Self {
        let a = &numeric.a;
        let n = a.nrows();
        let ha = a * dt;
        let ha2 = &ha * &ha;
        let ha3 = &ha2 * &ha;
        let ha4 = &ha3 * &ha;
        // The polynomials in hA entry by entry over the column-major storage (one matrix each, no
        // temporaries), their terms added in the order of I + hA + (hA)^2 / 2 + ...; entry k is on the
        // diagonal when k is a multiple of n + 1.
        let sixth = dt / 6.0;
        let powers = ha
            .as_slice()
            .iter()
            .zip(ha2.as_slice())
            .zip(ha3.as_slice())
            .zip(ha4.as_slice())
            .enumerate()
            .map(|(k, (((&h1, &h2), &h3), &h4))| {
                let id = if k % (n + 1) == 0 { 1.0 } else { 0.0 };
                (id, h1, h2, h3, h4)
            });
        let mut p = DMatrix::zeros(n, n);
        let mut m0 = DMatrix::zeros(n, n);
        let mut mm = DMatrix::zeros(n, n);
        let mut sum = DMatrix::zeros(n, n);
        for ((((id, h1, h2, h3, h4), p), m0), (mm, sum)) in powers
            .zip(p.as_mut_slice())
            .zip(m0.as_mut_slice())
            .zip(mm.as_mut_slice().iter_mut().zip(sum.as_mut_slice()))
        {
            *p = id + h1 + h2 * 0.5 + h3 * (1.0 / 6.0) + h4 * (1.0 / 24.0);
            *m0 = (id + h1 + h2 * 0.5 + h3 * 0.25) * sixth;
            *mm = (id * 4.0 + h1 * 2.0 + h2 * 0.5) * sixth;
            // m1 = I dt/6: its products below are the inputs' matrices scaled.
            *sum = *m0 + *mm + id * sixth;
        }
        let controls = &sum * &numeric.bu;
        let spectral_radius_bound = radius_bound([&ha, &ha2, &ha3, &ha4]) / dt;
        Rk4Step {
            roads: [&m0 * &numeric.bw, &mm * &numeric.bw, &numeric.bw * sixth],
            road_rates: [
                &m0 * &numeric.bw_rate,
                &mm * &numeric.bw_rate,
                &numeric.bw_rate * sixth,
            ],
            controls,
            p,
            spectral_radius_bound,
        }
    }
}

/// A lower bound of [`rk4_stability_radius`] over every ray into the closed left half-plane: a mode with
/// |lambda| dt at most this is inside RK4's stability region whatever its direction (checked against
/// the radius on a fine grid of angles by a test).
pub const RK4_SMALLEST_STABILITY_RADIUS: f64 = 2.5;

/// Eight f64 lanes: one AVX-512 register (two AVX2 registers), explicitly vectorised.
type Chunk = wide::f64x8;

/// A step as an affine map `x1 = M [x0; v]`, `v` the step's inputs stacked (controls, then road
/// heights and velocities as the integrator needs them), with `M` stored column by column, each column
/// padded with zeros to `rows` chunks of 8 entries, so that the product is a run of full-width vector
/// multiply-adds. Allocation-free to apply.
#[derive(Debug, Clone)]
struct Affine {
    n: usize,
    rows: usize,
    /// The columns of `M`: the state's, then the inputs'; `rows` chunks each.
    columns: Vec<Chunk>,
    /// `[x0; v]` of the current step.
    z: Vec<f64>,
    /// Partial sums for models whose height has no fixed-size kernel.
    scratch: Vec<Chunk>,
}

/// Independent partial sums of the product for a state of one chunk, so that the multiply-adds of
/// consecutive columns do not wait for each other (the chain is a quarter as long; the sums differ from a
/// sequential dot product only by rounding). Taller states take fewer ([`affine_product`]).
const PARTIAL_SUMS: usize = 4;

impl Affine {
    /// From the blocks `[phi, G_1, G_2, ...]` (each with n rows).
    fn new(blocks: &[&DMatrix<f64>]) -> Self {
        let n = blocks.first().map_or(0, |b| b.nrows());
        let rows = n.div_ceil(8).max(1);
        let count: usize = blocks.iter().map(|b| b.ncols()).sum();
        let mut columns = vec![[0.0; 8]; rows * count];
        let mut chunks = columns.chunks_exact_mut(rows);
        for block in blocks {
            for c in 0..block.ncols() {
                if let Some(column) = chunks.next() {
                    for r in 0..n {
                        column[r / 8][r % 8] = block[(r, c)];
                    }
                }
            }
        }
        Affine {
            n,
            rows,
            columns: columns.into_iter().map(Chunk::new).collect(),
            z: vec![0.0; count],
            scratch: vec![Chunk::ZERO; PARTIAL_SUMS * rows],
        }
    }

    /// `x = M [x; parts...]`: the state and then the inputs, part after part, stacked into `z`.
    #[inline]
    fn step(&mut self, x: &mut [f64], parts: &[&[f64]]) {
        let n = x.len();
        self.z[..n].copy_from_slice(x);
        let mut at = n;
        for part in parts {
            // The parts are mostly one value (a quarter car's force or road): a move, not a call to
            // memmove, which for eight bytes costs more than the value's share of the product.
            match **part {
                [v] => self.z[at] = v,
                _ => self.z[at..at + part.len()].copy_from_slice(part),
            }
            at += part.len();
        }
        self.apply(x);
    }

    /// `x = M z`.
    #[inline]
    fn apply(&mut self, x: &mut [f64]) {
        let (cols, z, x) = (&self.columns, &self.z, &mut x[..self.n]);
        match self.rows {
            1 => affine_product::<1, PARTIAL_SUMS>(cols, z, x),
            2 => affine_product::<2, 2>(cols, z, x),
            3 => affine_product::<3, 2>(cols, z, x),
            4 => affine_product::<4, 1>(cols, z, x),
            5 => affine_product::<5, 1>(cols, z, x),
            6 => affine_product::<6, 1>(cols, z, x),
            rows => affine_product_any(cols, rows, z, &mut self.scratch, x),
        }
    }
}

/// `x[i] = sum_j cols[j][i] z[j]` for columns of the constant height `R` chunks, with `P` partial sums
/// taking the columns in turn: `P * R` accumulator chunks, few enough (8 to 12 AVX2 vectors) to stay in
/// the sixteen registers with the broadcast entry of z (4 x 2 chunks, 16 vectors, spilled to the stack:
/// seen in the compiled step, and 456 against 337 instructions per quarter-7dof RK4 step).
#[inline(always)]
fn affine_product<const R: usize, const P: usize>(cols: &[Chunk], z: &[f64], x: &mut [f64]) {
    let (cols, _) = cols.as_chunks::<R>();
    let mut acc = [[Chunk::ZERO; R]; P];
    let (zs, z_rest) = z.as_chunks::<P>();
    let (cs, c_rest) = cols.as_chunks::<P>();
    for (zs, cs) in zs.iter().zip(cs) {
        for k in 0..P {
            let zj = Chunk::splat(zs[k]);
            for r in 0..R {
                acc[k][r] = cs[k][r].mul_add(zj, acc[k][r]);
            }
        }
    }
    for (a, (&zj, c)) in acc.iter_mut().zip(z_rest.iter().zip(c_rest)) {
        let zj = Chunk::splat(zj);
        for r in 0..R {
            a[r] = c[r].mul_add(zj, a[r]);
        }
    }
    let sum: [[f64; 8]; R] = std::array::from_fn(|r| {
        let s = match P {
            4 => (acc[0][r] + acc[1][r]) + (acc[2][r] + acc[3][r]),
            _ => acc[1..].iter().fold(acc[0][r], |s, a| s + a[r]),
        };
        s.to_array()
    });
    for (xi, si) in x.iter_mut().zip(sum.as_flattened()) {
        *xi = *si;
    }
}

/// [`affine_product`] for any number of chunks, with `acc` ([`PARTIAL_SUMS`] `* rows` chunks) as scratch.
fn affine_product_any(cols: &[Chunk], rows: usize, z: &[f64], acc: &mut [Chunk], x: &mut [f64]) {
    acc.fill(Chunk::ZERO);
    for (j, (col, &zj)) in cols.chunks_exact(rows).zip(z).enumerate() {
        let part = &mut acc[(j % PARTIAL_SUMS) * rows..][..rows];
        let zj = Chunk::splat(zj);
        for (a, c) in part.iter_mut().zip(col) {
            *a = c.mul_add(zj, *a);
        }
    }
    for (i, xi) in x.iter_mut().enumerate() {
        let (r, l) = (i / 8, i % 8);
        let part = |k: usize| acc[k * rows + r].as_array()[l];
        *xi = (part(0) + part(1)) + (part(2) + part(3));
    }
}

/// The exact hold integrator: control forces held over the step, roads interpolated linearly (and road
/// velocities, when a damper ends on a road, taken as the constant slope (w1 - w0) / dt).
#[derive(Debug, Clone)]
pub struct Hold<S> {
    dt: f64,
    map: Affine,
    /// Controls and roads: the layout of the inputs in the stacked vector.
    nu: usize,
    nr: usize,
    _state: std::marker::PhantomData<S>,
}

impl<S: Clone + AsRef<[f64]> + AsMut<[f64]>> Hold<S> {
    /// Discretises `model` (its A, Bu, Bw, Bw_rate at the current parameters) for steps of `dt`.
    pub fn new<M: StateSpace<State = S>>(model: &M, dt: f64) -> Self {
        Self::from_numeric(&model.numeric(), model.zero_state(), dt)
    }

    /// Discretises numeric matrices; `zero` is a state of the right size.
    pub fn from_numeric(numeric: &NumericSystem, zero: S, dt: f64) -> Self {
        debug_assert_eq!(zero.as_ref().len(), numeric.a.nrows());
        let m = HoldStep::new(numeric, dt);
        Hold {
            dt,
            map: Affine::new(&[&m.phi, &m.controls, &m.road0, &m.road1]),
            nu: m.controls.ncols(),
            nr: m.road0.ncols(),
            _state: std::marker::PhantomData,
        }
    }

    /// The step the matrices were computed for.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Advances `x` by one step with the controls `u` held and the roads going from `w0` to `w1`.
    #[inline]
    pub fn step(&mut self, x: &mut S, u: &[f64], w0: &[f64], w1: &[f64]) {
        let (nu, nr) = (self.nu, self.nr);
        self.map.step(x.as_mut(), &[&u[..nu], &w0[..nr], &w1[..nr]]);
    }
}

/// The classical RK4 step of the linear model as one affine map ([`Rk4Step`]): the same step as
/// [`Rk4::step`] (control held, roads at the step's start, middle and end), equal up to rounding, at the
/// cost of one matrix-vector product instead of four derivative evaluations.
#[derive(Debug, Clone)]
pub struct Rk4Map<S> {
    map: Affine,
    nu: usize,
    nr: usize,
    /// Whether the road velocities enter (a damper ends on a road).
    rates: bool,
    _state: std::marker::PhantomData<S>,
}

impl<S: Clone + AsRef<[f64]> + AsMut<[f64]>> Rk4Map<S> {
    /// The RK4 map of `model` (its A, Bu, Bw, Bw_rate at the current parameters) for steps of `dt`.
    pub fn new<M: StateSpace<State = S>>(model: &M, dt: f64) -> Self {
        Self::from_numeric(&model.numeric(), dt)
    }

    /// The RK4 map of numeric matrices for steps of `dt`.
    pub fn from_numeric(numeric: &NumericSystem, dt: f64) -> Self {
        let m = Rk4Step::new(numeric, dt);
        let rates = numeric.bw_rate.iter().any(|&v| v != 0.0);
        let mut blocks = vec![&m.p, &m.controls, &m.roads[0], &m.roads[1], &m.roads[2]];
        if rates {
            blocks.extend(&m.road_rates);
        }
        Rk4Map {
            map: Affine::new(&blocks),
            nu: m.controls.ncols(),
            nr: m.roads[0].ncols(),
            rates,
            _state: std::marker::PhantomData,
        }
    }

    /// Advances `x` by one step with the controls `u` held, the roads `w` and road velocities `w_rate`
    /// at the step's start, middle and end.
    #[inline]
    pub fn step(&mut self, x: &mut S, u: &[f64], w: [&[f64]; 3], w_rate: [&[f64]; 3]) {
        let (nu, nr) = (self.nu, self.nr);
        let (u, w0, w1, w2) = (&u[..nu], &w[0][..nr], &w[1][..nr], &w[2][..nr]);
        if self.rates {
            let r = w_rate.map(|r| &r[..nr]);
            self.map
                .step(x.as_mut(), &[u, w0, w1, w2, r[0], r[1], r[2]]);
        } else {
            self.map.step(x.as_mut(), &[u, w0, w1, w2]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stability_boundary_on_the_axes() {
        let real = rk4_stability_radius(std::f64::consts::PI).unwrap();
        assert!((real - 2.785_293_563).abs() < 1e-6, "{real}");
        let imaginary = rk4_stability_radius(std::f64::consts::FRAC_PI_2).unwrap();
        assert!((imaginary - 8f64.sqrt()).abs() < 1e-6, "{imaginary}");
        assert!(rk4_stability_radius(0.3).is_none());
    }

    #[test]
    fn the_step_limit_of_an_out_of_range_matrix_is_an_error_not_a_hang() {
        // A quarter car's A with the body's row scaled by 1 / ms for ms = 1e-320 (infinite) and 1e-300.
        for scale in [f64::INFINITY, f64::NAN] {
            let a = DMatrix::from_row_slice(
                4,
                4,
                &[
                    0.0, 1.0, 0.0, 0.0, //
                    -scale, -scale, scale, scale, //
                    0.0, 0.0, 0.0, 1.0, //
                    500.0, 37.5, -5000.0, -37.5,
                ],
            );
            let started = std::time::Instant::now();
            let e = rk4_largest_stable_dt(&a).unwrap_err();
            assert!(
                started.elapsed().as_secs() < 5,
                "took {:?}",
                started.elapsed()
            );
            match e {
                NumericError::Entry { row, column, .. } => {
                    assert_eq!((row.as_str(), column.as_str()), ("1", "0"))
                }
                other => panic!("{other}"),
            }
        }
        // In range it still gives the limit: the 1-DOF oscillator's |lambda| = 2.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
        let limit = rk4_largest_stable_dt(&a).unwrap().unwrap();
        assert!((limit.eigenvalue.norm() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn smallest_stability_radius_is_a_lower_bound() {
        let (lo, hi) = (
            std::f64::consts::FRAC_PI_2,
            3.0 * std::f64::consts::FRAC_PI_2,
        );
        let mut smallest = f64::INFINITY;
        for k in 0..=4000 {
            let angle = lo + (hi - lo) * k as f64 / 4000.0;
            if let Some(r) = rk4_stability_radius(angle) {
                smallest = smallest.min(r);
            }
        }
        assert!(smallest > RK4_SMALLEST_STABILITY_RADIUS, "{smallest}");
    }

    #[test]
    fn fixed_and_any_height_products_are_the_dense_product() {
        // 13 states (two chunks, three padding rows) and 5 inputs in two parts: the fixed-size kernel
        // and the general one against nalgebra's product of [phi G] [x; v].
        let (n, m) = (13, 5);
        let phi = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let g = DMatrix::from_fn(n, m, |i, j| (i + 2 * j) as f64 * 0.1 - 0.4);
        let mut map = Affine::new(&[&phi, &g]);
        let x0: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5).sin()).collect();
        let v: Vec<f64> = (0..m).map(|j| (j as f64).cos()).collect();
        let expected = &phi * nalgebra::DVector::from_column_slice(&x0)
            + &g * nalgebra::DVector::from_column_slice(&v);
        let mut fixed = x0.clone();
        map.step(&mut fixed, &[&v[..2], &v[2..]]);
        let mut any = x0.clone();
        map.z[..n].copy_from_slice(&x0);
        map.z[n..].copy_from_slice(&v);
        affine_product_any(&map.columns, map.rows, &map.z, &mut map.scratch, &mut any);
        for ((f, a), e) in fixed.iter().zip(&any).zip(expected.iter()) {
            let scale = e.abs().max(1.0);
            assert!((f - e).abs() <= 1e-13 * scale, "fixed {f} vs {e}");
            assert!((a - e).abs() <= 1e-13 * scale, "any {a} vs {e}");
        }
    }

    #[test]
    fn the_hold_of_a_matrix_too_large_to_exponentiate_is_nan_not_a_hang() {
        // ||A dt|| = 2.5e84: the Pade degree's norms of A^10 overflow and the squarings never ended.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.5e88, -37.5]);
        let b = DMatrix::from_element(2, 1, 1.0);
        let started = std::time::Instant::now();
        let h = hold_matrices(&a, &b, &b, 1e-4);
        assert!(started.elapsed().as_secs() < 5);
        assert!(h.phi.iter().all(|v| v.is_nan()));
        // Just inside the limit it is a number.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e20, -37.5]);
        assert!(
            hold_matrices(&a, &b, &b, 1e-4)
                .phi
                .iter()
                .all(|v| v.is_finite())
        );
    }

    #[test]
    fn hold_matrices_of_a_scalar_system() {
        // x' = -a x + f, f ramping from f0 to f1: the closed forms of the two hold integrals.
        let (a, dt) = (3.0, 0.2);
        let h = hold_matrices(
            &DMatrix::from_element(1, 1, -a),
            &DMatrix::from_element(1, 1, 1.0),
            &DMatrix::from_element(1, 1, 1.0),
            dt,
        );
        let e = (-a * dt).exp();
        assert!((h.phi[(0, 0)] - e).abs() < 1e-14);
        assert!((h.gamma_zoh[(0, 0)] - (1.0 - e) / a).abs() < 1e-14);
        // Ramp part: integral of e^(-a tau) (dt - tau)/dt over [0, dt].
        let ramp = (a * dt - 1.0 + e) / (a * a * dt);
        assert!((h.gamma_foh1[(0, 0)] - ramp).abs() < 1e-14);
        assert!((h.gamma_foh0[(0, 0)] - ((1.0 - e) / a - ramp)).abs() < 1e-14);
    }
}
