//! Topology: bodies connected to nothing, bodies with no spring path to ground or a road, and DOFs the
//! stiffness matrix does not restrain.

use super::*;

impl<'a> Validator<'a> {
    /// Bodies touched by no element, and bodies with no spring path to ground or a road.
    pub(super) fn connectivity(&mut self, elements: &[ElementInfo], actuators: &[ActuatorInfo]) {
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

    /// A DOF that the stiffness matrix does not restrain (e.g. a pitch with all springs at the centre of mass).
    pub(super) fn free_modes(&self, model: &Model) -> Result<(), Vec<Diagnostic>> {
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
