//! The exact hold step (see [`crate::integrate::Hold`]) in fixed-size arrays, for generated models: no
//! heap, no bounds checks, loops of constant length the compiler unrolls and vectorises.

use crate::codegen::runtime::fmadd;
use crate::evaluate::NumericSystem;
use crate::integrate::hold_matrices;
use crate::state_space::StateSpace;
use nalgebra::DMatrix;

/// The hold discretisation with the road velocity folded in: x1 = phi x0 + controls u + road0 w0 +
/// road1 w1, the road velocity over the step being (w1 - w0) / dt.
#[derive(Debug, Clone)]
pub struct HoldStep {
    /// e^(A dt).
    pub phi: DMatrix<f64>,
    /// Coefficient of the held controls.
    pub controls: DMatrix<f64>,
    /// Coefficient of the roads at the step's start.
    pub road0: DMatrix<f64>,
    /// Coefficient of the roads at the step's end.
    pub road1: DMatrix<f64>,
}

impl HoldStep {
    /// Discretises numeric A, Bu, Bw, Bw_rate for steps of `dt`.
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

/// The exact hold integrator for `N` states, `NU` controls and `NR` roads, its matrices stored by column.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedHold<const N: usize, const NU: usize, const NR: usize> {
    dt: f64,
    phi: [[f64; N]; N],
    controls: [[f64; N]; NU],
    road0: [[f64; N]; NR],
    road1: [[f64; N]; NR],
}

/// The columns of `m` (N rows, C columns) as arrays; panics when the sizes differ.
fn columns<const N: usize, const C: usize>(m: &DMatrix<f64>) -> [[f64; N]; C] {
    assert_eq!(
        (m.nrows(), m.ncols()),
        (N, C),
        "hold matrix of the wrong size"
    );
    std::array::from_fn(|c| std::array::from_fn(|r| m[(r, c)]))
}

/// acc += column * v.
#[inline(always)]
fn axpy<const N: usize>(acc: &mut [f64; N], column: &[f64; N], v: f64) {
    for (a, k) in acc.iter_mut().zip(column) {
        *a = fmadd(*k, v, *a);
    }
}

impl<const N: usize, const NU: usize, const NR: usize> FixedHold<N, NU, NR> {
    /// Discretises `model` (its A, Bu, Bw, Bw_rate at the current parameters) for steps of `dt`.
    pub fn new<M: StateSpace<State = [f64; N]>>(model: &M, dt: f64) -> Self {
        Self::from_numeric(&model.numeric(), dt)
    }

    /// Discretises numeric matrices of `N` states, `NU` controls and `NR` roads; panics on other sizes.
    pub fn from_numeric(numeric: &NumericSystem, dt: f64) -> Self {
        let h = HoldStep::new(numeric, dt);
        FixedHold {
            dt,
            phi: columns(&h.phi),
            controls: columns(&h.controls),
            road0: columns(&h.road0),
            road1: columns(&h.road1),
        }
    }

    /// The step the matrices were computed for.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Advances `x` by one step with the controls `u` held and the roads going from `w0` to `w1`.
    #[inline]
    pub fn step(&self, x: &mut [f64; N], u: &[f64; NU], w0: &[f64; NR], w1: &[f64; NR]) {
        // Four partial sums, so that the chain through x is about N / 4 multiply-adds deep, not N; the
        // inputs are known early and go first.
        let mut acc = [[0.0; N]; 4];
        for (column, v) in self.controls.iter().zip(u) {
            axpy(&mut acc[0], column, *v);
        }
        for (column, v) in self.road0.iter().zip(w0) {
            axpy(&mut acc[0], column, *v);
        }
        for (column, v) in self.road1.iter().zip(w1) {
            axpy(&mut acc[0], column, *v);
        }
        for (j, (column, v)) in self.phi.iter().zip(x.iter()).enumerate() {
            axpy(&mut acc[j % 4], column, *v);
        }
        let [a, b, c, d] = acc;
        for i in 0..N {
            x[i] = (a[i] + b[i]) + (c[i] + d[i]);
        }
    }
}
