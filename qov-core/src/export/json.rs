//! JSON output, pretty-printed with arrays of numbers and strings kept on one line, so that a matrix reads
//! as one row per line; and the numeric state space as JSON.

use crate::model::{Model, ParameterSet};
use crate::system::NumericSystem;
use nalgebra::DMatrix;
use serde_json::{Map, Value, json};

/// `value` as indented JSON, scalar arrays inline, ending in a newline.
pub fn to_string(value: &Value) -> Result<String, serde_json::Error> {
    let mut out = String::new();
    write(&mut out, value, 0)?;
    out.push('\n');
    Ok(out)
}

fn is_scalar(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

fn write(out: &mut String, value: &Value, depth: usize) -> Result<(), serde_json::Error> {
    let pad = |d: usize| "  ".repeat(d);
    match value {
        Value::Array(items) if items.is_empty() => out.push_str("[]"),
        Value::Array(items) if items.iter().all(is_scalar) => {
            let cells: Result<Vec<String>, _> = items.iter().map(serde_json::to_string).collect();
            out.push('[');
            out.push_str(&cells?.join(", "));
            out.push(']');
        }
        Value::Array(items) => {
            out.push_str("[\n");
            for (i, item) in items.iter().enumerate() {
                out.push_str(&pad(depth + 1));
                write(out, item, depth + 1)?;
                out.push_str(if i + 1 == items.len() { "\n" } else { ",\n" });
            }
            out.push_str(&pad(depth));
            out.push(']');
        }
        Value::Object(map) if map.is_empty() => out.push_str("{}"),
        Value::Object(map) => {
            out.push_str("{\n");
            for (i, (key, item)) in map.iter().enumerate() {
                out.push_str(&pad(depth + 1));
                out.push_str(&serde_json::to_string(key)?);
                out.push_str(": ");
                write(out, item, depth + 1)?;
                out.push_str(if i + 1 == map.len() { "\n" } else { ",\n" });
            }
            out.push_str(&pad(depth));
            out.push('}');
        }
        scalar => out.push_str(&serde_json::to_string(scalar)?),
    }
    Ok(())
}

/// A matrix as a row-major array of arrays.
fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|r| Value::Array((0..m.ncols()).map(|c| json!(m[(r, c)])).collect()))
            .collect(),
    )
}

/// The numeric state space of `model` at `params` as one JSON object: `states`, `inputs` (controls, then
/// roads), `controls`, `roads`, `outputs`, the matrices as row-major arrays of arrays, and the `parameters`.
pub fn state_space(model: &Model, params: &ParameterSet, n: &NumericSystem) -> Value {
    let mut parameters = Map::new();
    for (name, value) in params.iter() {
        parameters.insert(name.to_string(), json!(value));
    }
    json!({
        "model": model.name,
        "states": n.states,
        "inputs": n.inputs(),
        "controls": n.controls,
        "roads": n.roads,
        "outputs": n.outputs,
        "A": rows(&n.a),
        "Bu": rows(&n.bu),
        "Bw": rows(&n.bw),
        "Bw_rate": rows(&n.bw_rate),
        "C": rows(&n.c),
        "D": rows(&n.d()),
        "Du": rows(&n.du),
        "Dw": rows(&n.dw),
        "Dw_rate": rows(&n.dw_rate),
        "parameters": parameters,
    })
}

/// A number, short, to six significant digits: `0`, `-5000`, `-49.875`, `-62.3824`, `0.00307692`, `1.5e-7`.
#[cfg(test)]
mod tests {
    use serde_json::json;

    #[test]
    fn matrices_print_one_row_per_line_and_round_trip() {
        let v = json!({"A": [[0.0, 1.0], [-2.5, 3.0]], "names": ["a", "b"], "empty": [], "o": {}});
        let text = super::to_string(&v).unwrap();
        assert!(
            text.contains("    [0.0, 1.0],\n    [-2.5, 3.0]\n"),
            "{text}"
        );
        assert!(text.contains("\"names\": [\"a\", \"b\"]"), "{text}");
        assert_eq!(serde_json::from_str::<serde_json::Value>(&text).unwrap(), v);
    }
}
