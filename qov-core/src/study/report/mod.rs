//! The paper's whole study of one model as plain data: every figure's curves and CSV columns, every table,
//! the notes between them and a short summary, in the order a report shows them.
//!
//! Road bump in the time domain (the paper's Figure 3), the skyhook gain study, the 2/3/7-DOF comparison,
//! transmissibility (Figure 4) with the section 3.3 criteria, the modes and the ISO 2631 comfort on an
//! ISO 8608 road. Nothing here draws or writes files: a front end renders the [`Study`].

mod comparison;
mod frequency;
mod model_study;
mod modes;
mod time_domain;

pub use frequency::BAND_EDGE;
pub use model_study::{ModelStudyOptions, model_study};

use crate::model::{DofKind, Model};
use crate::plant::Plant;
use crate::plant::error::{Error, Result};
use crate::system::engine::Registry;
use crate::time::control::{Law, Limits, SkyhookVariant, Suspension};
use crate::time::metrics::Metrics;
use crate::time::road::{Bump, Profile, RoadInput};
use crate::time::run::RunPlan;
use crate::time::simulate::{Integrator, Options, Trajectory};

/// The skyhook gains of the paper's section 3.2 gain study, Ns/m.
pub const GAINS: [f64; 3] = [4000.0, 5000.0, 6000.0];
/// Time step of the time-domain runs, s.
pub const DT: f64 = 1e-4;
/// Duration of the bump runs, s.
pub const BUMP_DURATION: f64 = 5.0;
/// Every how many samples a time series is kept for figures and CSV.
pub const PLOT_EVERY: usize = 10;
/// Lowest frequency of the controller-in-the-loop sine sweep, Hz.
pub const SWEEP_FROM: f64 = 0.5;
/// Highest frequency of the controller-in-the-loop sine sweep, Hz.
pub const SWEEP_TO: f64 = 20.0;
/// Number of log-spaced frequencies of the sine sweep.
pub const SWEEP_POINTS: usize = 40;
/// Speed of the ISO 8608 class C road for the comfort evaluation, m/s.
pub const ROAD_SPEED: f64 = 20.0;
/// Length of the ISO 8608 class C road for the comfort evaluation, m.
pub const ROAD_LENGTH: f64 = 600.0;
/// The skyhook gain used when the model has no `csky` parameter, Ns/m.
pub const DEFAULT_CSKY: f64 = 5000.0;

/// The whole study: an introduction, the blocks in reading order, and a summary of the key numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The model's name.
    pub model: String,
    /// What the model is and how it is controlled (one paragraph).
    pub intro: String,
    /// Headings, notes, figures, tables and extra data files, in reading order.
    pub blocks: Vec<Block>,
    /// (label, value) lines of the key numbers, in order.
    pub summary: Vec<(String, String)>,
    /// For each line of `summary`, the index in `blocks` of the heading of the section it comes from.
    pub summary_sections: Vec<Option<usize>>,
    /// The model's parameters at the values the study used, in the model's order.
    pub parameters: Vec<Parameter>,
    /// The controllers compared (one line).
    pub controller: String,
}

/// A parameter of the model at the value the study used.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Its symbol.
    pub name: String,
    /// The value used (SI).
    pub value: f64,
    /// The unit as the model writes it.
    pub unit: String,
    /// What it is, if the model says.
    pub description: Option<String>,
}

impl Parameter {
    /// Every parameter of `plant`'s model at the plant's values, in the model's order.
    pub(crate) fn all<R: Registry>(plant: &Plant<R>) -> Vec<Parameter> {
        plant
            .model()
            .parameters
            .iter()
            .map(|p| Parameter {
                name: p.name.clone(),
                value: plant.parameters().get(&p.name).unwrap_or(p.value),
                unit: p.unit_text.clone(),
                description: p.description.clone(),
            })
            .collect()
    }
}

/// One piece of the study, in reading order.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A section heading.
    Heading(String),
    /// A note: what was computed and how.
    Paragraph(String),
    /// A figure with its data.
    Figure(Figure),
    /// A table with its header.
    Table(Table),
    /// Numbers kept beside a figure without a figure of their own.
    Data(Data),
}

/// A line chart and the numbers behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem (`bump_zsp_displacement`), unique in the study.
    pub stem: String,
    /// One-sentence caption.
    pub caption: String,
    /// Title above the plot.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Whether the x axis is logarithmic.
    pub log_x: bool,
    /// The curves, in legend order.
    pub series: Vec<Series>,
    /// The figure's numbers as columns over one x.
    pub data: Columns,
}

/// One curve of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points in order of x.
    pub points: Vec<(f64, f64)>,
}

/// Columns of numbers over one shared x column (a CSV with a header row).
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// Name of the x column.
    pub x_name: String,
    /// The x values.
    pub x: Vec<f64>,
    /// (name, values) of each further column; a shorter column has no value in the later rows.
    pub columns: Vec<(String, Vec<f64>)>,
}

/// Numbers without a figure, under a file stem.
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// File stem, unique in the study.
    pub stem: String,
    /// The numbers.
    pub data: Columns,
}

/// A table of formatted cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// File stem, unique in the study.
    pub stem: String,
    /// Column headings.
    pub header: Vec<String>,
    /// Rows of cells, as many as headings.
    pub rows: Vec<Vec<String>>,
}

/// What the study needs besides the plant.
#[derive(Debug, Clone, Copy)]
pub struct StudyOptions<'a> {
    /// The built-in models compared on the bump, smallest first; the last is the one with the passenger.
    pub comparison: &'a [&'a str],
}

/// Runs the paper's study on `plant`; `progress` is called with each section's name as it starts.
pub fn paper_study<R: Registry>(
    plant: &Plant<R>,
    options: &StudyOptions<'_>,
    progress: &mut dyn FnMut(&str),
) -> Result<Study> {
    let model = plant.model();
    if model.actuators.is_empty() {
        return Err(Error::NoActuatorToCompare {
            model: model.name.clone(),
        });
    }
    let csky = plant.parameters().get("csky").unwrap_or(DEFAULT_CSKY);
    let description = model
        .description
        .clone()
        .unwrap_or_else(|| model.name.clone());
    let mut study = Study {
        model: model.name.clone(),
        intro: format!(
            "Model `{}`: {description}. {} DOF, {} states. Skyhook gain {csky} Ns/m ({} variant), passive \
             damping as in the model.",
            model.name,
            model.dof_count(),
            model.state_count(),
            SkyhookVariant::default().name(),
        ),
        blocks: Vec::new(),
        summary: Vec::new(),
        summary_sections: Vec::new(),
        parameters: Parameter::all(plant),
        controller: format!(
            "skyhook {csky} Ns/m ({} variant) against passive (the model's own dampers)",
            SkyhookVariant::default().name()
        ),
    };
    progress("road bump");
    let bump = Bump::default();
    let bump_runs = time_domain::bump(&mut study, plant, bump, csky)?;
    progress("gain study");
    let sprung = time_domain::gain_study(&mut study, plant, &bump_runs, bump, csky)?;
    progress("2/3/7-DOF comparison");
    comparison::comparison::<R>(&mut study, options.comparison, &bump_runs.plot_times)?;
    progress("frequency response");
    let places = frequency::transmissibility(&mut study, plant, csky, &sprung)?;
    progress("modes");
    modes::modes(&mut study, plant)?;
    progress("ISO 2631 on an ISO 8608 road");
    time_domain::comfort(&mut study, plant, csky, places.head.as_deref())?;
    Ok(study)
}

impl Study {
    fn push_heading(&mut self, text: impl Into<String>) {
        self.blocks.push(Block::Heading(text.into()));
    }

    fn push_paragraph(&mut self, text: impl Into<String>) {
        self.blocks.push(Block::Paragraph(text.into()));
    }

    fn push_table(&mut self, stem: &str, header: &[&str], rows: Vec<Vec<String>>) {
        self.blocks.push(Block::Table(Table {
            stem: stem.to_string(),
            header: header.iter().map(|h| h.to_string()).collect(),
            rows,
        }));
    }

    fn push_summary(&mut self, label: impl Into<String>, value: impl Into<String>) {
        self.summary.push((label.into(), value.into()));
        let section = self
            .blocks
            .iter()
            .rposition(|b| matches!(b, Block::Heading(_)));
        self.summary_sections.push(section);
    }

    /// The title of the section each summary line comes from, beside the line.
    pub fn summary_by_section(&self) -> impl Iterator<Item = (Option<&str>, &(String, String))> {
        self.summary.iter().enumerate().map(|(i, line)| {
            let title = self
                .summary_sections
                .get(i)
                .copied()
                .flatten()
                .and_then(|b| match self.blocks.get(b) {
                    Some(Block::Heading(t)) => Some(t.as_str()),
                    _ => None,
                });
            (title, line)
        })
    }

    /// Every figure of the study, in reading order.
    pub fn figures(&self) -> impl Iterator<Item = &Figure> {
        self.blocks.iter().filter_map(|b| match b {
            Block::Figure(f) => Some(f),
            _ => None,
        })
    }

    /// Every table of the study, in reading order.
    pub fn tables(&self) -> impl Iterator<Item = &Table> {
        self.blocks.iter().filter_map(|b| match b {
            Block::Table(t) => Some(t),
            _ => None,
        })
    }

    /// The figure with file stem `stem`.
    pub fn figure(&self, stem: &str) -> Option<&Figure> {
        self.figures().find(|f| f.stem == stem)
    }

    /// The table with file stem `stem`.
    pub fn table(&self, stem: &str) -> Option<&Table> {
        self.tables().find(|t| t.stem == stem)
    }
}

impl From<Figure> for Block {
    fn from(f: Figure) -> Self {
        Block::Figure(f)
    }
}

impl Figure {
    /// A time plot: the x axis is time in seconds, the CSV's x column `time_s`.
    pub(crate) fn over_time(stem: String, caption: String, title: String, y_label: String) -> Self {
        Figure {
            stem,
            caption,
            title,
            x_label: "time [s]".into(),
            y_label,
            log_x: false,
            series: Vec::new(),
            data: Columns {
                x_name: "time_s".into(),
                x: Vec::new(),
                columns: Vec::new(),
            },
        }
    }
}

/// One time-domain run: its metrics and its trajectory.
#[derive(Debug, Clone)]
struct Run {
    metrics: Metrics,
    trajectory: Trajectory,
}

/// Simulates `plant` on `profile` with `law` (default limits, no comfort DOF override), RK4 at [`DT`].
fn simulate<R: Registry>(
    plant: &Plant<R>,
    profile: Profile,
    law: Law,
    duration: f64,
) -> Result<Run> {
    let model = plant.model();
    let values = plant.parameters().values().to_vec();
    let road = RoadInput::for_model(model, &values, profile)?;
    let controller = Suspension::new(model, &values, law, Limits::default())?;
    let plan = RunPlan {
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
    let (outcome, _) = plant.simulate_plan(&plan, Trajectory::default())?;
    Ok(Run {
        metrics: outcome.metrics,
        trajectory: outcome.trajectory,
    })
}

/// The skyhook law of the default variant with gain `gain`, Ns/m.
fn skyhook(gain: f64) -> Law {
    Law::Skyhook {
        gain,
        variant: SkyhookVariant::default(),
    }
}

/// Every [`PLOT_EVERY`]-th (time, value) pair, scaled.
fn decimate(times: &[f64], values: impl Iterator<Item = f64>, scale: f64) -> Vec<(f64, f64)> {
    times
        .iter()
        .zip(values)
        .step_by(PLOT_EVERY)
        .map(|(t, v)| (*t, v * scale))
        .collect()
}

/// The y values of points.
fn ys(points: &[(f64, f64)]) -> Vec<f64> {
    points.iter().map(|p| p.1).collect()
}

/// A value scaled and shown with `digits` decimals, or `-` when undefined.
fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.*}", digits, v * scale))
}

/// The relative change from `old` to `new` in percent, or `-` when `old` is zero.
fn percent(new: f64, old: f64) -> String {
    if old.abs() > 0.0 {
        format!("{:+.1} %", 100.0 * (new - old) / old)
    } else {
        "-".into()
    }
}

/// What a DOF's displacement is shown in, the factor from SI to it, and its acceleration's unit.
fn dof_unit(kind: DofKind) -> (&'static str, f64, &'static str) {
    match kind {
        DofKind::Heave => ("mm", 1e3, "m/s^2"),
        DofKind::Pitch | DofKind::Roll => ("mrad", 1e3, "rad/s^2"),
    }
}

/// The DOF the first actuator's upper end moves (the chassis), by index.
fn sprung_dof(model: &Model) -> usize {
    model.actuators[0]
        .upper
        .kinematics
        .dofs
        .first()
        .map(|(j, _)| *j)
        .unwrap_or(0)
}
