//! The state-space trait that simulation and analysis are generic over, and the run-time model that
//! implements it for any model file by evaluating the symbolic system.

use crate::assembly::{SymMatrix, SymbolicSystem};
use crate::model::ParameterSet;
use crate::system::NumericSystem;
use crate::system::fixed_step::FixedStep;

/// The inputs at one instant: actuator forces, road displacements and road velocities.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// Control (actuator) forces, N, in the model's actuator order.
    pub controls: &'a [f64],
    /// Road displacements, m, in the model's road order.
    pub roads: &'a [f64],
    /// Road velocities, m/s (used only by dampers that end on a road).
    pub road_rates: &'a [f64],
}

impl Input<'_> {
    /// The inputs as fixed-size arrays for generated code: (controls, roads, road rates), road rates zero
    /// when none are given. Panics, like slice indexing, if fewer controls or roads are given than `U`, `W`.
    #[inline]
    pub fn fixed<const U: usize, const W: usize>(&self) -> ([f64; U], [f64; W], [f64; W]) {
        let mut u = [0.0; U];
        u.copy_from_slice(&self.controls[..U]);
        let mut w = [0.0; W];
        w.copy_from_slice(&self.roads[..W]);
        let mut w_rate = [0.0; W];
        if !self.road_rates.is_empty() {
            w_rate.copy_from_slice(&self.road_rates[..W]);
        }
        (u, w, w_rate)
    }
}

/// A linear state-space model x' = A x + Bu u + Bw w + Bw_rate w', y = C x + D [u; w] + Dw_rate w'.
///
/// Implemented by the types `qov::model!` generates (fixed-size arrays, straight-line code) and by
/// [`RuntimeModel`] (any model file, sparse rows evaluated at run time).
pub trait StateSpace {
    /// The state vector: `[f64; N]` for generated models, `Vec<f64>` for run-time ones.
    type State: Clone + AsRef<[f64]> + AsMut<[f64]>;
    /// The output vector.
    type Output: Clone + AsRef<[f64]> + AsMut<[f64]>;

    /// A zero state.
    fn zero_state(&self) -> Self::State;
    /// A zero output vector.
    fn zero_output(&self) -> Self::Output;
    /// Writes x' into `dx`.
    fn derivative(&self, x: &Self::State, input: &Input<'_>, dx: &mut Self::State);
    /// Writes the outputs y into `y`.
    fn outputs(&self, x: &Self::State, input: &Input<'_>, y: &mut Self::Output);
    /// State names (z1, z1_dot, ...).
    fn state_names(&self) -> Vec<String>;
    /// The number of DOFs: the first two states of each are its displacement and velocity, and any
    /// states after them are massless nodes'.
    fn dof_count(&self) -> usize {
        self.state_names().len() / 2
    }
    /// Control input names.
    fn control_names(&self) -> Vec<String>;
    /// Road input names.
    fn road_names(&self) -> Vec<String>;
    /// Output names.
    fn output_names(&self) -> Vec<String>;
    /// The numeric matrices at the current parameters, for analysis.
    fn numeric(&self) -> NumericSystem;
    /// The RK4 step for steps of `dt` in fixed-size arrays, for the models that have one that is faster
    /// than the run-time [`crate::time::integrate::Rk4Map`] (generated models of at most
    /// [`crate::system::fixed_step::FIXED_STEP_STATES`] states whose road velocities do not enter); `None` for
    /// the others.
    fn fixed_rk4(&self, _dt: f64) -> Option<Box<dyn FixedStep<Self::State>>> {
        None
    }
    /// The exact hold step for steps of `dt` in fixed-size arrays, for the models that have one that is
    /// faster than the run-time [`crate::time::integrate::Hold`] (generated models of at most
    /// [`crate::system::fixed_step::FIXED_STEP_STATES`] states); `None` for the others.
    fn fixed_hold(&self, _dt: f64) -> Option<Box<dyn FixedStep<Self::State>>> {
        None
    }
}

/// One sparse row: (column, coefficient) pairs.
type SparseRow = Vec<(usize, f64)>;

fn sparse_rows(m: &nalgebra::DMatrix<f64>, pattern: &SymMatrix) -> Vec<SparseRow> {
    (0..m.nrows())
        .map(|r| {
            (0..m.ncols())
                .filter(|&c| !pattern.get(r, c).is_zero())
                .map(|c| (c, m[(r, c)]))
                .collect()
        })
        .collect()
}

/// A model evaluated at run time: the symbolic system's nonzeros substituted with a parameter set.
#[derive(Debug, Clone)]
pub struct RuntimeModel {
    numeric: NumericSystem,
    a: Vec<SparseRow>,
    bu: Vec<SparseRow>,
    bw: Vec<SparseRow>,
    bw_rate: Vec<SparseRow>,
    c: Vec<SparseRow>,
    du: Vec<SparseRow>,
    dw: Vec<SparseRow>,
    dw_rate: Vec<SparseRow>,
    dofs: usize,
}

impl RuntimeModel {
    /// Evaluates a symbolic system at a parameter set.
    pub fn new(system: &SymbolicSystem, params: &ParameterSet) -> Self {
        let numeric = NumericSystem::new(system, params);
        RuntimeModel {
            a: sparse_rows(&numeric.a, &system.a),
            bu: sparse_rows(&numeric.bu, &system.bu),
            bw: sparse_rows(&numeric.bw, &system.bw),
            bw_rate: sparse_rows(&numeric.bw_rate, &system.bw_rate),
            c: sparse_rows(&numeric.c, &system.c),
            du: sparse_rows(&numeric.du, &system.du),
            dw: sparse_rows(&numeric.dw, &system.dw),
            dw_rate: sparse_rows(&numeric.dw_rate, &system.dw_rate),
            dofs: system.dofs,
            numeric,
        }
    }
}

fn dot(row: &SparseRow, v: &[f64]) -> f64 {
    row.iter().map(|&(c, k)| k * v[c]).sum()
}

impl StateSpace for RuntimeModel {
    type State = Vec<f64>;
    type Output = Vec<f64>;

    fn zero_state(&self) -> Vec<f64> {
        vec![0.0; self.a.len()]
    }

    fn zero_output(&self) -> Vec<f64> {
        vec![0.0; self.c.len()]
    }

    fn derivative(&self, x: &Vec<f64>, input: &Input<'_>, dx: &mut Vec<f64>) {
        for (i, d) in dx.iter_mut().enumerate() {
            *d = dot(&self.a[i], x)
                + dot(&self.bu[i], input.controls)
                + dot(&self.bw[i], input.roads)
                + dot(&self.bw_rate[i], input.road_rates);
        }
    }

    fn outputs(&self, x: &Vec<f64>, input: &Input<'_>, y: &mut Vec<f64>) {
        for (i, o) in y.iter_mut().enumerate() {
            *o = dot(&self.c[i], x)
                + dot(&self.du[i], input.controls)
                + dot(&self.dw[i], input.roads)
                + dot(&self.dw_rate[i], input.road_rates);
        }
    }

    fn dof_count(&self) -> usize {
        self.dofs
    }

    fn state_names(&self) -> Vec<String> {
        self.numeric.states.clone()
    }

    fn control_names(&self) -> Vec<String> {
        self.numeric.controls.clone()
    }

    fn road_names(&self) -> Vec<String> {
        self.numeric.roads.clone()
    }

    fn output_names(&self) -> Vec<String> {
        self.numeric.outputs.clone()
    }

    fn numeric(&self) -> NumericSystem {
        self.numeric.clone()
    }
}
