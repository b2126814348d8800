//! A Python script for python-control (0.10 or later): numpy arrays `A, B, C, D` and
//! `sys = control.ss(A, B, C, D, states=[...], inputs=[...], outputs=[...], name=...)`.

use super::{Dense, Export, aligned_rows, comment_block, number, script_header};
use nalgebra::DMatrix;
use std::fmt::Write as _;

/// The python-control script.
pub fn python(e: &Export<'_>) -> String {
    let dense = Dense::new(e);
    let mut out = String::new();
    let tool = [
        "Needs python-control 0.10 or later and numpy (`pip install control numpy`). Numbers are written to",
        "read back to the same floats, bit for bit. Run it to print the system.",
    ];
    out.push_str(&comment_block(&script_header(e, &dense, &tool), "#"));
    out.push_str("\nimport control\nimport numpy as np\n\n");
    dense.write_body(&mut out, matrix, names);
    let _ = writeln!(
        out,
        "\nsys = control.ss(\n    A, B, C, D,\n    states=state_names, inputs=input_names, outputs=output_names,\n    name={},\n)",
        string(&e.model.name)
    );
    out.push_str("\nif __name__ == \"__main__\":\n    print(sys)\n");
    out
}

/// A Python number literal.
fn literal(value: f64) -> String {
    if value.is_finite() {
        number(value)
    } else {
        format!("float(\"{}\")", number(value).to_lowercase())
    }
}

/// A Python string literal (names are identifiers; escapes all the same).
fn string(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', "\\\\").replace('"', "\\\""))
}

/// `NAME = np.array([...], dtype=float)` with one row a line, columns aligned, each row commented.
fn matrix(out: &mut String, name: &str, m: &DMatrix<f64>, row_names: &[String]) {
    let Some(rows) = aligned_rows(m, row_names, literal) else {
        let _ = writeln!(out, "{name} = np.zeros(({}, {}))\n", m.nrows(), m.ncols());
        return;
    };
    let _ = writeln!(out, "{name} = np.array([");
    for (line, label) in rows {
        let _ = writeln!(out, "    [{line}],  # {label}");
    }
    out.push_str("], dtype=float)\n\n");
}

fn names(out: &mut String, variable: &str, names: &[String]) {
    let quoted: Vec<String> = names.iter().map(|n| string(n)).collect();
    let _ = writeln!(out, "{variable} = [{}]", quoted.join(", "));
}
