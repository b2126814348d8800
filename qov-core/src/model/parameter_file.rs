//! Parameter files: TOML with `name = number` entries at the top level or in a `[parameters]` table, and
//! optionally a `[controller]` table (kind, csky, cgnd, alpha, variant, semi_active, max_force). Every
//! error in a file is reported, each as `file:line:column: message`.

use crate::lang::span::SourceFile;
use crate::model::{Model, ParameterSet};
use crate::time::control::SkyhookVariant;
use crate::time::controller_spec::{ControllerKind, ControllerSpec, parse_kind, parse_variant};
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// Why a parameter file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ParameterFileError {
    /// The file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// Entries are wrong: one located message each.
    #[error("{}", errors.join("\nerror: "))]
    Invalid {
        /// `file:line:column: message`, one per error.
        errors: Vec<String>,
    },
}

/// Reads the parameter file at `path` into `params` (in the file's order) and returns its `[controller]`
/// table; `params` is left unchanged when the file has an error.
pub fn apply_file(
    model: &Model,
    params: &mut ParameterSet,
    path: &Path,
) -> Result<ControllerSpec, ParameterFileError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ParameterFileError::Read {
        path: shown.clone(),
        source,
    })?;
    apply_text(model, params, &shown, &text)
}

/// [`apply_file`] on the text of a file named `shown` in the messages.
pub fn apply_text(
    model: &Model,
    params: &mut ParameterSet,
    shown: &str,
    text: &str,
) -> Result<ControllerSpec, ParameterFileError> {
    let source = SourceFile::new(shown, text);
    let at = |offset: usize, message: String| {
        let lc = source.line_column(offset);
        format!("{shown}:{}:{}: {message}", lc.line, lc.column)
    };
    let document = DeTable::parse(text).map_err(|e| ParameterFileError::Invalid {
        errors: vec![at(
            e.span().map_or(0, |s| s.start),
            format!("invalid TOML: {}", e.message()),
        )],
    })?;
    let mut errors = Vec::new();
    let mut entries = Vec::new();
    let mut controller = ControllerSpec::default();
    for (key, value) in document.get_ref() {
        match value.get_ref() {
            DeValue::Table(table) if key.get_ref() == "parameters" => {
                entries.extend(table.iter());
            }
            DeValue::Table(table) if key.get_ref() == "controller" => {
                for (k, v) in table {
                    controller_entry(
                        &mut controller,
                        k.get_ref(),
                        k.span().start,
                        v.get_ref(),
                        v.span().start,
                        &at,
                        &mut errors,
                    );
                }
            }
            _ => entries.push((key, value)),
        }
    }
    let mut updated = params.clone();
    for (key, value) in entries {
        let name = key.get_ref().as_ref();
        let offset = key.span().start;
        let Some(number) = toml_number(value.get_ref()) else {
            let found = match value.get_ref() {
                DeValue::String(_) => "a string",
                DeValue::Boolean(_) => "a boolean",
                DeValue::Datetime(_) => "a date-time",
                DeValue::Array(_) => "an array",
                DeValue::Table(_) => "a table",
                DeValue::Integer(_) | DeValue::Float(_) => "a number out of range",
            };
            errors.push(at(
                value.span().start,
                format!(
                    "`{name}` must be a number, found {found}; a parameter file holds `name = number` \
                     entries, at the top level or in a `[parameters]` table"
                ),
            ));
            continue;
        };
        if let Err(e) = updated.set(model, name, number) {
            errors.push(at(offset, e.to_string()));
        }
    }
    if errors.is_empty() {
        *params = updated;
        Ok(controller)
    } else {
        Err(ParameterFileError::Invalid { errors })
    }
}

/// A TOML integer or float as `f64`.
pub fn toml_number(value: &DeValue<'_>) -> Option<f64> {
    match value {
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
            .map(|v| v as f64)
            .or_else(|_| i.as_str().parse::<f64>())
            .ok(),
        DeValue::Float(f) => f.as_str().parse::<f64>().ok(),
        _ => None,
    }
}

/// One `key = value` of the `[controller]` table.
fn controller_entry(
    spec: &mut ControllerSpec,
    name: &str,
    key_at: usize,
    v: &DeValue<'_>,
    offset: usize,
    at: &dyn Fn(usize, String) -> String,
    errors: &mut Vec<String>,
) {
    let bad = |what: &str| at(offset, format!("`controller.{name}` must be {what}"));
    match name {
        "kind" | "controller" | "variant" => {
            let DeValue::String(s) = v else {
                errors.push(bad("a string"));
                return;
            };
            if name == "variant" {
                match parse_variant(s) {
                    Ok(x) => spec.variant = Some::<SkyhookVariant>(x),
                    Err(_) => errors.push(bad("\"classical\" or \"paper\"")),
                }
            } else {
                match parse_kind(s) {
                    Ok(x) => spec.kind = Some::<ControllerKind>(x),
                    Err(_) => errors.push(bad("\"passive\", \"skyhook\", \"groundhook\" or \"hybrid\"")),
                }
            }
        }
        "semi_active" => match v {
            DeValue::Boolean(b) => spec.semi_active = Some(*b),
            _ => errors.push(bad("true or false")),
        },
        "csky" | "cgnd" | "alpha" | "max_force" => match toml_number(v) {
            Some(x) => {
                let slot = match name {
                    "csky" => &mut spec.csky,
                    "cgnd" => &mut spec.cgnd,
                    "alpha" => &mut spec.alpha,
                    _ => &mut spec.max_force,
                };
                *slot = Some(x);
            }
            None => errors.push(bad("a number")),
        },
        other => errors.push(at(
            key_at,
            format!(
                "unknown controller setting `{other}`; the settings are kind, csky, cgnd, alpha, variant, \
                 semi_active, max_force"
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "model m\nparam m1 = 10 kg\nparam k1 = 100 N/m\nmass a dof = z mass = m1\n\
                         spring k1 a -- ground\n";

    #[test]
    fn entries_and_the_controller_table_are_read() {
        let model = crate::load("m.qov", MODEL).unwrap();
        let mut params = ParameterSet::defaults(&model);
        let spec = apply_text(
            &model,
            &mut params,
            "p.toml",
            "k1 = 250\n[controller]\nkind = \"skyhook\"\ncsky = 3000\n",
        )
        .unwrap();
        assert_eq!(params.get("k1"), Some(250.0));
        assert_eq!(spec, ControllerSpec::skyhook(3000.0));
    }

    #[test]
    fn every_error_is_located_and_nothing_is_applied() {
        let model = crate::load("m.qov", MODEL).unwrap();
        let mut params = ParameterSet::defaults(&model);
        let err = apply_text(
            &model,
            &mut params,
            "p.toml",
            "k1 = 5\nk2 = 1\nm1 = \"x\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.starts_with("p.toml:2:1: unknown parameter `k2`"),
            "{err}"
        );
        assert!(err.contains("p.toml:3:6: `m1` must be a number"), "{err}");
        assert_eq!(params.get("k1"), Some(100.0));
    }
}
