//! The `...System` type: the state space at fixed parameters, its coefficient fields computed once by the
//! parameter struct's `system()`, and its `StateSpace` implementation.

use crate::derivative::{Rows, uses};
use crate::names::Names;
use crate::tokens::allow_unused;
use proc_macro2::TokenStream;
use qov_core::assembly::SymbolicSystem;
use quote::quote;

/// The coefficient fields of the derivative's and the outputs' rows, in that order.
pub(crate) struct Coefficients<'a> {
    /// The derivative's rows.
    pub derivative: &'a Rows,
    /// The outputs' rows.
    pub outputs: &'a Rows,
}

impl Coefficients<'_> {
    fn names(&self) -> impl Iterator<Item = &proc_macro2::Ident> {
        self.all().map(|(n, _)| n)
    }

    fn all(&self) -> impl Iterator<Item = &(proc_macro2::Ident, TokenStream)> {
        self.derivative.fields.iter().chain(&self.outputs.fields)
    }
}

/// The parameter struct's `system()`: every coefficient computed once from the parameters.
pub(crate) fn system_fn(names: &Names, coefficients: &Coefficients) -> TokenStream {
    let system_ty = &names.system_ty;
    let allow_p = allow_unused(coefficients.all().next().is_some());
    let coefficient_names = coefficients.names();
    let coefficient_exprs = coefficients.all().map(|(_, e)| e);
    quote! {
        /// The state space at these parameters, with every coefficient computed once.
        pub fn system(&self) -> #system_ty {
            #allow_p
            let p = self;
            #system_ty {
                parameters: *self,
                #(#coefficient_names: #coefficient_exprs,)*
            }
        }
    }
}

/// The `...System` struct: the parameters and the coefficient fields.
pub(crate) fn system_struct(names: &Names, coefficients: &Coefficients) -> TokenStream {
    let Names {
        model_name,
        ty,
        system_ty,
        ..
    } = names;
    let coefficient_names = coefficients.names();
    let system_doc = format!(
        " The `{model_name}` model's state space at fixed parameters: precomputed coefficients and straight-line, allocation-free derivative code."
    );
    quote! {
        #[doc = #system_doc]
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
        #[allow(non_snake_case)]
        pub struct #system_ty {
            /// The parameters the coefficients were computed from.
            pub parameters: #ty,
            #(#coefficient_names: f64,)*
        }
    }
}

/// `StateSpace` for the `...System` type, with the fixed-size steps where the simulation takes them.
pub(crate) fn state_space_impl(names: &Names, sys: &SymbolicSystem) -> TokenStream {
    let Names {
        core,
        ty,
        system_ty,
        ns_l,
        nc_l,
        nr_l,
        no_l,
        ..
    } = names;
    let fixed_step_fns = fixed_step_fns(names, sys);
    quote! {
        impl #core::system::state_space::StateSpace for #system_ty {
            type State = [f64; #ns_l];
            type Output = [f64; #no_l];

            fn zero_state(&self) -> [f64; #ns_l] {
                [0.0; #ns_l]
            }

            fn zero_output(&self) -> [f64; #no_l] {
                [0.0; #no_l]
            }

            #[inline]
            fn derivative(&self, x: &[f64; #ns_l], input: &#core::system::state_space::Input<'_>, dx: &mut [f64; #ns_l]) {
                let (u, w, w_rate) = input.fixed::<#nc_l, #nr_l>();
                self.derivative_into(x, &u, &w, &w_rate, dx);
            }

            fn outputs(&self, x: &[f64; #ns_l], input: &#core::system::state_space::Input<'_>, y: &mut [f64; #no_l]) {
                let (u, w, w_rate) = input.fixed::<#nc_l, #nr_l>();
                self.outputs_into(x, &u, &w, &w_rate, y);
            }

            fn dof_count(&self) -> usize {
                #ty::DOFS
            }

            fn state_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::STATE_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn control_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::CONTROL_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn road_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::ROAD_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn output_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::OUTPUT_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn numeric(&self) -> #core::system::NumericSystem {
                fn dense<const R: usize, const C: usize>(m: #core::nalgebra::SMatrix<f64, R, C>) -> #core::nalgebra::DMatrix<f64> {
                    #core::nalgebra::DMatrix::from_column_slice(R, C, m.as_slice())
                }
                let p = &self.parameters;
                #core::system::NumericSystem {
                    states: self.state_names(),
                    controls: self.control_names(),
                    roads: self.road_names(),
                    outputs: self.output_names(),
                    a: dense(p.a()),
                    bu: dense(p.bu()),
                    bw: dense(p.bw()),
                    bw_rate: dense(p.bw_rate()),
                    c: dense(p.c()),
                    du: dense(p.du()),
                    dw: dense(p.dw()),
                    dw_rate: dense(p.dw_rate()),
                }
            }

            #fixed_step_fns
        }
    }
}

/// `StateSpace::fixed_rk4` and `fixed_hold`. The simulation takes the fixed-size steps for models of up to
/// `FIXED_STEP_STATES` states (beyond, the run-time maps are faster); the affine RK4 step exists only where
/// no road velocity enters.
fn fixed_step_fns(names: &Names, sys: &SymbolicSystem) -> TokenStream {
    let Names { core, ns, ns_l, .. } = names;
    let small = *ns <= qov_core::system::fixed_step::FIXED_STEP_STATES;
    let fixed_hold_fn = if small {
        quote! {
            fn fixed_hold(&self, dt: f64) -> ::core::option::Option<::std::boxed::Box<dyn #core::system::fixed_step::FixedStep<[f64; #ns_l]>>> {
                ::core::option::Option::Some(::std::boxed::Box::new(self.hold(dt)))
            }
        }
    } else {
        quote!()
    };
    let fixed_rk4_fn = if small && !uses(&[&sys.bw_rate]) {
        quote! {
            fn fixed_rk4(&self, dt: f64) -> ::core::option::Option<::std::boxed::Box<dyn #core::system::fixed_step::FixedStep<[f64; #ns_l]>>> {
                ::core::option::Option::Some(::std::boxed::Box::new(self.rk4_affine(dt)))
            }
        }
    } else {
        quote!()
    };
    quote!(#fixed_rk4_fn #fixed_hold_fn)
}
