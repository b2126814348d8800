//! Newton's second law of each DOF in readable form, element by element, as text and LaTeX.

use crate::assembly::NewtonEquation;
use crate::model::ir::ElementKind;
use crate::model::{Kinematics, Model, Place};
use crate::symbolic::{Poly, SymExpr, latex_symbol};

/// Time derivative order of a quantity in a printed equation.
#[derive(Clone, Copy)]
enum Order {
    Displacement,
    Velocity,
    Acceleration,
}

fn dof_symbol(name: &str, order: Order, latex: bool) -> String {
    if latex {
        let mut chars = name.chars();
        let first: String = chars.next().map(String::from).unwrap_or_default();
        let rest: String = chars.collect::<String>().replace('_', "");
        let base = match order {
            Order::Displacement => first,
            Order::Velocity => format!("\\dot{{{first}}}"),
            Order::Acceleration => format!("\\ddot{{{first}}}"),
        };
        if rest.is_empty() {
            base
        } else {
            format!("{base}_{{{rest}}}")
        }
    } else {
        match order {
            Order::Displacement => name.to_string(),
            Order::Velocity => format!("{name}'"),
            Order::Acceleration => format!("{name}''"),
        }
    }
}

fn poly_text(p: &Poly, latex: bool) -> String {
    let e = SymExpr::from_poly(p.clone());
    if latex { e.to_latex() } else { e.to_text() }
}

/// A place's displacement (or derivative) as an expression over DOF names: `zb + a*th`.
fn place_text(model: &Model, k: &Kinematics, order: Order, latex: bool) -> String {
    let mut parts: Vec<(bool, String)> = Vec::new();
    for (j, c) in &k.dofs {
        let sym = dof_symbol(&model.dofs[*j].name, order, latex);
        let negative = c.leading_negative();
        let c = if negative { c.neg() } else { c.clone() };
        let coefficient = if c.is_one() {
            String::new()
        } else if c.len() > 1 {
            format!("({})", poly_text(&c, latex))
        } else {
            format!("{}{}", poly_text(&c, latex), if latex { " " } else { "*" })
        };
        parts.push((negative, format!("{coefficient}{sym}")));
    }
    if let Some(r) = k.road {
        parts.push((false, dof_symbol(&model.roads[r].name, order, latex)));
    }
    if let Some(i) = k.node {
        parts.push((false, dof_symbol(&model.nodes[i].name, order, latex)));
    }
    let mut s = String::new();
    for (i, (neg, t)) in parts.iter().enumerate() {
        match (i, neg) {
            (0, false) => s.push_str(t),
            (0, true) => s.push_str(&format!("-{t}")),
            (_, false) => s.push_str(&format!(" + {t}")),
            (_, true) => s.push_str(&format!(" - {t}")),
        }
    }
    if s.is_empty() { "0".into() } else { s }
}

fn wrap(s: &str) -> String {
    if s.contains(' ') {
        format!("({s})")
    } else {
        s.to_string()
    }
}

/// The relative motion `a - b` of an element's ends, dropping a fixed ground end.
fn relative(model: &Model, a: &Place, b: &Place, order: Order, latex: bool) -> String {
    let ground = |p: &Place| p.kinematics.is_fixed() && p.kinematics.road.is_none();
    let ta = place_text(model, &a.kinematics, order, latex);
    let tb = place_text(model, &b.kinematics, order, latex);
    if ground(b) {
        wrap(&ta)
    } else if ground(a) {
        format!("(-{})", wrap(&tb))
    } else {
        format!("({} - {})", ta, wrap(&tb))
    }
}

/// Newton's equation of every DOF, `m1*z1'' = -k1*(z1 - z4) - c1*(z1' - z4')`, then the force balance
/// of every node, `0 = -k1*(top - zs) - c*(top' - zu')`.
pub fn newton_equations(model: &Model) -> Vec<NewtonEquation> {
    (0..model.coordinate_count())
        .map(|i| NewtonEquation {
            dof: model.coordinate_name(i).to_string(),
            text: equation(model, i, false),
            latex: equation(model, i, true),
        })
        .collect()
}

fn equation(model: &Model, i: usize, latex: bool) -> String {
    let nd = model.dof_count();
    let lhs = if i >= nd {
        // A node has no mass: the forces on it balance.
        "0".to_string()
    } else {
        dof_lhs(model, i, latex)
    };
    let terms = forces(model, i, latex);
    let mut rhs = String::new();
    for (k, (neg, t)) in terms.iter().enumerate() {
        match (k, neg) {
            (0, true) => rhs.push_str(&format!("-{t}")),
            (0, false) => rhs.push_str(t),
            (_, true) => rhs.push_str(&format!(" - {t}")),
            (_, false) => rhs.push_str(&format!(" + {t}")),
        }
    }
    if rhs.is_empty() {
        rhs.push('0');
    }
    format!("{lhs} = {rhs}")
}

fn dof_lhs(model: &Model, i: usize, latex: bool) -> String {
    let dof = &model.dofs[i];
    let inertia = &model.parameters[dof.inertia].name;
    if latex {
        format!(
            "{} {}",
            latex_symbol(inertia),
            dof_symbol(&dof.name, Order::Acceleration, true)
        )
    } else {
        format!(
            "{inertia}*{}",
            dof_symbol(&dof.name, Order::Acceleration, false)
        )
    }
}

/// Every element's and actuator's force on coordinate `i`, each with whether it is subtracted.
fn forces(model: &Model, i: usize, latex: bool) -> Vec<(bool, String)> {
    let nd = model.dof_count();
    let mut terms: Vec<(bool, String)> = Vec::new();
    for e in &model.elements {
        let d = e
            .from
            .kinematics
            .coordinate(i, nd)
            .sub(&e.to.kinematics.coordinate(i, nd));
        if d.is_zero() {
            continue;
        }
        // Force on DOF i: -d * coeff * (from - to). Orient so the DOF's own end comes first.
        let (first, second, factor) = if d.leading_negative() {
            (&e.to, &e.from, d.neg())
        } else {
            (&e.from, &e.to, d)
        };
        let order = match e.kind {
            ElementKind::Spring => Order::Displacement,
            ElementKind::Damper => Order::Velocity,
            ElementKind::Inerter => Order::Acceleration,
        };
        let coeff = match (e.coefficient.parameter, latex) {
            (Some(p), true) => latex_symbol(&model.parameters[p].name),
            (Some(p), false) => model.parameters[p].name.clone(),
            // A derived parameter keeps its name; an expression is written out.
            (None, true)
                if e.coefficient.factor_text() == e.coefficient.text
                    && e.coefficient
                        .text
                        .starts_with(|c: char| c.is_alphabetic() || c == '_') =>
            {
                latex_symbol(&e.coefficient.text)
            }
            (None, true) => format!("\\left({}\\right)", e.coefficient.expr.to_latex()),
            (None, false) => e.coefficient.factor_text(),
        };
        let lever = if factor.is_one() {
            String::new()
        } else {
            let t = poly_text(&factor, latex);
            let t = if factor.len() > 1 {
                format!("({t})")
            } else {
                t
            };
            if latex {
                format!("{t} ")
            } else {
                format!("{t}*")
            }
        };
        let rel = relative(model, first, second, order, latex);
        let sep = if latex { "" } else { "*" };
        terms.push((true, format!("{lever}{coeff}{sep}{rel}")));
    }
    for act in &model.actuators {
        let g = act
            .lower
            .kinematics
            .coordinate(i, nd)
            .sub(&act.upper.kinematics.coordinate(i, nd));
        if g.is_zero() {
            continue;
        }
        let negative = g.leading_negative();
        let g = if negative { g.neg() } else { g };
        let name = if latex {
            latex_symbol(&act.name)
        } else {
            act.name.clone()
        };
        let t = if g.is_one() {
            name
        } else {
            let p = poly_text(&g, latex);
            let p = if g.len() > 1 { format!("({p})") } else { p };
            format!("{p}{}{name}", if latex { " " } else { "*" })
        };
        terms.push((negative, t));
    }
    terms
}
