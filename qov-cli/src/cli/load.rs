//! Shared by the subcommands: resolving a MODEL argument (a built-in name or a `.qov` path) to a plant,
//! and its parameter set from `--params FILE.toml` and `--set NAME=VALUE`.

use super::error::CliError;
use qov::core::model::parameter_file;
use qov::{Controller, Model, ParameterSet};
use std::path::Path;

/// A model resolved from the command line, validated and assembled.
pub use qov::Plant as Loaded;
/// Where a model came from.
pub use qov::Source as Origin;

/// Resolves, parses, validates and assembles MODEL.
pub fn load(arg: &str) -> Result<Loaded, CliError> {
    Ok(Loaded::open(arg)?)
}

/// The model's defaults, then the parameter file's values, then each `--set` in order.
pub fn parameters(
    model: &Model,
    file: Option<&Path>,
    sets: &[String],
) -> Result<ParameterSet, CliError> {
    parameters_and_controller(model, file, sets).map(|(params, _)| params)
}

/// [`parameters`], with the parameter file's `[controller]` table.
pub fn parameters_and_controller(
    model: &Model,
    file: Option<&Path>,
    sets: &[String],
) -> Result<(ParameterSet, Controller), CliError> {
    let mut params = ParameterSet::defaults(model);
    let controller = match file {
        Some(path) => parameter_file::apply_file(model, &mut params, path)?,
        None => Controller::default(),
    };
    for text in sets {
        params.assign(model, text).map_err(|source| CliError::Set {
            text: text.clone(),
            source,
        })?;
    }
    Ok((params, controller))
}
