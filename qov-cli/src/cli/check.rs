//! `qov check FILE.qov`: validate a model and summarise it in one line.

use super::error::CliError;
use super::load;

fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Loads (parses, validates, assembles) the model; the summary line on success.
pub fn run(model: &str) -> Result<String, CliError> {
    let loaded = load::load(model)?;
    let (m, s) = (loaded.model(), loaded.symbolic());
    Ok(format!(
        "ok: {} — {} DOF, {}, {}, {}, {}, {} in A\n",
        m.name,
        m.dof_count(),
        count(s.states.len(), "state", "states"),
        count(s.controls.len(), "control", "controls"),
        count(s.roads.len(), "road", "roads"),
        count(s.outputs.len(), "output", "outputs"),
        count(s.a.nonzero_count(), "nonzero", "nonzeros"),
    ))
}
