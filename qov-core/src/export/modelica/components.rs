//! Point-mass models as a network of Translational components: a mass per body, a spring or damper per
//! element, fixed ground, position sources for the roads and force sources for the actuators.

use super::super::{Export, output_unit};
use super::TRANSLATIONAL;
use super::header::{inputs, open, unit_attribute};
use super::names::{Names, class_name, describe, string};
use crate::model::ir::ElementKind;
use crate::model::{DofKind, Kinematics, Measure, Model, Place};
use crate::symbolic::Notation;
use std::fmt::Write as _;

/// What an end of an element connects to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Node {
    /// A body's mass (by body index).
    Body(usize),
    /// A road channel's position source.
    Road(usize),
    /// The fixed ground.
    Ground,
}

/// The nodes of every element's and actuator's ends, when the model is a 1-D network.
pub(super) struct Network {
    elements: Vec<(Node, Node)>,
    actuators: Vec<(Node, Node)>,
}

impl Network {
    /// The network of a point-mass model without inerters whose ends and outputs are all nodes.
    pub(super) fn of(model: &Model) -> Option<Network> {
        if model.dofs.iter().any(|d| d.kind != DofKind::Heave)
            || model
                .elements
                .iter()
                .any(|e| e.kind == ElementKind::Inerter)
        {
            return None;
        }
        let node = |p: &Place| node_of(model, &p.kinematics);
        let elements = model
            .elements
            .iter()
            .map(|e| Some((node(&e.from)?, node(&e.to)?)))
            .collect::<Option<Vec<_>>>()?;
        let actuators = model
            .actuators
            .iter()
            .map(|a| Some((node(&a.upper)?, node(&a.lower)?)))
            .collect::<Option<Vec<_>>>()?;
        let places_map = model.outputs.iter().all(|o| match &o.measure {
            Measure::Displacement(p) | Measure::Velocity(p) | Measure::Acceleration(p) => {
                node(p).is_some()
            }
            Measure::Deflection(p, q) => node(p).is_some() && node(q).is_some(),
            Measure::ElementForce(_) | Measure::ActuatorForce(_) => true,
        });
        places_map.then_some(Network {
            elements,
            actuators,
        })
    }
}

/// The node a place is, when it is a body's reference, a road or the ground.
fn node_of(model: &Model, k: &Kinematics) -> Option<Node> {
    match (k.dofs.as_slice(), k.road) {
        ([], Some(r)) => Some(Node::Road(r)),
        ([], None) => Some(Node::Ground),
        ([(j, c)], None) if c.is_one() => Some(Node::Body(model.dofs[*j].body)),
        _ => None,
    }
}

/// The Modelica names of the network's parts.
struct Parts {
    bodies: Vec<String>,
    roads: Vec<String>,
    road_sources: Vec<Option<String>>,
    ground: Option<String>,
    elements: Vec<String>,
    actuators: Vec<String>,
    controls: Vec<String>,
}

impl Parts {
    fn flange(&self, node: Node) -> String {
        match node {
            Node::Body(b) => format!("{}.flange_a", self.bodies[b]),
            Node::Road(r) => format!(
                "{}.flange",
                self.road_sources[r].as_deref().unwrap_or("road")
            ),
            Node::Ground => format!("{}.flange", self.ground.as_deref().unwrap_or("ground")),
        }
    }

    /// The position (order 0), velocity (1) or acceleration (2) of a node.
    fn motion(&self, node: Node, order: usize) -> String {
        match node {
            Node::Body(b) => format!("{}.{}", self.bodies[b], ["s", "v", "a"][order]),
            Node::Road(r) => match order {
                0 => self.roads[r].clone(),
                1 => format!("der({})", self.roads[r]),
                _ => format!("der(der({}))", self.roads[r]),
            },
            Node::Ground => "0".into(),
        }
    }
}

/// `a - b`, without the terms that are `0`.
fn difference(a: String, b: String) -> String {
    match (a.as_str(), b.as_str()) {
        (_, "0") => a,
        ("0", _) => format!("-{b}"),
        _ => format!("{a} - {b}"),
    }
}

/// The Modelica model of a point-mass network.
pub(super) fn components(e: &Export<'_>, network: &Network, names: &mut Names) -> String {
    let model = e.model;
    let form = [
        format!("Built from {TRANSLATIONAL} components: a Components.Mass per body, a"),
        "Components.Spring or Components.Damper per element, Components.Fixed for the ground, a".into(),
        "Sources.Position per road channel driven by a RealInput, and a Sources.Force2 per actuator.".into(),
    ];
    let mut out = String::new();
    open(&mut out, e, &form, names);
    let (controls, roads) = inputs(&mut out, model, names);
    // Outputs first in the namespace, so that they keep the names `qov ss` gives them.
    let output_names = declare_outputs(&mut out, model, names);
    let bodies = declare_bodies(&mut out, model, names);
    let (ground, road_sources) = declare_ground_and_roads(&mut out, model, network, names);
    let elements = declare_elements(&mut out, model, names);
    let actuators = declare_actuators(&mut out, model, names);
    let parts = Parts {
        bodies,
        roads,
        road_sources,
        ground,
        elements,
        actuators,
        controls,
    };
    out.push_str("equation\n");
    connections(&mut out, network, &parts);
    out.push_str("  // Outputs\n");
    output_equations(&mut out, model, &parts, &output_names);
    let _ = writeln!(out, "end {};", class_name(model));
    out
}

/// Declares the outputs; returns their Modelica names.
fn declare_outputs(out: &mut String, model: &Model, names: &mut Names) -> Vec<String> {
    let output_names: Vec<String> = model.outputs.iter().map(|o| names.claim(&o.name)).collect();
    out.push_str("\n  // Outputs\n");
    for (o, name) in model.outputs.iter().zip(&output_names) {
        let _ = writeln!(
            out,
            "  Modelica.Blocks.Interfaces.RealOutput {name}(unit = \"{}\"){};",
            unit_attribute(&output_unit(model, &o.measure)),
            describe(o.description.as_deref())
        );
    }
    output_names
}

/// Declares a mass per body; returns their Modelica names.
fn declare_bodies(out: &mut String, model: &Model, names: &mut Names) -> Vec<String> {
    out.push_str("\n  // Bodies\n");
    model
        .bodies
        .iter()
        .map(|b| {
            let name = names.claim(&b.name);
            let _ = writeln!(
                out,
                "  {TRANSLATIONAL}.Components.Mass {name}(m = {}, s(start = 0, fixed = true), v(start = 0, fixed = true)){};",
                names.parameter(&model.parameters[b.mass].name),
                describe(b.description.as_deref())
            );
            name
        })
        .collect()
}

/// Declares the ground and a position source per road channel, those that some end is on; returns
/// their Modelica names.
fn declare_ground_and_roads(
    out: &mut String,
    model: &Model,
    network: &Network,
    names: &mut Names,
) -> (Option<String>, Vec<Option<String>>) {
    let ends: Vec<Node> = network
        .elements
        .iter()
        .chain(&network.actuators)
        .flat_map(|(a, b)| [*a, *b])
        .collect();
    let ground = ends.contains(&Node::Ground).then(|| names.claim("ground"));
    let road_used: Vec<bool> = (0..model.roads.len())
        .map(|r| ends.contains(&Node::Road(r)))
        .collect();
    if ground.is_some() || road_used.contains(&true) {
        out.push_str("\n  // Ground and roads. exact = true: the flange follows the input itself (no filter),\n");
        out.push_str("  // as in the state space; the road's velocity is needed only by a damper that ends on it.\n");
    }
    if let Some(g) = &ground {
        let _ = writeln!(
            out,
            "  {TRANSLATIONAL}.Components.Fixed {g}(s0 = 0) \"the ground\";"
        );
    }
    let road_sources: Vec<Option<String>> = model
        .roads
        .iter()
        .zip(&road_used)
        .map(|(r, used)| {
            used.then(|| {
                let name = names.claim(&format!("road_{}", r.name));
                let _ = writeln!(
                    out,
                    "  {TRANSLATIONAL}.Sources.Position {name}(exact = true) {};",
                    string(&format!("moves with the road input {}", r.name))
                );
                name
            })
        })
        .collect();
    (ground, road_sources)
}

/// Declares a spring or damper per element; returns their Modelica names.
fn declare_elements(out: &mut String, model: &Model, names: &mut Names) -> Vec<String> {
    if !model.elements.is_empty() {
        out.push_str("\n  // Springs and dampers: flange_a on the element's first end, flange_b on its second, so the\n");
        out.push_str("  // component's f is qov's force(element), the force on the first end: k*(z_second - z_first).\n");
    }
    model
        .elements
        .iter()
        .map(|el| {
            let coefficient = el
                .coefficient
                .expr
                .render(Notation::Text, &|s| names.parameter(s));
            let (prefix, class, modifier) = match el.kind {
                ElementKind::Spring => {
                    ("spring", "Spring", format!("c = {coefficient}, s_rel0 = 0"))
                }
                // Network::of admits springs and dampers only.
                _ => ("damper", "Damper", format!("d = {coefficient}")),
            };
            let name = names.claim(&format!("{prefix}_{}", el.name));
            let what = el.description.clone().unwrap_or_else(|| {
                format!(
                    "{} {}: {} -- {}",
                    el.kind.keyword(),
                    el.name,
                    el.from.name,
                    el.to.name
                )
            });
            let _ = writeln!(
                out,
                "  {TRANSLATIONAL}.Components.{class} {name}({modifier}) {};",
                string(&what)
            );
            name
        })
        .collect()
}

/// Declares a force source per actuator; returns their Modelica names.
fn declare_actuators(out: &mut String, model: &Model, names: &mut Names) -> Vec<String> {
    if !model.actuators.is_empty() {
        out.push_str("\n  // Actuators. Sources.Force2 sets flange_a.f = f and flange_b.f = -f (cut forces, positive into\n");
        out.push_str("  // the source), so it pushes what is connected at flange_a with -f and at flange_b with +f. The\n");
        out.push_str("  // upper end is on flange_a and the lower on flange_b: with f = u that is qov's sign convention,\n");
        out.push_str("  // -u on the upper end, +u on the lower.\n");
    }
    model
        .actuators
        .iter()
        .map(|a| {
            let name = names.claim(&format!("force_{}", a.name));
            let _ = writeln!(
                out,
                "  {TRANSLATIONAL}.Sources.Force2 {name} {};",
                string(&format!(
                    "actuator {}: -{} on {}, +{} on {}",
                    a.name, a.name, a.upper.name, a.name, a.lower.name
                ))
            );
            name
        })
        .collect()
}

/// The `connect` equations: inputs to their sources, every element's and actuator's flanges to its ends.
fn connections(out: &mut String, network: &Network, parts: &Parts) {
    for (a, name) in parts.controls.iter().zip(&parts.actuators) {
        let _ = writeln!(out, "  connect({a}, {name}.f);");
    }
    for (r, source) in parts.road_sources.iter().enumerate() {
        if let Some(source) = source {
            let _ = writeln!(out, "  connect({}, {source}.s_ref);", parts.roads[r]);
        }
    }
    for ((from, to), name) in network.elements.iter().zip(&parts.elements) {
        let _ = writeln!(out, "  connect({name}.flange_a, {});", parts.flange(*from));
        let _ = writeln!(out, "  connect({name}.flange_b, {});", parts.flange(*to));
    }
    for ((upper, lower), name) in network.actuators.iter().zip(&parts.actuators) {
        let _ = writeln!(out, "  connect({name}.flange_a, {});", parts.flange(*upper));
        let _ = writeln!(out, "  connect({name}.flange_b, {});", parts.flange(*lower));
    }
}

/// Each output as an equation over the parts' motions and forces.
fn output_equations(out: &mut String, model: &Model, parts: &Parts, output_names: &[String]) {
    let node = |p: &Place| node_of(model, &p.kinematics).unwrap_or(Node::Ground);
    for (o, name) in model.outputs.iter().zip(output_names) {
        let value = match &o.measure {
            Measure::Displacement(p) => parts.motion(node(p), 0),
            Measure::Velocity(p) => parts.motion(node(p), 1),
            Measure::Acceleration(p) => parts.motion(node(p), 2),
            Measure::Deflection(p, q) => {
                difference(parts.motion(node(p), 0), parts.motion(node(q), 0))
            }
            Measure::ElementForce(i) => format!("{}.f", parts.elements[*i]),
            Measure::ActuatorForce(i) => parts.controls[*i].clone(),
        };
        let _ = writeln!(out, "  {name} = {value};");
    }
}
