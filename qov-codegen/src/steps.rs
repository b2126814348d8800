//! The integrators: the system's own RK4 step, the `...Rk4` type (coefficients pre-scaled by each stage's
//! step fraction, four straight-line stages a step) and the fixed-size hold and affine RK4 steps.

use crate::derivative::{Rows, uses};
use crate::names::Names;
use crate::stage::stage_statements;
use crate::tokens::{allow_unused, doc_lines};
use proc_macro2::{Ident, TokenStream};
use qov_core::assembly::SymbolicSystem;
use quote::quote;

/// The system's step functions: `rk4_step` and `rk4` (taking the road velocities where they enter),
/// `hold`, `rk4_affine` (where no road velocity enters),
/// `scaled` and `rk4_stage`.
pub(crate) fn step_fns(names: &Names, sys: &SymbolicSystem, derivative: &Rows) -> TokenStream {
    let Names {
        core,
        system_ty,
        rk4_ty,
        ns_l,
        nc_l,
        nr_l,
        ..
    } = names;
    let rk4_affine_fn = rk4_affine_fn(names, sys);
    let scaled_names: Vec<&Ident> = derivative.fields.iter().map(|(n, _)| n).collect();
    let rk4_stage_fn = rk4_stage_fn(names, sys);
    let rk4_step_fn = rk4_step_fn(names);
    quote! {
        #rk4_step_fn

        /// An RK4 integrator for steps of `dt`, faster than [`Self::rk4_step`] for many steps of one length.
        pub fn rk4(&self, dt: f64) -> #rk4_ty {
            #rk4_ty {
                dt,
                half_dt: 0.5 * dt,
                sixth_dt: dt / 6.0,
                half: self.scaled(0.5 * dt),
                full: self.scaled(dt),
                sixth: self.scaled(dt / 6.0),
            }
        }

        /// The exact hold integrator (control held, road interpolated linearly) for steps of `dt`, in
        /// fixed-size arrays.
        pub fn hold(&self, dt: f64) -> #core::system::fixed_step::FixedHold<#ns_l, #nc_l, #nr_l> {
            match #core::system::fixed_step::FixedHold::new(self, dt) {
                ::core::result::Result::Ok(hold) => hold,
                // The sizes are this model's own constants.
                ::core::result::Result::Err(e) => ::core::unreachable!("{}", e),
            }
        }

        #rk4_affine_fn

        /// This system with the derivative's coefficients multiplied by `h`.
        fn scaled(&self, h: f64) -> Self {
            #system_ty {
                #(#scaled_names: h * self.#scaled_names,)*
                ..*self
            }
        }

        #rk4_stage_fn
    }
}

/// `rk4_step`, the RK4 step through `derivative_into`: with the road velocities at the step's start, middle
/// and end as an argument when they enter the derivative, as `Simulation` gives them.
fn rk4_step_fn(names: &Names) -> TokenStream {
    let Names {
        ns_l, nc_l, nr_l, ..
    } = names;
    let (doc, rate_arg, rates) = if names.rates {
        (
            " One classical Runge-Kutta step of length `dt`: the control held over the step, the roads `w` and\n their velocities `w_rate` (a damper ends on a road, so they enter the derivative) given at the step's\n start, middle and end, as `Simulation` samples them. Straight-line and allocation-free.",
            quote!(w_rate: &[[f64; #nr_l]; 3],),
            [quote!(&w_rate[0]), quote!(&w_rate[1]), quote!(&w_rate[2])],
        )
    } else {
        let zero = quote!(&[0.0; #nr_l]);
        (
            " One classical Runge-Kutta step of length `dt`: the control held over the step, the road given at\n the step's start, middle and end (no road velocity enters this model's derivative). Straight-line and\n allocation-free.",
            quote!(),
            [zero.clone(), zero.clone(), zero],
        )
    };
    let [r0, r1, r2] = rates;
    let doc = doc_lines(doc);
    quote! {
        #doc
        #[inline]
        pub fn rk4_step(&self, x: &mut [f64; #ns_l], u: &[f64; #nc_l], w: &[[f64; #nr_l]; 3], #rate_arg dt: f64) {
            let half = 0.5 * dt;
            let mut k1 = [0.0; #ns_l];
            let mut k2 = [0.0; #ns_l];
            let mut k3 = [0.0; #ns_l];
            let mut k4 = [0.0; #ns_l];
            let mut stage = [0.0; #ns_l];
            self.derivative_into(x, u, &w[0], #r0, &mut k1);
            for i in 0..#ns_l {
                stage[i] = x[i] + half * k1[i];
            }
            self.derivative_into(&stage, u, &w[1], #r1, &mut k2);
            for i in 0..#ns_l {
                stage[i] = x[i] + half * k2[i];
            }
            self.derivative_into(&stage, u, &w[1], #r1, &mut k3);
            for i in 0..#ns_l {
                stage[i] = x[i] + dt * k3[i];
            }
            self.derivative_into(&stage, u, &w[2], #r2, &mut k4);
            let sixth = dt / 6.0;
            for i in 0..#ns_l {
                x[i] += sixth * ((k1[i] + k4[i]) + 2.0 * (k2[i] + k3[i]));
            }
        }
    }
}

/// `rk4_affine`, the RK4 step as one dense affine map; it takes no road velocities, so it is generated only
/// for models where none enter.
fn rk4_affine_fn(names: &Names, sys: &SymbolicSystem) -> TokenStream {
    if uses(&[&sys.bw_rate]) {
        return quote!();
    }
    let Names {
        core,
        ns_l,
        nc_l,
        nr_l,
        ..
    } = names;
    quote! {
        /// The RK4 step for steps of `dt` as one dense affine map in fixed-size arrays (the same step as
        /// [`Self::rk4`], rounded differently); generated only for models whose road velocities do not enter.
        pub fn rk4_affine(&self, dt: f64) -> #core::system::fixed_step::FixedRk4<#ns_l, #nc_l, #nr_l> {
            match #core::system::fixed_step::FixedRk4::new(self, dt) {
                ::core::result::Result::Ok(rk4) => rk4,
                // The sizes are this model's own constants.
                ::core::result::Result::Err(e) => ::core::unreachable!("{}", e),
            }
        }
    }
}

/// `rk4_stage`, one stage's straight-line rows on a system scaled by the stage's step fraction.
fn rk4_stage_fn(names: &Names, sys: &SymbolicSystem) -> TokenStream {
    let Names {
        core,
        ns_l,
        nc_l,
        nr_l,
        ..
    } = names;
    let (stage_statements, stage_uses_h) = stage_statements(sys);
    let allow_h = allow_unused(stage_uses_h);
    let allow_s = allow_unused(sys.a.nonzero_count() > 0);
    let allow_stage_u = allow_unused(uses(&[&sys.bu]));
    let allow_stage_w = allow_unused(uses(&[&sys.bw]));
    // The road velocities are an argument only where they enter (`Names::rates`).
    let rate_arg = if names.rates {
        quote!(w_rate: &[f64; #nr_l],)
    } else {
        quote!()
    };
    quote! {
        /// `base + h (A s + Bu u + Bw w + Bw_rate w')`, with `self` scaled by `h` (see `scaled`): an RK4
        /// stage.
        #[inline(always)]
        fn rk4_stage(
            &self,
            #allow_h h: f64,
            base: &[f64; #ns_l],
            #allow_s s: &[f64; #ns_l],
            #allow_stage_u u: &[f64; #nc_l],
            #allow_stage_w w: &[f64; #nr_l],
            #rate_arg
        ) -> [f64; #ns_l] {
            use #core::system::runtime::fmadd;
            let mut out = [0.0; #ns_l];
            #(#stage_statements)*
            out
        }
    }
}

/// The `...Rk4` type and its `step`.
pub(crate) fn rk4_type(names: &Names) -> TokenStream {
    let Names {
        core,
        model_name,
        system_ty,
        rk4_ty,
        ns_l,
        nc_l,
        nr_l,
        ..
    } = names;
    let (step_doc, rate_arg, [r0, r1, r2]) = if names.rates {
        (
            " One classical Runge-Kutta step: the control held over the step, the roads `w` and their\n velocities `w_rate` (a damper ends on a road, so they enter the derivative) given at the step's\n start, middle and end, as `Simulation` samples them and the system's `rk4_step` takes them.",
            quote!(w_rate: &[[f64; #nr_l]; 3]),
            [
                quote!(, &w_rate[0]),
                quote!(, &w_rate[1]),
                quote!(, &w_rate[2]),
            ],
        )
    } else {
        (
            " One classical Runge-Kutta step: the control held over the step, the road given at the step's\n start, middle and end (no road velocity enters this model's derivative), as the system's\n `rk4_step` computes it.",
            quote!(),
            [quote!(), quote!(), quote!()],
        )
    };
    let step_doc = doc_lines(step_doc);
    let rk4_doc = format!(
        " Classical Runge-Kutta steps of one length for the `{model_name}` model: the derivative's coefficients multiplied by each stage's step fraction once, so that a step is four straight-line stages."
    );
    quote! {
        #[doc = #rk4_doc]
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
        pub struct #rk4_ty {
            dt: f64,
            half_dt: f64,
            sixth_dt: f64,
            half: #system_ty,
            full: #system_ty,
            sixth: #system_ty,
        }

        impl #rk4_ty {
            /// The step length.
            pub fn dt(&self) -> f64 {
                self.dt
            }

            #step_doc
            #[inline]
            pub fn step(&self, x: &mut [f64; #ns_l], u: &[f64; #nc_l], w: &[[f64; #nr_l]; 3], #rate_arg) {
                let x0: &[f64; #ns_l] = x;
                // The stages s = x + h k: k1 at x, k2 at s1, k3 at s2, k4 at s3.
                let s1 = self.half.rk4_stage(self.half_dt, x0, x0, u, &w[0] #r0);
                let s2 = self.half.rk4_stage(self.half_dt, x0, &s1, u, &w[1] #r1);
                let s3 = self.full.rk4_stage(self.dt, x0, &s2, u, &w[1] #r1);
                // x + dt/6 (k1 + 2 k2 + 2 k3) = (s1 - x + s3) / 3 + 2 s2 / 3; the last stage adds dt/6 k4.
                let mut base = [0.0; #ns_l];
                for i in 0..#ns_l {
                    base[i] = #core::system::runtime::fmadd(1.0 / 3.0, s1[i] - x0[i] + s3[i], (2.0 / 3.0) * s2[i]);
                }
                *x = self.sixth.rk4_stage(self.sixth_dt, &base, &s3, u, &w[2] #r2);
            }
        }
    }
}
