//! The generated code agrees with the run-time evaluator, and the generated derivative and outputs agree
//! with the dense matrix products, for every built-in model, at default and perturbed parameters.

use proptest::prelude::*;
use qov_core::model::ParameterSet;
use qov_core::system::state_space::{Input, RuntimeModel, StateSpace};
use qov_models::{
    FullCar, FullCarPassenger, HalfCar, Quarter2Dof, Quarter3Dof, Quarter7Dof, builtin,
};

/// Relative agreement: |a - b| <= tol * max(1, |a|, |b|).
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
}

fn assert_matrix_eq(
    name: &str,
    generated: &[f64],
    runtime: &nalgebra::DMatrix<f64>,
    rows: usize,
    cols: usize,
) {
    assert_eq!(runtime.nrows(), rows, "{name} rows");
    assert_eq!(runtime.ncols(), cols, "{name} cols");
    for c in 0..cols {
        for r in 0..rows {
            let g = generated[c * rows + r];
            let e = runtime[(r, c)];
            assert!(
                close(g, e, 1e-12),
                "{name}[{r},{c}]: generated {g} vs run-time {e}"
            );
        }
    }
}

macro_rules! agreement_tests {
    ($module:ident, $ty:ty, $builtin:literal) => {
        mod $module {
            use super::*;

            fn runtime(values: &[f64]) -> RuntimeModel {
                let b = builtin($builtin).unwrap();
                let model = qov_core::load(b.file, b.text).unwrap();
                let sys = qov_core::assembly::assemble(&model).unwrap();
                let mut params = ParameterSet::defaults(&model);
                for (p, v) in model.parameters.iter().zip(values) {
                    params.set(&model, &p.name, *v).unwrap();
                }
                RuntimeModel::new(&sys, &params)
            }

            fn check_matrices(p: &$ty) {
                let rt = runtime(&p.parameter_values()).numeric();
                let (s, c, w, o) = (<$ty>::STATES, <$ty>::CONTROLS, <$ty>::ROADS, <$ty>::OUTPUTS);
                assert_matrix_eq("A", p.a().as_slice(), &rt.a, s, s);
                assert_matrix_eq("Bu", p.bu().as_slice(), &rt.bu, s, c);
                assert_matrix_eq("Bw", p.bw().as_slice(), &rt.bw, s, w);
                assert_matrix_eq("C", p.c().as_slice(), &rt.c, o, s);
                assert_matrix_eq("Du", p.du().as_slice(), &rt.du, o, c);
                assert_matrix_eq("Dw", p.dw().as_slice(), &rt.dw, o, w);
                // The generated type's own StateSpace::numeric() is built from the same matrices.
                let own = p.system().numeric();
                let own_a: Vec<f64> = own.a.iter().copied().collect();
                assert_matrix_eq("numeric() A", &own_a, &rt.a, s, s);
            }

            #[test]
            fn defaults_match_the_model_file() {
                let b = builtin($builtin).unwrap();
                let model = qov_core::load(b.file, b.text).unwrap();
                let p = <$ty>::default();
                assert_eq!(p.parameter_values().to_vec(), model.default_values());
                assert_eq!(<$ty>::STATES, model.state_count());
                assert_eq!(<$ty>::STATE_NAMES.to_vec(), model.state_names());
                check_matrices(&p);
            }

            proptest! {
                #![proptest_config(ProptestConfig::with_cases(64))]

                #[test]
                fn perturbed_parameters_agree(scales in prop::collection::vec(0.5f64..2.0, <$ty>::PARAMETERS)) {
                    let base = <$ty>::default().parameter_values();
                    let mut values = base;
                    for (v, s) in values.iter_mut().zip(&scales) {
                        *v *= s;
                    }
                    check_matrices(&<$ty>::from_parameter_values(&values));
                }

                #[test]
                fn derivative_and_outputs_equal_the_matrix_products(
                    x in prop::collection::vec(-1.0f64..1.0, <$ty>::STATES),
                    u in prop::collection::vec(-5000.0f64..5000.0, <$ty>::CONTROLS),
                    w in prop::collection::vec(-0.1f64..0.1, <$ty>::ROADS),
                    scale in 0.5f64..2.0,
                ) {
                    let mut p = <$ty>::default();
                    let name = <$ty>::PARAMETER_NAMES[0];
                    let v = p.parameter_values()[0] * scale;
                    p.set(name, v).unwrap();
                    let sys = p.system();
                    let xs: [f64; <$ty>::STATES] = x.clone().try_into().unwrap();
                    let us: [f64; <$ty>::CONTROLS] = u.clone().try_into().unwrap();
                    let ws: [f64; <$ty>::ROADS] = w.clone().try_into().unwrap();
                    let dx = sys.derivative(&xs, &us, &ws);
                    let xv = nalgebra::SVector::<f64, { <$ty>::STATES }>::from_column_slice(&x);
                    let uv = nalgebra::SVector::<f64, { <$ty>::CONTROLS }>::from_column_slice(&u);
                    let wv = nalgebra::SVector::<f64, { <$ty>::ROADS }>::from_column_slice(&w);
                    let expected = p.a() * xv + p.bu() * uv + p.bw() * wv;
                    for i in 0..<$ty>::STATES {
                        prop_assert!(close(dx[i], expected[i], 1e-12), "dx[{}] {} vs {}", i, dx[i], expected[i]);
                    }
                    // Through the trait, too.
                    let input = Input { controls: &u, roads: &w, road_rates: &[] };
                    let mut dx2 = sys.zero_state();
                    StateSpace::derivative(&sys, &xs, &input, &mut dx2);
                    prop_assert_eq!(dx, dx2);
                    // And the run-time evaluator on the same inputs.
                    let rt = runtime(&p.parameter_values());
                    let mut dx3 = rt.zero_state();
                    rt.derivative(&x, &input, &mut dx3);
                    for i in 0..<$ty>::STATES {
                        prop_assert!(close(dx[i], dx3[i], 1e-12));
                    }
                    let mut y = sys.zero_output();
                    StateSpace::outputs(&sys, &xs, &input, &mut y);
                    let y_expected = p.c() * xv + p.du() * uv + p.dw() * wv;
                    for i in 0..<$ty>::OUTPUTS {
                        prop_assert!(close(y[i], y_expected[i], 1e-12), "y[{}] {} vs {}", i, y[i], y_expected[i]);
                    }
                }
            }
        }
    };
}

agreement_tests!(quarter_2dof, Quarter2Dof, "quarter-2dof");
agreement_tests!(quarter_3dof, Quarter3Dof, "quarter-3dof");
agreement_tests!(quarter_7dof, Quarter7Dof, "quarter-7dof");
agreement_tests!(half_car, HalfCar, "half-car");
agreement_tests!(full_car, FullCar, "full-car");
agreement_tests!(full_car_passenger, FullCarPassenger, "full-car-passenger");

#[test]
fn symbolic_constants_are_the_assembly_text() {
    let b = builtin("quarter-7dof").unwrap();
    let model = qov_core::load(b.file, b.text).unwrap();
    let sys = qov_core::assembly::assemble(&model).unwrap();
    let expected: Vec<(usize, usize, String)> = sys
        .a
        .nonzeros()
        .map(|(r, c, e)| (r, c, e.to_text()))
        .collect();
    let generated: Vec<(usize, usize, String)> = Quarter7Dof::A_SYMBOLIC
        .iter()
        .map(|(r, c, t)| (*r, *c, t.to_string()))
        .collect();
    assert_eq!(generated, expected);
    // docs/paper-model.md's table has 45 nonzeros: 7 ones, 38 coefficients.
    assert_eq!(Quarter7Dof::A_SYMBOLIC.len(), 45);
}

#[test]
fn set_rejects_bad_values_and_names() {
    let mut p = Quarter7Dof::default();
    assert!(p.set("m1", -1.0).is_err());
    assert!(p.set("m1", f64::NAN).is_err());
    assert!(p.set("c1", -1.0).is_err());
    assert!(p.set("c1", 0.0).is_ok());
    assert!(p.set("nope", 1.0).is_err());
    assert!(p.validate().is_ok());
}
