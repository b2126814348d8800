//! Parameter sets: a value for every parameter of a model, set by name and checked against its unit.

use crate::lang::diagnostic::did_you_mean;
use crate::model::Model;

/// Why a parameter assignment was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterError {
    /// No parameter has this name.
    #[error("unknown parameter `{name}` in model `{model}`{}", hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    Unknown {
        /// The name given.
        name: String,
        /// The model's name.
        model: String,
        /// A suggestion.
        hint: Option<String>,
    },
    /// The value is not allowed for what the parameter is.
    #[error("{reason}")]
    Invalid {
        /// The parameter.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A derived parameter (`param NAME = EXPR UNIT`): it follows its base parameters and is not set.
    #[error("{}", derived_message(name, expression, bases))]
    Derived {
        /// The derived parameter.
        name: String,
        /// Its expression.
        expression: String,
        /// The parameters it is computed from.
        bases: Vec<String>,
    },
    /// A parameter set made for another model.
    #[error("the parameter set is not one of model `{model}`: its parameters differ")]
    OtherModel {
        /// The model's name.
        model: String,
    },
    /// The text is not `NAME=VALUE`.
    #[error("`{text}` is not NAME=VALUE with a finite number as VALUE (e.g. `ksp=25000`)")]
    Malformed {
        /// The text given.
        text: String,
    },
}

/// Why a derived parameter is not set, and what to set instead.
fn derived_message(name: &str, expression: &str, bases: &[String]) -> String {
    if bases.is_empty() {
        format!(
            "parameter `{name}` is derived (`{name} = {expression}`), a constant; change it in the model"
        )
    } else {
        format!(
            "parameter `{name}` is derived from {} (`{name} = {expression}`); set {} instead",
            bases.join(", "),
            bases.join(" or ")
        )
    }
}

/// Values for every parameter of one model, in declaration order.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSet {
    /// Shared between the sets cloned from one (a sweep clones one per run).
    names: std::sync::Arc<[String]>,
    values: Vec<f64>,
}

impl ParameterSet {
    /// The model's default values.
    pub fn defaults(model: &Model) -> Self {
        ParameterSet {
            names: model.parameters.iter().map(|p| p.name.clone()).collect(),
            values: model.default_values(),
        }
    }

    /// Sets one parameter, checking the name and that the value suits what the model uses it as.
    pub fn set(&mut self, model: &Model, name: &str, value: f64) -> Result<(), ParameterError> {
        let Some(i) = model.parameter_index(name) else {
            if let Some(d) = model.derived.iter().find(|d| d.name == name) {
                return Err(ParameterError::Derived {
                    name: name.to_string(),
                    expression: d.value.text.clone(),
                    bases: d
                        .value
                        .reads
                        .iter()
                        .map(|&j| model.parameters[j].name.clone())
                        .collect(),
                });
            }
            return Err(ParameterError::Unknown {
                name: name.to_string(),
                model: model.name.clone(),
                hint: did_you_mean(name, self.names.iter().map(String::as_str))
                    .or_else(|| Some(format!("its parameters are: {}", self.names.join(", ")))),
            });
        };
        model.parameters[i]
            .role
            .check(name, value)
            .map_err(|reason| ParameterError::Invalid {
                name: name.to_string(),
                reason,
            })?;
        let previous = std::mem::replace(&mut self.values[i], value);
        // Coefficient expressions that read it must still suit their elements.
        for e in model
            .elements
            .iter()
            .filter(|e| e.coefficient.parameter.is_none())
        {
            if !e.coefficient.reads(i) {
                continue;
            }
            let v = e.coefficient.value(&self.values);
            if let Err(why) =
                crate::model::validate::coefficient_check(e.kind, &e.coefficient.text, v)
            {
                self.values[i] = previous;
                return Err(ParameterError::Invalid {
                    name: name.to_string(),
                    reason: format!("with `{name}` = {value}, {why}"),
                });
            }
        }
        Ok(())
    }

    /// The value of a derived parameter by name, computed from these values.
    pub fn derived(&self, model: &Model, name: &str) -> Option<f64> {
        model
            .derived
            .iter()
            .find(|d| d.name == name)
            .map(|d| d.value.value(&self.values))
    }

    /// Applies an assignment written `NAME=VALUE`.
    pub fn assign(&mut self, model: &Model, text: &str) -> Result<(), ParameterError> {
        let malformed = || ParameterError::Malformed {
            text: text.to_string(),
        };
        let (name, value) = text.split_once('=').ok_or_else(malformed)?;
        let value: f64 = value.trim().parse().map_err(|_| malformed())?;
        if !value.is_finite() {
            return Err(ParameterError::Invalid {
                name: name.trim().to_string(),
                reason: format!(
                    "parameter `{}` must be a finite number, found {value}",
                    name.trim()
                ),
            });
        }
        self.set(model, name.trim(), value)
    }

    /// The value of a parameter by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i])
    }

    /// All values, in declaration order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// (name, value) pairs in declaration order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.values.iter().copied())
    }

    /// A lookup closure for evaluating expressions.
    pub fn lookup(&self) -> impl Fn(&str) -> f64 + '_ {
        move |name| self.get(name).unwrap_or(f64::NAN)
    }
}
