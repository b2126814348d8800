//! Elements and actuators: their coefficients, unique names and ends.

use super::*;

impl<'a> Validator<'a> {
    pub(super) fn elements(&mut self) -> Vec<ElementInfo> {
        let mut out = Vec::new();
        let mut names: HashMap<String, crate::lang::span::Span> = HashMap::new();
        for e in &self.ir.elements {
            let coefficient = self.element_coefficient(e);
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
                        e.coefficient.to_text()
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

    pub(super) fn actuators(&mut self) -> Vec<ActuatorInfo> {
        let mut out = Vec::new();
        for a in &self.ir.actuators {
            if let Some((upper, lower)) = self.ends(&a.upper, &a.lower, "actuator", a.span) {
                if let Some(end) = [(&upper, &a.upper), (&lower, &a.lower)]
                    .into_iter()
                    .find_map(|(p, i)| p.kinematics.node.map(|_| i))
                {
                    self.error(
                        Diagnostic::new(end.span, format!("actuator `{}` ends on node `{}`", a.name.name, end.name))
                            .with_label("a node has no mass for the force to act on")
                            .with_hint("attach the actuator to a body or a point on one; put the node's elements between them"),
                    );
                    continue;
                }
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
}
