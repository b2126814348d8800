//! Formatting generated tokens for people to read.

use proc_macro2::TokenStream;

/// Formats generated tokens as readable Rust (prettyplease).
pub fn pretty(tokens: &TokenStream) -> Result<String, syn::Error> {
    let file: syn::File = syn::parse2(tokens.clone())?;
    Ok(prettyplease::unparse(&file))
}
