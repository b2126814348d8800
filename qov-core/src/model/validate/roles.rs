//! Roles: what a `role` line names, checked against the kind of thing each role may be given to.

use super::*;

impl<'a> Validator<'a> {
    /// Resolves every `role` line; `outputs` are the declared outputs (they follow the DOFs' own).
    pub(super) fn roles(
        &mut self,
        elements: &[ElementInfo],
        actuators: &[ActuatorInfo],
        outputs: &[OutputInfo],
    ) -> Roles {
        let mut roles = Roles::default();
        let mut seen: HashMap<(String, String), crate::lang::span::Span> = HashMap::new();
        for r in &self.ir.roles {
            let key = (r.kind.name.clone(), r.target.name.clone());
            if let Some(&first) = seen.get(&key) {
                self.error(
                    Diagnostic::new(
                        r.target.span,
                        format!(
                            "`{}` is given the role `{}` twice",
                            r.target.name, r.kind.name
                        ),
                    )
                    .with_note(first, "first given here")
                    .with_hint("keep one of the two lines"),
                );
                continue;
            }
            seen.insert(key, r.target.span);
            if r.kind.name != "travel"
                && let Some((_, at)) = r.limit
            {
                self.error(
                    Diagnostic::new(at, format!("a `{}` role takes no limit", r.kind.name))
                        .with_hint(
                            "only a travel role has a limit: `role travel fd limit = 25 mm`",
                        ),
                );
                continue;
            }
            match r.kind.name.as_str() {
                "tyre" => {
                    if let Some(e) = self.role_tyre(r, elements) {
                        roles.tyres.push(e);
                    }
                }
                "travel" => {
                    if let Some(t) = self.role_travel(r, actuators, outputs) {
                        roles.travel.push(t);
                    }
                }
                "comfort" => {
                    if let Some(j) = self.role_comfort(r) {
                        roles.comfort.push(j);
                    }
                }
                _ => match actuators.iter().position(|a| a.name == r.target.name) {
                    Some(a) => roles.suspension.push(a),
                    None => self.wrong_kind(r, "an actuator", actuators.iter().map(|a| &a.name)),
                },
            }
        }
        roles.tyres.sort_unstable();
        roles.suspension.sort_unstable();
        roles
    }

    fn role_tyre(&mut self, r: &ir::RoleDecl, elements: &[ElementInfo]) -> Option<usize> {
        let springs = elements
            .iter()
            .filter(|e| e.kind == ElementKind::Spring)
            .map(|e| &e.name);
        let Some(i) = elements.iter().position(|e| e.name == r.target.name) else {
            self.wrong_kind(r, "a spring to a road", springs);
            return None;
        };
        let e = &elements[i];
        if e.kind != ElementKind::Spring {
            self.error(
                Diagnostic::new(
                    r.target.span,
                    format!("`{}` is a {}; a tyre is a spring", e.name, e.kind.keyword()),
                )
                .with_label("not a spring")
                .with_hint(
                    "give the role to the tyre's spring; a damper beside it between the same places is taken as the tyre's damping",
                ),
            );
            return None;
        }
        let on_road = |a: &Place, b: &Place| {
            b.kinematics.road.is_some() && !a.kinematics.is_fixed() && a.kinematics.node.is_none()
        };
        if !(on_road(&e.from, &e.to) || on_road(&e.to, &e.from)) {
            self.error(
                Diagnostic::new(
                    r.target.span,
                    format!(
                        "spring `{}` ({} -- {}) does not join a body to a road; a tyre does",
                        e.name, e.from.name, e.to.name
                    ),
                )
                .with_label("not a spring to a road")
                .with_hint(
                    "a tyre is a spring with one end on a `road` and the other on a body or point",
                ),
            );
            return None;
        }
        Some(i)
    }

    fn role_travel(
        &mut self,
        r: &ir::RoleDecl,
        actuators: &[ActuatorInfo],
        outputs: &[OutputInfo],
    ) -> Option<Travel> {
        let Some((limit, _)) = r.limit else {
            self.error(
                Diagnostic::new(
                    r.target.span,
                    format!("the travel role of `{}` needs its limit", r.target.name),
                )
                .with_hint(format!(
                    "write `role travel {} limit = 25 mm`",
                    r.target.name
                )),
            );
            return None;
        };
        if let Some(a) = actuators.iter().position(|a| a.name == r.target.name) {
            return Some(Travel {
                name: r.target.name.clone(),
                of: TravelOf::Actuator(a),
                limit,
            });
        }
        if let Some(o) = outputs.iter().position(|o| o.name == r.target.name) {
            if !matches!(outputs[o].measure, Measure::Deflection(..)) {
                self.error(
                    Diagnostic::new(
                        r.target.span,
                        format!("output `{}` is not a deflection", r.target.name),
                    )
                    .with_label("not a deflection")
                    .with_hint(
                        "a travel limit applies to an actuator's stroke or to an output `deflection(A, B)`",
                    ),
                );
                return None;
            }
            return Some(Travel {
                name: r.target.name.clone(),
                of: TravelOf::Output(self.dofs.len() + o),
                limit,
            });
        }
        let candidates = actuators.iter().map(|a| &a.name).chain(
            outputs
                .iter()
                .filter(|o| matches!(o.measure, Measure::Deflection(..)))
                .map(|o| &o.name),
        );
        self.wrong_kind(r, "an actuator or a deflection output", candidates);
        None
    }

    fn role_comfort(&mut self, r: &ir::RoleDecl) -> Option<usize> {
        let what = match self.places.get(&r.target.name).map(|(p, _)| p.clone()) {
            Some(PlaceRef::Body(b)) => return Some(self.bodies[b].dofs[0]),
            Some(PlaceRef::Rotation(_)) => "a rotation (pitch or roll)",
            Some(PlaceRef::Point(_)) => "a point",
            Some(PlaceRef::Node(_)) => "a node",
            Some(PlaceRef::Road(_)) => "a road",
            None => {
                let bodies: Vec<String> = self.bodies.iter().map(|b| b.name.clone()).collect();
                self.wrong_kind(r, "a body or its vertical DOF", bodies.iter());
                return None;
            }
        };
        self.error(
            Diagnostic::new(
                r.target.span,
                format!("`{}` is {what}; a comfort point is a body's vertical DOF", r.target.name),
            )
            .with_label("not a body")
            .with_hint("ISO 2631 weighs a vertical acceleration: name a body (a seat, a head) or its heave DOF"),
        );
        None
    }

    /// The error for a role whose name is not of the kind it needs: what the name is, if anything.
    fn wrong_kind<'n>(
        &mut self,
        r: &ir::RoleDecl,
        needs: &str,
        candidates: impl Iterator<Item = &'n String>,
    ) {
        let name = &r.target.name;
        let is = if self.places.contains_key(name) {
            Some("a place")
        } else if self.ir.elements.iter().any(|e| &e.name.name == name) {
            Some("an element")
        } else if self.ir.actuators.iter().any(|a| &a.name.name == name) {
            Some("an actuator")
        } else if self.ir.outputs.iter().any(|o| &o.name.name == name) {
            Some("an output")
        } else if self.params.contains_key(name.as_str()) {
            Some("a parameter")
        } else {
            None
        };
        let candidates: Vec<String> = candidates.cloned().collect();
        let message = match is {
            Some(is) => format!("`{name}` is {is}; the `{}` role needs {needs}", r.kind.name),
            None => format!(
                "unknown name `{name}`: the `{}` role needs {needs}",
                r.kind.name
            ),
        };
        let hint = did_you_mean(name, candidates.iter().map(String::as_str)).unwrap_or_else(|| {
            if candidates.is_empty() {
                format!("the model has no {needs}")
            } else {
                format!("the candidates are: {}", candidates.join(", "))
            }
        });
        self.error(
            Diagnostic::new(r.target.span, message)
                .with_label(format!("not {needs}"))
                .with_hint(hint),
        );
    }
}
