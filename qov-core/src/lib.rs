//! qov-core: the model IR, the .qov language, validation, symbolic assembly and numeric evaluation of
//! lumped mass-spring-damper vehicle and seated-human models.
#![forbid(unsafe_code)]

pub mod assemble;
pub mod batch;
pub mod codegen;
pub mod control;
pub mod criteria;
pub mod dense;
pub mod diagnostic;
pub mod equations;
pub mod evaluate;
pub mod export;
pub mod fixed_step;
pub mod frequency;
pub mod integrate;
pub mod ir;
pub mod iso2631;
pub mod lexer;
pub mod metrics;
pub mod modal;
pub mod model;
pub mod parser;
pub mod road;
pub mod simulate;
pub mod sine_sweep;
pub mod span;
pub mod spectral;
pub mod state_space;
pub mod study;
pub mod symbolic;
pub mod units;
pub mod validate;

pub use diagnostic::{Diagnostic, Diagnostics};
pub use model::Model;
pub use span::SourceFile;

/// Parses and validates a model text; `name` is shown in diagnostics (a path or a built-in name).
pub fn load(name: &str, text: &str) -> Result<Model, Diagnostics> {
    let source = SourceFile::new(name, text);
    let (ir, errors) = parser::parse(text);
    // Validating a partly parsed model would report names from the bad lines as unknown: stop here.
    if !errors.is_empty() {
        return Err(Diagnostics::new(source, errors));
    }
    let fallback = std::path::Path::new(name)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .replace('-', "_");
    validate::validate(&ir, &fallback).map_err(|e| Diagnostics::new(source, e))
}

/// Re-exported for generated code, so users need no direct dependency on these crates.
pub use nalgebra;
/// Re-exported for generated code (the parameter structs derive serde's traits).
pub use serde;
