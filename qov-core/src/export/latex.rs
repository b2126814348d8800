//! The model as LaTeX: Newton's equations of motion and the symbolic state-space matrices (amsmath).

use crate::assembly::{SymMatrix, SymbolicSystem};
use crate::model::Model;
use crate::symbolic::latex_symbol;
use std::fmt::Write as _;

/// A state name in LaTeX: `z1` -> `z_{1}`, `z1_dot` -> `\dot{z}_{1}`.
fn latex_state(name: &str) -> String {
    match name.strip_suffix("_dot") {
        Some(base) => {
            let symbol = latex_symbol(base);
            let (head, tail) = symbol.split_at(symbol.chars().next().map_or(0, char::len_utf8));
            format!("\\dot{{{head}}}{tail}")
        }
        None => latex_symbol(name),
    }
}

/// Escapes text for a LaTeX comment line (only newlines matter there).
fn comment(text: &str) -> String {
    text.replace('\n', " ")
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
            let cells: Vec<String> = (0..m.cols()).map(|c| m.get(r, c).to_latex()).collect();
            let end = if r + 1 == m.rows() { "" } else { " \\\\" };
            let _ = writeln!(out, "    {}{end}", cells.join(" & "));
        }
        let _ = writeln!(out, "  \\end{{bmatrix}}\n\\]");
        return;
    }
    let entries: Vec<String> = m
        .nonzeros()
        .map(|(r, c, e)| format!("{symbol}_{{{},{}}} &= {}", r + 1, c + 1, e.to_latex()))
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
    let lines: Vec<String> = system
        .equations
        .iter()
        .map(|e| format!("  {}", e.latex.replacen(" = ", " &= ", 1)))
        .collect();
    let _ = writeln!(out, "{}", lines.join(" \\\\\n"));
    let _ = writeln!(out, "\\end{{align}}");

    let states: Vec<String> = system.states.iter().map(|s| latex_state(s)).collect();
    let controls: Vec<String> = system.controls.iter().map(|s| latex_symbol(s)).collect();
    let roads: Vec<String> = system.roads.iter().map(|s| latex_symbol(s)).collect();
    let _ = writeln!(out, "\\paragraph{{State space.}}");
    let _ = writeln!(
        out,
        "$\\dot{{x}} = A x + B_{{u}} u + B_{{w}} w$ with $x = ({})^{{T}}$, $u = ({})^{{T}}$, $w = ({})^{{T}}$.",
        states.join(", "),
        controls.join(", "),
        roads.join(", ")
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

    #[test]
    fn latex_state_names() {
        assert_eq!(latex_state("z1"), "z_{1}");
        assert_eq!(latex_state("z1_dot"), "\\dot{z}_{1}");
        assert_eq!(latex_state("zsp_dot"), "\\dot{z}_{sp}");
    }
}
