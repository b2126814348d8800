//! The engine choice: work generic over [`StateSpace`] ([`Visitor`]) runs on a built-in model's generated,
//! fixed-size type when a [`Registry`] has one, else on the run-time evaluator.

use crate::model::ParameterError;
use crate::system::state_space::StateSpace;

/// Work to do on a state space, whatever its concrete type.
pub trait Visitor {
    /// What the work returns.
    type Output;
    /// Does the work on the system.
    fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output;
}

/// A built-in model: its name (as used on the command line), its file name and its text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuiltinModel {
    /// The name used on the command line, e.g. `quarter-7dof`.
    pub name: &'static str,
    /// The file under `models/`.
    pub file: &'static str,
    /// The model text.
    pub text: &'static str,
}

/// Which code computes a run: the type generated for a built-in model, or the run-time evaluator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// The fixed-size type `qov::model!` generated.
    Generated,
    /// The run-time evaluator of the symbolic system (any model file).
    Runtime,
}

impl Engine {
    /// `generated` or `runtime`.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Generated => "generated",
            Engine::Runtime => "runtime",
        }
    }
}

/// The built-in models and their generated types (`qov-models` provides the registry of qov's own).
pub trait Registry {
    /// Every built-in model, in the order they are listed.
    fn builtins() -> &'static [BuiltinModel];

    /// Runs `visitor` on the generated system of the built-in model `name` with parameters set by name, or
    /// returns `None` when `name` has no generated type.
    fn with_generated<'a, V: Visitor>(
        name: &str,
        parameters: impl IntoIterator<Item = (&'a str, f64)>,
        visitor: V,
    ) -> Option<Result<V::Output, ParameterError>>;

    /// Looks a built-in model up by name (`quarter-7dof`; `quarter_7dof` is accepted too).
    fn builtin(name: &str) -> Option<&'static BuiltinModel> {
        let name = name.replace('_', "-");
        Self::builtins().iter().find(|m| m.name == name)
    }
}

/// No built-in models: every model runs on the run-time evaluator.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoBuiltins;

impl Registry for NoBuiltins {
    fn builtins() -> &'static [BuiltinModel] {
        &[]
    }

    fn with_generated<'a, V: Visitor>(
        _: &str,
        _: impl IntoIterator<Item = (&'a str, f64)>,
        _: V,
    ) -> Option<Result<V::Output, ParameterError>> {
        None
    }
}
