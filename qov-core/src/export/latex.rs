//! The model as LaTeX: Newton's equations of motion and the symbolic state-space matrices (amsmath).

use crate::assembly::{SymMatrix, SymbolicSystem};
use crate::model::ir::ElementKind;
use crate::model::{Kinematics, Model, Place, StateKind};
use crate::symbolic::{Notation, Poly, SymExpr};
use std::fmt::Write as _;

/// A name in LaTeX, one-to-one: the first letter, the rest as its subscript (`ksp` -> `k_{sp}`), an
/// underscore written `\_` (`k_sp` -> `k_{\_sp}`, `_k` -> `\_k`), so that two names never render alike.
pub fn latex_name(name: &str) -> String {
    latex_signal(name, 0)
}

/// A name with `dots` dots over its letter (0: the displacement, 1: the velocity, 2: the acceleration).
fn latex_signal(name: &str, dots: usize) -> String {
    let rest = name.trim_start_matches('_');
    let mut out = "\\_".repeat(name.len() - rest.len());
    let mut chars = rest.chars();
    let Some(first) = chars.next() else {
        return out;
    };
    let tail: String = chars.collect();
    match dots {
        0 => out.push(first),
        1 => out.push_str(&format!("\\dot{{{first}}}")),
        _ => out.push_str(&format!("\\ddot{{{first}}}")),
    }
    if !tail.is_empty() {
        out.push_str(&format!("_{{{}}}", tail.replace('_', "\\_")));
    }
    out
}

/// Escapes text for a LaTeX comment line: every line break and control character becomes a space.
fn comment(text: &str) -> String {
    super::one_line(text)
}

/// How the equations name things: parameters and actuators, and DOFs and roads with their dots.
struct Symbols<'a> {
    name: &'a dyn Fn(&str) -> String,
    signal: &'a dyn Fn(&str, usize) -> String,
}

impl Symbols<'_> {
    fn poly(&self, p: &Poly) -> String {
        SymExpr::from_poly(p.clone()).render(Notation::Latex, self.name)
    }

    /// A place's displacement (or derivative) over DOF and road names: `z_{b} + a t_{h}`.
    fn place(&self, model: &Model, k: &Kinematics, dots: usize) -> String {
        let mut parts: Vec<(bool, String)> = Vec::new();
        for (j, c) in &k.dofs {
            let sym = (self.signal)(&model.dofs[*j].name, dots);
            let negative = c.leading_negative();
            let c = if negative { c.neg() } else { c.clone() };
            let coefficient = if c.is_one() {
                String::new()
            } else if c.len() > 1 {
                format!("({})", self.poly(&c))
            } else {
                format!("{} ", self.poly(&c))
            };
            parts.push((negative, format!("{coefficient}{sym}")));
        }
        if let Some(r) = k.road {
            parts.push((false, (self.signal)(&model.roads[r].name, dots)));
        }
        if let Some(i) = k.node {
            parts.push((false, (self.signal)(&model.nodes[i].name, dots)));
        }
        signed_sum(&parts).unwrap_or_else(|| "0".into())
    }

    /// The relative motion `a - b` of an element's ends, dropping a fixed ground end.
    fn relative(&self, model: &Model, a: &Place, b: &Place, dots: usize) -> String {
        let ground = |p: &Place| p.kinematics.is_fixed() && p.kinematics.road.is_none();
        let wrap = |s: String| if s.contains(' ') { format!("({s})") } else { s };
        let ta = self.place(model, &a.kinematics, dots);
        let tb = self.place(model, &b.kinematics, dots);
        if ground(b) {
            wrap(ta)
        } else if ground(a) {
            format!("(-{})", wrap(tb))
        } else {
            format!("({ta} - {})", wrap(tb))
        }
    }

    /// Newton's second law of DOF `i`: its mass times its acceleration, then every element's and
    /// actuator's force on it.
    fn equation(&self, model: &Model, i: usize) -> String {
        let nd = model.dof_count();
        // A node has no mass: the forces on it balance.
        let lhs = match model.dofs.get(i) {
            Some(dof) => format!(
                "{} {}",
                (self.name)(&model.parameters[dof.inertia].name),
                (self.signal)(&dof.name, 2)
            ),
            None => "0".to_string(),
        };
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
            // Force on DOF i: -d * coeff * (from - to), the DOF's own end first.
            let (first, second, factor) = if d.leading_negative() {
                (&e.to, &e.from, d.neg())
            } else {
                (&e.from, &e.to, d)
            };
            let dots = match e.kind {
                ElementKind::Spring => 0,
                ElementKind::Damper => 1,
                ElementKind::Inerter => 2,
            };
            let coeff = match e.coefficient.parameter {
                Some(p) => (self.name)(&model.parameters[p].name),
                // A derived parameter keeps its name; an expression is written out.
                None if e.coefficient.factor_text() == e.coefficient.text
                    && e.coefficient
                        .text
                        .starts_with(|c: char| c.is_alphabetic() || c == '_') =>
                {
                    (self.name)(&e.coefficient.text)
                }
                None => format!(
                    "\\left({}\\right)",
                    e.coefficient.expr.render(Notation::Latex, self.name)
                ),
            };
            let lever = if factor.is_one() {
                String::new()
            } else if factor.len() > 1 {
                format!("({}) ", self.poly(&factor))
            } else {
                format!("{} ", self.poly(&factor))
            };
            let rel = self.relative(model, first, second, dots);
            terms.push((true, format!("{lever}{coeff}{rel}")));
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
            let name = (self.name)(&act.name);
            let t = if g.is_one() {
                name
            } else if g.len() > 1 {
                format!("({}) {name}", self.poly(&g))
            } else {
                format!("{} {name}", self.poly(&g))
            };
            terms.push((negative, t));
        }
        format!(
            "{lhs} = {}",
            signed_sum(&terms).unwrap_or_else(|| "0".into())
        )
    }
}

/// `a + b - c` of signed terms (a leading minus written `-a`); `None` if there are none.
fn signed_sum(parts: &[(bool, String)]) -> Option<String> {
    let mut s = String::new();
    for (i, (neg, t)) in parts.iter().enumerate() {
        match (i, neg) {
            (0, false) => s.push_str(t),
            (0, true) => s.push_str(&format!("-{t}")),
            (_, false) => s.push_str(&format!(" + {t}")),
            (_, true) => s.push_str(&format!(" - {t}")),
        }
    }
    (!s.is_empty()).then_some(s)
}

/// Newton's equation of every DOF in LaTeX, its names written by [`latex_name`].
fn equations(model: &Model) -> Vec<String> {
    let symbols = Symbols {
        name: &latex_name,
        signal: &latex_signal,
    };
    (0..model.coordinate_count())
        .map(|i| symbols.equation(model, i))
        .collect()
}

/// Small matrices as a `bmatrix`; wide ones (more columns than amsmath's default of 10) as a list of nonzeros.
fn latex_matrix(out: &mut String, symbol: &str, m: &SymMatrix) {
    if m.cols() == 0 || m.rows() == 0 {
        let _ = writeln!(out, "\\[ {symbol} \\text{{ is empty}} \\]");
        return;
    }
    if m.cols() <= 10 {
        let _ = writeln!(out, "\\[\n  {symbol} = \\begin{{bmatrix}}");
        for r in 0..m.rows() {
            let cells: Vec<String> = (0..m.cols())
                .map(|c| m.get(r, c).render(Notation::Latex, &latex_name))
                .collect();
            let end = if r + 1 == m.rows() { "" } else { " \\\\" };
            let _ = writeln!(out, "    {}{end}", cells.join(" & "));
        }
        let _ = writeln!(out, "  \\end{{bmatrix}}\n\\]");
        return;
    }
    let entries: Vec<String> = m
        .nonzeros()
        .map(|(r, c, e)| {
            format!(
                "{symbol}_{{{},{}}} &= {}",
                r + 1,
                c + 1,
                e.render(Notation::Latex, &latex_name)
            )
        })
        .collect();
    let _ = writeln!(out, "\\begin{{align*}}");
    let lines: Vec<String> = entries
        .chunks(3)
        .map(|chunk| format!("  {}", chunk.join(" & ")))
        .collect();
    let _ = writeln!(out, "{}", lines.join(" \\\\\n"));
    let _ = writeln!(out, "\\end{{align*}}");
    let _ = writeln!(out, "All other entries of ${symbol}$ are zero.");
}

/// Newton's equations and the symbolic A, Bu, Bw (and Bw_rate when road velocities enter) as a LaTeX
/// document fragment; `source` (where the model came from) goes into its header comment.
pub fn latex(model: &Model, system: &SymbolicSystem, source: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "% qov show --format latex: {} ({})",
        model.name,
        comment(source)
    );
    if let Some(d) = &model.description {
        let _ = writeln!(out, "% {}", comment(d));
    }
    let _ = writeln!(out, "% A document fragment; needs \\usepackage{{amsmath}}.");
    let _ = writeln!(out, "\\paragraph{{Equations of motion.}}");
    let _ = writeln!(out, "\\begin{{align}}");
    let lines: Vec<String> = equations(model)
        .iter()
        .map(|e| format!("  {}", e.replacen(" = ", " &= ", 1)))
        .collect();
    let _ = writeln!(out, "{}", lines.join(" \\\\\n"));
    let _ = writeln!(out, "\\end{{align}}");

    let states: Vec<String> = model
        .state_layout()
        .into_iter()
        .map(|s| match s {
            StateKind::Displacement(c) => latex_signal(model.coordinate_name(c), 0),
            StateKind::Velocity(c) => latex_signal(model.coordinate_name(c), 1),
        })
        .collect();
    let controls: Vec<String> = model
        .actuators
        .iter()
        .map(|a| latex_name(&a.name))
        .collect();
    let roads: Vec<String> = model.roads.iter().map(|r| latex_name(&r.name)).collect();
    let _ = writeln!(out, "\\paragraph{{State space.}}");
    // An empty input vector is said in words rather than written `()`.
    let vector = |symbol: &str, entries: &[String], none: &str| {
        if entries.is_empty() {
            format!("no ${symbol}$ ({none})")
        } else {
            format!("${symbol} = ({})^{{T}}$", entries.join(", "))
        }
    };
    let _ = writeln!(
        out,
        "$\\dot{{x}} = A x + B_{{u}} u + B_{{w}} w$ with $x = ({})^{{T}}$, {}, {}.",
        states.join(", "),
        vector("u", &controls, "the model has no actuator"),
        vector("w", &roads, "the model has no road")
    );
    latex_matrix(&mut out, "A", &system.a);
    latex_matrix(&mut out, "B_{u}", &system.bu);
    latex_matrix(&mut out, "B_{w}", &system.bw);
    if system.bw_rate.nonzero_count() > 0 {
        let _ = writeln!(out, "The road velocity $\\dot{{w}}$ enters through");
        latex_matrix(&mut out, "B_{\\dot{w}}", &system.bw_rate);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::latex_symbol;

    #[test]
    fn names_render_one_to_one() {
        assert_eq!(latex_name("ksp"), "k_{sp}");
        assert_eq!(latex_name("k_sp"), "k_{\\_sp}");
        assert_eq!(latex_name("_k"), "\\_k");
        assert_eq!(latex_name("k"), "k");
        assert_eq!(latex_name("k_"), "k_{\\_}");
        assert_eq!(latex_signal("z1", 1), "\\dot{z}_{1}");
        assert_eq!(latex_signal("zsp", 2), "\\ddot{z}_{sp}");
        let names = [
            "ksp", "k_sp", "ks_p", "_ksp", "__ksp", "k_s_p", "k__sp", "ksp_", "k", "_k", "k_",
        ];
        let rendered: std::collections::HashSet<String> =
            names.iter().map(|n| latex_name(n)).collect();
        assert_eq!(rendered.len(), names.len(), "{rendered:?}");
        assert!(
            rendered
                .iter()
                .all(|r| !r.contains("__") && !r.contains("_{}")),
            "{rendered:?}"
        );
    }

    /// The DOF symbols of the equations of `qov show` (an underscore dropped), for comparison.
    fn old_signal(name: &str, dots: usize) -> String {
        let symbol = latex_symbol(name);
        let (head, tail) = symbol.split_at(symbol.chars().next().map_or(0, char::len_utf8));
        match dots {
            0 => symbol.clone(),
            1 => format!("\\dot{{{head}}}{tail}"),
            _ => format!("\\ddot{{{head}}}{tail}"),
        }
    }

    #[test]
    fn the_equations_are_those_of_the_assembly_with_other_names() {
        // With the assembly's own symbols, the equations written here are its equations to the byte.
        for text in [
            include_str!("../../../models/quarter-2dof.qov"),
            include_str!("../../../models/quarter-7dof.qov"),
            include_str!("../../../models/full-car.qov"),
            include_str!("../../../models/half-car.qov"),
            include_str!("../../../tests/models/twin-tyre.qov"),
            include_str!("../../../tests/models/motion-ratio.qov"),
        ] {
            let model = crate::load("m.qov", text).unwrap();
            let system = crate::assembly::assemble(&model).unwrap();
            let old = Symbols {
                name: &latex_symbol,
                signal: &old_signal,
            };
            for (i, e) in system.equations.iter().enumerate() {
                assert_eq!(old.equation(&model, i), e.latex, "{}", model.name);
            }
        }
    }

    #[test]
    fn names_that_differ_only_by_underscores_stay_apart() {
        let text = "model m\nparam m = 10 kg\nparam ksp = 1000 N/m\nparam k_sp = 2000 N/m\n\
                    param _k = 100 N/m\nmass a dof = z mass = m\nroad zr\nspring ksp a -- zr\n\
                    spring k_sp a -- ground\nspring _k a -- ground\n";
        let model = crate::load("m.qov", text).unwrap();
        let system = crate::assembly::assemble(&model).unwrap();
        let tex = latex(&model, &system, "m.qov");
        assert!(tex.contains("-k_{sp}(z - z_{r})"), "{tex}");
        assert!(tex.contains("k_{\\_sp}z"), "{tex}");
        assert!(tex.contains("\\_kz"), "{tex}");
        assert!(!tex.contains("__{"), "{tex}");
        assert!(
            tex.contains("no $u$ (the model has no actuator), $w = (z_{r})^{T}$."),
            "{tex}"
        );
        // The matrices too: A's acceleration row sums the three.
        assert!(
            tex.contains("-\\frac{\\_k + k_{\\_sp} + k_{sp}}{m}"),
            "{tex}"
        );
    }

    #[test]
    fn a_description_cannot_end_its_comment() {
        let text = "model m \"one\rtwo\\nthree\u{2028}four\"\nparam m = 10 kg\nparam k = 1000 N/m\n\
                    mass a dof = z mass = m\nspring k a -- ground\n";
        let model = crate::load("m.qov", text).unwrap();
        let system = crate::assembly::assemble(&model).unwrap();
        let tex = latex(&model, &system, "m.qov\r\\input{x}");
        for line in tex.split(['\n', '\r', '\u{2028}']) {
            assert!(
                line.starts_with('%')
                    || line.starts_with('\\')
                    || line.starts_with(' ')
                    || line.starts_with('$')
                    || line.starts_with('A')
                    || line.is_empty(),
                "live line {line:?} in\n{tex}"
            );
        }
        assert!(
            tex.lines()
                .filter(|l| l.contains("\\input"))
                .all(|l| l.starts_with('%')),
            "{tex}"
        );
    }
}
