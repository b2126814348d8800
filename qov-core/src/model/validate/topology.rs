//! Topology: bodies connected to nothing, bodies with no spring path to ground or a road, and DOFs the
//! stiffness matrix does not restrain.

use super::*;

impl<'a> Validator<'a> {
    /// Bodies touched by no element, and bodies with no spring path to ground or a road.
    pub(super) fn connectivity(
        &mut self,
        elements: &[ElementInfo],
        actuators: &[ActuatorInfo],
        node_orders: &[NodeInfo],
    ) {
        let n = self.bodies.len();
        let body_of = |j: usize, dofs: &[Dof]| dofs[j].body;
        let mut touched = vec![false; n];
        // Union-find over bodies, one anchor (index n) for ground and roads, and the nodes (n + 1 + i).
        let mut parent: Vec<usize> = (0..=n + node_orders.len()).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let nodes = |place: &Place, dofs: &[Dof]| -> Vec<usize> {
            if let Some(i) = place.kinematics.node {
                vec![n + 1 + i]
            } else if place.kinematics.is_fixed() {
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
                    .with_hint(format!("add a spring from `{}` (or a body it is sprung to) to another body, a road or `ground`; a damper does not hold it, nor a node reached through one", body.name.name)),
                );
            }
        }
        for (i, node) in self.ir.nodes.iter().enumerate() {
            // An inertial node without springs has no displacement state: its velocity is what moves.
            let sprung = node_orders[i].order != NodeOrder::Inertial { sprung: false };
            if sprung && find(&mut parent, n + 1 + i) != find(&mut parent, n) {
                self.error(
                    Diagnostic::new(
                        node.name.span,
                        format!(
                            "node `{}` has no spring path to ground or a road input: it is free to drift, and A would be singular",
                            node.name.name
                        ),
                    )
                    .with_label("free to drift")
                    .with_hint(format!("join `{}` by springs (through bodies or other nodes) to ground or a road", node.name.name)),
                );
            }
        }
    }

    /// A DOF that the springs do not restrain (e.g. a pitch with all springs at the centre of mass).
    ///
    /// Structural, so independent of the stiffness values: K = sum over springs of k_e d_e d_e^T, d_e the
    /// spring's relative displacement per DOF (its ends' lever arms), and with every k_e > 0 (a stiffness
    /// must be positive) K is singular exactly when the d_e do not span the DOFs. So the check is on the
    /// unweighted S = sum d_e d_e^T, scaled to a unit diagonal (which makes it independent of each DOF's
    /// unit too): a DOF no spring moves has a zero diagonal, and a combination of DOFs no spring resists
    /// gives S an eigenvalue of (nearly) zero. A stiffness ratio of any size, in a file or through
    /// `--set`, passes alike.
    pub(super) fn free_modes(&self, model: &Model) -> Result<(), Vec<Diagnostic>> {
        let nd = model.dof_count();
        let values = model.default_values();
        let value = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
        // The coordinates with a displacement: the DOFs, and every node but an inertial one without
        // springs (whose displacement enters no force and is no state).
        let coordinates: Vec<usize> = (0..model.coordinate_count())
            .filter(|&c| {
                c < nd || model.nodes[c - nd].order != NodeOrder::Inertial { sprung: false }
            })
            .collect();
        let n = coordinates.len();
        let lever = |k: &Kinematics| {
            coordinates
                .iter()
                .map(|&c| k.coordinate(c, nd).evaluate(&value))
                .collect::<Vec<f64>>()
        };
        let mut errors = Vec::new();
        let at_dof = |j: usize| &self.ir.bodies[model.dofs[j].body];
        let mut s = nalgebra::DMatrix::<f64>::zeros(n, n);
        for e in model
            .elements
            .iter()
            .filter(|e| e.kind == ElementKind::Spring)
        {
            let (ga, gb) = (lever(&e.from.kinematics), lever(&e.to.kinematics));
            let d: Vec<f64> = ga.iter().zip(&gb).map(|(a, b)| a - b).collect();
            if let Some(j) = d.iter().position(|v| !v.is_finite()) {
                let j = coordinates[j];
                let body = at_dof(j);
                errors.push(
                    Diagnostic::new(
                        body.name.span,
                        format!(
                            "spring `{}` moves DOF `{}` of body `{}` by a lever arm that is not a finite number ({}) at the parameters' default values",
                            e.name, model.dofs[j].name, body.name.name, d[j]
                        ),
                    )
                    .with_label("lever arm out of range")
                    .with_hint("give the points on this body finite positions (an `x = ...` whose value is a number)"),
                );
                continue;
            }
            for i in 0..n {
                for j in 0..n {
                    s[(i, j)] += d[i] * d[j];
                }
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let free = |k: usize| {
            let c = coordinates[k];
            if c >= nd {
                let node = &self.ir.nodes[c - nd];
                return Diagnostic::new(
                    node.name.span,
                    format!(
                        "node `{}` has no restoring stiffness: the springs give it none, so it is free and A would be singular",
                        node.name.name
                    ),
                )
                .with_label("free mode")
                .with_hint("join the node by springs to places that are themselves restrained");
            }
            let dof = &model.dofs[c];
            let body = at_dof(c);
            Diagnostic::new(
                body.name.span,
                format!(
                    "DOF `{}` of body `{}` has no restoring stiffness: the springs give it none, so it is free and A would be singular",
                    dof.name, body.name.name
                ),
            )
            .with_label("free mode")
            .with_hint("attach springs at points with different lever arms so that every DOF is restrained")
        };
        // A DOF no spring moves.
        let moved: Vec<usize> = (0..n).filter(|&j| s[(j, j)] > 0.0).collect();
        errors.extend((0..n).filter(|j| !moved.contains(j)).map(free));
        // Combinations of the moved DOFs that no spring resists.
        let m = moved.len();
        let scale: Vec<f64> = moved.iter().map(|&j| s[(j, j)].sqrt()).collect();
        let scaled = nalgebra::DMatrix::from_fn(m, m, |a, b| {
            s[(moved[a], moved[b])] / (scale[a] * scale[b])
        });
        let bound = crate::freq::modal::iteration_bound(m);
        match nalgebra::SymmetricEigen::try_new(scaled, f64::EPSILON, bound) {
            Some(eig) => {
                for (k, lambda) in eig.eigenvalues.iter().enumerate() {
                    if *lambda <= FREE_MODE_TOLERANCE {
                        errors.push(free(moved[eig.eigenvectors.column(k).iamax()]));
                    }
                }
            }
            None if m > 0 => errors.push(
                Diagnostic::new(
                    free(moved[0]).span,
                    format!(
                        "the check that the springs restrain every DOF did not converge within {bound} iterations"
                    ),
                )
                .with_hint("check the points' positions (`x = ...`) on the bodies"),
            ),
            None => {}
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }
}

/// The smallest eigenvalue of the springs' geometry, scaled to a unit diagonal ([`Validator::free_modes`]),
/// that counts as restraining: at most this, a combination of DOFs is free. (Two springs on a body at
/// lever arms `a` and `a (1 + r)`, and nothing else, restrain its pitch by an eigenvalue near `r^2 / 8`:
/// this tolerance calls them free below a relative separation `r` of about 1e-5.)
const FREE_MODE_TOLERANCE: f64 = 1e-11;
