//! `qov report [MODEL] [--out DIR]`: the paper's whole study in one run, on built-in defaults.
//!
//! Road bump in the time domain (Figure 3), transmissibility (Figure 4), the skyhook gain study, the
//! 2/3/7-DOF comparison, the modes, the section 3.3 criteria and the ISO 2631 comfort on an ISO 8608
//! road. Figures as SVG and PNG with the numbers of each in a CSV beside it, one `index.html`, a summary
//! on stdout. The folder is written whole or not at all.

mod html;
mod output;
mod plot;

use super::error::CliError;
use super::load::{self, Loaded};
use super::sim::{Plan, run_model};
use html::Page;
use output::Staged;
use plot::{Chart, Series};
use qov::core::freq::frequency::{LinearResponse, Spacing, grid};
use qov::core::freq::modal;
use qov::core::freq::sine_sweep::{self, SweepOptions, SweepResult};
use qov::core::model::DofKind;
use qov::core::system::state_space::{RuntimeModel, StateSpace};
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::metrics::{self, Context, Metrics};
use qov::core::time::road::{Bump, Iso8608, Profile, RoadInput};
use qov::core::time::simulate::{Integrator, Options, Trajectory};
use qov::{ParameterSet, SymbolicSystem};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `qov report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file.
    #[arg(default_value = "quarter-7dof")]
    pub model: String,
    /// The folder to write the report into (replaced whole when the report is complete).
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
}

/// The skyhook gains of the paper's section 3.2 gain study, Ns/m.
const GAINS: [f64; 3] = [4000.0, 5000.0, 6000.0];
/// Time step of the time-domain runs, s.
const DT: f64 = 1e-4;
/// Duration of the bump runs, s.
const BUMP_DURATION: f64 = 5.0;
/// Every how many samples a time series is plotted and written to CSV.
const PLOT_EVERY: usize = 10;
/// Frequencies of the controller-in-the-loop sine sweep, Hz (log-spaced).
const SWEEP_FROM: f64 = 0.5;
const SWEEP_TO: f64 = 20.0;
const SWEEP_POINTS: usize = 40;
/// Speed and length of the ISO 8608 class C road for the comfort evaluation.
const ROAD_SPEED: f64 = 20.0;
const ROAD_LENGTH: f64 = 600.0;

fn invalid(e: impl std::fmt::Display) -> CliError {
    CliError::Invalid(e.to_string())
}

/// One time-domain run of a model with a road profile and a control law.
struct Run {
    metrics: Metrics,
    trajectory: Trajectory,
}

fn simulate(
    loaded: &Loaded,
    params: &ParameterSet,
    profile: Profile,
    law: Law,
    duration: f64,
) -> Result<Run, CliError> {
    let model = loaded.model();
    let values = params.values().to_vec();
    let road = RoadInput::for_model(model, &values, profile).map_err(invalid)?;
    let controller = Suspension::new(model, &values, law, Limits::default()).map_err(invalid)?;
    let plan = Plan {
        model,
        values,
        road,
        controller,
        options: Options {
            dt: DT,
            duration,
            integrator: Integrator::Rk4,
        },
        comfort_at: None,
    };
    let (outcome, _) = run_model(loaded, params, &plan)?;
    Ok(Run {
        metrics: outcome.metrics,
        trajectory: outcome.trajectory,
    })
}

/// The controller-in-the-loop sine sweep (the paper's method) on the generated type of a built-in model, or
/// on the run-time evaluator.
fn sine_sweep(
    loaded: &Loaded,
    params: &ParameterSet,
    law: Law,
    frequencies: &[f64],
) -> Result<SweepResult, CliError> {
    let model = loaded.model();
    let values = params.values();
    let controller = Suspension::new(model, values, law, Limits::default()).map_err(invalid)?;
    let delays = sine_sweep::road_delays(model, values).map_err(invalid)?;
    let options = SweepOptions::default();
    struct Sweep<'a> {
        delays: &'a [f64],
        controller: &'a Suspension,
        frequencies: &'a [f64],
        options: &'a SweepOptions,
    }
    impl qov::models::Visitor for Sweep<'_> {
        type Output = Result<SweepResult, sine_sweep::SweepError>;
        fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
            sine_sweep::run(
                system,
                self.delays,
                self.controller,
                self.frequencies,
                self.options,
                None,
            )
        }
    }
    let sweep = Sweep {
        delays: &delays,
        controller: &controller,
        frequencies,
        options: &options,
    };
    let result = match loaded.source() {
        load::Origin::Builtin(b) => qov::models::with_generated(b.name, params.iter(), sweep),
        load::Origin::File(_) | load::Origin::Text(_) => None,
    };
    let result = match result {
        Some(r) => r.map_err(invalid)?,
        None => sine_sweep::run(
            &RuntimeModel::new(loaded.symbolic(), params),
            &delays,
            &controller,
            frequencies,
            &options,
            None,
        ),
    };
    result.map_err(invalid)
}

/// The road amplitude of the sine sweeps, m (the paper's 0.015 m).
fn sweep_options_amplitude() -> f64 {
    SweepOptions::default().amplitude
}

fn skyhook(gain: f64) -> Law {
    Law::Skyhook {
        gain,
        variant: SkyhookVariant::default(),
    }
}

/// Every `PLOT_EVERY`-th (time, value) pair, scaled.
fn decimate(times: &[f64], values: impl Iterator<Item = f64>, scale: f64) -> Vec<(f64, f64)> {
    times
        .iter()
        .zip(values)
        .step_by(PLOT_EVERY)
        .map(|(t, v)| (*t, v * scale))
        .collect()
}

/// A CSV with a header row: the first column's values, then one column per series (same x for all).
fn csv(x_name: &str, x: &[f64], columns: &[(String, Vec<f64>)]) -> String {
    let mut out = String::new();
    out.push_str(x_name);
    for (name, _) in columns {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    for (i, xi) in x.iter().enumerate() {
        let _ = write!(out, "{xi}");
        for (_, v) in columns {
            let _ = write!(out, ",{}", v.get(i).copied().unwrap_or(f64::NAN));
        }
        out.push('\n');
    }
    out
}

fn table_csv(header: &[String], rows: &[Vec<String>]) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r.join(","));
        out.push('\n');
    }
    out
}

fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.*}", digits, v * scale))
}

fn percent(new: f64, old: f64) -> String {
    if old.abs() > 0.0 {
        format!("{:+.1} %", 100.0 * (new - old) / old)
    } else {
        "-".into()
    }
}

/// A passive-against-skyhook time plot on the bump, and its CSV.
struct Comparison<'a> {
    stem: String,
    caption: String,
    title: String,
    y_label: String,
    /// The decimated times, the CSV's first column.
    times: &'a [f64],
    /// The passive and the skyhook curve, each with its CSV column name.
    curves: [(&'a [(f64, f64)], String); 2],
    skyhook_label: &'a str,
    /// The road, drawn as a third curve.
    road: Option<&'a [(f64, f64)]>,
    /// The road as the CSV's first data column (name, points).
    road_column: Option<(&'a str, &'a [(f64, f64)])>,
}

/// The report being assembled: the page, the staged folder, the progress bar and the stdout summary.
struct Report<'a> {
    staged: &'a Staged,
    page: Page,
    bar: indicatif::ProgressBar,
    summary: Vec<(String, String)>,
}

impl Report<'_> {
    fn figure(
        &mut self,
        stem: &str,
        caption: &str,
        chart: &Chart<'_>,
        csv_text: String,
    ) -> Result<(), CliError> {
        plot::write(self.staged.dir(), stem, chart).map_err(invalid)?;
        let csv_name = format!("{stem}.csv");
        self.staged.write(&csv_name, csv_text).map_err(invalid)?;
        self.page.figure(stem, caption, &csv_name);
        Ok(())
    }

    fn comparison(&mut self, c: Comparison<'_>) -> Result<(), CliError> {
        let [(passive, passive_column), (skyhook, skyhook_column)] = c.curves;
        let mut series = vec![
            Series {
                label: "passive".into(),
                points: passive,
            },
            Series {
                label: c.skyhook_label.to_string(),
                points: skyhook,
            },
        ];
        if let Some(road) = c.road {
            series.push(Series {
                label: "road".into(),
                points: road,
            });
        }
        let chart = Chart {
            title: c.title,
            x_label: "time [s]".into(),
            y_label: c.y_label,
            log_x: false,
            series,
        };
        let values = |points: &[(f64, f64)]| points.iter().map(|p| p.1).collect::<Vec<f64>>();
        let mut columns = Vec::new();
        if let Some((name, road)) = c.road_column {
            columns.push((name.to_string(), values(road)));
        }
        columns.push((passive_column, values(passive)));
        columns.push((skyhook_column, values(skyhook)));
        self.figure(
            &c.stem,
            &c.caption,
            &chart,
            csv("time_s", c.times, &columns),
        )
    }

    fn table(
        &mut self,
        stem: &str,
        header: Vec<String>,
        rows: Vec<Vec<String>>,
    ) -> Result<(), CliError> {
        let name = format!("{stem}.csv");
        self.staged
            .write(&name, table_csv(&header, &rows))
            .map_err(invalid)?;
        self.page.table(&header, &rows);
        self.page.paragraph(&format!("(table data: {name})"));
        Ok(())
    }

    fn step(&self, what: &str) {
        self.bar.set_message(what.to_string());
        self.bar.inc(1);
    }
}

/// What a DOF's displacement is measured in, and the factor from SI to it.
fn dof_unit(kind: DofKind) -> (&'static str, f64, &'static str) {
    match kind {
        DofKind::Heave => ("mm", 1e3, "m/s^2"),
        DofKind::Pitch | DofKind::Roll => ("mrad", 1e3, "rad/s^2"),
    }
}

/// Runs `qov report`.
pub fn run(args: ReportArgs) -> Result<String, CliError> {
    let start = std::time::Instant::now();
    let loaded = load::load(&args.model)?;
    // An unwritable output folder fails here, before any work.
    let staged = Staged::new(&args.out).map_err(invalid)?;
    let model = loaded.model();
    let system: &SymbolicSystem = loaded.symbolic();
    let params = ParameterSet::defaults(model);
    let csky = params.get("csky").unwrap_or(5000.0);
    if model.actuators.is_empty() {
        return Err(CliError::Invalid(format!(
            "model `{}` has no actuator: the report compares passive and skyhook suspensions; add \
             `actuator fd chassis -- wheel`",
            model.name
        )));
    }
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(8);
        if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}") {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut r = Report {
        staged: &staged,
        page: Page::default(),
        bar,
        summary: Vec::new(),
    };
    let description = model
        .description
        .clone()
        .unwrap_or_else(|| model.name.clone());
    r.page.paragraph(&format!(
        "Model `{}`: {description}. {} DOF, {} states. Skyhook gain {csky} Ns/m ({} variant), passive damping as in \
         the model. Generated by `qov report {}`.",
        model.name,
        model.dof_count(),
        model.state_count(),
        SkyhookVariant::default().name(),
        args.model
    ));

    // Figure 3: the paper's road bump, passive against skyhook.
    r.step("road bump");
    let bump = Bump::default();
    r.page
        .heading("Road bump: displacement and acceleration of every mass (paper Figure 3)");
    r.page.paragraph(&format!(
        "Raised-cosine bump of {} cm from t = {} s lasting {} s; RK4 at dt = {DT} s for {BUMP_DURATION} s.",
        bump.height * 100.0,
        bump.start,
        bump.duration
    ));
    let passive = simulate(
        &loaded,
        &params,
        Profile::Bump(bump),
        Law::Passive,
        BUMP_DURATION,
    )?;
    let sky = simulate(
        &loaded,
        &params,
        Profile::Bump(bump),
        skyhook(csky),
        BUMP_DURATION,
    )?;
    let times: Vec<f64> = passive.trajectory.times.clone();
    let plot_times: Vec<f64> = times.iter().step_by(PLOT_EVERY).copied().collect();
    let road: Vec<(f64, f64)> = decimate(&times, passive.trajectory.road(0), 1e3);
    let skyhook_label = format!("skyhook {csky} Ns/m");
    for (j, dof) in model.dofs.iter().enumerate() {
        let (unit, scale, acc_unit) = dof_unit(dof.kind);
        let body = &model.bodies[dof.body].name;
        let p = decimate(&times, passive.trajectory.state(2 * j), scale);
        let s = decimate(&times, sky.trajectory.state(2 * j), scale);
        let road_series = (dof.kind == DofKind::Heave).then_some(&road[..]);
        r.comparison(Comparison {
            stem: format!("bump_{}_displacement", dof.name),
            caption: format!(
                "Displacement of {} ({body}) on the bump, passive and skyhook.",
                dof.name
            ),
            title: format!("{} ({body}): displacement on the bump", dof.name),
            y_label: format!("{} [{unit}]", dof.name),
            times: &plot_times,
            curves: [
                (&p, format!("{}_passive_{unit}", dof.name)),
                (&s, format!("{}_skyhook_{unit}", dof.name)),
            ],
            skyhook_label: &skyhook_label,
            road: road_series,
            road_column: Some(("road_mm", &road)),
        })?;
        let pa = decimate(&times, passive.trajectory.acceleration(j), 1.0);
        let sa = decimate(&times, sky.trajectory.acceleration(j), 1.0);
        r.comparison(Comparison {
            stem: format!("bump_{}_acceleration", dof.name),
            caption: format!(
                "Acceleration of {} ({body}) on the bump, passive and skyhook.",
                dof.name
            ),
            title: format!("{} ({body}): acceleration on the bump", dof.name),
            y_label: format!("{}'' [{acc_unit}]", dof.name),
            times: &plot_times,
            curves: [
                (&pa, format!("{}_acc_passive", dof.name)),
                (&sa, format!("{}_acc_skyhook", dof.name)),
            ],
            skyhook_label: &skyhook_label,
            road: None,
            road_column: None,
        })?;
    }
    // Bump metrics, passive against skyhook, per DOF.
    let header: Vec<String> = [
        "DOF",
        "peak passive",
        "peak skyhook",
        "change",
        "settling passive [s]",
        "settling skyhook [s]",
        "peak acc passive [m/s^2]",
        "peak acc skyhook [m/s^2]",
        "acc change",
    ]
    .map(String::from)
    .to_vec();
    let mut rows = Vec::new();
    for dof in &model.dofs {
        let (Some(p), Some(s)) = (
            passive.metrics.metrics.get(&dof.name),
            sky.metrics.metrics.get(&dof.name),
        ) else {
            continue;
        };
        let (unit, scale, _) = dof_unit(dof.kind);
        rows.push(vec![
            dof.name.clone(),
            format!("{:.2} {unit}", p.peak * scale),
            format!("{:.2} {unit}", s.peak * scale),
            percent(s.peak, p.peak),
            opt(p.settling_time, 1.0, 2),
            opt(s.settling_time, 1.0, 2),
            opt(p.peak_acceleration, 1.0, 3),
            opt(s.peak_acceleration, 1.0, 3),
            match (p.peak_acceleration, s.peak_acceleration) {
                (Some(a), Some(b)) => percent(b, a),
                _ => "-".into(),
            },
        ]);
    }
    r.page.paragraph(
        "Bump metrics per DOF (settling: 2 % band of the bump height, from the bump's start).",
    );
    r.table("bump_metrics", header, rows)?;
    if let (Some(p), Some(s)) = (
        &passive.metrics.suspension_deflection,
        &sky.metrics.suspension_deflection,
    ) {
        r.summary.push((
            "suspension deflection on the bump [mm]".into(),
            format!(
                "passive {:.1}..{:.1}, skyhook {:.1}..{:.1} (limit ±{:.0}: {})",
                p.min * 1e3,
                p.max * 1e3,
                s.min * 1e3,
                s.max * 1e3,
                s.limit * 1e3,
                if s.within_limit && p.within_limit {
                    "within"
                } else {
                    "exceeded"
                }
            ),
        ));
    }

    // Gain study (section 3.2).
    r.step("gain study");
    r.page.heading("Skyhook gain study (paper section 3.2)");
    let sprung = model.actuators[0]
        .upper
        .kinematics
        .dofs
        .first()
        .map(|(j, _)| *j)
        .unwrap_or(0);
    let sprung_name = model.dofs[sprung].name.clone();
    let mut runs: Vec<(String, Run)> = vec![("passive".into(), passive)];
    for g in GAINS {
        let run = if g == csky {
            sky_clone(&sky)
        } else {
            simulate(
                &loaded,
                &params,
                Profile::Bump(bump),
                skyhook(g),
                BUMP_DURATION,
            )?
        };
        runs.push((format!("skyhook {g:.0}"), run));
    }
    let curves: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|(_, run)| decimate(&times, run.trajectory.state(2 * sprung), 1e3))
        .collect();
    let chart = Chart {
        title: format!("{sprung_name}: bump response for skyhook gains"),
        x_label: "time [s]".into(),
        y_label: format!("{sprung_name} [mm]"),
        log_x: false,
        series: runs
            .iter()
            .zip(&curves)
            .map(|((n, _), c)| Series {
                label: n.clone(),
                points: c,
            })
            .collect(),
    };
    let columns: Vec<(String, Vec<f64>)> = runs
        .iter()
        .zip(&curves)
        .map(|((n, _), c)| {
            (
                format!("{sprung_name}_{}_mm", n.replace(' ', "_")),
                c.iter().map(|p| p.1).collect(),
            )
        })
        .collect();
    r.figure("gain_study", &format!("Displacement of {sprung_name} on the bump for skyhook gains {GAINS:?} Ns/m and passive."), &chart, csv("time_s", &plot_times, &columns))?;
    let header: Vec<String> = [
        "suspension",
        "peak [mm]",
        "settling [s]",
        "peak acc [m/s^2]",
        "defl min [mm]",
        "defl max [mm]",
        "max force [N]",
    ]
    .map(String::from)
    .to_vec();
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|(n, run)| {
            let m = run.metrics.metrics.get(&sprung_name);
            let d = run.metrics.suspension_deflection.as_ref();
            vec![
                n.clone(),
                opt(m.map(|m| m.peak), 1e3, 2),
                opt(m.and_then(|m| m.settling_time), 1.0, 2),
                opt(m.and_then(|m| m.peak_acceleration), 1.0, 3),
                opt(d.map(|d| d.min), 1e3, 1),
                opt(d.map(|d| d.max), 1e3, 1),
                format!("{:.0}", run.metrics.max_force),
            ]
        })
        .collect();
    r.table("gain_study_metrics", header, rows)?;
    let sky = runs
        .iter()
        .position(|(n, _)| *n == format!("skyhook {csky:.0}"))
        .map(|i| &runs[i].1);
    let passive = &runs[0].1;
    if let (Some(s), Some(p)) = (
        sky.and_then(|s| s.metrics.metrics.get(&sprung_name)),
        passive.metrics.metrics.get(&sprung_name),
    ) {
        r.summary.push((
            format!("{sprung_name} bump peak [mm]"),
            format!(
                "passive {:.2}, skyhook {:.2} ({})",
                p.peak * 1e3,
                s.peak * 1e3,
                percent(s.peak, p.peak)
            ),
        ));
        if let (Some(ps), Some(ss)) = (p.settling_time, s.settling_time) {
            r.summary.push((
                format!("{sprung_name} settling time [s]"),
                format!("passive {ps:.2}, skyhook {ss:.2} ({})", percent(ss, ps)),
            ));
        }
        if let (Some(pa), Some(sa)) = (p.peak_acceleration, s.peak_acceleration) {
            r.summary.push((
                format!("{sprung_name} peak acceleration [m/s^2]"),
                format!("passive {pa:.3}, skyhook {sa:.3} ({})", percent(sa, pa)),
            ));
        }
    }

    // The 2/3/7-DOF comparison on the same bump.
    r.step("2/3/7-DOF comparison");
    comparison(&mut r, bump, &plot_times)?;

    // Figure 4: transmissibility, passive (linear).
    r.step("frequency response");
    r.page.heading(
        "Transmissibility of every mass and of the suspension deflection (paper Figure 4)",
    );
    let numeric = qov::NumericSystem::new(system, &params);
    let frequencies = grid(0.1, 20.0, 400, Spacing::Log).map_err(invalid)?;
    let response = LinearResponse::new(&numeric).map_err(invalid)?;
    let input_name = numeric
        .roads
        .first()
        .cloned()
        .ok_or_else(|| invalid("the model has no road input"))?;
    let input = response.input(&input_name).map_err(invalid)?;
    let fr = response.sweep(input, &frequencies).map_err(invalid)?;
    r.page.paragraph(&format!(
        "Passive: the exact linear response |z/{input_name}| on 400 log-spaced frequencies from 0.1 to 20 Hz. \
         Skyhook ({csky} Ns/m): the paper's method, a controller-in-the-loop sine sweep (zr = 0.015 sin(wt), run \
         until the response is periodic, amplitude ratio = half peak-to-peak / 0.015) at {SWEEP_POINTS} \
         log-spaced frequencies from {SWEEP_FROM} to {SWEEP_TO} Hz (the sweep with the passive controller agrees \
         with the linear curve within 1 %, a tested property)."
    ));
    let mut names: Vec<String> = model.dofs.iter().map(|d| d.name.clone()).collect();
    names.extend(
        model
            .outputs
            .iter()
            .map(|o| o.name.clone())
            .filter(|n| n.contains("deflection") && !n.contains("tyre")),
    );
    let sweep_frequencies =
        grid(SWEEP_FROM, SWEEP_TO, SWEEP_POINTS, Spacing::Log).map_err(invalid)?;
    let sky_sweep = sine_sweep(&loaded, &params, skyhook(csky), &sweep_frequencies)?;
    if !sky_sweep.all_converged() {
        r.page.paragraph(&format!(
            "Note: the skyhook sweep did not become periodic within its time limit at {:?} Hz; those points are \
             the last period's amplitude.",
            sky_sweep.not_converged()
        ));
    }
    let mut peaks: Vec<Vec<String>> = Vec::new();
    for name in &names {
        let Ok(values) = fr.output(name) else {
            continue;
        };
        let mag: Vec<(f64, f64)> = frequencies
            .iter()
            .zip(values)
            .map(|(f, v)| (*f, v.norm()))
            .collect();
        let sky: Vec<(f64, f64)> = sky_sweep
            .amplitude(name)
            .map(|a| {
                sweep_frequencies
                    .iter()
                    .copied()
                    .zip(a.iter().copied())
                    .collect()
            })
            .unwrap_or_default();
        let chart = Chart {
            title: format!("|{name}/{input_name}|"),
            x_label: "frequency [Hz]".into(),
            y_label: format!("|{name}/{input_name}| [-]"),
            log_x: true,
            series: vec![
                Series {
                    label: "passive (linear)".into(),
                    points: &mag,
                },
                Series {
                    label: format!("skyhook {csky} Ns/m (sine sweep)"),
                    points: &sky,
                },
            ],
        };
        let columns = vec![(format!("{name}_passive"), mag.iter().map(|p| p.1).collect())];
        let sweep_columns = vec![(
            format!("{name}_skyhook_sweep"),
            sky.iter().map(|p| p.1).collect(),
        )];
        r.staged
            .write(
                &format!("transmissibility_{name}_sweep.csv"),
                csv("frequency_hz", &sweep_frequencies, &sweep_columns),
            )
            .map_err(invalid)?;
        r.figure(
            &format!("transmissibility_{name}"),
            &format!("Transmissibility |{name}/{input_name}|, passive and skyhook (sine-sweep numbers in transmissibility_{name}_sweep.csv)."),
            &chart,
            csv("frequency_hz", &frequencies, &columns),
        )?;
        let peak = |v: &[(f64, f64)]| {
            v.iter()
                .copied()
                .fold((0.0, 0.0), |m, p| if p.1 > m.1 { p } else { m })
        };
        let (pf, pv) = peak(&mag);
        let (sf, sv) = peak(&sky);
        if pv > 0.0 {
            peaks.push(vec![
                name.clone(),
                format!("{pv:.3}"),
                format!("{pf:.2}"),
                format!("{sv:.3}"),
                format!("{sf:.2}"),
                percent(sv, pv),
            ]);
        }
    }
    // The paper's criteria (section 3.3), from the same curves.
    let sprung_name = &sprung_name;
    // The passenger's head, where a model has one (a body named `head`).
    let head = model
        .bodies
        .iter()
        .find(|b| b.name == "head")
        .map(|b| model.dofs[b.dofs[0]].name.clone());
    let wheel = model.actuators[0]
        .lower
        .kinematics
        .dofs
        .first()
        .map(|(j, _)| model.dofs[*j].name.clone());
    let deflection = model
        .outputs
        .iter()
        .find(|o| o.name == "suspension_deflection")
        .map(|o| o.name.clone());
    let band_peak = |f: &[f64], v: &[f64], lo: f64, hi: f64| {
        f.iter()
            .zip(v)
            .filter(|(f, _)| **f >= lo && **f <= hi)
            .fold(
                (f64::NAN, 0.0),
                |m, (f, v)| if *v > m.1 { (*f, *v) } else { m },
            )
    };
    let linear = |name: &str| {
        fr.output(name)
            .ok()
            .map(|v| v.iter().map(|c| c.norm()).collect::<Vec<f64>>())
    };
    let amplitude = sweep_options_amplitude();
    let mut rows = Vec::new();
    let mut criterion = |label: &str,
                         name: &Option<String>,
                         lo: f64,
                         hi: f64,
                         limit: f64,
                         scale: f64,
                         unit: &str| {
        let Some(name) = name else { return };
        let (Some(p), Some(sk)) = (linear(name), sky_sweep.amplitude(name)) else {
            return;
        };
        let (pf, pv) = band_peak(&frequencies, &p, lo, hi);
        let (sf, sv) = band_peak(&sweep_frequencies, sk, lo, hi);
        let verdict = |v: f64| if v * scale <= limit { "pass" } else { "fail" };
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        rows.push(vec![
            label.to_string(),
            format!("{:.3}{unit} at {pf:.2} Hz", pv * scale),
            verdict(pv).to_string(),
            format!("{:.3}{unit} at {sf:.2} Hz", sv * scale),
            verdict(sv).to_string(),
            format!("{limit}{unit}"),
            percent(sv, pv),
        ]);
    };
    criterion(
        &format!("ride comfort |{sprung_name}/zr|, 0-4 Hz"),
        &Some(sprung_name.clone()),
        0.0,
        4.0,
        2.0,
        1.0,
        "",
    );
    criterion(
        "road holding |zu/zr|, 0-15 Hz",
        &wheel,
        0.0,
        15.0,
        2.0,
        1.0,
        "",
    );
    criterion(
        &format!("suspension deflection for zr = {amplitude} sin(wt)"),
        &deflection,
        0.0,
        f64::INFINITY,
        2.5,
        amplitude * 100.0,
        "cm",
    );
    r.page.heading("The paper's criteria (section 3.3)");
    r.page.paragraph("Passive from the linear response, skyhook from the sine sweep; a peak must stay at or below its limit.");
    let header: Vec<String> = [
        "criterion",
        "passive",
        "passive verdict",
        "skyhook",
        "skyhook verdict",
        "limit",
        "change",
    ]
    .map(String::from)
    .to_vec();
    for row in &rows {
        r.summary.push((
            row[0].clone(),
            format!(
                "passive {} ({}), skyhook {} ({})",
                row[1], row[2], row[3], row[4]
            ),
        ));
    }
    r.table("criteria", header, rows)?;

    r.page.paragraph(
        "Transmissibility peaks, passive (linear, 400 frequencies) against skyhook (sine sweep):",
    );
    let header: Vec<String> = [
        "output",
        "passive peak",
        "at [Hz]",
        "skyhook peak",
        "at [Hz]",
        "change",
    ]
    .map(String::from)
    .to_vec();
    r.table("transmissibility_peaks", header, peaks.clone())?;
    for row in peaks.iter().filter(|row| {
        Some(&row[0]) == Some(sprung_name)
            || Some(&row[0]) == wheel.as_ref()
            || Some(&row[0]) == head.as_ref()
    }) {
        r.summary.push((
            format!("|{}/zr| peak", row[0]),
            format!(
                "passive {} at {} Hz, skyhook {} at {} Hz ({})",
                row[1], row[2], row[3], row[4], row[5]
            ),
        ));
    }

    // Modes.
    r.step("modes");
    r.page.heading("Modes");
    let modes = modal::analyse(&numeric).map_err(invalid)?;
    let header: Vec<String> = [
        "natural frequency [Hz]",
        "damped frequency [Hz]",
        "damping ratio",
        "dominant DOF",
    ]
    .map(String::from)
    .to_vec();
    let rows: Vec<Vec<String>> = modes
        .modes
        .iter()
        .map(|m| {
            vec![
                format!("{:.3}", m.frequency_hz),
                format!("{:.3}", m.damped_frequency_hz),
                format!("{:.3}", m.damping_ratio),
                m.dominant.clone(),
            ]
        })
        .collect();
    r.table("modes", header, rows)?;
    if !modes.overdamped.is_empty() {
        let header: Vec<String> = ["time constant [s]", "dominant DOF"]
            .map(String::from)
            .to_vec();
        let rows = modes
            .overdamped
            .iter()
            .map(|m| vec![opt(m.time_constant_s, 1.0, 4), m.dominant.clone()])
            .collect();
        r.page.paragraph("Overdamped (real) modes:");
        r.table("modes_overdamped", header, rows)?;
    }
    r.summary.push((
        "natural frequencies [Hz]".into(),
        modes
            .modes
            .iter()
            .map(|m| format!("{:.2} ({})", m.frequency_hz, m.dominant))
            .collect::<Vec<_>>()
            .join(", "),
    ));

    // ISO 2631 comfort on an ISO 8608 class C road.
    r.step("ISO 2631 on an ISO 8608 road");
    r.page
        .heading("Ride comfort on an ISO 8608 class C road (ISO 2631-1 Wk)");
    let iso = Iso8608 {
        speed: ROAD_SPEED,
        length: ROAD_LENGTH,
        ..Iso8608::default()
    };
    let table = iso.table().map_err(invalid)?;
    let duration = ROAD_LENGTH / ROAD_SPEED;
    r.page.paragraph(&format!(
        "Class C profile (seed {}), {ROAD_LENGTH} m at {ROAD_SPEED} m/s ({duration} s); frequency-weighted r.m.s. \
         acceleration a_w with the Wk weighting and the comfort category of ISO 2631-1 Annex C.",
        iso.seed
    ));
    let mut rows = Vec::new();
    let seat = metrics::comfort_dof(model).map(|j| model.dofs[j].name.clone());
    for (label, law) in [("passive", Law::Passive), ("skyhook", skyhook(csky))] {
        let run = simulate(
            &loaded,
            &params,
            Profile::Table(table.clone()),
            law,
            duration,
        )?;
        for location in [seat.clone(), head.clone()].into_iter().flatten() {
            let ctx = Context {
                model,
                values: params.values(),
                numeric: &numeric,
                transient: None,
                comfort_dof: Some(&location),
            };
            let m = metrics::compute(&ctx, &run.trajectory);
            if let Some(c) = m.iso2631 {
                rows.push(vec![
                    label.to_string(),
                    c.location.clone(),
                    format!("{:.3}", c.evaluation.a_w),
                    format!("{:.2}", c.evaluation.crest_factor),
                    c.evaluation.category.clone(),
                ]);
                r.summary.push((
                    format!("a_w at {} ({label}) [m/s^2]", c.location),
                    format!("{:.3} — {}", c.evaluation.a_w, c.evaluation.category),
                ));
            }
        }
    }
    let header: Vec<String> = [
        "suspension",
        "location",
        "a_w [m/s^2]",
        "crest factor",
        "comfort (ISO 2631-1 Annex C)",
    ]
    .map(String::from)
    .to_vec();
    r.table("iso2631", header, rows)?;

    r.step("index.html");
    let title = format!("qov report: {}", model.name);
    staged
        .write("index.html", r.page.finish(&title))
        .map_err(invalid)?;
    r.bar.finish_and_clear();
    let summary = std::mem::take(&mut r.summary);
    drop(r);
    let target = staged.commit().map_err(invalid)?;
    let mut out = format!("{title}\n");
    let width = summary
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    for (k, v) in &summary {
        let _ = writeln!(out, "  {k:<width$}  {v}");
    }
    let _ = write!(
        out,
        "wrote {} ({:.2} s): open {}/index.html",
        target.display(),
        start.elapsed().as_secs_f64(),
        target.display()
    );
    Ok(out)
}

/// A second handle on a finished run (runs are not `Clone`: they hold large trajectories by value).
fn sky_clone(run: &Run) -> Run {
    Run {
        metrics: run.metrics.clone(),
        trajectory: run.trajectory.clone(),
    }
}

/// The chassis and seat response of the 2-, 3- and 7-DOF quarter models on the same bump, and what only the
/// 7-DOF model shows: head, chest, stomach and pelvis.
fn comparison(r: &mut Report<'_>, bump: Bump, plot_times: &[f64]) -> Result<(), CliError> {
    r.page
        .heading("2-, 3- and 7-DOF quarter models on the same bump (paper section 5.3)");
    r.page.paragraph(
        "The 3- and 2-DOF models lump the passenger (and seat) into one mass, so all three carry the same total \
         mass (paper-model.md); passive suspensions.",
    );
    let mut runs = Vec::new();
    for name in qov::models::PAPER_REDUCTIONS {
        let loaded = load::load(name)?;
        let params = ParameterSet::defaults(loaded.model());
        let run = simulate(
            &loaded,
            &params,
            Profile::Bump(bump),
            Law::Passive,
            BUMP_DURATION,
        )?;
        runs.push((name, loaded, run));
    }
    // The chassis is where each model's actuator acts; the seat is where comfort is judged.
    let chassis = |m: &qov::Model| {
        m.actuators
            .first()
            .and_then(|a| a.upper.kinematics.dofs.first())
            .map(|(j, _)| m.dofs[*j].name.clone())
    };
    let seat = |m: &qov::Model| metrics::comfort_dof(m).map(|j| m.dofs[j].name.clone());
    let largest = &runs[runs.len() - 1].1.model();
    for (what, place) in [("chassis", chassis(largest)), ("seat", seat(largest))] {
        let Some(dof) = place else { continue };
        let dof = dof.as_str();
        let curves: Vec<(String, Vec<(f64, f64)>)> = runs
            .iter()
            .filter_map(|(name, loaded, run)| {
                loaded.model().dof_index(dof).map(|j| {
                    (
                        name.to_string(),
                        decimate(&run.trajectory.times, run.trajectory.state(2 * j), 1e3),
                    )
                })
            })
            .collect();
        let chart = Chart {
            title: format!("{what} ({dof}) on the bump: 2/3/7-DOF models"),
            x_label: "time [s]".into(),
            y_label: format!("{dof} [mm]"),
            log_x: false,
            series: curves
                .iter()
                .map(|(n, c)| Series {
                    label: n.clone(),
                    points: c,
                })
                .collect(),
        };
        let columns = curves
            .iter()
            .map(|(n, c)| (format!("{dof}_{n}_mm"), c.iter().map(|p| p.1).collect()))
            .collect::<Vec<_>>();
        r.figure(
            &format!("comparison_{dof}"),
            &format!("The {what} displacement {dof} of each model on the bump."),
            &chart,
            csv("time_s", plot_times, &columns),
        )?;
    }
    // The DOFs only the largest model has (the passenger's body, for the paper's models), and its seat.
    let (_, loaded, run) = &runs[runs.len() - 1];
    let smaller: Vec<&str> = runs[..runs.len() - 1]
        .iter()
        .flat_map(|(_, l, _)| l.model().dofs.iter().map(|d| d.name.as_str()))
        .collect();
    let parts: Vec<(String, Vec<(f64, f64)>)> = loaded
        .model()
        .dofs
        .iter()
        .enumerate()
        .filter(|(_, d)| {
            !smaller.contains(&d.name.as_str()) || Some(d.name.clone()) == seat(loaded.model())
        })
        .map(|(j, d)| {
            (
                format!("{} {}", d.name, loaded.model().bodies[d.body].name),
                decimate(&run.trajectory.times, run.trajectory.state(2 * j), 1e3),
            )
        })
        .collect();
    let chart = Chart {
        title: "What only the 7-DOF model shows: the passenger's body".into(),
        x_label: "time [s]".into(),
        y_label: "displacement [mm]".into(),
        log_x: false,
        series: parts
            .iter()
            .map(|(n, c)| Series {
                label: n.clone(),
                points: c,
            })
            .collect(),
    };
    let columns = parts
        .iter()
        .map(|(n, c)| {
            (
                format!("{}_mm", n.split(' ').next().unwrap_or(n)),
                c.iter().map(|p| p.1).collect(),
            )
        })
        .collect::<Vec<_>>();
    r.figure(
        "comparison_body",
        "Head, chest, stomach, pelvis and seat of the 7-DOF model on the bump (passive).",
        &chart,
        csv("time_s", plot_times, &columns),
    )?;
    Ok(())
}
