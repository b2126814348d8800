//! The namespace: declared parameters, the one namespace of bodies, DOFs, points and roads, and
//! resolving an element's or actuator's ends in it.

use super::*;

impl<'a> Validator<'a> {
    pub(super) fn parameters(&mut self) {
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

    pub(super) fn add_place(&mut self, ident: &Ident, place: PlaceRef, what: &str) {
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

    pub(super) fn resolve_place(&mut self, ident: &Ident) -> Option<Place> {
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

    pub(super) fn ends(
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
}
