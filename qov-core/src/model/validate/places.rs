//! The places: bodies with their DOFs, points on them, and road channels on their tracks.

use super::*;

impl<'a> Validator<'a> {
    pub(super) fn bodies(&mut self) {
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

    pub(super) fn points(&mut self) {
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
                node: None,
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

    pub(super) fn roads(&mut self) -> Vec<RoadInfo> {
        let mut out = Vec::new();
        for (r, road) in self.ir.roads.iter().enumerate() {
            self.add_place(&road.name, PlaceRef::Road(r), "road");
            if let Some(delay) = &road.delay {
                self.delay(delay);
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
}
