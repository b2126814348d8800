//! Helpers the qov-core test files share: loading a model text and evaluating it at its defaults.
#![allow(dead_code)] // each test file uses its own subset

use qov_core::Model;
use qov_core::assembly::{SymbolicSystem, assemble};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;
use qov_core::system::state_space::RuntimeModel;

/// Parses and validates `text` (shown as `name`), panicking with the rendered diagnostics.
pub fn model(name: &str, text: &str) -> Model {
    qov_core::load(name, text).unwrap_or_else(|d| panic!("{name} does not load:\n{}", d.render()))
}

/// The symbolic system of `model`, panicking when it does not assemble.
pub fn system(model: &Model) -> SymbolicSystem {
    assemble(model).unwrap_or_else(|e| panic!("{} does not assemble: {e}", model.name))
}

/// The model of `text`, its default parameters, and its numeric and run-time systems at them.
pub fn at_defaults(name: &str, text: &str) -> (Model, ParameterSet, NumericSystem, RuntimeModel) {
    let model = model(name, text);
    let symbolic = system(&model);
    let params = ParameterSet::defaults(&model);
    let numeric = NumericSystem::new(&symbolic, &params);
    let runtime = RuntimeModel::new(&symbolic, &params);
    (model, params, numeric, runtime)
}
