//! Output rows: one output as a linear function of states and inputs, taken from a numeric system or
//! derived from others.

use crate::system::NumericSystem;
use nalgebra::DMatrix;

/// One output as a linear function of state and inputs: `y = c x + du u + dw w + dw_rate w'`.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRow {
    /// Its name.
    pub name: String,
    /// Over the states.
    pub c: Vec<f64>,
    /// Over the controls.
    pub du: Vec<f64>,
    /// Over the roads.
    pub dw: Vec<f64>,
    /// Over the road rates.
    pub dw_rate: Vec<f64>,
}

impl OutputRow {
    /// Output `i` of a numeric system.
    pub fn of(system: &NumericSystem, i: usize) -> Self {
        let row = |m: &DMatrix<f64>| m.row(i).iter().copied().collect();
        OutputRow {
            name: system.outputs[i].clone(),
            c: row(&system.c),
            du: row(&system.du),
            dw: row(&system.dw),
            dw_rate: row(&system.dw_rate),
        }
    }

    /// Every output of a numeric system.
    pub fn all(system: &NumericSystem) -> Vec<Self> {
        (0..system.outputs.len())
            .map(|i| Self::of(system, i))
            .collect()
    }

    /// `self - other`, named `name`.
    pub fn minus(&self, other: &OutputRow, name: impl Into<String>) -> Self {
        let sub = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x - y).collect();
        OutputRow {
            name: name.into(),
            c: sub(&self.c, &other.c),
            du: sub(&self.du, &other.du),
            dw: sub(&self.dw, &other.dw),
            dw_rate: sub(&self.dw_rate, &other.dw_rate),
        }
    }

    /// Whether two rows are the same linear function (names aside), to a relative tolerance.
    pub fn same_as(&self, other: &OutputRow, tolerance: f64) -> bool {
        let all = |r: &OutputRow| {
            r.c.iter()
                .chain(&r.du)
                .chain(&r.dw)
                .chain(&r.dw_rate)
                .copied()
                .collect::<Vec<f64>>()
        };
        let (a, b) = (all(self), all(other));
        let scale = a.iter().chain(&b).fold(0.0_f64, |m, v| m.max(v.abs()));
        a.len() == b.len()
            && a.iter()
                .zip(&b)
                .all(|(x, y)| (x - y).abs() <= tolerance * scale)
    }
}
