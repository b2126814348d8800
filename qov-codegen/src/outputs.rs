//! The outputs' straight-line code: `y = C x + Du u + Dw w + Dw_rate w'`.

use crate::derivative::{Rows, input_allowances};
use crate::names::Names;
use proc_macro2::TokenStream;
use qov_core::assembly::SymbolicSystem;
use quote::quote;

/// The system's `outputs_into`, the straight-line output rows.
pub(crate) fn outputs_fn(names: &Names, sys: &SymbolicSystem, rows: &Rows) -> TokenStream {
    let Names {
        ns_l,
        nc_l,
        nr_l,
        no_l,
        ..
    } = names;
    let [allow_u, allow_w, allow_wr] = input_allowances(sys);
    let output_statements = &rows.statements;
    quote! {
        /// y = C x + Du u + Dw w + Dw_rate w', nonzero terms only.
        #[inline]
        pub fn outputs_into(
            &self,
            x: &[f64; #ns_l],
            #allow_u u: &[f64; #nc_l],
            #allow_w w: &[f64; #nr_l],
            #allow_wr w_rate: &[f64; #nr_l],
            y: &mut [f64; #no_l],
        ) {
            #(#output_statements)*
        }
    }
}
