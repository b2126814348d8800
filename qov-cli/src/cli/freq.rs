//! `qov freq MODEL`: the frequency response of every output to the road, its transmissibility (magnitude
//! per unit input) and phase, per controller, and the paper's criteria (section 3.3); and with
//! `--road iso8608:... --rms`, the RMS of every output on a random road from the spectral density.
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

use super::error::CliError;
use super::load::{self, Loaded, Origin};
use super::sim::{self, ControllerKind};
use qov::Controller as ControllerFile;
use qov::core::freq::criteria::{
    self, Corner, CornerCriteria, CriteriaSpec, CriteriaTable, Method,
};
use qov::core::freq::frequency::{self, LinearResponse, OutputRow, Spacing, Transmissibility};
use qov::core::freq::sine_sweep::{self, Convergence, SweepOptions, SweepResult};
use qov::core::freq::spectral::{self, RmsResult, RoadChannels, RoadSpectrum, SpectralOptions};
use qov::core::model::{DofKind, Measure, Model, Place};
use qov::core::system::state_space::{RuntimeModel, StateSpace};
use qov::core::time::control::Suspension;
use qov::core::time::iso2631;
use qov::core::time::road::RoadClass;
use qov::{NumericSystem, ParameterSet, did_you_mean};
use serde_json::{Map, Value, json};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
  The RMS of every output, ISO 2631-1 Wk-weighted seat and head acceleration, suspension deflection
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
    /// (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Override a parameter, e.g. `--set csp=2000`; repeatable, applied in order after --params.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// A TOML file of `name = number` lines (or a `[parameters]` table), and optionally a
    /// `[controller]` table as for `qov sim`; applied before --set.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,
    /// Hidden timing flags for benches/peers (each linear response timed `--repeat` times).
    #[command(flatten)]
    pub measure: sim::TimingArgs,
}

/// The files `--out` writes.
const CSV_FILE: &str = "frequency_response.csv";
const JSON_FILE: &str = "frequency_response.json";
const RMS_CSV_FILE: &str = "rms.csv";
const RMS_JSON_FILE: &str = "rms.json";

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
        return rms(&args, &kinds);
    }
    let frequencies = frequencies(&args)?;
    let ratios = args
        .ratio
        .iter()
        .map(|r| parse_ratio(r))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(dir) = &args.out {
        prepare_out(dir)?;
    }

    let loaded = load::load(&args.model)?;
    let (params, file) = sim::parameters(loaded.model(), args.params.as_deref(), &args.set)?;
    if kinds.is_empty() {
        kinds.push(
            sim::control(None, &args.gains, &file, &params)
                .map(|(law, _, _)| kind_of(law.name()))?,
        );
    }
    let numeric = NumericSystem::new(loaded.symbolic(), &params);
    let study = Study::compute(
        &args,
        &loaded,
        &params,
        &file,
        &numeric,
        &kinds,
        &frequencies,
        &ratios,
    )?;

    let rendered_json = || super::json::to_string(&study.json(&args));
    if let Some(dir) = &args.out {
        write_files(
            dir,
            &[(CSV_FILE, study.csv()), (JSON_FILE, rendered_json()?)],
        )?;
    }
    Ok(match args.format {
        Format::Json => rendered_json()?,
        Format::Csv => study.csv(),
        Format::Text => study.text(&args),
    })
}

fn name_of(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Passive => "passive",
        ControllerKind::Skyhook => "skyhook",
        ControllerKind::Groundhook => "groundhook",
        ControllerKind::Hybrid => "hybrid",
    }
}

fn kind_of(name: &str) -> ControllerKind {
    match name {
        "skyhook" => ControllerKind::Skyhook,
        "groundhook" => ControllerKind::Groundhook,
        "hybrid" => ControllerKind::Hybrid,
        _ => ControllerKind::Passive,
    }
}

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
            let spacing = match args.spacing {
                SpacingArg::Log => Spacing::Log,
                SpacingArg::Linear => Spacing::Linear,
            };
            frequency::grid(args.from, args.to, args.points, spacing).map_err(invalid)
        }
    }
}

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

/// How one controller's response was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum How {
    /// The exact linear response.
    Linear,
    /// The controller-in-the-loop sine sweep.
    Sweep,
}

/// One controller's response.
struct Response {
    name: &'static str,
    how: How,
    /// `skyhook (classical, csky 5000 Ns/m)`.
    label: String,
    /// The controller's settings, as `qov sim` gives them.
    description: Value,
    table: Transmissibility,
    convergence: Vec<Convergence>,
    criteria: Vec<CornerCriteria>,
    seconds: f64,
    /// The first computation's time and how many were timed (`--repeat`; a sine sweep runs once).
    first: (f64, usize),
}

impl Response {
    fn method(&self) -> &'static str {
        match self.how {
            How::Linear => "linear",
            How::Sweep => "sine_sweep",
        }
    }

    fn steps(&self) -> usize {
        self.convergence.iter().map(Convergence::steps).sum()
    }
}

/// The sine sweep as work on whichever state space the model gets.
struct SweepWork<'a> {
    delays: &'a [f64],
    controller: &'a Suspension,
    frequencies: &'a [f64],
    options: &'a SweepOptions,
    progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
}

impl SweepWork<'_> {
    fn run<M: StateSpace + Sync>(&self, system: &M) -> Result<SweepResult, sine_sweep::SweepError> {
        sine_sweep::run(
            system,
            self.delays,
            self.controller,
            self.frequencies,
            self.options,
            self.progress,
        )
    }
}

impl qov::models::Visitor for &SweepWork<'_> {
    type Output = Result<SweepResult, sine_sweep::SweepError>;
    fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
        self.run(system)
    }
}

/// The sweep on the generated type of a built-in model (its `set` applying the parameters), else on the
/// run-time evaluator.
fn sweep_on(
    loaded: &Loaded,
    params: &ParameterSet,
    work: &SweepWork<'_>,
) -> Result<SweepResult, CliError> {
    let invalid = |e: sine_sweep::SweepError| CliError::Invalid(format!("sine sweep: {e}"));
    if let Origin::Builtin(b) = loaded.source()
        && let Some(result) = qov::models::with_generated(b.name, params.iter(), work)
    {
        let result = result.map_err(|source| CliError::Set {
            text: "--set/--params".into(),
            source,
        })?;
        return result.map_err(invalid);
    }
    work.run(&RuntimeModel::new(loaded.symbolic(), params))
        .map_err(invalid)
}

/// The computed responses and criteria, ready to render.
struct Study {
    model: String,
    input: String,
    input_is_road: bool,
    amplitude: f64,
    responses: Vec<Response>,
    units: Vec<String>,
    criteria: CriteriaTable,
    notes: Vec<String>,
}

impl Study {
    #[allow(clippy::too_many_arguments)]
    fn compute(
        args: &FreqArgs,
        loaded: &Loaded,
        params: &ParameterSet,
        file: &ControllerFile,
        numeric: &NumericSystem,
        kinds: &[ControllerKind],
        frequencies: &[f64],
        ratios: &[(String, String)],
    ) -> Result<Study, CliError> {
        let model = loaded.model();
        let mut notes = Vec::new();
        let input_name = match &args.input {
            Some(name) => name.clone(),
            None => numeric.roads.first().cloned().ok_or_else(|| {
                CliError::Invalid(format!(
                    "model `{}` has no road input; name an actuator with `--input` (its inputs: {})",
                    model.name,
                    numeric.inputs().join(", ")
                ))
            })?,
        };
        let how = |k: ControllerKind| {
            if k == ControllerKind::Passive && !args.simulate {
                How::Linear
            } else {
                How::Sweep
            }
        };
        let any_sweep = kinds.iter().any(|k| how(*k) == How::Sweep);
        // The corners (suspension actuators) fix the sprung, wheel and deflection rows of the criteria.
        let corners = match criteria::corners(model, numeric, params) {
            Ok(c) => c,
            Err(e) => {
                notes.push(format!("no criteria: {e}"));
                Vec::new()
            }
        };
        let mut rows = OutputRow::all(numeric);
        let mut units: Vec<String> = model
            .outputs
            .iter()
            .map(|o| unit_of(model, &o.measure))
            .collect();
        let mut extra = Vec::new();
        for corner in &corners {
            for row in corner.rows() {
                if !rows.iter().any(|r| r.name == row.name) {
                    rows.push(row.clone());
                    extra.push(row);
                    units.push("m".into());
                }
            }
        }
        let invalid = |e: frequency::FrequencyError| CliError::Invalid(e.to_string());
        let linear = LinearResponse::with_outputs(numeric, &rows).map_err(invalid)?;
        let input = linear
            .input(&input_name)
            .map_err(|e| CliError::Invalid(format!("in `--input`: {e}")))?;
        let input_is_road = numeric.roads.iter().any(|r| r == &input_name);
        let values = params.values();
        let delays =
            sine_sweep::road_delays(model, values).map_err(|e| CliError::Invalid(e.to_string()))?;
        // With a sweep in the study every road channel is driven (each with its delay), and the linear
        // responses are taken the same way so that they compare.
        let profile = any_sweep;
        if any_sweep {
            if !input_is_road {
                return Err(CliError::Invalid(format!(
                    "the sine sweep drives the road, not the actuator force `{input_name}`; drop `--input` \
                     (or use `--controller passive` alone for the linear response to a force)"
                )));
            }
            if numeric.roads.len() > 1 && input_name != numeric.roads[0] {
                return Err(CliError::Invalid(format!(
                    "the sine sweep drives every road channel at once (each with its delay); its response is \
                     given against the first, `{}`, so `--input {input_name}` cannot be honoured",
                    numeric.roads[0]
                )));
            }
            if numeric.roads.len() > 1 {
                notes.push(format!(
                    "every road channel ({}) carries the same sine, each delayed by its own delay; phases are \
                     against an undelayed channel, and every corner's criteria are judged on this response \
                     (each channel has the amplitude A0)",
                    numeric.roads.join(", ")
                ));
            }
        }
        let per = if input_is_road { "m" } else { "N" };
        let mut units: Vec<String> = units.into_iter().map(|u| format!("{u}/{per}")).collect();
        let ratio_unit = |response_outputs: &[String], units: &[String], a: &str, b: &str| {
            let unit = |name: &str| {
                let i = response_outputs.iter().position(|o| o == name).unwrap_or(0);
                units.get(i).map_or(String::new(), |u| {
                    u.trim_end_matches(&format!("/{per}")).to_string()
                })
            };
            let (ua, ub) = (unit(a), unit(b));
            if ua == ub {
                "1".to_string()
            } else {
                format!("{ua}/{ub}")
            }
        };

        let spec = CriteriaSpec {
            amplitude_m: args.amplitude,
            ..CriteriaSpec::default()
        };
        let options = SweepOptions {
            amplitude: args.amplitude,
            extra_outputs: extra,
            ..SweepOptions::default()
        };
        let sweeps = kinds.iter().filter(|k| how(**k) == How::Sweep).count();
        let bar = (sweeps > 0 && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new((sweeps * frequencies.len()) as u64);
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
        let mut responses = Vec::new();
        for &kind in kinds {
            let (law, limits, description) = sim::control(Some(kind), &args.gains, file, params)?;
            let label = sim::describe(&law, &limits);
            // Timed: the complex responses (linear) or the whole sweep, not their conversion to magnitudes.
            let mut started = Instant::now();
            let mut seconds = None;
            let mut first = None;
            let (mut table, convergence, how) = match how(kind) {
                How::Linear => {
                    let compute = || {
                        if profile {
                            linear.road_profile_sweep(&delays, frequencies)
                        } else {
                            linear.sweep(input, frequencies)
                        }
                    };
                    started = Instant::now();
                    let response = compute().map_err(invalid)?;
                    let mut times = vec![started.elapsed().as_secs_f64()];
                    // (--repeat above 1 requires --timing.)
                    for _ in 1..args.measure.repeat {
                        started = Instant::now();
                        std::hint::black_box(compute().map_err(invalid)?);
                        times.push(started.elapsed().as_secs_f64());
                    }
                    first = times.first().copied();
                    times.sort_by(f64::total_cmp);
                    seconds = Some(times[times.len() / 2]);
                    (response.transmissibility(), Vec::new(), How::Linear)
                }
                How::Sweep => {
                    let controller = Suspension::new(model, values, law, limits)
                        .map_err(|e| CliError::Invalid(e.to_string()))?;
                    let work = SweepWork {
                        delays: &delays,
                        controller: &controller,
                        frequencies,
                        options: &options,
                        progress: Some(&tick),
                    };
                    let result = sweep_on(loaded, params, &work)?;
                    (result.transmissibility(), result.convergence, How::Sweep)
                }
            };
            let seconds = seconds.unwrap_or_else(|| started.elapsed().as_secs_f64());
            let first = match first {
                Some(f) if args.measure.timing => (f, args.measure.repeat),
                _ => (seconds, 1),
            };
            for (a, b) in ratios {
                table
                    .add_ratio(a, b)
                    .map_err(|e| CliError::Invalid(format!("in `--ratio {a}/{b}`: {e}")))?;
            }
            responses.push(Response {
                name: name_of(kind),
                how,
                label,
                description,
                table,
                convergence,
                criteria: Vec::new(),
                seconds,
                first,
            });
        }
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        for (a, b) in ratios {
            let outputs = responses[0].table.outputs.clone();
            units.push(ratio_unit(&outputs, &units, a, b));
        }

        // The criteria: on the exact linear response when nothing is sampled, else every controller on its
        // sampled amplitude ratios (the passive one too, so that the percentages compare like with like).
        let mut table = CriteriaTable::new("passive");
        let everything = criteria::Band::new(f64::NEG_INFINITY, f64::INFINITY);
        for corner in &corners {
            if !profile && corner.road != input_name {
                notes.push(format!(
                    "no criteria for actuator `{}`: they are judged on the response to its road `{}`, not `{input_name}`",
                    corner.actuator, corner.road
                ));
                continue;
            }
            let evaluated: Result<Vec<CornerCriteria>, criteria::CriteriaError> = responses
                .iter()
                .map(|r| {
                    if profile {
                        evaluate_on(&r.table, corner, &spec)
                    } else {
                        criteria::evaluate_linear(numeric, corner, &spec)
                    }
                })
                .collect();
            let evaluated = match evaluated {
                Ok(e) => e,
                Err(e @ criteria::CriteriaError::EmptyBand { .. }) => {
                    notes.push(format!(
                        "no criteria for actuator `{}`: they are judged on the sampled amplitude ratios, and {e}",
                        corner.actuator
                    ));
                    continue;
                }
                Err(e) => {
                    return Err(CliError::Invalid(format!(
                        "cannot evaluate the criteria: {e}"
                    )));
                }
            };
            for (response, evaluated) in responses.iter_mut().zip(evaluated) {
                response.criteria.push(evaluated.clone());
                let peaks = criteria::output_peaks(&response.table, everything);
                table.push(response.name, evaluated, peaks);
            }
        }
        for r in responses.iter().filter(|r| r.how == How::Sweep) {
            let failed: Vec<String> = r
                .table
                .frequency_hz
                .iter()
                .zip(&r.convergence)
                .filter(|(_, c)| !c.converged)
                .map(|(f, _)| format!("{f:.4}"))
                .collect();
            if !failed.is_empty() {
                let o = SweepOptions::default();
                notes.push(format!(
                    "{}: the response did not become periodic (repeating every 1 to {} periods of the input) \
                     within {} s and {} periods at {} of {} frequencies ({} Hz); their amplitudes are one more \
                     period's, not a steady state's",
                    r.name,
                    o.max_period_multiple,
                    o.max_duration,
                    o.min_periods,
                    failed.len(),
                    frequencies.len(),
                    failed.join(", ")
                ));
            }
        }
        Ok(Study {
            model: model.name.clone(),
            input: input_name,
            input_is_road,
            amplitude: args.amplitude,
            responses,
            units,
            criteria: table,
            notes,
        })
    }

    fn first(&self) -> &Response {
        &self.responses[0]
    }

    fn json(&self, args: &FreqArgs) -> Value {
        let map = |t: &Transmissibility, series: &[Vec<f64>]| -> Value {
            let mut m = Map::new();
            for (name, values) in t.outputs.iter().zip(series) {
                m.insert(name.clone(), json!(values));
            }
            Value::Object(m)
        };
        let phases = |t: &Transmissibility| map(t, t.phase_deg.as_deref().unwrap_or(&[]));
        let first = self.first();
        let t = &first.table;
        let mut units = Map::new();
        for (name, unit) in t.outputs.iter().zip(&self.units) {
            units.insert(name.clone(), json!(unit));
        }
        let sampled = self.responses.iter().any(|r| r.how == How::Sweep);
        let criteria = if self.criteria.rows.is_empty() {
            Value::Null
        } else {
            json!({
                "method": if sampled { "sampled" } else { "linear" },
                "amplitude_m": self.amplitude,
                "baseline": self.criteria.baseline,
                "corners": first.criteria,
                "rows": self.criteria.rows,
                "changes": self.criteria.all_changes(),
            })
        };
        let mut value = json!({
            "model": self.model,
            "controller": first.name,
            "method": first.method(),
            "input": self.input,
            "amplitude_m": self.amplitude,
            "outputs": t.outputs,
            "units": units,
            "frequency_hz": t.frequency_hz,
            "transmissibility": map(t, &t.magnitude),
            "phase_deg": phases(t),
            "criteria": criteria,
            "notes": self.notes,
        });
        if first.how == How::Sweep {
            value["sine_sweep"] = sweep_json(first);
        }
        if self.responses.len() > 1 {
            let mut controllers = Map::new();
            for r in &self.responses {
                let mut entry = json!({
                    "method": r.method(),
                    "settings": r.description,
                    "transmissibility": map(&r.table, &r.table.magnitude),
                    "phase_deg": phases(&r.table),
                    "criteria": r.criteria,
                });
                if r.how == How::Sweep {
                    entry["sine_sweep"] = sweep_json(r);
                }
                controllers.insert(r.name.to_string(), entry);
            }
            value["controllers"] = Value::Object(controllers);
        }
        if args.measure.timing {
            let mut timing = Map::new();
            for r in &self.responses {
                let n = r.table.frequency_hz.len();
                timing.insert(
                    r.name.to_string(),
                    json!({
                        "frequencies": n,
                        "seconds": r.seconds,
                        "ns_per_frequency": r.seconds * 1e9 / n as f64,
                        "runs": r.first.1,
                        "first_ns_per_frequency": r.first.0 * 1e9 / n as f64,
                        "steps": r.steps(),
                        "threads": rayon::current_num_threads(),
                    }),
                );
            }
            value["timing"] = Value::Object(timing);
        }
        value
    }

    fn csv(&self) -> String {
        let mut out = String::from("frequency_hz");
        for (k, r) in self.responses.iter().enumerate() {
            let prefix = if k == 0 {
                String::new()
            } else {
                format!("{}:", r.name)
            };
            for name in &r.table.outputs {
                let _ = write!(
                    out,
                    ",{},{}",
                    csv_field(&format!("{prefix}{name}")),
                    csv_field(&format!("{prefix}{name}_phase_deg"))
                );
            }
        }
        out.push('\n');
        for (i, f) in self.first().table.frequency_hz.iter().enumerate() {
            let _ = write!(out, "{f}");
            for r in &self.responses {
                let t = &r.table;
                let phase = t.phase_deg.as_deref().unwrap_or(&[]);
                for (o, magnitude) in t.magnitude.iter().enumerate() {
                    let p = phase.get(o).map_or(f64::NAN, |p| p[i]);
                    let _ = write!(out, ",{},{p}", magnitude[i]);
                }
            }
            out.push('\n');
        }
        out
    }

    fn text(&self, args: &FreqArgs) -> String {
        let first = self.first();
        let t = &first.table;
        let f = &t.frequency_hz;
        let mut out = String::new();
        let grid = match &args.at {
            Some(_) => format!("{} frequencies given with --at", f.len()),
            None => format!(
                "{} frequencies, {}-{} Hz, {} spacing",
                f.len(),
                args.from,
                args.to,
                match args.spacing {
                    SpacingArg::Log => "log",
                    SpacingArg::Linear => "linear",
                }
            ),
        };
        let per = if self.input_is_road {
            "road displacement (m)"
        } else {
            "force (N)"
        };
        if self.responses.len() == 1 && first.how == How::Linear {
            let _ = writeln!(
                out,
                "{}: linear frequency response to {} ({} suspension: the model as written, actuator force zero)",
                self.model, self.input, first.name
            );
        } else {
            let _ = writeln!(out, "{}: frequency response to {}", self.model, self.input);
            for r in &self.responses {
                let _ = writeln!(out, "  {}: {}", r.label, describe_method(r, self.amplitude));
            }
        }
        let _ = writeln!(out, "{grid}; magnitudes per unit {per}");
        let band = criteria::Band::new(f64::NEG_INFINITY, f64::INFINITY);
        let width = t.outputs.iter().map(|o| o.len()).max().unwrap_or(6).max(6);
        let _ = writeln!(out, "\npeak of each output over these frequencies");
        if self.responses.len() == 1 {
            let _ = writeln!(
                out,
                "  {:<width$}  {:>12}  {:>9}  {:>8}  unit",
                "output", "peak", "at Hz", "phase"
            );
            for ((p, unit), o) in criteria::output_peaks(t, band)
                .iter()
                .zip(&self.units)
                .zip(0..)
            {
                let i = f
                    .iter()
                    .position(|x| *x == p.peak.frequency_hz)
                    .unwrap_or(0);
                let phase = t.phase_deg.as_ref().map_or(f64::NAN, |ph| ph[o][i]);
                let _ = writeln!(
                    out,
                    "  {:<width$}  {:>12.6}  {:>9.4}  {:>8.1}  {unit}{}",
                    p.output,
                    p.peak.value,
                    p.peak.frequency_hz,
                    phase,
                    if p.peak.at_band_edge {
                        "  (at an end of the range)"
                    } else {
                        ""
                    }
                );
            }
        } else {
            let mut header = format!("  {:<width$}", "output");
            for r in &self.responses {
                let _ = write!(
                    header,
                    "  {:>12}  {:>8}",
                    format!("{} peak", r.name),
                    "at Hz"
                );
                if r.name != "passive" && self.responses.iter().any(|q| q.name == "passive") {
                    let _ = write!(header, "  {:>9}", "change");
                }
            }
            let _ = writeln!(out, "{header}  unit");
            let baseline = self.responses.iter().find(|r| r.name == "passive");
            let base_peaks = baseline.map(|b| criteria::output_peaks(&b.table, band));
            let peaks: Vec<_> = self
                .responses
                .iter()
                .map(|r| criteria::output_peaks(&r.table, band))
                .collect();
            for (o, (name, unit)) in t.outputs.iter().zip(&self.units).enumerate() {
                let mut line = format!("  {name:<width$}");
                for (r, p) in self.responses.iter().zip(&peaks) {
                    let peak = &p[o].peak;
                    let edge = if peak.at_band_edge { "*" } else { " " };
                    let _ = write!(
                        line,
                        "  {:>12.6}  {:>7.4}{edge}",
                        peak.value, peak.frequency_hz
                    );
                    if let Some(base) = &base_peaks
                        && r.name != "passive"
                    {
                        let _ = write!(
                            line,
                            "  {:>+8.1}%",
                            criteria::percent_change(base[o].peak.value, peak.value)
                        );
                    }
                }
                let _ = writeln!(out, "{line}  {unit}");
            }
            let _ = writeln!(
                out,
                "  (* at an end of the range: no resonance peak inside it)"
            );
        }
        if !self.criteria.rows.is_empty() {
            let how = if self.responses.iter().all(|r| r.how == How::Linear)
                && !self
                    .criteria
                    .rows
                    .iter()
                    .any(|r| r.criteria.method == Method::Sampled)
            {
                "peaks found on the exact linear response, not on the grid above"
            } else {
                "peaks the largest of the grid's samples, for every controller alike"
            };
            let _ = writeln!(out, "\ncriteria (paper section 3.3), {how}");
            for line in self.criteria.render().lines() {
                let _ = writeln!(out, "  {line}");
            }
        }
        for note in &self.notes {
            let _ = writeln!(out, "\nnote: {note}");
        }
        out
    }
}

/// A sampled table judged for a corner: every road channel carries the same amplitude, so the table (whose
/// input is the first channel) is the response per unit of the corner's road too.
fn evaluate_on(
    table: &Transmissibility,
    corner: &Corner,
    spec: &CriteriaSpec,
) -> Result<CornerCriteria, criteria::CriteriaError> {
    if table.input == corner.road {
        return criteria::evaluate_sampled(table, corner, spec);
    }
    let relabelled = Transmissibility {
        input: corner.road.clone(),
        ..table.clone()
    };
    criteria::evaluate_sampled(&relabelled, corner, spec)
}

/// `controller-in-the-loop sine sweep, zr = 0.015 sin(w t): 400 of 400 periodic ...`.
fn describe_method(r: &Response, amplitude: f64) -> String {
    match r.how {
        How::Linear => "exact linear response (actuator force zero)".into(),
        How::Sweep => {
            let c = &r.convergence;
            let periodic = c.iter().filter(|c| c.converged).count();
            let sub: Vec<usize> = c
                .iter()
                .filter(|c| c.converged && c.period_multiple > 1)
                .map(|c| c.period_multiple)
                .collect();
            let subharmonic = match (sub.iter().min(), sub.iter().max()) {
                (Some(lo), Some(hi)) => format!(
                    " ({} of them repeating only every {}{} periods: the sampled switching)",
                    sub.len(),
                    lo,
                    if lo == hi {
                        String::new()
                    } else {
                        format!("-{hi}")
                    }
                ),
                _ => String::new(),
            };
            format!(
                "controller-in-the-loop sine sweep, zr = {amplitude} sin(w t), RK4 at dt <= {} s; periodic at \
                 {periodic} of {} frequencies{subharmonic}; {:.1} M steps in {:.2} s",
                SweepOptions::default().max_dt,
                c.len(),
                r.steps() as f64 / 1e6,
                r.seconds
            )
        }
    }
}

fn sweep_json(r: &Response) -> Value {
    let c = &r.convergence;
    json!({
        "integrator": "rk4",
        "max_dt": SweepOptions::default().max_dt,
        "tolerance": SweepOptions::default().tolerance,
        "all_periodic": c.iter().all(|c| c.converged),
        "not_periodic_hz": r.table.frequency_hz.iter().zip(c).filter(|(_, c)| !c.converged)
            .map(|(f, _)| *f).collect::<Vec<f64>>(),
        "period_multiple": c.iter().map(|c| c.period_multiple).collect::<Vec<usize>>(),
        "periods": c.iter().map(|c| c.periods).collect::<Vec<usize>>(),
        "steps_per_period": c.iter().map(|c| c.steps_per_period).collect::<Vec<usize>>(),
        "residual": c.iter().map(|c| c.residual).collect::<Vec<f64>>(),
        "steps": r.steps(),
    })
}

/// `qov freq MODEL --road iso8608:... --rms`.
fn rms(args: &FreqArgs, kinds: &[ControllerKind]) -> Result<String, CliError> {
    if let Some(k) = kinds.iter().find(|k| **k != ControllerKind::Passive) {
        return Err(CliError::Invalid(format!(
            "`--rms` integrates the linear model's transfer functions, which a switching `{}` controller does \
             not have; use `--controller passive`, or simulate the random road with `qov sim MODEL --road \
             iso8608:... --controller {}`",
            name_of(*k),
            name_of(*k)
        )));
    }
    let spec = args.road.as_deref().unwrap_or_default();
    let road = parse_road(spec)?;
    if let Some(dir) = &args.out {
        prepare_out(dir)?;
    }
    let loaded = load::load(&args.model)?;
    let model = loaded.model();
    let (params, _) = sim::parameters(model, args.params.as_deref(), &args.set)?;
    let numeric = NumericSystem::new(loaded.symbolic(), &params);
    let invalid = |e: String| CliError::Invalid(e);
    let channels =
        RoadChannels::of(model, params.values()).map_err(|e| invalid(format!("--road: {e}")))?;
    let outputs = spectral::standard_outputs(model, &numeric, &params);
    let started = Instant::now();
    let result = spectral::rms(
        &numeric,
        &outputs,
        &channels,
        &road,
        &SpectralOptions::default(),
    )
    .map_err(|e| invalid(format!("--rms: {e}")))?;
    let seconds = started.elapsed().as_secs_f64();
    let units: Vec<&str> = outputs.iter().map(|o| o.unit.as_str()).collect();
    let descriptions: Vec<&str> = outputs.iter().map(|o| o.description.as_str()).collect();
    let json_text = || {
        super::json::to_string(&rms_json(
            args,
            model,
            &result,
            &units,
            &descriptions,
            &channels,
            seconds,
        ))
    };
    let csv = rms_csv(&result, &units);
    if let Some(dir) = &args.out {
        write_files(
            dir,
            &[(RMS_CSV_FILE, csv.clone()), (RMS_JSON_FILE, json_text()?)],
        )?;
    }
    Ok(match args.format {
        Format::Json => json_text()?,
        Format::Csv => csv,
        Format::Text => rms_text(model, &result, &units, &descriptions, &channels),
    })
}

/// `iso8608[:class=C,speed=20,nmin=0.011,nmax=2.83,coherence=1]`.
fn parse_road(spec: &str) -> Result<RoadSpectrum, CliError> {
    let (kind, rest) = spec.split_once(':').unwrap_or((spec, ""));
    let kind = kind.trim();
    if kind != "iso8608" && kind != "iso" {
        return Err(CliError::Invalid(format!(
            "`--road {spec}`: the spectral RMS needs a random road given by its spectrum, \
             `--road iso8608[:class=C,speed=20,nmin=0.011,nmax=2.83,coherence=1]`{}",
            if ["bump", "step", "sine", "chirp", "csv", "flat"].contains(&kind) {
                format!("; a `{kind}` road is a time history: run it with `qov sim --road {spec}`")
            } else {
                String::new()
            }
        )));
    }
    let keys = ["class", "speed", "nmin", "nmax", "coherence"];
    let mut road = RoadSpectrum::default();
    let mut seen: Vec<&str> = Vec::new();
    for kv in rest.split(',').filter(|s| !s.trim().is_empty()) {
        let Some((k, v)) = kv.split_once('=') else {
            return Err(CliError::Invalid(format!(
                "`{kv}` in --road is not key=value (e.g. `--road iso8608:class=C,speed=20`)"
            )));
        };
        let (k, v) = (k.trim(), v.trim());
        let Some(key) = keys.iter().find(|key| **key == k) else {
            let hint = if ["seed", "length", "spacing", "taper"].contains(&k) {
                format!(
                    "; `{k}` shapes one generated profile, and the spectral RMS draws none (it is the \
                     average over every profile of the class)"
                )
            } else {
                did_you_mean(k, keys.iter().copied())
                    .map(|h| format!("; {h}"))
                    .unwrap_or_default()
            };
            return Err(CliError::Invalid(format!(
                "`{k}` is not a setting of the spectral `--road iso8608`; its settings are {}{hint}",
                keys.join(", ")
            )));
        };
        if seen.contains(key) {
            return Err(CliError::Invalid(format!("`{k}` is given twice in --road")));
        }
        seen.push(key);
        let number = || {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    CliError::Invalid(format!(
                        "`{k}` of --road iso8608 must be a finite number, found `{v}`"
                    ))
                })
        };
        match *key {
            "class" => {
                road.class = RoadClass::parse(v).map_err(|e| CliError::Invalid(e.to_string()))?
            }
            "speed" => road.speed = number()?,
            "nmin" => road.n_min = number()?,
            "nmax" => road.n_max = number()?,
            _ => road.coherence = number()?,
        }
    }
    road.validate()
        .map_err(|e| CliError::Invalid(format!("--road: {e}")))?;
    Ok(road)
}

fn rms_json(
    args: &FreqArgs,
    model: &Model,
    result: &RmsResult,
    units: &[&str],
    descriptions: &[&str],
    channels: &RoadChannels,
    seconds: f64,
) -> Value {
    let mut rms = Map::new();
    let mut unit_map = Map::new();
    let mut description_map = Map::new();
    for (((name, v), u), d) in result
        .outputs
        .iter()
        .zip(&result.rms)
        .zip(units)
        .zip(descriptions)
    {
        rms.insert(name.clone(), json!(v));
        unit_map.insert(name.clone(), json!(u));
        description_map.insert(name.clone(), json!(d));
    }
    let comfort: Vec<Value> = result
        .outputs
        .iter()
        .zip(&result.rms)
        .filter(|(name, _)| name.ends_with("_ddot_wk"))
        .map(|(name, a_w)| {
            let comfort = iso2631::Comfort::of(*a_w);
            json!({
                "output": name,
                "a_w": a_w,
                "comfort": comfort,
                "category": comfort.iter().map(|c| c.label()).collect::<Vec<_>>().join(" / "),
            })
        })
        .collect();
    let mut value = json!({
        "model": model.name,
        "controller": "passive",
        "method": "spectral",
        "road": {
            "kind": "iso8608",
            "class": format!("{:?}", result.road.class),
            "gd_n0_m3": result.road.class.gd_n0(),
            "speed_m_s": result.road.speed,
            "n_min": result.road.n_min,
            "n_max": result.road.n_max,
            "coherence": result.road.coherence,
            "height_rms_m": result.road.height_rms(),
        },
        "band_hz": [result.band_hz.0, result.band_hz.1],
        "channels": model.roads.iter().zip(&channels.delays).zip(&channels.tracks)
            .map(|((r, d), t)| json!({"name": r.name, "delay_s": d, "track": t})).collect::<Vec<_>>(),
        "outputs": result.outputs,
        "rms": rms,
        "units": unit_map,
        "descriptions": description_map,
        "iso2631": comfort,
        "quadrature": {
            "rule": "composite Simpson in ln f",
            "intervals": result.intervals,
            "relative_change": result.relative_change,
        },
    });
    if args.measure.timing {
        value["timing"] = json!({ "seconds": seconds });
    }
    value
}

fn rms_csv(result: &RmsResult, units: &[&str]) -> String {
    let mut out = String::from("output,rms,unit\n");
    for ((name, v), u) in result.outputs.iter().zip(&result.rms).zip(units) {
        let _ = writeln!(out, "{},{v},{}", csv_field(name), csv_field(u));
    }
    out
}

fn rms_text(
    model: &Model,
    result: &RmsResult,
    units: &[&str],
    descriptions: &[&str],
    channels: &RoadChannels,
) -> String {
    let r = &result.road;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: RMS on an ISO 8608 class {:?} road (Gd(n0) = {:e} m^3) at {} m/s, passive (the linear model), from \
         the spectral density",
        model.name,
        r.class,
        r.class.gd_n0(),
        r.speed
    );
    let delayed = channels.delays.iter().any(|d| *d != 0.0);
    let right = channels.tracks.contains(&qov::core::model::Track::Right);
    let _ = writeln!(
        out,
        "band {}-{} cycles/m = {:.4}-{:.4} Hz (road RMS height {:.4} mm){}{}; Simpson in ln f on {} intervals \
         (last halving changed a mean square by {:.1e})",
        r.n_min,
        r.n_max,
        result.band_hz.0,
        result.band_hz.1,
        1e3 * r.height_rms(),
        if delayed {
            format!(
                "; road channels delayed by {} s",
                channels
                    .delays
                    .iter()
                    .map(|d| format!("{d:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            String::new()
        },
        if right {
            format!(
                "; right track's squared coherence with the left {}",
                r.coherence
            )
        } else {
            String::new()
        },
        result.intervals,
        result.relative_change
    );
    let width = result
        .outputs
        .iter()
        .map(|o| o.len())
        .max()
        .unwrap_or(6)
        .max(6);
    let _ = writeln!(
        out,
        "\n  {:<width$}  {:>12}  {:<7}  what",
        "output", "rms", "unit"
    );
    for (((name, v), u), d) in result
        .outputs
        .iter()
        .zip(&result.rms)
        .zip(units)
        .zip(descriptions)
    {
        let _ = writeln!(out, "  {name:<width$}  {v:>12.5e}  {u:<7}  {d}");
    }
    for (name, a_w) in result.outputs.iter().zip(&result.rms) {
        if name.ends_with("_ddot_wk") {
            let comfort: Vec<&str> = iso2631::Comfort::of(*a_w)
                .iter()
                .map(|c| c.label())
                .collect();
            let _ = writeln!(
                out,
                "\nISO 2631-1 at {}: a_w = {a_w:.4} m/s^2: {}",
                name.trim_end_matches("_ddot_wk"),
                comfort.join(" / ")
            );
        }
    }
    out
}

fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// The SI unit of an output (before dividing by the input's).
fn unit_of(model: &Model, measure: &Measure) -> String {
    let length = |p: &Place| match p.kinematics.dofs.as_slice() {
        [(j, _)] if p.kinematics.road.is_none() && model.dofs[*j].kind != DofKind::Heave => "rad",
        _ => "m",
    };
    match measure {
        Measure::Displacement(p) => length(p).to_string(),
        Measure::Velocity(p) => format!("{}/s", length(p)),
        Measure::Acceleration(p) => format!("{}/s^2", length(p)),
        Measure::Deflection(..) => "m".into(),
        Measure::ElementForce(_) | Measure::ActuatorForce(_) => "N".into(),
    }
}

/// Creates DIR if needed and checks that a file can be written there, before any work.
fn prepare_out(dir: &Path) -> Result<(), CliError> {
    let shown = dir.display().to_string();
    let error = |source| CliError::Write {
        path: shown.clone(),
        source,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(error(std::io::Error::other(
            "it exists and is not a folder",
        )));
    }
    // The files are renamed into place: one that is a device, FIFO or socket would be replaced.
    for name in [CSV_FILE, JSON_FILE, RMS_CSV_FILE, RMS_JSON_FILE] {
        super::check_replaceable(&dir.join(name), "--out")?;
    }
    std::fs::create_dir_all(dir).map_err(error)?;
    let probe = dir.join(format!(".qov-freq-probe-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(error)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Writes every file whole or none: each to a temporary file in DIR first, then all renamed into place.
fn write_files(dir: &Path, files: &[(&str, String)]) -> Result<(), CliError> {
    let pid = std::process::id();
    let mut temporaries: Vec<(PathBuf, PathBuf)> = Vec::new();
    let clean = |temporaries: &[(PathBuf, PathBuf)]| {
        for (tmp, _) in temporaries {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (name, contents) in files {
        let tmp = dir.join(format!(".{name}.tmp-{pid}"));
        let target = dir.join(name);
        let written = std::fs::File::create(&tmp).and_then(|mut file| {
            file.write_all(contents.as_bytes())?;
            file.sync_all()
        });
        temporaries.push((tmp, target.clone()));
        if let Err(source) = written {
            clean(&temporaries);
            return Err(CliError::Write {
                path: target.display().to_string(),
                source,
            });
        }
    }
    for (i, (tmp, target)) in temporaries.iter().enumerate() {
        if let Err(source) = std::fs::rename(tmp, target) {
            clean(&temporaries[i..]);
            return Err(CliError::Write {
                path: target.display().to_string(),
                source,
            });
        }
    }
    Ok(())
}
