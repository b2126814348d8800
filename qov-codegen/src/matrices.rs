//! The parameter struct's matrices: the symbolic nonzeros as constants (`A_SYMBOLIC`, ...) and the numeric
//! matrices at the struct's values (`a()`, ...).

use crate::tokens::rust_expr;
use proc_macro2::{Ident, Literal, TokenStream};
use qov_core::assembly::{SymMatrix, SymbolicSystem};
use quote::{format_ident, quote};

/// The eight matrices of the state space, each with its lower-case name.
fn matrices(sys: &SymbolicSystem) -> [(&'static str, &SymMatrix); 8] {
    [
        ("a", &sys.a),
        ("bu", &sys.bu),
        ("bw", &sys.bw),
        ("bw_rate", &sys.bw_rate),
        ("c", &sys.c),
        ("du", &sys.du),
        ("dw", &sys.dw),
        ("dw_rate", &sys.dw_rate),
    ]
}

/// The `*_SYMBOLIC` constants, one per matrix.
pub(crate) fn symbolic_consts(sys: &SymbolicSystem) -> TokenStream {
    const DOCS: [&str; 8] = [
        "Symbolic nonzeros of A as (row, column, expression), 0-based.",
        "Symbolic nonzeros of Bu (control inputs).",
        "Symbolic nonzeros of Bw (road displacement inputs).",
        "Symbolic nonzeros of Bw_rate (road velocity inputs).",
        "Symbolic nonzeros of C (outputs from states).",
        "Symbolic nonzeros of Du (outputs from controls).",
        "Symbolic nonzeros of Dw (outputs from road displacements).",
        "Symbolic nonzeros of Dw_rate (outputs from road velocities).",
    ];
    matrices(sys)
        .into_iter()
        .zip(DOCS)
        .map(|((n, m), d)| {
            let name = format_ident!("{}_SYMBOLIC", n.to_uppercase());
            symbolic_const(&name, m, &format!(" {d}"))
        })
        .collect()
}

/// The matrix functions `a()`, `bu()`, ..., one per matrix.
pub(crate) fn matrix_fns(sys: &SymbolicSystem, core: &TokenStream) -> TokenStream {
    const DOCS: [&str; 8] = [
        "The state matrix A at these parameters.",
        "The control input matrix Bu at these parameters.",
        "The road input matrix Bw at these parameters.",
        "The road velocity input matrix Bw_rate at these parameters.",
        "The output matrix C at these parameters.",
        "The control feedthrough Du at these parameters.",
        "The road feedthrough Dw at these parameters.",
        "The road velocity feedthrough Dw_rate at these parameters.",
    ];
    matrices(sys)
        .into_iter()
        .zip(DOCS)
        .map(|((n, m), d)| matrix_fn(&format_ident!("{}", n), m, core, &format!(" {d}")))
        .collect()
}

fn symbolic_const(name: &Ident, m: &SymMatrix, doc: &str) -> TokenStream {
    let entries = m.nonzeros().map(|(r, c, e)| {
        let (r, c, t) = (
            Literal::usize_unsuffixed(r),
            Literal::usize_unsuffixed(c),
            e.to_text(),
        );
        quote!((#r, #c, #t))
    });
    quote! {
        #[doc = #doc]
        pub const #name: &'static [(usize, usize, &'static str)] = &[#(#entries),*];
    }
}

fn matrix_fn(name: &Ident, m: &SymMatrix, core: &TokenStream, doc: &str) -> TokenStream {
    let (rows, cols) = (
        Literal::usize_unsuffixed(m.rows()),
        Literal::usize_unsuffixed(m.cols()),
    );
    let sets = m.nonzeros().map(|(r, c, e)| {
        let (r, c) = (Literal::usize_unsuffixed(r), Literal::usize_unsuffixed(c));
        let v = rust_expr(e, &quote!(self));
        quote!(m[(#r, #c)] = #v;)
    });
    let mutability = if m.nonzero_count() > 0 {
        quote!(mut)
    } else {
        quote!()
    };
    quote! {
        #[doc = #doc]
        pub fn #name(&self) -> #core::nalgebra::SMatrix<f64, #rows, #cols> {
            let #mutability m = #core::nalgebra::SMatrix::<f64, #rows, #cols>::zeros();
            #(#sets)*
            m
        }
    }
}
