//! Exact symbolic algebra over parameter symbols: polynomials and quotients of them, printed canonically.

mod expr;
mod poly;
mod print;

pub use expr::SymExpr;
pub use poly::{
    ExpansionTooLarge, MAX_EXPANDED_TERMS, MAX_TERM_PRODUCTS, Monomial, Poly, Rational,
    natural_cmp, with_term_products,
};
pub use print::{Notation, latex_symbol};
