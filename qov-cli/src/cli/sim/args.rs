//! The arguments of `qov sim`, and the controller, integrator and timing flags `sweep` and `freq` share.

use std::path::PathBuf;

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
    #[command(flatten)]
    pub run: crate::cli::args::RunArgs,
    #[command(flatten)]
    pub parameters: crate::cli::args::ParameterArgs,
    /// Write `timeseries.csv` and `metrics.json` into this folder (created if missing). The folder is
    /// built beside DIR and swapped in whole, so the two files are always of one run; an existing DIR is
    /// replaced only if it holds nothing but these files from an earlier run (or with --force). Not `-`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub force: crate::cli::args::ForceArg,
    /// Draw the run into FILE.svg or FILE.png (twice the size in pixels): each of --plot-outputs over
    /// time, one panel each; with a controller, the passive run beside it. Written whole or not at all;
    /// an existing file is replaced only if qov drew it (or with --force).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// The outputs or DOFs to plot, comma-separated (default: every DOF's displacement).
    #[arg(
        long,
        value_name = "NAME,...",
        value_delimiter = ',',
        requires = "plot"
    )]
    pub plot_outputs: Vec<String>,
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
