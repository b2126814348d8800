//! JSON output, pretty-printed with arrays of numbers and strings kept on one line, so that a matrix reads
//! as one row per line.

use serde_json::Value;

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
