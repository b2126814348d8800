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
                    "bodies, DOFs, points, nodes and roads share one namespace: give each its own name",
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
            .unwrap_or_else(|| {
                "an end is a body, a DOF, a point, a node, a road or `ground`".into()
            });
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
                node: None,
            },
            PlaceRef::Body(b) => Kinematics {
                dofs: vec![(self.bodies[b].dofs[0], Poly::one())],
                road: None,
                node: None,
            },
            PlaceRef::Rotation(_) => {
                self.error(
                    Diagnostic::new(ident.span, format!("`{}` is a rotation; an element needs a point", ident.name))
                        .with_hint("declare `point NAME on BODY x = ... y = ...` and connect the element to it"),
                );
                return None;
            }
            PlaceRef::Point(k) => k,
            PlaceRef::Node(i) => Kinematics {
                dofs: vec![],
                road: None,
                node: Some(i),
            },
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

/// The name of the time column of every time series (`qov sim`'s CSV).
pub const TIME_COLUMN: &str = "time";

impl Validator<'_> {
    /// The names qov generates for signals (a DOF's velocity state `z_dot` and acceleration `z_ddot`,
    /// a road's rate `zr_dot`, the time column `time`) may not be a declared DOF's, road's, actuator's
    /// or output's: the state space, the exports and the time series would hold two signals of one name.
    pub(super) fn signal_names(&mut self) {
        let ir = self.ir;
        let mut dofs: Vec<&Ident> = Vec::new();
        for b in &ir.bodies {
            dofs.push(&b.heave);
            if let BodyKind::Rigid { pitch, roll } = &b.kind {
                dofs.extend([pitch, roll].into_iter().flatten().map(|r| &r.dof));
            }
        }
        // Generated name -> what it is, and the declaration it is made from.
        let mut generated: HashMap<String, (String, &Ident)> = HashMap::new();
        for d in &dofs {
            for (suffix, what) in [("_dot", "velocity state"), ("_ddot", "acceleration")] {
                generated
                    .entry(format!("{}{suffix}", d.name))
                    .or_insert_with(|| (format!("the {what} of DOF `{}`", d.name), d));
            }
        }
        for n in &ir.nodes {
            for (suffix, what) in [("_dot", "velocity"), ("_ddot", "acceleration")] {
                generated
                    .entry(format!("{}{suffix}", n.name.name))
                    .or_insert_with(|| (format!("the {what} of node `{}`", n.name.name), &n.name));
            }
        }
        for r in &ir.roads {
            generated
                .entry(format!("{}_dot", r.name.name))
                .or_insert_with(|| (format!("the rate input of road `{}`", r.name.name), &r.name));
        }
        let declared = dofs
            .iter()
            .map(|d| (*d, "DOF"))
            .chain(ir.nodes.iter().map(|n| (&n.name, "node")))
            .chain(ir.roads.iter().map(|r| (&r.name, "road")))
            .chain(ir.actuators.iter().map(|a| (&a.name, "actuator")))
            .chain(ir.outputs.iter().map(|o| (&o.name, "output")));
        let mut errors = Vec::new();
        for (ident, kind) in declared {
            if ident.name == TIME_COLUMN {
                errors.push(
                    Diagnostic::new(
                        ident.span,
                        format!(
                            "`{TIME_COLUMN}` is the name of the time column of every time series"
                        ),
                    )
                    .with_label(format!(
                        "this {kind} would be a second `{TIME_COLUMN}` column"
                    ))
                    .with_hint(format!(
                        "name the {kind} something else, e.g. `{kind}_{TIME_COLUMN}`"
                    )),
                );
            } else if let Some((what, origin)) = generated.get(&ident.name) {
                errors.push(
                    Diagnostic::new(
                        ident.span,
                        format!("the name `{}` is already {what}", ident.name),
                    )
                    .with_label(format!("this {kind} would share it"))
                    .with_note(origin.span, "the generated name is made from the declaration")
                    .with_hint(format!(
                        "the state space, the exports and the time series name signals `NAME_dot` and `NAME_ddot`: \
                         give this {kind} a name without that ending, or rename `{}`",
                        origin.name
                    )),
                );
            }
        }
        for e in errors {
            self.error(e);
        }
    }
}

#[cfg(test)]
mod tests {
    const BASE: &str = "model m\nparam m = 10 kg\nparam k = 1000 N/m\nmass a dof = z mass = m\n\
                        road zr\nspring k a -- zr\nactuator f a -- ground\n";

    /// The rendered errors of `BASE` with `extra` appended, and their (line, column, message).
    fn errors(extra: &str) -> (String, Vec<(usize, usize, String)>) {
        let d = crate::load("m.qov", &format!("{BASE}{extra}")).unwrap_err();
        (d.render(), d.positions())
    }

    #[test]
    fn a_declared_name_that_is_a_generated_signal_name_is_a_spanned_error() {
        // A DOF `z_dot` beside a DOF `z` (line 8, column 14).
        let (text, at) = errors("mass b dof = z_dot mass = m\nspring kb = k b -- a\n");
        assert_eq!(at.len(), 1, "{text}");
        assert_eq!((at[0].0, at[0].1), (8, 14), "{text}");
        assert!(
            at[0]
                .2
                .contains("`z_dot` is already the velocity state of DOF `z`"),
            "{text}"
        );
        assert!(
            text.contains("m.qov:8:14") && text.contains("^^^^^") && text.contains("hint:"),
            "{text}"
        );
        assert!(
            text.contains("m.qov:4:14"),
            "the note points at DOF `z`: {text}"
        );
        // A DOF `z_ddot`, outputs `time` and `zr_dot`, an actuator `z_dot`.
        let (text, at) = errors("mass b dof = z_ddot mass = m\nspring kb = k b -- a\n");
        assert!(at[0].2.contains("acceleration of DOF `z`"), "{text}");
        let (text, at) = errors("output time = displacement(a)\n");
        assert_eq!((at[0].0, at[0].1), (8, 8), "{text}");
        assert!(at[0].2.contains("time column"), "{text}");
        let (text, at) = errors("output zr_dot = velocity(a)\n");
        assert!(at[0].2.contains("rate input of road `zr`"), "{text}");
        let (text, at) = errors("actuator z_dot a -- ground\n");
        assert!(at.iter().any(|e| e.2.contains("`z_dot`")), "{text}");
        // Names that merely look alike are fine.
        assert!(
            crate::load(
                "m.qov",
                &format!("{BASE}output z_vel = velocity(a)\noutput times = displacement(a)\n")
            )
            .is_ok()
        );
    }
}
