//! A plant's parameter sweep: the study's settings ([`SweepStudy`]), their checks, the kernel choice, and
//! the driver ([`Sweep`]) that runs every run of a slice on all cores and hands its rows over in run order.
//!
//! What can be varied: every parameter of the model, and the controller gains `csky`, `cgnd` and
//! `alpha` ([`CONTROLLER_NAMES`]) whether or not the model declares them; a varied gain replaces the
//! study's controller setting and the parameter file's `[controller]` table for each run.
//!
//! Everything is checked before the first run ([`Sweep::new`], [`Sweep::choose_kernel`],
//! [`Sweep::check_corners`]): the options, the comfort DOF, the road, the metrics, the ranges and the
//! roles of their ends, the controller, and every corner of the parameter box set up as a run would be
//! (controller, road, integrator and its stability limit), so that a setting that fails at an end of a
//! range fails before any work.
//!
//! Each run's parameters, controller and road are built as [`crate::Plant::simulate`] builds them, so a
//! run gives the metrics of that simulation: to the bit on the scalar kernel (the generated type of a
//! built-in model, else the run-time evaluator), to rounding (1e-9 relative) on the batched kernel
//! ([`crate::study::batch`]), which [`Kernel::Auto`] picks whenever every metric has a batched form.

use crate::Plant;
use crate::model::{ParameterError, ParameterSet, Role};
use crate::plant::Source;
use crate::plant::error::{Error, Result};
use crate::study::batch::{LANES, LANES_F32, Plan, Unsupported};
use crate::study::{
    Design, Range, RunList, Selection, StudyError, csv_header, csv_row, run_ordered,
};
use crate::system::NumericSystem;
use crate::system::engine::{Engine, Registry, Visitor};
use crate::system::state_space::{RuntimeModel, StateSpace};
use crate::time::control::{ControlError, Law, Limits, Suspension};
use crate::time::controller_spec::{ControllerSpec, ControllerSpecError};
use crate::time::road::{Profile, RoadError, RoadInput};
use crate::time::road_spec::RoadSpec;
use crate::time::simulate::{Options, SimulateError, Simulation};

mod driver;
mod resolve;
mod rows;

pub use crate::time::control::describe as describe_law;
pub use driver::Sweep;
pub use rows::{SweepRows, available_metrics};

/// The controller settings a sweep can vary besides the model's parameters.
pub const CONTROLLER_NAMES: [&str; 3] = ["csky", "cgnd", "alpha"];

/// The runs the scalar kernel runs at a time before handing their rows over (its memory bound).
const SCALAR_CHUNK: usize = 1024;

/// The runs the batched kernel sets up, batches and hands over at a time (its memory bound).
const WINDOW: usize = 4096;

/// Which kernel simulates the runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kernel {
    /// The batched kernel when every metric has a batched form, else the scalar one.
    #[default]
    Auto,
    /// Several runs at once, lanes of one vector register; an error if a metric has no batched form.
    Batched,
    /// One run at a time, through the simulation [`crate::Plant::simulate`] runs.
    Scalar,
}

/// The batched kernel's floating-point type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// f64: [`LANES`] runs per step.
    #[default]
    F64,
    /// f32: [`LANES_F32`] runs per step, metrics to about 1e-4 of f64's (batched kernel only).
    F32,
}

impl Precision {
    /// `f64` or `f32`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }

    /// The runs a batch advances together.
    pub fn lanes(self) -> usize {
        match self {
            Precision::F64 => LANES,
            Precision::F32 => LANES_F32,
        }
    }
}

/// A parameter study's settings: what is varied over which ranges, and how each run is simulated.
#[derive(Debug, Clone, Default)]
pub struct SweepStudy {
    /// The ranges, `NAME=START:STOP:COUNT` (a grid, the first varying slowest) or `NAME=START:STOP`
    /// (with [`SweepStudy::samples`]).
    pub vary: Vec<String>,
    /// Draw this many runs at random (uniform in each range) instead of a grid.
    pub samples: Option<usize>,
    /// The seed of the random sampling (default 1); an error without [`SweepStudy::samples`].
    pub seed: Option<u64>,
    /// The road of every run.
    pub road: RoadSpec,
    /// The controller settings, over the plant's `[controller]` defaults; a varied gain replaces its own.
    pub controller: ControllerSpec,
    /// Step, duration and integrator of every run.
    pub options: Options,
    /// The metric names, one column each (empty: [`Selection::default_names`]).
    pub metrics: Vec<String>,
    /// The DOF whose acceleration ISO 2631-1 weighs (default: the plant's, else the seat or sprung mass).
    pub comfort_at: Option<String>,
    /// Parameters the caller fixed explicitly: varying one of them is an error rather than an override.
    pub fixed: Vec<String>,
    /// The simulation kernel.
    pub kernel: Kernel,
    /// The batched kernel's arithmetic.
    pub precision: Precision,
}

/// Why one run could not be set up or simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A varied value was refused for its parameter.
    #[error("`{name}={value}`: {source}")]
    Set {
        /// The parameter.
        name: String,
        /// The value.
        value: f64,
        /// Why.
        source: ParameterError,
    },
    /// The controller settings do not make a law.
    #[error(transparent)]
    Law(#[from] ControllerSpecError),
    /// The controller does not fit the model.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The road could not be built for the run's parameters.
    #[error("road: {0}")]
    Road(#[from] RoadError),
    /// The generated type refused the run's parameter set.
    #[error(transparent)]
    Parameters(#[from] ParameterError),
    /// A built-in model without a generated type, though it had one when the study was set up.
    #[error("built-in model `{model}` has no generated code")]
    NoGeneratedCode {
        /// The model's name.
        model: String,
    },
    /// The simulation could not start or did not finish.
    #[error(transparent)]
    Simulate(#[from] SimulateError),
}

/// Why a sweep was refused or stopped; each names the setting at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepStudyError {
    /// The step or the duration is not a positive number of seconds.
    #[error("{what} must be a positive number of seconds, found {value}")]
    NotPositive {
        /// `dt` or `duration`.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// The comfort DOF is not a DOF of the model.
    #[error("comfort DOF `{dof}` is not a DOF of `{model}`; its DOFs are {}", dofs.join(", "))]
    UnknownComfortDof {
        /// The name given.
        dof: String,
        /// The model's name.
        model: String,
        /// The model's DOFs.
        dofs: Vec<String>,
    },
    /// A metric is unknown or unusable.
    #[error("metric: {0}")]
    Metric(StudyError),
    /// A seed without random sampling.
    #[error("a seed seeds the random sampling; without a sample count the runs are a grid")]
    SeedWithoutSamples,
    /// A range, or the run list as a whole, is malformed.
    #[error("vary {0}")]
    Range(StudyError),
    /// A varied name that is neither a parameter nor a controller setting.
    #[error(
        "unknown parameter `{name}` in model `{model}`{}; what can be varied: the model's parameters ({}) and the controller settings {}",
        hint.as_ref().map(|h| format!(" ({h})")).unwrap_or_default(),
        parameters.join(", "),
        CONTROLLER_NAMES.join(", ")
    )]
    UnknownVaried {
        /// The name given.
        name: String,
        /// The model's name.
        model: String,
        /// The model's parameters.
        parameters: Vec<String>,
        /// A suggestion.
        hint: Option<String>,
    },
    /// A controller gain both set by the study's controller and varied.
    #[error("`{name}` is set to {value} and varied; give one")]
    GainTwice {
        /// The gain.
        name: String,
        /// Its fixed value.
        value: f64,
    },
    /// A varied controller gain the law does not use (every run would be the same).
    #[error("`{name}` is a controller setting the {law} controller does not use; choose {wants}")]
    GainUnused {
        /// The gain.
        name: String,
        /// The law's name.
        law: &'static str,
        /// The laws that use it.
        wants: &'static str,
    },
    /// A parameter both fixed by the caller and varied.
    #[error("`{name}` is both fixed and varied; give one")]
    FixedAndVaried {
        /// The parameter.
        name: String,
    },
    /// An end of a range is not a value its parameter may take.
    #[error("vary {range}: at {end} = {value}: {reason}")]
    OutOfRole {
        /// The range, as text.
        range: String,
        /// `START` or `STOP`.
        end: &'static str,
        /// The value at that end.
        value: f64,
        /// Why the parameter cannot take it.
        reason: String,
    },
    /// The f32 precision asked of the scalar kernel, which runs in f64.
    #[error("precision f32 runs on the batched kernel only")]
    ScalarF32,
    /// The f32 precision with a metric that has no batched form.
    #[error("precision f32 runs on the batched kernel only, and {0}")]
    BatchedF32(Unsupported),
    /// The batched kernel with a metric that has no batched form.
    #[error("batched kernel: {0}")]
    Batched(Unsupported),
    /// A corner of the parameter box cannot be set up.
    #[error("at the corner {values} of the ranges: {source}")]
    Corner {
        /// The corner's values, `name=value, ...`.
        values: String,
        /// Why.
        source: Box<RunError>,
    },
    /// A run failed.
    #[error("run {run} ({values}): {source}")]
    Run {
        /// The run's index.
        run: usize,
        /// Its values, `name=value, ...`.
        values: String,
        /// Why.
        source: Box<RunError>,
    },
    /// A worker thread panicked.
    #[error("a sweep worker panicked")]
    Poisoned,
}

/// One run's row: its index, its varied values and its metrics (`None` where undefined).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The run's index in the study.
    pub run: usize,
    /// The varied values, in the order of the ranges.
    pub values: Vec<f64>,
    /// The metrics, in the order of the selection.
    pub metrics: Vec<Option<f64>>,
}

impl SweepRow {
    /// The row as the study's CSV writes it ([`csv_row`]).
    pub fn csv(&self) -> String {
        csv_row(self.run, &self.values, &self.metrics)
    }
}

/// What a varied name sets in each run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Varied {
    /// The model parameter of that name, if any.
    pub(crate) parameter: Option<usize>,
    /// The controller setting (index into [`CONTROLLER_NAMES`]), if the law uses it.
    pub(crate) controller: Option<usize>,
}

/// A run's metrics (`None` for a dry run, which only sets up the simulation).
type RunMetrics = Option<Vec<Option<f64>>>;

/// A run's parameters and control law, before its controller and road are made.
pub(crate) type RunLaw = (ParameterSet, Law, Limits);
