//! qov's built-in models: the `.qov` files under `models/`, embedded, and a registry to look them up.
#![forbid(unsafe_code)]

use qov_core::model::ParameterError;
pub use qov_core::system::engine::{BuiltinModel, Visitor};

/// Declares the built-in models, each once as `"name" => Type, "file.qov";`: the generated types
/// (`qov_derive::model!`, the file relative to this crate's manifest), [`BUILTIN`] in the listed order and
/// the dispatch of [`with_generated`].
macro_rules! builtin_models {
    ($($name:literal => $ty:ident, $file:literal;)*) => {
        $(qov_derive::model!($file, name = $ty);)*

        /// Every built-in model, in the order `qov list` shows them.
        pub const BUILTIN: &[BuiltinModel] = &[
            $(BuiltinModel {
                name: $name,
                file: concat!("models/", $file),
                text: include_str!(concat!("../", $file)),
            },)*
        ];

        /// Runs `visitor` on the generated system of the built-in model `name` with parameters set by name, or
        /// returns `None` when `name` is not a built-in model (use the run-time evaluator then).
        pub fn with_generated<'a, V: Visitor>(
            name: &str,
            parameters: impl IntoIterator<Item = (&'a str, f64)>,
            visitor: V,
        ) -> Option<Result<V::Output, ParameterError>> {
            match name.replace('_', "-").as_str() {
                $($name => {
                    let mut p = <$ty>::default();
                    for (n, v) in parameters {
                        if let Err(e) = p.set(n, v) {
                            return Some(Err(e));
                        }
                    }
                    Some(Ok(visitor.visit(&p.system())))
                })*
                _ => None,
            }
        }
    };
}

builtin_models! {
    "quarter-2dof" => Quarter2Dof, "quarter-2dof.qov";
    "quarter-3dof" => Quarter3Dof, "quarter-3dof.qov";
    "quarter-7dof" => Quarter7Dof, "quarter-7dof.qov";
    "half-car" => HalfCar, "half-car.qov";
    "full-car" => FullCar, "full-car.qov";
    "full-car-passenger" => FullCarPassenger, "full-car-passenger.qov";
}

/// The paper's 2/3/7-DOF comparison (section 5.3): the lumped reductions and the full quarter vehicle, smallest
/// first; they carry the same vehicle and the same total mass.
pub const PAPER_REDUCTIONS: [&str; 3] = ["quarter-2dof", "quarter-3dof", "quarter-7dof"];

/// Looks a built-in model up by name (`quarter-7dof`; `quarter_7dof` is accepted too).
pub fn builtin(name: &str) -> Option<&'static BuiltinModel> {
    let name = name.replace('_', "-");
    BUILTIN.iter().find(|m| m.name == name)
}

/// qov's built-in models and their generated types, for [`qov_core::Plant`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Builtins;

impl qov_core::system::engine::Registry for Builtins {
    fn builtins() -> &'static [BuiltinModel] {
        BUILTIN
    }

    fn with_generated<'a, V: Visitor>(
        name: &str,
        parameters: impl IntoIterator<Item = (&'a str, f64)>,
        visitor: V,
    ) -> Option<Result<V::Output, ParameterError>> {
        with_generated(name, parameters, visitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use qov_core::system::state_space::StateSpace;

    #[test]
    fn every_builtin_model_has_a_generated_type() {
        struct States;
        impl Visitor for States {
            type Output = usize;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> usize {
                system.state_names().len()
            }
        }
        for m in BUILTIN {
            let model = qov_core::load(m.file, m.text).unwrap();
            let states = with_generated(m.name, [], States)
                .expect("generated")
                .unwrap();
            assert_eq!(states, model.state_count(), "{}", m.name);
        }
        assert!(with_generated("no-such-model", [], States).is_none());
        assert!(
            with_generated("quarter-2dof", [("ms", -1.0)], States)
                .unwrap()
                .is_err()
        );
    }

    #[test]
    fn every_builtin_model_validates() {
        for m in BUILTIN {
            let model = qov_core::load(m.file, m.text).unwrap_or_else(|d| panic!("{}", d.render()));
            assert_eq!(model.name.replace('_', "-"), m.name);
        }
    }
}
