//! `qov list`: the built-in models, one line each.

use super::error::CliError;
use super::table::{Align, TextTable};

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
    let mut table = TextTable::new("")
        .column(Align::Left, 0, "")
        .column(Align::Right, 0, "  ")
        .column(Align::Left, 0, "  ");
    for (name, dofs, description) in rows {
        table.row([name.to_string(), dofs, description]);
    }
    let out = table.render();
    Ok(out)
}
