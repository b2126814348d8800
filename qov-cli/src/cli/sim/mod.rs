//! `qov sim MODEL`: a time-domain run with a road input and a controller, and its metrics.
//!
//! Built-in models run on the types `qov::model!` generated for them; any other `.qov` file runs on the
//! run-time evaluator ([`qov::Plant::simulate_plan`] chooses). Both give the same numbers.

use super::error::CliError;
use super::load::{self, Loaded};
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::controller_spec::ControllerKind as Kind;
use qov::core::time::run::{Outcome, RunPlan};
use qov::core::time::simulate::{SimulateError, Trajectory};
use qov::{Controller, Engine, Model, ParameterSet, Road};
use serde_json::{Value, json};
use std::path::Path;

mod args;
mod out;
mod render;

pub use args::*;
pub(crate) use qov::core::time::control::describe;
use render::{describe_json, text_report, write_csv};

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
    plant.simulate_plan(plan, storage).map_err(|e| match e {
        qov::Error::Parameter(source) => CliError::Set {
            text: "--set/--params".into(),
            source,
        },
        other => other.into(),
    })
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
    let out = out::open(&args)?;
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
    let (mut outcome, engine) = run_model(&loaded, &params, &plan)?;
    // (run seconds, of which deriving) of every run, the first one's first. The repeats record into
    // the previous run's memory, as a program simulating run after run would.
    // (--repeat above 1 requires --timing.)
    let mut runs = vec![(outcome.seconds, outcome.derive_seconds)];
    for _ in 1..args.measure.repeat {
        let storage = std::mem::take(&mut outcome.trajectory);
        outcome = run_model_into(&loaded, &params, &plan, storage)?.0;
        runs.push((outcome.seconds, outcome.derive_seconds));
    }
    let steps = options.steps();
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
    let Value::Object(metrics) = serde_json::to_value(&outcome.metrics)? else {
        unreachable!("metrics serialise to an object")
    };
    value.as_object_mut().expect("an object").extend(metrics);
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
    if let Some(files) = out {
        files.finish(
            |w| write_csv(w, model, &outcome.trajectory, args.csv_every),
            &json_text,
        )?;
    }
    if let Some(plot) = plot {
        plot.finish(&loaded, &params, &plan, &outcome.trajectory)?;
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
            text_report(&header, &outcome.metrics)
        }
    })
}
