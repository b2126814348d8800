//! Identifiers: the generated type names, parameter field names and the sizes every item is written with.

use crate::{CodegenError, Options};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use qov_core::assembly::SymbolicSystem;
use qov_core::model::Model;
use quote::{format_ident, quote};

/// `quarter_7dof` -> `Quarter7Dof`: capitalise each `_`/`-` separated part and each letter after a digit.
pub fn type_name(model_name: &str) -> String {
    let mut out = String::new();
    for part in model_name.split(['_', '-']).filter(|p| !p.is_empty()) {
        let mut upper = true;
        for c in part.chars() {
            if upper && c.is_alphabetic() {
                out.extend(c.to_uppercase());
                upper = false;
            } else {
                out.push(c);
                if c.is_ascii_digit() {
                    upper = true;
                } else if c.is_alphabetic() {
                    upper = false;
                }
            }
        }
    }
    if out.chars().next().is_none_or(|c| c.is_ascii_digit()) {
        out.insert_str(0, "Model");
    }
    out
}

/// A field identifier for a parameter, raw (`r#type`) when the name is a Rust keyword.
pub(crate) fn field(name: &str) -> Result<Ident, CodegenError> {
    if syn::parse_str::<Ident>(name).is_ok() {
        return Ok(Ident::new(name, Span::call_site()));
    }
    if matches!(name, "self" | "Self" | "super" | "crate" | "_")
        || !name.chars().all(|c| c.is_alphanumeric() || c == '_')
    {
        return Err(CodegenError::BadIdentifier {
            name: name.to_string(),
        });
    }
    Ok(Ident::new_raw(name, Span::call_site()))
}

/// The names and sizes shared by every generated item of one model.
pub(crate) struct Names {
    /// The path to `qov_core` as seen from the generated code.
    pub core: TokenStream,
    /// The model's name as written in its file.
    pub model_name: String,
    /// The parameter struct.
    pub ty: Ident,
    /// The `...System` type: the state space at fixed parameters.
    pub system_ty: Ident,
    /// The `...Rk4` type: RK4 steps of one length.
    pub rk4_ty: Ident,
    /// One field per parameter, in declaration order.
    pub fields: Vec<Ident>,
    /// Number of states.
    pub ns: usize,
    /// The number of states as a literal.
    pub ns_l: Literal,
    /// The number of controls as a literal.
    pub nc_l: Literal,
    /// The number of roads as a literal.
    pub nr_l: Literal,
    /// The number of outputs as a literal.
    pub no_l: Literal,
    /// Whether road velocities enter the derivative (a nonzero Bw_rate: a damper ends on a road), so
    /// that the RK4 steps and `derivative` take them.
    pub rates: bool,
}

impl Names {
    /// The names for `model`: the type name from `options` (or the model's name), checked to be an identifier.
    pub fn new(
        model: &Model,
        sys: &SymbolicSystem,
        options: &Options,
    ) -> Result<Names, CodegenError> {
        let type_text = options
            .type_name
            .clone()
            .unwrap_or_else(|| type_name(&model.name));
        if syn::parse_str::<Ident>(&type_text).is_err() {
            return Err(CodegenError::BadTypeName { name: type_text });
        }
        let fields = model
            .parameters
            .iter()
            .map(|p| field(&p.name))
            .collect::<Result<_, _>>()?;
        let (ns, nc, nr, no) = (
            sys.states.len(),
            sys.controls.len(),
            sys.roads.len(),
            sys.outputs.len(),
        );
        Ok(Names {
            core: options.core_path.clone(),
            model_name: model.name.clone(),
            ty: format_ident!("{}", type_text),
            system_ty: format_ident!("{}System", type_text),
            rk4_ty: format_ident!("{}Rk4", type_text),
            fields,
            ns,
            ns_l: Literal::usize_unsuffixed(ns),
            nc_l: Literal::usize_unsuffixed(nc),
            nr_l: Literal::usize_unsuffixed(nr),
            no_l: Literal::usize_unsuffixed(no),
            rates: sys.bw_rate.nonzero_count() > 0,
        })
    }
}

/// A list of names as an array expression of string literals.
pub(crate) fn name_array(list: &[String]) -> TokenStream {
    quote!([#(#list),*])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names() {
        assert_eq!(type_name("quarter_7dof"), "Quarter7Dof");
        assert_eq!(type_name("half-car"), "HalfCar");
        assert_eq!(type_name("full_car_passenger"), "FullCarPassenger");
        assert_eq!(type_name("7dof"), "Model7Dof");
    }

    #[test]
    fn keyword_parameters_become_raw_fields() {
        assert_eq!(field("type").unwrap().to_string(), "r#type");
        assert!(field("self").is_err());
        assert_eq!(field("k1").unwrap().to_string(), "k1");
    }
}
