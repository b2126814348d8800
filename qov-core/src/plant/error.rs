//! The one error type of the high-level API: every way a [`Plant`](crate::Plant) call can be refused.

use crate::Diagnostics;
use crate::assembly::AssembleError;
use crate::freq::frequency::FrequencyError;
use crate::freq::modal::ModalError;
use crate::freq::sine_sweep::SweepError;
use crate::freq::spectral::SpectralError;
use crate::freq::study::StudyError;
use crate::lang::diagnostic::UnknownName;
use crate::model::ParameterError;
use crate::model::parameter_file::ParameterFileError;
use crate::study::sweep::SweepStudyError;
use crate::system::numeric::NumericError;
use crate::time::control::ControlError;
use crate::time::controller_spec::ControllerSpecError;
use crate::time::road::RoadError;
use crate::time::road_spec::RoadSpecError;
use crate::time::run::PlanError;
use crate::time::simulate::SimulateError;

/// Why a high-level call was refused; each message names the place and the fix.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A model name that is neither a built-in model nor a file.
    #[error(
        "unknown model `{name}`: it is not a built-in model and no file of that name exists\n  built-in models: {builtins}{}\n  (a path to a .qov file works too, e.g. `./my-car.qov`)",
        hint.as_ref().map(|h| format!("\n  hint: {h}")).unwrap_or_default()
    )]
    UnknownModel {
        /// The name given.
        name: String,
        /// The built-in models, comma-separated.
        builtins: String,
        /// A suggestion.
        hint: Option<String>,
    },
    /// A model file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The model text has errors, each at its place.
    #[error("{}", .0.render())]
    Model(Box<Diagnostics>),
    /// The model validated but its equations could not be built.
    #[error("cannot assemble model `{model}`: {source}")]
    Assemble {
        /// The model's name.
        model: String,
        /// Why.
        source: AssembleError,
    },
    /// A road profile for a model that has no road input.
    #[error(
        "model `{model}` has no road input, so the road `{road}` would not drive it; use a flat road, or add a `road` line and a spring or damper to it"
    )]
    NoRoad {
        /// The model's name.
        model: String,
        /// The road asked for.
        road: String,
    },
    /// The paper's study compares passive and skyhook suspensions, so it needs an actuator.
    #[error(
        "model `{model}` has no actuator: the report compares passive and skyhook suspensions; add `actuator fd chassis -- wheel`"
    )]
    NoActuatorToCompare {
        /// The model's name.
        model: String,
    },
    /// A transmissibility asked of a model with no road input to drive.
    #[error(
        "model `{model}` has no road input, so there is no transmissibility to compute; add a `road` line and a spring or damper to it"
    )]
    NoRoadInput {
        /// The model's name.
        model: String,
    },
    /// A parameter assignment was refused.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// A parameter file was refused.
    #[error(transparent)]
    ParameterFile(#[from] ParameterFileError),
    /// A name (an output, a DOF, a tyre) is not the model's.
    #[error(transparent)]
    UnknownName(#[from] UnknownName),
    /// A road spec was refused.
    #[error(transparent)]
    Road(#[from] RoadSpecError),
    /// A controller spec was refused.
    #[error(transparent)]
    Controller(#[from] ControllerSpecError),
    /// The controller does not fit the model.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The simulation could not start or did not finish.
    #[error(transparent)]
    Simulate(#[from] SimulateError),
    /// Modal analysis failed.
    #[error(transparent)]
    Modal(#[from] ModalError),
    /// A frequency response failed.
    #[error(transparent)]
    Frequency(#[from] FrequencyError),
    /// A road channel's delay or profile is out of range.
    #[error(transparent)]
    RoadInput(#[from] RoadError),
    /// The controller-in-the-loop sine sweep could not run.
    #[error("sine sweep: {0}")]
    SineSweep(#[from] SweepError),
    /// A JSON output could not be written.
    #[error("cannot serialise the output: {0}")]
    Json(serde_json::Error),
    /// A random-road RMS failed.
    #[error(transparent)]
    Spectral(#[from] SpectralError),
    /// A frequency study was refused (its input, a ratio, the criteria).
    #[error(transparent)]
    Study(#[from] StudyError),
    /// The model's numbers at these parameter values cannot be computed with.
    #[error(transparent)]
    Numbers(Box<NumericError>),
    /// A parameter sweep was refused or stopped.
    #[error(transparent)]
    Sweep(#[from] SweepStudyError),
    /// A variant of a comparison is written wrong.
    #[error(
        "cannot read the variant `{spec}`: {reason}\n  (a variant is MODEL, MODEL:--set NAME=VALUE,NAME=VALUE or MODEL:PARAMETERS.toml)"
    )]
    Variant {
        /// The variant as given.
        spec: String,
        /// What is wrong, and the fix.
        reason: String,
    },
    /// One variant of a comparison was refused.
    #[error("variant `{label}`: {source}")]
    InVariant {
        /// The variant's label.
        label: String,
        /// Why.
        source: Box<Error>,
    },
    /// A run's road and timing would show nothing of the road (it ends before the event, the step
    /// steps over it or does not divide the duration).
    #[error(transparent)]
    Plan(PlanError),
}

impl From<PlanError> for Error {
    fn from(e: PlanError) -> Self {
        match e {
            PlanError::NoRoad { model, road } => Error::NoRoad { model, road },
            other => Error::Plan(other),
        }
    }
}

impl From<Diagnostics> for Error {
    fn from(d: Diagnostics) -> Self {
        Error::Model(Box::new(d))
    }
}

/// The result of a high-level call.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<NumericError> for Error {
    fn from(e: NumericError) -> Self {
        Error::Numbers(Box::new(e))
    }
}
