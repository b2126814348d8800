//! Variants of models side by side: the modes of each, the bump metrics, the transmissibility peaks and
//! the random-road RMS of the outputs they share, as one table of rows (a quantity, its unit, a value per
//! variant), and as a [`Study`] of overlaid figures for a front end to render.
//!
//! A variant is a model (a built-in name or a `.qov` file) with optional parameter changes:
//! `MODEL`, `MODEL:--set NAME=VALUE,NAME=VALUE` or `MODEL:PARAMETERS.toml` ([`Variant::parse`]).
//! Outputs are matched by name: a row is shown for an output every variant has. Every variant runs the
//! same road, controller, step and frequency grid ([`CompareOptions`]).

use super::report::{Block, Columns, Figure, Series, Study, Table};
use crate::freq::criteria::{Band, Peak, output_peaks};
use crate::freq::frequency::{Spacing, grid};
use crate::freq::modal::Modes;
use crate::freq::spectral::RoadSpectrum;
use crate::freq::study::{FrequencyStudy, RmsStudy, StudyResult};
use crate::model::DofKind;
use crate::plant::error::{Error, Result};
use crate::plant::{Plant, Run};
use crate::system::engine::Registry;
use crate::time::controller_spec::ControllerSpec;
use crate::time::road_spec::RoadSpec;
use crate::time::simulate::{Options, Trajectory};

/// Lowest frequency of the default transmissibility grid, Hz.
pub const FROM_HZ: f64 = 0.1;
/// Highest frequency of the default transmissibility grid, Hz.
pub const TO_HZ: f64 = 50.0;
/// Number of log-spaced frequencies of the default grid.
pub const POINTS: usize = 400;
/// Every how many samples a time series is kept for figures and CSV.
pub const PLOT_EVERY: usize = 10;

/// One model of a comparison, with its label.
#[derive(Debug, Clone)]
pub struct Variant<R: Registry> {
    /// The label its column and curves carry.
    pub label: String,
    /// The model at the variant's parameter values.
    pub plant: Plant<R>,
}

impl<R: Registry> Variant<R> {
    /// A variant as the command line names it: `MODEL`, `MODEL:--set NAME=VALUE,...` or
    /// `MODEL:PARAMETERS.toml`; the label is the model as written, with the changes.
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = |reason: String| Error::Variant {
            spec: spec.to_string(),
            reason,
        };
        if let Some((model, settings)) = spec.split_once(":--set") {
            let settings = settings.trim_start_matches('=').trim();
            if settings.is_empty() {
                return Err(bad(
                    "`--set` names no assignment; write `MODEL:--set NAME=VALUE,NAME=VALUE`".into(),
                ));
            }
            let mut plant = Plant::<R>::open(model)?;
            let mut shown = Vec::new();
            for assignment in settings.split(',') {
                let assignment = assignment.trim();
                if assignment.is_empty() {
                    return Err(bad(
                        "an empty assignment between commas; write `NAME=VALUE,NAME=VALUE`".into(),
                    ));
                }
                plant = plant.assign(assignment)?;
                shown.push(assignment.to_string());
            }
            let label = format!("{} {}", model.trim(), shown.join(","));
            return Ok(Variant { label, plant });
        }
        if let Some((model, file)) = spec.rsplit_once(':')
            && !model.is_empty()
            && !file.is_empty()
            && !std::path::Path::new(spec).exists()
        {
            let plant = Plant::<R>::open(model)?.with_parameter_file(file)?;
            let label = format!("{model} ({file})");
            return Ok(Variant { label, plant });
        }
        Ok(Variant {
            label: spec.to_string(),
            plant: Plant::<R>::open(spec)?,
        })
    }

    /// A variant of `plant` under `label`.
    pub fn new(label: impl Into<String>, plant: Plant<R>) -> Self {
        Variant {
            label: label.into(),
            plant,
        }
    }
}

/// What every variant is run on.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// The road of the time-domain run (default: the paper's bump).
    pub road: RoadSpec,
    /// The controller of the time-domain run and the frequency response (default: passive; any other
    /// makes the frequency response the controller-in-the-loop sine sweep).
    pub controller: ControllerSpec,
    /// Step, duration and integrator of the time-domain run.
    pub options: Options,
    /// The frequencies of the transmissibility, Hz.
    pub frequencies_hz: Vec<f64>,
    /// The random road of the RMS.
    pub spectrum: RoadSpectrum,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            road: RoadSpec::bump(),
            controller: ControllerSpec::passive(),
            options: Options::default(),
            frequencies_hz: grid(FROM_HZ, TO_HZ, POINTS, Spacing::Log)
                .expect("the default grid is valid"),
            spectrum: RoadSpectrum::default(),
        }
    }
}

/// Everything computed of one variant.
#[derive(Debug, Clone)]
pub struct VariantResult {
    /// The variant's label.
    pub label: String,
    /// The model's name.
    pub model: String,
    /// Where the model came from, for humans.
    pub source: String,
    /// The DOFs' names.
    pub dofs: Vec<String>,
    /// The DOFs' kinds (heave, pitch, roll), in the order of `dofs`.
    pub dof_kinds: Vec<DofKind>,
    /// The number of states.
    pub states: usize,
    /// Natural frequencies, damping ratios and shapes.
    pub modes: Modes,
    /// The time-domain run: metrics and trajectory.
    pub run: Run,
    /// The transmissibility of every output to the model's first road.
    pub frequency: StudyResult,
    /// The random-road RMS of the standard outputs.
    pub rms: RmsStudy,
}

impl VariantResult {
    /// The kind of DOF `dof`, if the variant has it.
    pub fn dof_kind(&self, dof: &str) -> Option<DofKind> {
        let j = self.dofs.iter().position(|d| d == dof)?;
        Some(self.dof_kinds[j])
    }
}

/// One row of the side-by-side table: a quantity and a value per variant (`None`: the variant has no
/// such quantity, e.g. a fifth mode of a 2-DOF model).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The section: `modes`, `bump`, `transmissibility` or `random road`.
    pub section: &'static str,
    /// What is compared (`zsp peak`, `mode 1 frequency`, ...).
    pub quantity: String,
    /// Its unit (`1` for a ratio).
    pub unit: String,
    /// The value of each variant, in the variants' order.
    pub values: Vec<Option<f64>>,
    /// Per variant, whether the value is a peak at an end of the frequency band (the true maximum may
    /// lie outside it).
    pub at_band_edge: Vec<bool>,
}

/// The variants side by side.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The road of the time-domain runs.
    pub road: String,
    /// The controller of every run.
    pub controller: String,
    /// The frequency band of the transmissibility, Hz.
    pub band: Band,
    /// The random road, as a description.
    pub spectrum: String,
    /// Each variant's results, in the order given.
    pub variants: Vec<VariantResult>,
    /// The DOFs every variant has, in the first variant's order.
    pub shared_dofs: Vec<String>,
    /// The outputs of the transmissibility every variant has, in the first variant's order.
    pub shared_outputs: Vec<String>,
    /// The side-by-side table, section by section.
    pub rows: Vec<Row>,
}

/// Computes every variant on the same road, controller and frequencies and sets them side by side.
pub fn compare<R: Registry>(
    variants: &[Variant<R>],
    options: &CompareOptions,
) -> Result<Comparison> {
    if variants.is_empty() {
        return Err(Error::Variant {
            spec: String::new(),
            reason: "a comparison needs at least one model; name two or more, e.g. `qov compare \
                     quarter-2dof quarter-3dof`"
                .into(),
        });
    }
    let study = FrequencyStudy {
        controllers: vec![options.controller],
        frequencies: options.frequencies_hz.clone(),
        ..FrequencyStudy::default()
    };
    let mut results = Vec::with_capacity(variants.len());
    let mut labels: Vec<String> = Vec::new();
    for v in variants {
        let context = |e: Error| Error::InVariant {
            label: v.label.clone(),
            source: Box::new(e),
        };
        let plant = &v.plant;
        let model = plant.model();
        let run = run(plant, options).map_err(context)?;
        let modes = plant.modes().map_err(context)?;
        let frequency = plant.frequency_study(&study).map_err(context)?;
        let rms = plant
            .random_road_study(&options.spectrum)
            .map_err(context)?;
        // Two variants with one label would be told apart by nothing: number the later ones.
        let mut label = v.label.clone();
        let mut n = 1;
        while labels.contains(&label) {
            n += 1;
            label = format!("{} #{n}", v.label);
        }
        labels.push(label.clone());
        results.push(VariantResult {
            label,
            model: model.name.clone(),
            source: plant.source().describe(),
            dofs: model.dofs.iter().map(|d| d.name.clone()).collect(),
            dof_kinds: model.dofs.iter().map(|d| d.kind).collect(),
            states: model.state_count(),
            modes,
            run,
            frequency,
            rms,
        });
    }
    let first = &results[0];
    let shared_dofs = shared(first.dofs.iter(), &results, |r, n| r.dofs.contains(n));
    let shared_outputs = shared(
        first.frequency.first().table.outputs.iter(),
        &results,
        |r, n| r.frequency.first().table.outputs.contains(n),
    );
    let band = match (
        options.frequencies_hz.first(),
        options.frequencies_hz.last(),
    ) {
        (Some(&a), Some(&b)) => Band::new(a, b),
        _ => Band::new(0.0, 0.0),
    };
    let mut c = Comparison {
        road: first.run.road().to_string(),
        controller: options.controller.to_string(),
        band,
        spectrum: format!(
            "ISO 8608 class {:?} at {} m/s",
            options.spectrum.class, options.spectrum.speed
        ),
        variants: results,
        shared_dofs,
        shared_outputs,
        rows: Vec::new(),
    };
    c.rows = rows(&c);
    Ok(c)
}

/// The names of `first` that every result has.
fn shared<'a>(
    first: impl Iterator<Item = &'a String>,
    results: &[VariantResult],
    has: impl Fn(&VariantResult, &String) -> bool,
) -> Vec<String> {
    first
        .filter(|n| results.iter().all(|r| has(r, n)))
        .cloned()
        .collect()
}

/// A row of one value per variant, none at a band edge.
fn row(
    section: &'static str,
    quantity: String,
    unit: &str,
    values: impl Iterator<Item = Option<f64>>,
) -> Row {
    let values: Vec<Option<f64>> = values.collect();
    Row {
        section,
        quantity,
        unit: unit.to_string(),
        at_band_edge: vec![false; values.len()],
        values,
    }
}

/// The unit of output `name`'s transmissibility in a variant's frequency study (per metre of road),
/// or `""`.
fn ratio_unit_of(r: &VariantResult, name: &str) -> String {
    let f = &r.frequency;
    f.first()
        .table
        .outputs
        .iter()
        .position(|o| o == name)
        .and_then(|i| f.units.get(i))
        .cloned()
        .unwrap_or_default()
}

/// The SI unit of output `name` itself (its transmissibility's unit times the road's metre), or `""`.
fn unit_of(r: &VariantResult, name: &str) -> String {
    let unit = ratio_unit_of(r, name);
    unit.strip_suffix("/m").unwrap_or(&unit).to_string()
}

/// The side-by-side table of the comparison's sections.
fn rows(c: &Comparison) -> Vec<Row> {
    let vs = &c.variants;
    let mut out = Vec::new();
    // Modes, lowest first: frequency and damping ratio of each.
    let most = vs.iter().map(|r| r.modes.modes.len()).max().unwrap_or(0);
    for i in 0..most {
        let mode = |r: &VariantResult| r.modes.modes.get(i).cloned();
        out.push(row(
            "modes",
            format!("mode {} frequency", i + 1),
            "Hz",
            vs.iter().map(|r| mode(r).map(|m| m.frequency_hz)),
        ));
        out.push(row(
            "modes",
            format!("mode {} damping ratio", i + 1),
            "1",
            vs.iter().map(|r| mode(r).map(|m| m.damping_ratio)),
        ));
    }
    // The time-domain run: every shared output's peak and RMS, its accelerations where it has them.
    let first = &vs[0].run.metrics().metrics;
    for (name, _) in &first.0 {
        if !vs
            .iter()
            .all(|r| r.run.metrics().metrics.get(name).is_some())
        {
            continue;
        }
        let unit = unit_of(&vs[0], name);
        let get = |r: &VariantResult| r.run.metrics().metrics.get(name).cloned();
        out.push(row(
            "bump",
            format!("{name} peak"),
            &unit,
            vs.iter().map(|r| get(r).map(|m| m.peak)),
        ));
        out.push(row(
            "bump",
            format!("{name} rms"),
            &unit,
            vs.iter().map(|r| get(r).map(|m| m.rms)),
        ));
        if vs
            .iter()
            .all(|r| get(r).and_then(|m| m.peak_acceleration).is_some())
        {
            let unit = format!("{unit}/s^2");
            out.push(row(
                "bump",
                format!("{name} peak acceleration"),
                &unit,
                vs.iter().map(|r| get(r).and_then(|m| m.peak_acceleration)),
            ));
            out.push(row(
                "bump",
                format!("{name} rms acceleration"),
                &unit,
                vs.iter().map(|r| get(r).and_then(|m| m.rms_acceleration)),
            ));
        }
    }
    // The deflection the travel limit is judged on, unless an output of that name showed it already.
    if vs
        .iter()
        .all(|r| r.run.metrics().suspension_deflection.is_some())
        && first.get("suspension_deflection").is_none()
    {
        out.push(row(
            "bump",
            "suspension deflection peak".into(),
            "m",
            vs.iter().map(|r| {
                r.run
                    .metrics()
                    .suspension_deflection
                    .as_ref()
                    .map(|d| d.peak)
            }),
        ));
    }
    for (tyre, _) in &vs[0].run.metrics().tyre_load.0 {
        if vs
            .iter()
            .all(|r| r.run.metrics().tyre_load.get(tyre).is_some())
        {
            out.push(row(
                "bump",
                format!("{tyre} max dynamic/static load"),
                "1",
                vs.iter().map(|r| {
                    r.run
                        .metrics()
                        .tyre_load
                        .get(tyre)
                        .map(|t| t.max_load_ratio)
                }),
            ));
        }
    }
    out.push(row(
        "bump",
        "max actuator force".into(),
        "N",
        vs.iter().map(|r| Some(r.run.metrics().max_force)),
    ));
    // Transmissibility: each shared output's peak over the band and where it is.
    let peaks: Vec<Vec<(String, Peak)>> = vs
        .iter()
        .map(|r| {
            output_peaks(&r.frequency.first().table, c.band)
                .into_iter()
                .map(|p| (p.output, p.peak))
                .collect()
        })
        .collect();
    for name in &c.shared_outputs {
        let find = |i: usize| peaks[i].iter().find(|(o, _)| o == name).map(|(_, p)| *p);
        let mut peak = row(
            "transmissibility",
            format!("{name} peak"),
            &ratio_unit_of(&vs[0], name),
            (0..vs.len()).map(|i| find(i).map(|p| p.value)),
        );
        peak.at_band_edge = (0..vs.len())
            .map(|i| find(i).is_some_and(|p| p.at_band_edge))
            .collect();
        out.push(peak);
        out.push(row(
            "transmissibility",
            format!("{name} peak frequency"),
            "Hz",
            (0..vs.len()).map(|i| find(i).map(|p| p.frequency_hz)),
        ));
    }
    // Random road: every shared RMS output.
    let rms0 = &vs[0].rms;
    for (i, name) in rms0.result.outputs.iter().enumerate() {
        if !vs.iter().all(|r| r.rms.result.get(name).is_some()) {
            continue;
        }
        out.push(row(
            "random road",
            format!("{name} rms"),
            rms0.units.get(i).map_or("", String::as_str),
            vs.iter().map(|r| r.rms.result.get(name)),
        ));
    }
    out
}

/// What a DOF's displacement is shown in and the factor from SI to it.
fn display_unit(kind: DofKind) -> (&'static str, f64) {
    match kind {
        DofKind::Heave => ("mm", 1e3),
        DofKind::Pitch | DofKind::Roll => ("mrad", 1e3),
    }
}

/// The overlaid displacement of DOF `dof` (of kind `kind`) over time in each labelled trajectory that
/// has it, every [`PLOT_EVERY`]-th sample, in mm (mrad): a curve per label, a CSV column
/// `{dof}_{label}_mm`.
pub fn displacement_figure(
    runs: &[(&str, &Trajectory)],
    dof: &str,
    kind: DofKind,
    stem: String,
    caption: String,
    title: String,
) -> Figure {
    let (unit, scale) = display_unit(kind);
    let mut figure = Figure::over_time(stem, caption, title, format!("{dof} [{unit}]"));
    for (label, trajectory) in runs {
        let Some(j) = trajectory.state_names.iter().position(|s| s == dof) else {
            continue;
        };
        let points: Vec<(f64, f64)> = trajectory
            .times
            .iter()
            .zip(trajectory.state(j))
            .step_by(PLOT_EVERY)
            .map(|(t, v)| (*t, v * scale))
            .collect();
        if figure.data.x.is_empty() {
            figure.data.x = points.iter().map(|p| p.0).collect();
        }
        figure.data.columns.push((
            format!("{dof}_{label}_{unit}"),
            points.iter().map(|p| p.1).collect(),
        ));
        figure.series.push(Series {
            label: label.to_string(),
            points,
        });
    }
    figure
}

/// The time-domain run of one variant: `plant` on the options' road, controller and step.
pub fn run<R: Registry>(plant: &Plant<R>, options: &CompareOptions) -> Result<Run> {
    plant.simulate(options.road.clone(), options.controller, options.options)
}

/// A value with 4 significant digits, or `-`; ` (band edge)` when it is a peak at an end of the band.
pub fn cell(value: Option<f64>, at_band_edge: bool) -> String {
    let Some(v) = value else {
        return "-".into();
    };
    let text = if v == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&v.abs()) {
        let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    };
    if at_band_edge {
        format!("{text} (band edge)")
    } else {
        text
    }
}

impl Comparison {
    /// The labels of the variants, in order.
    pub fn labels(&self) -> Vec<&str> {
        self.variants.iter().map(|r| r.label.as_str()).collect()
    }

    /// The rows of one section.
    pub fn section(&self, section: &str) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(move |r| r.section == section)
    }

    /// The comparison as a study: the variants, the modes, the time-domain run (an overlaid figure per
    /// shared DOF), the transmissibility (an overlaid figure per shared output) and the random road,
    /// each with its table.
    pub fn study(&self) -> Study {
        let labels = self.labels();
        let mut blocks = vec![Block::Heading("Variants".into())];
        blocks.push(Block::Table(Table {
            stem: "variants".into(),
            header: ["variant", "model", "DOFs", "states", "source"]
                .map(String::from)
                .to_vec(),
            rows: self
                .variants
                .iter()
                .map(|r| {
                    vec![
                        r.label.clone(),
                        r.model.clone(),
                        r.dofs.len().to_string(),
                        r.states.to_string(),
                        r.source.clone(),
                    ]
                })
                .collect(),
        }));
        let table = |stem: &str, section: &str| {
            let mut header = vec!["quantity".to_string(), "unit".to_string()];
            header.extend(labels.iter().map(|l| l.to_string()));
            Block::Table(Table {
                stem: stem.into(),
                header,
                rows: self
                    .section(section)
                    .map(|r| {
                        let mut cells = vec![r.quantity.clone(), r.unit.clone()];
                        cells.extend(
                            r.values
                                .iter()
                                .zip(&r.at_band_edge)
                                .map(|(v, e)| cell(*v, *e)),
                        );
                        cells
                    })
                    .collect(),
            })
        };
        blocks.push(Block::Heading("Modes".into()));
        blocks.push(table("modes", "modes"));
        blocks.push(Block::Heading(format!(
            "Time domain: {} ({})",
            self.road, self.controller
        )));
        blocks.push(table("time_domain", "bump"));
        let runs: Vec<(&str, &Trajectory)> = self
            .variants
            .iter()
            .map(|r| (r.label.as_str(), r.run.trajectory()))
            .collect();
        for dof in &self.shared_dofs {
            let kind = self.variants[0].dof_kind(dof).unwrap_or(DofKind::Heave);
            blocks.push(
                displacement_figure(
                    &runs,
                    dof,
                    kind,
                    format!("time_{dof}"),
                    format!("The displacement {dof} of each variant on {}.", self.road),
                    format!("{dof} on {}", self.road),
                )
                .into(),
            );
        }
        blocks.push(Block::Heading(format!(
            "Transmissibility from {} ({} to {} Hz)",
            self.variants[0].frequency.input, self.band.from_hz, self.band.to_hz
        )));
        blocks.push(table("transmissibility", "transmissibility"));
        for name in &self.shared_outputs {
            blocks.push(self.transmissibility_figure(name).into());
        }
        blocks.push(Block::Heading(format!("Random road: {}", self.spectrum)));
        blocks.push(table("random_road", "random road"));
        // Each section's heading, for the summary lines that come from it.
        let heading_of = |section: &str| {
            let title = match section {
                "modes" => "Modes",
                "bump" => "Time domain",
                "transmissibility" => "Transmissibility",
                _ => "Random road",
            };
            blocks
                .iter()
                .position(|b| matches!(b, Block::Heading(t) if t.starts_with(title)))
        };
        let summarised: Vec<&Row> = self
            .rows
            .iter()
            .filter(|r| r.section != "modes" || r.quantity.starts_with("mode 1 "))
            .take(12)
            .collect();
        let summary_sections = summarised.iter().map(|r| heading_of(r.section)).collect();
        Study {
            model: labels.join(" vs "),
            intro: format!(
                "{} variants compared on the same road, controller and frequencies: {}.",
                labels.len(),
                labels.join(", ")
            ),
            summary: summarised
                .iter()
                .map(|r| {
                    let values: Vec<String> = r
                        .values
                        .iter()
                        .zip(&r.at_band_edge)
                        .map(|(v, e)| cell(*v, *e))
                        .collect();
                    (format!("{} [{}]", r.quantity, r.unit), values.join(" | "))
                })
                .collect(),
            summary_sections,
            blocks,
            parameters: Vec::new(),
            controller: self.controller.clone(),
        }
    }

    /// The overlaid transmissibility magnitude of output `name` in every variant, on a log axis.
    fn transmissibility_figure(&self, name: &str) -> Figure {
        let first = &self.variants[0];
        let per = &first.frequency.input;
        let unit = ratio_unit_of(first, name);
        let mut figure = Figure {
            stem: format!("transmissibility_{name}"),
            caption: format!("|{name}/{per}| of each variant."),
            title: format!("|{name}/{per}|"),
            x_label: "frequency [Hz]".into(),
            y_label: format!("|{name}/{per}| [{unit}]"),
            log_x: true,
            series: Vec::new(),
            data: Columns {
                x_name: "frequency_hz".into(),
                x: first.frequency.first().table.frequency_hz.clone(),
                columns: Vec::new(),
            },
        };
        for r in &self.variants {
            let table = &r.frequency.first().table;
            let Some(values) = table.magnitude(name) else {
                continue;
            };
            figure
                .data
                .columns
                .push((format!("{name}_{}", r.label), values.to_vec()));
            figure.series.push(Series {
                label: r.label.clone(),
                points: table
                    .frequency_hz
                    .iter()
                    .copied()
                    .zip(values.iter().copied())
                    .collect(),
            });
        }
        figure
    }
}
