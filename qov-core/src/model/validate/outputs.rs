//! Outputs: unique names and the places, elements or actuators they measure.

use super::*;

impl<'a> Validator<'a> {
    pub(super) fn outputs(
        &mut self,
        elements: &[ElementInfo],
        actuators: &[ActuatorInfo],
    ) -> Vec<OutputInfo> {
        let mut out = Vec::new();
        // Each name taken so far, where, and by what.
        let mut names: HashMap<String, (crate::lang::span::Span, &str)> = HashMap::new();
        for b in &self.ir.bodies {
            names.insert(b.heave.name.clone(), (b.heave.span, "DOF"));
            if let BodyKind::Rigid { pitch, roll } = &b.kind {
                for r in [pitch, roll].into_iter().flatten() {
                    names.insert(r.dof.name.clone(), (r.dof.span, "DOF"));
                }
            }
        }
        for o in &self.ir.outputs {
            if let Some(&(first, by)) = names.get(&o.name.name) {
                self.error(
                    Diagnostic::new(
                        o.name.span,
                        format!("output name `{}` is already taken", o.name.name),
                    )
                    .with_note(first, format!("taken by the {by} declared"))
                    .with_hint(if by == "DOF" {
                        "every DOF is an output under its own name; give this output another name"
                    } else {
                        "each output needs its own name; give this output another name"
                    }),
                );
                continue;
            }
            names.insert(o.name.name.clone(), (o.name.span, "output"));
            let args: Vec<&Ident> = match &o.kind {
                OutputKind::Displacement(p)
                | OutputKind::Velocity(p)
                | OutputKind::Acceleration(p) => vec![p],
                OutputKind::Deflection(a, b) => vec![a, b],
                OutputKind::Force(_) => vec![],
            };
            if let Some(node) = args
                .into_iter()
                .find(|i| matches!(self.places.get(&i.name), Some((PlaceRef::Node(_), _))))
            {
                self.error(
                    Diagnostic::new(node.span, format!("output `{}` measures the motion of node `{}`", o.name.name, node.name))
                        .with_label("a node's motion is not an output")
                        .with_hint("measure the force of an element at the node instead (`force(NAME)`): the element's coefficient times its ends' relative motion"),
                );
                continue;
            }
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

    pub(super) fn resolve_output_place(&mut self, ident: &Ident) -> Option<Place> {
        if let Some((PlaceRef::Rotation(j), _)) = self.places.get(&ident.name).cloned() {
            return Some(Place {
                name: ident.name.clone(),
                kinematics: Kinematics {
                    dofs: vec![(j, Poly::one())],
                    road: None,
                    node: None,
                },
            });
        }
        self.resolve_place(ident)
    }
}
