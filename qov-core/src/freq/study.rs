//! A frequency study: every controller's response of every output to the road (the exact linear
//! response for the passive suspension, the controller-in-the-loop sine sweep for a switching controller
//! or on request), the outputs' units, the paper's criteria per suspension corner with each peak's change
//! against passive, and notes on what could not be judged; and the random-road RMS study from the
//! spectral density. Computed by [`Plant::frequency_study`](crate::Plant::frequency_study) and
//! [`Plant::random_road_study`](crate::Plant::random_road_study); plain data, for any rendering.

use crate::freq::criteria::{CornerCriteria, CriteriaError, CriteriaTable};
use crate::freq::frequency::{FrequencyError, Transmissibility};
use crate::freq::sine_sweep::Convergence;
use crate::freq::spectral::{RmsResult, RoadChannels};
use crate::model::{DofKind, Measure, Model, Place};
use crate::time::control::{Law, Limits};
use crate::time::controller_spec::{ControllerKind, ControllerSpec};

/// The most frequencies a study computes the responses at (each is a row of every response table).
pub const MAX_FREQUENCY_POINTS: usize = 100_000;

/// The most frequencies a study's sine sweep simulates (each is a simulation until periodic).
pub const MAX_SWEEP_FREQUENCIES: usize = 10_000;

/// What a frequency study computes: the controllers, the frequencies, the input and the ratios.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyStudy {
    /// The controllers, in order; the first is the study's headline. An unset setting falls back on the
    /// plant's parameter-file `[controller]` table, then on the model's parameters.
    pub controllers: Vec<ControllerSpec>,
    /// Answer the passive controller with the sine sweep too, instead of the exact linear response.
    pub simulate: bool,
    /// The frequencies, Hz.
    pub frequencies: Vec<f64>,
    /// Amplitude A0 of the sine road input zr = A0 sin(w t), m; also the deflection criterion's scale.
    pub amplitude: f64,
    /// The input, a road or an actuator force by name; `None` for the model's first road.
    pub input: Option<String>,
    /// Ratios of two outputs' responses to add, as (numerator, denominator) output names.
    pub ratios: Vec<(String, String)>,
    /// How many times each linear response is computed for its timing (the median is reported).
    pub repeat: usize,
}

impl Default for FrequencyStudy {
    /// Passive alone, no frequencies yet, A0 = 0.015 m, the first road, one timing run.
    fn default() -> Self {
        FrequencyStudy {
            controllers: vec![ControllerSpec::passive()],
            simulate: false,
            frequencies: Vec::new(),
            amplitude: 0.015,
            input: None,
            ratios: Vec::new(),
            repeat: 1,
        }
    }
}

impl FrequencyStudy {
    /// How controller `spec` (its kind resolved against `defaults`) is answered: the sine sweep for a
    /// switching law, or for passive with [`FrequencyStudy::simulate`]; else the exact linear response.
    pub fn method_of(&self, spec: &ControllerSpec, defaults: &ControllerSpec) -> ResponseMethod {
        let kind = spec
            .kind
            .or(defaults.kind)
            .unwrap_or(ControllerKind::Passive);
        if kind == ControllerKind::Passive && !self.simulate {
            ResponseMethod::Linear
        } else {
            ResponseMethod::SineSweep
        }
    }
}

/// A progress report for the sine sweeps, called as each frequency is done (as
/// [`sine_sweep::run`](crate::freq::sine_sweep::run) calls it).
pub type SweepProgress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// How one controller's response was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResponseMethod {
    /// The exact linear response (actuator force zero).
    Linear,
    /// The controller-in-the-loop sine sweep.
    SineSweep,
}

impl ResponseMethod {
    /// Its name in the output: `linear` or `sine_sweep`.
    pub fn name(self) -> &'static str {
        match self {
            ResponseMethod::Linear => "linear",
            ResponseMethod::SineSweep => "sine_sweep",
        }
    }
}

/// One controller's response in a study.
#[derive(Debug, Clone)]
pub struct ControllerResponse {
    /// The law's name: `passive`, `skyhook`, `groundhook` or `hybrid`.
    pub name: &'static str,
    /// How it was obtained.
    pub method: ResponseMethod,
    /// The control law, every gain resolved.
    pub law: Law,
    /// Its limits.
    pub limits: Limits,
    /// Magnitude and phase of every output (and every ratio) per unit input.
    pub table: Transmissibility,
    /// Per frequency, how the sine sweep became periodic (empty for the linear response).
    pub convergence: Vec<Convergence>,
    /// The criteria of every judged corner, in corner order.
    pub criteria: Vec<CornerCriteria>,
    /// Wall time of the computation, s: the median of the timed runs (the whole sweep for a sine sweep).
    pub seconds: f64,
    /// Wall time of the first run, s.
    pub first_seconds: f64,
    /// How many runs were timed (a sine sweep runs once).
    pub runs: usize,
}

impl ControllerResponse {
    /// The sine sweep's integration steps over every frequency (0 for the linear response).
    pub fn steps(&self) -> usize {
        self.convergence.iter().map(Convergence::steps).sum()
    }
}

/// A frequency study's results.
#[derive(Debug, Clone)]
pub struct StudyResult {
    /// The model's name.
    pub model: String,
    /// The input's name.
    pub input: String,
    /// Whether the input is a road (else an actuator force).
    pub input_is_road: bool,
    /// The sine input's amplitude A0, m.
    pub amplitude: f64,
    /// Every controller's response, in the study's order (at least one).
    pub responses: Vec<ControllerResponse>,
    /// Per output of the first response's table (ratios last): its unit per unit input, e.g. `m/m`.
    pub units: Vec<String>,
    /// The criteria of every controller at every judged corner, with the changes against passive.
    pub criteria: CriteriaTable,
    /// What could not be judged or needs saying, for people.
    pub notes: Vec<String>,
}

impl StudyResult {
    /// The first controller's response: the study's headline.
    pub fn first(&self) -> &ControllerResponse {
        &self.responses[0]
    }

    /// Whether any response was sampled by the sine sweep.
    pub fn sampled(&self) -> bool {
        self.responses
            .iter()
            .any(|r| r.method == ResponseMethod::SineSweep)
    }
}

/// A random-road RMS study's results: the RMS of the standard outputs and what they are.
#[derive(Debug, Clone)]
pub struct RmsStudy {
    /// The RMS of every output, the road and the quadrature.
    pub result: RmsResult,
    /// Per output, its SI unit.
    pub units: Vec<String>,
    /// Per output, what it is, for people.
    pub descriptions: Vec<String>,
    /// The road channels' delays and tracks.
    pub channels: RoadChannels,
    /// Wall time of the integration, s.
    pub seconds: f64,
}

/// The message of [`StudyError::NoRoadInput`]: which input to name, or that nothing drives the model.
fn no_road_input(model: &str, inputs: &[String]) -> String {
    if inputs.is_empty() {
        format!(
            "model `{model}` has no road input and no actuator, so nothing drives it; add a `road` \
             line and a spring or damper to it, or an `actuator`"
        )
    } else {
        format!(
            "model `{model}` has no road input; name an actuator as the input (its inputs: {})",
            inputs.join(", ")
        )
    }
}

/// Why a frequency study was refused.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// No input was named and the model has no road.
    #[error("{}", no_road_input(model, inputs))]
    NoRoadInput {
        /// The model's name.
        model: String,
        /// Its inputs.
        inputs: Vec<String>,
    },
    /// The input named is not the model's.
    #[error("the input: {0}")]
    Input(FrequencyError),
    /// A sine sweep was asked for with an actuator force as the input: the sweep drives the road.
    #[error("the sine sweep drives the road, not the actuator force `{input}`")]
    SweepOfForce {
        /// The input named.
        input: String,
    },
    /// A sine sweep drives every road channel at once, its response given against the first channel.
    #[error(
        "the sine sweep's response is given against the first road channel `{first}`, not `{input}`"
    )]
    SweepInputNotFirst {
        /// The first road channel.
        first: String,
        /// The input named.
        input: String,
    },
    /// A ratio of two outputs names an output that is not there.
    #[error("the ratio {numerator}/{denominator}: {source}")]
    Ratio {
        /// The numerator's output name.
        numerator: String,
        /// The denominator's output name.
        denominator: String,
        /// Why.
        source: FrequencyError,
    },
    /// The criteria could not be evaluated.
    #[error("cannot evaluate the criteria: {0}")]
    Criteria(CriteriaError),
    /// More frequencies than a study computes.
    #[error(
        "{points} frequencies is more than the limit of {max}; use fewer points (--points) or split the range into several studies (--from, --to)"
    )]
    TooManyFrequencies {
        /// The frequencies asked for.
        points: usize,
        /// The limit, [`MAX_FREQUENCY_POINTS`].
        max: usize,
    },
    /// More frequencies than a sine sweep simulates.
    #[error(
        "the sine sweep simulates each frequency until periodic: {points} frequencies is more than its limit of {max}; use fewer points (--points) or split the range into several studies (--from, --to)"
    )]
    TooManySweepFrequencies {
        /// The frequencies asked for.
        points: usize,
        /// The limit, [`MAX_SWEEP_FREQUENCIES`].
        max: usize,
    },
}

/// The SI unit of an output's measure (before dividing by the input's): `m`, `rad`, `m/s^2`, `N`, ...
pub fn unit_of(model: &Model, measure: &Measure) -> String {
    let length = |p: &Place| match p.kinematics.dofs.as_slice() {
        [(j, _)] if p.kinematics.road.is_none() && model.dofs[*j].kind != DofKind::Heave => "rad",
        _ => "m",
    };
    match measure {
        Measure::Displacement(p) => length(p).to_string(),
        Measure::Velocity(p) => format!("{}/s", length(p)),
        Measure::Acceleration(p) => format!("{}/s^2", length(p)),
        Measure::Deflection(..) => "m".into(),
        Measure::ElementForce(_) | Measure::ActuatorForce(_) => "N".into(),
    }
}

/// The unit of the ratio `numerator/denominator` of two outputs of `outputs` with units `units` (each
/// per unit input `/per`): `1` when they agree.
pub fn ratio_unit(
    outputs: &[String],
    units: &[String],
    per: &str,
    numerator: &str,
    denominator: &str,
) -> String {
    let unit = |name: &str| {
        let i = outputs.iter().position(|o| o == name).unwrap_or(0);
        units.get(i).map_or(String::new(), |u| {
            u.trim_end_matches(&format!("/{per}")).to_string()
        })
    };
    let (a, b) = (unit(numerator), unit(denominator));
    if a == b {
        "1".to_string()
    } else {
        format!("{a}/{b}")
    }
}

#[cfg(test)]
mod tests {
    use super::StudyError;

    #[test]
    fn a_model_without_road_or_actuator_is_told_what_drives_nothing() {
        let none = StudyError::NoRoadInput {
            model: "m".into(),
            inputs: Vec::new(),
        }
        .to_string();
        assert!(none.contains("nothing drives it"), "{none}");
        assert!(!none.contains("()") && !none.contains(": )"), "{none}");
        let some = StudyError::NoRoadInput {
            model: "m".into(),
            inputs: vec!["fa".into(), "fb".into()],
        }
        .to_string();
        assert!(some.ends_with("(its inputs: fa, fb)"), "{some}");
    }
}
