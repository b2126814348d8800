//! The `.qov` language: spans into model text, the tokenizer, the parser and diagnostics.

pub mod diagnostic;
pub mod lexer;
pub mod parser;
pub mod span;
