//! Validation: IR to [`Model`]. Resolves every name, checks units, values and topology, and reports all
//! errors at once, each at the text that caused it.

mod elements;
mod names;
mod nodes;
mod outputs;
mod places;
mod roles;
mod topology;
mod units;
mod values;

pub(crate) use units::coefficient_check;
pub use units::{MAX_COEFFICIENT_STEPS, MAX_DEGREE};

use crate::lang::diagnostic::{Diagnostic, did_you_mean};
use crate::model::ir::{self, BodyKind, ElementKind, Expr, ExprNode, Ident, ModelIr, OutputKind};
use crate::model::units::Dimension;
use crate::model::*;
use crate::symbolic::Poly;
use std::collections::HashMap;

/// The reserved name of the fixed ground.
pub const GROUND: &str = "ground";

/// Validates a parsed model. `fallback_name` names the model when the text has no `model` line.
pub fn validate(ir: &ModelIr, fallback_name: &str) -> Result<Model, Vec<Diagnostic>> {
    let mut v = Validator {
        ir,
        errors: Vec::new(),
        params: HashMap::new(),
        roles: vec![Role::Unused; ir.parameters.len()],
        role_spans: vec![None; ir.parameters.len()],
        places: HashMap::new(),
        derived: HashMap::new(),
        resolved: vec![None; ir.derived.len()],
        dofs: Vec::new(),
        bodies: Vec::new(),
    };
    v.parameters();
    v.derived_parameters();
    v.bodies();
    v.points();
    v.nodes();
    let roads = v.roads();
    let elements = v.elements();
    let actuators = v.actuators();
    let outputs = v.outputs(&elements, &actuators);
    let roles = v.roles(&elements, &actuators, &outputs);
    v.signal_names();
    // Topology is judged only on a fully resolved model: a dropped element would make it look disconnected.
    let mut nodes = Vec::new();
    if v.errors.is_empty() {
        nodes = v.node_orders(&elements);
    }
    if v.errors.is_empty() {
        v.connectivity(&elements, &actuators, &nodes);
    }
    v.check_values();
    if ir.bodies.is_empty() {
        // A model without DOFs has nothing to assemble (and the free-mode check cannot run on a 0x0 K).
        let at = ir.name.as_ref().map_or_else(Default::default, |n| n.span);
        v.error(
            Diagnostic::new(at, "the model declares no body")
                .with_hint("declare one, e.g. `mass wheel dof = zu mass = mu`"),
        );
    }
    if !v.errors.is_empty() {
        return Err(v.errors);
    }
    let parameters = ir
        .parameters
        .iter()
        .zip(&v.roles)
        .map(|(p, role)| ParameterInfo {
            name: p.name.name.clone(),
            value: p.value,
            unit: p.unit,
            unit_text: p.unit_text.clone(),
            description: p.description.clone(),
            role: *role,
        })
        .collect();
    let mut all_outputs: Vec<OutputInfo> = v
        .dofs
        .iter()
        .enumerate()
        .map(|(j, d)| OutputInfo {
            name: d.name.clone(),
            description: Some(format!("displacement of DOF {}", d.name)),
            measure: Measure::Displacement(Place {
                name: d.name.clone(),
                kinematics: Kinematics {
                    dofs: vec![(j, Poly::one())],
                    road: None,
                    node: None,
                },
            }),
        })
        .collect();
    all_outputs.extend(outputs);
    let model = Model {
        name: ir
            .name
            .as_ref()
            .map(|n| n.name.clone())
            .unwrap_or_else(|| fallback_name.to_string()),
        description: ir.description.clone(),
        parameters,
        derived: ir
            .derived
            .iter()
            .zip(&v.resolved)
            .filter_map(|(d, value)| {
                Some(DerivedInfo {
                    name: d.name.name.clone(),
                    value: value.clone()?,
                    unit_text: d.unit_text.clone(),
                    description: d.description.clone(),
                })
            })
            .collect(),
        bodies: v.bodies.clone(),
        dofs: v.dofs.clone(),
        nodes,
        roads,
        elements,
        actuators,
        outputs: all_outputs,
        roles,
    };
    v.free_modes(&model)?;
    Ok(model)
}

#[derive(Clone)]
enum PlaceRef {
    Road(usize),
    /// A body's reference point (or its heave DOF): kinematics = heave.
    Body(usize),
    /// A pitch or roll DOF named directly.
    Rotation(usize),
    Point(Kinematics),
    /// A massless node (index into the IR's nodes).
    Node(usize),
}

struct Validator<'a> {
    ir: &'a ModelIr,
    errors: Vec<Diagnostic>,
    params: HashMap<&'a str, usize>,
    roles: Vec<Role>,
    role_spans: Vec<Option<ir::Ident>>,
    places: HashMap<String, (PlaceRef, Ident)>,
    /// Derived parameters by name: their index into the IR's.
    derived: HashMap<&'a str, usize>,
    /// Each derived parameter's value, once resolved.
    resolved: Vec<Option<Coefficient>>,
    dofs: Vec<Dof>,
    bodies: Vec<BodyInfo>,
}

impl<'a> Validator<'a> {
    fn error(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }
}
