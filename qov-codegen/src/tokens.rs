//! Small token helpers shared by the generators: literals, parameter expressions, lint allowances.

use crate::names::field;
use proc_macro2::{Literal, TokenStream};
use qov_core::symbolic::SymExpr;
use quote::quote;

/// A float literal, its sign written as a separate `-` token.
pub(crate) fn f64_lit(v: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(v.abs());
    if v.is_sign_negative() {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// The Rust expression of a symbolic entry with parameters read from `base` (e.g. `self`).
pub(crate) fn rust_expr(e: &SymExpr, base: &TokenStream) -> TokenStream {
    let base = base.to_string();
    let text = e.to_rust(&|s| {
        let f = field(s)
            .map(|i| i.to_string())
            .unwrap_or_else(|_| s.to_string());
        format!("{base}.{f}")
    });
    // The printer emits only numbers, `+ - * /`, parentheses and field paths, all valid Rust; were it
    // not so, the generated code fails to compile here rather than compute something else.
    text.parse().unwrap_or_else(|_| {
        let message = format!(
            "qov could not write the coefficient `{}` as Rust",
            e.to_text()
        );
        quote!(::core::compile_error!(#message))
    })
}

/// Whether `tokens` contain the identifier `name`, at any depth.
pub(crate) fn mentions(tokens: &TokenStream, name: &str) -> bool {
    tokens.clone().into_iter().any(|tt| match tt {
        proc_macro2::TokenTree::Group(g) => mentions(&g.stream(), name),
        proc_macro2::TokenTree::Ident(i) => i == name,
        _ => false,
    })
}

/// Nothing when a generated argument or binding is `used`, else `#[allow(unused_variables)]` for it.
pub(crate) fn allow_unused(used: bool) -> TokenStream {
    if used {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    }
}

/// `#[doc = "..."]` attributes, one a line of `text` (each line starting with its space), so that the
/// generated code shows `///` comments.
pub(crate) fn doc_lines(text: &str) -> TokenStream {
    let lines = text.lines();
    quote!(#(#[doc = #lines])*)
}
