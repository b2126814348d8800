//! JSON output: the library's layout (scalar arrays inline, a matrix one row per line).

pub use qov::core::export::json::to_string;
