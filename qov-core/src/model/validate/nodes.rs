//! Nodes: massless points where elements in series meet. What meets at a node fixes how the equations
//! treat it (an inerter: a second-order coordinate; dampers and springs: one first-order state; springs
//! alone: eliminated), and a node that nothing fixes is an error at its declaration.

use super::*;

/// The element kinds meeting at one node, counted by their ends.
#[derive(Default, Clone, Copy)]
struct Ends {
    springs: usize,
    dampers: usize,
    inerters: usize,
}

impl Ends {
    fn total(self) -> usize {
        self.springs + self.dampers + self.inerters
    }
}

impl<'a> Validator<'a> {
    /// Declares every node as a place.
    pub(super) fn nodes(&mut self) {
        for (i, node) in self.ir.nodes.iter().enumerate() {
            self.add_place(&node.name, PlaceRef::Node(i), "node");
        }
    }

    /// Each node's order from the elements meeting at it; an error for every node nothing fixes.
    pub(super) fn node_orders(&mut self, elements: &[ElementInfo]) -> Vec<NodeInfo> {
        let ir = self.ir;
        let mut ends = vec![Ends::default(); ir.nodes.len()];
        let mut first: Vec<Option<&str>> = vec![None; ir.nodes.len()];
        for e in elements {
            for place in [&e.from, &e.to] {
                if let Some(i) = place.kinematics.node {
                    let count = &mut ends[i];
                    match e.kind {
                        ElementKind::Spring => count.springs += 1,
                        ElementKind::Damper => count.dampers += 1,
                        ElementKind::Inerter => count.inerters += 1,
                    }
                    first[i].get_or_insert(e.name.as_str());
                }
            }
        }
        let mut out = Vec::new();
        for (i, node) in ir.nodes.iter().enumerate() {
            let n = &node.name.name;
            let count = ends[i];
            let problem = match (count.total(), count.springs, count.dampers, count.inerters) {
                (0, ..) => Some((
                    format!("node `{n}` is connected to nothing"),
                    "no element has an end on it".to_string(),
                    format!("a node joins elements in series: e.g. `spring k1 body -- {n}` and `damper c1 {n} -- wheel`; or remove it"),
                )),
                (1, ..) => {
                    let e = first[i].unwrap_or_default();
                    Some((
                        format!("node `{n}` is held by one element only (`{e}`): nothing fixes it"),
                        "fixed by nothing".to_string(),
                        format!("connect a second element to `{n}`, in series with `{e}`, or end `{e}` on a body directly"),
                    ))
                }
                (_, 0, 0, _) => Some((
                    format!("node `{n}` is joined only by inerters: nothing fixes its velocity"),
                    "inerters alone".to_string(),
                    "inerters b1 and b2 in series are one inerter of b1*b2/(b1 + b2): write that instead, or add a damper or spring at the node".to_string(),
                )),
                (_, 0, _, 0) => Some((
                    format!("node `{n}` is joined only by dampers: nothing fixes its position"),
                    "dampers alone".to_string(),
                    "dampers c1 and c2 in series are one damper of c1*c2/(c1 + c2): write that instead, or add a spring at the node".to_string(),
                )),
                _ => None,
            };
            if let Some((message, label, hint)) = problem {
                self.error(
                    Diagnostic::new(node.name.span, message)
                        .with_label(label)
                        .with_hint(hint),
                );
                continue;
            }
            let order = if count.inerters > 0 {
                NodeOrder::Inertial {
                    sprung: count.springs > 0,
                }
            } else if count.dampers > 0 {
                NodeOrder::Viscous
            } else {
                NodeOrder::Elastic
            };
            out.push(NodeInfo {
                name: n.clone(),
                description: node.description.clone(),
                order,
            });
        }
        if self.errors.is_empty() {
            self.node_groups(elements, &out);
        }
        out
    }

    /// Nodes of one order joined to each other by the element that gives them that order (dampers
    /// between viscous nodes, springs between elastic ones, inerters between inertial ones) need one
    /// such element to somewhere else, or the group's matrix (C, K or M over it) is singular.
    fn node_groups(&mut self, elements: &[ElementInfo], nodes: &[NodeInfo]) {
        let order_of = |p: &Place| {
            p.kinematics
                .node
                .map(|i| std::mem::discriminant(&nodes[i].order))
        };
        for (kind, what) in [
            (ElementKind::Damper, "dampers"),
            (ElementKind::Spring, "springs"),
            (ElementKind::Inerter, "inerters"),
        ] {
            let mut parent: Vec<usize> = (0..nodes.len()).collect();
            fn find(p: &mut [usize], mut i: usize) -> usize {
                while p[i] != i {
                    p[i] = p[p[i]];
                    i = p[i];
                }
                i
            }
            let wanted = |i: usize| match kind {
                ElementKind::Damper => nodes[i].order == NodeOrder::Viscous,
                ElementKind::Spring => nodes[i].order == NodeOrder::Elastic,
                ElementKind::Inerter => matches!(nodes[i].order, NodeOrder::Inertial { .. }),
            };
            let of_kind = || elements.iter().filter(|e| e.kind == kind);
            for e in of_kind() {
                if let (Some(a), Some(b)) = (e.from.kinematics.node, e.to.kinematics.node)
                    && wanted(a)
                    && wanted(b)
                    && order_of(&e.from) == order_of(&e.to)
                {
                    let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                    parent[ra] = rb;
                }
            }
            let mut held = vec![false; nodes.len()];
            for e in of_kind() {
                for (here, there) in [(&e.from, &e.to), (&e.to, &e.from)] {
                    if let Some(a) = here.kinematics.node
                        && wanted(a)
                        && !there.kinematics.node.is_some_and(wanted)
                    {
                        let r = find(&mut parent, a);
                        held[r] = true;
                    }
                }
            }
            let mut reported = vec![false; nodes.len()];
            for i in (0..nodes.len()).filter(|&i| wanted(i)) {
                let r = find(&mut parent, i);
                if held[r] || reported[r] {
                    continue;
                }
                reported[r] = true;
                let group: Vec<String> = (0..nodes.len())
                    .filter(|&j| wanted(j) && find(&mut parent, j) == r)
                    .map(|j| format!("`{}`", nodes[j].name))
                    .collect();
                let node = &self.ir.nodes[i];
                self.error(
                    Diagnostic::new(
                        node.name.span,
                        format!(
                            "nodes {} are joined by {what} to each other only: nothing outside them fixes them",
                            group.join(", ")
                        ),
                    )
                    .with_label("fixed by nothing")
                    .with_hint(format!(
                        "end one of the {what} at these nodes on a body, a road or `ground`"
                    )),
                );
            }
        }
    }
}
