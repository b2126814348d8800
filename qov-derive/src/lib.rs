//! qov's procedural macros: `model!` turns a `.qov` file into Rust types at compile time, and
//! `#[derive(Model)]` does the same for a struct whose attributes declare the network.
//!
//! Both are thin entry points: they build the model IR, and qov-core validates, assembles and
//! generates the code (`qov_codegen::generate`).
#![forbid(unsafe_code)]

mod derive;
mod file;
mod paths;

use proc_macro::TokenStream;

/// Generates a model type from a `.qov` file (path relative to the crate's `Cargo.toml`).
///
/// `qov::model!("models/quarter-2dof.qov")` emits `pub struct Quarter2Dof` (the parameters, with
/// `Default` from the file), its constants and matrices, and `Quarter2DofSystem` with a
/// straight-line, allocation-free derivative. `qov::model!("file.qov", name = MyCar)` names the type.
/// Errors in the file become compile errors quoting the file's line and column.
///
/// A parameter named after a Rust keyword of any edition is a raw field (`r#type`, `r#gen`); `self`,
/// `Self`, `super`, `crate` and `_`, which have no raw form, are the fields `self_`, `Self_`, ... (their
/// names stay the parameters' own in `set`, `PARAMETER_NAMES` and serialised values). Where road
/// velocities enter the derivative (a damper ends on a road; `ROAD_RATES`), `derivative`, `rk4_step`
/// and `...Rk4::step` take them as an argument and `rk4_affine` is not generated.
#[proc_macro]
pub fn model(input: TokenStream) -> TokenStream {
    let input = syn::parse_macro_input!(input as file::ModelInput);
    file::expand(input)
        .unwrap_or_else(syn::Error::into_compile_error)
        .into()
}

/// Derives a model from a struct of `f64` parameters whose `#[qov(...)]` attributes declare the network.
///
/// Each struct-level `#[qov(...)]` holds one statement of the .qov language (see
/// `docs/qov-language.md`); each field's `#[qov(VALUE UNIT)]` declares a parameter, with its doc
/// comment as the description.
#[proc_macro_derive(Model, attributes(qov))]
pub fn derive_model(input: TokenStream) -> TokenStream {
    let input = syn::parse_macro_input!(input as syn::DeriveInput);
    derive::expand(input)
        .unwrap_or_else(syn::Error::into_compile_error)
        .into()
}
