//! The controller-spec grammar: `KIND` or `KIND:key=value,...` (`skyhook:csky=5000,variant=paper`,
//! `hybrid:csky=4000,cgnd=2000,alpha=0.7,semi_active=true,max_force=1500`), and the layering of settings
//! (the command line's flags over a parameter file's `[controller]` table over the model's `csky` and
//! `cgnd` parameters) into a [`Law`] and its [`Limits`].

use crate::lang::diagnostic::did_you_mean;
use crate::model::ParameterSet;
use crate::time::control::{Law, Limits, SkyhookVariant};
use std::fmt;
use std::str::FromStr;

/// The control laws, as written in a spec.
pub const CONTROLLER_KINDS: [&str; 4] = ["passive", "skyhook", "groundhook", "hybrid"];

/// The settings of a controller spec.
pub const CONTROLLER_SETTINGS: [&str; 7] = [
    "kind",
    "csky",
    "cgnd",
    "alpha",
    "variant",
    "semi_active",
    "max_force",
];

/// Which control law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// No actuator force.
    Passive,
    /// Skyhook: fd = csky * vs when switched on.
    Skyhook,
    /// Groundhook: fd = -cgnd * vu when the damper can realise it.
    Groundhook,
    /// alpha * skyhook + (1 - alpha) * groundhook.
    Hybrid,
}

impl ControllerKind {
    /// Its name in a spec.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Passive => "passive",
            ControllerKind::Skyhook => "skyhook",
            ControllerKind::Groundhook => "groundhook",
            ControllerKind::Hybrid => "hybrid",
        }
    }
}

/// Why a controller spec was refused, or could not be made into a law.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerSpecError {
    /// An unknown law.
    #[error("unknown controller `{name}`: use one of passive, skyhook, groundhook, hybrid{}",
        hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    UnknownKind {
        /// The name given.
        name: String,
        /// A suggestion.
        hint: Option<String>,
    },
    /// An unknown setting.
    #[error("unknown controller setting `{name}`; the settings are kind, csky, cgnd, alpha, variant, semi_active, max_force{}",
        hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    UnknownSetting {
        /// The setting given.
        name: String,
        /// A suggestion.
        hint: Option<String>,
    },
    /// A setting's value is of the wrong kind.
    #[error("controller setting `{name}` must be {expected}, found `{found}`")]
    BadValue {
        /// The setting.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The text given.
        found: String,
    },
    /// The text is not `key=value`.
    #[error("`{text}` in a controller spec is not key=value (e.g. `skyhook:csky=5000`)")]
    NotKeyValue {
        /// The text given.
        text: String,
    },
    /// A gain the law needs is set nowhere.
    #[error(
        "the skyhook gain is not set: give --csky (Ns/m), `csky` in the [controller] table, or a `csky` parameter in the model"
    )]
    MissingSkyhookGain,
}

/// A controller as specified: every setting optional, so that specs can be layered ([`ControllerSpec::or`])
/// before they are made into a law ([`ControllerSpec::law`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerSpec {
    /// The law (default passive).
    pub kind: Option<ControllerKind>,
    /// Skyhook gain, Ns/m (default: the model's `csky` parameter).
    pub csky: Option<f64>,
    /// Groundhook gain, Ns/m (default: the model's `cgnd` parameter, else csky).
    pub cgnd: Option<f64>,
    /// Hybrid weight of the skyhook part, 0 to 1 (default 0.5).
    pub alpha: Option<f64>,
    /// Skyhook switching condition (default classical).
    pub variant: Option<SkyhookVariant>,
    /// Semi-active constraint: drop any force the damper could not produce (default false).
    pub semi_active: Option<bool>,
    /// Saturation of the actuator force, N (default none).
    pub max_force: Option<f64>,
}

impl ControllerSpec {
    /// No actuator force.
    pub fn passive() -> Self {
        ControllerSpec {
            kind: Some(ControllerKind::Passive),
            ..Self::default()
        }
    }

    /// Skyhook with gain `csky` (Ns/m).
    pub fn skyhook(csky: f64) -> Self {
        ControllerSpec {
            kind: Some(ControllerKind::Skyhook),
            csky: Some(csky),
            ..Self::default()
        }
    }

    /// Groundhook with gain `cgnd` (Ns/m).
    pub fn groundhook(cgnd: f64) -> Self {
        ControllerSpec {
            kind: Some(ControllerKind::Groundhook),
            cgnd: Some(cgnd),
            ..Self::default()
        }
    }

    /// alpha * skyhook(csky) + (1 - alpha) * groundhook(cgnd).
    pub fn hybrid(csky: f64, cgnd: f64, alpha: f64) -> Self {
        ControllerSpec {
            kind: Some(ControllerKind::Hybrid),
            csky: Some(csky),
            cgnd: Some(cgnd),
            alpha: Some(alpha),
            ..Self::default()
        }
    }

    /// The same with the skyhook switching condition `variant`.
    pub fn variant(self, variant: SkyhookVariant) -> Self {
        ControllerSpec {
            variant: Some(variant),
            ..self
        }
    }

    /// The same under the semi-active constraint.
    pub fn semi_active(self) -> Self {
        ControllerSpec {
            semi_active: Some(true),
            ..self
        }
    }

    /// The same with the force saturated at `newtons`.
    pub fn max_force(self, newtons: f64) -> Self {
        ControllerSpec {
            max_force: Some(newtons),
            ..self
        }
    }

    /// Each setting of `self`, else of `fallback`.
    pub fn or(self, fallback: &ControllerSpec) -> Self {
        ControllerSpec {
            kind: self.kind.or(fallback.kind),
            csky: self.csky.or(fallback.csky),
            cgnd: self.cgnd.or(fallback.cgnd),
            alpha: self.alpha.or(fallback.alpha),
            variant: self.variant.or(fallback.variant),
            semi_active: self.semi_active.or(fallback.semi_active),
            max_force: self.max_force.or(fallback.max_force),
        }
    }

    /// Sets one setting from its text, as a spec or a parameter file's `[controller]` table gives it.
    pub fn set_text(&mut self, name: &str, value: &str) -> Result<(), ControllerSpecError> {
        let number = |name: &'static str| {
            value
                .trim()
                .parse::<f64>()
                .map_err(|_| ControllerSpecError::BadValue {
                    name,
                    expected: "a number",
                    found: value.to_string(),
                })
        };
        match name {
            "kind" | "controller" => self.kind = Some(parse_kind(value)?),
            "variant" => self.variant = Some(parse_variant(value)?),
            "semi_active" => {
                self.semi_active = Some(match value.trim() {
                    "" | "true" => true,
                    "false" => false,
                    _ => {
                        return Err(ControllerSpecError::BadValue {
                            name: "semi_active",
                            expected: "true or false",
                            found: value.to_string(),
                        });
                    }
                })
            }
            "csky" => self.csky = Some(number("csky")?),
            "cgnd" => self.cgnd = Some(number("cgnd")?),
            "alpha" => self.alpha = Some(number("alpha")?),
            "max_force" => self.max_force = Some(number("max_force")?),
            other => {
                return Err(ControllerSpecError::UnknownSetting {
                    name: other.to_string(),
                    hint: did_you_mean(other, CONTROLLER_SETTINGS.iter().copied()),
                });
            }
        }
        Ok(())
    }

    /// The law and limits: the settings given, else the model's `csky` and `cgnd` parameters in `params`,
    /// else the defaults (passive; groundhook gain = skyhook gain; alpha 0.5; classical skyhook).
    pub fn law(&self, params: &ParameterSet) -> Result<(Law, Limits), ControllerSpecError> {
        let variant = self.variant.unwrap_or_default();
        let csky = || {
            self.csky
                .or_else(|| params.get("csky"))
                .ok_or(ControllerSpecError::MissingSkyhookGain)
        };
        let cgnd = || match self.cgnd.or_else(|| params.get("cgnd")) {
            Some(v) => Ok(v),
            None => csky(),
        };
        let law = match self.kind.unwrap_or(ControllerKind::Passive) {
            ControllerKind::Passive => Law::Passive,
            ControllerKind::Skyhook => Law::Skyhook {
                gain: csky()?,
                variant,
            },
            ControllerKind::Groundhook => Law::Groundhook { gain: cgnd()? },
            ControllerKind::Hybrid => Law::Hybrid {
                sky_gain: csky()?,
                ground_gain: cgnd()?,
                alpha: self.alpha.unwrap_or(0.5),
                variant,
            },
        };
        let limits = Limits {
            semi_active: self.semi_active.unwrap_or(false),
            max_force: self.max_force,
        };
        Ok((law, limits))
    }
}

/// A law's name (`skyhook`; any case).
pub fn parse_kind(text: &str) -> Result<ControllerKind, ControllerSpecError> {
    match text.trim().to_ascii_lowercase().as_str() {
        "passive" => Ok(ControllerKind::Passive),
        "skyhook" => Ok(ControllerKind::Skyhook),
        "groundhook" => Ok(ControllerKind::Groundhook),
        "hybrid" => Ok(ControllerKind::Hybrid),
        other => Err(ControllerSpecError::UnknownKind {
            name: other.to_string(),
            hint: did_you_mean(other, CONTROLLER_KINDS.iter().copied()),
        }),
    }
}

/// A skyhook variant's name (`classical` or `paper`; any case).
pub fn parse_variant(text: &str) -> Result<SkyhookVariant, ControllerSpecError> {
    match text.trim().to_ascii_lowercase().as_str() {
        "classical" => Ok(SkyhookVariant::Classical),
        "paper" => Ok(SkyhookVariant::Paper),
        _ => Err(ControllerSpecError::BadValue {
            name: "variant",
            expected: "\"classical\" or \"paper\"",
            found: text.to_string(),
        }),
    }
}

impl FromStr for ControllerSpec {
    type Err = ControllerSpecError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (kind, rest) = text.split_once(':').unwrap_or((text, ""));
        let mut spec = ControllerSpec {
            kind: Some(parse_kind(kind)?),
            ..ControllerSpec::default()
        };
        for part in rest.split(',').filter(|s| !s.trim().is_empty()) {
            match part.split_once('=') {
                Some((k, v)) => spec.set_text(k.trim(), v)?,
                None if part.trim() == "semi_active" => spec.semi_active = Some(true),
                None => {
                    return Err(ControllerSpecError::NotKeyValue {
                        text: part.to_string(),
                    });
                }
            }
        }
        Ok(spec)
    }
}

impl fmt::Display for ControllerSpec {
    /// The spec as it would be written: `skyhook:csky=5000,semi_active=true`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.kind.unwrap_or(ControllerKind::Passive).name())?;
        let mut parts = Vec::new();
        for (name, value) in [
            ("csky", self.csky),
            ("cgnd", self.cgnd),
            ("alpha", self.alpha),
            ("max_force", self.max_force),
        ] {
            if let Some(v) = value {
                parts.push(format!("{name}={v}"));
            }
        }
        if let Some(v) = self.variant {
            parts.push(format!("variant={}", v.name()));
        }
        if let Some(s) = self.semi_active {
            parts.push(format!("semi_active={s}"));
        }
        if !parts.is_empty() {
            write!(f, ":{}", parts.join(","))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spec_reads_back_as_written() {
        let spec: ControllerSpec = "skyhook:csky=5000,variant=paper,semi_active"
            .parse()
            .unwrap();
        assert_eq!(
            spec,
            ControllerSpec::skyhook(5000.0)
                .variant(SkyhookVariant::Paper)
                .semi_active()
        );
        assert_eq!(spec.to_string().parse::<ControllerSpec>().unwrap(), spec);
    }

    #[test]
    fn bad_specs_name_the_fix() {
        let err = |t: &str| t.parse::<ControllerSpec>().unwrap_err().to_string();
        assert!(
            err("skyhok").contains("did you mean `skyhook`"),
            "{}",
            err("skyhok")
        );
        assert!(err("skyhook:cskyy=1").contains("did you mean `csky`"));
        assert!(err("skyhook:csky=fast").contains("must be a number"));
        assert!(err("skyhook:variant=odd").contains("\"classical\" or \"paper\""));
        assert!(err("skyhook:csky").contains("not key=value"));
    }

    #[test]
    fn layers_fill_each_other() {
        let flags = ControllerSpec {
            csky: Some(3000.0),
            ..ControllerSpec::default()
        };
        let file = ControllerSpec::hybrid(1000.0, 2000.0, 0.25);
        let both = flags.or(&file);
        assert_eq!(both.kind, Some(ControllerKind::Hybrid));
        assert_eq!(
            (both.csky, both.cgnd, both.alpha),
            (Some(3000.0), Some(2000.0), Some(0.25))
        );
    }
}
