//! `qov sim MODEL`: a time-domain run with a road input and a controller, and its metrics.
//!
//! Built-in models run on the types `qov::model!` generated for them; any other `.qov` file runs on the
//! run-time evaluator ([`qov::Plant::stream_plan`] chooses). Both give the same numbers.
//!
//! A run keeps no trajectory: its metrics are reduced as it goes and `--out`'s rows are written as they
//! are produced, so memory does not grow with the duration. Only `--timing` records the whole run
//! first (the recorded run is what it times); the numbers and files are the same either way.

use super::error::CliError;
use super::load::{self, Loaded};
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::controller_spec::ControllerKind as Kind;
use qov::core::time::metrics::Metrics;
use qov::core::time::run::{Outcome, RunPlan, Summary};
use qov::core::time::simulate::{RowSink, SimulateError, Trajectory};
use qov::{Controller, Engine, Model, ParameterSet, Road};
use serde_json::{Value, json};
use std::path::Path;

mod args;
mod out;
mod render;

pub use args::*;
pub(crate) use qov::core::time::control::describe;
use render::{CsvRows, describe_json, text_report, write_csv};

/// The model's defaults, then `--params` (model parameters at the top level or in `[parameters]`,
/// controller settings in `[controller]`; every error as `file:line:column: message`), then `--set`.
pub(crate) fn parameters(
    model: &Model,
    file: Option<&Path>,
    sets: &[String],
) -> Result<(ParameterSet, Controller), CliError> {
    load::parameters_and_controller(model, file, sets)
}

/// The road of `--road` with the dedicated flags (`--bump-height`, `--speed`, ...) added to it.
pub(crate) fn road_spec(args: &SimArgs) -> Result<Road, CliError> {
    let mut spec: Road = args.road.parse()?;
    let num = |v: Option<f64>| v.map(|x| x.to_string());
    spec.set_from("--bump-height", "height", &["bump"], num(args.bump_height))?;
    spec.set_from("--bump-start", "start", &["bump"], num(args.bump_start))?;
    spec.set_from("--bump-length", "length", &["bump"], num(args.bump_length))?;
    spec.set_from(
        "--amplitude",
        "amplitude",
        &["sine", "chirp"],
        num(args.amplitude),
    )?;
    spec.set_from("--frequency", "frequency", &["sine"], num(args.frequency))?;
    spec.set_from("--speed", "speed", &["iso8608", "csv"], num(args.speed))?;
    spec.set_from(
        "--seed",
        "seed",
        &["iso8608"],
        args.seed.map(|x| x.to_string()),
    )?;
    Ok(spec)
}

/// The controller of the flags: `kind` and the gain and limit flags, each unset one left to the
/// parameter file and the model.
pub(crate) fn controller_spec(kind: Option<ControllerKind>, gains: &GainArgs) -> Controller {
    Controller {
        kind: kind.map(|k| match k {
            ControllerKind::Passive => Kind::Passive,
            ControllerKind::Skyhook => Kind::Skyhook,
            ControllerKind::Groundhook => Kind::Groundhook,
            ControllerKind::Hybrid => Kind::Hybrid,
        }),
        csky: gains.csky,
        cgnd: gains.cgnd,
        alpha: gains.alpha,
        variant: gains.variant.map(|v| match v {
            VariantArg::Classical => SkyhookVariant::Classical,
            VariantArg::Paper => SkyhookVariant::Paper,
        }),
        semi_active: gains.semi_active.then_some(true),
        max_force: gains.max_force,
    }
}

/// The control law and limits of controller `kind` with gains `gains` (flags), else those of the
/// parameter file and the model's parameters, and their description for the JSON output.
pub(crate) fn control(
    kind: Option<ControllerKind>,
    gains: &GainArgs,
    file: &Controller,
    params: &ParameterSet,
) -> Result<(Law, Limits, Value), CliError> {
    let (law, limits) = law(kind, gains, file, params)?;
    Ok((law, limits, describe_json(law, limits)))
}

/// The control law and limits of controller `kind` with gains `gains` (flags), else those of the
/// parameter file and the model's parameters ([`control`] without the description).
pub(crate) fn law(
    kind: Option<ControllerKind>,
    gains: &GainArgs,
    file: &Controller,
    params: &ParameterSet,
) -> Result<(Law, Limits), CliError> {
    Ok(controller_spec(kind, gains).or(file).law(params)?)
}

/// Everything a run needs besides the dynamics.
pub(crate) type Plan<'a> = RunPlan<'a>;

pub(crate) fn simulate_error(e: SimulateError) -> CliError {
    let hint = match &e {
        SimulateError::StepTooLarge {
            largest_stable_dt, ..
        } => format!(
            "\n  hint: pass --dt {:.3e} or smaller, or --integrator zoh (exact for any step)",
            largest_stable_dt
        ),
        _ => String::new(),
    };
    CliError::Invalid(format!("{e}{hint}"))
}

/// Runs `plan` on the model's engine: a built-in model's generated type, else the run-time evaluator.
pub(crate) fn run_model(
    loaded: &Loaded,
    params: &ParameterSet,
    plan: &Plan<'_>,
) -> Result<(Outcome, Engine), CliError> {
    run_model_into(loaded, params, plan, Trajectory::default())
}

/// [`run_model`] recording into `storage`, an earlier run's trajectory (its memory reused).
pub(crate) fn run_model_into(
    loaded: &Loaded,
    params: &ParameterSet,
    plan: &Plan<'_>,
    storage: Trajectory,
) -> Result<(Outcome, Engine), CliError> {
    let plant = loaded.clone().with_parameters(params.clone())?;
    plant.simulate_plan(plan, storage).map_err(run_error)
}

/// Runs `plan` on the model's engine reducing the metrics as it goes, each row handed to `sink`.
pub(crate) fn stream_model<S: RowSink>(
    loaded: &Loaded,
    params: &ParameterSet,
    plan: &Plan<'_>,
    sink: &mut S,
) -> Result<(Summary, Engine), CliError> {
    let plant = loaded.clone().with_parameters(params.clone())?;
    plant.stream_plan(plan, sink).map_err(run_error)
}

/// A run's error, a parameter's named after the flags that set it.
fn run_error(e: qov::Error) -> CliError {
    match e {
        qov::Error::Parameter(source) => CliError::Set {
            text: "--set/--params".into(),
            source,
        },
        other => other.into(),
    }
}

/// How a run's samples are kept.
enum Kept {
    /// The whole trajectory, in memory.
    Recorded(Box<Trajectory>),
    /// None: `--out`'s rows, if any, went to the file as they came.
    Streamed(Option<std::io::Result<out::CsvFile>>),
}

/// A recorded run, its engine, and (run seconds, of which deriving) of every repeat.
type Timed = (Outcome, Engine, Vec<(f64, f64)>);

/// The recorded run, `repeat` times (each repeat recording into the previous run's memory, as a
/// program simulating run after run would), with (run seconds, of which deriving) of every run.
fn recorded(
    loaded: &Loaded,
    params: &ParameterSet,
    plan: &Plan<'_>,
    repeat: usize,
) -> Result<Timed, CliError> {
    let (mut outcome, engine) = run_model(loaded, params, plan)?;
    let mut runs = vec![(outcome.seconds, outcome.derive_seconds)];
    for _ in 1..repeat {
        let storage = std::mem::take(&mut outcome.trajectory);
        outcome = run_model_into(loaded, params, plan, storage)?.0;
        runs.push((outcome.seconds, outcome.derive_seconds));
    }
    Ok((outcome, engine, runs))
}

/// Runs `qov sim`.
pub fn run(args: SimArgs) -> Result<String, CliError> {
    let loaded = load::load(&args.model)?;
    let model = loaded.model();
    let (params, controller_file) = parameters(
        model,
        args.parameters.params.as_deref(),
        &args.parameters.set,
    )?;
    if args.csv_every == 0 {
        return Err(CliError::Invalid("--csv-every must be at least 1".into()));
    }
    if let Some(name) = &args.comfort_at
        && model.dof_index(name).is_none()
    {
        let names: Vec<&str> = model.dofs.iter().map(|d| d.name.as_str()).collect();
        return Err(CliError::Invalid(format!(
            "--comfort-at `{name}` is not a DOF of `{}`; its DOFs are {}",
            model.name,
            names.join(", ")
        )));
    }
    for (flag, value) in [("--dt", args.run.dt), ("--duration", args.run.duration)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(CliError::Invalid(format!(
                "{flag} must be a positive number of seconds, found {value}"
            )));
        }
    }
    // An unwritable folder is an error before the run.
    let mut out = out::open(&args)?;
    let plot = super::plot::SimPlot::open(&args, model)?;
    let values = params.values().to_vec();
    let road = road_spec(&args)?.input(model, &values, args.run.duration)?;
    let (law, limits, controller_json) =
        control(args.controller, &args.gains, &controller_file, &params)?;
    let controller = Suspension::new(model, &values, law, limits)
        .map_err(|e| CliError::Invalid(e.to_string()))?;
    let options = args.run.options();
    let plan = Plan {
        model,
        values,
        road,
        controller,
        options,
        comfort_at: args.comfort_at.as_deref(),
    };
    let steps = options.steps();
    // What the run keeps, decided once: the whole trajectory only to time the recorded run
    // (`--timing`) or to draw it (`--plot`); otherwise nothing, the metrics reduced and `--out`'s
    // rows written as they come.
    let record = args.measure.timing || plot.is_some();
    let (metrics, engine, kept, mut runs): (Metrics, Engine, Kept, Vec<(f64, f64)>) = if record {
        let (outcome, engine, runs) = recorded(&loaded, &params, &plan, args.measure.repeat)?;
        let kept = Kept::Recorded(Box::new(outcome.trajectory));
        (outcome.metrics, engine, kept, runs)
    } else {
        let (summary, engine, csv) = match out.as_mut() {
            Some(files) => {
                let mut rows = CsvRows::new(files.timeseries()?, model, args.csv_every, steps);
                let (summary, engine) = stream_model(&loaded, &params, &plan, &mut rows)?;
                (summary, engine, Some(rows.finish()))
            }
            None => {
                let (summary, engine) = stream_model(&loaded, &params, &plan, &mut ())?;
                (summary, engine, None)
            }
        };
        let runs = vec![(summary.seconds, 0.0)];
        (summary.metrics, engine, Kept::Streamed(csv), runs)
    };
    let mut value = json!({
        "model": model.name,
        "engine": engine.name(),
        "integrator": options.integrator.name(),
        "dt": options.dt,
        "duration": steps as f64 * options.dt,
        "steps": steps,
        "road": plan.road.profile().describe(),
        "controller": controller_json,
    });
    let Value::Object(metrics_json) = serde_json::to_value(&metrics)? else {
        unreachable!("metrics serialise to an object")
    };
    value
        .as_object_mut()
        .expect("an object")
        .extend(metrics_json);
    if args.measure.timing {
        let first = runs[0];
        runs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (seconds, derive) = runs[runs.len() / 2];
        let per_step = |s: f64| s * 1e9 / steps as f64;
        value["timing"] = json!({
            "steps": steps,
            "runs": runs.len(),
            "seconds": seconds,
            "ns_per_step": per_step(seconds),
            // The step loop storing time, roads, states and forces (what a hand-written loop records),
            // and the pass after it that derives the DOF accelerations and the outputs of every sample.
            "loop_ns_per_step": per_step(seconds - derive),
            "derive_ns_per_step": per_step(derive),
            // The first run, whose recording touches memory the process has never used.
            "first_ns_per_step": per_step(first.0),
        });
    }
    let json_text = super::json::to_string(&value)?;
    if let (Some(plot), Kept::Recorded(trajectory)) = (plot, &kept) {
        plot.finish(&loaded, &params, &plan, trajectory)?;
    }
    match (out, &kept) {
        (Some(mut files), Kept::Recorded(trajectory)) => {
            let mut w = files.timeseries()?;
            let csv = write_csv(&mut w, model, trajectory, args.csv_every).map(|()| w);
            files.finish(csv, &json_text)?;
        }
        (Some(files), Kept::Streamed(_)) => {
            let Kept::Streamed(Some(csv)) = kept else {
                unreachable!("a streamed run with --out has its rows")
            };
            files.finish(csv, &json_text)?;
        }
        _ => {}
    }

    Ok(match args.format {
        Format::Json => json_text,
        Format::Text => {
            let header = format!(
                "{}: {} ({} code), road {}, {} dt = {} s for {} s",
                model.name,
                describe(&law, &limits),
                engine.name(),
                plan.road.profile().describe(),
                options.integrator.name(),
                options.dt,
                steps as f64 * options.dt
            );
            text_report(&header, &metrics)
        }
    })
}
