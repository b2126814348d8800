//! The figures of each command, built from the library's results: a time run's signals
//! (`sim --plot`), a Bode plot of a frequency study (`freq --plot`), the mode shapes (`modes --plot`)
//! and the report's figures.

use super::{Axis, Content, Figure, Mark, Panel, Scale, Series, Style};
use qov::Model;
use qov::core::freq::criteria::{self, Band};
use qov::core::freq::modal::Modes;
use qov::core::freq::study::{ResponseMethod, StudyResult, unit_of};
use qov::core::model::DofKind;
use qov::core::study::report;
use qov::core::time::simulate::Trajectory;
use std::borrow::Cow;

/// Panels per row for `n` panels: one column for up to three, else two.
fn columns_for(n: usize) -> usize {
    if n <= 3 { 1 } else { 2 }
}

/// "`x`, did you mean `y`? ...": a name that is not among `known`, with the names there are.
fn unknown(flag: &str, what: &str, name: &str, known: &[&str]) -> String {
    let hint = qov::did_you_mean(name, known.iter().copied())
        .map(|h| format!(" ({h})"))
        .unwrap_or_default();
    format!(
        "{flag}: `{name}` is not {what}{hint}; the names are {}",
        known.join(", ")
    )
}

/// A signal of a time run to plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// A DOF's displacement (index into the model's DOFs).
    Dof(usize),
    /// A model output (index into the model's outputs).
    Output(usize),
}

/// The signals `names` name (model outputs or DOFs, comma lists allowed); none: every DOF's displacement.
pub fn signals(model: &Model, names: &[String]) -> Result<Vec<Signal>, String> {
    if names.is_empty() {
        return Ok((0..model.dofs.len()).map(Signal::Dof).collect());
    }
    let mut out = Vec::new();
    for name in names.iter().flat_map(|n| n.split(',')).map(str::trim) {
        let signal = if let Some(j) = model.outputs.iter().position(|o| o.name == name) {
            Signal::Output(j)
        } else if let Some(j) = model.dof_index(name) {
            Signal::Dof(j)
        } else {
            let mut known: Vec<&str> = model.outputs.iter().map(|o| o.name.as_str()).collect();
            for d in &model.dofs {
                if !known.contains(&d.name.as_str()) {
                    known.push(&d.name);
                }
            }
            return Err(unknown(
                "--plot-outputs",
                &format!("an output or a DOF of `{}`", model.name),
                name,
                &known,
            ));
        };
        if !out.contains(&signal) {
            out.push(signal);
        }
    }
    Ok(out)
}

/// A signal's name, title and unit.
fn describe_signal(model: &Model, signal: Signal) -> (String, String, String) {
    match signal {
        Signal::Dof(j) => {
            let d = &model.dofs[j];
            let unit = match d.kind {
                DofKind::Heave => "m",
                DofKind::Pitch | DofKind::Roll => "rad",
            };
            let body = &model.bodies[d.body].name;
            (d.name.clone(), format!("{} ({body})", d.name), unit.into())
        }
        Signal::Output(j) => {
            let o = &model.outputs[j];
            let title = match &o.description {
                Some(text) => format!("{} ({text})", o.name),
                None => o.name.clone(),
            };
            (o.name.clone(), title, unit_of(model, &o.measure))
        }
    }
}

/// The (time, value) points of a signal.
fn signal_points(t: &Trajectory, model: &Model, signal: Signal) -> Vec<(f64, f64)> {
    let values: Vec<f64> = match signal {
        Signal::Dof(j) => t.state(2 * j).collect(),
        Signal::Output(j) => {
            let name = &model.outputs[j].name;
            match t.output_names.iter().position(|n| n == name) {
                Some(k) => t.output(k).collect(),
                None => Vec::new(),
            }
        }
    };
    t.times.iter().copied().zip(values).collect()
}

/// A time run's signals, one panel each: each run of `runs` (label, trajectory) a curve.
pub fn time_series(
    title: String,
    model: &Model,
    signals: &[Signal],
    runs: &[(String, &Trajectory)],
) -> Figure<'static> {
    let panels = signals
        .iter()
        .map(|&signal| {
            let (name, panel_title, unit) = describe_signal(model, signal);
            Panel {
                title: panel_title,
                x: Axis::linear("time [s]"),
                y: Axis::linear(format!("{name} [{unit}]")),
                content: Content::Lines(
                    runs.iter()
                        .enumerate()
                        .map(|(k, (label, t))| Series {
                            label: label.clone(),
                            points: Cow::Owned(signal_points(t, model, signal)),
                            style: Style::Cycle(k),
                        })
                        .collect(),
                ),
                marks: Vec::new(),
            }
        })
        .collect::<Vec<_>>();
    Figure {
        title,
        columns: columns_for(panels.len()),
        panels,
    }
}

/// The outputs of a frequency study that `names` name (comma lists allowed); none: all of them.
pub fn study_outputs(study: &StudyResult, names: &[String]) -> Result<Vec<usize>, String> {
    let outputs = &study.first().table.outputs;
    if names.is_empty() {
        return Ok((0..outputs.len()).collect());
    }
    let mut out = Vec::new();
    for name in names.iter().flat_map(|n| n.split(',')).map(str::trim) {
        let Some(j) = outputs.iter().position(|o| o == name) else {
            let known: Vec<&str> = outputs.iter().map(String::as_str).collect();
            return Err(unknown(
                "--plot-outputs",
                &format!("an output of the frequency response of `{}`", study.model),
                name,
                &known,
            ));
        };
        if !out.contains(&j) {
            out.push(j);
        }
    }
    Ok(out)
}

/// A phase in degrees made continuous: jumps of more than 180 degrees between neighbours undone.
fn unwrap_degrees(phase: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(phase.len());
    let mut offset = 0.0;
    let mut previous: Option<f64> = None;
    for &p in phase {
        if let (Some(q), true) = (previous, p.is_finite()) {
            let d = p + offset - q;
            offset -= 360.0 * (d / 360.0).round();
        }
        let v = p + offset;
        if v.is_finite() {
            previous = Some(v);
        }
        out.push(v);
    }
    out
}

/// The Bode plot of a frequency study: per output a magnitude panel (linear, or in dB with `db`) over
/// a phase panel, each controller a curve; a peak at an end of the frequency range is marked.
pub fn bode(study: &StudyResult, outputs: &[usize], db: bool) -> Figure<'static> {
    let first = &study.first().table;
    let f = &first.frequency_hz;
    let (lo, hi) = f
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let log = lo > 0.0 && hi / lo >= 5.0;
    let x_axis = || Axis {
        label: "frequency [Hz]".into(),
        scale: if log { Scale::Log } else { Scale::Linear },
        range: None,
    };
    let has_phase = study.responses.iter().any(|r| r.table.phase_deg.is_some());
    let label = |r: &qov::core::freq::study::ControllerResponse| match r.method {
        ResponseMethod::Linear => format!("{} (linear)", r.name),
        ResponseMethod::SineSweep => format!("{} (sine sweep)", r.name),
    };
    let everything = Band::new(f64::NEG_INFINITY, f64::INFINITY);
    let peaks: Vec<_> = study
        .responses
        .iter()
        .map(|r| criteria::output_peaks(&r.table, everything))
        .collect();
    let mut magnitude_panels = Vec::new();
    let mut phase_panels = Vec::new();
    for &o in outputs {
        let name = &first.outputs[o];
        let unit = study.units.get(o).cloned().unwrap_or_default();
        let ratio = format!("{name}/{}", study.input);
        let scale = |m: f64| if db { 20.0 * m.log10() } else { m };
        let mut series = Vec::new();
        let mut marks = Vec::new();
        for (k, (r, p)) in study.responses.iter().zip(&peaks).enumerate() {
            let Some(mag) = r.table.magnitude.get(o) else {
                continue;
            };
            series.push(Series {
                label: label(r),
                points: Cow::Owned(
                    r.table
                        .frequency_hz
                        .iter()
                        .zip(mag)
                        .map(|(f, m)| (*f, scale(*m)))
                        .collect(),
                ),
                style: Style::Cycle(k),
            });
            if let Some(peak) = p.iter().find(|q| &q.output == name)
                && peak.peak.at_band_edge
            {
                marks.push(Mark {
                    at: (peak.peak.frequency_hz, scale(peak.peak.value)),
                    style: Style::Cycle(k),
                    label: "peak at range end".into(),
                });
            }
        }
        let y_label = if db {
            format!("|{ratio}| [dB re 1 {unit}]")
        } else {
            format!("|{ratio}| [{unit}]")
        };
        magnitude_panels.push(Panel {
            title: format!("|{ratio}|"),
            x: x_axis(),
            y: Axis::linear(y_label),
            content: Content::Lines(series),
            marks,
        });
        if has_phase {
            let series = study
                .responses
                .iter()
                .enumerate()
                .filter_map(|(k, r)| {
                    let phase = r.table.phase_deg.as_ref()?.get(o)?;
                    Some(Series {
                        label: label(r),
                        points: Cow::Owned(
                            r.table
                                .frequency_hz
                                .iter()
                                .copied()
                                .zip(unwrap_degrees(phase))
                                .collect(),
                        ),
                        style: Style::Cycle(k),
                    })
                })
                .collect();
            phase_panels.push(Panel {
                title: format!("phase of {ratio}"),
                x: x_axis(),
                y: Axis::linear("phase [deg]"),
                content: Content::Lines(series),
                marks: Vec::new(),
            });
        }
    }
    // Two outputs side by side, each magnitude above its phase; one output: one column.
    let columns = if outputs.len() > 1 { 2 } else { 1 };
    let mut panels = Vec::new();
    let mut mags = magnitude_panels.into_iter();
    let mut phases = phase_panels.into_iter();
    loop {
        let row: Vec<Panel<'static>> = mags.by_ref().take(columns).collect();
        if row.is_empty() {
            break;
        }
        let n = row.len();
        panels.extend(row);
        panels.extend((n..columns).map(|_| Panel::blank()));
        if has_phase {
            let row: Vec<Panel<'static>> = phases.by_ref().take(columns).collect();
            let n = row.len();
            panels.extend(row);
            panels.extend((n..columns).map(|_| Panel::blank()));
        }
    }
    let what = if db { "magnitude in dB" } else { "magnitude" };
    Figure {
        title: format!(
            "{}: frequency response to {} ({what} and phase)",
            study.model, study.input
        ),
        columns,
        panels,
    }
}

impl Panel<'static> {
    /// An empty cell of the grid (drawn as nothing).
    pub fn blank() -> Self {
        Panel {
            title: String::new(),
            x: Axis::linear(""),
            y: Axis::linear(""),
            content: Content::Lines(Vec::new()),
            marks: Vec::new(),
        }
    }
}

impl Panel<'_> {
    /// Whether the panel is a blank cell.
    pub fn is_blank(&self) -> bool {
        matches!(&self.content, Content::Lines(s) if s.is_empty())
            && self.title.is_empty()
            && self.y.label.is_empty()
    }
}

/// The mode shapes: one bar chart per mode, a bar per DOF (its amplitude against the dominant DOF's,
/// negative in opposition), the natural frequency and damping ratio in each title; then the
/// overdamped modes with their time constants.
pub fn modes(model: &str, modes: &Modes) -> Figure<'static> {
    let y = || Axis {
        label: "relative amplitude [-]".into(),
        scale: Scale::Linear,
        range: Some((-1.1, 1.1)),
    };
    let mut panels: Vec<Panel<'static>> = modes
        .modes
        .iter()
        .enumerate()
        .map(|(i, m)| Panel {
            title: format!(
                "mode {}: {:.3} Hz, \u{3b6} = {:.3} ({})",
                i + 1,
                m.frequency_hz,
                m.damping_ratio,
                m.dominant
            ),
            x: Axis::linear("DOF"),
            y: y(),
            content: Content::Bars(
                modes
                    .dofs
                    .iter()
                    .zip(&m.shape)
                    .map(|(d, z)| {
                        let sign = if z.arg().abs() > std::f64::consts::FRAC_PI_2 {
                            -1.0
                        } else {
                            1.0
                        };
                        (d.clone(), sign * z.norm())
                    })
                    .collect(),
            ),
            marks: Vec::new(),
        })
        .collect();
    for (i, m) in modes.overdamped.iter().enumerate() {
        let tau = m
            .time_constant_s
            .map_or_else(|| "no decay".to_string(), |t| format!("\u{3c4} = {t:.4} s"));
        panels.push(Panel {
            title: format!("overdamped {}: {tau} ({})", i + 1, m.dominant),
            x: Axis::linear("DOF"),
            y: y(),
            content: Content::Bars(
                modes
                    .dofs
                    .iter()
                    .cloned()
                    .zip(m.shape.iter().copied())
                    .collect(),
            ),
            marks: Vec::new(),
        });
    }
    let columns = match panels.len() {
        0 | 1 => 1,
        2..=8 => 2,
        _ => 3,
    };
    Figure {
        title: format!("{model}: mode shapes (displacements, dominant DOF = 1)"),
        columns,
        panels,
    }
}

/// Series of a report figure from five on are drawn as small multiples: one panel per curve, the
/// others in grey behind it, all on the same y range.
const SMALL_MULTIPLES_FROM: usize = 5;

/// A figure of the report, borrowing its curves.
pub fn report(f: &report::Figure) -> Figure<'_> {
    let x = || Axis {
        label: f.x_label.clone(),
        scale: if f.log_x { Scale::Log } else { Scale::Linear },
        range: None,
    };
    let series = |highlight: Option<usize>| -> Vec<Series<'_>> {
        f.series
            .iter()
            .enumerate()
            .map(|(i, s)| Series {
                label: match highlight {
                    Some(h) if h != i => String::new(),
                    _ => s.label.clone(),
                },
                points: Cow::Borrowed(s.points.as_slice()),
                style: match highlight {
                    Some(h) if h != i => Style::Context,
                    _ => Style::Cycle(i),
                },
            })
            .collect()
    };
    if f.series.len() < SMALL_MULTIPLES_FROM {
        return Figure {
            title: f.title.clone(),
            columns: 1,
            panels: vec![Panel {
                title: String::new(),
                x: x(),
                y: Axis::linear(f.y_label.clone()),
                content: Content::Lines(series(None)),
                marks: Vec::new(),
            }],
        };
    }
    let ys = f
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite());
    let range = ys.fold(None, |acc: Option<(f64, f64)>, v| {
        Some(acc.map_or((v, v), |(a, b)| (a.min(v), b.max(v))))
    });
    let range = range.map(|(a, b)| {
        let pad = 0.05 * (b - a).max(1e-12);
        (a - pad, b + pad)
    });
    Figure {
        title: f.title.clone(),
        columns: 2,
        panels: (0..f.series.len())
            .map(|i| Panel {
                title: f.series[i].label.clone(),
                x: x(),
                y: Axis {
                    label: f.y_label.clone(),
                    scale: Scale::Linear,
                    range,
                },
                content: Content::Lines(series(Some(i))),
                marks: Vec::new(),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_unwrapped() {
        let p = unwrap_degrees(&[-170.0, -179.0, 175.0, 160.0, f64::NAN, 150.0]);
        assert_eq!(p[..4], [-170.0, -179.0, -185.0, -200.0]);
        assert!(p[4].is_nan());
        assert_eq!(p[5], -210.0);
    }
}
