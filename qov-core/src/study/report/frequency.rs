//! The frequency-domain section: transmissibility of every mass and of the suspension deflection, passive
//! from the exact linear response and skyhook from the controller-in-the-loop sine sweep (the paper's
//! Figure 4), the section 3.3 criteria on those curves, and the peak of each curve.

use super::{
    Block, Columns, Data, Figure, SWEEP_FROM, SWEEP_POINTS, SWEEP_TO, Series, Study, percent,
    skyhook, ys,
};
use crate::freq::frequency::{FrequencyResponse, LinearResponse, Spacing, grid};
use crate::freq::sine_sweep::{self, SweepOptions, SweepResult};
use crate::model::Model;
use crate::plant::Plant;
use crate::plant::error::{Error, Result};
use crate::system::engine::{Registry, Visitor};
use crate::system::state_space::StateSpace;
use crate::time::control::{Law, Limits, Suspension};

/// Number of log-spaced frequencies of the passive (linear) curves.
const LINEAR_POINTS: usize = 400;

/// The places of the model the summary and the comfort section single out.
pub(super) struct Places {
    /// The passenger's head DOF, where the model has a body named `head`.
    pub(super) head: Option<String>,
}

/// Both responses on their frequency grids.
struct Curves {
    input_name: String,
    frequencies: Vec<f64>,
    linear: FrequencyResponse,
    sweep_frequencies: Vec<f64>,
    sweep: SweepResult,
}

/// The controller-in-the-loop sine sweep with `law` (default limits and sweep options) on the plant's engine.
fn sine_sweep<R: Registry>(plant: &Plant<R>, law: Law, frequencies: &[f64]) -> Result<SweepResult> {
    let model = plant.model();
    let values = plant.parameters().values();
    let controller = Suspension::new(model, values, law, Limits::default())?;
    let delays = sine_sweep::road_delays(model, values)?;
    let options = SweepOptions::default();
    struct Sweep<'a>(&'a [f64], &'a Suspension, &'a [f64], &'a SweepOptions);
    impl Visitor for Sweep<'_> {
        type Output = Result<SweepResult, sine_sweep::SweepError>;
        fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
            sine_sweep::run(system, self.0, self.1, self.2, self.3, None)
        }
    }
    let (result, _) = plant.on_engine(Sweep(&delays, &controller, frequencies, &options))?;
    Ok(result?)
}

/// The outputs shown: every DOF, then the suspension deflections (not the tyres').
fn shown_outputs(model: &Model) -> Vec<String> {
    let mut names: Vec<String> = model.dofs.iter().map(|d| d.name.clone()).collect();
    names.extend(
        model
            .outputs
            .iter()
            .map(|o| o.name.clone())
            .filter(|n| n.contains("deflection") && !n.contains("tyre")),
    );
    names
}

/// What a peak cell says when the peak sits at the first or last frequency of its band: the curve still
/// rises there and the true maximum may lie outside (as `qov freq` marks it).
pub const BAND_EDGE: &str = "(band edge)";

/// The largest point of a curve (the first of equals), `(0, 0)` for none above zero, and whether it is
/// the curve's first or last point.
fn peak(v: &[(f64, f64)]) -> ((f64, f64), bool) {
    let mut best: Option<usize> = None;
    for (i, p) in v.iter().enumerate() {
        if p.1 > best.map_or(0.0, |b| v[b].1) {
            best = Some(i);
        }
    }
    match best {
        Some(i) => (v[i], i == 0 || i + 1 == v.len()),
        None => ((0.0, 0.0), false),
    }
}

/// ` (band edge)` when `edge`, else nothing.
fn edge_mark(edge: bool) -> String {
    if edge {
        format!(" {BAND_EDGE}")
    } else {
        String::new()
    }
}

/// The transmissibility figures and their peaks, the criteria, and the peaks table; `sprung_name` is
/// the chassis DOF.
pub(super) fn transmissibility<R: Registry>(
    study: &mut Study,
    plant: &Plant<R>,
    csky: f64,
    sprung_name: &str,
) -> Result<Places> {
    let model = plant.model();
    study.push_heading(
        "Transmissibility of every mass and of the suspension deflection (paper Figure 4)",
    );
    let numeric = plant.numeric();
    let frequencies = grid(0.1, 20.0, LINEAR_POINTS, Spacing::Log)?;
    let response = LinearResponse::new(&numeric)?;
    let input_name = numeric
        .roads
        .first()
        .cloned()
        .ok_or_else(|| Error::NoRoadInput {
            model: model.name.clone(),
        })?;
    let input = response.input(&input_name)?;
    let linear = response.sweep(input, &frequencies)?;
    study.push_paragraph(format!(
        "Passive: the exact linear response |z/{input_name}| on 400 log-spaced frequencies from 0.1 to 20 Hz. \
         Skyhook ({csky} Ns/m): the paper's method, a controller-in-the-loop sine sweep (zr = 0.015 sin(wt), run \
         until the response is periodic, amplitude ratio = half peak-to-peak / 0.015) at {SWEEP_POINTS} \
         log-spaced frequencies from {SWEEP_FROM} to {SWEEP_TO} Hz (the sweep with the passive controller agrees \
         with the linear curve within 1 %, a tested property)."
    ));
    let sweep_frequencies = grid(SWEEP_FROM, SWEEP_TO, SWEEP_POINTS, Spacing::Log)?;
    let sweep = sine_sweep(plant, skyhook(csky), &sweep_frequencies)?;
    if !sweep.all_converged() {
        study.push_paragraph(format!(
            "Note: the skyhook sweep did not become periodic within its time limit at {:?} Hz; those points are \
             the last period's amplitude.",
            sweep.not_converged()
        ));
    }
    let curves = Curves {
        input_name,
        frequencies,
        linear,
        sweep_frequencies,
        sweep,
    };
    let mut peaks = Vec::new();
    for name in shown_outputs(model) {
        if let Some(row) = output_figure(study, &curves, &name, csky) {
            peaks.push(row);
        }
    }
    let places = places(model);
    criteria(study, &curves, sprung_name, &places);
    peaks_table(study, peaks, sprung_name, &places);
    Ok(Places { head: places.head })
}

/// The figure of output `name` with its sweep data beside it; its peaks row when the passive curve is
/// above zero somewhere.
fn output_figure(study: &mut Study, c: &Curves, name: &str, csky: f64) -> Option<Vec<String>> {
    let values = c.linear.output(name).ok()?;
    let input_name = &c.input_name;
    let mag: Vec<(f64, f64)> = c
        .frequencies
        .iter()
        .zip(values)
        .map(|(f, v)| (*f, v.norm()))
        .collect();
    let sky: Vec<(f64, f64)> = c
        .sweep
        .amplitude(name)
        .map(|a| {
            c.sweep_frequencies
                .iter()
                .copied()
                .zip(a.iter().copied())
                .collect()
        })
        .unwrap_or_default();
    study.blocks.push(Block::Data(Data {
        stem: format!("transmissibility_{name}_sweep"),
        data: Columns {
            x_name: "frequency_hz".into(),
            x: c.sweep_frequencies.clone(),
            columns: vec![(format!("{name}_skyhook_sweep"), ys(&sky))],
        },
    }));
    let ((pf, pv), passive_edge) = peak(&mag);
    let ((sf, sv), sky_edge) = peak(&sky);
    let figure = Figure {
        stem: format!("transmissibility_{name}"),
        caption: format!(
            "Transmissibility |{name}/{input_name}|, passive and skyhook (sine-sweep numbers in \
             transmissibility_{name}_sweep.csv)."
        ),
        title: format!("|{name}/{input_name}|"),
        x_label: "frequency [Hz]".into(),
        y_label: format!("|{name}/{input_name}| [-]"),
        log_x: true,
        data: Columns {
            x_name: "frequency_hz".into(),
            x: c.frequencies.clone(),
            columns: vec![(format!("{name}_passive"), ys(&mag))],
        },
        series: vec![
            Series {
                label: "passive (linear)".into(),
                points: mag,
            },
            Series {
                label: format!("skyhook {csky} Ns/m (sine sweep)"),
                points: sky,
            },
        ],
    };
    study.blocks.push(figure.into());
    (pv > 0.0).then(|| {
        vec![
            name.to_string(),
            format!("{pv:.3}"),
            format!("{pf:.2}"),
            format!("{sv:.3}"),
            format!("{sf:.2}"),
            percent(sv, pv),
            match (passive_edge, sky_edge) {
                (true, true) => "passive, skyhook".into(),
                (true, false) => "passive".into(),
                (false, true) => "skyhook".into(),
                (false, false) => "-".into(),
            },
        ]
    })
}

/// The DOFs and outputs the criteria and the summary name.
struct Named {
    head: Option<String>,
    wheel: Option<String>,
    deflection: Option<String>,
}

/// The head (a body named `head`), the wheel (the first actuator's lower end) and the suspension deflection.
fn places(model: &Model) -> Named {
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
    Named {
        head,
        wheel,
        deflection,
    }
}

/// A peak over a band of samples.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BandPeak {
    /// Where, Hz (NaN when no sample in the band is above zero).
    frequency: f64,
    /// The largest value (zero when none is above zero).
    value: f64,
    /// Whether it is the first or last sample inside the band.
    at_edge: bool,
}

/// The largest value at frequencies in `[lo, hi]` (the first of equals), its frequency, and whether it is
/// the band's first or last sample.
fn band_peak(f: &[f64], v: &[f64], lo: f64, hi: f64) -> BandPeak {
    let inside: Vec<usize> = (0..f.len().min(v.len()))
        .filter(|&i| f[i] >= lo && f[i] <= hi)
        .collect();
    let mut best: Option<usize> = None;
    for &i in &inside {
        if v[i] > best.map_or(0.0, |b| v[b]) {
            best = Some(i);
        }
    }
    match best {
        Some(i) => BandPeak {
            frequency: f[i],
            value: v[i],
            at_edge: inside.first() == Some(&i) || inside.last() == Some(&i),
        },
        None => BandPeak {
            frequency: f64::NAN,
            value: 0.0,
            at_edge: false,
        },
    }
}

/// One criterion of section 3.3: a label, the output, a band, the limit, and the scale and unit of the
/// shown values.
struct Criterion<'a> {
    label: String,
    output: Option<&'a str>,
    band: (f64, f64),
    limit: f64,
    scale: f64,
    unit: &'a str,
}

impl Criterion<'_> {
    /// The criterion's row, when the model has its output in both responses.
    fn row(&self, c: &Curves) -> Option<Vec<String>> {
        let name = self.output?;
        let p: Vec<f64> = c
            .linear
            .output(name)
            .ok()?
            .iter()
            .map(|v| v.norm())
            .collect();
        let sk = c.sweep.amplitude(name)?;
        let (lo, hi) = self.band;
        let passive = band_peak(&c.frequencies, &p, lo, hi);
        let sky = band_peak(&c.sweep_frequencies, sk, lo, hi);
        let (limit, scale) = (self.limit, self.scale);
        let verdict = |v: f64| if v * scale <= limit { "pass" } else { "fail" };
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let cell = |p: &BandPeak| {
            format!(
                "{:.3}{unit} at {:.2} Hz{}",
                p.value * scale,
                p.frequency,
                edge_mark(p.at_edge)
            )
        };
        Some(vec![
            self.label.clone(),
            cell(&passive),
            verdict(passive.value).to_string(),
            cell(&sky),
            verdict(sky.value).to_string(),
            format!("{limit}{unit}"),
            percent(sky.value, passive.value),
        ])
    }
}

/// The paper's criteria (section 3.3) from the same curves: ride comfort, road holding, suspension travel.
fn criteria(study: &mut Study, c: &Curves, sprung_name: &str, places: &Named) {
    let amplitude = SweepOptions::default().amplitude;
    let criteria = [
        Criterion {
            label: format!("ride comfort |{sprung_name}/zr|, 0-4 Hz"),
            output: Some(sprung_name),
            band: (0.0, 4.0),
            limit: 2.0,
            scale: 1.0,
            unit: "",
        },
        Criterion {
            label: "road holding |zu/zr|, 0-15 Hz".into(),
            output: places.wheel.as_deref(),
            band: (0.0, 15.0),
            limit: 2.0,
            scale: 1.0,
            unit: "",
        },
        Criterion {
            label: format!("suspension deflection for zr = {amplitude} sin(wt)"),
            output: places.deflection.as_deref(),
            band: (0.0, f64::INFINITY),
            limit: 2.5,
            scale: amplitude * 100.0,
            unit: "cm",
        },
    ];
    let rows: Vec<Vec<String>> = criteria.iter().filter_map(|k| k.row(c)).collect();
    study.push_heading("The paper's criteria (section 3.3)");
    study.push_paragraph(format!(
        "Passive from the linear response, skyhook from the sine sweep; a peak must stay at or below its limit. \
         A peak marked {BAND_EDGE} is at the first or last frequency of its band: the curve still rises there, \
         so the true maximum may lie outside the frequencies computed."
    ));
    for row in &rows {
        study.push_summary(
            row[0].clone(),
            format!(
                "passive {} ({}), skyhook {} ({})",
                row[1], row[2], row[3], row[4]
            ),
        );
    }
    let header = [
        "criterion",
        "passive",
        "passive verdict",
        "skyhook",
        "skyhook verdict",
        "limit",
        "change",
    ];
    study.push_table("criteria", &header, rows);
}

/// The peaks of every curve in a table, and those of the chassis, the wheel and the head in the summary.
fn peaks_table(study: &mut Study, peaks: Vec<Vec<String>>, sprung_name: &str, places: &Named) {
    study.push_paragraph(
        "Transmissibility peaks, passive (linear, 400 frequencies) against skyhook (sine sweep); \
         \"at band edge\" names the curves whose peak is their first or last frequency:",
    );
    let header = [
        "output",
        "passive peak",
        "at [Hz]",
        "skyhook peak",
        "at [Hz]",
        "change",
        "at band edge",
    ];
    let shown = |name: &str| {
        name == sprung_name
            || Some(name) == places.wheel.as_deref()
            || Some(name) == places.head.as_deref()
    };
    for row in peaks.iter().filter(|row| shown(&row[0])) {
        let edge = |which: &str| edge_mark(row[6].split(", ").any(|w| w == which));
        study.push_summary(
            format!("|{}/zr| peak", row[0]),
            format!(
                "passive {} at {} Hz{}, skyhook {} at {} Hz{} ({})",
                row[1],
                row[2],
                edge("passive"),
                row[3],
                row[4],
                edge("skyhook"),
                row[5]
            ),
        );
    }
    study.push_table("transmissibility_peaks", &header, peaks);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_band_peak_at_the_first_or_last_sample_inside_the_band_is_at_its_edge() {
        let f = [0.5, 1.0, 2.0, 4.0, 8.0];
        // Falling from the first sample: the peak is the band's first frequency.
        let p = band_peak(&f, &[0.9, 0.8, 0.5, 0.2, 0.1], 0.0, 4.0);
        assert_eq!((p.frequency, p.value, p.at_edge), (0.5, 0.9, true));
        // Rising to the band's last sample (4 Hz), though the curve goes on rising outside the band.
        let p = band_peak(&f, &[0.1, 0.2, 0.3, 0.4, 0.5], 0.0, 4.0);
        assert_eq!((p.frequency, p.value, p.at_edge), (4.0, 0.4, true));
        // A peak inside the band; the first of equals.
        let p = band_peak(&f, &[0.1, 0.7, 0.7, 0.2, 0.1], 0.0, 4.0);
        assert_eq!((p.frequency, p.value, p.at_edge), (1.0, 0.7, false));
        // No sample above zero in the band.
        let p = band_peak(&f, &[0.0; 5], 1.5, 3.0);
        assert!(p.frequency.is_nan() && p.value == 0.0 && !p.at_edge);
    }

    #[test]
    fn a_curve_peak_at_its_first_or_last_point_is_at_its_edge() {
        assert_eq!(peak(&[(0.5, 2.0), (1.0, 1.0)]), ((0.5, 2.0), true));
        assert_eq!(peak(&[(0.5, 1.0), (1.0, 3.0)]), ((1.0, 3.0), true));
        assert_eq!(
            peak(&[(0.5, 1.0), (1.0, 3.0), (2.0, 1.0)]),
            ((1.0, 3.0), false)
        );
        assert_eq!(peak(&[]), ((0.0, 0.0), false));
        assert_eq!(edge_mark(true), " (band edge)");
        assert_eq!(edge_mark(false), "");
    }
}
