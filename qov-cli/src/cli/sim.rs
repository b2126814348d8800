//! `qov sim MODEL`: a time-domain run with a road input and a controller, and its metrics.
//!
//! Built-in models run on the types `qov::model!` generated for them; any other `.qov` file runs on the
//! run-time evaluator ([`qov::Plant::simulate_plan`] chooses). Both give the same numbers.

use super::error::CliError;
use super::load::{self, Loaded};
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::controller_spec::ControllerKind as Kind;
use qov::core::time::metrics::Metrics;
use qov::core::time::run::{Outcome, RunPlan};
use qov::core::time::simulate::{Integrator, Options, SimulateError, Trajectory};
use qov::{Controller, Engine, Model, ParameterSet, Road};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

const ROAD_HELP: &str = "\
Road SPEC: KIND or KIND:key=value,... (every parameter has a default)
  bump     raised cosine (the paper's): height=0.03 m, start=0.5 s, length=0.25 s (its duration)
  step     height=0.03 m, start=0.5 s, rise=0 s (half-cosine rise time; 0 for an ideal step)
  sine     amplitude=0.015 m, frequency=1 Hz, start=0 s
  chirp    linear sweep: amplitude=0.01 m, f0=0.5 Hz, f1=20 Hz, start=0 s, sweep=(duration - start) s
  iso8608  ISO 8608 random road: class=C (A-H), speed=20 m/s, seed=1, length=(speed * duration + 1) m,
           nmin=0.011, nmax=2.83 cycles/m, spacing=0.02 m, taper=5 m (fade-in),
           coherence=C: the right track (channels declared `track = right`) gets its own profile of the
           same class with squared coherence C to the left one (0 independent, 1 equal; default: equal)
  csv:FILE two columns (time or distance, height in m), optional header, `#` comments;
           options axis=time|distance (default: from the header, else time), speed=V m/s (for distance)
  flat     no road input
Every road channel of the model gets the profile, delayed by the channel's `delay = ...` expression.";

/// How `sim` prints its result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A readable summary of the metrics.
    Text,
    /// The metrics as one JSON object.
    Json,
}

/// The control law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ControllerKind {
    /// No actuator force.
    Passive,
    /// Skyhook: fd = csky * vs when switched on (see --variant).
    Skyhook,
    /// Groundhook: fd = -cgnd * vu when the damper can realise it.
    Groundhook,
    /// alpha * skyhook + (1 - alpha) * groundhook.
    Hybrid,
}

/// The skyhook switching condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum VariantArg {
    /// Karnopp's on-off skyhook, on while vs * (vs - vu) > 0 (the default: it reproduces the paper's findings).
    Classical,
    /// The paper's Eq. (12) as extracted, on while vs * vu > 0.
    Paper,
}

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IntegratorArg {
    /// Classical fourth-order Runge-Kutta; the step is checked against the fastest mode first.
    Rk4,
    /// Exact discretisation (matrix exponential), force held and road interpolated over each step.
    Zoh,
}

/// The control law's gains and limits, shared by `sim`, `sweep` and `freq`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct GainArgs {
    /// Skyhook gain, Ns/m (default: [controller] csky in --params, else the model's `csky` parameter).
    #[arg(long, value_name = "NS/M")]
    pub csky: Option<f64>,
    /// Groundhook gain, Ns/m (default: [controller] cgnd, else the model's `cgnd` parameter, else csky).
    #[arg(long, value_name = "NS/M")]
    pub cgnd: Option<f64>,
    /// Hybrid weight of the skyhook part, 0 to 1 (default 0.5).
    #[arg(long, value_name = "A")]
    pub alpha: Option<f64>,
    /// Skyhook switching condition (default classical).
    #[arg(long, value_enum)]
    pub variant: Option<VariantArg>,
    /// Semi-active constraint: drop any force the damper could not produce (fd * (vs - vu) < 0).
    #[arg(long)]
    pub semi_active: bool,
    /// Saturate the actuator force at this magnitude, N.
    #[arg(long, value_name = "N")]
    pub max_force: Option<f64>,
}

/// Arguments of `qov sim`.
#[derive(Debug, clap::Args)]
#[command(
    after_long_help = ROAD_HELP,
    after_help = "Use --help for the road specifications.",
    allow_negative_numbers = true
)]
pub struct SimArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file.
    pub model: String,
    /// The road: bump, step, sine, chirp, iso8608[:class=C,speed=20,seed=1,...], csv:FILE[,axis=..,speed=..], flat.
    #[arg(long, value_name = "SPEC", default_value = "bump")]
    pub road: String,
    /// Bump height, m (--road bump; default 0.03).
    #[arg(long, value_name = "M")]
    pub bump_height: Option<f64>,
    /// Bump start time, s (--road bump; default 0.5).
    #[arg(long, value_name = "S")]
    pub bump_start: Option<f64>,
    /// Bump duration, s: its length over the speed (--road bump; default 0.25).
    #[arg(long, value_name = "S")]
    pub bump_length: Option<f64>,
    /// Amplitude, m (--road sine or chirp).
    #[arg(long, value_name = "M")]
    pub amplitude: Option<f64>,
    /// Frequency, Hz (--road sine).
    #[arg(long, value_name = "HZ")]
    pub frequency: Option<f64>,
    /// Vehicle speed, m/s (--road iso8608, or a csv profile over distance).
    #[arg(long, value_name = "M/S")]
    pub speed: Option<f64>,
    /// Seed of the random road (--road iso8608).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// The control law (default passive, or the parameter file's [controller] kind).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerKind>,
    #[command(flatten)]
    pub gains: GainArgs,
    /// Simulated time, s.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub duration: f64,
    /// Time step, s.
    #[arg(long, value_name = "S", default_value_t = 1e-4)]
    pub dt: f64,
    /// The integrator.
    #[arg(long, value_enum, default_value_t = IntegratorArg::Rk4)]
    pub integrator: IntegratorArg,
    /// Override a parameter, e.g. `--set ksp=25000`; repeatable, applied in order after --params.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// A TOML file of `name = number` parameters (or a `[parameters]` table), and optionally a
    /// `[controller]` table: kind, csky, cgnd, alpha, variant, semi_active, max_force.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,
    /// Write `timeseries.csv` and `metrics.json` into this folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write every Nth step to the CSV (metrics always use every step).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub csv_every: usize,
    /// The DOF whose acceleration ISO 2631-1 weighs (default: the seat, else the sprung mass).
    #[arg(long, value_name = "DOF")]
    pub comfort_at: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Hidden timing flags for benches/peers.
    #[command(flatten)]
    pub measure: TimingArgs,
}

/// The hidden `--timing` and `--repeat` flags of `qov sim` and `qov freq` (for benches/peers).
#[derive(Debug, Clone, clap::Args)]
pub struct TimingArgs {
    /// Add the computation's wall time to the JSON (for benches/peers).
    #[arg(long, hide = true)]
    pub timing: bool,
    /// With --timing: do the work this many times in this process and report the median beside the
    /// first (as benches/peers times the Python tools, call after call in one interpreter); a sine
    /// sweep runs once.
    #[arg(
        long,
        hide = true,
        value_name = "N",
        default_value_t = 1,
        requires = "timing",
        value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
    )]
    pub repeat: usize,
}

impl Default for TimingArgs {
    /// No timing, one run.
    fn default() -> Self {
        TimingArgs {
            timing: false,
            repeat: 1,
        }
    }
}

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

/// The JSON description of a control law with its limits.
fn describe_json(law: Law, limits: Limits) -> Value {
    let mut description = json!({ "law": law.name() });
    match law {
        Law::Passive => {}
        Law::Skyhook { gain, variant } => {
            description["csky"] = json!(gain);
            description["variant"] = json!(variant.name());
        }
        Law::Groundhook { gain } => description["cgnd"] = json!(gain),
        Law::Hybrid {
            sky_gain,
            ground_gain,
            alpha,
            variant,
        } => {
            description["csky"] = json!(sky_gain);
            description["cgnd"] = json!(ground_gain);
            description["alpha"] = json!(alpha);
            description["variant"] = json!(variant.name());
        }
    }
    description["semi_active"] = json!(limits.semi_active);
    description["max_force"] = json!(limits.max_force);
    description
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

/// The time series `--out DIR` writes.
const TIMESERIES_FILE: &str = "timeseries.csv";
/// The metrics `--out DIR` writes.
const METRICS_FILE: &str = "metrics.json";

/// The output folder's two files, opened as temporary files in it before the run (so that an unwritable
/// folder fails first) and renamed into place when complete.
struct OutFiles {
    dir: PathBuf,
    csv: tempfile::NamedTempFile,
    json: tempfile::NamedTempFile,
}

impl OutFiles {
    fn open(dir: &Path) -> Result<Self, CliError> {
        let fail = |source| CliError::Write {
            path: dir.display().to_string(),
            source,
        };
        // The files are renamed into place: one that is a device, FIFO or socket would be replaced.
        for name in [TIMESERIES_FILE, METRICS_FILE] {
            super::check_replaceable(&dir.join(name), "--out")?;
        }
        std::fs::create_dir_all(dir).map_err(fail)?;
        let temp = || {
            tempfile::Builder::new()
                .prefix(".qov-sim-")
                .suffix(".tmp")
                .tempfile_in(dir)
                .map_err(fail)
        };
        Ok(OutFiles {
            dir: dir.to_path_buf(),
            csv: temp()?,
            json: temp()?,
        })
    }

    fn finish(
        mut self,
        csv: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
        json: &str,
    ) -> Result<(), CliError> {
        let (csv_path, json_path) = (self.dir.join(TIMESERIES_FILE), self.dir.join(METRICS_FILE));
        let fail = |path: &Path| {
            let path = path.display().to_string();
            move |source| CliError::Write { path, source }
        };
        {
            let mut w = std::io::BufWriter::new(self.csv.as_file_mut());
            csv(&mut w).map_err(fail(&csv_path))?;
            w.flush().map_err(fail(&csv_path))?;
        }
        self.json
            .as_file_mut()
            .write_all(json.as_bytes())
            .map_err(fail(&json_path))?;
        self.csv
            .persist(&csv_path)
            .map_err(|e| fail(&csv_path)(e.error))?;
        self.json
            .persist(&json_path)
            .map_err(|e| fail(&json_path)(e.error))?;
        Ok(())
    }
}

/// The CSV: time, roads, states, DOF accelerations, actuator forces, then the declared outputs.
fn write_csv(
    w: &mut dyn std::io::Write,
    model: &Model,
    t: &Trajectory,
    every: usize,
) -> std::io::Result<()> {
    let nd = model.dof_count();
    let declared = nd..t.output_names.len();
    let mut header: Vec<String> = vec!["time".into()];
    header.extend(t.road_names.iter().cloned());
    header.extend(t.state_names.iter().cloned());
    header.extend(model.dofs.iter().map(|d| format!("{}_ddot", d.name)));
    header.extend(t.control_names.iter().cloned());
    header.extend(t.output_names[declared.clone()].iter().cloned());
    writeln!(w, "{}", header.join(","))?;
    let (nr, ns, nc, no) = (
        t.road_names.len(),
        t.state_names.len(),
        t.control_names.len(),
        t.output_names.len(),
    );
    let mut line = String::new();
    let last = t.len().saturating_sub(1);
    for i in (0..t.len()).filter(|i| i % every.max(1) == 0 || *i == last) {
        line.clear();
        let _ = write!(line, "{}", t.times[i]);
        let rows = [
            &t.roads[i * nr..(i + 1) * nr],
            &t.states[i * ns..(i + 1) * ns],
            &t.accelerations[i * nd..(i + 1) * nd],
            &t.controls[i * nc..(i + 1) * nc],
            &t.outputs[i * no + nd..(i + 1) * no],
        ];
        for v in rows.iter().flat_map(|r| r.iter()) {
            let _ = write!(line, ",{v}");
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// `skyhook (classical, csky 5000 Ns/m, semi-active, |fd| <= 300 N)`.
pub(crate) fn describe(law: &Law, limits: &Limits) -> String {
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

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("-".into(), |x| format!("{x:.4}{unit}"))
}

fn text_report(header: &str, m: &Metrics) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{header}\n");
    let width = m
        .metrics
        .0
        .iter()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(6)
        .max(6);
    let _ = writeln!(
        out,
        "{:<width$}  {:>11} {:>10} {:>10} {:>11} {:>12} {:>12}",
        "output", "peak", "overshoot", "settling", "rms", "peak accel", "rms accel"
    );
    for (name, o) in &m.metrics.0 {
        let _ = writeln!(
            out,
            "{name:<width$}  {:>11.5e} {:>10} {:>10} {:>11.5e} {:>12} {:>12}",
            o.peak,
            opt(o.overshoot, ""),
            opt(o.settling_time, "s"),
            o.rms,
            opt(o.peak_acceleration, ""),
            opt(o.rms_acceleration, "")
        );
    }
    let _ = writeln!(out);
    if let Some(d) = &m.suspension_deflection {
        let _ = writeln!(
            out,
            "suspension deflection ({}): min {:.2} mm, max {:.2} mm; limit +-{} mm: {}",
            d.measured.join(", "),
            1e3 * d.min,
            1e3 * d.max,
            1e3 * d.limit,
            if d.within_limit { "within" } else { "EXCEEDED" }
        );
    }
    for (name, t) in &m.tyre_load.0 {
        let _ = writeln!(
            out,
            "tyre `{name}`: static load {:.1} N, dynamic load up to {:.1} N ({:.1} % of static, rms {:.1} %); {}",
            t.static_load,
            t.max_dynamic_load,
            100.0 * t.max_load_ratio,
            100.0 * t.rms_load_ratio,
            match t.lift_off_time {
                Some(at) => format!("it would leave the road at t = {at:.4} s"),
                None => "it stays on the road".into(),
            }
        );
    }
    if let Some(c) = &m.iso2631 {
        let e = &c.evaluation;
        let _ = writeln!(
            out,
            "ISO 2631-1 {} at {}: a_w = {:.4} m/s^2 ({}), crest factor {:.1}{}, MTVV {:.4} m/s^2, VDV {:.4} m/s^1.75",
            e.weighting,
            c.location,
            e.a_w,
            e.category,
            e.crest_factor,
            if e.basic_method_applies {
                ""
            } else {
                " (> 9: see MTVV and VDV)"
            },
            e.mtvv,
            e.vdv
        );
    }
    let _ = writeln!(out, "largest actuator force: {:.1} N", m.max_force);
    out
}

/// Runs `qov sim`.
pub fn run(args: SimArgs) -> Result<String, CliError> {
    let loaded = load::load(&args.model)?;
    let model = loaded.model();
    let (params, controller_file) = parameters(model, args.params.as_deref(), &args.set)?;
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
    for (flag, value) in [("--dt", args.dt), ("--duration", args.duration)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(CliError::Invalid(format!(
                "{flag} must be a positive number of seconds, found {value}"
            )));
        }
    }
    // An unwritable folder is an error before the run.
    let out = args.out.as_deref().map(OutFiles::open).transpose()?;
    let values = params.values().to_vec();
    let road = road_spec(&args)?.input(model, &values, args.duration)?;
    let (law, limits, controller_json) =
        control(args.controller, &args.gains, &controller_file, &params)?;
    let controller = Suspension::new(model, &values, law, limits)
        .map_err(|e| CliError::Invalid(e.to_string()))?;
    let options = Options {
        dt: args.dt,
        duration: args.duration,
        integrator: match args.integrator {
            IntegratorArg::Rk4 => Integrator::Rk4,
            IntegratorArg::Zoh => Integrator::Zoh,
        },
    };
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
