//! The rows of one RK4 stage, `out[r] = base[r] + h (A s + Bu u + Bw w + Bw_rate w')[r]`, as expression trees: the
//! `...Rk4` type's code is written from them, and [`crate::rk4_work`] and [`crate::rk4_latency`] count them.

use crate::derivative::{Coefficient, coefficient};
use crate::tokens::{f64_lit, mentions};
use proc_macro2::{Literal, TokenStream};
use qov_core::assembly::SymbolicSystem;
use qov_core::symbolic::SymExpr;
use quote::quote;

/// A value an RK4 stage row reads.
#[derive(Debug, Clone)]
pub(crate) enum Value {
    /// `s[j]`, the stage's state: it arrives late, from the previous stage.
    State(usize),
    /// `base[r]`, what the stage adds to.
    Base(usize),
    /// `u[c]` or `w[c]`, known at the step's start.
    Input(TokenStream),
}

impl Value {
    fn tokens(&self) -> TokenStream {
        match self {
            Value::State(j) => {
                let j = Literal::usize_unsuffixed(*j);
                quote!(s[#j])
            }
            Value::Base(r) => {
                let r = Literal::usize_unsuffixed(*r);
                quote!(base[#r])
            }
            Value::Input(t) => t.clone(),
        }
    }
}

/// The expression of one RK4 stage row, kept as a tree so that the benches can count its operations and
/// its dependency chain from the code exactly as generated.
#[derive(Debug, Clone)]
pub(crate) enum Expr {
    Value(Value),
    Mul(TokenStream, Value),
    Fma(TokenStream, Value, Box<Expr>),
    Add(Box<Expr>, Box<Expr>),
}

impl Expr {
    fn tokens(&self) -> TokenStream {
        match self {
            Expr::Value(v) => v.tokens(),
            Expr::Mul(k, v) => {
                let v = v.tokens();
                quote!(#k * #v)
            }
            Expr::Fma(k, v, e) => {
                let (v, e) = (v.tokens(), e.tokens());
                quote!(fmadd(#k, #v, #e))
            }
            Expr::Add(a, b) => {
                let operand = |e: &Expr| match e {
                    Expr::Add(..) => {
                        let t = e.tokens();
                        quote!((#t))
                    }
                    _ => e.tokens(),
                };
                let (a, b) = (operand(a), operand(b));
                quote!(#a + #b)
            }
        }
    }
}

/// A node while a row's sum is built: a product not yet written, or an expression.
enum Node {
    Product(TokenStream, Value),
    Expr(Expr),
}

impl Node {
    fn expr(self) -> Expr {
        match self {
            Node::Product(k, v) => Expr::Mul(k, v),
            Node::Expr(e) => e,
        }
    }
}

/// Joins two nodes: a product meeting anything becomes a fused multiply-add onto it, two expressions an
/// addition.
fn join(a: Node, b: Node) -> Node {
    Node::Expr(match (a, b) {
        (Node::Product(k, v), Node::Product(k2, v2)) => {
            Expr::Fma(k, v, Box::new(Expr::Mul(k2, v2)))
        }
        (Node::Expr(e), Node::Product(k, v)) | (Node::Product(k, v), Node::Expr(e)) => {
            Expr::Fma(k, v, Box::new(e))
        }
        (Node::Expr(a), Node::Expr(b)) => Expr::Add(Box::new(a), Box::new(b)),
    })
}

/// A balanced tree over the nodes: about log2(n) operations deep, products fused into the first level.
fn tree(mut nodes: Vec<Node>) -> Node {
    match nodes.len() {
        0 => Node::Expr(Expr::Value(Value::Input(quote!(0.0)))),
        1 => nodes.pop().expect("one node"),
        n => {
            let right = nodes.split_off(n.div_ceil(2));
            join(tree(nodes), tree(right))
        }
    }
}

/// The rows of one RK4 stage, `out[r] = base[r] + h (A s + Bu u + Bw w + Bw_rate w')[r]`, to be computed by a system
/// whose coefficients are already multiplied by `h` (constant entries are multiplied by `h` in the row).
pub(crate) fn stage_rows(sys: &SymbolicSystem) -> Vec<Expr> {
    let coefficient_tokens =
        |prefix: &str, r: usize, c: usize, e: &SymExpr| match coefficient(prefix, r, c, e) {
            Coefficient::Field(name, _) => quote!(self.#name),
            Coefficient::One => quote!(h),
            Coefficient::MinusOne => quote!(-h),
            Coefficient::Constant(v) => {
                let k = f64_lit(v);
                quote!((#k * h))
            }
        };
    let mut rows = Vec::new();
    for r in 0..sys.states.len() {
        // The inputs do not depend on the stage: they go first, onto the base.
        let mut base = Expr::Value(Value::Base(r));
        for (prefix, m, vector) in [
            ("bu", &sys.bu, quote!(u)),
            ("bw", &sys.bw, quote!(w)),
            ("bw_rate", &sys.bw_rate, quote!(w_rate)),
        ] {
            for c in 0..m.cols() {
                let e = m.get(r, c);
                if !e.is_zero() {
                    let i = Literal::usize_unsuffixed(c);
                    let v = Value::Input(quote!(#vector[#i]));
                    base = Expr::Fma(coefficient_tokens(prefix, r, c, e), v, Box::new(base));
                }
            }
        }
        let products = (0..sys.a.cols())
            .filter(|&c| !sys.a.get(r, c).is_zero())
            .map(|c| {
                Node::Product(
                    coefficient_tokens("a", r, c, sys.a.get(r, c)),
                    Value::State(c),
                )
            });
        // One balanced tree: the shortest dependency chain.
        let row = tree(std::iter::once(Node::Expr(base)).chain(products).collect());
        rows.push(row.expr());
    }
    rows
}

/// The stage's statements `out[r] = ...;`, and whether they read the step fraction `h`.
pub(crate) fn stage_statements(sys: &SymbolicSystem) -> (Vec<TokenStream>, bool) {
    let tokens: Vec<TokenStream> = stage_rows(sys).iter().map(Expr::tokens).collect();
    let uses_h = tokens.iter().any(|t| mentions(t, "h"));
    let statements = tokens
        .iter()
        .enumerate()
        .map(|(r, t)| {
            let r = Literal::usize_unsuffixed(r);
            quote!(out[#r] = #t;)
        })
        .collect();
    (statements, uses_h)
}
