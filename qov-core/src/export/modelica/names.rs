//! Modelica identifiers: one flat namespace clear of Modelica's keywords, and string literals.

use super::super::one_line;
use crate::model::Model;
use std::collections::{BTreeMap, HashSet};

/// Modelica's keywords and the names the generated model uses itself; no declared name may be one.
pub(super) const RESERVED: &[&str] = &[
    "algorithm",
    "and",
    "annotation",
    "block",
    "break",
    "class",
    "connect",
    "connector",
    "constant",
    "constrainedby",
    "der",
    "discrete",
    "each",
    "else",
    "elseif",
    "elsewhen",
    "encapsulated",
    "end",
    "enumeration",
    "equation",
    "expandable",
    "extends",
    "external",
    "false",
    "final",
    "flow",
    "for",
    "function",
    "if",
    "import",
    "impure",
    "in",
    "initial",
    "inner",
    "input",
    "loop",
    "model",
    "not",
    "operator",
    "or",
    "outer",
    "output",
    "package",
    "parameter",
    "partial",
    "protected",
    "public",
    "pure",
    "record",
    "redeclare",
    "replaceable",
    "return",
    "stream",
    "then",
    "true",
    "type",
    "when",
    "while",
    "within",
    "time",
    "Real",
    "Integer",
    "Boolean",
    "String",
    "Modelica",
    "SI",
];

/// One flat namespace: declared names keep their own spelling unless taken (by a keyword or by an
/// earlier name), then get a numbered suffix.
pub(super) struct Names {
    used: HashSet<String>,
    parameters: BTreeMap<String, String>,
}

impl Names {
    pub(super) fn new(model: &Model) -> Names {
        let mut names = Names {
            used: RESERVED.iter().map(|s| s.to_string()).collect(),
            parameters: BTreeMap::new(),
        };
        let class = class_name(model);
        names.used.insert(class);
        for p in &model.parameters {
            let name = names.claim(&p.name);
            names.parameters.insert(p.name.clone(), name);
        }
        names
    }

    pub(super) fn claim(&mut self, wanted: &str) -> String {
        let base = identifier(wanted);
        let mut name = base.clone();
        let mut k = 1;
        while self.used.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        self.used.insert(name.clone());
        name
    }

    pub(super) fn parameter(&self, name: &str) -> String {
        self.parameters
            .get(name)
            .cloned()
            .unwrap_or_else(|| identifier(name))
    }
}

/// The model's class name: its name as an identifier, `_model` appended when that is reserved.
pub(super) fn class_name(model: &Model) -> String {
    let name = identifier(&model.name);
    if RESERVED.contains(&name.as_str()) {
        format!("{name}_model")
    } else {
        name
    }
}

/// A name made a Modelica identifier: letters, digits and `_`, not starting with a digit.
pub(super) fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// A Modelica string literal.
pub(super) fn string(text: &str) -> String {
    format!(
        "\"{}\"",
        one_line(text).replace('\\', "\\\\").replace('"', "\\\"")
    )
}

/// ` "description"` or nothing.
pub(super) fn describe(text: Option<&str>) -> String {
    text.map(|t| format!(" {}", string(t))).unwrap_or_default()
}
