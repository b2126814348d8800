//! Dense numeric assembly of M, C, K and the input matrices at one parameter set.
//!
//! This is deliberately a second, independent path beside the symbolic assembly: it works on `f64`
//! throughout and inverts M numerically. The tests use it to check the symbolic matrices entry by
//! entry, and the metrics take the static deflection under gravity from [`static_stiffness`].

use crate::model::ir::ElementKind;
use crate::model::{Kinematics, Model};
use nalgebra::DMatrix;

/// The second-order matrices M q'' + C q' + K q = Kw w + Cw w' + Bf u at one parameter set, over the
/// coordinates: the DOFs, then the massless nodes (whose rows of M hold only inerters).
#[derive(Debug, Clone)]
pub struct DenseSecondOrder {
    /// Mass matrix (n x n), including inerters.
    pub mass: DMatrix<f64>,
    /// Damping matrix (n x n).
    pub damping: DMatrix<f64>,
    /// Stiffness matrix (n x n).
    pub stiffness: DMatrix<f64>,
    /// Road displacement to generalised force (n x roads).
    pub road_stiffness: DMatrix<f64>,
    /// Road velocity to generalised force (n x roads).
    pub road_damping: DMatrix<f64>,
    /// Actuator force to generalised force (n x actuators).
    pub actuator: DMatrix<f64>,
}

/// A place's coefficients over the model's coordinates: its DOFs', then its node's.
fn lever(k: &Kinematics, model: &Model, value: &dyn Fn(&str) -> f64) -> Vec<f64> {
    let nd = model.dof_count();
    (0..model.coordinate_count())
        .map(|c| k.coordinate(c, nd).evaluate(value))
        .collect()
}

/// Assembles M, C, K and the input matrices numerically over the coordinates (the DOFs, then the
/// nodes) for parameter values in declaration order.
pub fn assemble(model: &Model, values: &[f64]) -> DenseSecondOrder {
    let n = model.coordinate_count();
    let r = model.roads.len();
    let value = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
    let mut out = DenseSecondOrder {
        mass: DMatrix::zeros(n, n),
        damping: DMatrix::zeros(n, n),
        stiffness: DMatrix::zeros(n, n),
        road_stiffness: DMatrix::zeros(n, r),
        road_damping: DMatrix::zeros(n, r),
        actuator: DMatrix::zeros(n, model.actuators.len()),
    };
    for d in 0..model.dof_count() {
        out.mass[(d, d)] += values[model.dofs[d].inertia];
    }
    for e in &model.elements {
        let coefficient = e.coefficient.value(values);
        let ga = lever(&e.from.kinematics, model, &value);
        let gb = lever(&e.to.kinematics, model, &value);
        let d: Vec<f64> = ga.iter().zip(&gb).map(|(a, b)| a - b).collect();
        let (matrix, road_matrix) = match e.kind {
            ElementKind::Spring => (&mut out.stiffness, Some(&mut out.road_stiffness)),
            ElementKind::Damper => (&mut out.damping, Some(&mut out.road_damping)),
            ElementKind::Inerter => (&mut out.mass, None),
        };
        for i in 0..n {
            for j in 0..n {
                matrix[(i, j)] += coefficient * d[i] * d[j];
            }
        }
        if let Some(rm) = road_matrix {
            // Relative displacement includes +road at `from` and -road at `to`; the force is -k d (z_a - z_b).
            for (place, sign) in [(&e.from, 1.0), (&e.to, -1.0)] {
                if let Some(road) = place.kinematics.road {
                    for i in 0..n {
                        rm[(i, road)] -= coefficient * d[i] * sign;
                    }
                }
            }
        }
    }
    for (a, act) in model.actuators.iter().enumerate() {
        let gu = lever(&act.upper.kinematics, model, &value);
        let gl = lever(&act.lower.kinematics, model, &value);
        for i in 0..n {
            out.actuator[(i, a)] = gl[i] - gu[i];
        }
    }
    out
}

/// The stiffness the DOFs feel at rest: `second`'s K over the DOFs, condensed over the nodes a spring
/// meets (`K_DD - K_DN K_NN^-1 K_ND`, exact for the static deflection, since at rest dampers and
/// inerters carry no force); `None` when `K_NN` is singular (validation admits no node without a
/// spring path to ground, so only for stiffness values that cancel).
pub fn static_stiffness(model: &Model, second: &DenseSecondOrder) -> Option<DMatrix<f64>> {
    let k = &second.stiffness;
    let dofs: Vec<usize> = (0..model.dof_count()).collect();
    let sprung: Vec<usize> = (dofs.len()..k.nrows())
        .filter(|&c| k[(c, c)] != 0.0)
        .collect();
    let pick = |rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |i, j| k[(rows[i], cols[j])])
    };
    let mut stiffness = pick(&dofs, &dofs);
    if !sprung.is_empty() {
        let coupling = pick(&dofs, &sprung);
        stiffness -= &coupling * pick(&sprung, &sprung).try_inverse()? * coupling.transpose();
    }
    Some(stiffness)
}

/// The first-order matrices of x' = A x + Bu u + Bw w + Bwr w' for states ordered (q1, q1', q2, q2', ...).
#[derive(Debug, Clone)]
pub struct DenseStateSpace {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Control input matrix.
    pub bu: DMatrix<f64>,
    /// Road displacement input matrix.
    pub bw: DMatrix<f64>,
    /// Road velocity input matrix (nonzero only with dampers to a road).
    pub bw_rate: DMatrix<f64>,
}

/// Forms A, Bu, Bw, Bwr numerically from the second-order matrices, over (q, q') of every coordinate;
/// `None` when M is singular (as it is for a node no inerter meets).
pub fn state_space(second: &DenseSecondOrder) -> Option<DenseStateSpace> {
    let n = second.mass.nrows();
    let minv = second.mass.clone().try_inverse()?;
    let mk = &minv * &second.stiffness;
    let mc = &minv * &second.damping;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(2 * i, 2 * i + 1)] = 1.0;
        for j in 0..n {
            a[(2 * i + 1, 2 * j)] = -mk[(i, j)];
            a[(2 * i + 1, 2 * j + 1)] = -mc[(i, j)];
        }
    }
    let spread = |m: DMatrix<f64>| {
        let mut out = DMatrix::zeros(2 * n, m.ncols());
        for i in 0..n {
            for c in 0..m.ncols() {
                out[(2 * i + 1, c)] = m[(i, c)];
            }
        }
        out
    };
    Some(DenseStateSpace {
        a,
        bu: spread(&minv * &second.actuator),
        bw: spread(&minv * &second.road_stiffness),
        bw_rate: spread(&minv * &second.road_damping),
    })
}
