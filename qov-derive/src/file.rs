//! `model!("path.qov")`: read the file, validate it, generate the code; errors quote the file.

use crate::paths::core_path;
use proc_macro2::TokenStream;
use quote::quote;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token};

/// The macro's arguments: a path literal and an optional `name = Type`.
pub struct ModelInput {
    path: LitStr,
    name: Option<Ident>,
}

impl Parse for ModelInput {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let path: LitStr = input.parse()?;
        let mut name = None;
        if input.peek(Token![,]) {
            input.parse::<Token![,]>()?;
            if !input.is_empty() {
                let key: Ident = input.parse()?;
                if key != "name" {
                    return Err(syn::Error::new(key.span(), "expected `name = TypeName`"));
                }
                input.parse::<Token![=]>()?;
                name = Some(input.parse()?);
                if input.peek(Token![,]) {
                    input.parse::<Token![,]>()?;
                }
            }
        }
        if !input.is_empty() {
            return Err(input.error(
                "expected `\"path/to/model.qov\"` optionally followed by `, name = TypeName`",
            ));
        }
        Ok(ModelInput { path, name })
    }
}

pub fn expand(input: ModelInput) -> syn::Result<TokenStream> {
    let relative = input.path.value();
    let root = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let mut full = std::path::Path::new(&root).join(&relative);
    // trybuild compiles test cases in a generated crate; its runner names the real crate with this
    // variable, consulted only when the file is not found where Cargo says the crate is.
    if !full.exists()
        && let Ok(alt) = std::env::var("QOV_MANIFEST_DIR_OVERRIDE")
    {
        full = std::path::Path::new(&alt).join(&relative);
    }
    let text = std::fs::read_to_string(&full).map_err(|e| {
        syn::Error::new(
            input.path.span(),
            format!("cannot read model file `{relative}` ({}): {e}; paths are relative to the crate's Cargo.toml", full.display()),
        )
    })?;
    let full_text = full.to_string_lossy().into_owned();
    // Rebuild when the file changes, even when it has errors.
    let track = quote!(
        const _: &str = ::core::include_str!(#full_text);
    );
    let model = match qov_core::load(&relative, &text) {
        Ok(m) => m,
        Err(diagnostics) => {
            let mut errors = diagnostics.errors.iter().map(|d| {
                syn::Error::new(
                    input.path.span(),
                    d.render(&diagnostics.source)
                        .trim_end()
                        .trim_start_matches("error: ")
                        .to_string(),
                )
            });
            let mut combined = errors
                .next()
                .unwrap_or_else(|| syn::Error::new(input.path.span(), "invalid model"));
            for e in errors {
                combined.combine(e);
            }
            let (ir, _) = qov_core::lang::parser::parse(&text);
            let fallback = std::path::Path::new(&relative)
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("model")
                .to_string();
            let type_name = input.name.map(|n| n.to_string()).unwrap_or_else(|| {
                qov_codegen::type_name(&ir.name.map(|n| n.name).unwrap_or(fallback))
            });
            let stub = syn::Ident::new(&type_name, input.path.span());
            let error = combined.into_compile_error();
            return Ok(quote! {
                #error
                #track
                /// Stub emitted because the model file has errors.
                pub struct #stub;
            });
        }
    };
    let system = qov_core::assembly::assemble(&model)
        .map_err(|e| syn::Error::new(input.path.span(), e.to_string()))?;
    let options = qov_codegen::Options {
        type_name: input.name.map(|n| n.to_string()),
        core_path: core_path(),
        source_path: Some(full_text),
        emit_struct: true,
    };
    qov_codegen::generate(&model, &system, &options)
        .map_err(|e| syn::Error::new(input.path.span(), e.to_string()))
}
