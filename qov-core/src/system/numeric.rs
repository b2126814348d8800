//! Numeric evaluation: a parameter set substituted into the symbolic system gives numeric matrices.

use crate::assembly::{SymMatrix, SymbolicSystem};
use crate::model::ParameterSet;
use nalgebra::DMatrix;

/// The numeric state space x' = A x + Bu u + Bw w + Bw_rate w', y = C x + Du u + Dw w + Dw_rate w'.
#[derive(Debug, Clone)]
pub struct NumericSystem {
    /// State names.
    pub states: Vec<String>,
    /// Control input names.
    pub controls: Vec<String>,
    /// Road input names.
    pub roads: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Control input matrix.
    pub bu: DMatrix<f64>,
    /// Road displacement input matrix.
    pub bw: DMatrix<f64>,
    /// Road velocity input matrix.
    pub bw_rate: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Control feedthrough.
    pub du: DMatrix<f64>,
    /// Road displacement feedthrough.
    pub dw: DMatrix<f64>,
    /// Road velocity feedthrough.
    pub dw_rate: DMatrix<f64>,
}

impl NumericSystem {
    /// Substitutes a parameter set into a symbolic system.
    pub fn new(system: &SymbolicSystem, params: &ParameterSet) -> Self {
        let value = params.lookup();
        let ev = |m: &SymMatrix| m.evaluate(&value);
        NumericSystem {
            states: system.states.clone(),
            controls: system.controls.clone(),
            roads: system.roads.clone(),
            outputs: system.outputs.clone(),
            a: ev(&system.a),
            bu: ev(&system.bu),
            bw: ev(&system.bw),
            bw_rate: ev(&system.bw_rate),
            c: ev(&system.c),
            du: ev(&system.du),
            dw: ev(&system.dw),
            dw_rate: ev(&system.dw_rate),
        }
    }

    /// B = [Bu | Bw]: all inputs, controls first, then roads.
    pub fn b(&self) -> DMatrix<f64> {
        hcat(&self.bu, &self.bw)
    }

    /// D = [Du | Dw]: all inputs, controls first, then roads.
    pub fn d(&self) -> DMatrix<f64> {
        hcat(&self.du, &self.dw)
    }

    /// Input names in the column order of [`NumericSystem::b`] and [`NumericSystem::d`].
    pub fn inputs(&self) -> Vec<String> {
        self.controls.iter().chain(&self.roads).cloned().collect()
    }
}

fn hcat(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    out.columns_mut(0, a.ncols()).copy_from(a);
    out.columns_mut(a.ncols(), b.ncols()).copy_from(b);
    out
}
