//! Steps of linear models as affine maps in fixed-size arrays, for generated models: the exact hold step
//! (see [`crate::time::integrate::Hold`]) and the classical RK4 step (see [`crate::time::integrate::Rk4Step`]). No
//! heap, no bounds checks, loops of constant length the compiler unrolls and vectorises.

use crate::system::NumericSystem;
use crate::system::runtime::fmadd;
use crate::system::state_space::StateSpace;
use crate::time::integrate::{HoldStep, Rk4Step};
use nalgebra::DMatrix;

/// The most states for which a generated model's fixed-size steps (this module's) are taken instead of
/// the run-time affine maps: unrolled fixed-size steps are faster for small models and slower for large
/// ones (quarter-7dof's 14 states against full-car-passenger's 24; `cargo bench --bench step` compares
/// both).
pub const FIXED_STEP_STATES: usize = 16;

/// A fixed-size step of a model with the control forces held over it: the form in which
/// [`crate::time::simulate::Simulation`] takes [`StateSpace::fixed_rk4`] and [`StateSpace::fixed_hold`].
pub trait FixedStep<S>: Send + Sync {
    /// Advances `x` by one step with the controls `u` held and the roads `w` at the step's start,
    /// middle and end (the hold reads the start and the end).
    fn advance(&self, x: &mut S, u: &[f64], w: [&[f64]; 3]);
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

/// The hold matrices did not have the sizes of the [`FixedHold`] asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SizeMismatch {
    /// Which matrix.
    pub matrix: &'static str,
    /// Its (rows, columns).
    pub found: (usize, usize),
    /// The (rows, columns) the fixed-size step needs.
    pub expected: (usize, usize),
}

impl std::fmt::Display for SizeMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the matrix {} is {}x{}, the fixed-size step needs {}x{}",
            self.matrix, self.found.0, self.found.1, self.expected.0, self.expected.1
        )
    }
}

impl std::error::Error for SizeMismatch {}

/// The columns of `m` (N rows, C columns) as arrays.
fn columns<const N: usize, const C: usize>(
    matrix: &'static str,
    m: &DMatrix<f64>,
) -> Result<[[f64; N]; C], SizeMismatch> {
    if (m.nrows(), m.ncols()) != (N, C) {
        return Err(SizeMismatch {
            matrix,
            found: (m.nrows(), m.ncols()),
            expected: (N, C),
        });
    }
    Ok(std::array::from_fn(|c| std::array::from_fn(|r| m[(r, c)])))
}

/// acc += column * v.
#[inline(always)]
fn axpy<const N: usize>(acc: &mut [f64; N], column: &[f64; N], v: f64) {
    for (a, k) in acc.iter_mut().zip(column) {
        *a = fmadd(*k, v, *a);
    }
}

impl<const N: usize, const NU: usize, const NR: usize> FixedHold<N, NU, NR> {
    /// Discretises `model` (its A, Bu, Bw, Bw_rate at the current parameters) for steps of `dt`; an error
    /// when the model does not have `NU` controls and `NR` roads.
    pub fn new<M: StateSpace<State = [f64; N]>>(model: &M, dt: f64) -> Result<Self, SizeMismatch> {
        Self::from_numeric(&model.numeric(), dt)
    }

    /// Discretises numeric matrices for steps of `dt`; an error unless they have `N` states, `NU`
    /// controls and `NR` roads.
    pub fn from_numeric(numeric: &NumericSystem, dt: f64) -> Result<Self, SizeMismatch> {
        let h = HoldStep::new(numeric, dt);
        Ok(FixedHold {
            dt,
            phi: columns("phi", &h.phi)?,
            controls: columns("controls", &h.controls)?,
            road0: columns("road0", &h.road0)?,
            road1: columns("road1", &h.road1)?,
        })
    }

    /// The step the matrices were computed for.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Advances `x` by one step with the controls `u` held and the roads going from `w0` to `w1`.
    // Not inlined: inlined into the bench's loops it ran about 4x slower on quarter-7dof (63 ns against
    // 17 ns, `cargo bench --bench step`), probably from x kept in registers and each component broadcast
    // by shuffles instead of loads.
    #[inline(never)]
    pub fn step(&self, x: &mut [f64; N], u: &[f64; NU], w0: &[f64; NR], w1: &[f64; NR]) {
        let mut inputs = [0.0; N];
        add_columns(&mut inputs, &self.controls, u);
        add_columns(&mut inputs, &self.road0, w0);
        add_columns(&mut inputs, &self.road1, w1);
        affine_step(x, &self.phi, inputs);
    }
}

/// acc += the columns times their values.
#[inline(always)]
fn add_columns<const N: usize, const C: usize>(
    acc: &mut [f64; N],
    columns: &[[f64; N]; C],
    values: &[f64; C],
) {
    for (column, v) in columns.iter().zip(values) {
        axpy(acc, column, *v);
    }
}

/// x = phi x + inputs, phi stored by column.
#[inline(always)]
fn affine_step<const N: usize>(x: &mut [f64; N], phi: &[[f64; N]; N], inputs: [f64; N]) {
    // Two partial sums, so that the chain through x is about N / 2 multiply-adds deep, not N; the inputs
    // are known early and go first. (Measured on quarter-7dof, `cargo bench --bench step`, group
    // hold_step_sums: two sums were faster than one and than four.)
    let mut acc = [inputs, [0.0; N]];
    for (j, (column, v)) in phi.iter().zip(x.iter()).enumerate() {
        axpy(&mut acc[j % 2], column, *v);
    }
    let [a, b] = acc;
    for i in 0..N {
        x[i] = a[i] + b[i];
    }
}

/// The classical RK4 step for `N` states, `NU` controls and `NR` roads as one affine map (RK4 applied to
/// a linear model is one): x1 = P x0 + controls u + the roads at the step's start, middle and end times
/// their matrices, stored by column. The same step as [`crate::time::integrate::Rk4`] with the controls held
/// and the road velocities zero, in a dense matrix-vector product instead of four sparse stages.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedRk4<const N: usize, const NU: usize, const NR: usize> {
    dt: f64,
    p: [[f64; N]; N],
    controls: [[f64; N]; NU],
    roads: [[[f64; N]; NR]; 3],
}

impl<const N: usize, const NU: usize, const NR: usize> FixedRk4<N, NU, NR> {
    /// The RK4 step of `model` (its A, Bu, Bw at the current parameters) for steps of `dt`; an error when
    /// the model does not have `NU` controls and `NR` roads.
    pub fn new<M: StateSpace<State = [f64; N]>>(model: &M, dt: f64) -> Result<Self, SizeMismatch> {
        Self::from_numeric(&model.numeric(), dt)
    }

    /// The RK4 step of numeric matrices for steps of `dt`; an error unless they have `N` states, `NU`
    /// controls and `NR` roads.
    /// Road velocities do not enter this step, so a model with a damper ending on a road (a nonzero
    /// Bw_rate) is refused: use [`crate::time::integrate::Rk4`] for it.
    pub fn from_numeric(numeric: &NumericSystem, dt: f64) -> Result<Self, SizeMismatch> {
        if numeric.bw_rate.iter().any(|v| *v != 0.0) {
            return Err(SizeMismatch {
                matrix: "Bw_rate (a damper ends on a road; use integrate::Rk4, which takes road velocities)",
                found: numeric.bw_rate.shape(),
                expected: (numeric.bw_rate.nrows(), 0),
            });
        }
        let m = Rk4Step::new(numeric, dt);
        Ok(FixedRk4 {
            dt,
            p: columns("p", &m.p)?,
            controls: columns("controls", &m.controls)?,
            roads: [
                columns("roads[0]", &m.roads[0])?,
                columns("roads[1]", &m.roads[1])?,
                columns("roads[2]", &m.roads[2])?,
            ],
        })
    }

    /// The step the matrices were computed for.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Advances `x` by one step with the controls `u` held and the roads `w` at the step's start, middle
    /// and end.
    // Not inlined: inlined into the bench's loops it ran about 4x slower on quarter-7dof (63 ns against
    // 17 ns, `cargo bench --bench step`), probably from x kept in registers and each component broadcast
    // by shuffles instead of loads.
    #[inline(never)]
    pub fn step(&self, x: &mut [f64; N], u: &[f64; NU], w: &[[f64; NR]; 3]) {
        let mut inputs = [0.0; N];
        add_columns(&mut inputs, &self.controls, u);
        for (columns, w) in self.roads.iter().zip(w) {
            add_columns(&mut inputs, columns, w);
        }
        affine_step(x, &self.p, inputs);
    }
}

/// The first `N` values of `v` as an array (zeros past its end, which the callers' sizes rule out).
#[inline(always)]
fn array<const N: usize>(v: &[f64]) -> [f64; N] {
    std::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

impl<const N: usize, const NU: usize, const NR: usize> FixedStep<[f64; N]> for FixedRk4<N, NU, NR> {
    #[inline]
    fn advance(&self, x: &mut [f64; N], u: &[f64], w: [&[f64]; 3]) {
        self.step(x, &array(u), &w.map(array));
    }
}

impl<const N: usize, const NU: usize, const NR: usize> FixedStep<[f64; N]>
    for FixedHold<N, NU, NR>
{
    #[inline]
    fn advance(&self, x: &mut [f64; N], u: &[f64], w: [&[f64]; 3]) {
        self.step(x, &array(u), &array(w[0]), &array(w[2]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ParameterSet;

    /// A mass on a spring and a damper to the road (so road velocity enters, Bw_rate nonzero).
    const ROAD_DAMPER: &str = r#"
model road_damper "mass on a spring and a damper to the road"
param m = 250 kg
param k = 16000 N/m
param c = 900 N*s/m
mass body dof = x mass = m
road y
spring k body -- y
damper c body -- y
output acc = acceleration(body)
"#;

    fn numeric(text: &str) -> NumericSystem {
        let model = crate::load("road_damper", text).unwrap_or_else(|d| panic!("{}", d.render()));
        let symbolic = crate::assembly::assemble(&model).expect("assembles");
        NumericSystem::new(&symbolic, &ParameterSet::defaults(&model))
    }

    #[test]
    fn the_affine_rk4_step_refuses_road_velocities_and_the_hold_takes_them() {
        let n = numeric(ROAD_DAMPER);
        let e = FixedRk4::<2, 0, 1>::from_numeric(&n, 1e-3).unwrap_err();
        assert!(e.to_string().contains("Bw_rate"), "{e}");
        // Without the damper the same sizes are accepted.
        let no_damper = ROAD_DAMPER.replace("damper c body -- y\n", "");
        assert!(FixedRk4::<2, 0, 1>::from_numeric(&numeric(&no_damper), 1e-3).is_ok());
        // The hold folds the road velocity in as the slope over the step: the same steps as
        // integrate::Hold (an independent product of the same matrices) to rounding, 1e-13 of the scale.
        let dt = 1e-3;
        let fixed = FixedHold::<2, 0, 1>::from_numeric(&n, dt).unwrap();
        let mut general = crate::time::integrate::Hold::from_numeric(&n, [0.0; 2], dt);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        let road = |k: usize| 0.02 * (k as f64 * dt * 40.0).sin();
        for k in 0..500 {
            fixed.step(&mut a, &[], &[road(k)], &[road(k + 1)]);
            general.step(&mut b, &[], &[road(k)], &[road(k + 1)]);
        }
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 1e-3, "the road moved the mass: {b:?}");
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() <= 1e-13 * scale, "{p} vs {q}");
        }
        // Without the damper term the states differ: the velocity path matters in this model.
        let mut c = [0.0; 2];
        let spring_only = FixedHold::<2, 0, 1>::from_numeric(&numeric(&no_damper), dt).unwrap();
        for k in 0..500 {
            spring_only.step(&mut c, &[], &[road(k)], &[road(k + 1)]);
        }
        assert!((c[1] - a[1]).abs() > 1e-3 * scale, "{c:?} vs {a:?}");
    }
}
