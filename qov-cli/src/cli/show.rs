//! `qov show MODEL`: parameters, DOFs and states, Newton's equations and the symbolic state space,
//! as text (the notation of the paper), JSON or LaTeX.

use super::error::CliError;
use super::load::{Loaded, Origin};
use super::table::{Align, TextTable, pad};
use qov::core::model::{Measure, Model, OutputInfo};
use qov::{SymMatrix, SymbolicSystem};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// How `show` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Readable text in the paper's `row: column = entry` notation.
    Text,
    /// One JSON object.
    Json,
    /// A LaTeX fragment (amsmath) with the equations of motion and the input and state matrices.
    Latex,
}

/// Renders a loaded model in the chosen format.
pub fn run(loaded: &Loaded, format: Format) -> Result<String, CliError> {
    Ok(match format {
        Format::Text => text(loaded),
        Format::Json => super::json::to_string(&json_value(loaded))?,
        Format::Latex => qov::core::export::latex(
            loaded.model(),
            loaded.symbolic(),
            &loaded.source().describe(),
        ),
    })
}

/// `x1`, `x2`, ... for the columns of A.
fn state_symbols(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("x{i}")).collect()
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Lays rows of cells out in columns, two spaces apart, the last column unpadded.
fn columns(rows: &[Vec<String>], indent: &str) -> String {
    let mut table = TextTable::new(indent).trimmed();
    for row in rows {
        table.row(row.iter().cloned());
    }
    table.render()
}

/// What an output measures, in the model language's words: `deflection(chassis, wheel)`.
pub fn measure_text(model: &Model, output: &OutputInfo) -> String {
    match &output.measure {
        Measure::Displacement(p) => format!("displacement({})", p.name),
        Measure::Velocity(p) => format!("velocity({})", p.name),
        Measure::Acceleration(p) => format!("acceleration({})", p.name),
        Measure::Deflection(p, q) => format!("deflection({}, {})", p.name, q.name),
        Measure::ElementForce(e) => format!("force({})", model.elements[*e].name),
        Measure::ActuatorForce(a) => format!("force({})", model.actuators[*a].name),
    }
}

/// The column names of the output block [C | Du | Dw | Dw_rate]: states, controls, roads, road rates.
fn output_columns(system: &SymbolicSystem) -> Vec<String> {
    let mut names: Vec<String> = system.states.clone();
    names.extend(system.controls.iter().cloned());
    names.extend(system.roads.iter().cloned());
    if system.dw_rate.nonzero_count() > 0 {
        names.extend(system.roads.iter().map(|r| format!("{r}'")));
    }
    names
}

/// The output rows `name: col = entry   col = entry`, C and D side by side, one line per output.
fn output_table(system: &SymbolicSystem) -> String {
    let names = output_columns(system);
    let mut blocks: Vec<&SymMatrix> = vec![&system.c, &system.du, &system.dw];
    if system.dw_rate.nonzero_count() > 0 {
        blocks.push(&system.dw_rate);
    }
    let width = system
        .outputs
        .iter()
        .map(|o| o.chars().count())
        .max()
        .unwrap_or(0)
        + 1;
    let mut out = String::new();
    for (r, output) in system.outputs.iter().enumerate() {
        let mut cells = Vec::new();
        let mut offset = 0;
        for block in &blocks {
            for c in 0..block.cols() {
                let e = block.get(r, c);
                if !e.is_zero() {
                    cells.push(format!("{} = {}", names[offset + c], e.to_text()));
                }
            }
            offset += block.cols();
        }
        if cells.is_empty() {
            cells.push("0".to_string());
        }
        let label = format!("{output}:");
        pad(&mut out, &label, width, Align::Left);
        let _ = writeln!(out, " {}", cells.join("   "));
    }
    out
}

/// Newton's equations and the symbolic A, Bu, Bw (Bw_rate), C and D of the text view.
fn equations_and_matrices(out: &mut String, system: &SymbolicSystem) {
    let ns = system.states.len();
    let _ = writeln!(out, "\nNewton's equations");
    for e in &system.equations {
        let _ = writeln!(out, "  {}", e.text);
    }

    let x = state_symbols(ns);
    let _ = writeln!(
        out,
        "\nA ({ns} x {ns}, {} nonzeros; columns x1..x{ns} as above)",
        system.a.nonzero_count()
    );
    out.push_str(&system.a.to_table(&x));
    let _ = writeln!(
        out,
        "\nBu ({ns} x {}, columns: {})",
        system.controls.len(),
        list(&system.controls)
    );
    out.push_str(&or_zero(system.bu.to_table(&system.controls)));
    let _ = writeln!(
        out,
        "\nBw ({ns} x {}, columns: {})",
        system.roads.len(),
        list(&system.roads)
    );
    out.push_str(&or_zero(system.bw.to_table(&system.roads)));
    if system.bw_rate.nonzero_count() > 0 {
        let rates: Vec<String> = system.roads.iter().map(|r| format!("{r}'")).collect();
        let _ = writeln!(
            out,
            "\nBw_rate ({ns} x {}, road velocity inputs, columns: {})",
            rates.len(),
            list(&rates)
        );
        out.push_str(&system.bw_rate.to_table(&rates));
    }
    let d_columns = output_columns(system).split_off(ns);
    let _ = writeln!(
        out,
        "\nC and D = [Du | Dw{}] ({} outputs; columns: the states by name, then {})",
        if system.dw_rate.nonzero_count() > 0 {
            " | Dw_rate"
        } else {
            ""
        },
        system.outputs.len(),
        list(&d_columns)
    );
    out.push_str(&output_table(system));
}

fn text(loaded: &Loaded) -> String {
    let (origin, model, system) = (loaded.source(), loaded.model(), loaded.symbolic());
    let ns = system.states.len();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {}",
        model.name,
        model.description.as_deref().unwrap_or("(no description)")
    );
    let _ = writeln!(out, "source: {}", origin.describe());
    let _ = writeln!(
        out,
        "{}, {}, {}, {}, {}",
        plural(model.dof_count(), "DOF", "DOF"),
        plural(ns, "state", "states"),
        plural(system.controls.len(), "control", "controls"),
        plural(system.roads.len(), "road", "roads"),
        plural(system.outputs.len(), "output", "outputs"),
    );

    let _ = writeln!(out, "\nParameters");
    let mut rows = vec![vec![
        "name".into(),
        "value".into(),
        "unit".into(),
        "role".into(),
        "description".into(),
    ]];
    for p in &model.parameters {
        rows.push(vec![
            p.name.clone(),
            p.value.to_string(),
            p.unit_text.clone(),
            role_name(p.role),
            p.description.clone().unwrap_or_default(),
        ]);
    }
    out.push_str(&columns(&rows, "  "));
    if !model.derived.is_empty() {
        let _ = writeln!(out, "\nDerived parameters (set their parameters instead)");
        let values = loaded.parameters().values();
        let mut rows = vec![vec![
            "name".into(),
            "value".into(),
            "unit".into(),
            "expression".into(),
            "description".into(),
        ]];
        for d in &model.derived {
            rows.push(vec![
                d.name.clone(),
                d.value.value(values).to_string(),
                d.unit_text.clone(),
                d.value.text.clone(),
                d.description.clone().unwrap_or_default(),
            ]);
        }
        out.push_str(&columns(&rows, "  "));
    }

    let _ = writeln!(
        out,
        "\nDegrees of freedom and states (x' = A x + Bu u + Bw w)"
    );
    let mut rows = vec![vec![
        "dof".into(),
        "body".into(),
        "motion".into(),
        "inertia".into(),
        "states".into(),
    ]];
    for (i, dof) in model.dofs.iter().enumerate() {
        let body = &model.bodies[dof.body];
        rows.push(vec![
            dof.name.clone(),
            body.name.clone(),
            json!(dof.kind).as_str().unwrap_or("").to_string(),
            model.parameters[dof.inertia].name.clone(),
            format!(
                "x{} = {}, x{} = {}",
                2 * i + 1,
                system.states[2 * i],
                2 * i + 2,
                system.states[2 * i + 1]
            ),
        ]);
    }
    out.push_str(&columns(&rows, "  "));

    let _ = writeln!(out, "\nInputs");
    let mut rows = Vec::new();
    for (i, a) in model.actuators.iter().enumerate() {
        rows.push(vec![
            format!("u{}", i + 1),
            a.name.clone(),
            "control force".into(),
            a.description.clone().unwrap_or_default(),
        ]);
    }
    for (i, r) in model.roads.iter().enumerate() {
        rows.push(vec![
            format!("w{}", i + 1),
            r.name.clone(),
            "road displacement".into(),
            r.description.clone().unwrap_or_default(),
        ]);
    }
    if rows.is_empty() {
        out.push_str("  (none)\n");
    }
    out.push_str(&columns(&rows, "  "));

    let _ = writeln!(out, "\nOutputs (y = C x + Du u + Dw w)");
    let mut rows = Vec::new();
    for (i, o) in model.outputs.iter().enumerate() {
        rows.push(vec![
            format!("y{}", i + 1),
            o.name.clone(),
            measure_text(model, o),
            o.description.clone().unwrap_or_default(),
        ]);
    }
    out.push_str(&columns(&rows, "  "));

    equations_and_matrices(&mut out, system);

    out
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

fn or_zero(table: String) -> String {
    if table.is_empty() {
        "(all zero)\n".to_string()
    } else {
        table
    }
}

fn role_name(role: qov::core::model::Role) -> String {
    json!(role).as_str().unwrap_or("").to_string()
}

/// Nonzeros of a matrix as JSON objects with 0-based indices and both notations.
fn nonzeros_json(m: &SymMatrix, rows: &[String], cols: &[String]) -> Value {
    let entries: Vec<Value> = m
        .nonzeros()
        .map(|(r, c, e)| {
            json!({
                "row": r,
                "col": c,
                "row_name": rows.get(r),
                "col_name": cols.get(c),
                "text": e.to_text(),
                "latex": e.to_latex(),
            })
        })
        .collect();
    Value::Array(entries)
}

fn hcat(a: &SymMatrix, b: &SymMatrix) -> SymMatrix {
    let mut out = SymMatrix::zeros(a.rows(), a.cols() + b.cols());
    for r in 0..a.rows() {
        for c in 0..a.cols() {
            out.set(r, c, a.get(r, c).clone());
        }
        for c in 0..b.cols() {
            out.set(r, a.cols() + c, b.get(r, c).clone());
        }
    }
    out
}

fn json_value(loaded: &Loaded) -> Value {
    let (origin, model, system) = (loaded.source(), loaded.model(), loaded.symbolic());
    let parameters: Vec<Value> = model
        .parameters
        .iter()
        .map(|p| {
            json!({
                "name": p.name,
                "value": p.value,
                "unit": p.unit_text,
                "description": p.description,
                "role": p.role,
            })
        })
        .collect();
    let dofs: Vec<Value> = model
        .dofs
        .iter()
        .map(|d| {
            json!({
                "name": d.name,
                "body": model.bodies[d.body].name,
                "kind": d.kind,
                "inertia": model.parameters[d.inertia].name,
            })
        })
        .collect();
    let outputs_info: Vec<Value> = model
        .outputs
        .iter()
        .map(|o| json!({"name": o.name, "measure": measure_text(model, o), "description": o.description}))
        .collect();
    let equations: Vec<Value> = system
        .equations
        .iter()
        .map(|e| json!({"dof": e.dof, "text": e.text, "latex": e.latex}))
        .collect();
    let inputs: Vec<String> = system
        .controls
        .iter()
        .chain(&system.roads)
        .cloned()
        .collect();
    let rates: Vec<String> = system.roads.iter().map(|r| format!("{r}'")).collect();
    let (states, outputs) = (&system.states, &system.outputs);
    let mut value = json!({
        "name": model.name,
        "description": model.description,
        "source": match origin {
            Origin::Builtin(b) => json!({"builtin": b.name, "file": b.file}),
            Origin::File(path) | Origin::Text(path) => json!({"file": path}),
        },
        "parameters": parameters,
        "dofs": dofs,
        "states": states,
        "controls": system.controls,
        "roads": system.roads,
        "inputs": inputs,
        "outputs": outputs,
        "output_info": outputs_info,
        "equations": equations,
        "A": nonzeros_json(&system.a, states, states),
        "Bu": nonzeros_json(&system.bu, states, &system.controls),
        "Bw": nonzeros_json(&system.bw, states, &system.roads),
        "Bw_rate": nonzeros_json(&system.bw_rate, states, &rates),
        "C": nonzeros_json(&system.c, outputs, states),
        "D": nonzeros_json(&hcat(&system.du, &system.dw), outputs, &inputs),
        "Du": nonzeros_json(&system.du, outputs, &system.controls),
        "Dw": nonzeros_json(&system.dw, outputs, &system.roads),
        "Dw_rate": nonzeros_json(&system.dw_rate, outputs, &rates),
    });
    // Derived parameters, only for models that have them.
    if !model.derived.is_empty() {
        let values = loaded.parameters().values();
        let derived: Vec<Value> = model
            .derived
            .iter()
            .map(|d| {
                json!({
                    "name": d.name,
                    "value": d.value.value(values),
                    "unit": d.unit_text,
                    "expression": d.value.text,
                    "text": d.value.expr.to_text(),
                    "latex": d.value.expr.to_latex(),
                    "description": d.description,
                })
            })
            .collect();
        value["derived"] = Value::Array(derived);
    }
    value
}
