//! Straight-line derivative code: `dx[r] = k * x[c] + ...` over the nonzero entries only, with every
//! parameter-dependent coefficient a precomputed field of the `...System` type.

use crate::names::Names;
use crate::tokens::{allow_unused, f64_lit, rust_expr};
use proc_macro2::{Ident, Literal, TokenStream};
use qov_core::assembly::{SymMatrix, SymbolicSystem};
use qov_core::symbolic::SymExpr;
use quote::{format_ident, quote};

/// A coefficient of the straight-line code: a literal for constant entries, a field for the others.
pub(crate) enum Coefficient {
    One,
    MinusOne,
    Constant(f64),
    /// The field's name and its expression in the parameters `p`.
    Field(Ident, TokenStream),
}

/// The coefficient of entry (`r`, `c`) of the matrix whose fields are named `prefix_r_c`.
pub(crate) fn coefficient(prefix: &str, r: usize, c: usize, e: &SymExpr) -> Coefficient {
    if e.symbols().is_empty() {
        let v = e.evaluate(&|_| f64::NAN);
        if v == 1.0 {
            return Coefficient::One;
        }
        if v == -1.0 {
            return Coefficient::MinusOne;
        }
        return Coefficient::Constant(v);
    }
    Coefficient::Field(
        format_ident!("{}_{}_{}", prefix, r, c),
        rust_expr(e, &quote!(p)),
    )
}

/// Straight-line rows `out[r] = k * v[c] + ...` over several (matrix, vector) pairs.
pub(crate) struct Rows {
    /// The coefficient fields the rows read, with their expressions in the parameters `p`.
    pub fields: Vec<(Ident, TokenStream)>,
    /// One assignment per row.
    pub statements: Vec<TokenStream>,
}

impl Rows {
    /// The derivative's rows, `dx = A x + Bu u + Bw w + Bw_rate w_rate`.
    pub fn derivative(sys: &SymbolicSystem) -> Rows {
        straight_line(
            sys.states.len(),
            &format_ident!("dx"),
            &[
                ("a", &sys.a, quote!(x)),
                ("bu", &sys.bu, quote!(u)),
                ("bw", &sys.bw, quote!(w)),
                ("bw_rate", &sys.bw_rate, quote!(w_rate)),
            ],
        )
    }

    /// The outputs' rows, `y = C x + Du u + Dw w + Dw_rate w_rate`.
    pub fn outputs(sys: &SymbolicSystem) -> Rows {
        straight_line(
            sys.outputs.len(),
            &format_ident!("y"),
            &[
                ("c", &sys.c, quote!(x)),
                ("du", &sys.du, quote!(u)),
                ("dw", &sys.dw, quote!(w)),
                ("dw_rate", &sys.dw_rate, quote!(w_rate)),
            ],
        )
    }
}

fn straight_line(rows: usize, out: &Ident, parts: &[(&str, &SymMatrix, TokenStream)]) -> Rows {
    let mut fields = Vec::new();
    let mut statements = Vec::new();
    for r in 0..rows {
        // (negative, magnitude) so that a sum reads `a - b`, not `a + -b`.
        let mut terms: Vec<(bool, TokenStream)> = Vec::new();
        for (prefix, m, vector) in parts {
            for c in 0..m.cols() {
                let e = m.get(r, c);
                if e.is_zero() {
                    continue;
                }
                let i = Literal::usize_unsuffixed(c);
                let term = match coefficient(prefix, r, c, e) {
                    Coefficient::One => (false, quote!(#vector[#i])),
                    Coefficient::MinusOne => (true, quote!(#vector[#i])),
                    Coefficient::Constant(v) => {
                        let k = f64_lit(v.abs());
                        (v < 0.0, quote!(#k * #vector[#i]))
                    }
                    Coefficient::Field(name, expr) => {
                        fields.push((name.clone(), expr));
                        (false, quote!(self.#name * #vector[#i]))
                    }
                };
                terms.push(term);
            }
        }
        let r = Literal::usize_unsuffixed(r);
        let rhs = balanced_sum(&terms);
        statements.push(quote!(#out[#r] = #rhs;));
    }
    Rows { fields, statements }
}

/// A sum written as a balanced tree, `(a + b) + (c - d)`, so its dependency chain is log2(n) additions
/// deep instead of n - 1 (floating-point addition is not reassociated by the compiler).
fn balanced_sum(terms: &[(bool, TokenStream)]) -> TokenStream {
    match terms {
        [] => quote!(0.0),
        [(false, t)] => quote!(#t),
        [(true, t)] => quote!(-#t),
        _ => {
            let (left, right) = terms.split_at(terms.len().div_ceil(2));
            let group = |part: &[(bool, TokenStream)]| {
                let s = balanced_sum(part);
                if part.len() > 1 { quote!((#s)) } else { s }
            };
            let l = group(left);
            // A single negative right-hand term reads `l - t`; larger halves keep their own signs.
            match right {
                [(true, t)] => quote!(#l - #t),
                _ => {
                    let r = group(right);
                    quote!(#l + #r)
                }
            }
        }
    }
}

/// Whether any of the matrices has a nonzero entry.
pub(crate) fn uses(m: &[&SymMatrix]) -> bool {
    m.iter().any(|m| m.nonzero_count() > 0)
}

/// The lint allowances of the `u`, `w` and `w_rate` arguments of `derivative_into` and `outputs_into`.
pub(crate) fn input_allowances(sys: &SymbolicSystem) -> [TokenStream; 3] {
    [
        allow_unused(uses(&[&sys.bu, &sys.du])),
        allow_unused(uses(&[&sys.bw, &sys.dw])),
        allow_unused(uses(&[&sys.bw_rate, &sys.dw_rate])),
    ]
}

/// The system's `derivative_into` (the straight-line rows) and `derivative` (which takes the road
/// velocities where they enter).
pub(crate) fn derivative_fns(names: &Names, sys: &SymbolicSystem, rows: &Rows) -> TokenStream {
    let Names {
        ns_l, nc_l, nr_l, ..
    } = names;
    let [allow_u, allow_w, allow_wr] = input_allowances(sys);
    let derivative_statements = &rows.statements;
    let derivative_fn = if names.rates {
        quote! {
            /// x' for the given state, inputs and road velocities (a damper ends on a road, so they enter).
            #[inline]
            pub fn derivative(
                &self,
                x: &[f64; #ns_l],
                u: &[f64; #nc_l],
                w: &[f64; #nr_l],
                w_rate: &[f64; #nr_l],
            ) -> [f64; #ns_l] {
                let mut dx = [0.0; #ns_l];
                self.derivative_into(x, u, w, w_rate, &mut dx);
                dx
            }
        }
    } else {
        quote! {
            /// x' for the given state and inputs (no road velocity enters this model's derivative).
            #[inline]
            pub fn derivative(&self, x: &[f64; #ns_l], u: &[f64; #nc_l], w: &[f64; #nr_l]) -> [f64; #ns_l] {
                let mut dx = [0.0; #ns_l];
                self.derivative_into(x, u, w, &[0.0; #nr_l], &mut dx);
                dx
            }
        }
    };
    quote! {
        /// x' = A x + Bu u + Bw w + Bw_rate w', nonzero terms only.
        #[inline]
        pub fn derivative_into(
            &self,
            x: &[f64; #ns_l],
            #allow_u u: &[f64; #nc_l],
            #allow_w w: &[f64; #nr_l],
            #allow_wr w_rate: &[f64; #nr_l],
            dx: &mut [f64; #ns_l],
        ) {
            #(#derivative_statements)*
        }

        #derivative_fn
    }
}
