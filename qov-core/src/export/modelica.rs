//! A Modelica model of a qov model, for the Modelica Standard Library 4.x.
//!
//! - **Point-mass models** (every DOF a heave, no inerter) become a network of
//!   `Modelica.Mechanics.Translational` components: a `Components.Mass` per body, a `Components.Spring` or
//!   `Components.Damper` per element, `Components.Fixed` for the ground, a `Sources.Position` per road
//!   channel driven by a `RealInput`, and a `Sources.Force2` per actuator, all joined by `connect`.
//! - **Rigid bodies in pitch or roll** (half and full cars), and models with inerters (the MSL has no
//!   translational inerter), cannot be drawn with 1-D components: a spring at a lever arm moves with
//!   `zb + a*theta`, which no flange carries. Those become an equation-based model: `Real` DOFs, `der()`,
//!   and Newton's equations: the symbolic M, C, K and the forces of the actuators and roads.
//!
//! Either way the positions are displacements from static equilibrium, upward positive (no gravity, springs
//! at zero deflection), the inputs are the actuator forces and road displacements of `qov ss`, and the
//! outputs are the model's outputs in `qov ss` order.

use super::{Export, dof_units, number, one_line, output_unit};
use crate::model::ir::ElementKind;
use crate::model::units::Dimension;
use crate::model::{DofKind, Kinematics, Measure, Model, Place};
use crate::symbolic::{Notation, SymExpr};
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;

const TRANSLATIONAL: &str = "Modelica.Mechanics.Translational";

/// Modelica's keywords and the names the generated model uses itself; no declared name may be one.
const RESERVED: &[&str] = &[
    "algorithm",
    "and",
    "annotation",
    "block",
    "break",
    "class",
    "connect",
    "connector",
    "constant",
    "constrainedby",
    "der",
    "discrete",
    "each",
    "else",
    "elseif",
    "elsewhen",
    "encapsulated",
    "end",
    "enumeration",
    "equation",
    "expandable",
    "extends",
    "external",
    "false",
    "final",
    "flow",
    "for",
    "function",
    "if",
    "import",
    "impure",
    "in",
    "initial",
    "inner",
    "input",
    "loop",
    "model",
    "not",
    "operator",
    "or",
    "outer",
    "output",
    "package",
    "parameter",
    "partial",
    "protected",
    "public",
    "pure",
    "record",
    "redeclare",
    "replaceable",
    "return",
    "stream",
    "then",
    "true",
    "type",
    "when",
    "while",
    "within",
    "time",
    "Real",
    "Integer",
    "Boolean",
    "String",
    "Modelica",
    "SI",
];

/// The Modelica model.
pub fn modelica(e: &Export<'_>) -> String {
    let mut names = Names::new(e.model);
    match Network::of(e.model) {
        Some(network) => components(e, &network, &mut names),
        None => equations(e, &mut names),
    }
}

/// One flat namespace: declared names keep their own spelling unless taken (by a keyword or by an
/// earlier name), then get a numbered suffix.
struct Names {
    used: HashSet<String>,
    parameters: BTreeMap<String, String>,
}

impl Names {
    fn new(model: &Model) -> Names {
        let mut names = Names {
            used: RESERVED.iter().map(|s| s.to_string()).collect(),
            parameters: BTreeMap::new(),
        };
        let class = class_name(model);
        names.used.insert(class);
        for p in &model.parameters {
            let name = names.claim(&p.name);
            names.parameters.insert(p.name.clone(), name);
        }
        names
    }

    fn claim(&mut self, wanted: &str) -> String {
        let base = identifier(wanted);
        let mut name = base.clone();
        let mut k = 1;
        while self.used.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        self.used.insert(name.clone());
        name
    }

    fn parameter(&self, name: &str) -> String {
        self.parameters
            .get(name)
            .cloned()
            .unwrap_or_else(|| identifier(name))
    }
}

/// The model's class name: its name as an identifier, `_model` appended when that is reserved.
fn class_name(model: &Model) -> String {
    let name = identifier(&model.name);
    if RESERVED.contains(&name.as_str()) {
        format!("{name}_model")
    } else {
        name
    }
}

/// A name made a Modelica identifier: letters, digits and `_`, not starting with a digit.
fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// A Modelica string literal.
fn string(text: &str) -> String {
    format!(
        "\"{}\"",
        one_line(text).replace('\\', "\\\\").replace('"', "\\\"")
    )
}

/// ` "description"` or nothing.
fn describe(text: Option<&str>) -> String {
    text.map(|t| format!(" {}", string(t))).unwrap_or_default()
}

/// The Modelica type and modifier of a parameter of this dimension.
fn parameter_type(unit: Dimension) -> (String, String) {
    let si = match unit {
        Dimension::MASS => Some("SI.Mass"),
        Dimension::INERTIA => Some("SI.MomentOfInertia"),
        Dimension::STIFFNESS => Some("SI.TranslationalSpringConstant"),
        Dimension::DAMPING => Some("SI.TranslationalDampingConstant"),
        Dimension::LENGTH => Some("SI.Length"),
        Dimension::TIME => Some("SI.Time"),
        Dimension::SPEED => Some("SI.Velocity"),
        _ => None,
    };
    match si {
        Some(t) => (t.to_string(), String::new()),
        None => (
            "Real".to_string(),
            format!("(unit = \"{}\")", modelica_unit(unit)),
        ),
    }
}

/// A dimension in Modelica's unit syntax: `kg.m2.s-1`, `1` when dimensionless.
fn modelica_unit(unit: Dimension) -> String {
    let factors: Vec<String> = [("kg", unit.mass), ("m", unit.length), ("s", unit.time)]
        .iter()
        .filter(|(_, e)| *e != 0)
        .map(|(s, e)| {
            if *e == 1 {
                s.to_string()
            } else {
                format!("{s}{e}")
            }
        })
        .collect();
    if factors.is_empty() {
        "1".into()
    } else {
        factors.join(".")
    }
}

/// `m/s^2` (qov's spelling) as Modelica's `m/s2`.
fn unit_attribute(plain: &str) -> String {
    plain.replace('^', "")
}

/// The header comment lines shared by both forms (without `// `).
fn header(e: &Export<'_>, form: &[String]) -> Vec<String> {
    let model = e.model;
    let mut lines = vec![match &model.description {
        Some(d) => format!("{}: {}", model.name, one_line(d)),
        None => model.name.clone(),
    }];
    lines.push(String::new());
    lines.extend(form.iter().cloned());
    lines.push(String::new());
    lines.push(
        "Positions are vertical displacements from static equilibrium, upward positive: no gravity, the"
            .into(),
    );
    lines.push(
        "springs unstretched at zero, everything at rest at zero at the start. Inputs: the actuator"
            .into(),
    );
    lines.push(
        "forces, then the road displacements; outputs: the model's outputs; both in `qov ss` order."
            .into(),
    );
    if model.roads.iter().any(|r| r.delay.is_some()) {
        lines.push(
            "Road delays (a rear wheel following a front one) are not in the model: each road channel is"
                .into(),
        );
        lines.push("its own input; delay the profile when you drive the road inputs.".into());
    }
    lines.push(format!(
        "Written for the Modelica Standard Library 4.x; save as {}.mo.",
        class_name(model)
    ));
    lines.push(String::new());
    lines.push(format!(
        "Generated by qov {}: `{}`",
        super::QOV_VERSION,
        one_line(&e.provenance.command)
    ));
    lines.push(format!(
        "from {}; the parameters default to the values it was given.",
        one_line(&e.provenance.source)
    ));
    lines.push(String::new());
    lines.push("Newton's equations (qov show):".into());
    for eq in &e.system.equations {
        lines.push(format!("  {}", eq.text));
    }
    lines
}

fn open(out: &mut String, e: &Export<'_>, form: &[String], names: &Names) {
    for line in header(e, form) {
        if line.is_empty() {
            out.push_str("//\n");
        } else {
            let _ = writeln!(out, "// {line}");
        }
    }
    let model = e.model;
    let _ = writeln!(
        out,
        "model {}{}",
        class_name(model),
        describe(model.description.as_deref())
    );
    out.push_str("  import Modelica.Units.SI;\n\n");
    out.push_str("  // Parameters\n");
    for (p, (_, value)) in model.parameters.iter().zip(e.parameters.iter()) {
        let (ty, modifier) = parameter_type(p.unit);
        let mut description = p.description.clone().unwrap_or_default();
        if value != p.value {
            let note = format!("[set; the model's default is {}]", number(p.value));
            description = if description.is_empty() {
                note
            } else {
                format!("{description} {note}")
            };
        }
        let description = if description.is_empty() {
            None
        } else {
            Some(description)
        };
        let _ = writeln!(
            out,
            "  parameter {ty} {}{modifier} = {}{};",
            names.parameter(&p.name),
            number(value),
            describe(description.as_deref())
        );
    }
}

/// Declares the inputs: the actuator forces, then the road displacements. Returns their Modelica names.
fn inputs(out: &mut String, model: &Model, names: &mut Names) -> (Vec<String>, Vec<String>) {
    if model.actuators.is_empty() && model.roads.is_empty() {
        return (Vec::new(), Vec::new());
    }
    out.push_str("\n  // Inputs: the actuator forces, then the road displacements\n");
    let controls: Vec<String> = model
        .actuators
        .iter()
        .map(|a| {
            let name = names.claim(&a.name);
            let what = a.description.clone().unwrap_or_else(|| {
                format!(
                    "actuator force: -{} on {}, +{} on {}",
                    a.name, a.upper.name, a.name, a.lower.name
                )
            });
            let _ = writeln!(
                out,
                "  Modelica.Blocks.Interfaces.RealInput {name}(unit = \"N\") {};",
                string(&what)
            );
            name
        })
        .collect();
    let roads: Vec<String> = model
        .roads
        .iter()
        .map(|r| {
            let name = names.claim(&r.name);
            let what = r
                .description
                .clone()
                .unwrap_or_else(|| "road displacement".into());
            let _ = writeln!(
                out,
                "  Modelica.Blocks.Interfaces.RealInput {name}(unit = \"m\") {};",
                string(&what)
            );
            name
        })
        .collect();
    (controls, roads)
}

// ---- Point-mass models: a network of Translational components ----------------------------------------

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
struct Network {
    elements: Vec<(Node, Node)>,
    actuators: Vec<(Node, Node)>,
}

impl Network {
    fn of(model: &Model) -> Option<Network> {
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

fn difference(a: String, b: String) -> String {
    match (a.as_str(), b.as_str()) {
        (_, "0") => a,
        ("0", _) => format!("-{b}"),
        _ => format!("{a} - {b}"),
    }
}

fn components(e: &Export<'_>, network: &Network, names: &mut Names) -> String {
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

    out.push_str("\n  // Bodies\n");
    let bodies: Vec<String> = model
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
        .collect();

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

    if !model.elements.is_empty() {
        out.push_str("\n  // Springs and dampers: flange_a on the element's first end, flange_b on its second, so the\n");
        out.push_str("  // component's f is qov's force(element), the force on the first end: k*(z_second - z_first).\n");
    }
    let elements: Vec<String> = model
        .elements
        .iter()
        .map(|el| {
            let coefficient = names.parameter(&model.parameters[el.coefficient].name);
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
        .collect();

    if !model.actuators.is_empty() {
        out.push_str("\n  // Actuators. Sources.Force2 sets flange_a.f = f and flange_b.f = -f (cut forces, positive into\n");
        out.push_str("  // the source), so it pushes what is connected at flange_a with -f and at flange_b with +f. The\n");
        out.push_str("  // upper end is on flange_a and the lower on flange_b: with f = u that is qov's sign convention,\n");
        out.push_str("  // -u on the upper end, +u on the lower.\n");
    }
    let actuators: Vec<String> = model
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
        .collect();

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
    out.push_str("  // Outputs\n");
    let node = |p: &Place| node_of(model, &p.kinematics).unwrap_or(Node::Ground);
    for (o, name) in model.outputs.iter().zip(&output_names) {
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
    let _ = writeln!(out, "end {};", class_name(model));
    out
}

// ---- Rigid bodies in pitch and roll: Newton's equations -----------------------------------------------

/// `c1*v1 - c2*v2 + ...` over expressions and variable names; `0` when every coefficient is zero.
fn combination(terms: &[(SymExpr, String)], symbol: &dyn Fn(&str) -> String) -> String {
    let mut out = String::new();
    for (coefficient, variable) in terms.iter().filter(|(c, _)| !c.is_zero()) {
        let negative = coefficient.is_negative_leading();
        let magnitude = if negative {
            coefficient.neg()
        } else {
            coefficient.clone()
        };
        let term = if magnitude == SymExpr::one() {
            variable.clone()
        } else {
            let text = magnitude.render(Notation::Text, symbol);
            let text = if magnitude.numerator().len() > 1 && magnitude.denominator().is_one() {
                format!("({text})")
            } else {
                text
            };
            format!("{text}*{variable}")
        };
        match (out.is_empty(), negative) {
            (true, false) => out.push_str(&term),
            (true, true) => {
                out.push('-');
                out.push_str(&term);
            }
            (false, false) => {
                out.push_str(" + ");
                out.push_str(&term);
            }
            (false, true) => {
                out.push_str(" - ");
                out.push_str(&term);
            }
        }
    }
    if out.is_empty() { "0".into() } else { out }
}

/// The generalised forces on DOF `i` per unit of each actuator force, road displacement and road
/// velocity, straight from the model's kinematics with assembly's sign conventions (an actuator pushes
/// its lower end with +u; an element `A -- B` pushes A with -k (z_A - z_B)). They equal M times the velocity
/// rows of Bu, Bw and Bw_rate, without the common factors that exact products leave uncancelled.
struct Forces {
    actuators: Vec<SymExpr>,
    roads: Vec<SymExpr>,
    road_rates: Vec<SymExpr>,
}

fn forces(model: &Model, i: usize) -> Forces {
    let actuators = model
        .actuators
        .iter()
        .map(|a| {
            let g = a
                .lower
                .kinematics
                .coefficient(i)
                .sub(&a.upper.kinematics.coefficient(i));
            SymExpr::from_poly(g)
        })
        .collect();
    let mut roads = vec![SymExpr::zero(); model.roads.len()];
    let mut road_rates = vec![SymExpr::zero(); model.roads.len()];
    for e in &model.elements {
        let target = match e.kind {
            ElementKind::Spring => &mut roads,
            ElementKind::Damper => &mut road_rates,
            ElementKind::Inerter => continue,
        };
        let d = e
            .from
            .kinematics
            .coefficient(i)
            .sub(&e.to.kinematics.coefficient(i));
        let k = crate::symbolic::Poly::symbol(&model.parameters[e.coefficient].name).mul(&d);
        if let Some(r) = e.from.kinematics.road {
            target[r] = target[r].add(&SymExpr::from_poly(k.neg()));
        }
        if let Some(r) = e.to.kinematics.road {
            target[r] = target[r].add(&SymExpr::from_poly(k));
        }
    }
    Forces {
        actuators,
        roads,
        road_rates,
    }
}

fn equations(e: &Export<'_>, names: &mut Names) -> String {
    let model = e.model;
    let system = e.system;
    let rigid = model.dofs.iter().any(|d| d.kind != DofKind::Heave);
    let mut form: Vec<String> =
        vec!["An equation-based model, not a network of components:".into()];
    if rigid {
        form.push("its rigid bodies pitch or roll, and an element at a lever arm moves with e.g. zb + a*theta,".into());
        form.push(format!(
            "which no 1-D flange of {TRANSLATIONAL} carries, so the model cannot be drawn"
        ));
        form.push("with its components alone.".into());
    } else {
        form.push(format!(
            "it has inerters, which {TRANSLATIONAL} has no component for."
        ));
    }
    form.push("It is written as equations instead: one Real per DOF and one per its velocity, with der(),".into());
    form.push(
        "and Newton's second law of each DOF: qov's symbolic M, C, K and the input forces.".into(),
    );
    let mut out = String::new();
    open(&mut out, e, &form, names);
    let (controls, roads) = inputs(&mut out, model, names);

    // The DOFs' displacements are the first outputs (qov names them after the DOFs) and the states.
    let n = model.dof_count();
    let dof_is_output = |i: usize| {
        model
            .outputs
            .get(i)
            .is_some_and(|o| o.name == model.dofs[i].name)
    };
    let positions: Vec<String> = model.dofs.iter().map(|d| names.claim(&d.name)).collect();
    let others: Vec<(usize, String)> = model
        .outputs
        .iter()
        .enumerate()
        .filter(|(i, _)| !(*i < n && dof_is_output(*i)))
        .map(|(i, o)| (i, names.claim(&o.name)))
        .collect();
    let velocities: Vec<String> = model
        .dofs
        .iter()
        .map(|d| names.claim(&format!("{}_dot", d.name)))
        .collect();
    let names: &Names = names;
    let symbol = |s: &str| names.parameter(s);

    out.push_str("\n  // Outputs. The first are the DOFs' displacements, the states of the equations below.\n");
    let mut k = 0;
    for (i, o) in model.outputs.iter().enumerate() {
        if i < n && dof_is_output(i) {
            let dof = &model.dofs[i];
            let (unit, _) = dof_units(dof.kind);
            let what = format!(
                "{} of {}",
                match dof.kind {
                    DofKind::Heave => "vertical displacement",
                    DofKind::Pitch => "pitch angle (nose up positive)",
                    DofKind::Roll => "roll angle (left side up positive)",
                },
                model.bodies[dof.body].name
            );
            let _ = writeln!(
                out,
                "  Modelica.Blocks.Interfaces.RealOutput {}(unit = \"{unit}\", start = 0, fixed = true) {};",
                positions[i],
                string(&what)
            );
        } else {
            let name = &others[k].1;
            k += 1;
            let _ = writeln!(
                out,
                "  Modelica.Blocks.Interfaces.RealOutput {name}(unit = \"{}\"){};",
                unit_attribute(&output_unit(model, &o.measure)),
                describe(o.description.as_deref())
            );
        }
    }
    // A DOF that is not an output (never so for a validated model) still needs a variable.
    let hidden: Vec<usize> = (0..n).filter(|&i| !dof_is_output(i)).collect();
    if !hidden.is_empty() {
        out.push_str("\n  // DOFs\n");
        for &i in &hidden {
            let (unit, _) = dof_units(model.dofs[i].kind);
            let _ = writeln!(
                out,
                "  Real {}(unit = \"{unit}\", start = 0, fixed = true);",
                positions[i]
            );
        }
    }
    out.push_str("\n  // The DOFs' velocities\n");
    for (dof, v) in model.dofs.iter().zip(&velocities) {
        let (_, rate) = dof_units(dof.kind);
        let ty = if dof.kind == DofKind::Heave {
            "SI.Velocity"
        } else {
            "SI.AngularVelocity"
        };
        let _ = writeln!(
            out,
            "  {ty} {v}(start = 0, fixed = true) {};",
            string(&format!("velocity of {} ({rate})", dof.name))
        );
    }

    out.push_str("equation\n");
    for (p, v) in positions.iter().zip(&velocities) {
        let _ = writeln!(out, "  der({p}) = {v};");
    }
    out.push_str("  // Newton's second law of each DOF, from the symbolic system: M q'' = -K q - C q' + forces of\n");
    out.push_str(
        "  // the actuators and the roads (the element-by-element form is in the header).\n",
    );
    let accelerations: Vec<String> = velocities.iter().map(|v| format!("der({v})")).collect();
    for i in 0..n {
        let lhs: Vec<(SymExpr, String)> = (0..n)
            .map(|j| (system.mass.get(i, j).clone(), accelerations[j].clone()))
            .collect();
        let mut rhs: Vec<(SymExpr, String)> = Vec::new();
        for j in 0..n {
            rhs.push((system.stiffness.get(i, j).neg(), positions[j].clone()));
            rhs.push((system.damping.get(i, j).neg(), velocities[j].clone()));
        }
        let f = forces(model, i);
        for (g, u) in f.actuators.into_iter().zip(&controls) {
            rhs.push((g, u.clone()));
        }
        for ((g, h), w) in f.roads.into_iter().zip(f.road_rates).zip(&roads) {
            rhs.push((g, w.clone()));
            rhs.push((h, format!("der({w})")));
        }
        let _ = writeln!(
            out,
            "  {} = {};",
            combination(&lhs, &symbol),
            combination(&rhs, &symbol)
        );
    }

    out.push_str("  // Outputs\n");
    let place = |k: &Kinematics, order: usize| -> Vec<(SymExpr, String)> {
        let mut terms: Vec<(SymExpr, String)> = k
            .dofs
            .iter()
            .map(|(j, c)| {
                let variable = match order {
                    0 => positions[*j].clone(),
                    1 => velocities[*j].clone(),
                    _ => accelerations[*j].clone(),
                };
                (SymExpr::from_poly(c.clone()), variable)
            })
            .collect();
        if let Some(r) = k.road {
            let w = &roads[r];
            let variable = match order {
                0 => w.clone(),
                1 => format!("der({w})"),
                _ => format!("der(der({w}))"),
            };
            terms.push((SymExpr::one(), variable));
        }
        terms
    };
    let minus = |a: Vec<(SymExpr, String)>, b: Vec<(SymExpr, String)>| {
        // Merge like terms so that `deflection(p, q)` on one body reads `(a + b)*theta`.
        let mut terms: Vec<(SymExpr, String)> = Vec::new();
        let negated = b.into_iter().map(|(c, v)| (c.neg(), v));
        for (c, v) in a.into_iter().chain(negated) {
            match terms.iter_mut().find(|(_, w)| *w == v) {
                Some((sum, _)) => *sum = sum.add(&c),
                None => terms.push((c, v)),
            }
        }
        terms
    };
    let mut k = 0;
    for (i, o) in model.outputs.iter().enumerate() {
        if i < n && dof_is_output(i) {
            continue;
        }
        let name = &others[k].1;
        k += 1;
        let value = match &o.measure {
            Measure::Displacement(p) => combination(&place(&p.kinematics, 0), &symbol),
            Measure::Velocity(p) => combination(&place(&p.kinematics, 1), &symbol),
            Measure::Acceleration(p) => combination(&place(&p.kinematics, 2), &symbol),
            Measure::Deflection(p, q) => combination(
                &minus(place(&p.kinematics, 0), place(&q.kinematics, 0)),
                &symbol,
            ),
            Measure::ElementForce(x) => {
                let el = &model.elements[*x];
                let order = match el.kind {
                    ElementKind::Spring => 0,
                    ElementKind::Damper => 1,
                    ElementKind::Inerter => 2,
                };
                let relative = combination(
                    &minus(
                        place(&el.to.kinematics, order),
                        place(&el.from.kinematics, order),
                    ),
                    &symbol,
                );
                let coefficient = symbol(&model.parameters[el.coefficient].name);
                if relative.contains([' ', '-']) {
                    format!("{coefficient}*({relative})")
                } else {
                    format!("{coefficient}*{relative}")
                }
            }
            Measure::ActuatorForce(a) => controls[*a].clone(),
        };
        let _ = writeln!(out, "  {name} = {value};");
    }
    let _ = writeln!(out, "end {};", class_name(model));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_in_modelica_syntax() {
        assert_eq!(modelica_unit(Dimension::ONE), "1");
        assert_eq!(modelica_unit(Dimension::new(1, 2, -1)), "kg.m2.s-1");
        assert_eq!(unit_attribute("m/s^2"), "m/s2");
    }

    #[test]
    fn identifiers_avoid_keywords_and_each_other() {
        let builtin = crate::load(
            "t.qov",
            "param m = 1 kg\nparam k = 1 N/m\nmass end dof = der mass = m\nspring k end -- ground\n",
        )
        .expect("a valid model");
        let mut names = Names::new(&builtin);
        assert_eq!(names.claim("end"), "end_1");
        assert_eq!(names.claim("k"), "k_1");
        assert_eq!(names.claim("wheel"), "wheel");
        assert_eq!(names.claim("wheel"), "wheel_1");
        assert_eq!(identifier("my car"), "my_car");
        assert_eq!(identifier("2dof"), "_2dof");
    }
}
