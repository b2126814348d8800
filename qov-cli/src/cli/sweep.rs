//! `qov sweep MODEL --vary NAME=START:STOP:COUNT ...`: a parameter study, run in parallel on every core,
//! each run's metrics reduced on the fly (no trajectory is kept), one CSV row per run; and
//! `qov sweep --merge A.csv B.csv ...`, which joins the CSVs of a study's shards.
//!
//! Everything is checked before the first run: the model, `--set`/`--params`, the names and ranges of
//! `--vary` (every value at both ends of each range checked for what the parameter is), the road, the
//! controller, the metrics, `--shard`, and `--out` (a temporary file is opened beside it). Then every
//! corner of the parameter box is set up as a run would be (controller, road, integrator and its
//! stability limit), so a setting that fails at an end of a range fails before any work. The CSV is
//! written to the temporary file and renamed into place when the last run is done: whole or not at all.
//!
//! Built-in models run on the types `qov::model!` generated for them (through
//! [`qov::models::with_generated`], the dispatcher `qov sim` uses), other `.qov` files on the run-time
//! evaluator. Each run's road, controller and options are built by the same functions as `qov sim`'s,
//! so a run of a sweep gives the numbers `qov sim` gives for the same settings (on the batched kernel,
//! [`qov::core::study::batch`], to rounding: 1e-9 relative). The engine (run list,
//! shards, the on-the-fly metrics, the CSV and its merge) is [`qov::core::study`].

use super::error::CliError;
use super::load::{self, Loaded, Origin};
use super::sim::{self, ControllerKind, IntegratorArg};
use qov::Controller as ControllerFile;
use qov::ParameterSet;
use qov::core::model::Role;
use qov::core::study::batch::{LANES, LANES_F32, Lane, Outcome, Plan, Setup};
use qov::core::study::{self, Design, Range, RunList, Selection, Shard};
use qov::core::system::NumericSystem;
use qov::core::system::state_space::{RuntimeModel, StateSpace};
use qov::core::time::control::{ActuatorSensors, Law, Limits, Suspension};
use qov::core::time::road::{Profile, RoadInput};
use qov::core::time::simulate::{Integrator, Options, SimulateError, Simulation};
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The runs the batched path sets up, batches and writes at a time (its memory bound).
const WINDOW: usize = 4096;

/// The most parameter setups [`SetupCache`] keeps before it starts over.
const SETUP_CACHE: usize = 8192;

/// The batched path's parameter setups by parameter values (their bits), shared by the windows of a
/// sweep; `None` where the setup failed (such runs go to the scalar path, which gives the error).
type SetupCache = Mutex<std::collections::HashMap<Vec<u64>, Option<Arc<Setup>>>>;

fn poisoned() -> CliError {
    CliError::Invalid("a sweep worker panicked".into())
}

const SWEEP_HELP: &str = "\
What can be varied (--vary NAME=START:STOP:COUNT, repeatable)
  Any parameter of the model (see `qov show MODEL`), and the controller settings
  csky (skyhook gain), cgnd (groundhook gain) and alpha (hybrid weight), whether or not the model
  declares them. A varied gain replaces --csky/--cgnd/--alpha and the [controller] table of --params
  for each run, as if `qov sim --csky VALUE` were run; giving both --csky and --vary csky is an error.
  The controller itself is chosen as for `qov sim` (--controller, or the [controller] kind).

Runs (in parallel on every core; RAYON_NUM_THREADS=N uses N threads, e.g. a batch job's allocation)
  Grid (default): COUNT points from START to STOP inclusive, evenly spaced (COUNT=1 is START); the
  runs are the cartesian product of the ranges, the first --vary varying slowest.
  Random: --samples N draws N runs, each varied parameter uniform in [START, STOP] (give
  NAME=START:STOP, no COUNT); run r's values are draws r*d .. r*d+d-1 of the SplitMix64 stream of
  --seed (default 1), so they depend only on the seed and r.

Metrics (--metric NAME, repeatable or comma-separated; --list-metrics lists the model's)
  OUTPUT.STAT   every output of the model (DOF displacements and declared outputs); STAT is peak, max,
                min, peak_to_peak, rms, overshoot, settling_time (bump or step road), peak_acceleration,
                rms_acceleration (displacements and deflections)
  suspension.min|max|peak|range   suspension deflection (actuator upper end minus lower end), m
  iso2631.a_w|crest_factor|mtvv|vdv   ISO 2631-1 Wk at the seat (or --comfort-at DOF)
  max_force     largest actuator force, N
  tyre_load.TYRE.static_load|max_dynamic_load|rms_dynamic_load|max_load_ratio|rms_load_ratio|
                min_total_load|lift_off_time   for every spring to a road
  Default: the sprung mass's peak and rms acceleration, suspension.min and .max, every tyre's
  rms_dynamic_load, iso2631.a_w and max_force. Each run's metrics are the numbers `qov sim` reports
  for the same settings (to the bit with --kernel scalar; the batched kernel, which --kernel auto picks
  when every metric has a batched form, agrees to 1e-9 relative, and a time such as lift_off_time to
  within one step); an undefined value (not settled by the end, no lift-off) is an empty field.
  --precision f32 runs the batched kernel in f32, 16 runs per step instead of 8: each metric then
  agrees with f64's to 1e-4 of its largest magnitude over the runs (measured: 5e-5 at dt = 1e-4 over
  1 s), a time to within one step (unless a tyre only grazes zero load); a run whose statistics
  overflow f32 runs on the scalar kernel; the CSV's `# kernel:` line says f32.

CSV (--out FILE.csv, else stdout)
  `# qov sweep`, `# runs: N` and `# ` lines that define the study (model, runs, ranges, road,
  controller, integrator, kernel, every fixed parameter value), then the header
  `run,<varied>,<metrics>`, then one row per run in run order. Read it with e.g. pandas.read_csv(FILE, comment='#').

Shards (--shard K/N) and --merge
  --shard K/N runs the K-th of N contiguous blocks of the run indices (runs floor((K-1)T/N) to
  floor(KT/N)-1 of T), for a batch scheduler's array job; its file has the whole study's header.
  `qov sweep --merge A.csv B.csv ... [--out FILE.csv]` checks that the files have the same header,
  that no run is in two of them and none is missing, and writes the whole study's CSV: the same bytes
  as the study run in one piece.

Road SPEC: as for `qov sim` (see `qov sim --help`); the ISO 8608 road's seed is --road iso8608:seed=N.";

/// Arguments of `qov sweep`.
#[derive(Debug, clap::Args)]
#[command(
    after_long_help = SWEEP_HELP,
    after_help = "Use --help for what can be varied, the metrics, the CSV and sharding.",
    allow_negative_numbers = true
)]
pub struct SweepArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file.
    pub model: Option<String>,
    /// A range, e.g. `--vary csky=1000:8000:8` (NAME=START:STOP:COUNT; NAME=START:STOP with --samples).
    #[arg(long, value_name = "NAME=START:STOP:COUNT")]
    pub vary: Vec<String>,
    /// Draw N runs at random (uniform in each range) instead of a grid.
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// Seed of the random sampling (--samples; default 1).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// The road: bump, step, sine, chirp, iso8608[:class=C,speed=20,seed=1,...], csv:FILE[,...], flat.
    #[arg(long, value_name = "SPEC", default_value = "bump")]
    pub road: String,
    /// The control law (default passive, or the parameter file's [controller] kind).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerKind>,
    #[command(flatten)]
    pub gains: super::sim::GainArgs,
    /// Simulated time of each run, s.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub duration: f64,
    /// Time step, s.
    #[arg(long, value_name = "S", default_value_t = 1e-4)]
    pub dt: f64,
    /// The integrator.
    #[arg(long, value_enum, default_value_t = IntegratorArg::Rk4)]
    pub integrator: IntegratorArg,
    /// Fix a parameter for every run, e.g. `--set kt=200000`; repeatable, applied after --params.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// A TOML file of parameters and an optional [controller] table, as for `qov sim`.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,
    /// A metric per column, e.g. `--metric zsp.peak_acceleration,iso2631.a_w` (see --help).
    #[arg(long = "metric", value_name = "NAME", value_delimiter = ',')]
    pub metrics: Vec<String>,
    /// Print the model's metric names, one per line, and exit.
    #[arg(long)]
    pub list_metrics: bool,
    /// The DOF whose acceleration ISO 2631-1 weighs (default: the seat, else the sprung mass).
    #[arg(long, value_name = "DOF")]
    pub comfort_at: Option<String>,
    /// Write the CSV here (whole or not at all) instead of to stdout (`-` is stdout too).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Run only the K-th of N contiguous slices of the runs (1 <= K <= N).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The simulation kernel: `batched` advances 8 runs at once, 16 in f32 (not every metric has a
    /// batched form),
    /// `scalar` one run at a time, `auto` the batched one whenever the metrics allow it.
    #[arg(long, value_enum, default_value_t = KernelArg::Auto)]
    pub kernel: KernelArg,
    /// The batched kernel's arithmetic: `f64`, or `f32` for twice the runs per vector instruction
    /// (metrics to about 1e-4 relative of f64's; batched kernel only).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    pub precision: PrecisionArg,
    /// Print the simulation's wall time and throughput as one JSON object to stderr (for benches/peers).
    #[arg(long, hide = true)]
    pub timing: bool,
    /// Join the CSVs of a study's shards into the study's CSV (with --out, or to stdout).
    #[arg(
        long,
        value_name = "FILE.csv",
        num_args = 1..,
        conflicts_with_all = [
            "model", "vary", "samples", "seed", "controller", "csky", "cgnd", "alpha", "variant",
            "semi_active", "max_force", "set", "params", "metrics", "list_metrics", "comfort_at", "shard",
            "kernel", "precision", "timing",
        ]
    )]
    pub merge: Vec<PathBuf>,
}

/// Which kernel simulates the runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum KernelArg {
    /// The batched kernel when every metric has a batched form, else the scalar one.
    Auto,
    /// Eight runs at once, lanes of one vector register ([`qov::core::study::batch`]); an error if a metric
    /// has no batched form.
    Batched,
    /// One run at a time, through the same simulation as `qov sim`.
    Scalar,
}

/// The batched kernel's floating-point type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PrecisionArg {
    /// f64, 8 runs per step.
    F64,
    /// f32, 16 runs per step ([`qov::core::study::batch::Plan::run_lanes_in`]).
    F32,
}

impl PrecisionArg {
    /// The name the CSV header and the timing JSON give.
    fn name(self) -> &'static str {
        match self {
            PrecisionArg::F64 => "f64",
            PrecisionArg::F32 => "f32",
        }
    }

    /// The runs a batch advances together.
    fn lanes(self) -> usize {
        match self {
            PrecisionArg::F64 => LANES,
            PrecisionArg::F32 => LANES_F32,
        }
    }
}

/// The controller settings a sweep can vary besides the model's parameters.
const CONTROLLER_NAMES: [&str; 3] = ["csky", "cgnd", "alpha"];

/// What a varied name sets in each run.
#[derive(Debug, Clone, Copy)]
struct Varied {
    /// The model parameter of that name, if any.
    parameter: Option<usize>,
    /// The controller setting (index into [`CONTROLLER_NAMES`]), if the law uses it.
    controller: Option<usize>,
}

/// The output file: a temporary file beside it, opened before any work and renamed into place when
/// complete.
struct OutFile {
    path: PathBuf,
    temp: tempfile::NamedTempFile,
}

impl OutFile {
    fn open(path: &Path) -> Result<Self, CliError> {
        super::check_replaceable(path, "--out")?;
        if path.is_dir() {
            return Err(CliError::Invalid(format!(
                "--out `{}` is a folder; give a file name, e.g. `{}`",
                path.display(),
                path.join("sweep.csv").display()
            )));
        }
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if dir.exists() && !dir.is_dir() {
            return Err(CliError::Invalid(format!(
                "cannot write --out `{}`: `{}` is a file, not a folder",
                path.display(),
                dir.display()
            )));
        }
        let fail = |source| CliError::Write {
            path: path.display().to_string(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(fail)?;
        let temp = tempfile::Builder::new()
            .prefix(".qov-sweep-")
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(fail)?;
        Ok(OutFile {
            path: path.to_path_buf(),
            temp,
        })
    }

    fn persist(self) -> Result<(), CliError> {
        let path = self.path.display().to_string();
        self.temp.persist(&self.path).map_err(|e| CliError::Write {
            path,
            source: e.error,
        })?;
        Ok(())
    }
}

/// Where the CSV goes: the temporary file, or a string for stdout.
enum Sink {
    File(std::io::BufWriter<OutFile>),
    Stdout(String),
}

impl std::io::Write for OutFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.temp.as_file_mut().write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.temp.as_file_mut().flush()
    }
}

impl Sink {
    fn write(&mut self, text: &str) -> Result<(), CliError> {
        match self {
            Sink::Stdout(s) => {
                s.push_str(text);
                Ok(())
            }
            Sink::File(w) => w
                .write_all(text.as_bytes())
                .map_err(|source| CliError::Write {
                    path: w.get_ref().path.display().to_string(),
                    source,
                }),
        }
    }

    /// Renames the file into place (returns `None`), or gives the CSV for stdout.
    fn finish(self) -> Result<Option<String>, CliError> {
        match self {
            Sink::Stdout(s) => Ok(Some(s)),
            Sink::File(w) => {
                let path = w.get_ref().path.display().to_string();
                let file = w.into_inner().map_err(|e| CliError::Write {
                    path,
                    source: e.into_error(),
                })?;
                file.persist()?;
                Ok(None)
            }
        }
    }
}

/// A study, set up and checked.
struct Study<'a> {
    loaded: &'a Loaded,
    /// Whether the model is a built-in one with a generated type.
    generated: bool,
    args: &'a SweepArgs,
    base: ParameterSet,
    file: ControllerFile,
    varied: Vec<Varied>,
    runs: RunList,
    profile: Profile,
    options: Options,
    selection: Selection,
}

/// A hasher for keys that are hashes already: the key itself.
#[derive(Default)]
struct Prehashed(u64);

impl std::hash::Hasher for Prehashed {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = self.0.rotate_left(8) ^ u64::from(b);
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
}

/// The sweep's gain flags with the varied gains `gains` (csky, cgnd, alpha) in place of theirs.
fn gain_args(args: &SweepArgs, gains: [Option<f64>; 3]) -> sim::GainArgs {
    sim::GainArgs {
        csky: gains[0].or(args.gains.csky),
        cgnd: gains[1].or(args.gains.cgnd),
        alpha: gains[2].or(args.gains.alpha),
        ..args.gains.clone()
    }
}

/// A run's metrics (`None` for a dry run, which only sets up the simulation).
type RunMetrics = Option<Vec<Option<f64>>>;

/// What one run produced.
type RunOutput = Result<RunMetrics, SimulateError>;

/// One run on whatever implements the model's state space.
fn execute<M: StateSpace>(
    system: &M,
    study: &Study<'_>,
    values: &[f64],
    road: &RoadInput,
    controller: Suspension,
    dry: bool,
) -> RunOutput {
    if dry {
        Simulation::new(system, road, controller, study.options)?;
        return Ok(None);
    }
    study::simulate(
        system,
        study.loaded.model(),
        values,
        road,
        controller,
        study.options,
        &study.selection,
    )
    .map(Some)
}

impl Study<'_> {
    /// `csky=1000, ksp=20000`.
    fn describe_values(&self, values: &[f64]) -> String {
        self.runs
            .names()
            .zip(values)
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The run with varied values `values`: its parameters, controller and road.
    fn prepare(&self, values: &[f64]) -> Result<(ParameterSet, Suspension, RoadInput), CliError> {
        let model = self.loaded.model();
        let (params, law, limits) = self.law(values)?;
        let controller = Suspension::new(model, params.values(), law, limits)
            .map_err(|e| CliError::Invalid(e.to_string()))?;
        let road = self.road(&params)?;
        Ok((params, controller, road))
    }

    /// The parameters and the control law of the run with varied values `values` (the first part of
    /// [`Study::prepare`]).
    fn law(&self, values: &[f64]) -> Result<(ParameterSet, Law, Limits), CliError> {
        let model = self.loaded.model();
        let mut params = self.base.clone();
        let mut gains = [None; 3];
        for ((v, name), &value) in self.varied.iter().zip(self.runs.names()).zip(values) {
            if v.parameter.is_some() {
                params
                    .set(model, name, value)
                    .map_err(|source| CliError::Set {
                        text: format!("{name}={value}"),
                        source,
                    })?;
            }
            if let Some(g) = v.controller {
                gains[g] = Some(value);
            }
        }
        let (law, limits) = sim::law(
            self.args.controller,
            &gain_args(self.args, gains),
            &self.file,
            &params,
        )?;
        Ok((params, law, limits))
    }

    /// The road of a run with parameters `params`.
    fn road(&self, params: &ParameterSet) -> Result<RoadInput, CliError> {
        RoadInput::for_model(self.loaded.model(), params.values(), self.profile.clone())
            .map_err(|e| CliError::Invalid(format!("--road: {e}")))
    }

    /// The numeric matrices of a run (from the generated type for a built-in model).
    fn numeric(&self, params: &ParameterSet) -> Option<NumericSystem> {
        struct Numeric;
        impl qov::models::Visitor for Numeric {
            type Output = NumericSystem;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> NumericSystem {
                system.numeric()
            }
        }
        match (self.generated, self.loaded.source()) {
            (true, Origin::Builtin(b)) => {
                qov::models::with_generated(b.name, params.iter(), Numeric)?.ok()
            }
            _ => Some(NumericSystem::new(self.loaded.symbolic(), params)),
        }
    }

    /// The CSV rows of runs `runs`, in order, on the batched kernel, on every core. Runs with the same
    /// values of the parameters the model uses (they may differ in controller settings and in
    /// parameters of role `Unused`) share one [`Setup`], from `cache` or built once, and one set of
    /// controller measurements and road, and are batched together, so a batch's lanes share its
    /// matrices; the runs left over go into mixed batches. A run's result does not depend on its lane's
    /// neighbours. A run the batch cannot take or finish (its parameters, law, controller, road or
    /// setup fail, or its state stops being finite) runs on the scalar path, which gives its error.
    fn rows_batched(
        &self,
        plan: &Plan<'_>,
        cache: &SetupCache,
        runs: std::ops::Range<usize>,
    ) -> Result<Vec<String>, CliError> {
        use rayon::prelude::*;
        // A run's values, and when it could be set up its parameters, control law, setup key (the
        // values of the parameters the model's equations use: the setup does not depend on controller
        // gains kept beside the model, role `Unused`) and the key's hash, made here on every core.
        type Prepared = (Vec<f64>, Option<(ParameterSet, Law, Limits, Vec<u64>, u64)>);
        let model = self.loaded.model();
        let params = &model.parameters;
        let key = |p: &ParameterSet| {
            params
                .iter()
                .zip(p.values())
                .filter(|(d, _)| d.role != Role::Unused)
                .map(|(_, v)| v.to_bits())
                .collect::<Vec<u64>>()
        };
        let prepared: Vec<Prepared> = runs
            .clone()
            .into_par_iter()
            .map(|run| {
                let values = self.runs.run_values(run);
                let ready = self.law(&values).ok().map(|(p, law, limits)| {
                    let k = key(&p);
                    let h = std::hash::BuildHasher::hash_one(
                        &std::hash::BuildHasherDefault::<std::hash::DefaultHasher>::default(),
                        &k,
                    );
                    (p, law, limits, k, h)
                });
                (values, ready)
            })
            .collect();
        // Runs by parameter set, in order of first appearance; the setups this window still needs. A
        // run with its predecessor's key (as a sweep's innermost controller gain gives) joins its group
        // without a look-up; else its key's hash, made above on every core, finds the groups to
        // compare it with (this loop runs on one).
        let mut groups: Vec<(&[u64], Vec<usize>)> = Vec::new();
        let mut group_of: std::collections::HashMap<
            u64,
            Vec<usize>,
            std::hash::BuildHasherDefault<Prehashed>,
        > = std::collections::HashMap::default();
        let mut last: Option<(&[u64], usize)> = None;
        for (k, (_, ready)) in prepared.iter().enumerate() {
            if let Some((_, _, _, key, hash)) = ready {
                let g = match last {
                    Some((previous, g)) if previous == key.as_slice() => g,
                    _ => {
                        let same_hash = group_of.entry(*hash).or_default();
                        match same_hash.iter().find(|&&g| groups[g].0 == key.as_slice()) {
                            Some(&g) => g,
                            None => {
                                groups.push((key, Vec::new()));
                                same_hash.push(groups.len() - 1);
                                groups.len() - 1
                            }
                        }
                    }
                };
                last = Some((key, g));
                groups[g].1.push(k);
            }
        }
        let first = |g: usize| -> &ParameterSet {
            let (p, _, _, _, _) = prepared[groups[g].1[0]]
                .1
                .as_ref()
                .expect("grouped runs are ready");
            p
        };
        let missing: Vec<usize> = {
            let known = cache.lock().map_err(|_| poisoned())?;
            (0..groups.len())
                .filter(|&g| !known.contains_key(groups[g].0))
                .collect()
        };
        let built: Vec<(Vec<u64>, Option<Arc<Setup>>)> = missing
            .par_iter()
            .map(|&g| {
                let p = first(g);
                let setup = self
                    .numeric(p)
                    .and_then(|numeric| plan.setup(&numeric, p.values()).ok())
                    .map(Arc::new);
                (groups[g].0.to_vec(), setup)
            })
            .collect();
        let setups: Vec<Option<Arc<Setup>>> = {
            let mut known = cache.lock().map_err(|_| poisoned())?;
            let mut fresh: std::collections::HashMap<Vec<u64>, Option<Arc<Setup>>> =
                built.into_iter().collect();
            // This window's setups are taken before the cache may start over, so that a group it
            // knew is not left without one (its runs would go to the scalar path).
            let setups: Vec<Option<Arc<Setup>>> = groups
                .iter()
                .map(|(key, _)| match fresh.get(*key) {
                    Some(s) => s.clone(),
                    None => known.get(*key).cloned().flatten(),
                })
                .collect();
            if known.len() + fresh.len() > SETUP_CACHE {
                // Start over with this window's setups.
                known.clear();
                for ((key, _), setup) in groups.iter().zip(&setups) {
                    known.insert(key.to_vec(), setup.clone());
                }
            }
            known.extend(fresh.drain());
            setups
        };
        // A group's controller measurements and road, made once: they depend only on parameters the
        // model uses (a parameter of role `Unused` is in no kinematics and no delay), which the
        // group's runs share.
        let shared: Vec<Option<(Arc<[ActuatorSensors]>, RoadInput)>> = (0..groups.len())
            .into_par_iter()
            .map(|g| {
                let p = first(g);
                let road = self.road(p).ok()?;
                Some((ActuatorSensors::resolve(model, p.values()).into(), road))
            })
            .collect();
        // Each ready run's controller, with its group's measurements.
        let mut group_of_run = vec![usize::MAX; prepared.len()];
        for (g, (_, members)) in groups.iter().enumerate() {
            for &k in members {
                group_of_run[k] = g;
            }
        }
        let controllers: Vec<Option<Suspension>> = prepared
            .par_iter()
            .zip(&group_of_run)
            .map(|((_, ready), &g)| {
                let (_, law, limits, _, _) = ready.as_ref()?;
                let (sensors, _) = shared.get(g)?.as_ref()?;
                Suspension::with_sensors(model, *law, *limits, sensors.clone()).ok()
            })
            .collect();
        // Batches: each parameter set's runs in lanes of `width`, then the rest of every set mixed.
        let precision = self.args.precision;
        let width = precision.lanes();
        let mut batches: Vec<Vec<(usize, usize)>> = Vec::new();
        let mut rest: Vec<(usize, usize)> = Vec::new();
        for (g, (_, members)) in groups.iter().enumerate() {
            if setups[g].is_none() || shared[g].is_none() {
                continue;
            }
            let members: Vec<usize> = members
                .iter()
                .copied()
                .filter(|&k| controllers[k].is_some())
                .collect();
            let mut chunks = members.chunks_exact(width);
            batches.extend(chunks.by_ref().map(|c| c.iter().map(|&k| (g, k)).collect()));
            rest.extend(chunks.remainder().iter().map(|&k| (g, k)));
        }
        batches.extend(rest.chunks(width).map(<[_]>::to_vec));
        let done: Vec<Vec<(usize, Outcome)>> = batches
            .par_iter()
            .map(|batch| {
                let lanes: Vec<Lane<'_>> = batch
                    .iter()
                    .map(|&(g, k)| Lane {
                        setup: setups[g].as_deref().expect("set up"),
                        controller: controllers[k].as_ref().expect("a controller"),
                        road: &shared[g].as_ref().expect("measurements and road").1,
                    })
                    .collect();
                let outcomes = match precision {
                    PrecisionArg::F64 => plan.run_lanes::<LANES>(&lanes),
                    PrecisionArg::F32 => plan.run_lanes_in::<f32, LANES_F32>(&lanes),
                };
                batch.iter().map(|&(_, k)| k).zip(outcomes).collect()
            })
            .collect();
        let mut outcomes: Vec<Option<Outcome>> = vec![None; prepared.len()];
        for (k, o) in done.into_iter().flatten() {
            outcomes[k] = Some(o);
        }
        // By value: each run's preparation is dropped on the core that made its row, not afterwards on
        // one.
        prepared
            .into_par_iter()
            .zip(outcomes)
            .enumerate()
            .map(|(i, ((values, _), outcome))| {
                let run = runs.start + i;
                match outcome {
                    Some(Outcome::Metrics(m)) => Ok(study::csv_row(run, &values, &m)),
                    _ => self.row(run),
                }
            })
            .collect()
    }

    /// Sets up (and unless `dry`, runs) the run with varied values `values`; the second value says
    /// whether generated code ran it.
    fn run_values(
        &self,
        values: &[f64],
        dry: bool,
    ) -> Result<(RunMetrics, &'static str), CliError> {
        let (params, controller, road) = self.prepare(values)?;
        let values_now = params.values();
        struct Job<'s, 'a> {
            study: &'s Study<'a>,
            values: &'s [f64],
            road: &'s RoadInput,
            controller: Suspension,
            dry: bool,
        }
        impl qov::models::Visitor for Job<'_, '_> {
            type Output = RunOutput;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> RunOutput {
                execute(
                    system,
                    self.study,
                    self.values,
                    self.road,
                    self.controller,
                    self.dry,
                )
            }
        }
        if let (true, Origin::Builtin(b)) = (self.generated, self.loaded.source()) {
            let job = Job {
                study: self,
                values: values_now,
                road: &road,
                controller,
                dry,
            };
            let out = qov::models::with_generated(b.name, params.iter(), job)
                .ok_or_else(|| {
                    CliError::Invalid(format!("built-in model `{}` has no generated code", b.name))
                })?
                .map_err(|source| CliError::Set {
                    text: "--set/--params/--vary".into(),
                    source,
                })?;
            return Ok((out.map_err(sim::simulate_error)?, "generated"));
        }
        let system = RuntimeModel::new(self.loaded.symbolic(), &params);
        let out = execute(&system, self, values_now, &road, controller, dry)
            .map_err(sim::simulate_error)?;
        Ok((out, "runtime"))
    }

    /// Run `run`'s CSV row.
    fn row(&self, run: usize) -> Result<String, CliError> {
        let values = self.runs.run_values(run);
        let context = |e: CliError| {
            CliError::Invalid(format!(
                "run {run} ({}): {}",
                self.describe_values(&values),
                e.render().trim_start_matches("error: ")
            ))
        };
        let (metrics, _) = self.run_values(&values, false).map_err(context)?;
        Ok(study::csv_row(run, &values, &metrics.unwrap_or_default()))
    }
}

/// Which setting a varied name sets, or why it cannot be varied.
fn resolve(name: &str, loaded: &Loaded, args: &SweepArgs, law: &Law) -> Result<Varied, CliError> {
    let model = loaded.model();
    let parameter = model.parameter_index(name);
    let controller = CONTROLLER_NAMES.iter().position(|n| *n == name);
    let Some(g) = controller else {
        return match parameter {
            Some(i) => Ok(Varied {
                parameter: Some(i),
                controller: None,
            }),
            None => {
                let candidates = model
                    .parameters
                    .iter()
                    .map(|p| p.name.as_str())
                    .chain(CONTROLLER_NAMES);
                let hint = study::suggest(name, candidates)
                    .map(|h| format!("\n  hint: {h}"))
                    .unwrap_or_default();
                Err(CliError::Invalid(format!(
                    "--vary: unknown parameter `{name}` in model `{}`{hint}\n  what can be varied: the model's \
                     parameters ({}) and the controller settings {}",
                    model.name,
                    model
                        .parameters
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    CONTROLLER_NAMES.join(", ")
                )))
            }
        };
    };
    let flag = [args.gains.csky, args.gains.cgnd, args.gains.alpha][g];
    if let Some(v) = flag {
        return Err(CliError::Invalid(format!(
            "--{name} {v} and --vary {name}=... both set `{name}`; give one"
        )));
    }
    let used = match law {
        Law::Passive => false,
        Law::Skyhook { .. } => g == 0,
        Law::Groundhook { .. } => g == 1,
        Law::Hybrid { .. } => true,
    };
    let effective_parameter = parameter.filter(|&i| model.parameters[i].role != Role::Unused);
    if !used && effective_parameter.is_none() {
        let wants = ["skyhook or hybrid", "groundhook or hybrid", "hybrid"][g];
        return Err(CliError::Invalid(format!(
            "--vary {name}: `{name}` is a controller setting, but the {} controller does not use it, so \
             every run would be the same; choose --controller {wants}",
            law.name()
        )));
    }
    Ok(Varied {
        parameter,
        controller: used.then_some(g),
    })
}

fn setup<'a>(args: &'a SweepArgs, loaded: &'a Loaded) -> Result<Study<'a>, CliError> {
    let model = loaded.model();
    let (base, file) = sim::parameters(model, args.params.as_deref(), &args.set)?;
    for (flag, value) in [("--dt", args.dt), ("--duration", args.duration)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(CliError::Invalid(format!(
                "{flag} must be a positive number of seconds, found {value}"
            )));
        }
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
    let profile = args.road.parse::<qov::Road>()?.profile(args.duration)?;
    let transient = profile.transient().is_some();
    let selection = Selection::new(
        model,
        &args.metrics,
        args.comfort_at.as_deref(),
        transient,
        args.dt,
    )
    .map_err(|e| {
        CliError::Invalid(format!(
            "--metric: {e}\n  hint: `qov sweep {} --list-metrics` lists the model's metrics",
            args.model.as_deref().unwrap_or("MODEL")
        ))
    })?;

    // The ranges: names first, then the ranges themselves.
    let design = match args.samples {
        Some(samples) => Design::Random {
            samples,
            seed: args.seed.unwrap_or(1),
        },
        None => {
            if args.seed.is_some() {
                return Err(CliError::Invalid(
                    "--seed seeds the random sampling of --samples N; without --samples the runs are a grid \
                     (the ISO 8608 road's seed is --road iso8608:seed=N)"
                        .into(),
                ));
            }
            Design::Grid
        }
    };
    let vary_error = |e: study::StudyError| CliError::Invalid(format!("--vary {e}"));
    let ranges: Vec<Range> = args
        .vary
        .iter()
        .map(|t| Range::parse(t))
        .collect::<Result<_, _>>()
        .map_err(vary_error)?;
    // The controller at the first corner tells which gains the law uses.
    let mut start_gains = [None; 3];
    for r in &ranges {
        if let Some(g) = CONTROLLER_NAMES.iter().position(|n| *n == r.name)
            && [args.gains.csky, args.gains.cgnd, args.gains.alpha][g].is_none()
        {
            start_gains[g] = Some(r.start);
        }
    }
    let (law, _, _) = sim::control(args.controller, &gain_args(args, start_gains), &file, &base)?;
    let mut varied = Vec::with_capacity(ranges.len());
    for r in &ranges {
        let v = resolve(&r.name, loaded, args, &law)?;
        if args
            .set
            .iter()
            .any(|s| s.split_once('=').is_some_and(|(n, _)| n.trim() == r.name))
        {
            return Err(CliError::Invalid(format!(
                "`{}` is both fixed by --set and varied by --vary; give one",
                r.name
            )));
        }
        varied.push(v);
    }
    let runs = RunList::new(ranges, design).map_err(vary_error)?;
    // Every value of a range lies between its ends, so both ends suit the parameter's role.
    for (r, v) in runs.ranges().iter().zip(&varied) {
        if let Some(i) = v.parameter {
            for (end, value) in [("START", r.start), ("STOP", r.stop)] {
                model.parameters[i]
                    .role
                    .check(&r.name, value)
                    .map_err(|reason| {
                        CliError::Invalid(format!(
                            "--vary {}: at {end} = {value}: {reason}",
                            r.text()
                        ))
                    })?;
            }
        }
    }
    let options = Options {
        dt: args.dt,
        duration: args.duration,
        integrator: match args.integrator {
            IntegratorArg::Rk4 => Integrator::Rk4,
            IntegratorArg::Zoh => Integrator::Zoh,
        },
    };
    struct Probe;
    impl qov::models::Visitor for Probe {
        type Output = ();
        fn visit<M: StateSpace + Sync>(self, _system: &M) {}
    }
    let generated = match loaded.source() {
        Origin::Builtin(b) => qov::models::with_generated(b.name, [], Probe).is_some(),
        Origin::File(_) | Origin::Text(_) => false,
    };
    Ok(Study {
        loaded,
        generated,
        args,
        base,
        file,
        varied,
        runs,
        profile,
        options,
        selection,
    })
}

/// The `# ` lines that define the study (nothing about the shard, so every shard has the same header).
fn comments(study: &Study<'_>, engine: &str, kernel: &str) -> Vec<String> {
    let model = study.loaded.model();
    let mut out = vec![
        format!("model: {} ({engine} code)", model.name),
        format!(
            "design: {}{}",
            study.runs.describe(),
            if matches!(study.runs.design(), Design::Grid) && study.runs.ranges().len() > 1 {
                ", the first range varying slowest"
            } else {
                ""
            }
        ),
        format!(
            "vary: {}",
            study
                .runs
                .ranges()
                .iter()
                .map(Range::text)
                .collect::<Vec<_>>()
                .join(" ")
        ),
        format!("road: {}", study.profile.describe()),
    ];
    let first = study.runs.run_values(0);
    let mut gains = [None; 3];
    let mut varied_gains = Vec::new();
    for ((v, name), value) in study.varied.iter().zip(study.runs.names()).zip(&first) {
        if let Some(g) = v.controller {
            gains[g] = Some(*value);
            varied_gains.push(name);
        }
    }
    if let Ok((law, limits, _)) = sim::control(
        study.args.controller,
        &gain_args(study.args, gains),
        &study.file,
        &study.base,
    ) {
        let mut line = format!("controller: {}", sim::describe(&law, &limits));
        if !varied_gains.is_empty() {
            line.push_str(&format!(
                " at the first run; varied: {}",
                varied_gains.join(", ")
            ));
        }
        out.push(line);
    }
    let o = &study.options;
    out.push(format!(
        "integrator: {}, dt {} s, duration {} s ({} steps per run)",
        o.integrator.name(),
        o.dt,
        o.steps() as f64 * o.dt,
        o.steps()
    ));
    let precision = study.args.precision;
    out.push(format!(
        "kernel: {kernel}{}",
        match (kernel, precision) {
            ("batched", PrecisionArg::F64) => format!(" ({LANES} runs per step)"),
            ("batched", p) => format!(", {} ({} runs per step)", p.name(), p.lanes()),
            _ => String::new(),
        }
    ));
    if let Some(j) = study.selection.comfort_dof()
        && study.selection.names().any(|n| n.starts_with("iso2631."))
    {
        out.push(format!("comfort: ISO 2631-1 Wk at {}", model.dofs[j].name));
    }
    let fixed: Vec<String> = study
        .base
        .iter()
        .filter(|(n, _)| !study.runs.names().any(|v| v == *n))
        .map(|(n, v)| format!("{n}={v}"))
        .collect();
    out.push(format!("fixed parameters: {}", fixed.join(" ")));
    out
}

fn merge(files: &[PathBuf], out: Option<&Path>) -> Result<String, CliError> {
    let out = out.map(OutFile::open).transpose()?;
    let texts = files
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .map(|t| (p.display().to_string(), t))
                .map_err(|source| CliError::Read {
                    path: p.display().to_string(),
                    source,
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let merged =
        study::merge_csv(&texts).map_err(|e| CliError::Invalid(format!("--merge: {e}")))?;
    let Some(out) = out else { return Ok(merged) };
    let path = out.path.display().to_string();
    let mut sink = Sink::File(std::io::BufWriter::new(out));
    sink.write(&merged)?;
    sink.finish()?;
    let rows = merged.lines().filter(|l| !l.starts_with('#')).count() - 1;
    Ok(format!(
        "merged {} files: {rows} runs; wrote {path}\n",
        files.len()
    ))
}

/// `--out`'s file, `None` for stdout (no flag, or `-`).
fn out_path(args: &SweepArgs) -> Option<&Path> {
    args.out.as_deref().filter(|p| *p != Path::new("-"))
}

/// Runs `qov sweep`.
pub fn run(args: SweepArgs) -> Result<String, CliError> {
    if !args.merge.is_empty() {
        return merge(&args.merge, out_path(&args));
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
        let transient = args
            .road
            .parse::<qov::Road>()?
            .profile(args.duration)?
            .transient()
            .is_some();
        let comfort = match &args.comfort_at {
            Some(name) => loaded.model().dof_index(name).is_some(),
            None => qov::core::time::metrics::comfort_dof(loaded.model()).is_some(),
        };
        let defaults = Selection::default_names(loaded.model(), comfort);
        let mut out = String::new();
        for name in Selection::available(loaded.model(), comfort, transient) {
            out.push_str(&name);
            if defaults.contains(&name) {
                out.push_str("  (default)");
            }
            out.push('\n');
        }
        return Ok(out);
    }
    let study = setup(&args, &loaded)?;
    let shard = match &args.shard {
        Some(text) => Shard::parse(text).map_err(|e| CliError::Invalid(format!("--shard: {e}")))?,
        None => Shard::WHOLE,
    };
    // The kernel, before the output is opened: a precision the kernel cannot give is an error.
    let batch = match args.kernel {
        KernelArg::Scalar => None,
        _ => Some(Plan::new(loaded.model(), &study.selection, study.options)),
    };
    let precision = args.precision.name();
    let plan = match (args.kernel, batch, args.precision) {
        (KernelArg::Scalar, _, PrecisionArg::F32) => {
            return Err(CliError::Invalid(format!(
                "--precision {precision} runs on the batched kernel only (the scalar kernel runs in \
                 f64): drop --kernel scalar or --precision {precision}"
            )));
        }
        (_, Some(Err(e)), PrecisionArg::F32) => {
            return Err(CliError::Invalid(format!(
                "--precision {precision} runs on the batched kernel only, and metric `{}` has no \
                 batched form ({}): drop that metric or --precision {precision}",
                e.metric, e.reason
            )));
        }
        (KernelArg::Batched, Some(Err(e)), _) => {
            return Err(CliError::Invalid(format!("--kernel batched: {e}")));
        }
        (_, batch, _) => batch.and_then(Result::ok),
    };
    let kernel = if plan.is_some() { "batched" } else { "scalar" };
    let out = out_path(&args).map(OutFile::open).transpose()?;

    // Every corner of the parameter box, set up as a run would be, before any work.
    let mut engine = "runtime";
    for corner in study.runs.corners() {
        let (_, e) = study.run_values(&corner, true).map_err(|e| {
            CliError::Invalid(format!(
                "at the corner {} of the ranges: {}",
                study.describe_values(&corner),
                e.render().trim_start_matches("error: ")
            ))
        })?;
        engine = e;
    }

    let total = study.runs.len();
    let slice = shard.runs(total);
    let mut sink = match out {
        Some(f) => Sink::File(std::io::BufWriter::new(f)),
        None => Sink::Stdout(String::new()),
    };
    let columns: Vec<&str> = study.runs.names().chain(study.selection.names()).collect();
    sink.write(&study::csv_header(
        total,
        &comments(&study, engine, kernel),
        columns.iter().copied(),
    ))?;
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
    let mut write = |row: &str| {
        let t = Instant::now();
        let r = sink.write(row);
        writing += t.elapsed();
        r
    };
    let started = Instant::now();
    let result = match &plan {
        None => study::run_ordered(
            slice.clone(),
            1024,
            |run| {
                let row = study.row(run);
                if let Some(b) = &bar {
                    b.inc(1);
                }
                row
            },
            |_, row| write(&row),
        ),
        Some(plan) => {
            let cache = SetupCache::default();
            let mut result = Ok(());
            let mut start = slice.start;
            while start < slice.end && result.is_ok() {
                let end = (start + WINDOW).min(slice.end);
                result = study
                    .rows_batched(plan, &cache, start..end)
                    .and_then(|rows| rows.iter().try_for_each(|row| write(row)));
                if let Some(bar) = &bar {
                    bar.inc((end - start) as u64);
                }
                start = end;
            }
            result
        }
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    result?;
    let seconds = (started.elapsed() - writing).as_secs_f64();
    let steps = study.options.steps();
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
                "precision": precision,
            })
        );
    }
    let csv = sink.finish()?;
    if let Some(csv) = csv {
        return Ok(csv);
    }
    Ok(format!(
        "{}: {} runs{} of {} steps in {:.3} s on {} threads, {kernel} kernel{} ({:.3e} run-steps/s); wrote {}\n",
        study.loaded.model().name,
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
