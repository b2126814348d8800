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
    // `self` would give `Self`, which no type can be called.
    if out == "Self" {
        out.push_str("Model");
    }
    out
}

/// The keywords of every Rust edition up to 2024 that a raw identifier can stand for (`r#type`,
/// `r#gen`): the strict keywords, and the reserved ones of 2015, 2018 and 2024.
const RAW_KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "dyn", "else", "enum", "extern", "false",
    "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
    "return", "static", "struct", "trait", "true", "type", "unsafe", "use", "where", "while",
    "abstract", "become", "box", "do", "final", "gen", "macro", "override", "priv", "try",
    "typeof", "unsized", "virtual", "yield",
];

/// The names no identifier can be, even raw; a parameter of such a name is the field `NAME_`.
const UNRAW_KEYWORDS: &[&str] = &["self", "Self", "super", "crate", "_"];

/// The Rust field name of a parameter: the name itself, raw (`r#gen`) when it is a keyword of any
/// edition, `NAME_` for `self`, `Self`, `super`, `crate` and `_`, which cannot be raw.
pub(crate) fn field(name: &str) -> Result<Ident, CodegenError> {
    if UNRAW_KEYWORDS.contains(&name) {
        return Ok(Ident::new(&format!("{name}_"), Span::call_site()));
    }
    if RAW_KEYWORDS.contains(&name) {
        return Ok(Ident::new_raw(name, Span::call_site()));
    }
    if syn::parse_str::<Ident>(name).is_ok() {
        return Ok(Ident::new(name, Span::call_site()));
    }
    Err(CodegenError::BadIdentifier {
        name: name.to_string(),
    })
}

/// Whether a parameter's field is not its own name (`self` is the field `self_`), so that serde must
/// be told the name.
pub(crate) fn renamed(name: &str) -> bool {
    UNRAW_KEYWORDS.contains(&name)
}

/// The fields of the parameters, in order; an error when a renamed one (`self` -> `self_`) meets a
/// parameter of that name.
fn fields(model: &Model) -> Result<Vec<Ident>, CodegenError> {
    let fields: Vec<Ident> = model
        .parameters
        .iter()
        .map(|p| field(&p.name))
        .collect::<Result<_, _>>()?;
    for (p, f) in model.parameters.iter().zip(&fields) {
        if renamed(&p.name)
            && let Some(other) = model.parameters.iter().find(|q| *f == q.name)
        {
            return Err(CodegenError::RenamedFieldTaken {
                name: p.name.clone(),
                field: f.to_string(),
                other: other.name.clone(),
            });
        }
    }
    Ok(fields)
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
        let fields = fields(model)?;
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
    fn keyword_parameters_become_raw_or_renamed_fields() {
        for (name, expected) in [
            ("type", "r#type"),
            ("gen", "r#gen"),
            ("move", "r#move"),
            ("fn", "r#fn"),
            ("async", "r#async"),
            ("try", "r#try"),
            ("self", "self_"),
            ("Self", "Self_"),
            ("crate", "crate_"),
            ("super", "super_"),
            ("_", "__"),
            ("k1", "k1"),
            ("union", "union"),
        ] {
            assert_eq!(field(name).unwrap().to_string(), expected, "{name}");
        }
        assert!(field("k-1").is_err());
        assert_eq!(type_name("self"), "SelfModel");
        assert_eq!(type_name("type"), "Type");
    }

    #[test]
    fn a_renamed_field_taken_by_another_parameter_is_an_error() {
        let text = "model m\nparam self = 10 kg\nparam self_ = 1000 N/m\nmass a dof = z mass = self\n\
                    spring self_ a -- ground\n";
        let model = qov_core::load("m", text).unwrap_or_else(|d| panic!("{}", d.render()));
        let e = fields(&model).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the parameter `self` is the Rust field `self_` (`self` cannot be a field name), and another parameter is called `self_`; rename one of them"
        );
    }
}
