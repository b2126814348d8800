//! The arguments of `qov sweep` and its long help.

use crate::cli::sim::{ControllerKind, GainArgs};
use qov::core::study::sweep::{Kernel, Precision};
use std::path::PathBuf;

const SWEEP_HELP: &str = "\
What can be varied (--vary NAME=START:STOP:COUNT, repeatable)
  Any parameter of the model (see `qov show MODEL`), and the controller settings
  csky (skyhook gain), cgnd (groundhook gain) and alpha (hybrid weight), whether or not the model
  declares them. A varied gain replaces --csky/--cgnd/--alpha and the [controller] table of --params
  for each run, as if `qov sim --csky VALUE` were run; giving both --csky and --vary csky is an error.
  The controller itself is chosen as for `qov sim` (--controller, or the [controller] kind).

Runs (in parallel on every core; RAYON_NUM_THREADS=N uses N threads, e.g. a batch job's allocation)
  Grid (default): COUNT points from START to STOP inclusive, evenly spaced (COUNT=1 is START); the
  runs are the cartesian product of the ranges, the first --vary varying slowest. The third number
  is a count, not MATLAB's STOP: a COUNT above 10 that MATLAB would read as START:STEP:STOP
  (COUNT >= START + STOP, e.g. csky=0:500:5000) is an error showing both spellings:
  csky=0:5000:n=11 (MATLAB's 0:500:5000, 11 points) or csky=0:500:n=5000 (5000 points from 0 to
  500); `n=COUNT` is always read as a count.
  Random: --samples N draws N runs, each varied parameter uniform in [START, STOP] (give
  NAME=START:STOP, no COUNT); run r's values are draws r*d .. r*d+d-1 of the SplitMix64 stream of
  --seed (default 1), so they depend only on the seed and r.

Metrics (--metric NAME, repeatable or comma-separated; --list-metrics lists the model's)
  OUTPUT.STAT   every output of the model (DOF displacements and declared outputs); STAT is peak, max,
                min, peak_to_peak, rms, overshoot, settling_time (bump or step road), peak_acceleration,
                rms_acceleration (displacements and deflections)
  suspension.min|max|peak|range   every deflection with a `role travel` limit, m
  iso2631.a_w|crest_factor|mtvv|vdv   ISO 2631-1 Wk at the first `role comfort` point (or --comfort-at DOF)
  max_force     largest actuator force, N
  tyre_load.TYRE.static_load|max_dynamic_load|rms_dynamic_load|max_load_ratio|rms_load_ratio|
                min_total_load|lift_off_time   for every `role tyre` spring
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
    /// A range, e.g. `--vary csky=1000:8000:8` (NAME=START:STOP:COUNT, COUNT also `n=COUNT`;
    /// NAME=START:STOP with --samples).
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
    pub gains: GainArgs,
    #[command(flatten)]
    pub run: crate::cli::args::RunArgs,
    #[command(flatten)]
    pub parameters: crate::cli::args::ParameterArgs,
    /// A metric per column, e.g. `--metric zsp.peak_acceleration,iso2631.a_w` (see --help).
    #[arg(long = "metric", value_name = "NAME", value_delimiter = ',')]
    pub metrics: Vec<String>,
    /// Print the model's metric names, one per line, and exit.
    #[arg(long)]
    pub list_metrics: bool,
    /// The DOF whose acceleration ISO 2631-1 weighs (default: the seat, else the sprung mass).
    #[arg(long, value_name = "DOF")]
    pub comfort_at: Option<String>,
    /// Write the CSV here (whole or not at all) instead of to stdout (`-` is stdout too). An existing
    /// file is replaced only if it is a sweep CSV (its first line `# qov sweep`), empty, or with --force;
    /// never an input (the model, --params, a --merge shard).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub force: crate::cli::args::ForceArg,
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

impl KernelArg {
    /// The library's kernel choice.
    pub fn kernel(self) -> Kernel {
        match self {
            KernelArg::Auto => Kernel::Auto,
            KernelArg::Batched => Kernel::Batched,
            KernelArg::Scalar => Kernel::Scalar,
        }
    }
}

impl PrecisionArg {
    /// The library's precision.
    pub fn precision(self) -> Precision {
        match self {
            PrecisionArg::F64 => Precision::F64,
            PrecisionArg::F32 => Precision::F32,
        }
    }
}
