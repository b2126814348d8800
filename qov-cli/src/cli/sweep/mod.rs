//! `qov sweep MODEL --vary NAME=START:STOP:COUNT ...`: a parameter study, run in parallel on every core,
//! each run's metrics reduced on the fly (no trajectory is kept), one CSV row per run; and
//! `qov sweep --merge A.csv B.csv ...`, which joins the CSVs of a study's shards.
//!
//! The study is the library's ([`qov::core::study::sweep`], through [`qov::Plant::prepare_sweep`]): it
//! checks everything before the first run (the settings, the kernel, every corner of the parameter box)
//! and runs the rows on the batched kernel ([`qov::core::study::batch`]) or the scalar path (a
//! built-in model's generated type, else the run-time evaluator), so a run gives the numbers `qov sim`
//! gives for the same settings. This file parses the flags, opens `--out` (a temporary file beside it,
//! renamed into place when the last run is done: whole or not at all) before any work, words the
//! library's errors in terms of the flags, and writes the CSV (to stdout row by row without `--out`).

mod args;
mod merge;

pub use args::SweepArgs;

use super::error::CliError;
use super::load::{self, Loaded};
use super::sim;
use args::PrecisionArg;
use merge::Sink;
use qov::core::study::Shard;
use qov::core::study::sweep::{self as library, RunError, SweepStudy, SweepStudyError};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

/// `--out`'s file, `None` for stdout (no flag, or `-`).
fn out_path(args: &SweepArgs) -> Option<&Path> {
    args.out.as_deref().filter(|p| *p != Path::new("-"))
}

/// A library error that stops the rows, worded for the command line.
struct Stop(CliError);

impl From<qov::Error> for Stop {
    fn from(e: qov::Error) -> Self {
        Stop(failure(e))
    }
}

/// A run's failure, worded as `qov sim` words it.
fn run_error(e: RunError) -> CliError {
    match e {
        RunError::Set {
            name,
            value,
            source,
        } => CliError::Set {
            text: format!("{name}={value}"),
            source,
        },
        RunError::Law(e) => e.into(),
        RunError::Control(e) => CliError::Invalid(e.to_string()),
        RunError::Road(e) => CliError::Invalid(format!("--road: {e}")),
        RunError::Parameters(source) => CliError::Set {
            text: "--set/--params/--vary".into(),
            source,
        },
        RunError::NoGeneratedCode { model } => {
            CliError::Invalid(format!("built-in model `{model}` has no generated code"))
        }
        RunError::Simulate(e) => sim::simulate_error(e),
    }
}

/// `e` without its leading `error: `, for a message that gives its context first.
fn inner(e: RunError) -> String {
    run_error(e)
        .render()
        .trim_start_matches("error: ")
        .to_string()
}

/// The library's error worded in terms of the flags.
fn failure(e: qov::Error) -> CliError {
    use SweepStudyError as E;
    let qov::Error::Sweep(e) = e else {
        return e.into();
    };
    CliError::Invalid(match e {
        E::NotPositive { what, value } => {
            format!("--{what} must be a positive number of seconds, found {value}")
        }
        E::UnknownComfortDof { dof, model, dofs } => format!(
            "--comfort-at `{dof}` is not a DOF of `{model}`; its DOFs are {}",
            dofs.join(", ")
        ),
        E::Metric(e) => format!("--metric: {e}"),
        E::SeedWithoutSamples => {
            "--seed seeds the random sampling of --samples N; without --samples the runs are a grid \
             (the ISO 8608 road's seed is --road iso8608:seed=N)"
                .into()
        }
        E::Range(e) => format!("--vary {e}"),
        E::UnknownVaried {
            name,
            model,
            parameters,
            hint,
        } => format!(
            "--vary: unknown parameter `{name}` in model `{model}`{}\n  what can be varied: the model's \
             parameters ({}) and the controller settings {}",
            hint.map(|h| format!("\n  hint: {h}")).unwrap_or_default(),
            parameters.join(", "),
            library::CONTROLLER_NAMES.join(", ")
        ),
        E::GainTwice { name, value } => {
            format!("--{name} {value} and --vary {name}=... both set `{name}`; give one")
        }
        E::GainUnused { name, law, wants } => format!(
            "--vary {name}: `{name}` is a controller setting, but the {law} controller does not use it, so \
             every run would be the same; choose --controller {wants}"
        ),
        E::FixedAndVaried { name } => {
            format!("`{name}` is both fixed by --set and varied by --vary; give one")
        }
        E::OutOfRole {
            range,
            end,
            value,
            reason,
        } => format!("--vary {range}: at {end} = {value}: {reason}"),
        E::ScalarF32 => "--precision f32 runs on the batched kernel only (the scalar kernel runs in \
                         f64): drop --kernel scalar or --precision f32"
            .into(),
        E::BatchedF32(e) => format!(
            "--precision f32 runs on the batched kernel only, and metric `{}` has no batched form \
             ({}): drop that metric or --precision f32",
            e.metric, e.reason
        ),
        E::Batched(e) => format!("--kernel batched: {e}"),
        E::Corner { values, source } => {
            format!("at the corner {values} of the ranges: {}", inner(*source))
        }
        E::Run {
            run,
            values,
            source,
        } => format!("run {run} ({values}): {}", inner(*source)),
        E::Poisoned => "a sweep worker panicked".into(),
    })
}

/// The plant with `--params` and each `--set` applied.
fn plant(args: &SweepArgs, loaded: Loaded) -> Result<Loaded, CliError> {
    let mut plant = match &args.parameters.params {
        Some(path) => loaded.with_parameter_file(path)?,
        None => loaded,
    };
    for text in &args.parameters.set {
        plant = plant.assign(text).map_err(|e| match e {
            qov::Error::Parameter(source) => CliError::Set {
                text: text.clone(),
                source,
            },
            other => other.into(),
        })?;
    }
    Ok(plant)
}

/// The study the flags define.
fn study(args: &SweepArgs) -> Result<SweepStudy, CliError> {
    Ok(SweepStudy {
        vary: args.vary.clone(),
        samples: args.samples,
        seed: args.seed,
        road: args.road.parse()?,
        controller: sim::controller_spec(args.controller, &args.gains),
        options: args.run.options(),
        metrics: args.metrics.clone(),
        comfort_at: args.comfort_at.clone(),
        fixed: args
            .parameters
            .set
            .iter()
            .filter_map(|s| s.split_once('=').map(|(n, _)| n.trim().to_string()))
            .collect(),
        kernel: args.kernel.kernel(),
        precision: args.precision.precision(),
    })
}

/// `--list-metrics`: the model's metric names, one per line, the defaults marked.
fn list_metrics(args: &SweepArgs, loaded: &Loaded) -> Result<String, CliError> {
    let road: qov::Road = args.road.parse()?;
    let names = library::available_metrics(
        loaded.model(),
        &road,
        args.run.duration,
        args.comfort_at.as_deref(),
    )?;
    let mut out = String::new();
    for (name, default) in names {
        out.push_str(&name);
        if default {
            out.push_str("  (default)");
        }
        out.push('\n');
    }
    Ok(out)
}

/// Runs `qov sweep`.
pub fn run(args: SweepArgs) -> Result<String, CliError> {
    if !args.merge.is_empty() {
        return merge::merge(&args.merge, out_path(&args), args.force);
    }
    let Some(model_arg) = args.model.as_deref() else {
        return Err(CliError::Invalid(
            "`qov sweep` needs a MODEL and at least one --vary, e.g. `qov sweep quarter-7dof --controller skyhook \
             --vary csky=1000:8000:8`; or --merge FILES to join shard CSVs"
                .into(),
        ));
    };
    let loaded = load::load(model_arg)?;
    if args.list_metrics {
        return list_metrics(&args, &loaded);
    }
    let plant = plant(&args, loaded)?;
    let study = study(&args)?;
    let mut sweep = plant.prepare_sweep(&study).map_err(|e| match e {
        qov::Error::Sweep(SweepStudyError::Metric(e)) => CliError::Invalid(format!(
            "--metric: {e}\n  hint: `qov sweep {model_arg} --list-metrics` lists the model's metrics"
        )),
        other => failure(other),
    })?;
    let shard = match &args.shard {
        Some(text) => Shard::parse(text).map_err(|e| CliError::Invalid(format!("--shard: {e}")))?,
        None => Shard::WHOLE,
    };
    // The kernel, before the output is opened: a precision the kernel cannot give is an error.
    sweep.choose_kernel().map_err(failure)?;
    let kernel = sweep.kernel_name();
    let inputs = [
        Some(Path::new(model_arg)),
        args.parameters.params.as_deref(),
        crate::cli::args::road_file(&args.road),
    ];
    let out = out_path(&args)
        .map(|p| merge::open_out(p, args.force, inputs.into_iter().flatten()))
        .transpose()?;
    let engine = sweep.check_corners().map_err(failure)?;

    let total = sweep.runs().len();
    let slice = shard.runs(total);
    // Stdout gets each row as it comes, in run order: nothing proportional to the runs is held.
    let mut sink = match out {
        Some(f) => Sink::File(f),
        None => Sink::stdout(),
    };
    sink.write(&sweep.header(engine))?;
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(slice.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs, {per_sec}, eta {eta}",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    });
    // Time spent handing rows to the sink, taken out of the simulation's time.
    let mut writing = std::time::Duration::ZERO;
    let started = Instant::now();
    let result = sweep.for_each(
        slice.clone(),
        |row| row.csv(),
        |row: String| {
            if let Some(b) = &bar {
                b.inc(1);
            }
            let t = Instant::now();
            let r = sink.write(&row).map_err(Stop);
            writing += t.elapsed();
            if sink.closed() {
                // The reader has gone (`| head`): stop quietly.
                return Err(Stop(CliError::Invalid(String::new())));
            }
            r
        },
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if sink.closed() {
        return Ok(String::new());
    }
    result.map_err(|Stop(e)| e)?;
    let seconds = (started.elapsed() - writing).as_secs_f64();
    let steps = sweep.options().steps();
    let run_steps = slice.len() as f64 * steps as f64;
    if args.timing {
        eprintln!(
            "{}",
            serde_json::json!({
                "runs": slice.len(),
                "steps_per_run": steps,
                "run_steps": slice.len() * steps,
                "seconds": seconds,
                "run_steps_per_second": run_steps / seconds.max(1e-12),
                "threads": rayon::current_num_threads(),
                "kernel": kernel,
                "precision": sweep.precision().name(),
            })
        );
    }
    let to_stdout = matches!(sink, Sink::Stdout { .. });
    sink.finish()?;
    if to_stdout {
        return Ok(String::new());
    }
    Ok(format!(
        "{}: {} runs{} of {} steps in {:.3} s on {} threads, {kernel} kernel{} ({:.3e} run-steps/s); wrote {}\n",
        plant.model().name,
        slice.len(),
        if shard == Shard::WHOLE {
            String::new()
        } else {
            format!(" (shard {shard} of {total} runs)")
        },
        steps,
        seconds,
        rayon::current_num_threads(),
        match args.precision {
            PrecisionArg::F64 => "",
            PrecisionArg::F32 => " in f32",
        },
        run_steps / seconds.max(1e-9),
        out_path(&args)
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    ))
}
