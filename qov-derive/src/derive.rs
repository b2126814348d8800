//! `#[derive(Model)]`: the struct's `#[qov(...)]` attributes are written out as .qov statements, parsed
//! and validated by qov-core like a file, and every error is spanned back at the token that caused it.

use crate::paths::core_path;
use proc_macro2::{Delimiter, Span, TokenStream, TokenTree};
use quote::quote;
use syn::{Data, DeriveInput, Fields};

/// A .qov text written from attributes, with the span of each piece.
#[derive(Default)]
struct Text {
    text: String,
    spans: Vec<(usize, usize, Span)>,
    last_was_word: bool,
}

impl Text {
    fn push(&mut self, s: &str, span: Span, word: bool) {
        if word && self.last_was_word {
            self.text.push(' ');
        }
        let start = self.text.len();
        self.text.push_str(s);
        self.spans.push((start, self.text.len(), span));
        self.last_was_word = word;
    }

    fn newline(&mut self) {
        self.text.push('\n');
        self.last_was_word = false;
    }

    fn tokens(&mut self, tokens: TokenStream) {
        for t in tokens {
            match t {
                TokenTree::Ident(i) => {
                    let s = i.to_string();
                    self.push(s.strip_prefix("r#").unwrap_or(&s), i.span(), true);
                }
                TokenTree::Literal(l) => self.push(&l.to_string(), l.span(), true),
                TokenTree::Punct(p) => self.push(&p.as_char().to_string(), p.span(), false),
                TokenTree::Group(g) => {
                    let (open, close) = match g.delimiter() {
                        Delimiter::Parenthesis => ("(", ")"),
                        Delimiter::Bracket => ("[", "]"),
                        Delimiter::Brace => ("{", "}"),
                        Delimiter::None => ("", ""),
                    };
                    self.push(open, g.span_open(), false);
                    self.tokens(g.stream());
                    self.push(close, g.span_close(), false);
                }
            }
        }
    }

    /// The span of the piece of text at a byte offset (the nearest piece before it).
    fn span_at(&self, offset: usize) -> Span {
        self.spans
            .iter()
            .rev()
            .find(|(s, e, _)| *s <= offset && offset < (*e).max(*s + 1))
            .or_else(|| self.spans.iter().rev().find(|(s, _, _)| *s <= offset))
            .map(|(_, _, sp)| *sp)
            .unwrap_or_else(Span::call_site)
    }
}

fn doc_of(attrs: &[syn::Attribute]) -> Option<String> {
    let lines: Vec<String> = attrs
        .iter()
        .filter(|a| a.path().is_ident("doc"))
        .filter_map(|a| match &a.meta {
            syn::Meta::NameValue(nv) => match &nv.value {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => Some(s.value().trim().to_string()),
                _ => None,
            },
            _ => None,
        })
        .filter(|s| !s.is_empty())
        .collect();
    if lines.is_empty() {
        None
    } else {
        Some(lines.join(" "))
    }
}

fn qov_attrs(attrs: &[syn::Attribute]) -> syn::Result<Vec<(TokenStream, Span)>> {
    attrs
        .iter()
        .filter(|a| a.path().is_ident("qov"))
        .map(|a| match &a.meta {
            syn::Meta::List(list) => Ok((list.tokens.clone(), list.delimiter.span().join())),
            other => Err(syn::Error::new_spanned(
                other,
                "write `#[qov(...)]` with a statement inside",
            )),
        })
        .collect()
}

pub fn expand(input: DeriveInput) -> syn::Result<TokenStream> {
    let Data::Struct(data) = &input.data else {
        return Err(syn::Error::new(
            input.ident.span(),
            "`#[derive(Model)]` works on structs of `f64` parameters",
        ));
    };
    let Fields::Named(fields) = &data.fields else {
        return Err(syn::Error::new(
            input.ident.span(),
            "`#[derive(Model)]` needs a struct with named `f64` fields",
        ));
    };
    let mut text = Text::default();
    let mut errors: Vec<syn::Error> = Vec::new();
    // Model line: the struct's name and doc comment, unless an attribute declares `model`.
    let statements = qov_attrs(&input.attrs)?;
    let declares_model = statements.iter().any(
        |(t, _)| matches!(t.clone().into_iter().next(), Some(TokenTree::Ident(i)) if i == "model"),
    );
    if !declares_model {
        let span = input.ident.span();
        text.push("model", span, true);
        text.push(&input.ident.to_string(), span, true);
        if let Some(doc) = doc_of(&input.attrs) {
            text.push(&format!("{doc:?}"), span, true);
        }
        text.newline();
    }
    for f in &fields.named {
        let Some(name) = &f.ident else { continue };
        let is_f64 = matches!(&f.ty, syn::Type::Path(p) if p.path.is_ident("f64"));
        if !is_f64 {
            errors.push(syn::Error::new_spanned(&f.ty, "model parameters are `f64`"));
            continue;
        }
        let attrs = qov_attrs(&f.attrs)?;
        let Some((tokens, _)) = attrs.first() else {
            errors.push(syn::Error::new(
                name.span(),
                format!("field `{name}` needs `#[qov(VALUE UNIT)]`, e.g. `#[qov(20000 N/m)]`"),
            ));
            continue;
        };
        let span = name.span();
        text.push("param", span, true);
        let n = name.to_string();
        text.push(n.strip_prefix("r#").unwrap_or(&n), span, true);
        text.push("=", span, false);
        text.tokens(tokens.clone());
        if let Some(doc) = doc_of(&f.attrs) {
            text.push(&format!("{doc:?}"), span, true);
        }
        text.newline();
    }
    for (tokens, _) in &statements {
        text.tokens(tokens.clone());
        text.newline();
    }
    if let Some(first) = errors.pop() {
        let mut e = first;
        for more in errors {
            e.combine(more);
        }
        return Err(e);
    }
    let model = match qov_core::load(&input.ident.to_string(), &text.text) {
        Ok(m) => m,
        Err(d) => {
            let mut all = d.errors.iter().map(|e| {
                let mut message = e.message.clone();
                for (_, note) in &e.notes {
                    message.push_str(&format!("\n  = note: {note} elsewhere in the attributes"));
                }
                if let Some(h) = &e.hint {
                    message.push_str(&format!("\n  = hint: {h}"));
                }
                syn::Error::new(text.span_at(e.span.start), message)
            });
            let mut combined = all
                .next()
                .unwrap_or_else(|| syn::Error::new(input.ident.span(), "invalid model"));
            for e in all {
                combined.combine(e);
            }
            return Err(combined);
        }
    };
    let system = qov_core::assembly::assemble(&model)
        .map_err(|e| syn::Error::new(input.ident.span(), e.to_string()))?;
    let options = qov_codegen::Options {
        type_name: Some(input.ident.to_string()),
        core_path: core_path(),
        source_path: None,
        emit_struct: false,
    };
    let generated = qov_codegen::generate(&model, &system, &options)
        .map_err(|e| syn::Error::new(input.ident.span(), e.to_string()))?;
    Ok(quote!(#generated))
}
