//! The paper's performance criteria (section 3.3) evaluated from frequency responses.
//!
//! 1. Ride comfort: the peak of |z_sprung / zr| over 0-4 Hz and its frequency; below 2?
//! 2. Road holding: the peak of |z_wheel / zr| over 0-15 Hz; below 2?
//! 3. Suspension deflection: for the paper's sine input zr = A0 sin(w t), A0 = 0.015 m, the largest
//!    deflection amplitude A0 |(z_sprung - z_wheel) / zr| over the swept range (0-20 Hz); within +-2.5 cm?
//!
//! (The paper's time-domain bump criterion is the time-domain issue's.)
//!
//! **Which bodies are "sprung" and "wheel"** is read from the model, not from indices or names: every
//! actuator declared `role suspension` whose two ends both move (`actuator fd chassis -- wheel`) is a
//! [`Corner`]; its deflection limit is its travel role's (`role travel fd limit = 25 mm`), else the spec's. Its upper end (the one receiving -f) is the sprung side, its lower end the wheel side, and its
//! road is the road channel an element (the tyre) joins to the lower end's body. The displacement of each end
//! is a row over the states built from the end's kinematics (lever arms included, so a point on a pitching
//! body works); when a model output is the same linear function, the corner takes that output's name (`zsp`,
//! `zu`, `suspension_deflection`), otherwise it names the row `ACTUATOR.upper`, `ACTUATOR.lower`,
//! `ACTUATOR.deflection`, and [`Corner::rows`] gives the rows for whoever computes the response.
//!
//! The criteria are evaluated either exactly on the linear response ([`evaluate_linear`]: a fine scan of
//! each band, then golden-section refinement of the peak on the response itself, independent of any user
//! grid), or on sampled amplitude ratios ([`evaluate_sampled`]: the maximum over the samples inside each band,
//! what a simulated sine sweep gives). A [`CriteriaTable`] collects rows per controller and reports each
//! peak's percentage change against a baseline controller (passive).

use crate::freq::frequency::{
    FrequencyError, LinearResponse, OutputRow, Transmissibility, Workspace,
};
use crate::model::ParameterSet;
use crate::model::{Model, Place};
use crate::system::NumericSystem;
use nalgebra::Complex;
use serde::Serialize;
use std::f64::consts::PI;
use std::fmt::Write as _;

/// Why the criteria could not be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CriteriaError {
    /// No actuator joins two moving bodies.
    #[error(
        "model `{model}` has no suspension actuator (an `actuator` between two moving bodies declared `role suspension`), so it has no sprung and wheel side to judge"
    )]
    NoSuspension {
        /// The model's name.
        model: String,
    },
    /// The wheel side of a corner touches no road, or several.
    #[error("cannot tell which road is under actuator `{actuator}`'s lower end: {reason}")]
    Road {
        /// The actuator.
        actuator: String,
        /// Why.
        reason: String,
    },
    /// A needed output is missing from a sampled table.
    #[error("the amplitude table has no output `{output}` (needed for actuator `{actuator}`)")]
    MissingOutput {
        /// The output.
        output: String,
        /// The actuator.
        actuator: String,
    },
    /// A sampled table is for another input.
    #[error(
        "the amplitude table is the response to `{found}`, the criteria need the response to `{expected}`"
    )]
    WrongInput {
        /// The corner's road.
        expected: String,
        /// The table's input.
        found: String,
    },
    /// The table has no frequency inside a band.
    #[error("the amplitude table has no frequency in {from_hz}-{to_hz} Hz")]
    EmptyBand {
        /// Band start.
        from_hz: f64,
        /// Band end.
        to_hz: f64,
    },
    /// The response could not be computed.
    #[error(transparent)]
    Frequency(#[from] FrequencyError),
}

/// A closed frequency band, Hz.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Band {
    /// Lower end, Hz.
    pub from_hz: f64,
    /// Upper end, Hz.
    pub to_hz: f64,
}

impl Band {
    /// `from_hz..=to_hz`.
    pub const fn new(from_hz: f64, to_hz: f64) -> Self {
        Band { from_hz, to_hz }
    }

    /// Whether `f` lies in the band.
    pub fn contains(&self, f: f64) -> bool {
        f >= self.from_hz && f <= self.to_hz
    }
}

/// The bands, limits and input amplitude of the criteria; the default is the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CriteriaSpec {
    /// Ride comfort band (paper: 0-4 Hz).
    pub ride_band: Band,
    /// Largest acceptable |z_sprung / zr| (paper: 2).
    pub ride_limit: f64,
    /// Road holding band (paper: 0-15 Hz).
    pub road_band: Band,
    /// Largest acceptable |z_wheel / zr| (paper: 2).
    pub road_limit: f64,
    /// Band over which the sine input's deflection amplitude is judged (the swept range: 0-20 Hz).
    pub deflection_band: Band,
    /// Largest acceptable deflection amplitude, m (paper: 0.025).
    pub deflection_limit_m: f64,
    /// Amplitude of the sine road input zr = A0 sin(w t), m (paper: 0.015).
    pub amplitude_m: f64,
}

impl Default for CriteriaSpec {
    fn default() -> Self {
        CriteriaSpec {
            ride_band: Band::new(0.0, 4.0),
            ride_limit: 2.0,
            road_band: Band::new(0.0, 15.0),
            road_limit: 2.0,
            deflection_band: Band::new(0.0, 20.0),
            deflection_limit_m: 0.025,
            amplitude_m: 0.015,
        }
    }
}

/// One suspension corner: an actuator between a sprung body and a wheel, and the road under the wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct Corner {
    /// The actuator's name.
    pub actuator: String,
    /// The road channel under the wheel.
    pub road: String,
    /// Displacement of the actuator's upper end (the sprung side).
    pub sprung: OutputRow,
    /// Displacement of its lower end (the wheel side).
    pub wheel: OutputRow,
    /// Sprung minus wheel displacement: the suspension deflection.
    pub deflection: OutputRow,
    /// The actuator's declared travel limit, m (`role travel`), if any.
    pub limit_m: Option<f64>,
}

impl Corner {
    /// The three rows (sprung, wheel, deflection), named as the criteria look them up.
    pub fn rows(&self) -> [OutputRow; 3] {
        [
            self.sprung.clone(),
            self.wheel.clone(),
            self.deflection.clone(),
        ]
    }
}

fn displacement_row(
    system: &NumericSystem,
    place: &Place,
    value: &dyn Fn(&str) -> f64,
    name: String,
) -> OutputRow {
    let mut row = OutputRow {
        name,
        c: vec![0.0; system.states.len()],
        du: vec![0.0; system.controls.len()],
        dw: vec![0.0; system.roads.len()],
        dw_rate: vec![0.0; system.roads.len()],
    };
    for (j, coefficient) in &place.kinematics.dofs {
        row.c[2 * j] += coefficient.evaluate(value);
    }
    if let Some(r) = place.kinematics.road {
        row.dw[r] += 1.0;
    }
    row
}

/// Names a row after the first model output that is the same linear function, if any.
fn named(mut row: OutputRow, outputs: &[OutputRow]) -> OutputRow {
    if let Some(o) = outputs.iter().find(|o| o.same_as(&row, 1e-12)) {
        row.name = o.name.clone();
    }
    row
}

/// The model's suspension corners, in actuator order (see the module documentation for the rules).
pub fn corners(
    model: &Model,
    system: &NumericSystem,
    params: &ParameterSet,
) -> Result<Vec<Corner>, CriteriaError> {
    let lookup = params.lookup();
    let outputs = OutputRow::all(system);
    let mut out = Vec::new();
    for &a in &model.roles.suspension {
        let actuator = &model.actuators[a];
        let (upper, lower) = (&actuator.upper, &actuator.lower);
        if upper.kinematics.is_fixed() || lower.kinematics.is_fixed() {
            continue;
        }
        let road = corner_road(model, lower).map_err(|reason| CriteriaError::Road {
            actuator: actuator.name.clone(),
            reason,
        })?;
        let sprung = displacement_row(system, upper, &lookup, format!("{}.upper", actuator.name));
        let wheel = displacement_row(system, lower, &lookup, format!("{}.lower", actuator.name));
        let deflection = sprung.minus(&wheel, format!("{}.deflection", actuator.name));
        out.push(Corner {
            actuator: actuator.name.clone(),
            road,
            sprung: named(sprung, &outputs),
            wheel: named(wheel, &outputs),
            deflection: named(deflection, &outputs),
            limit_m: model
                .roles
                .travel
                .iter()
                .find(|t| t.of == crate::model::TravelOf::Actuator(a))
                .map(|t| t.limit),
        });
    }
    if out.is_empty() {
        return Err(CriteriaError::NoSuspension {
            model: model.name.clone(),
        });
    }
    Ok(out)
}

/// The road joined by an element to the body (or bodies) of `lower`.
fn corner_road(model: &Model, lower: &Place) -> Result<String, String> {
    let bodies: Vec<usize> = lower
        .kinematics
        .dofs
        .iter()
        .map(|(j, _)| model.dofs[*j].body)
        .collect();
    let on_wheel = |p: &Place| {
        !p.kinematics.dofs.is_empty()
            && p.kinematics
                .dofs
                .iter()
                .all(|(j, _)| bodies.contains(&model.dofs[*j].body))
    };
    let mut roads: Vec<usize> = Vec::new();
    for e in &model.elements {
        for (a, b) in [(&e.from, &e.to), (&e.to, &e.from)] {
            if let Some(r) = a.kinematics.road
                && a.kinematics.dofs.is_empty()
                && on_wheel(b)
                && !roads.contains(&r)
            {
                roads.push(r);
            }
        }
    }
    match roads.as_slice() {
        [r] => Ok(model.roads[*r].name.clone()),
        [] if model.roads.len() == 1 => Ok(model.roads[0].name.clone()),
        [] => Err(format!(
            "no element joins it to a road, and the model has {} roads",
            model.roads.len()
        )),
        many => Err(format!(
            "elements join it to several roads ({})",
            many.iter()
                .map(|r| model.roads[*r].name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// A peak of an amplitude ratio over a band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// The largest value.
    pub value: f64,
    /// Where, Hz.
    pub frequency_hz: f64,
    /// Whether the largest value is at an end of the band (or of the samples in it): then the response
    /// is still rising there and the true maximum may lie outside.
    pub at_band_edge: bool,
}

/// A transmissibility criterion: the peak of an output's amplitude ratio over a band, against a limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakCriterion {
    /// The output.
    pub output: String,
    /// The band.
    pub band: Band,
    /// The peak.
    pub peak: Peak,
    /// The limit.
    pub limit: f64,
    /// `peak.value < limit`.
    pub passes: bool,
}

/// The suspension deflection criterion for the sine input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeflectionCriterion {
    /// The output.
    pub output: String,
    /// The band.
    pub band: Band,
    /// The peak of |deflection / zr| over the band.
    pub peak: Peak,
    /// The sine input's amplitude, m.
    pub input_amplitude_m: f64,
    /// The deflection amplitude at the peak, `input_amplitude_m * peak.value`, m.
    pub amplitude_m: f64,
    /// The limit, m.
    pub limit_m: f64,
    /// `amplitude_m <= limit_m`.
    pub passes: bool,
}

/// How criteria were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// From the linear response, peaks refined on the response itself.
    Linear,
    /// From sampled amplitude ratios (a sine sweep), peaks the largest sample.
    Sampled,
}

/// The criteria of one corner for one controller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CornerCriteria {
    /// The actuator.
    pub actuator: String,
    /// The road input.
    pub input: String,
    /// How they were obtained.
    pub method: Method,
    /// Ride comfort: |z_sprung / zr| in the ride band.
    pub ride_comfort: PeakCriterion,
    /// Road holding: |z_wheel / zr| in the road band.
    pub road_holding: PeakCriterion,
    /// Suspension deflection for the sine input.
    pub suspension_deflection: DeflectionCriterion,
}

/// Number of scan points per band before refinement (a 0-15 Hz band is scanned every 3.75 mHz).
const SCAN_POINTS: usize = 4001;

/// The peak of `f` over `band`: a uniform scan, then golden-section search between the neighbours of the
/// best scan point (the peaks of a damped response are smooth and far wider than the scan step).
pub fn refine_peak(band: Band, mut f: impl FnMut(f64) -> f64) -> Peak {
    let step = (band.to_hz - band.from_hz) / (SCAN_POINTS - 1) as f64;
    let at = |i: usize| {
        if i + 1 == SCAN_POINTS {
            band.to_hz
        } else {
            band.from_hz + step * i as f64
        }
    };
    let (mut best, mut best_value) = (0, f64::NEG_INFINITY);
    for i in 0..SCAN_POINTS {
        let v = f(at(i));
        if v > best_value {
            best = i;
            best_value = v;
        }
    }
    if best == 0 || best + 1 == SCAN_POINTS {
        return Peak {
            value: best_value,
            frequency_hz: at(best),
            at_band_edge: true,
        };
    }
    let golden = (5.0_f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (at(best - 1), at(best + 1));
    let mut x1 = b - golden * (b - a);
    let mut x2 = a + golden * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    while b - a > 1e-10 * b.max(1.0) {
        if f1 < f2 {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + golden * (b - a);
            f2 = f(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - golden * (b - a);
            f1 = f(x1);
        }
    }
    let (x, v) = if f1 > f2 { (x1, f1) } else { (x2, f2) };
    if v >= best_value {
        Peak {
            value: v,
            frequency_hz: x,
            at_band_edge: false,
        }
    } else {
        Peak {
            value: best_value,
            frequency_hz: at(best),
            at_band_edge: false,
        }
    }
}

/// The largest sample of `values` at frequencies inside `band`.
pub fn sampled_peak(frequency_hz: &[f64], values: &[f64], band: Band) -> Option<Peak> {
    let inside: Vec<usize> = (0..frequency_hz.len())
        .filter(|&i| band.contains(frequency_hz[i]))
        .collect();
    let (&first, &last) = (inside.first()?, inside.last()?);
    let best = inside
        .iter()
        .copied()
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))?;
    Some(Peak {
        value: values[best],
        frequency_hz: frequency_hz[best],
        at_band_edge: best == first || best == last,
    })
}

fn peak_criterion(output: &str, band: Band, peak: Peak, limit: f64) -> PeakCriterion {
    PeakCriterion {
        output: output.to_string(),
        band,
        peak,
        limit,
        passes: peak.value < limit,
    }
}

fn deflection_criterion(
    output: &str,
    spec: &CriteriaSpec,
    limit: Option<f64>,
    peak: Peak,
) -> DeflectionCriterion {
    let amplitude_m = spec.amplitude_m * peak.value;
    let limit_m = limit.unwrap_or(spec.deflection_limit_m);
    DeflectionCriterion {
        output: output.to_string(),
        band: spec.deflection_band,
        peak,
        input_amplitude_m: spec.amplitude_m,
        amplitude_m,
        limit_m,
        passes: amplitude_m <= limit_m,
    }
}

/// The criteria of one corner on the linear (passive, u = 0) response of `system`.
pub fn evaluate_linear(
    system: &NumericSystem,
    corner: &Corner,
    spec: &CriteriaSpec,
) -> Result<CornerCriteria, CriteriaError> {
    let response = LinearResponse::with_outputs(system, &corner.rows())?;
    let input = response.input(&corner.road)?;
    let mut workspace = Workspace::new(response.state_count());
    let mut out = [Complex::ZERO; 3];
    let mut error = None;
    let mut peak = |output: usize, band: Band| {
        refine_peak(band, |f| {
            match response.response_into(input, 2.0 * PI * f, &mut workspace, &mut out) {
                Ok(()) => out[output].norm(),
                Err(e) => {
                    error.get_or_insert(e);
                    f64::INFINITY
                }
            }
        })
    };
    let ride = peak(0, spec.ride_band);
    let road = peak(1, spec.road_band);
    let deflection = peak(2, spec.deflection_band);
    if let Some(e) = error {
        return Err(e.into());
    }
    Ok(CornerCriteria {
        actuator: corner.actuator.clone(),
        input: corner.road.clone(),
        method: Method::Linear,
        ride_comfort: peak_criterion(&corner.sprung.name, spec.ride_band, ride, spec.ride_limit),
        road_holding: peak_criterion(&corner.wheel.name, spec.road_band, road, spec.road_limit),
        suspension_deflection: deflection_criterion(
            &corner.deflection.name,
            spec,
            corner.limit_m,
            deflection,
        ),
    })
}

/// The criteria of one corner from sampled amplitude ratios (e.g. a simulated sine sweep), which must hold
/// the corner's three outputs for its road input.
pub fn evaluate_sampled(
    table: &Transmissibility,
    corner: &Corner,
    spec: &CriteriaSpec,
) -> Result<CornerCriteria, CriteriaError> {
    if table.input != corner.road {
        return Err(CriteriaError::WrongInput {
            expected: corner.road.clone(),
            found: table.input.clone(),
        });
    }
    let peak = |row: &OutputRow, band: Band| -> Result<Peak, CriteriaError> {
        let values = table
            .magnitude(&row.name)
            .ok_or_else(|| CriteriaError::MissingOutput {
                output: row.name.clone(),
                actuator: corner.actuator.clone(),
            })?;
        sampled_peak(&table.frequency_hz, values, band).ok_or(CriteriaError::EmptyBand {
            from_hz: band.from_hz,
            to_hz: band.to_hz,
        })
    };
    Ok(CornerCriteria {
        actuator: corner.actuator.clone(),
        input: corner.road.clone(),
        method: Method::Sampled,
        ride_comfort: peak_criterion(
            &corner.sprung.name,
            spec.ride_band,
            peak(&corner.sprung, spec.ride_band)?,
            spec.ride_limit,
        ),
        road_holding: peak_criterion(
            &corner.wheel.name,
            spec.road_band,
            peak(&corner.wheel, spec.road_band)?,
            spec.road_limit,
        ),
        suspension_deflection: deflection_criterion(
            &corner.deflection.name,
            spec,
            corner.limit_m,
            peak(&corner.deflection, spec.deflection_band)?,
        ),
    })
}

/// The peak of one output over a band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputPeak {
    /// The output.
    pub output: String,
    /// Its peak.
    pub peak: Peak,
}

/// The sampled peak of every output of a table over `band` (outputs with no sample in the band are left out).
pub fn output_peaks(table: &Transmissibility, band: Band) -> Vec<OutputPeak> {
    table
        .outputs
        .iter()
        .zip(&table.magnitude)
        .filter_map(|(name, values)| {
            sampled_peak(&table.frequency_hz, values, band).map(|peak| OutputPeak {
                output: name.clone(),
                peak,
            })
        })
        .collect()
}

/// `100 (value - baseline) / baseline`: the change of a peak against the baseline's, percent.
pub fn percent_change(baseline: f64, value: f64) -> f64 {
    100.0 * (value - baseline) / baseline
}

/// One row of a [`CriteriaTable`]: a controller's criteria at one corner, and optionally the peaks of every
/// output (for the paper's "transmissibility peaks drop by about 50 %").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CriteriaRow {
    /// The controller's name (`passive`, `skyhook`, ...).
    pub controller: String,
    /// The criteria.
    pub criteria: CornerCriteria,
    /// Peaks of every output over a band, if given.
    pub output_peaks: Vec<OutputPeak>,
}

/// The percentage changes of one row's peaks against the baseline row of the same corner.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Changes {
    /// The compared controller.
    pub controller: String,
    /// The baseline controller.
    pub baseline: String,
    /// The corner's actuator.
    pub actuator: String,
    /// Ride-comfort peak change, percent.
    pub ride_comfort_percent: f64,
    /// Road-holding peak change, percent.
    pub road_holding_percent: f64,
    /// Suspension deflection amplitude change, percent.
    pub suspension_deflection_percent: f64,
    /// Each output peak's change, for the outputs both rows have.
    pub outputs: Vec<(String, f64)>,
}

/// The criteria of several controllers side by side, each compared with a baseline controller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CriteriaTable {
    /// The baseline controller's name (default `passive`).
    pub baseline: String,
    /// The rows, in the order added.
    pub rows: Vec<CriteriaRow>,
}

impl Default for CriteriaTable {
    fn default() -> Self {
        Self::new("passive")
    }
}

impl CriteriaTable {
    /// An empty table comparing against `baseline`.
    pub fn new(baseline: impl Into<String>) -> Self {
        CriteriaTable {
            baseline: baseline.into(),
            rows: Vec::new(),
        }
    }

    /// Adds a row.
    pub fn push(
        &mut self,
        controller: impl Into<String>,
        criteria: CornerCriteria,
        output_peaks: Vec<OutputPeak>,
    ) {
        self.rows.push(CriteriaRow {
            controller: controller.into(),
            criteria,
            output_peaks,
        });
    }

    fn baseline_for(&self, row: &CriteriaRow) -> Option<&CriteriaRow> {
        self.rows
            .iter()
            .find(|r| r.controller == self.baseline && r.criteria.actuator == row.criteria.actuator)
    }

    /// Row `i`'s changes against the baseline of its corner; `None` for a baseline row or without one.
    pub fn changes(&self, i: usize) -> Option<Changes> {
        let row = self.rows.get(i)?;
        if row.controller == self.baseline {
            return None;
        }
        let base = self.baseline_for(row)?;
        let (b, c) = (&base.criteria, &row.criteria);
        let outputs = row
            .output_peaks
            .iter()
            .filter_map(|p| {
                let q = base.output_peaks.iter().find(|q| q.output == p.output)?;
                Some((p.output.clone(), percent_change(q.peak.value, p.peak.value)))
            })
            .collect();
        Some(Changes {
            controller: row.controller.clone(),
            baseline: base.controller.clone(),
            actuator: c.actuator.clone(),
            ride_comfort_percent: percent_change(
                b.ride_comfort.peak.value,
                c.ride_comfort.peak.value,
            ),
            road_holding_percent: percent_change(
                b.road_holding.peak.value,
                c.road_holding.peak.value,
            ),
            suspension_deflection_percent: percent_change(
                b.suspension_deflection.amplitude_m,
                c.suspension_deflection.amplitude_m,
            ),
            outputs,
        })
    }

    /// Every non-baseline row's changes.
    pub fn all_changes(&self) -> Vec<Changes> {
        (0..self.rows.len())
            .filter_map(|i| self.changes(i))
            .collect()
    }

    /// The table as aligned text: one line per controller, corner and criterion.
    pub fn render(&self) -> String {
        let yes = |b: bool| if b { "yes" } else { "NO" };
        let band = |b: &Band| format!("{}-{} Hz", b.from_hz, b.to_hz);
        let mut lines: Vec<[String; 8]> = vec![[
            "controller".into(),
            "actuator".into(),
            "criterion".into(),
            "peak".into(),
            "at Hz".into(),
            "limit".into(),
            "ok".into(),
            format!("vs {}", self.baseline),
        ]];
        for (i, row) in self.rows.iter().enumerate() {
            let c = &row.criteria;
            let changes = self.changes(i);
            let pct = |f: fn(&Changes) -> f64| {
                changes
                    .as_ref()
                    .map(|ch| format!("{:+.1} %", f(ch)))
                    .unwrap_or_default()
            };
            let edge = |p: &Peak| if p.at_band_edge { " (band edge)" } else { "" };
            lines.push([
                row.controller.clone(),
                c.actuator.clone(),
                format!(
                    "ride comfort |{}/{}|, {}",
                    c.ride_comfort.output,
                    c.input,
                    band(&c.ride_comfort.band)
                ),
                format!("{:.4}", c.ride_comfort.peak.value),
                format!(
                    "{:.3}{}",
                    c.ride_comfort.peak.frequency_hz,
                    edge(&c.ride_comfort.peak)
                ),
                format!("< {}", c.ride_comfort.limit),
                yes(c.ride_comfort.passes).into(),
                pct(|ch| ch.ride_comfort_percent),
            ]);
            lines.push([
                row.controller.clone(),
                c.actuator.clone(),
                format!(
                    "road holding |{}/{}|, {}",
                    c.road_holding.output,
                    c.input,
                    band(&c.road_holding.band)
                ),
                format!("{:.4}", c.road_holding.peak.value),
                format!(
                    "{:.3}{}",
                    c.road_holding.peak.frequency_hz,
                    edge(&c.road_holding.peak)
                ),
                format!("< {}", c.road_holding.limit),
                yes(c.road_holding.passes).into(),
                pct(|ch| ch.road_holding_percent),
            ]);
            let d = &c.suspension_deflection;
            lines.push([
                row.controller.clone(),
                c.actuator.clone(),
                format!(
                    "{} amplitude (m), {} = {} m sine, {}",
                    d.output,
                    c.input,
                    d.input_amplitude_m,
                    band(&d.band)
                ),
                format!("{:.5}", d.amplitude_m),
                format!("{:.3}{}", d.peak.frequency_hz, edge(&d.peak)),
                format!("<= {}", d.limit_m),
                yes(d.passes).into(),
                pct(|ch| ch.suspension_deflection_percent),
            ]);
        }
        let widths: Vec<usize> = (0..8)
            .map(|k| {
                lines
                    .iter()
                    .map(|l| l[k].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut out = String::new();
        for line in &lines {
            let mut text = String::new();
            for (k, cell) in line.iter().enumerate() {
                let _ = write!(text, "{cell:<w$}  ", w = widths[k]);
            }
            let _ = writeln!(out, "{}", text.trim_end());
        }
        out
    }
}
