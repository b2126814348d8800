//! The study of the model it is given, in the model's own names: the time response of every DOF and
//! declared output to the road, the criteria of its declared roles (travel limits, road holding), the
//! transmissibility of each output, the modes with their shapes, ISO 2631-1 at the declared comfort
//! points and, with a controller, the controller against passive and a gain study.
//!
//! A section whose role the model does not declare is left out (no road holding without a `role tyre`,
//! no ISO 2631 without a `role comfort`); nothing is taken from a built-in model.

use super::{Columns, Figure, Parameter, Series, Study, modes};
use crate::freq::frequency::{Spacing, grid};
use crate::model::{DofKind, Measure, Model};
use crate::plant::Plant;
use crate::plant::error::Result;
use crate::study::compare::displacement_figure;
use crate::system::engine::Registry;
use crate::time::controller_spec::{ControllerKind, ControllerSpec};
use crate::time::metrics::Metrics;
use crate::time::road_spec::RoadSpec;
use crate::time::simulate::{Options, Trajectory};

/// Lowest frequency of the transmissibility grid, Hz.
pub const FROM_HZ: f64 = 0.1;
/// Highest frequency of the transmissibility grid, Hz.
pub const TO_HZ: f64 = 50.0;
/// Number of log-spaced frequencies of the transmissibility grid.
pub const POINTS: usize = 300;
/// Every how many samples a time series is kept for figures and CSV.
const PLOT_EVERY: usize = 10;

/// What the model study runs.
#[derive(Debug, Clone)]
pub struct ModelStudyOptions {
    /// The road event of the time-domain runs (and of the ISO 2631 evaluation).
    pub road: RoadSpec,
    /// A controller to compare with passive, if any.
    pub controller: Option<ControllerSpec>,
    /// The controller's gains to study, Ns/m (its skyhook gain, or the groundhook gain of a groundhook).
    pub gains: Vec<f64>,
    /// Step, duration and integrator of every run.
    pub options: Options,
    /// The transmissibility frequencies, Hz.
    pub frequency_hz: Vec<f64>,
}

impl Default for ModelStudyOptions {
    fn default() -> Self {
        ModelStudyOptions {
            road: RoadSpec::bump(),
            controller: None,
            gains: Vec::new(),
            options: Options::default(),
            frequency_hz: grid(FROM_HZ, TO_HZ, POINTS, Spacing::Log).unwrap_or_default(),
        }
    }
}

/// One labelled run.
struct Labelled {
    label: String,
    metrics: Metrics,
    trajectory: Trajectory,
}

/// Runs the study of `plant`'s own model; `progress` is called with each section's name as it starts.
pub fn model_study<R: Registry>(
    plant: &Plant<R>,
    options: &ModelStudyOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<Study> {
    plant.checked_numeric()?;
    let model = plant.model();
    let description = model
        .description
        .clone()
        .unwrap_or_else(|| model.name.clone());
    let controller = match &options.controller {
        Some(c) => format!(
            "{} against passive (the model's own dampers)",
            plant.law(c)?.0.name()
        ),
        None => "passive: the model as written, actuator forces zero".to_string(),
    };
    let mut study = Study {
        model: model.name.clone(),
        intro: format!(
            "Model `{}`: {description}. {} DOF, {} states, {} road input(s), {} actuator(s). {}",
            model.name,
            model.dof_count(),
            model.state_count(),
            model.roads.len(),
            model.actuators.len(),
            roles_line(model),
        ),
        blocks: Vec::new(),
        summary: Vec::new(),
        summary_sections: Vec::new(),
        parameters: Parameter::all(plant),
        controller,
    };

    progress("time response");
    let mut runs = Vec::new();
    let mut specs = vec![("passive".to_string(), ControllerSpec::passive())];
    if let Some(c) = options.controller {
        let name = plant.law(&c)?.0.name();
        // A passive "controller" is the passive run itself.
        if name != "passive" {
            specs.push((name.to_string(), c));
        }
    }
    let mut road_text = String::new();
    for (label, spec) in &specs {
        let run = plant.simulate(options.road.clone(), *spec, options.options)?;
        road_text = run.road().to_string();
        let outcome = run.into_outcome();
        runs.push(Labelled {
            label: label.clone(),
            metrics: outcome.metrics,
            trajectory: outcome.trajectory,
        });
    }
    time_response(&mut study, model, &runs, &road_text);
    criteria(&mut study, model, &runs);

    progress("transmissibility");
    transmissibility(&mut study, plant, &options.frequency_hz)?;

    progress("modes");
    modes::modes(&mut study, plant)?;
    mode_shapes(&mut study, plant)?;

    progress("ISO 2631");
    comfort(&mut study, plant, options, &specs)?;

    if let Some(c) = options.controller
        && !options.gains.is_empty()
    {
        progress("gain study");
        gain_study(&mut study, plant, options, c)?;
    }
    Ok(study)
}

/// The roles the model declares, in one sentence.
fn roles_line(model: &Model) -> String {
    let names = |v: Vec<String>| v.join(", ");
    let mut parts = Vec::new();
    if !model.roles.tyres.is_empty() {
        parts.push(format!(
            "tyres {}",
            names(
                model
                    .roles
                    .tyres
                    .iter()
                    .map(|&e| model.elements[e].name.clone())
                    .collect()
            )
        ));
    }
    if !model.roles.travel.is_empty() {
        parts.push(format!(
            "travel limits {}",
            names(
                model
                    .roles
                    .travel
                    .iter()
                    .map(|t| format!("{} +-{} mm", t.name, 1e3 * t.limit))
                    .collect()
            )
        ));
    }
    if !model.roles.comfort.is_empty() {
        parts.push(format!(
            "comfort points {}",
            model.comfort_points().join(", ")
        ));
    }
    if !model.roles.suspension.is_empty() {
        parts.push(format!(
            "suspension {}",
            names(
                model
                    .roles
                    .suspension
                    .iter()
                    .map(|&a| model.actuators[a].name.clone())
                    .collect()
            )
        ));
    }
    if parts.is_empty() {
        "No roles declared.".into()
    } else {
        format!("Roles: {}.", parts.join("; "))
    }
}

/// An output's unit as shown, and the factor from SI to it.
fn output_unit(model: &Model, o: usize) -> (&'static str, f64) {
    let rotation = |p: &crate::model::Place| {
        matches!(p.kinematics.dofs.as_slice(), [(j, _)] if p.kinematics.road.is_none()
            && model.dofs[*j].kind != DofKind::Heave && p.name == model.dofs[*j].name)
    };
    match &model.outputs[o].measure {
        Measure::Displacement(p) if rotation(p) => ("mrad", 1e3),
        Measure::Displacement(_) | Measure::Deflection(..) => ("mm", 1e3),
        Measure::Velocity(p) if rotation(p) => ("rad/s", 1.0),
        Measure::Velocity(_) => ("m/s", 1.0),
        Measure::Acceleration(p) if rotation(p) => ("rad/s^2", 1.0),
        Measure::Acceleration(_) => ("m/s^2", 1.0),
        Measure::ElementForce(_) | Measure::ActuatorForce(_) => ("N", 1.0),
    }
}

/// Every DOF's displacement and every declared output over time, one figure each, and a table of
/// their peaks and RMS.
fn time_response(study: &mut Study, model: &Model, runs: &[Labelled], road: &str) {
    study.push_heading("Time response to the road");
    study.push_paragraph(format!(
        "Road: {road}. Every DOF's displacement and every declared output over time ({}).",
        runs.iter()
            .map(|r| r.label.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let labelled: Vec<(&str, &Trajectory)> = runs
        .iter()
        .map(|r| (r.label.as_str(), &r.trajectory))
        .collect();
    for d in &model.dofs {
        let figure = displacement_figure(
            &labelled,
            &d.name,
            d.kind,
            format!("time_{}", d.name),
            format!("Displacement of {} over time.", d.name),
            format!("{}: displacement", d.name),
        );
        study.blocks.push(figure.into());
    }
    for o in model.dof_count()..model.outputs.len() {
        let name = &model.outputs[o].name;
        let (unit, scale) = output_unit(model, o);
        let mut figure = Figure::over_time(
            format!("time_{name}"),
            format!(
                "{name} over time{}.",
                model.outputs[o]
                    .description
                    .as_ref()
                    .map_or(String::new(), |d| format!(" ({d})"))
            ),
            name.clone(),
            format!("{name} [{unit}]"),
        );
        for r in runs {
            let points: Vec<(f64, f64)> = r
                .trajectory
                .times
                .iter()
                .zip(r.trajectory.output(o))
                .step_by(PLOT_EVERY)
                .map(|(t, v)| (*t, v * scale))
                .collect();
            if figure.data.x.is_empty() {
                figure.data.x = points.iter().map(|p| p.0).collect();
            }
            figure.data.columns.push((
                format!("{name}_{}_{}", r.label, unit.replace(['/', '^'], "")),
                points.iter().map(|p| p.1).collect(),
            ));
            figure.series.push(Series {
                label: r.label.clone(),
                points,
            });
        }
        study.blocks.push(figure.into());
    }
    let mut rows = Vec::new();
    for o in 0..model.outputs.len() {
        let (unit, scale) = output_unit(model, o);
        for r in runs {
            if let Some(m) = r.metrics.metrics.get(&model.outputs[o].name) {
                rows.push(vec![
                    model.outputs[o].name.clone(),
                    r.label.clone(),
                    format!("{:.4}", m.peak * scale),
                    format!("{:.4}", m.rms * scale),
                    unit.to_string(),
                ]);
            }
        }
    }
    study.push_table(
        "time_metrics",
        &["output", "controller", "peak", "rms", "unit"],
        rows,
    );
    if let Some(first) = model.dofs.first()
        && let Some(m) = runs[0].metrics.metrics.get(&first.name)
    {
        study.push_summary(
            format!("{} peak (passive)", first.name),
            format!("{:.3} mm", 1e3 * m.peak),
        );
    }
}

/// The criteria of the declared roles: each travel limit, and the road holding of each tyre.
fn criteria(study: &mut Study, model: &Model, runs: &[Labelled]) {
    if !model.roles.travel.is_empty() {
        study.push_heading("Travel limits");
        study.push_paragraph(
            "Each deflection declared `role travel` against its own limit over the road event.",
        );
        let mut rows = Vec::new();
        for r in runs {
            if let Some(d) = &r.metrics.suspension_deflection {
                rows.push(vec![
                    r.label.clone(),
                    d.measured.join(", "),
                    format!("{:.3}", 1e3 * d.min),
                    format!("{:.3}", 1e3 * d.max),
                    format!("{}", 1e3 * d.limit),
                    verdict(d.within_limit).into(),
                ]);
            }
        }
        if let Some(d) = &runs[0].metrics.suspension_deflection {
            study.push_summary(
                "travel (passive)",
                format!(
                    "peak {:.2} mm, limit +-{} mm: {}",
                    1e3 * d.peak,
                    1e3 * d.limit,
                    verdict(d.within_limit)
                ),
            );
        }
        study.push_table(
            "criteria_travel",
            &[
                "controller",
                "deflection",
                "min [mm]",
                "max [mm]",
                "limit [mm]",
                "verdict",
            ],
            rows,
        );
    }
    if !model.roles.tyres.is_empty() {
        study.push_heading("Road holding");
        study.push_paragraph(
            "The dynamic load of each tyre (`role tyre`) against its static load under gravity; the tyre \
             would leave the road where their sum falls below zero.",
        );
        let mut rows = Vec::new();
        for r in runs {
            for (tyre, t) in &r.metrics.tyre_load.0 {
                rows.push(vec![
                    tyre.clone(),
                    r.label.clone(),
                    format!("{:.1}", t.static_load),
                    format!("{:.1}", t.max_dynamic_load),
                    format!("{:.3}", t.max_load_ratio),
                    if t.leaves_road { "yes" } else { "no" }.into(),
                ]);
            }
        }
        for (tyre, t) in &runs[0].metrics.tyre_load.0 {
            study.push_summary(
                format!("tyre {tyre} load ratio (passive)"),
                format!(
                    "{:.3}{}",
                    t.max_load_ratio,
                    if t.leaves_road {
                        ", leaves the road"
                    } else {
                        ""
                    }
                ),
            );
        }
        study.push_table(
            "criteria_road_holding",
            &[
                "tyre",
                "controller",
                "static load [N]",
                "max dynamic load [N]",
                "max load ratio",
                "leaves the road",
            ],
            rows,
        );
    }
}

fn verdict(within: bool) -> &'static str {
    if within { "within" } else { "EXCEEDED" }
}

/// |output / road| of every output to the first road channel, one figure each, with the peaks.
fn transmissibility<R: Registry>(
    study: &mut Study,
    plant: &Plant<R>,
    frequency_hz: &[f64],
) -> Result<()> {
    let model = plant.model();
    let Some(road) = model.roads.first() else {
        return Ok(());
    };
    study.push_heading("Transmissibility");
    study.push_paragraph(format!(
        "The linear response of every output to a unit displacement of road `{}` (actuator forces zero), \
         {} log-spaced frequencies from {} to {} Hz.",
        road.name,
        frequency_hz.len(),
        frequency_hz.first().copied().unwrap_or(0.0),
        frequency_hz.last().copied().unwrap_or(0.0),
    ));
    let response = plant.frequency_response(&road.name, frequency_hz)?;
    let mut rows = Vec::new();
    for (o, name) in response.outputs.iter().enumerate() {
        let magnitude: Vec<f64> = response.values[o].iter().map(|c| c.norm()).collect();
        let unit = match model.output_index(name) {
            Some(i) => match output_unit(model, i).0 {
                "mm" => "m/m".to_string(),
                u => format!("{}/m", u.replace("mrad", "rad")),
            },
            None => "1/m".into(),
        };
        let points: Vec<(f64, f64)> = frequency_hz.iter().copied().zip(magnitude).collect();
        if let Some(&(f, peak)) = points.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
            rows.push(vec![
                name.clone(),
                format!("{peak:.4}"),
                format!("{f:.3}"),
                unit.clone(),
            ]);
        }
        study.blocks.push(
            Figure {
                stem: format!("transmissibility_{name}"),
                caption: format!("|{name} / {}| over frequency.", road.name),
                title: format!("{name} / {}", road.name),
                x_label: "frequency [Hz]".into(),
                y_label: format!("|{name} / {}| [{unit}]", road.name),
                log_x: true,
                data: Columns {
                    x_name: "frequency_hz".into(),
                    x: frequency_hz.to_vec(),
                    columns: vec![(
                        format!("{name}_magnitude"),
                        points.iter().map(|p| p.1).collect(),
                    )],
                },
                series: vec![Series {
                    label: name.clone(),
                    points,
                }],
            }
            .into(),
        );
    }
    study.push_table(
        "transmissibility_peaks",
        &["output", "peak", "at [Hz]", "unit"],
        rows,
    );
    Ok(())
}

/// Each oscillating mode's shape over the DOFs: magnitude relative to the largest, signed by phase.
fn mode_shapes<R: Registry>(study: &mut Study, plant: &Plant<R>) -> Result<()> {
    let model = plant.model();
    let modes = plant.modes()?;
    let mut header = vec!["natural frequency [Hz]".to_string()];
    header.extend(model.dofs.iter().map(|d| d.name.clone()));
    let rows = modes
        .modes
        .iter()
        .map(|m| {
            let largest = m.shape.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let reference = m.shape.get(m.dominant_index).copied().unwrap_or_default();
            let mut row = vec![format!("{:.3}", m.frequency_hz)];
            row.extend(m.shape.iter().take(model.dof_count()).map(|c| {
                // In phase with the dominant DOF: +, in opposition: -.
                let sign = if (c * reference.conj()).re >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                let v = if largest > 0.0 {
                    c.norm() / largest
                } else {
                    0.0
                };
                format!("{:+.3}", sign * v)
            }));
            row
        })
        .collect();
    study.push_paragraph(
        "Mode shapes: each DOF's amplitude relative to the largest, + in phase with the dominant DOF, \
         - in opposition.",
    );
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    study.push_table("mode_shapes", &header, rows);
    Ok(())
}

/// ISO 2631-1 (Wk) at every declared comfort point, on the road event, for each controller.
fn comfort<R: Registry>(
    study: &mut Study,
    plant: &Plant<R>,
    options: &ModelStudyOptions,
    specs: &[(String, ControllerSpec)],
) -> Result<()> {
    let model = plant.model();
    if model.roles.comfort.is_empty() {
        return Ok(());
    }
    study.push_heading("ISO 2631-1 at the comfort points");
    study.push_paragraph(
        "The Wk-weighted vertical acceleration at each `role comfort` point over the road event: a_w, the \
         crest factor, the vibration dose value and the comfort reaction of ISO 2631-1 Annex C.",
    );
    let mut rows = Vec::new();
    for point in model.comfort_points() {
        for (label, spec) in specs {
            let run = plant.clone().comfort_at(point)?.simulate_summary(
                options.road.clone(),
                *spec,
                options.options,
            )?;
            if let Some(c) = &run.metrics().iso2631 {
                let e = &c.evaluation;
                rows.push(vec![
                    c.location.clone(),
                    label.clone(),
                    format!("{:.4}", e.a_w),
                    format!("{:.2}", e.crest_factor),
                    format!("{:.4}", e.vdv),
                    e.category.clone(),
                ]);
                if label == "passive" {
                    study.push_summary(
                        format!("{point} a_w (passive)"),
                        format!("{:.4} m/s^2 ({})", e.a_w, e.category),
                    );
                }
            }
        }
    }
    study.push_table(
        "iso2631",
        &[
            "comfort point",
            "controller",
            "a_w [m/s^2]",
            "crest factor",
            "VDV [m/s^1.75]",
            "comfort",
        ],
        rows,
    );
    Ok(())
}

/// The controller at each of the study's gains: the first comfort point's a_w, the travel peak, each
/// tyre's load ratio and the largest actuator force.
fn gain_study<R: Registry>(
    study: &mut Study,
    plant: &Plant<R>,
    options: &ModelStudyOptions,
    controller: ControllerSpec,
) -> Result<()> {
    let model = plant.model();
    let groundhook = controller.kind == Some(ControllerKind::Groundhook);
    study.push_heading("Controller gain study");
    study.push_paragraph(format!(
        "The {} at each gain ({} gain), on the road event.",
        plant.law(&controller)?.0.name(),
        if groundhook { "groundhook" } else { "skyhook" }
    ));
    let mut header = vec!["gain [Ns/m]".to_string()];
    if let Some(p) = model.comfort_points().first() {
        header.push(format!("{p} a_w [m/s^2]"));
    }
    if !model.roles.travel.is_empty() {
        header.push("travel peak [mm]".into());
    }
    for &t in &model.roles.tyres {
        header.push(format!("{} max load ratio", model.elements[t].name));
    }
    header.push("max force [N]".into());
    let mut rows = Vec::new();
    for &gain in &options.gains {
        let spec = if groundhook {
            ControllerSpec {
                cgnd: Some(gain),
                ..controller
            }
        } else {
            ControllerSpec {
                csky: Some(gain),
                ..controller
            }
        };
        let run = plant.simulate_summary(options.road.clone(), spec, options.options)?;
        let m = run.metrics();
        let mut row = vec![format!("{gain}")];
        if !model.roles.comfort.is_empty() {
            row.push(
                m.iso2631
                    .as_ref()
                    .map_or("-".into(), |c| format!("{:.4}", c.evaluation.a_w)),
            );
        }
        if !model.roles.travel.is_empty() {
            row.push(
                m.suspension_deflection
                    .as_ref()
                    .map_or("-".into(), |d| format!("{:.3}", 1e3 * d.peak)),
            );
        }
        for (_, t) in &m.tyre_load.0 {
            row.push(format!("{:.3}", t.max_load_ratio));
        }
        row.push(format!("{:.1}", m.max_force));
        rows.push(row);
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    study.push_table("gain_study", &header, rows);
    Ok(())
}
