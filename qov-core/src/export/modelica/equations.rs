//! Rigid bodies in pitch and roll, and models with inerters, as an equation-based model: a `Real` per DOF
//! and per its velocity, `der()`, and Newton's second law of each DOF from the symbolic M, C and K.

use super::super::{Export, dof_units, output_unit};
use super::TRANSLATIONAL;
use super::header::{inputs, open, unit_attribute};
use super::names::{Names, class_name, describe, string};
use crate::assembly::SymbolicSystem;
use crate::model::ir::ElementKind;
use crate::model::{DofKind, Kinematics, Measure, Model};
use crate::symbolic::{Notation, SymExpr};
use std::fmt::Write as _;

/// `c1*v1 - c2*v2 + ...` over expressions and variable names; `0` when every coefficient is zero.
fn combination(terms: &[(SymExpr, String)], symbol: &dyn Fn(&str) -> String) -> String {
    let mut out = String::new();
    for (coefficient, variable) in terms.iter().filter(|(c, _)| !c.is_zero()) {
        let negative = coefficient.is_negative_leading();
        let magnitude = if negative {
            coefficient.neg()
        } else {
            coefficient.clone()
        };
        let term = if magnitude == SymExpr::one() {
            variable.clone()
        } else {
            let text = magnitude.render(Notation::Text, symbol);
            let text = if magnitude.numerator().len() > 1 && magnitude.denominator().is_one() {
                format!("({text})")
            } else {
                text
            };
            format!("{text}*{variable}")
        };
        match (out.is_empty(), negative) {
            (true, false) => out.push_str(&term),
            (true, true) => {
                out.push('-');
                out.push_str(&term);
            }
            (false, false) => {
                out.push_str(" + ");
                out.push_str(&term);
            }
            (false, true) => {
                out.push_str(" - ");
                out.push_str(&term);
            }
        }
    }
    if out.is_empty() { "0".into() } else { out }
}

/// The generalised forces on DOF `i` per unit of each actuator force, road displacement and road
/// velocity, straight from the model's kinematics with assembly's sign conventions (an actuator pushes
/// its lower end with +u; an element `A -- B` pushes A with -k (z_A - z_B)). They equal M times the velocity
/// rows of Bu, Bw and Bw_rate, without the common factors that exact products leave uncancelled.
struct Forces {
    actuators: Vec<SymExpr>,
    roads: Vec<SymExpr>,
    road_rates: Vec<SymExpr>,
}

/// The [`Forces`] on DOF `i`.
fn forces(model: &Model, i: usize) -> Forces {
    let actuators = model
        .actuators
        .iter()
        .map(|a| {
            let g = a
                .lower
                .kinematics
                .coefficient(i)
                .sub(&a.upper.kinematics.coefficient(i));
            SymExpr::from_poly(g)
        })
        .collect();
    let mut roads = vec![SymExpr::zero(); model.roads.len()];
    let mut road_rates = vec![SymExpr::zero(); model.roads.len()];
    for e in &model.elements {
        let target = match e.kind {
            ElementKind::Spring => &mut roads,
            ElementKind::Damper => &mut road_rates,
            ElementKind::Inerter => continue,
        };
        let d = e
            .from
            .kinematics
            .coefficient(i)
            .sub(&e.to.kinematics.coefficient(i));
        let k = e.coefficient.expr.mul_poly(&d);
        if let Some(r) = e.from.kinematics.road {
            target[r] = target[r].add(&k.neg());
        }
        if let Some(r) = e.to.kinematics.road {
            target[r] = target[r].add(&k);
        }
    }
    Forces {
        actuators,
        roads,
        road_rates,
    }
}

/// The Modelica variables of the equations: per DOF its displacement, velocity and acceleration, and the
/// inputs.
struct Variables {
    positions: Vec<String>,
    velocities: Vec<String>,
    accelerations: Vec<String>,
    controls: Vec<String>,
    roads: Vec<String>,
}

impl Variables {
    /// The terms of a place's position (order 0), velocity (1) or acceleration (2).
    fn place(&self, k: &Kinematics, order: usize) -> Vec<(SymExpr, String)> {
        let mut terms: Vec<(SymExpr, String)> = k
            .dofs
            .iter()
            .map(|(j, c)| {
                let variable = match order {
                    0 => self.positions[*j].clone(),
                    1 => self.velocities[*j].clone(),
                    _ => self.accelerations[*j].clone(),
                };
                (SymExpr::from_poly(c.clone()), variable)
            })
            .collect();
        if let Some(r) = k.road {
            let w = &self.roads[r];
            let variable = match order {
                0 => w.clone(),
                1 => format!("der({w})"),
                _ => format!("der(der({w}))"),
            };
            terms.push((SymExpr::one(), variable));
        }
        terms
    }
}

/// `a - b` over terms, like terms merged so that `deflection(p, q)` on one body reads `(a + b)*theta`.
fn minus(a: Vec<(SymExpr, String)>, b: Vec<(SymExpr, String)>) -> Vec<(SymExpr, String)> {
    let mut terms: Vec<(SymExpr, String)> = Vec::new();
    let negated = b.into_iter().map(|(c, v)| (c.neg(), v));
    for (c, v) in a.into_iter().chain(negated) {
        match terms.iter_mut().find(|(_, w)| *w == v) {
            Some((sum, _)) => *sum = sum.add(&c),
            None => terms.push((c, v)),
        }
    }
    terms
}

/// Why the model is written as equations, for the header.
fn form(model: &Model) -> Vec<String> {
    let rigid = model.dofs.iter().any(|d| d.kind != DofKind::Heave);
    let mut form: Vec<String> =
        vec!["An equation-based model, not a network of components:".into()];
    if rigid {
        form.push("its rigid bodies pitch or roll, and an element at a lever arm moves with e.g. zb + a*theta,".into());
        form.push(format!(
            "which no 1-D flange of {TRANSLATIONAL} carries, so the model cannot be drawn"
        ));
        form.push("with its components alone.".into());
    } else {
        form.push(format!(
            "it has inerters, which {TRANSLATIONAL} has no component for."
        ));
    }
    form.push("It is written as equations instead: one Real per DOF and one per its velocity, with der(),".into());
    form.push(
        "and Newton's second law of each DOF: qov's symbolic M, C, K and the input forces.".into(),
    );
    form
}

/// Whether output `i` is DOF `i`'s displacement (qov names the first outputs after the DOFs).
fn dof_is_output(model: &Model, i: usize) -> bool {
    model
        .outputs
        .get(i)
        .is_some_and(|o| o.name == model.dofs[i].name)
}

/// The equation-based Modelica model.
pub(super) fn equations(e: &Export<'_>, names: &mut Names) -> String {
    let model = e.model;
    let mut out = String::new();
    open(&mut out, e, &form(model), names);
    let (controls, roads) = inputs(&mut out, model, names);

    // The DOFs' displacements are the first outputs (qov names them after the DOFs) and the states.
    let n = model.dof_count();
    let positions: Vec<String> = model.dofs.iter().map(|d| names.claim(&d.name)).collect();
    let others: Vec<(usize, String)> = model
        .outputs
        .iter()
        .enumerate()
        .filter(|(i, _)| !(*i < n && dof_is_output(model, *i)))
        .map(|(i, o)| (i, names.claim(&o.name)))
        .collect();
    let velocities: Vec<String> = model
        .dofs
        .iter()
        .map(|d| names.claim(&format!("{}_dot", d.name)))
        .collect();
    let names: &Names = names;
    let symbol = |s: &str| names.parameter(s);

    declare_outputs(&mut out, model, &positions, &others);
    declare_states(&mut out, model, &positions, &velocities);
    let accelerations: Vec<String> = velocities.iter().map(|v| format!("der({v})")).collect();
    let variables = Variables {
        positions,
        velocities,
        accelerations,
        controls,
        roads,
    };
    out.push_str("equation\n");
    newton(&mut out, model, e.system, &variables, &symbol);
    out.push_str("  // Outputs\n");
    output_equations(&mut out, model, &variables, &others, &symbol);
    let _ = writeln!(out, "end {};", class_name(model));
    out
}

/// Declares the outputs, the DOFs' displacements among them with their start values.
fn declare_outputs(
    out: &mut String,
    model: &Model,
    positions: &[String],
    others: &[(usize, String)],
) {
    let n = model.dof_count();
    out.push_str("\n  // Outputs. The first are the DOFs' displacements, the states of the equations below.\n");
    let mut k = 0;
    for (i, o) in model.outputs.iter().enumerate() {
        if i < n && dof_is_output(model, i) {
            let dof = &model.dofs[i];
            let (unit, _) = dof_units(dof.kind);
            let what = format!(
                "{} of {}",
                match dof.kind {
                    DofKind::Heave => "vertical displacement",
                    DofKind::Pitch => "pitch angle (nose up positive)",
                    DofKind::Roll => "roll angle (left side up positive)",
                },
                model.bodies[dof.body].name
            );
            let _ = writeln!(
                out,
                "  Modelica.Blocks.Interfaces.RealOutput {}(unit = \"{unit}\", start = 0, fixed = true) {};",
                positions[i],
                string(&what)
            );
        } else {
            let name = &others[k].1;
            k += 1;
            let _ = writeln!(
                out,
                "  Modelica.Blocks.Interfaces.RealOutput {name}(unit = \"{}\"){};",
                unit_attribute(&output_unit(model, &o.measure)),
                describe(o.description.as_deref())
            );
        }
    }
}

/// Declares the DOFs that are no output and every DOF's velocity.
fn declare_states(out: &mut String, model: &Model, positions: &[String], velocities: &[String]) {
    let n = model.dof_count();
    // A DOF that is not an output (never so for a validated model) still needs a variable.
    let hidden: Vec<usize> = (0..n).filter(|&i| !dof_is_output(model, i)).collect();
    if !hidden.is_empty() {
        out.push_str("\n  // DOFs\n");
        for &i in &hidden {
            let (unit, _) = dof_units(model.dofs[i].kind);
            let _ = writeln!(
                out,
                "  Real {}(unit = \"{unit}\", start = 0, fixed = true);",
                positions[i]
            );
        }
    }
    out.push_str("\n  // The DOFs' velocities\n");
    for (dof, v) in model.dofs.iter().zip(velocities) {
        let (_, rate) = dof_units(dof.kind);
        let ty = if dof.kind == DofKind::Heave {
            "SI.Velocity"
        } else {
            "SI.AngularVelocity"
        };
        let _ = writeln!(
            out,
            "  {ty} {v}(start = 0, fixed = true) {};",
            string(&format!("velocity of {} ({rate})", dof.name))
        );
    }
}

/// `der(q) = q_dot` and Newton's second law of each DOF: M q'' = -K q - C q' + the input forces.
fn newton(
    out: &mut String,
    model: &Model,
    system: &SymbolicSystem,
    v: &Variables,
    symbol: &dyn Fn(&str) -> String,
) {
    let n = model.dof_count();
    for (p, q) in v.positions.iter().zip(&v.velocities) {
        let _ = writeln!(out, "  der({p}) = {q};");
    }
    out.push_str("  // Newton's second law of each DOF, from the symbolic system: M q'' = -K q - C q' + forces of\n");
    out.push_str(
        "  // the actuators and the roads (the element-by-element form is in the header).\n",
    );
    for i in 0..n {
        let lhs: Vec<(SymExpr, String)> = (0..n)
            .map(|j| (system.mass.get(i, j).clone(), v.accelerations[j].clone()))
            .collect();
        let mut rhs: Vec<(SymExpr, String)> = Vec::new();
        for j in 0..n {
            rhs.push((system.stiffness.get(i, j).neg(), v.positions[j].clone()));
            rhs.push((system.damping.get(i, j).neg(), v.velocities[j].clone()));
        }
        let f = forces(model, i);
        for (g, u) in f.actuators.into_iter().zip(&v.controls) {
            rhs.push((g, u.clone()));
        }
        for ((g, h), w) in f.roads.into_iter().zip(f.road_rates).zip(&v.roads) {
            rhs.push((g, w.clone()));
            rhs.push((h, format!("der({w})")));
        }
        let _ = writeln!(
            out,
            "  {} = {};",
            combination(&lhs, symbol),
            combination(&rhs, symbol)
        );
    }
}

/// Each output that is not a DOF's displacement as an equation over the variables.
fn output_equations(
    out: &mut String,
    model: &Model,
    v: &Variables,
    others: &[(usize, String)],
    symbol: &dyn Fn(&str) -> String,
) {
    let n = model.dof_count();
    let mut k = 0;
    for (i, o) in model.outputs.iter().enumerate() {
        if i < n && dof_is_output(model, i) {
            continue;
        }
        let name = &others[k].1;
        k += 1;
        let value = match &o.measure {
            Measure::Displacement(p) => combination(&v.place(&p.kinematics, 0), symbol),
            Measure::Velocity(p) => combination(&v.place(&p.kinematics, 1), symbol),
            Measure::Acceleration(p) => combination(&v.place(&p.kinematics, 2), symbol),
            Measure::Deflection(p, q) => combination(
                &minus(v.place(&p.kinematics, 0), v.place(&q.kinematics, 0)),
                symbol,
            ),
            Measure::ElementForce(x) => {
                let el = &model.elements[*x];
                let order = match el.kind {
                    ElementKind::Spring => 0,
                    ElementKind::Damper => 1,
                    ElementKind::Inerter => 2,
                };
                let relative = combination(
                    &minus(
                        v.place(&el.to.kinematics, order),
                        v.place(&el.from.kinematics, order),
                    ),
                    symbol,
                );
                let coefficient = match el.coefficient.parameter {
                    Some(p) => symbol(&model.parameters[p].name),
                    None => format!("({})", el.coefficient.expr.render(Notation::Text, symbol)),
                };
                if relative.contains([' ', '-']) {
                    format!("{coefficient}*({relative})")
                } else {
                    format!("{coefficient}*{relative}")
                }
            }
            Measure::ActuatorForce(a) => v.controls[*a].clone(),
        };
        let _ = writeln!(out, "  {name} = {value};");
    }
}
