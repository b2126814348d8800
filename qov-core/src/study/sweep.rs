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

use super::batch::{LANES, LANES_F32, Plan, Unsupported};
use super::{Design, Range, RunList, Selection, StudyError, csv_header, csv_row, run_ordered};
use crate::Plant;
use crate::model::{ParameterError, ParameterSet, Role};
use crate::plant::Source;
use crate::plant::error::{Error, Result};
use crate::system::NumericSystem;
use crate::system::engine::{Engine, Registry, Visitor};
use crate::system::state_space::{RuntimeModel, StateSpace};
use crate::time::control::{ControlError, Law, Limits, Suspension};
use crate::time::controller_spec::{ControllerSpec, ControllerSpecError};
use crate::time::road::{Profile, RoadError, RoadInput};
use crate::time::road_spec::RoadSpec;
use crate::time::simulate::{Options, SimulateError, Simulation};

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
pub(super) struct Varied {
    /// The model parameter of that name, if any.
    pub(super) parameter: Option<usize>,
    /// The controller setting (index into [`CONTROLLER_NAMES`]), if the law uses it.
    pub(super) controller: Option<usize>,
}

/// A run's metrics (`None` for a dry run, which only sets up the simulation).
type RunMetrics = Option<Vec<Option<f64>>>;

/// A run's parameters and control law, before its controller and road are made.
pub(super) type RunLaw = (ParameterSet, Law, Limits);

/// A study set up and checked on a plant: the run list, the metrics, the kernel, and the driver.
#[derive(Debug)]
pub struct Sweep<'p, R: Registry> {
    pub(super) plant: &'p Plant<R>,
    /// The built-in model whose generated type runs the scalar path, if any.
    generated: Option<&'static str>,
    controller: ControllerSpec,
    varied: Vec<Varied>,
    pub(super) runs: RunList,
    profile: Profile,
    pub(super) options: Options,
    pub(super) selection: Selection,
    kernel: Kernel,
    pub(super) precision: Precision,
    plan: Option<Plan<'p>>,
}

impl<'p, R: Registry> Sweep<'p, R> {
    /// Checks `study` on `plant` (comfort at `comfort_at`, else the model's default) and sets it up: every
    /// check but the kernel's ([`Sweep::choose_kernel`]) and the corners' ([`Sweep::check_corners`]).
    pub fn new(plant: &'p Plant<R>, study: &SweepStudy, comfort_at: Option<&str>) -> Result<Self> {
        let model = plant.model();
        let o = &study.options;
        for (what, value) in [("dt", o.dt), ("duration", o.duration)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SweepStudyError::NotPositive { what, value }.into());
            }
        }
        if let Some(name) = comfort_at
            && model.dof_index(name).is_none()
        {
            return Err(SweepStudyError::UnknownComfortDof {
                dof: name.to_string(),
                model: model.name.clone(),
                dofs: model.dofs.iter().map(|d| d.name.clone()).collect(),
            }
            .into());
        }
        let profile = study.road.profile(o.duration)?;
        let transient = profile.transient().is_some();
        let selection = Selection::new(model, &study.metrics, comfort_at, transient, o.dt)
            .map_err(SweepStudyError::Metric)?;
        let design = match study.samples {
            Some(samples) => Design::Random {
                samples,
                seed: study.seed.unwrap_or(1),
            },
            None if study.seed.is_some() => return Err(SweepStudyError::SeedWithoutSamples.into()),
            None => Design::Grid,
        };
        let ranges: Vec<Range> = study
            .vary
            .iter()
            .map(|t| Range::parse(t))
            .collect::<Result<_, _>>()
            .map_err(SweepStudyError::Range)?;
        let varied = resolve_all(plant, &study.controller, &ranges, &study.fixed)?;
        let runs = RunList::new(ranges, design).map_err(SweepStudyError::Range)?;
        let generated = match plant.source() {
            Source::Builtin(b) if R::with_generated(b.name, [], Probe).is_some() => Some(b.name),
            _ => None,
        };
        let sweep = Sweep {
            plant,
            generated,
            controller: study.controller,
            varied,
            runs,
            profile,
            options: study.options,
            selection,
            kernel: study.kernel,
            precision: study.precision,
            plan: None,
        };
        sweep.check_roles()?;
        Ok(sweep)
    }

    /// Both ends of every range suit the parameter's role (every value of a range lies between them).
    fn check_roles(&self) -> Result<()> {
        let model = self.plant.model();
        for (r, v) in self.runs.ranges().iter().zip(&self.varied) {
            if let Some(i) = v.parameter {
                for (end, value) in [("START", r.start), ("STOP", r.stop)] {
                    model.parameters[i]
                        .role
                        .check(&r.name, value)
                        .map_err(|reason| SweepStudyError::OutOfRole {
                            range: r.text(),
                            end,
                            value,
                            reason,
                        })?;
                }
            }
        }
        Ok(())
    }

    /// Picks the kernel as the study asks ([`Kernel::Auto`]: the batched one when every metric has a
    /// batched form); refuses a precision or a kernel the metrics do not allow.
    pub fn choose_kernel(&mut self) -> Result<()> {
        let plan = match self.kernel {
            Kernel::Scalar => None,
            _ => Some(Plan::new(self.plant.model(), &self.selection, self.options)),
        };
        self.plan = match (self.kernel, plan, self.precision) {
            (Kernel::Scalar, _, Precision::F32) => return Err(SweepStudyError::ScalarF32.into()),
            (_, Some(Err(e)), Precision::F32) => return Err(SweepStudyError::BatchedF32(e).into()),
            (Kernel::Batched, Some(Err(e)), _) => return Err(SweepStudyError::Batched(e).into()),
            (_, plan, _) => plan.and_then(std::result::Result::ok),
        };
        Ok(())
    }

    /// Sets up every corner of the parameter box as a run would be, before any work; gives the engine
    /// the scalar path runs on.
    pub fn check_corners(&self) -> Result<Engine> {
        let mut engine = Engine::Runtime;
        for corner in self.runs.corners() {
            let (_, e) = self
                .run_values(&corner, true)
                .map_err(|e| SweepStudyError::Corner {
                    values: self.describe_values(&corner),
                    source: Box::new(e),
                })?;
            engine = e;
        }
        Ok(engine)
    }

    /// The run list.
    pub fn runs(&self) -> &RunList {
        &self.runs
    }

    /// The metrics, one column each.
    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    /// Step, duration and integrator of every run.
    pub fn options(&self) -> Options {
        self.options
    }

    /// The batched kernel's arithmetic.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// `batched` or `scalar`: the kernel [`Sweep::choose_kernel`] picked.
    pub fn kernel_name(&self) -> &'static str {
        if self.plan.is_some() {
            "batched"
        } else {
            "scalar"
        }
    }

    /// The column names after `run`: the varied names, then the metrics.
    pub fn columns(&self) -> impl Iterator<Item = &str> {
        self.runs.names().chain(self.selection.names())
    }

    /// The study's CSV header ([`csv_header`]): its definition in `# ` lines (nothing about a shard, so
    /// every shard has the same header), then the columns; `engine` as [`Sweep::check_corners`] gave it.
    pub fn header(&self, engine: Engine) -> String {
        csv_header(self.runs.len(), &self.comments(engine), self.columns())
    }

    /// The `# ` lines that define the study.
    fn comments(&self, engine: Engine) -> Vec<String> {
        let model = self.plant.model();
        let ranges: Vec<String> = self.runs.ranges().iter().map(Range::text).collect();
        let slowest = matches!(self.runs.design(), Design::Grid) && ranges.len() > 1;
        let mut out = vec![
            format!("model: {} ({} code)", model.name, engine.name()),
            format!(
                "design: {}{}",
                self.runs.describe(),
                if slowest {
                    ", the first range varying slowest"
                } else {
                    ""
                }
            ),
            format!("vary: {}", ranges.join(" ")),
            format!("road: {}", self.profile.describe()),
        ];
        let first = self.runs.run_values(0);
        let mut gains = [None; 3];
        let mut varied_gains = Vec::new();
        for ((v, name), value) in self.varied.iter().zip(self.runs.names()).zip(&first) {
            if let Some(g) = v.controller {
                gains[g] = Some(*value);
                varied_gains.push(name);
            }
        }
        if let Ok((law, limits)) = self.spec(gains).law(self.plant.parameters()) {
            let mut line = format!("controller: {}", describe_law(&law, &limits));
            if !varied_gains.is_empty() {
                line.push_str(&format!(
                    " at the first run; varied: {}",
                    varied_gains.join(", ")
                ));
            }
            out.push(line);
        }
        let o = &self.options;
        out.push(format!(
            "integrator: {}, dt {} s, duration {} s ({} steps per run)",
            o.integrator.name(),
            o.dt,
            o.steps() as f64 * o.dt,
            o.steps()
        ));
        let kernel = self.kernel_name();
        out.push(format!(
            "kernel: {kernel}{}",
            match (kernel, self.precision) {
                ("batched", Precision::F64) => format!(" ({LANES} runs per step)"),
                ("batched", p) => format!(", {} ({} runs per step)", p.name(), p.lanes()),
                _ => String::new(),
            }
        ));
        if let Some(j) = self.selection.comfort_dof()
            && self.selection.names().any(|n| n.starts_with("iso2631."))
        {
            out.push(format!("comfort: ISO 2631-1 Wk at {}", model.dofs[j].name));
        }
        let fixed: Vec<String> = self
            .plant
            .parameters()
            .iter()
            .filter(|(n, _)| !self.runs.names().any(|v| v == *n))
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        out.push(format!("fixed parameters: {}", fixed.join(" ")));
        out
    }

    /// Runs every run of `runs` on all cores, maps each row with `map` (on the core that made it) and
    /// hands the results to `sink` in run order; stops at the first error of a run or of the sink.
    pub fn for_each<T, E, M, S>(
        &self,
        runs: std::ops::Range<usize>,
        map: M,
        mut sink: S,
    ) -> std::result::Result<(), E>
    where
        T: Send,
        E: From<Error> + Send,
        M: Fn(SweepRow) -> T + Sync + Send,
        S: FnMut(T) -> std::result::Result<(), E>,
    {
        let Some(plan) = &self.plan else {
            return run_ordered(
                runs,
                SCALAR_CHUNK,
                |run| self.row(run).map(&map).map_err(E::from),
                |_, t| sink(t),
            );
        };
        let cache = super::setup_cache::SetupCache::default();
        let mut start = runs.start;
        while start < runs.end {
            let end = (start + WINDOW).min(runs.end);
            let rows = self
                .rows_batched(plan, &cache, start..end, &map)
                .map_err(E::from)?;
            rows.into_iter().try_for_each(&mut sink)?;
            start = end;
        }
        Ok(())
    }

    /// `csky=1000, ksp=20000`.
    pub(super) fn describe_values(&self, values: &[f64]) -> String {
        self.runs
            .names()
            .zip(values)
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The study's controller with the varied gains `gains` in place of its own.
    fn spec(&self, gains: [Option<f64>; 3]) -> ControllerSpec {
        spec(&self.controller, self.plant.controller_defaults(), gains)
    }

    /// The parameters and the control law of the run with varied values `values`.
    pub(super) fn law(&self, values: &[f64]) -> std::result::Result<RunLaw, RunError> {
        let model = self.plant.model();
        let mut params = self.plant.parameters().clone();
        let mut gains = [None; 3];
        for ((v, name), &value) in self.varied.iter().zip(self.runs.names()).zip(values) {
            if v.parameter.is_some() {
                params
                    .set(model, name, value)
                    .map_err(|source| RunError::Set {
                        name: name.to_string(),
                        value,
                        source,
                    })?;
            }
            if let Some(g) = v.controller {
                gains[g] = Some(value);
            }
        }
        let (law, limits) = self.spec(gains).law(&params)?;
        Ok((params, law, limits))
    }

    /// The road of a run with parameters `params`.
    pub(super) fn road(&self, params: &ParameterSet) -> std::result::Result<RoadInput, RoadError> {
        RoadInput::for_model(self.plant.model(), params.values(), self.profile.clone())
    }

    /// The numeric matrices of a run (from the generated type for a built-in model).
    pub(super) fn numeric(&self, params: &ParameterSet) -> Option<NumericSystem> {
        struct Numeric;
        impl Visitor for Numeric {
            type Output = NumericSystem;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> NumericSystem {
                system.numeric()
            }
        }
        match self.generated {
            Some(name) => R::with_generated(name, params.iter(), Numeric)?.ok(),
            None => Some(NumericSystem::new(self.plant.symbolic(), params)),
        }
    }

    /// Sets up (and unless `dry`, runs) the run with varied values `values` on the scalar path; gives
    /// its metrics (`None` for a dry run) and the engine that ran it.
    fn run_values(
        &self,
        values: &[f64],
        dry: bool,
    ) -> std::result::Result<(RunMetrics, Engine), RunError> {
        let model = self.plant.model();
        let (params, law, limits) = self.law(values)?;
        let controller = Suspension::new(model, params.values(), law, limits)?;
        let road = self.road(&params)?;
        let job = Job {
            model,
            values: params.values(),
            road: &road,
            controller,
            options: self.options,
            selection: &self.selection,
            dry,
        };
        if let Some(name) = self.generated {
            let out = R::with_generated(name, params.iter(), job).ok_or_else(|| {
                RunError::NoGeneratedCode {
                    model: name.to_string(),
                }
            })??;
            return Ok((out?, Engine::Generated));
        }
        let system = RuntimeModel::new(self.plant.symbolic(), &params);
        Ok((job.visit(&system)?, Engine::Runtime))
    }

    /// Run `run`'s row on the scalar path.
    pub(super) fn row(&self, run: usize) -> Result<SweepRow> {
        let values = self.runs.run_values(run);
        let (metrics, _) = self
            .run_values(&values, false)
            .map_err(|e| SweepStudyError::Run {
                run,
                values: self.describe_values(&values),
                source: Box::new(e),
            })?;
        Ok(SweepRow {
            run,
            values,
            metrics: metrics.unwrap_or_default(),
        })
    }
}

/// What each range sets, checked against the controller at the first corner (which tells the gains
/// its law uses) and against the names the caller fixed.
fn resolve_all<R: Registry>(
    plant: &Plant<R>,
    controller: &ControllerSpec,
    ranges: &[Range],
    fixed: &[String],
) -> Result<Vec<Varied>> {
    let flags = flag_gains(controller);
    let mut start_gains = [None; 3];
    for r in ranges {
        if let Some(g) = CONTROLLER_NAMES.iter().position(|n| *n == r.name)
            && flags[g].is_none()
        {
            start_gains[g] = Some(r.start);
        }
    }
    let (law, _) =
        spec(controller, plant.controller_defaults(), start_gains).law(plant.parameters())?;
    let mut varied = Vec::with_capacity(ranges.len());
    for r in ranges {
        let v = resolve(plant.model(), controller, &r.name, &law)?;
        if fixed.contains(&r.name) {
            return Err(SweepStudyError::FixedAndVaried {
                name: r.name.clone(),
            }
            .into());
        }
        varied.push(v);
    }
    Ok(varied)
}

/// Which setting a varied name sets, or why it cannot be varied.
fn resolve(
    model: &crate::Model,
    controller: &ControllerSpec,
    name: &str,
    law: &Law,
) -> Result<Varied> {
    let parameter = model.parameter_index(name);
    let Some(g) = CONTROLLER_NAMES.iter().position(|n| *n == name) else {
        return match parameter {
            Some(i) => Ok(Varied {
                parameter: Some(i),
                controller: None,
            }),
            None => {
                let names = || model.parameters.iter().map(|p| p.name.as_str());
                Err(SweepStudyError::UnknownVaried {
                    name: name.to_string(),
                    model: model.name.clone(),
                    parameters: names().map(str::to_string).collect(),
                    hint: super::suggest(name, names().chain(CONTROLLER_NAMES)),
                }
                .into())
            }
        };
    };
    if let Some(value) = flag_gains(controller)[g] {
        return Err(SweepStudyError::GainTwice {
            name: name.to_string(),
            value,
        }
        .into());
    }
    let used = match law {
        Law::Passive => false,
        Law::Skyhook { .. } => g == 0,
        Law::Groundhook { .. } => g == 1,
        Law::Hybrid { .. } => true,
    };
    let effective_parameter = parameter.filter(|&i| model.parameters[i].role != Role::Unused);
    if !used && effective_parameter.is_none() {
        return Err(SweepStudyError::GainUnused {
            name: name.to_string(),
            law: law.name(),
            wants: ["skyhook or hybrid", "groundhook or hybrid", "hybrid"][g],
        }
        .into());
    }
    Ok(Varied {
        parameter,
        controller: used.then_some(g),
    })
}

/// The gains (csky, cgnd, alpha) a controller spec sets.
fn flag_gains(controller: &ControllerSpec) -> [Option<f64>; 3] {
    [controller.csky, controller.cgnd, controller.alpha]
}

/// `controller` with the varied gains `gains` (csky, cgnd, alpha) in place of its own, over the
/// `[controller]` defaults `defaults`.
fn spec(
    controller: &ControllerSpec,
    defaults: &ControllerSpec,
    gains: [Option<f64>; 3],
) -> ControllerSpec {
    let [csky, cgnd, alpha] = flag_gains(controller);
    ControllerSpec {
        csky: gains[0].or(csky),
        cgnd: gains[1].or(cgnd),
        alpha: gains[2].or(alpha),
        ..*controller
    }
    .or(defaults)
}

/// One scalar run on whatever implements the model's state space (only its setup when `dry`).
struct Job<'s> {
    model: &'s crate::Model,
    values: &'s [f64],
    road: &'s RoadInput,
    controller: Suspension,
    options: Options,
    selection: &'s Selection,
    dry: bool,
}

impl Visitor for Job<'_> {
    type Output = std::result::Result<RunMetrics, SimulateError>;
    fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
        if self.dry {
            Simulation::new(system, self.road, self.controller, self.options)?;
            return Ok(None);
        }
        super::simulate(
            system,
            self.model,
            self.values,
            self.road,
            self.controller,
            self.options,
            self.selection,
        )
        .map(Some)
    }
}

/// Finds out whether a built-in model has a generated type.
struct Probe;

impl Visitor for Probe {
    type Output = ();
    fn visit<M: StateSpace + Sync>(self, _: &M) {}
}

/// `skyhook (classical, csky 5000 Ns/m, semi-active, |force| <= 300 N)`: a law as the study's header
/// describes it (the words `qov sim` uses).
pub fn describe_law(law: &Law, limits: &Limits) -> String {
    let mut parts = Vec::new();
    match *law {
        Law::Passive => return "passive".into(),
        Law::Skyhook { gain, variant } => {
            parts.push(variant.name().to_string());
            parts.push(format!("csky {gain} Ns/m"));
        }
        Law::Groundhook { gain } => parts.push(format!("cgnd {gain} Ns/m")),
        Law::Hybrid {
            sky_gain,
            ground_gain,
            alpha,
            variant,
        } => {
            parts.push(format!("alpha {alpha}"));
            parts.push(format!("{} csky {sky_gain} Ns/m", variant.name()));
            parts.push(format!("cgnd {ground_gain} Ns/m"));
        }
    }
    if limits.semi_active {
        parts.push("semi-active".into());
    }
    if let Some(m) = limits.max_force {
        parts.push(format!("|force| <= {m} N"));
    }
    format!("{} ({})", law.name(), parts.join(", "))
}

/// A finished sweep: the header, the column names and every run's row, in run order.
#[derive(Debug, Clone)]
pub struct SweepRows {
    header: String,
    names: Vec<String>,
    metrics: Vec<String>,
    kernel: &'static str,
    engine: Engine,
    rows: Vec<SweepRow>,
}

impl SweepRows {
    /// Collects the rows of every run of `sweep` (its kernel chosen and its corners checked, which gave
    /// `engine`).
    pub fn collect<R: Registry>(sweep: &Sweep<'_, R>, engine: Engine) -> Result<Self> {
        let mut rows = Vec::with_capacity(sweep.runs.len());
        sweep.for_each(
            0..sweep.runs.len(),
            |row| row,
            |row| {
                rows.push(row);
                Ok::<(), Error>(())
            },
        )?;
        Ok(SweepRows {
            header: sweep.header(engine),
            names: sweep.runs.names().map(str::to_string).collect(),
            metrics: sweep.selection.names().map(str::to_string).collect(),
            kernel: sweep.kernel_name(),
            engine,
            rows,
        })
    }

    /// The varied names, in the order of each row's values.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The metric names, in the order of each row's metrics.
    pub fn metrics(&self) -> &[String] {
        &self.metrics
    }

    /// `batched` or `scalar`: the kernel that ran the study.
    pub fn kernel(&self) -> &'static str {
        self.kernel
    }

    /// The engine of the scalar path: the generated type of a built-in model, else the run-time evaluator.
    pub fn engine(&self) -> Engine {
        self.engine
    }

    /// Every run's row, in run order.
    pub fn rows(&self) -> &[SweepRow] {
        &self.rows
    }

    /// The number of runs.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no runs.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The rows, in run order.
    pub fn iter(&self) -> std::slice::Iter<'_, SweepRow> {
        self.rows.iter()
    }

    /// The study's CSV: the header, then one row per run.
    pub fn csv(&self) -> String {
        let mut out = self.header.clone();
        for row in &self.rows {
            out.push_str(&row.csv());
        }
        out
    }
}

impl<'a> IntoIterator for &'a SweepRows {
    type Item = &'a SweepRow;
    type IntoIter = std::slice::Iter<'a, SweepRow>;
    fn into_iter(self) -> Self::IntoIter {
        self.rows.iter()
    }
}

impl IntoIterator for SweepRows {
    type Item = SweepRow;
    type IntoIter = std::vec::IntoIter<SweepRow>;
    fn into_iter(self) -> Self::IntoIter {
        self.rows.into_iter()
    }
}

/// The metrics a sweep of `model` over `road` for `duration` s can have, each with whether it is a
/// default column; ISO 2631-1 comfort counts when `comfort_at` is a DOF of the model (without it, when
/// the model has a seat or a sprung mass).
pub fn available_metrics(
    model: &crate::Model,
    road: &RoadSpec,
    duration: f64,
    comfort_at: Option<&str>,
) -> Result<Vec<(String, bool)>> {
    let transient = road.profile(duration)?.transient().is_some();
    let comfort = match comfort_at {
        Some(name) => model.dof_index(name).is_some(),
        None => crate::time::metrics::comfort_dof(model).is_some(),
    };
    let defaults = Selection::default_names(model, comfort);
    Ok(Selection::available(model, comfort, transient)
        .into_iter()
        .map(|name| {
            let default = defaults.contains(&name);
            (name, default)
        })
        .collect())
}
