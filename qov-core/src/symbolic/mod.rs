//! Exact symbolic algebra over parameter symbols: polynomials and quotients of them, printed canonically.

mod expr;
mod poly;
mod print;

pub use expr::SymExpr;
pub use poly::{MAX_EXPANDED_TERMS, Monomial, Poly, Rational, natural_cmp};
pub use print::{Notation, latex_symbol};
