//! The linear terms of a run's places at its parameter values: displacements, actuator deflections,
//! accelerations and tyre loads, shared by the scalar reducer and the batched kernel.

use crate::assembly::dense;
use crate::model::{DofKind, Kinematics, Measure, Model, Tyre};
use crate::time::metrics::GRAVITY;

/// (state index, coefficient) terms of a place's displacement at the run's parameter values, and its
/// road channel.
pub(crate) fn displacement_terms(
    model: &Model,
    values: &[f64],
    k: &Kinematics,
) -> (Vec<(usize, f64)>, Option<usize>) {
    let lookup = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
    (
        k.dofs
            .iter()
            .map(|(j, c)| (*j, c.evaluate(&lookup)))
            .collect(),
        k.road,
    )
}

/// The displacement terms of an actuator's two ends: the suspension deflection is up - low.
#[derive(Debug, Clone)]
pub(crate) struct ActuatorTerms {
    /// (DOF, coefficient) of the upper end.
    pub(crate) up: Vec<(usize, f64)>,
    /// The upper end's road channel.
    pub(crate) up_road: Option<usize>,
    /// (DOF, coefficient) of the lower end.
    pub(crate) low: Vec<(usize, f64)>,
    /// The lower end's road channel.
    pub(crate) low_road: Option<usize>,
}

/// Every actuator's end terms at parameter values `values`.
pub(crate) fn actuator_terms(model: &Model, values: &[f64]) -> Vec<ActuatorTerms> {
    model
        .actuators
        .iter()
        .map(|a| {
            let (up, up_road) = displacement_terms(model, values, &a.upper.kinematics);
            let (low, low_road) = displacement_terms(model, values, &a.lower.kinematics);
            ActuatorTerms {
                up,
                up_road,
                low,
                low_road,
            }
        })
        .collect()
}

/// The deflections with a declared travel limit (`role travel`): the end terms of each such actuator,
/// in declaration order, and the indices of such outputs.
pub(crate) fn travel_terms(model: &Model, values: &[f64]) -> (Vec<ActuatorTerms>, Vec<usize>) {
    let all = actuator_terms(model, values);
    let mut actuators = Vec::new();
    let mut outputs = Vec::new();
    for t in &model.roles.travel {
        match t.of {
            crate::model::TravelOf::Actuator(a) => actuators.push(all[a].clone()),
            crate::model::TravelOf::Output(o) => outputs.push(o),
        }
    }
    (actuators, outputs)
}

/// The (DOF, coefficient) terms of an output's acceleration: displacements and deflections of bodies
/// only (`None` for others).
pub(crate) fn acceleration_terms(
    model: &Model,
    values: &[f64],
    measure: &Measure,
) -> Option<Vec<(usize, f64)>> {
    match measure {
        Measure::Displacement(p) if p.kinematics.road.is_none() => {
            Some(displacement_terms(model, values, &p.kinematics).0)
        }
        Measure::Deflection(p, q) if p.kinematics.road.is_none() && q.kinematics.road.is_none() => {
            let mut terms = displacement_terms(model, values, &p.kinematics).0;
            terms.extend(
                displacement_terms(model, values, &q.kinematics)
                    .0
                    .into_iter()
                    .map(|(j, c)| (j, -c)),
            );
            Some(terms)
        }
        _ => None,
    }
}

/// The static deflection of the DOFs under gravity, K q = -g m with the K the DOFs feel at rest
/// ([`dense::static_stiffness`]; None if it is singular).
pub(crate) fn static_deflection(model: &Model, values: &[f64]) -> Option<nalgebra::DVector<f64>> {
    let n = model.dof_count();
    let second = dense::assemble(model, values);
    let mut weight = nalgebra::DVector::zeros(n);
    for (j, d) in model.dofs.iter().enumerate() {
        if d.kind == DofKind::Heave {
            weight[j] = -GRAVITY * values[d.inertia];
        }
    }
    dense::static_stiffness(model, &second)?.lu().solve(&weight)
}

/// A tyre's dynamic load k (w - z) + c (w' - v) at a run's parameter values.
#[derive(Debug, Clone)]
pub(crate) struct TyreTerms {
    /// The spring (index into [`Model::elements`]).
    pub(crate) element: usize,
    /// (DOF, coefficient) of the body end's displacement.
    pub(crate) terms: Vec<(usize, f64)>,
    /// The road channel.
    pub(crate) road: usize,
    /// The spring's stiffness, N/m.
    pub(crate) stiffness: f64,
    /// Dampers in parallel with it, Ns/m.
    pub(crate) damping: f64,
    /// The static load under gravity, N.
    pub(crate) static_load: f64,
}

/// The load terms of `tyre` at parameter values `values`, with the static deflection `q_static`.
pub(crate) fn tyre_terms(
    model: &Model,
    values: &[f64],
    tyre: &Tyre<'_>,
    q_static: &nalgebra::DVector<f64>,
) -> TyreTerms {
    let k = model.elements[tyre.spring].coefficient.value(values);
    let (terms, _) = displacement_terms(model, values, &tyre.body.kinematics);
    let z_static: f64 = terms.iter().map(|&(j, c)| c * q_static[j]).sum();
    TyreTerms {
        element: tyre.spring,
        terms,
        road: tyre.road,
        stiffness: k,
        damping: tyre.damping(model, values),
        static_load: -k * z_static,
    }
}
