//! `qov freq MODEL`: the frequency response of every output to the road, its transmissibility (magnitude
//! per unit input) and phase, per controller, and the paper's criteria (section 3.3); and with
//! `--road iso8608:... --rms`, the RMS of every output on a random road from the spectral density.
//!
//! The computation is the library's ([`qov::core::freq::study`], run by `Plant::frequency_study` and
//! `Plant::random_road_study`); this command reads the arguments and renders the results as text, JSON
//! or CSV.
//!
//! - For the passive suspension (the model as written, actuator force zero) the response is the exact
//!   linear one, from A reduced once to Hessenberg form (`qov_core::freq::frequency`).
//! - For a switching controller (skyhook, groundhook, hybrid), and for passive with `--simulate`, it is the
//!   controller-in-the-loop sine sweep, the paper's own method (`qov_core::freq::sine_sweep`): per frequency
//!   zr = A0 sin(w t) on every road channel, simulated until periodic (detected), the steady-state
//!   amplitude ratio of each output read off. Frequencies run in parallel; a progress bar shows on a
//!   terminal.
//! - `--controller` is repeatable: the criteria table then gives each peak's change against passive.
//!   The JSON's top-level `frequency_hz`, `transmissibility`, `phase_deg` and `criteria.corners` are the
//!   first controller's; `controllers` (only with several) holds each one's by name.
//! - `--rms` (`qov_core::freq::spectral`) integrates |H(jw)|^2 times the ISO 8608 road PSD at the speed, the road
//!   channels' delays as phases, for the linear model only.
//! - `--plot FILE.svg|FILE.png` draws the response as a Bode plot (`cli::plot`): magnitude (`--db` in
//!   decibels) over phase per output, on a log frequency axis.

mod files;
mod render;
mod rms;

use super::error::CliError;
use super::load;
use super::plot;
use super::sim::{self, ControllerKind};
use files::{CSV_FILE, JSON_FILE, prepare_out, write_files};
use qov::Error;
use qov::core::freq::frequency::{self, Spacing};
use qov::core::freq::study::{FrequencyStudy, MAX_FREQUENCY_POINTS, StudyError};
use render::View;
use std::io::IsTerminal;
use std::path::PathBuf;

const FREQ_HELP: &str = "\
Controllers (--controller, repeatable; gains and limits as for `qov sim`)
  passive     the model as written, actuator force zero: the exact linear response (or, with
              --simulate, the sine sweep)
  skyhook, groundhook, hybrid
              the controller-in-the-loop sine sweep: per frequency zr = A0 sin(w t) (--amplitude, 0.015 m)
              on every road channel with its delay, RK4 with dt = T/N <= 1e-4 s (N >= 200 steps a
              period), run until the response is periodic (Poincare map of one or, for a sampled
              switching controller's subharmonic response, up to 12 periods; at most 60 s simulated),
              then each output's half peak-to-peak / A0 and first-harmonic phase
  With several controllers the criteria table gives each peak's change against passive.

Random road (--road iso8608:class=C,speed=20[,nmin=0.011,nmax=2.83,coherence=1] --rms)
  The RMS of every output, ISO 2631-1 Wk-weighted acceleration at every `role comfort` point, suspension deflection
  and dynamic tyre load, from the spectral density: the integral of |H(jw)|^2 times the road PSD
  Gd(f/v)/v over nmin*v..nmax*v, the road channels' delays as phases, on a log grid refined until
  every mean square changes by less than 1e-7. The linear (passive) model only. coherence: squared
  coherence of the right wheel track with the left (1: one profile under every wheel).";

/// How `freq` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The peak of every output over the grid, and the criteria table.
    Text,
    /// One JSON object: `frequency_hz`, `transmissibility`, `phase_deg`, `criteria`, ...
    Json,
    /// One row per frequency: `frequency_hz`, then each output's magnitude and `_phase_deg`.
    Csv,
}

/// How grid points are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SpacingArg {
    /// Equal ratios (needs --from > 0).
    Log,
    /// Equal steps.
    Linear,
}

/// Arguments of `qov freq`.
#[derive(Debug, clap::Args)]
#[command(
    after_long_help = FREQ_HELP,
    after_help = "Use --help for the controllers and the random-road RMS."
)]
pub struct FreqArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file.
    pub model: String,
    /// The suspension controller; repeat it to compare several (default passive, or the parameter file's
    /// [controller] kind). `passive` uses the exact linear response unless --simulate is given; the
    /// switching controllers use the controller-in-the-loop sine sweep.
    #[arg(long, value_enum, value_name = "NAME")]
    pub controller: Vec<ControllerKind>,
    #[command(flatten)]
    pub gains: super::sim::GainArgs,
    /// Use the simulated sine sweep for the passive controller too.
    #[arg(long)]
    pub simulate: bool,
    /// Lowest frequency, Hz.
    #[arg(
        long,
        default_value_t = 0.1,
        conflicts_with = "at",
        allow_negative_numbers = true
    )]
    pub from: f64,
    /// Highest frequency, Hz.
    #[arg(
        long,
        default_value_t = 20.0,
        conflicts_with = "at",
        allow_negative_numbers = true
    )]
    pub to: f64,
    /// Number of frequencies, both ends included.
    #[arg(long, default_value_t = 400, conflicts_with = "at")]
    pub points: usize,
    /// Spacing of the grid.
    #[arg(long, value_enum, default_value_t = SpacingArg::Log, conflicts_with = "at")]
    pub spacing: SpacingArg,
    /// Exactly these frequencies (Hz), comma-separated, instead of a grid.
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 1..,
        value_name = "F1,F2,...",
        allow_negative_numbers = true
    )]
    pub at: Option<Vec<f64>>,
    /// Amplitude of the sine road input zr = A0 sin(w t), m: the sine sweep's input, and the scale of the
    /// suspension-deflection criterion.
    #[arg(
        long,
        default_value_t = 0.015,
        value_name = "A0",
        allow_negative_numbers = true
    )]
    pub amplitude: f64,
    /// The input (a road or an actuator force); default: the model's first road. The sine sweep drives
    /// the road, every channel with its delay.
    #[arg(long, value_name = "NAME")]
    pub input: Option<String>,
    /// Also report the ratio of two outputs' responses, e.g. `--ratio z1/zst` (seat-to-head); repeatable.
    #[arg(long = "ratio", value_name = "NUM/DEN", value_delimiter = ',')]
    pub ratio: Vec<String>,
    /// A random road for --rms: iso8608[:class=C,speed=20,nmin=0.011,nmax=2.83,coherence=1].
    #[arg(long, value_name = "SPEC", requires = "rms")]
    pub road: Option<String>,
    /// Print the RMS of every output on the --road from the spectral density (no simulation).
    #[arg(long, requires = "road", conflicts_with_all = ["simulate", "at", "ratio", "input"])]
    pub rms: bool,
    /// Also write `frequency_response.csv` and `.json` (with --rms: `rms.csv` and `rms.json`) into DIR
    /// (created if missing). The folder is built beside DIR and swapped in whole (the CSV and the JSON
    /// are always of one run; the other pair of an earlier run is kept); an existing DIR is replaced only
    /// if it holds nothing but these files (or with --force). Not `-`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Draw a Bode plot into FILE.svg or FILE.png (twice the size in pixels): per output its magnitude
    /// over its phase on a log frequency axis, each controller a curve, a peak at an end of the range
    /// marked. Written whole or not at all; an existing file is replaced only if qov drew it (or with
    /// --force).
    #[arg(long, value_name = "FILE", conflicts_with = "rms")]
    pub plot: Option<PathBuf>,
    /// The outputs to plot, comma-separated (default: every output).
    #[arg(
        long,
        value_name = "NAME,...",
        value_delimiter = ',',
        requires = "plot"
    )]
    pub plot_outputs: Vec<String>,
    /// Plot the magnitude in decibels, 20 log10 |H| (default: the plain ratio).
    #[arg(long, requires = "plot")]
    pub db: bool,
    #[command(flatten)]
    pub force: crate::cli::args::ForceArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub parameters: crate::cli::args::ParameterArgs,
    /// Hidden timing flags for benches/peers (each linear response timed `--repeat` times).
    #[command(flatten)]
    pub measure: sim::TimingArgs,
}

/// Runs `qov freq`.
pub fn run(args: FreqArgs) -> Result<String, CliError> {
    // Everything that can be checked without the model first, then the output folder, then the work.
    if !(args.amplitude.is_finite() && args.amplitude > 0.0) {
        return Err(CliError::Invalid(format!(
            "`--amplitude` must be a positive number of metres, found {}",
            args.amplitude
        )));
    }
    let mut kinds: Vec<ControllerKind> = Vec::new();
    for k in &args.controller {
        if kinds.contains(k) {
            return Err(CliError::Invalid(format!(
                "`--controller {}` is given twice (every controller shares the same gain and limit flags)",
                name_of(*k)
            )));
        }
        kinds.push(*k);
    }
    if args.rms {
        return rms::run(&args, &kinds);
    }
    let frequencies = frequencies(&args)?;
    let ratios = args
        .ratio
        .iter()
        .map(|r| parse_ratio(r))
        .collect::<Result<Vec<_>, _>>()?;
    let out = prepare_out(&args)?;
    let plot = match &args.plot {
        Some(path) => {
            let inputs = [
                Some(std::path::Path::new(&args.model)),
                args.parameters.params.as_deref(),
            ];
            let policy = args.force.policy(inputs.into_iter().flatten());
            Some(plot::PlotFile::open(path, &policy, "--plot")?)
        }
        None => None,
    };

    let loaded = load::load(&args.model)?;
    let (params, file) = sim::parameters(
        loaded.model(),
        args.parameters.params.as_deref(),
        &args.parameters.set,
    )?;
    if kinds.is_empty() {
        kinds.push(
            sim::control(None, &args.gains, &file, &params)
                .map(|(law, _, _)| kind_of(law.name()))?,
        );
    }
    let plant = loaded.with_parameters(params.clone())?;
    let settings = FrequencyStudy {
        controllers: kinds
            .iter()
            .map(|k| sim::controller_spec(Some(*k), &args.gains).or(&file))
            .collect(),
        simulate: args.simulate,
        frequencies,
        amplitude: args.amplitude,
        input: args.input.clone(),
        ratios,
        repeat: args.measure.repeat,
    };
    let sweeps = plant.sweep_count(&settings);
    let bar = (sweeps > 0 && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new((sweeps * settings.frequencies.len()) as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "sine sweep {elapsed_precise} [{bar:40}] {pos}/{len} frequencies, eta {eta}",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    });
    let tick = |_: usize, _: usize| {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let study = plant.frequency_study_with_progress(&settings, Some(&tick));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let study = study.map_err(study_error)?;
    if let Some(file) = plot {
        let outputs =
            plot::figures::study_outputs(&study, &args.plot_outputs).map_err(CliError::Invalid)?;
        file.write(&plot::figures::bode(&study, &outputs, args.db))?;
    }
    // The settings as `qov sim` describes them (the laws resolved as the study resolved them).
    let settings = kinds
        .iter()
        .map(|k| sim::control(Some(*k), &args.gains, &file, &params).map(|(_, _, d)| d))
        .collect::<Result<Vec<_>, _>>()?;
    let view = View {
        study: &study,
        args: &args,
        settings,
    };

    let rendered_json = || super::json::to_string(&view.json());
    if let Some(out) = out {
        write_files(
            out,
            &[(CSV_FILE, view.csv()), (JSON_FILE, rendered_json()?)],
        )?;
    }
    Ok(match args.format {
        Format::Json => rendered_json()?,
        Format::Csv => view.csv(),
        Format::Text => view.text(),
    })
}

/// The study's refusals worded for the command line's flags.
fn study_error(e: qov::Error) -> CliError {
    let Error::Study(e) = e else {
        return match e {
            Error::Parameter(source) => CliError::Set {
                text: "--set/--params".into(),
                source,
            },
            other => other.into(),
        };
    };
    CliError::Invalid(match e {
        StudyError::NoRoadInput { model, inputs } if inputs.is_empty() => format!(
            "model `{model}` has no road input and no actuator, so nothing drives it; add a `road` line \
             and a spring or damper to it, or an `actuator`"
        ),
        StudyError::NoRoadInput { model, inputs } => format!(
            "model `{model}` has no road input; name an actuator with `--input` (its inputs: {})",
            inputs.join(", ")
        ),
        StudyError::Input(e) => format!("in `--input`: {e}"),
        StudyError::SweepOfForce { input } => format!(
            "the sine sweep drives the road, not the actuator force `{input}`; drop `--input` \
             (or use `--controller passive` alone for the linear response to a force)"
        ),
        StudyError::SweepInputNotFirst { first, input } => format!(
            "the sine sweep drives every road channel at once (each with its delay); its response is \
             given against the first, `{first}`, so `--input {input}` cannot be honoured"
        ),
        StudyError::Ratio {
            numerator,
            denominator,
            source,
        } => format!("in `--ratio {numerator}/{denominator}`: {source}"),
        other => other.to_string(),
    })
}

/// The controller's name, as `--controller` takes it.
fn name_of(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Passive => "passive",
        ControllerKind::Skyhook => "skyhook",
        ControllerKind::Groundhook => "groundhook",
        ControllerKind::Hybrid => "hybrid",
    }
}

/// The `--controller` value of a law's name.
fn kind_of(name: &str) -> ControllerKind {
    match name {
        "skyhook" => ControllerKind::Skyhook,
        "groundhook" => ControllerKind::Groundhook,
        "hybrid" => ControllerKind::Hybrid,
        _ => ControllerKind::Passive,
    }
}

/// The frequencies of `--at`, else of the grid `--from`, `--to`, `--points`, `--spacing`.
fn frequencies(args: &FreqArgs) -> Result<Vec<f64>, CliError> {
    let invalid = |e: frequency::FrequencyError| CliError::Invalid(e.to_string());
    match &args.at {
        Some(list) => {
            if list.is_empty() {
                return Err(CliError::Invalid(
                    "`--at` needs at least one frequency".into(),
                ));
            }
            frequency::check_frequencies(list)
                .map_err(|e| CliError::Invalid(format!("in `--at`: {e}")))?;
            Ok(list.clone())
        }
        None => {
            // The grid is refused before it is made: its size is the user's number.
            if args.points > MAX_FREQUENCY_POINTS {
                return Err(CliError::Invalid(
                    StudyError::TooManyFrequencies {
                        points: args.points,
                        max: MAX_FREQUENCY_POINTS,
                    }
                    .to_string(),
                ));
            }
            let spacing = match args.spacing {
                SpacingArg::Log => Spacing::Log,
                SpacingArg::Linear => Spacing::Linear,
            };
            frequency::grid(args.from, args.to, args.points, spacing).map_err(invalid)
        }
    }
}

/// One `--ratio NUM/DEN`.
fn parse_ratio(text: &str) -> Result<(String, String), CliError> {
    match text.split_once('/') {
        Some((a, b)) if !a.trim().is_empty() && !b.trim().is_empty() && !b.contains('/') => {
            Ok((a.trim().to_string(), b.trim().to_string()))
        }
        _ => Err(CliError::Invalid(format!(
            "`--ratio {text}` is not NUMERATOR/DENOMINATOR, two output names (e.g. `--ratio z1/zst`)"
        ))),
    }
}
