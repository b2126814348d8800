//! Validation: IR to [`Model`]. Resolves every name, checks units, values and topology, and reports all
//! errors at once, each at the text that caused it.

use crate::assembly::dense;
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
        dofs: Vec::new(),
        bodies: Vec::new(),
    };
    v.parameters();
    v.bodies();
    v.points();
    let roads = v.roads();
    let elements = v.elements();
    let actuators = v.actuators();
    let outputs = v.outputs(&elements, &actuators);
    // Topology is judged only on a fully resolved model: a dropped element would make it look disconnected.
    if v.errors.is_empty() {
        v.connectivity(&elements, &actuators);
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
        bodies: v.bodies.clone(),
        dofs: v.dofs.clone(),
        roads,
        elements,
        actuators,
        outputs: all_outputs,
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
}

struct Validator<'a> {
    ir: &'a ModelIr,
    errors: Vec<Diagnostic>,
    params: HashMap<&'a str, usize>,
    roles: Vec<Role>,
    role_spans: Vec<Option<ir::Ident>>,
    places: HashMap<String, (PlaceRef, Ident)>,
    dofs: Vec<Dof>,
    bodies: Vec<BodyInfo>,
}

impl<'a> Validator<'a> {
    fn error(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    fn parameters(&mut self) {
        for (i, p) in self.ir.parameters.iter().enumerate() {
            if let Some(&first) = self.params.get(p.name.name.as_str()) {
                let first_span = self.ir.parameters[first].name.span;
                self.error(
                    Diagnostic::new(
                        p.name.span,
                        format!("parameter `{}` is declared twice", p.name.name),
                    )
                    .with_label("second declaration")
                    .with_note(first_span, "first declared")
                    .with_hint("rename one of them or remove the second"),
                );
            } else {
                self.params.insert(p.name.name.as_str(), i);
            }
        }
    }

    /// Resolves a parameter used in `role`, checking its unit.
    fn use_parameter(&mut self, ident: &Ident, role: Role, dim: Dimension) -> Option<usize> {
        let Some(&i) = self.params.get(ident.name.as_str()) else {
            let hint = did_you_mean(
                &ident.name,
                self.ir.parameters.iter().map(|p| p.name.name.as_str()),
            )
            .unwrap_or_else(|| {
                format!(
                    "declare it: `param {} = VALUE {}`",
                    ident.name,
                    dim.unit_name()
                )
            });
            self.error(
                Diagnostic::new(ident.span, format!("unknown parameter `{}`", ident.name))
                    .with_label("not a declared parameter")
                    .with_hint(hint),
            );
            return None;
        };
        let p = &self.ir.parameters[i];
        if p.unit != dim {
            self.error(
                Diagnostic::new(
                    ident.span,
                    format!(
                        "unit mismatch: `{}` is used as {} ({}) but declared in {}",
                        ident.name,
                        dim.quantity(),
                        dim.unit_name(),
                        p.unit_text
                    ),
                )
                .with_label(format!("expected {}", dim.unit_name()))
                .with_note(p.unit_span, "unit declared")
                .with_hint(format!(
                    "declare `{}` in {}, or use a parameter that is {}",
                    ident.name,
                    dim.unit_name(),
                    dim.quantity()
                )),
            );
            return Some(i);
        }
        // The strictest use decides which values are allowed.
        let rank = |r: Role| match r {
            Role::Unused => 0,
            Role::Length | Role::Delay => 1,
            Role::Damping => 2,
            _ => 3,
        };
        if rank(role) > rank(self.roles[i]) {
            self.roles[i] = role;
            self.role_spans[i] = Some(ident.clone());
        }
        Some(i)
    }

    fn add_place(&mut self, ident: &Ident, place: PlaceRef, what: &str) {
        if ident.name == GROUND {
            self.error(
                Diagnostic::new(
                    ident.span,
                    format!("`{GROUND}` is reserved for the fixed ground"),
                )
                .with_hint(format!("name the {what} something else")),
            );
            return;
        }
        if let Some((_, first)) = self.places.get(&ident.name) {
            let first = first.span;
            self.error(
                Diagnostic::new(
                    ident.span,
                    format!("the name `{}` is already used", ident.name),
                )
                .with_label(format!("this {what} reuses it"))
                .with_note(first, "first used")
                .with_hint(
                    "bodies, DOFs, points and roads share one namespace: give each its own name",
                ),
            );
            return;
        }
        self.places
            .insert(ident.name.clone(), (place, ident.clone()));
    }

    fn bodies(&mut self) {
        for (b, body) in self.ir.bodies.iter().enumerate() {
            let mass = self
                .use_parameter(&body.mass, Role::Mass, Dimension::MASS)
                .unwrap_or(0);
            let heave = self.dofs.len();
            self.dofs.push(Dof {
                name: body.heave.name.clone(),
                body: b,
                kind: DofKind::Heave,
                inertia: mass,
            });
            let mut dofs = vec![heave];
            if let BodyKind::Rigid { pitch, roll } = &body.kind {
                for (rot, kind) in [(pitch, DofKind::Pitch), (roll, DofKind::Roll)] {
                    if let Some(r) = rot {
                        let inertia = self
                            .use_parameter(&r.inertia, Role::Inertia, Dimension::INERTIA)
                            .unwrap_or(0);
                        dofs.push(self.dofs.len());
                        self.dofs.push(Dof {
                            name: r.dof.name.clone(),
                            body: b,
                            kind,
                            inertia,
                        });
                    }
                }
            }
            self.add_place(&body.name, PlaceRef::Body(b), "body");
            if body.heave.name != body.name.name {
                self.add_place(&body.heave, PlaceRef::Body(b), "DOF");
            }
            if let BodyKind::Rigid { pitch, roll } = &body.kind {
                for (r, &j) in [pitch, roll].into_iter().flatten().zip(&dofs[1..]) {
                    self.add_place(&r.dof, PlaceRef::Rotation(j), "DOF");
                }
            }
            self.bodies.push(BodyInfo {
                name: body.name.name.clone(),
                description: body.description.clone(),
                mass,
                dofs,
                rigid: matches!(body.kind, BodyKind::Rigid { .. }),
            });
        }
    }

    /// Converts a lever-arm expression to a polynomial in parameters, checking it is a length.
    fn lever_arm(&mut self, e: &Expr) -> Option<Poly> {
        let has_params = !e.parameters().is_empty();
        let dim = self.dimension(e)?;
        if has_params && dim != Dimension::LENGTH {
            self.error(
                Diagnostic::new(
                    e.span,
                    format!(
                        "a lever arm must be a length (m), this is {}",
                        dim.unit_name()
                    ),
                )
                .with_label("expected m")
                .with_hint("use parameters declared in m"),
            );
            return None;
        }
        for p in e.parameters() {
            self.use_parameter(
                &p,
                Role::Length,
                self.ir.parameters[*self.params.get(p.name.as_str())?].unit,
            );
        }
        self.polynomial(e)
    }

    fn polynomial(&mut self, e: &Expr) -> Option<Poly> {
        Some(match &e.node {
            ExprNode::Number(s) => match Poly::parse_decimal(s) {
                Some(c) => Poly::constant(c),
                None => {
                    // Without this error the lever arm would be dropped silently.
                    self.error(
                        Diagnostic::new(e.span, format!("`{s}` cannot be used as an exact lever arm"))
                            .with_hint("lever arms are exact: round the number so that it needs no power of ten beyond 10^400"),
                    );
                    return None;
                }
            },
            ExprNode::Parameter(p) => Poly::symbol(p),
            ExprNode::Negate(a) => self.polynomial(a)?.neg(),
            ExprNode::Binary(op, a, b) => {
                let (pa, pb) = (self.polynomial(a)?, self.polynomial(b)?);
                match op {
                    '+' => pa.add(&pb),
                    '-' => pa.sub(&pb),
                    '*' => pa.mul(&pb),
                    _ => match pb.as_constant() {
                        Some(c) if !num_traits::Zero::is_zero(&c) => {
                            pa.scale(&(<crate::symbolic::Rational as num_traits::One>::one() / c))
                        }
                        Some(_) => {
                            self.error(Diagnostic::new(b.span, "division by zero"));
                            return None;
                        }
                        None => {
                            self.error(
                                Diagnostic::new(b.span, "a lever arm may be divided only by a number")
                                    .with_hint("declare a parameter for the quotient, e.g. `param half_track = 0.75 m`"),
                            );
                            return None;
                        }
                    },
                }
            }
        })
    }

    /// The dimension of an expression; numbers are dimensionless. Reports unknown names and sums of unlike units.
    fn dimension(&mut self, e: &Expr) -> Option<Dimension> {
        match &e.node {
            ExprNode::Number(_) => Some(Dimension::ONE),
            ExprNode::Parameter(p) => match self.params.get(p.as_str()) {
                Some(&i) => Some(self.ir.parameters[i].unit),
                None => {
                    let hint =
                        did_you_mean(p, self.ir.parameters.iter().map(|q| q.name.name.as_str()))
                            .unwrap_or_else(|| format!("declare it with `param {p} = VALUE UNIT`"));
                    self.error(
                        Diagnostic::new(e.span, format!("unknown parameter `{p}`"))
                            .with_label("not a declared parameter")
                            .with_hint(hint),
                    );
                    None
                }
            },
            ExprNode::Negate(a) => self.dimension(a),
            ExprNode::Binary(op, a, b) => {
                let (da, db) = (self.dimension(a), self.dimension(b));
                let (da, db) = (da?, db?);
                let numeric_a = a.parameters().is_empty();
                let numeric_b = b.parameters().is_empty();
                match op {
                    '*' => Some(da * db),
                    '/' => Some(da / db),
                    _ => {
                        if numeric_a {
                            Some(db)
                        } else if numeric_b || da == db {
                            Some(da)
                        } else {
                            self.error(
                                Diagnostic::new(
                                    e.span,
                                    format!("cannot add {} and {}", da.unit_name(), db.unit_name()),
                                )
                                .with_hint("both sides of `+` and `-` need the same unit"),
                            );
                            None
                        }
                    }
                }
            }
        }
    }

    fn points(&mut self) {
        for point in &self.ir.points {
            let Some((PlaceRef::Body(b), _)) = self.places.get(&point.body.name).cloned() else {
                let hint = did_you_mean(
                    &point.body.name,
                    self.ir.bodies.iter().map(|b| b.name.name.as_str()),
                )
                .unwrap_or_else(|| "points go on a body declared with `mass` or `rigid`".into());
                self.error(
                    Diagnostic::new(
                        point.body.span,
                        format!("unknown body `{}`", point.body.name),
                    )
                    .with_label("not a declared body")
                    .with_hint(hint),
                );
                continue;
            };
            let body = &self.ir.bodies[b];
            let (pitch, roll) = match &body.kind {
                BodyKind::Rigid { pitch, roll } => (pitch.is_some(), roll.is_some()),
                BodyKind::PointMass => (false, false),
            };
            let dofs = self.bodies[b].dofs.clone();
            let mut kin = Kinematics {
                dofs: vec![(dofs[0], Poly::one())],
                road: None,
            };
            let mut next = 1;
            for (arm, has, axis, dof_kw) in [
                (&point.x, pitch, "x", "pitch"),
                (&point.y, roll, "y", "roll"),
            ] {
                let j = if has {
                    next += 1;
                    Some(dofs[next - 1])
                } else {
                    None
                };
                let Some(arm) = arm else { continue };
                let Some(poly) = self.lever_arm(arm) else {
                    continue;
                };
                match j {
                    Some(j) => {
                        if !poly.is_zero() {
                            kin.dofs.push((j, poly));
                        }
                    }
                    None => self.error(
                        Diagnostic::new(arm.span, format!("body `{}` has no {dof_kw} DOF, so `{axis}` has no effect", body.name.name))
                            .with_hint(if body.kind == BodyKind::PointMass {
                                format!("declare the body with `rigid ... {dof_kw} = NAME {dof_kw}_inertia = PARAM`, or drop `{axis}`")
                            } else {
                                format!("add `{dof_kw} = NAME {dof_kw}_inertia = PARAM` to body `{}`, or drop `{axis}`", body.name.name)
                            }),
                    ),
                }
            }
            self.add_place(&point.name, PlaceRef::Point(kin), "point");
        }
    }

    fn roads(&mut self) -> Vec<RoadInfo> {
        let mut out = Vec::new();
        for (r, road) in self.ir.roads.iter().enumerate() {
            self.add_place(&road.name, PlaceRef::Road(r), "road");
            if let Some(delay) = &road.delay {
                if let Some(dim) = self.dimension(delay)
                    && !delay.parameters().is_empty()
                    && dim != Dimension::TIME
                {
                    self.error(
                        Diagnostic::new(
                            delay.span,
                            format!("a delay must be a time (s), this is {}", dim.unit_name()),
                        )
                        .with_label("expected s")
                        .with_hint(
                            "e.g. `delay = wheelbase / speed` with wheelbase in m and speed in m/s",
                        ),
                    );
                }
                for p in delay.parameters() {
                    if let Some(&i) = self.params.get(p.name.as_str()) {
                        let unit = self.ir.parameters[i].unit;
                        self.use_parameter(&p, Role::Delay, unit);
                    }
                }
                let params = &self.ir.parameters;
                let value = delay.evaluate(&|n| {
                    params
                        .iter()
                        .find(|p| p.name.name == n)
                        .map_or(f64::NAN, |p| p.value)
                });
                if delay
                    .parameters()
                    .iter()
                    .all(|p| self.params.contains_key(p.name.as_str()))
                    && !(value.is_finite() && value >= 0.0)
                {
                    self.error(
                        Diagnostic::new(
                            delay.span,
                            format!(
                                "a delay must be a finite time of at least 0 s, this is {value} s"
                            ),
                        )
                        .with_hint("check the signs and values of the parameters in the delay"),
                    );
                }
            }
            let track = match road.track.as_ref().map(|t| t.name.as_str()) {
                None | Some("left") => Track::Left,
                Some("right") => Track::Right,
                Some(other) => {
                    let t = road.track.as_ref().map_or(road.name.span, |t| t.span);
                    self.error(
                        Diagnostic::new(t, format!("unknown track `{other}`"))
                            .with_label("expected `left` or `right`")
                            .with_hint("write `track = left` or `track = right`"),
                    );
                    Track::Left
                }
            };
            out.push(RoadInfo {
                name: road.name.name.clone(),
                description: road.description.clone(),
                delay: road.delay.clone(),
                track,
            });
        }
        out
    }

    fn resolve_place(&mut self, ident: &Ident) -> Option<Place> {
        if ident.name == GROUND {
            return Some(Place {
                name: GROUND.into(),
                kinematics: Kinematics::default(),
            });
        }
        let Some((place, _)) = self.places.get(&ident.name).cloned() else {
            let hint = did_you_mean(
                &ident.name,
                self.places
                    .keys()
                    .map(String::as_str)
                    .chain([GROUND])
                    .collect::<Vec<_>>(),
            )
            .unwrap_or_else(|| "an end is a body, a DOF, a point, a road or `ground`".into());
            self.error(
                Diagnostic::new(ident.span, format!("unknown place `{}`", ident.name))
                    .with_label("not a body, DOF, point, road or `ground`")
                    .with_hint(hint),
            );
            return None;
        };
        let kinematics = match place {
            PlaceRef::Road(r) => Kinematics {
                dofs: vec![],
                road: Some(r),
            },
            PlaceRef::Body(b) => Kinematics {
                dofs: vec![(self.bodies[b].dofs[0], Poly::one())],
                road: None,
            },
            PlaceRef::Rotation(_) => {
                self.error(
                    Diagnostic::new(ident.span, format!("`{}` is a rotation; an element needs a point", ident.name))
                        .with_hint("declare `point NAME on BODY x = ... y = ...` and connect the element to it"),
                );
                return None;
            }
            PlaceRef::Point(k) => k,
        };
        Some(Place {
            name: ident.name.clone(),
            kinematics,
        })
    }

    fn ends(
        &mut self,
        from: &Ident,
        to: &Ident,
        what: &str,
        whole: crate::lang::span::Span,
    ) -> Option<(Place, Place)> {
        let a = self.resolve_place(from);
        let b = self.resolve_place(to);
        let (a, b) = (a?, b?);
        if from.name == to.name || (a.kinematics == b.kinematics && !a.kinematics.is_fixed()) {
            self.error(
                Diagnostic::new(
                    from.span.join(to.span),
                    format!("this {what} joins `{}` to itself", from.name),
                )
                .with_label("both ends are the same place")
                .with_hint("connect it between two different places"),
            );
            return None;
        }
        if a.kinematics.is_fixed() && b.kinematics.is_fixed() {
            self.error(
                Diagnostic::new(
                    whole,
                    format!(
                        "this {what} connects no body: `{}` and `{}` do not move with any DOF",
                        from.name, to.name
                    ),
                )
                .with_hint("one end must be a body or a point on one"),
            );
            return None;
        }
        Some((a, b))
    }

    fn elements(&mut self) -> Vec<ElementInfo> {
        let mut out = Vec::new();
        let mut names: HashMap<String, crate::lang::span::Span> = HashMap::new();
        for e in &self.ir.elements {
            let role = match e.kind {
                ElementKind::Spring => Role::Stiffness,
                ElementKind::Damper => Role::Damping,
                ElementKind::Inerter => Role::Inertance,
            };
            let coefficient = self.use_parameter(&e.coefficient, role, e.kind.dimension());
            if let Some(first) = names.get(&e.name.name) {
                self.error(
                    Diagnostic::new(
                        e.name.span,
                        format!("element name `{}` is used twice", e.name.name),
                    )
                    .with_note(*first, "first used")
                    .with_hint(format!(
                        "name one explicitly: `{} NAME = {} A -- B`",
                        e.kind.keyword(),
                        e.coefficient.name
                    )),
                );
            } else {
                names.insert(e.name.name.clone(), e.name.span);
            }
            let Some((from, to)) = self.ends(&e.from, &e.to, e.kind.keyword(), e.span) else {
                continue;
            };
            if e.kind == ElementKind::Inerter
                && (from.kinematics.road.is_some() || to.kinematics.road.is_some())
            {
                self.error(
                    Diagnostic::new(e.span, "an inerter to a road input needs the road's acceleration, which qov does not take as an input")
                        .with_hint("connect the inerter between two bodies or to `ground`"),
                );
                continue;
            }
            if let Some(coefficient) = coefficient {
                out.push(ElementInfo {
                    kind: e.kind,
                    name: e.name.name.clone(),
                    coefficient,
                    from,
                    to,
                    description: e.description.clone(),
                });
            }
        }
        for a in &self.ir.actuators {
            if let Some(first) = names.get(&a.name.name) {
                self.error(
                    Diagnostic::new(
                        a.name.span,
                        format!(
                            "the name `{}` is already used by an element or actuator",
                            a.name.name
                        ),
                    )
                    .with_note(*first, "first used")
                    .with_hint("give the actuator its own name"),
                );
            } else {
                names.insert(a.name.name.clone(), a.name.span);
            }
        }
        out
    }

    fn actuators(&mut self) -> Vec<ActuatorInfo> {
        let mut out = Vec::new();
        for a in &self.ir.actuators {
            if let Some((upper, lower)) = self.ends(&a.upper, &a.lower, "actuator", a.span) {
                out.push(ActuatorInfo {
                    name: a.name.name.clone(),
                    upper,
                    lower,
                    description: a.description.clone(),
                });
            }
        }
        out
    }

    fn outputs(&mut self, elements: &[ElementInfo], actuators: &[ActuatorInfo]) -> Vec<OutputInfo> {
        let mut out = Vec::new();
        let mut names: HashMap<String, crate::lang::span::Span> = HashMap::new();
        for b in &self.ir.bodies {
            names.insert(b.heave.name.clone(), b.heave.span);
            if let BodyKind::Rigid { pitch, roll } = &b.kind {
                for r in [pitch, roll].into_iter().flatten() {
                    names.insert(r.dof.name.clone(), r.dof.span);
                }
            }
        }
        for o in &self.ir.outputs {
            if let Some(first) = names.get(&o.name.name) {
                self.error(
                    Diagnostic::new(
                        o.name.span,
                        format!("output name `{}` is already taken", o.name.name),
                    )
                    .with_note(*first, "taken by")
                    .with_hint(
                        "every DOF is an output under its own name; give this output another name",
                    ),
                );
                continue;
            }
            names.insert(o.name.name.clone(), o.name.span);
            let measure = match &o.kind {
                OutputKind::Displacement(p) => {
                    self.resolve_output_place(p).map(Measure::Displacement)
                }
                OutputKind::Velocity(p) => self.resolve_output_place(p).map(Measure::Velocity),
                OutputKind::Acceleration(p) => {
                    match self.resolve_output_place(p) {
                        Some(place) if place.kinematics.road.is_some() => {
                            self.error(
                            Diagnostic::new(p.span, format!("`{}` is a road: its acceleration is not an input of the model", p.name))
                                .with_hint("measure the acceleration of a body or a point"),
                        );
                            None
                        }
                        other => other.map(Measure::Acceleration),
                    }
                }
                OutputKind::Deflection(a, b) => {
                    let pa = self.resolve_output_place(a);
                    let pb = self.resolve_output_place(b);
                    pa.zip(pb).map(|(a, b)| Measure::Deflection(a, b))
                }
                OutputKind::Force(e) => {
                    if let Some(i) = elements.iter().position(|x| x.name == e.name) {
                        Some(Measure::ElementForce(i))
                    } else if let Some(i) = actuators.iter().position(|x| x.name == e.name) {
                        Some(Measure::ActuatorForce(i))
                    } else {
                        let known: Vec<&str> = self
                            .ir
                            .elements
                            .iter()
                            .map(|x| x.name.name.as_str())
                            .chain(self.ir.actuators.iter().map(|x| x.name.name.as_str()))
                            .collect();
                        let declared = known.contains(&e.name.as_str());
                        if !declared {
                            let hint = did_you_mean(&e.name, known.iter().copied())
                                .unwrap_or_else(|| "`force` takes the name of a spring, damper, inerter or actuator".into());
                            self.error(
                                Diagnostic::new(e.span, format!("unknown element `{}`", e.name))
                                    .with_label("not a declared element or actuator")
                                    .with_hint(hint),
                            );
                        }
                        None
                    }
                }
            };
            if let Some(measure) = measure {
                out.push(OutputInfo {
                    name: o.name.name.clone(),
                    description: o.description.clone(),
                    measure,
                });
            }
        }
        out
    }

    fn resolve_output_place(&mut self, ident: &Ident) -> Option<Place> {
        if let Some((PlaceRef::Rotation(j), _)) = self.places.get(&ident.name).cloned() {
            return Some(Place {
                name: ident.name.clone(),
                kinematics: Kinematics {
                    dofs: vec![(j, Poly::one())],
                    road: None,
                },
            });
        }
        self.resolve_place(ident)
    }

    /// Bodies touched by no element, and bodies with no spring path to ground or a road.
    fn connectivity(&mut self, elements: &[ElementInfo], actuators: &[ActuatorInfo]) {
        let n = self.bodies.len();
        let body_of = |j: usize, dofs: &[Dof]| dofs[j].body;
        let mut touched = vec![false; n];
        // Union-find over bodies plus one anchor node (index n) for ground and roads.
        let mut parent: Vec<usize> = (0..=n).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let nodes = |place: &Place, dofs: &[Dof]| -> Vec<usize> {
            if place.kinematics.is_fixed() {
                vec![n]
            } else {
                place
                    .kinematics
                    .dofs
                    .iter()
                    .map(|(j, _)| body_of(*j, dofs))
                    .collect()
            }
        };
        for e in elements {
            let a = nodes(&e.from, &self.dofs);
            let b = nodes(&e.to, &self.dofs);
            for &x in a.iter().chain(&b) {
                if x < n {
                    touched[x] = true;
                }
            }
            if e.kind == ElementKind::Spring {
                let (ra, rb) = (find(&mut parent, a[0]), find(&mut parent, b[0]));
                parent[ra] = rb;
            }
        }
        for a in actuators {
            for x in nodes(&a.upper, &self.dofs)
                .into_iter()
                .chain(nodes(&a.lower, &self.dofs))
            {
                if x < n {
                    touched[x] = true;
                }
            }
        }
        for (b, body) in self.ir.bodies.iter().enumerate() {
            if !touched[b] {
                self.error(
                    Diagnostic::new(
                        body.name.span,
                        format!("body `{}` is connected to nothing", body.name.name),
                    )
                    .with_label("no element or actuator has an end on it")
                    .with_hint(format!(
                        "add e.g. `spring K {} -- ground` or remove the body",
                        body.name.name
                    )),
                );
            } else if find(&mut parent, b) != find(&mut parent, n) {
                self.error(
                    Diagnostic::new(
                        body.name.span,
                        format!(
                            "body `{}` (DOF `{}`) has no spring path to ground or a road input: it is free to drift, and A would be singular",
                            body.name.name, body.heave.name
                        ),
                    )
                    .with_label("free rigid-body mode")
                    .with_hint(format!("add a spring from `{}` (or a body it is sprung to) to another body, a road or `ground`", body.name.name)),
                );
            }
        }
    }

    /// Checks each parameter's default value against the role the model uses it in.
    fn check_values(&mut self) {
        for (i, p) in self.ir.parameters.iter().enumerate() {
            if let Err(why) = self.roles[i].check(&p.name.name, p.value) {
                let fix = match self.roles[i] {
                    Role::Damping => "give a value of 0 or more",
                    _ => "give a positive value",
                };
                let mut d = Diagnostic::new(p.value_span, why)
                    .with_label("invalid value")
                    .with_hint(fix);
                if let Some(used) = &self.role_spans[i] {
                    d = d.with_note(used.span, "used");
                }
                self.error(d);
            }
        }
    }

    /// A DOF that the stiffness matrix does not restrain (e.g. a pitch with all springs at the centre of mass).
    fn free_modes(&self, model: &Model) -> Result<(), Vec<Diagnostic>> {
        let values = model.default_values();
        let dense = dense::assemble(model, &values);
        let eig = nalgebra::SymmetricEigen::new(dense.stiffness.clone());
        let scale = dense.stiffness.amax().max(f64::MIN_POSITIVE);
        let mut errors = Vec::new();
        for (k, lambda) in eig.eigenvalues.iter().enumerate() {
            if *lambda <= 1e-9 * scale {
                let v = eig.eigenvectors.column(k);
                let j = v.iamax();
                let dof = &model.dofs[j];
                let body = &self.ir.bodies[dof.body];
                errors.push(
                    Diagnostic::new(
                        body.name.span,
                        format!(
                            "DOF `{}` of body `{}` has no restoring stiffness: the springs give it none, so it is free and A would be singular",
                            dof.name, body.name.name
                        ),
                    )
                    .with_label("free mode")
                    .with_hint("attach springs at points with different lever arms so that every DOF is restrained"),
                );
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }
}
