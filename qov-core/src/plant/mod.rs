//! [`Plant`]: a model with its parameter values, and every workflow on it as one call.

pub mod error;
mod frequency;
mod report;
mod sweep;

use crate::assembly::SymbolicSystem;
use crate::export::{self, Export, Provenance};
use crate::freq::frequency::{FrequencyResponse, LinearResponse};
use crate::freq::modal::{self, Modes};
use crate::freq::sine_sweep::{self, SweepOptions, SweepResult};
use crate::freq::spectral::{self, RmsResult, RoadChannels, RoadSpectrum, SpectralOptions};
use crate::lang::diagnostic::{UnknownName, did_you_mean};
use crate::model::parameter_file;
use crate::model::{Model, ParameterError, ParameterSet};
use crate::system::NumericSystem;
use crate::system::engine::{BuiltinModel, Engine, NoBuiltins, Registry, Visitor};
use crate::system::state_space::{RuntimeModel, StateSpace};
use crate::time::control::{Law, Limits, Suspension};
use crate::time::controller_spec::ControllerSpec;
use crate::time::metrics::Metrics;
use crate::time::road_spec::RoadSpec;
use crate::time::run::{Outcome, RunPlan, Summary, simulate_on, stream_on};
use crate::time::simulate::{Options, RowSink, Trajectory};
use error::{Error, Result};
use std::marker::PhantomData;
use std::path::Path;
use std::sync::Arc;

/// Where a plant's model came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// A built-in model (simulated on its generated, fixed-size type).
    Builtin(&'static BuiltinModel),
    /// A model file, by the path as given.
    File(String),
    /// Model text handed over directly, by the name given for it.
    Text(String),
}

impl Source {
    /// For humans: `built-in model `quarter-7dof` (models/quarter-7dof.qov)` or the path.
    pub fn describe(&self) -> String {
        match self {
            Source::Builtin(b) => format!("built-in model `{}` ({})", b.name, b.file),
            Source::File(path) | Source::Text(path) => path.clone(),
        }
    }
}

/// A validated, assembled model with a value for every parameter: the handle every workflow starts from.
///
/// Cheap to clone (the model and its symbolic system are shared); [`Plant::set`] returns a plant with one
/// parameter changed, so variants are plain values. `R` holds the built-in models and their generated types
/// (the `qov` crate's `Plant` has qov's own; with [`NoBuiltins`] every model runs on the run-time evaluator).
#[derive(Debug)]
pub struct Plant<R: Registry = NoBuiltins> {
    source: Source,
    model: Arc<Model>,
    system: Arc<SymbolicSystem>,
    params: ParameterSet,
    controller: ControllerSpec,
    comfort_at: Option<String>,
    registry: PhantomData<fn() -> R>,
}

impl<R: Registry> Clone for Plant<R> {
    fn clone(&self) -> Self {
        Plant {
            source: self.source.clone(),
            model: Arc::clone(&self.model),
            system: Arc::clone(&self.system),
            params: self.params.clone(),
            controller: self.controller,
            comfort_at: self.comfort_at.clone(),
            registry: PhantomData,
        }
    }
}

fn looks_like_path(arg: &str) -> bool {
    arg.ends_with(".qov") || arg.contains('/') || arg.contains(std::path::MAIN_SEPARATOR)
}

impl<R: Registry> Plant<R> {
    /// The built-in model `name` (see [`Registry::builtins`]; `quarter_7dof` is accepted for `quarter-7dof`).
    pub fn builtin(name: &str) -> Result<Self> {
        let b = R::builtin(name).ok_or_else(|| unknown_model::<R>(name))?;
        Self::load(Source::Builtin(b), b.file, b.text)
    }

    /// The model in the `.qov` file at `path`.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let shown = path.as_ref().display().to_string();
        let text = std::fs::read_to_string(path.as_ref()).map_err(|source| Error::Read {
            path: shown.clone(),
            source,
        })?;
        Self::load(Source::File(shown.clone()), &shown, &text)
    }

    /// The model in `text`; `name` is shown in diagnostics.
    pub fn from_text(name: &str, text: &str) -> Result<Self> {
        Self::load(Source::Text(name.to_string()), name, text)
    }

    /// A model as the command line names it: a path (anything ending in `.qov` or containing a path
    /// separator) is read as a file; otherwise a built-in name, failing that a file of that name.
    pub fn open(arg: &str) -> Result<Self> {
        if !looks_like_path(arg) {
            if R::builtin(arg).is_some() {
                return Self::builtin(arg);
            }
            if !Path::new(arg).is_file() {
                return Err(unknown_model::<R>(arg));
            }
        }
        Self::from_file(arg)
    }

    fn load(source: Source, shown: &str, text: &str) -> Result<Self> {
        let model = crate::load(shown, text)?;
        let system = crate::assembly::assemble(&model).map_err(|source| Error::Assemble {
            model: model.name.clone(),
            source,
        })?;
        let params = ParameterSet::defaults(&model);
        Ok(Plant {
            source,
            model: Arc::new(model),
            system: Arc::new(system),
            params,
            controller: ControllerSpec::default(),
            comfort_at: None,
            registry: PhantomData,
        })
    }

    /// The plant with parameter `name` set to `value` (checked against the parameter's unit and range).
    pub fn set(mut self, name: &str, value: f64) -> Result<Self> {
        self.params.set(&self.model, name, value)?;
        Ok(self)
    }

    /// The plant with a `NAME=VALUE` assignment applied, as the command line's `--set` gives it.
    pub fn assign(mut self, assignment: &str) -> Result<Self> {
        self.params.assign(&self.model, assignment)?;
        Ok(self)
    }

    /// The plant with a TOML parameter file applied: its parameters, and its `[controller]` table as the
    /// controller settings [`Plant::simulate`] falls back on.
    pub fn with_parameter_file(mut self, path: impl AsRef<Path>) -> Result<Self> {
        let spec = parameter_file::apply_file(&self.model, &mut self.params, path.as_ref())?;
        self.controller = spec.or(&self.controller);
        Ok(self)
    }

    /// The plant with ISO 2631-1 comfort evaluated at DOF `dof` (default: the seat, else the sprung mass).
    pub fn comfort_at(mut self, dof: &str) -> Result<Self> {
        if self.model.dof_index(dof).is_none() {
            return Err(UnknownName::new(
                "DOF",
                dof,
                self.model.dofs.iter().map(|d| d.name.as_str()),
            )
            .into());
        }
        self.comfort_at = Some(dof.to_string());
        Ok(self)
    }

    /// The plant with every parameter's value taken from `params`, a set made for this model.
    pub fn with_parameters(mut self, params: ParameterSet) -> Result<Self> {
        let same = params
            .iter()
            .map(|(n, _)| n)
            .eq(self.params.iter().map(|(n, _)| n));
        if !same {
            return Err(ParameterError::OtherModel {
                model: self.model.name.clone(),
            }
            .into());
        }
        self.params = params;
        Ok(self)
    }

    /// The value of parameter `name`.
    pub fn parameter(&self, name: &str) -> Result<f64> {
        self.params.get(name).ok_or_else(|| {
            UnknownName::new(
                "parameter",
                name,
                self.model.parameters.iter().map(|p| p.name.as_str()),
            )
            .into()
        })
    }

    /// Every parameter's value, in declaration order.
    pub fn parameters(&self) -> &ParameterSet {
        &self.params
    }

    /// The controller settings from a parameter file's `[controller]` table (empty without one).
    pub fn controller_defaults(&self) -> &ControllerSpec {
        &self.controller
    }

    /// Where the model came from.
    pub fn source(&self) -> &Source {
        &self.source
    }

    /// The validated model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Its exact symbolic equations and state space.
    pub fn symbolic(&self) -> &SymbolicSystem {
        &self.system
    }

    /// The numeric state space at the plant's parameter values.
    pub fn numeric(&self) -> NumericSystem {
        NumericSystem::new(&self.system, &self.params)
    }

    /// [`Plant::numeric`] after the check of its numbers ([`NumericSystem::checked`]): an error names the
    /// entry out of range and the parameters it depends on.
    pub fn checked_numeric(&self) -> Result<NumericSystem> {
        Ok(NumericSystem::checked(&self.system, &self.params)?)
    }

    /// The engine a time-domain run uses: the generated type for a built-in model, else the run-time evaluator.
    pub fn engine(&self) -> Engine {
        match self.source {
            Source::Builtin(b) if R::with_generated(b.name, [], Probe).is_some() => {
                Engine::Generated
            }
            _ => Engine::Runtime,
        }
    }

    /// Runs `work` on the plant's engine: the generated type of a built-in model (its parameters applied
    /// by name), else the run-time evaluator.
    pub fn on_engine<V: Visitor>(&self, work: V) -> Result<(V::Output, Engine)> {
        // The numbers first, named by parameter, before the work iterates on them.
        self.checked_numeric()?;
        let mut work = Some(work);
        if let Source::Builtin(b) = self.source
            && let Some(out) = R::with_generated(b.name, self.params.iter(), Forward(&mut work))
        {
            return Ok((out?, Engine::Generated));
        }
        let work = work.take().expect("the work is run once");
        Ok((
            work.visit(&RuntimeModel::new(&self.system, &self.params)),
            Engine::Runtime,
        ))
    }

    /// The law and limits of `controller`, its unset settings taken from the parameter file's
    /// `[controller]` table, then from the model's `csky` and `cgnd` parameters.
    pub fn law(&self, controller: &ControllerSpec) -> Result<(Law, Limits)> {
        Ok(controller.or(&self.controller).law(&self.params)?)
    }

    /// The run plan of a simulation: the road on every channel and the controller on every actuator.
    pub fn run_plan(
        &self,
        road: &RoadSpec,
        controller: &ControllerSpec,
        options: Options,
    ) -> Result<RunPlan<'_>> {
        if self.model.roads.is_empty() && road.kind() != "flat" {
            return Err(Error::NoRoad {
                model: self.model.name.clone(),
                road: road.to_string(),
            });
        }
        let values = self.params.values().to_vec();
        let road = road.input(&self.model, &values, options.duration)?;
        let (law, limits) = self.law(controller)?;
        let controller = Suspension::new(&self.model, &values, law, limits)?;
        Ok(RunPlan {
            model: &self.model,
            values,
            road,
            controller,
            options,
            comfort_at: self.comfort_at.as_deref(),
        })
    }

    /// Simulates the plant over `road` with `controller` on its actuators, and computes the metrics.
    ///
    /// ```
    /// use qov_core::time::controller_spec::ControllerSpec as Controller;
    /// use qov_core::time::road_spec::RoadSpec as Road;
    /// use qov_core::time::simulate::Options;
    ///
    /// let text = "model car\nparam ms = 400 kg\nparam mu = 40 kg\nparam ks = 20000 N/m\n\
    ///             param cs = 1500 N*s/m\nparam kt = 180000 N/m\nmass body dof = zs mass = ms\n\
    ///             mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\n\
    ///             damper cs body -- wheel\nspring kt wheel -- zr\nactuator fd body -- wheel\n";
    /// let plant: qov_core::Plant = qov_core::Plant::from_text("car.qov", text)?;
    /// let passive = plant.simulate(Road::bump(), Controller::passive(), Options::default())?;
    /// let skyhook = plant.simulate(Road::bump(), Controller::skyhook(3_000.0), Options::default())?;
    /// assert!(skyhook.metrics().output("zs")?.rms < passive.metrics().output("zs")?.rms);
    /// # Ok::<(), qov_core::Error>(())
    /// ```
    pub fn simulate(
        &self,
        road: RoadSpec,
        controller: ControllerSpec,
        options: Options,
    ) -> Result<Run> {
        let plan = self.run_plan(&road, &controller, options)?;
        let (outcome, engine) = self.simulate_plan(&plan, Trajectory::default())?;
        Ok(Run {
            outcome,
            engine,
            law: *plan.controller.law(),
            limits: *plan.controller.limits(),
            options,
            road: plan.road.profile().describe(),
        })
    }

    /// [`Plant::simulate`] without the trajectory: every metric reduced as the run goes, in memory
    /// independent of the duration (the same numbers as [`Plant::simulate`]'s, to the bit).
    ///
    /// ```
    /// use qov_core::time::controller_spec::ControllerSpec as Controller;
    /// use qov_core::time::road_spec::RoadSpec as Road;
    /// use qov_core::time::simulate::Options;
    ///
    /// let text = "model car\nparam ms = 400 kg\nparam mu = 40 kg\nparam ks = 20000 N/m\n\
    ///             param cs = 1500 N*s/m\nparam kt = 180000 N/m\nmass body dof = zs mass = ms\n\
    ///             mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\n\
    ///             damper cs body -- wheel\nspring kt wheel -- zr\n";
    /// let plant: qov_core::Plant = qov_core::Plant::from_text("car.qov", text)?;
    /// let summary = plant.simulate_summary(Road::bump(), Controller::passive(), Options::default())?;
    /// let run = plant.simulate(Road::bump(), Controller::passive(), Options::default())?;
    /// assert_eq!(summary.metrics(), run.metrics());
    /// # Ok::<(), qov_core::Error>(())
    /// ```
    pub fn simulate_summary(
        &self,
        road: RoadSpec,
        controller: ControllerSpec,
        options: Options,
    ) -> Result<RunSummary> {
        let plan = self.run_plan(&road, &controller, options)?;
        let (summary, engine) = self.stream_plan(&plan, &mut ())?;
        Ok(RunSummary {
            summary,
            engine,
            law: *plan.controller.law(),
            limits: *plan.controller.limits(),
            options,
            road: plan.road.profile().describe(),
        })
    }

    /// Runs a prepared plan on the plant's engine reducing every metric as it goes, and hands each row
    /// to `sink` as it is produced (to write it out, say), keeping none; refuses a plan as
    /// [`Plant::simulate_plan`] does.
    pub fn stream_plan<S: RowSink>(
        &self,
        plan: &RunPlan<'_>,
        sink: &mut S,
    ) -> Result<(Summary, Engine)> {
        crate::time::run::check(plan)?;
        struct Work<'p, 'a, S>(&'p RunPlan<'a>, &'p mut S);
        impl<S: RowSink> Visitor for Work<'_, '_, S> {
            type Output = Result<Summary, crate::time::simulate::SimulateError>;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
                stream_on(system, self.0, self.1)
            }
        }
        let (summary, engine) = self.on_engine(Work(plan, sink))?;
        Ok((summary?, engine))
    }

    /// Runs a prepared plan on the plant's engine, recording into `storage` (an earlier run's trajectory,
    /// whose memory is reused); refuses a plan whose run would show nothing of its road
    /// ([`crate::time::run::check`]).
    pub fn simulate_plan(
        &self,
        plan: &RunPlan<'_>,
        storage: Trajectory,
    ) -> Result<(Outcome, Engine)> {
        crate::time::run::check(plan)?;
        struct Work<'p, 'a>(&'p RunPlan<'a>, Trajectory);
        impl Visitor for Work<'_, '_> {
            type Output = Result<Outcome, crate::time::simulate::SimulateError>;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
                simulate_on(system, self.0, self.1)
            }
        }
        let (outcome, engine) = self.on_engine(Work(plan, storage))?;
        Ok((outcome?, engine))
    }

    /// Natural frequencies, damping ratios and mode shapes at the plant's parameter values.
    pub fn modes(&self) -> Result<Modes> {
        Ok(modal::analyse(&self.checked_numeric()?)?)
    }

    /// The exact linear response of every output to input `input` (a road or an actuator, by name) at
    /// `frequency_hz`; actuator forces are inputs, not controlled.
    pub fn frequency_response(
        &self,
        input: &str,
        frequency_hz: &[f64],
    ) -> Result<FrequencyResponse> {
        let points = frequency_hz.len();
        if points > crate::freq::study::MAX_FREQUENCY_POINTS {
            return Err(crate::freq::study::StudyError::TooManyFrequencies {
                points,
                max: crate::freq::study::MAX_FREQUENCY_POINTS,
            }
            .into());
        }
        let response = LinearResponse::new(&self.checked_numeric()?)?;
        let channel = response.input(input)?;
        Ok(response.sweep(channel, frequency_hz)?)
    }

    /// The controller-in-the-loop frequency response (the paper's sine sweep): every road channel driven
    /// by `options.amplitude` sin(w t) with its delay, simulated until periodic at each frequency.
    pub fn sine_sweep(
        &self,
        controller: &ControllerSpec,
        frequency_hz: &[f64],
        options: &SweepOptions,
    ) -> Result<SweepResult> {
        let points = frequency_hz.len();
        if points > crate::freq::study::MAX_SWEEP_FREQUENCIES {
            return Err(crate::freq::study::StudyError::TooManySweepFrequencies {
                points,
                max: crate::freq::study::MAX_SWEEP_FREQUENCIES,
            }
            .into());
        }
        let values = self.params.values();
        let delays = sine_sweep::road_delays(&self.model, values)?;
        let (law, limits) = self.law(controller)?;
        let suspension = Suspension::new(&self.model, values, law, limits)?;
        struct Work<'a>(&'a [f64], &'a Suspension, &'a [f64], &'a SweepOptions);
        impl Visitor for Work<'_> {
            type Output = Result<SweepResult, sine_sweep::SweepError>;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
                sine_sweep::run(system, self.0, self.1, self.2, self.3, None)
            }
        }
        let (result, _) = self.on_engine(Work(&delays, &suspension, frequency_hz, options))?;
        Ok(result?)
    }

    /// The RMS of the standard outputs (displacements, accelerations, Wk-weighted comfort, suspension
    /// deflection, dynamic tyre load) over a random road, from its spectral density.
    pub fn random_road_rms(&self, road: &RoadSpectrum) -> Result<RmsResult> {
        let numeric = self.checked_numeric()?;
        let outputs = spectral::standard_outputs(&self.model, &numeric, &self.params);
        let channels = RoadChannels::of(&self.model, self.params.values())?;
        Ok(spectral::rms(
            &numeric,
            &outputs,
            &channels,
            road,
            &SpectralOptions::default(),
        )?)
    }

    /// The model for another tool, at the plant's parameter values.
    pub fn export(&self, format: ExportFormat) -> Result<String> {
        let provenance = Provenance {
            command: format!("qov::Plant::export({format:?})"),
            source: match &self.source {
                Source::Builtin(b) => format!("built-in model `{}` ({})", b.name, b.file),
                Source::File(path) => format!("model file `{path}`"),
                Source::Text(name) => format!("model text `{name}`"),
            },
        };
        let e = Export {
            model: &self.model,
            system: &self.system,
            parameters: &self.params,
            provenance: &provenance,
        };
        Ok(match format {
            ExportFormat::Octave => export::octave(&e),
            ExportFormat::Python => export::python(&e),
            ExportFormat::Modelica => export::modelica(&e),
            ExportFormat::Json => export::json::to_string(&export::json::state_space(
                &self.model,
                &self.params,
                &self.numeric(),
            ))
            .map_err(Error::Json)?,
            ExportFormat::Latex => {
                export::latex(&self.model, &self.system, &self.source.describe())
            }
        })
    }
}

/// The formats [`Plant::export`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// An Octave/MATLAB script building `sys = ss(A, B, C, D)` with named signals.
    Octave,
    /// A python-control script building `sys = control.ss(...)` with named signals.
    Python,
    /// A Modelica (MSL 4.x) model.
    Modelica,
    /// The numeric state space as JSON (what `qov ss --format json` prints).
    Json,
    /// Newton's equations and the symbolic matrices as LaTeX (what `qov show --format latex` prints).
    Latex,
}

/// One simulation's results: metrics, trajectory, and what produced them.
#[derive(Debug, Clone)]
pub struct Run {
    outcome: Outcome,
    engine: Engine,
    law: Law,
    limits: Limits,
    options: Options,
    road: String,
}

impl Run {
    /// The metrics of every output, the suspension deflection, the tyres, comfort and the largest force.
    pub fn metrics(&self) -> &Metrics {
        &self.outcome.metrics
    }

    /// Every sample: time, roads, states, accelerations, forces and outputs.
    pub fn trajectory(&self) -> &Trajectory {
        &self.outcome.trajectory
    }

    /// The engine that ran it.
    pub fn engine(&self) -> Engine {
        self.engine
    }

    /// The control law and its limits, every gain resolved.
    pub fn law(&self) -> (Law, Limits) {
        (self.law, self.limits)
    }

    /// Step, duration and integrator.
    pub fn options(&self) -> Options {
        self.options
    }

    /// The road, described: `bump (height 0.03 m, ...)`.
    pub fn road(&self) -> &str {
        &self.road
    }

    /// Wall time of the run, s.
    pub fn seconds(&self) -> f64 {
        self.outcome.seconds
    }

    /// The whole outcome.
    pub fn into_outcome(self) -> Outcome {
        self.outcome
    }
}

/// One simulation's metrics without its trajectory, and what produced them.
#[derive(Debug, Clone)]
pub struct RunSummary {
    summary: Summary,
    engine: Engine,
    law: Law,
    limits: Limits,
    options: Options,
    road: String,
}

impl RunSummary {
    /// The metrics of every output, the suspension deflection, the tyres, comfort and the largest force.
    pub fn metrics(&self) -> &Metrics {
        &self.summary.metrics
    }

    /// The engine that ran it.
    pub fn engine(&self) -> Engine {
        self.engine
    }

    /// The control law and its limits, every gain resolved.
    pub fn law(&self) -> (Law, Limits) {
        (self.law, self.limits)
    }

    /// Step, duration and integrator.
    pub fn options(&self) -> Options {
        self.options
    }

    /// The road, described: `bump (height 0.03 m, ...)`.
    pub fn road(&self) -> &str {
        &self.road
    }

    /// Wall time of the run, s.
    pub fn seconds(&self) -> f64 {
        self.summary.seconds
    }

    /// The metrics and the wall time.
    pub fn into_summary(self) -> Summary {
        self.summary
    }
}

fn unknown_model<R: Registry>(name: &str) -> Error {
    Error::UnknownModel {
        name: name.to_string(),
        builtins: R::builtins()
            .iter()
            .map(|b| b.name)
            .collect::<Vec<_>>()
            .join(", "),
        hint: did_you_mean(
            &name.replace('_', "-"),
            R::builtins().iter().map(|b| b.name),
        ),
    }
}

/// Finds out whether a built-in model has a generated type.
struct Probe;

impl Visitor for Probe {
    type Output = ();
    fn visit<M: StateSpace + Sync>(self, _: &M) {}
}

/// Hands a visitor on by value from an `Option`, so the caller keeps it when the dispatch finds no type.
struct Forward<'v, V>(&'v mut Option<V>);

impl<V: Visitor> Visitor for Forward<'_, V> {
    type Output = V::Output;
    fn visit<M: StateSpace + Sync>(self, system: &M) -> V::Output {
        self.0.take().expect("the work is run once").visit(system)
    }
}
