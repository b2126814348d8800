//! An Octave/MATLAB script that builds `A, B, C, D` and `sys = ss(...)` with named states, inputs and
//! outputs.
//!
//! Property names: MATLAB's `ss` takes `'StateName'`, `'InputName'`, `'OutputName'` and `'Name'`. Octave's
//! control package (3.x) matches property names case-insensitively and accepts those same long names
//! beside its short ones (`stname`/`statename` in `@ss/__set__.m`, `inname`/`inputname` and
//! `outname`/`outputname` in `@lti/set.m`), so one call runs in both without branching.

use super::{Dense, Export, aligned_rows, comment_block, number, script_header};
use nalgebra::DMatrix;
use std::fmt::Write as _;

/// The Octave/MATLAB script.
pub fn octave(e: &Export<'_>) -> String {
    let dense = Dense::new(e);
    let mut out = String::new();
    let tool = [
        "Runs in GNU Octave with the control package (`pkg install -forge control`) and in MATLAB with the",
        "Control System Toolbox. Numbers are written to read back to the same doubles, bit for bit.",
    ];
    out.push_str(&comment_block(&script_header(e, &dense, &tool), "%"));
    out.push('\n');
    out.push_str("if exist('OCTAVE_VERSION', 'builtin')\n  pkg load control\nend\n\n");
    dense.write_body(&mut out, matrix, names);
    out.push('\n');
    let inputs = if dense.inputs.is_empty() {
        ""
    } else {
        " 'InputName', input_names,"
    };
    let _ = writeln!(
        out,
        "sys = ss(A, B, C, D, 'StateName', state_names,{inputs} 'OutputName', output_names, 'Name', '{}');",
        e.model.name.replace('\'', "''")
    );
    out
}

/// `NAME = [ ... ];` with one row a line, columns aligned, each row commented with its signal's name.
fn matrix(out: &mut String, name: &str, m: &DMatrix<f64>, row_names: &[String]) {
    let Some(rows) = aligned_rows(m, row_names, number) else {
        let _ = writeln!(out, "{name} = zeros({}, {});\n", m.nrows(), m.ncols());
        return;
    };
    let _ = writeln!(out, "{name} = [");
    for (line, label) in rows {
        let _ = writeln!(out, "  {line};  % {label}");
    }
    out.push_str("];\n\n");
}

/// `NAME = {'a', 'b'};` (names are identifiers; quotes are doubled all the same).
fn names(out: &mut String, variable: &str, names: &[String]) {
    let quoted: Vec<String> = names
        .iter()
        .map(|n| format!("'{}'", n.replace('\'', "''")))
        .collect();
    let _ = writeln!(out, "{variable} = {{{}}};", quoted.join(", "));
}
