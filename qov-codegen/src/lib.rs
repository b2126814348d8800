//! Code generation: a validated model and its symbolic system become Rust items with fixed sizes and
//! straight-line derivative code. `qov::model!`, `#[derive(Model)]` and `qov codegen` all call
//! [`generate`]; nothing else writes model code.
//!
//! The parts: `names` (identifiers and sizes), `tokens` (shared token helpers), `params` (the parameter struct),
//! `matrices` (its symbolic and numeric matrices), `derivative` and `outputs` (the straight-line rows),
//! `system` (the `...System` type and its `StateSpace`), `steps` (the integrators), `stage` (the RK4
//! stage's expression trees), `work` (their cost model) and `pretty` (formatting).
#![forbid(unsafe_code)]

mod derivative;
mod matrices;
mod names;
mod outputs;
mod params;
mod pretty;
mod stage;
mod steps;
mod system;
mod tokens;
mod work;

pub use names::type_name;
pub use pretty::pretty;
pub use work::{Latencies, Work, rk4_latency, rk4_work};

use derivative::Rows;
use names::Names;
use proc_macro2::TokenStream;
use qov_core::assembly::SymbolicSystem;
use qov_core::model::Model;
use quote::quote;
use system::Coefficients;

/// What to generate and where the runtime crate lives.
#[derive(Debug, Clone)]
pub struct Options {
    /// The parameter struct's name; by default the model's name in UpperCamelCase.
    pub type_name: Option<String>,
    /// The path to `qov_core` as seen from the generated code (e.g. `::qov::core` or `::qov_core`).
    pub core_path: TokenStream,
    /// The model file's absolute path, emitted as `include_str!` so Cargo rebuilds when it changes.
    pub source_path: Option<String>,
    /// Whether to emit the parameter struct itself (false for `#[derive(Model)]`, whose struct exists).
    pub emit_struct: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            type_name: None,
            core_path: quote!(::qov::core),
            source_path: None,
            emit_struct: true,
        }
    }
}

/// Why code could not be generated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CodegenError {
    /// A name cannot be a Rust identifier, even raw.
    #[error("`{name}` cannot be used as a Rust field name; rename the parameter")]
    BadIdentifier {
        /// The name.
        name: String,
    },
    /// A parameter that cannot be a field (`self`) is written `NAME_`, and another parameter has that name.
    #[error(
        "the parameter `{name}` is the Rust field `{field}` (`{name}` cannot be a field name), and another parameter is called `{other}`; rename one of them"
    )]
    RenamedFieldTaken {
        /// The parameter's name.
        name: String,
        /// Its field's name.
        field: String,
        /// The other parameter.
        other: String,
    },
    /// The type name is not a Rust identifier.
    #[error("`{name}` is not a valid Rust type name")]
    BadTypeName {
        /// The name.
        name: String,
    },
}

/// Generates the model's items: the parameter struct (unless it exists), its constants, matrices and
/// `system()`, and the `...System` type with the straight-line derivative that implements `StateSpace`.
pub fn generate(
    model: &Model,
    sys: &SymbolicSystem,
    options: &Options,
) -> Result<TokenStream, CodegenError> {
    let names = Names::new(model, sys, options)?;
    let derivative = Rows::derivative(sys);
    let outputs = Rows::outputs(sys);
    let coefficients = Coefficients {
        derivative: &derivative,
        outputs: &outputs,
    };
    let (ty, system_ty) = (&names.ty, &names.system_ty);

    let struct_item = params::struct_item(model, &names, options);
    let default_impl = params::default_impl(model, &names);
    let constants = params::constants(model, sys, &names, options);
    let symbolic_consts = matrices::symbolic_consts(sys);
    let parameter_fns = params::parameter_fns(model, &names);
    let matrix_fns = matrices::matrix_fns(sys, &names.core);
    let system_fn = system::system_fn(&names, &coefficients);
    let system_struct = system::system_struct(&names, &coefficients);
    let derivative_fns = derivative::derivative_fns(&names, sys, &derivative);
    let step_fns = steps::step_fns(&names, sys, &derivative);
    let outputs_fn = outputs::outputs_fn(&names, sys, &outputs);
    let rk4_type = steps::rk4_type(&names);
    let state_space_impl = system::state_space_impl(&names, sys);

    Ok(quote! {
        #struct_item

        #default_impl

        #[allow(non_snake_case, clippy::all)]
        impl #ty {
            #constants
            #symbolic_consts
            #parameter_fns
            #matrix_fns
            #system_fn
        }

        #system_struct

        #[allow(non_snake_case, clippy::all)]
        impl #system_ty {
            #derivative_fns
            #step_fns
            #outputs_fn
        }

        #rk4_type

        #state_space_impl
    })
}
