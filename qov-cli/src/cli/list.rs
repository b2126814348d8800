//! `qov list`: the built-in models, one line each.

use super::error::CliError;
use std::fmt::Write as _;

/// One line per built-in model: name, DOF count, description.
pub fn run() -> Result<String, CliError> {
    let mut rows = Vec::new();
    for builtin in qov::BUILTIN {
        // Built-in models are validated by qov-models' tests; still, report rather than panic.
        let model = qov::load(builtin.file, builtin.text)?;
        let dofs = format!("{} DOF", model.dof_count());
        rows.push((
            builtin.name,
            dofs,
            model.description.clone().unwrap_or_default(),
        ));
    }
    let name_width = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    let dof_width = rows.iter().map(|r| r.1.len()).max().unwrap_or(0);
    let mut out = String::new();
    for (name, dofs, description) in rows {
        let _ = writeln!(
            out,
            "{name:<name_width$}  {dofs:>dof_width$}  {description}"
        );
    }
    Ok(out)
}
