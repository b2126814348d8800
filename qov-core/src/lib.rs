//! qov-core: the model IR, the .qov language, validation, symbolic assembly and numeric evaluation of
//! lumped mass-spring-damper vehicle and seated-human models.
#![forbid(unsafe_code)]

pub mod assembly;
pub mod export;
pub mod freq;
pub mod lang;
pub mod model;
pub mod output;
pub mod plant;
pub mod study;
pub mod symbolic;
pub mod system;
pub mod time;

pub use lang::diagnostic::{Diagnostic, Diagnostics};
pub use lang::span::SourceFile;
pub use model::Model;
pub use plant::error::{Error, Result};
pub use plant::{ExportFormat, Plant, Run, Source};
pub use system::engine::Engine;

/// Parses and validates a model text; `name` is shown in diagnostics (a path or a built-in name).
pub fn load(name: &str, text: &str) -> Result<Model, Diagnostics> {
    let source = SourceFile::new(name, text);
    let (ir, errors) = lang::parser::parse(text);
    // Validating a partly parsed model would report names from the bad lines as unknown: stop here.
    if !errors.is_empty() {
        return Err(Diagnostics::new(source, errors));
    }
    let fallback = std::path::Path::new(name)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .replace('-', "_");
    model::validate::validate(&ir, &fallback).map_err(|e| Diagnostics::new(source, e))
}

/// Re-exported for generated code, so users need no direct dependency on these crates.
pub use nalgebra;
/// Re-exported for generated code (the parameter structs derive serde's traits).
pub use serde;
