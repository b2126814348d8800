//! `qov ss MODEL`: the numeric state-space matrices at a parameter set, as JSON or readable text.

use super::error::CliError;
use super::load::Loaded;
use super::table::{Align, TextTable};
use nalgebra::DMatrix;
use qov::{NumericSystem, ParameterSet};

use std::fmt::Write as _;

/// How `ss` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The matrices as labelled tables.
    Text,
    /// One JSON object; matrices as row-major arrays of arrays.
    Json,
}

/// Evaluates the model at `params` and renders the matrices.
pub fn run(loaded: &Loaded, params: &ParameterSet, format: Format) -> Result<String, CliError> {
    let numeric = NumericSystem::new(loaded.symbolic(), params);
    Ok(match format {
        Format::Json => qov::core::export::json::to_string(&qov::core::export::json::state_space(
            loaded.model(),
            params,
            &numeric,
        ))?,
        Format::Text => text(loaded, params, &numeric),
    })
}

fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let plain = v.to_string();
    if plain.len() <= 10 {
        return plain;
    }
    let magnitude = v.abs().log10().floor();
    if (-3.0..7.0).contains(&magnitude) {
        // magnitude is in -3..=6, so the cast is exact and 5 - magnitude is in 0..=8.
        let decimals = (5 - magnitude as i32).max(0) as usize;
        let fixed = format!("{v:.decimals$}");
        let trimmed = if fixed.contains('.') {
            fixed.trim_end_matches('0').trim_end_matches('.')
        } else {
            &fixed
        };
        trimmed.to_string()
    } else {
        format!("{v:.5e}")
    }
}

/// A matrix with its row and column names, columns aligned.
fn table(
    out: &mut String,
    title: &str,
    m: &DMatrix<f64>,
    row_names: &[String],
    col_names: &[String],
) {
    let _ = writeln!(out, "\n{title} ({} x {})", m.nrows(), m.ncols());
    if m.ncols() == 0 || m.nrows() == 0 {
        let _ = writeln!(out, "  (empty)");
        return;
    }
    let cells: Vec<Vec<String>> = (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| number(m[(r, c)])).collect())
        .collect();
    let mut table = TextTable::new("  ").trimmed().column(Align::Left, 0, "");
    for _ in 0..m.ncols() {
        table = table.column(Align::Right, 0, "  ");
    }
    let column_name = |c: usize| col_names.get(c).cloned().unwrap_or_default();
    table.row(std::iter::once(String::new()).chain((0..m.ncols()).map(column_name)));
    for (r, row) in cells.into_iter().enumerate() {
        let name = row_names.get(r).cloned().unwrap_or_default();
        table.row(std::iter::once(name).chain(row));
    }
    out.push_str(&table.render());
}

fn text(loaded: &Loaded, params: &ParameterSet, n: &NumericSystem) -> String {
    let model = loaded.model();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: x' = A x + Bu u + Bw w, y = C x + D [u; w]",
        model.name
    );
    let changed: Vec<String> = params
        .iter()
        .zip(&model.parameters)
        .filter(|((_, value), p)| *value != p.value)
        .map(|((name, value), p)| format!("{name} = {value} (default {})", p.value))
        .collect();
    if changed.is_empty() {
        let _ = writeln!(out, "parameters: the model's defaults");
    } else {
        let _ = writeln!(
            out,
            "parameters: the model's defaults, except {}",
            changed.join(", ")
        );
    }
    let (states, outputs, inputs) = (&n.states, &n.outputs, n.inputs());
    table(&mut out, "A", &n.a, states, states);
    table(&mut out, "Bu", &n.bu, states, &n.controls);
    table(&mut out, "Bw", &n.bw, states, &n.roads);
    if n.bw_rate.iter().any(|v| *v != 0.0) {
        table(
            &mut out,
            "Bw_rate (road velocity)",
            &n.bw_rate,
            states,
            &n.roads,
        );
    }
    table(&mut out, "C", &n.c, outputs, states);
    table(&mut out, "D = [Du | Dw]", &n.d(), outputs, &inputs);
    if n.dw_rate.iter().any(|v| *v != 0.0) {
        table(
            &mut out,
            "Dw_rate (road velocity)",
            &n.dw_rate,
            outputs,
            &n.roads,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-5000.0), "-5000");
        assert_eq!(number(-49.875), "-49.875");
        assert_eq!(number(1.5e-7 + 1e-20), "1.50000e-7");
        assert_eq!(number(1.0 / 325.0), "0.00307692");
        assert_eq!(number(-20000.0 / 320.6), "-62.383");
    }
}
