//! Random-road response without Monte Carlo: the RMS of every output of a linear model driven over an
//! ISO 8608 road at a constant speed, from the spectral density.
//!
//! The road's displacement PSD over distance is Gd(n) = Gd(n0) (n / n0)^-2 (m^3, one-sided, n in cycles/m;
//! [`crate::time::road::Iso8608::psd`]). At speed v the road under a wheel is a time signal whose one-sided PSD per
//! Hz is G(f) = Gd(f / v) / v. Every road channel of a track carries the same profile, channel c delayed by
//! tau_c (a rear wheel a wheelbase behind), so an output's response to the track is the sum of its
//! channels' responses with their phases, H_L(jw) = sum over the left track's channels of H_c(jw)
//! e^(-jw tau_c) (and H_R for the right track), exact for any delay. The right track has the same PSD and a
//! squared coherence c with the left ([`RoadSpectrum::coherence`], 1 by default: one profile under every
//! wheel, as `qov sim` drives it; [`crate::time::road::Iso8608::right_track`] builds such a pair), so the output's
//! PSD is G (|H_L|^2 + |H_R|^2 + 2 sqrt(c) Re(H_L conj(H_R))). An output weighted by an ISO 2631-1 filter
//! (Wk for vertical seat and head acceleration) is multiplied by the analog weighting W(jw)
//! ([`Weighting::response`]). Its mean square is
//!
//! ```text
//! sigma^2 = integral over [n_min v, n_max v] of |W(j 2 pi f)|^2 S_H(f) G(f) df,
//! S_H = |H_L|^2 + |H_R|^2 + 2 sqrt(c) Re(H_L conj(H_R))   (= |H_L + H_R|^2 for c = 1)
//! ```
//!
//! over the band the road is defined on: ISO 8608 profiles are generated between n_min and n_max
//! (0.011-2.83 cycles/m by default), and without the band the absolute displacements would have no finite
//! RMS (G grows as 1/f^2 towards 0 Hz while their transmissibility tends to 1).
//!
//! **Quadrature.** The integral is taken in u = ln f, where the integrand f G(f) |H|^2 is smooth and the
//! resonances have widths proportional to their frequencies, with composite Simpson's rule on a uniform grid
//! in u. The grid starts with [`SpectralOptions::initial_intervals`] intervals and is halved (reusing every
//! point) until, for every output, the mean square changes by at most [`SpectralOptions::tolerance`]
//! (relative, 1e-7 by default) between two successive grids (relative to the larger of the mean square and
//! 1e-12 of what it would be were all road channels' responses in phase, so that an output the channels
//! cancel, such as a symmetric car's roll on one profile, counts as the 0 it is); Simpson's error on the finer grid is then about
//! a sixteenth of that change (Richardson), reported as [`RmsResult::relative_change`]. A grid of
//! [`SpectralOptions::max_intervals`] that has not converged (an undamped resonance inside the band) is an
//! error. Each frequency costs one O(n^2) Hessenberg solve per road channel ([`LinearResponse`]).
//!
//! This is exact for the linear model, i.e. the passive suspension; a switching controller has no transfer
//! function and needs the time domain (`qov sim --road iso8608`).

use crate::freq::criteria;
use crate::freq::frequency::{FrequencyError, InputChannel, LinearResponse, OutputRow, Workspace};
use crate::model::ParameterSet;
use crate::model::{DofKind, Model, Track};
use crate::system::NumericSystem;
use crate::time::iso2631::{WK, Weighting};
use crate::time::road::{ISO8608_N0, Iso8608, Profile, RoadClass, RoadError, RoadInput};
use nalgebra::Complex;
use serde::Serialize;
use std::f64::consts::PI;

/// Why the spectral RMS could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectralError {
    /// A road setting is out of range.
    #[error("road spectrum: `{name}` must be {requirement}, found {value}")]
    InvalidRoad {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The model has no road input.
    #[error("the model has no road input, so a road spectrum does not drive it")]
    NoRoad,
    /// The frequency response could not be computed.
    #[error(transparent)]
    Frequency(#[from] FrequencyError),
    /// The quadrature did not converge.
    #[error(
        "the spectral integral of `{output}` did not converge: it still changed by {change:.2e} (relative) between {intervals} and {} intervals; the model may have an (almost) undamped resonance in {from_hz}-{to_hz} Hz",
        intervals * 2
    )]
    NotConverged {
        /// The slowest output.
        output: String,
        /// The last relative change.
        change: f64,
        /// Intervals of the coarser grid.
        intervals: usize,
        /// Band start, Hz.
        from_hz: f64,
        /// Band end, Hz.
        to_hz: f64,
    },
}

/// An ISO 8608 road driven over at a constant speed, as a displacement spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoadSpectrum {
    /// The road class (fixes Gd(n0)).
    #[serde(serialize_with = "class_name")]
    pub class: RoadClass,
    /// Vehicle speed, m/s.
    pub speed: f64,
    /// Lowest spatial frequency of the road, cycles/m.
    pub n_min: f64,
    /// Highest spatial frequency of the road, cycles/m.
    pub n_max: f64,
    /// Squared coherence of the right track with the left, 0 (independent) to 1 (the same profile, the
    /// default). Only matters for models with channels on both tracks.
    pub coherence: f64,
}

fn class_name<S: serde::Serializer>(class: &RoadClass, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{class:?}"))
}

impl Default for RoadSpectrum {
    /// Class C at 20 m/s over ISO 8608's default band (that of [`Iso8608::default`]).
    fn default() -> Self {
        Self::from_iso8608(&Iso8608::default())
    }
}

impl RoadSpectrum {
    /// Class `class` at `speed` m/s over the default band of the generated profiles (0.011-2.83 cycles/m).
    pub fn new(class: RoadClass, speed: f64) -> Self {
        RoadSpectrum {
            class,
            speed,
            ..Self::default()
        }
    }

    /// The spectrum of the profile an [`Iso8608`] generates: its class, speed and band.
    pub fn from_iso8608(road: &Iso8608) -> Self {
        RoadSpectrum {
            class: road.class,
            speed: road.speed,
            n_min: road.n_min,
            n_max: road.n_max,
            coherence: 1.0,
        }
    }

    /// Checks the speed and the band.
    pub fn validate(&self) -> Result<(), SpectralError> {
        let check = |name, value: f64, ok: bool, requirement| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(SpectralError::InvalidRoad {
                    name,
                    value,
                    requirement,
                })
            }
        };
        check(
            "speed",
            self.speed,
            self.speed > 0.0,
            "a positive speed (m/s)",
        )?;
        check(
            "nmin",
            self.n_min,
            self.n_min > 0.0,
            "a positive spatial frequency (cycles/m)",
        )?;
        check(
            "nmax",
            self.n_max,
            self.n_max > self.n_min,
            "a spatial frequency above nmin (cycles/m)",
        )?;
        check(
            "coherence",
            self.coherence,
            (0.0..=1.0).contains(&self.coherence),
            "between 0 (independent tracks) and 1 (the same profile)",
        )
    }

    /// The time-frequency band the road covers at its speed, Hz: (n_min v, n_max v).
    pub fn band_hz(&self) -> (f64, f64) {
        (self.n_min * self.speed, self.n_max * self.speed)
    }

    /// The road displacement's one-sided PSD per Hz at `f` Hz, m^2/Hz: G(f) = Gd(f / v) / v inside the
    /// band, 0 outside.
    pub fn psd_hz(&self, f: f64) -> f64 {
        let (lo, hi) = self.band_hz();
        if f < lo || f > hi {
            return 0.0;
        }
        let n = f / self.speed;
        self.class.gd_n0() * (n / ISO8608_N0).powi(-2) / self.speed
    }

    /// The road's own RMS height over the band, m: sqrt(Gd(n0) n0^2 (1/n_min - 1/n_max)).
    pub fn height_rms(&self) -> f64 {
        (self.class.gd_n0() * ISO8608_N0 * ISO8608_N0 * (1.0 / self.n_min - 1.0 / self.n_max))
            .sqrt()
    }
}

/// The road channels of a model: each one's delay (s) and track.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadChannels {
    /// Per channel: its delay behind the profile, s.
    pub delays: Vec<f64>,
    /// Per channel: the track it follows.
    pub tracks: Vec<Track>,
}

impl RoadChannels {
    /// The channels of `model` at parameter values `values` (declaration order): delays evaluated, tracks
    /// as declared.
    pub fn of(model: &Model, values: &[f64]) -> Result<Self, RoadError> {
        Ok(RoadChannels {
            delays: RoadInput::for_model(model, values, Profile::Flat)?
                .delays()
                .to_vec(),
            tracks: model.roads.iter().map(|r| r.track).collect(),
        })
    }

    /// Channels on the left track with these delays.
    pub fn delayed(delays: &[f64]) -> Self {
        RoadChannels {
            delays: delays.to_vec(),
            tracks: vec![Track::Left; delays.len()],
        }
    }
}

/// One output of a spectral RMS: a linear function of states and inputs, optionally frequency weighted.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectralOutput {
    /// The output (its name is the result's name).
    pub row: OutputRow,
    /// The weighting applied to it (ISO 2631-1 Wk for vertical acceleration), if any.
    pub weighting: Option<Weighting>,
    /// Its SI unit, e.g. `m`, `m/s^2`, `N`.
    pub unit: String,
    /// What it is, for people.
    pub description: String,
}

/// The acceleration of DOF `j` as a row: the derivative of its velocity state.
pub fn acceleration_row(system: &NumericSystem, j: usize, name: impl Into<String>) -> OutputRow {
    let i = 2 * j + 1;
    let row = |m: &nalgebra::DMatrix<f64>| m.row(i).iter().copied().collect();
    OutputRow {
        name: name.into(),
        c: row(&system.a),
        du: row(&system.bu),
        dw: row(&system.bw),
        dw_rate: row(&system.bw_rate),
    }
}

/// What `qov freq --rms` reports for a model:
///
/// 1. every model output (the DOF displacements, then the declared outputs: deflections, tyre force,
///    accelerations, ...);
/// 2. the acceleration `DOF_ddot` of every DOF that no declared output already gives;
/// 3. each suspension corner's deflection (actuator upper minus lower end) and each tyre's dynamic load
///    (every spring from a body to a road, plus a damper alongside it: k (zr - z) + c (zr' - z')), when no
///    output already is that function;
/// 4. the ISO 2631-1 Wk-weighted vertical acceleration at the seat (the DOF `qov sim` evaluates comfort at:
///    the body named `seat`, else the sprung mass) and at the head (the body named `head`), named
///    `DOF_ddot_wk`.
pub fn standard_outputs(
    model: &Model,
    system: &NumericSystem,
    params: &ParameterSet,
) -> Vec<SpectralOutput> {
    let mut out: Vec<SpectralOutput> = Vec::new();
    let unit_of = |j: usize| {
        if model.dofs[j].kind == DofKind::Heave {
            "m"
        } else {
            "rad"
        }
    };
    let present = |out: &[SpectralOutput], row: &OutputRow| {
        out.iter()
            .any(|o| o.weighting.is_none() && o.row.same_as(row, 1e-12))
    };
    for (i, info) in model.outputs.iter().enumerate() {
        use crate::model::Measure;
        let length = |p: &crate::model::Place| match p.kinematics.dofs.as_slice() {
            [(j, _)] if p.kinematics.road.is_none() => unit_of(*j),
            _ => "m",
        };
        let unit = match &info.measure {
            Measure::Displacement(p) => length(p).to_string(),
            Measure::Velocity(p) => format!("{}/s", length(p)),
            Measure::Acceleration(p) => format!("{}/s^2", length(p)),
            Measure::Deflection(..) => "m".into(),
            Measure::ElementForce(_) | Measure::ActuatorForce(_) => "N".into(),
        };
        let generated = match &info.measure {
            Measure::Displacement(p) => format!("displacement of {}", p.name),
            Measure::Velocity(p) => format!("velocity of {}", p.name),
            Measure::Acceleration(p) => format!("acceleration of {}", p.name),
            Measure::Deflection(p, q) => format!("{} - {}", p.name, q.name),
            Measure::ElementForce(e) => {
                format!("force of `{}` on its first end", model.elements[*e].name)
            }
            Measure::ActuatorForce(a) => {
                format!("force of actuator `{}`", model.actuators[*a].name)
            }
        };
        out.push(SpectralOutput {
            row: OutputRow::of(system, i),
            weighting: None,
            unit,
            description: info.description.clone().unwrap_or(generated),
        });
    }
    for (j, dof) in model.dofs.iter().enumerate() {
        let row = acceleration_row(system, j, format!("{}_ddot", dof.name));
        if !present(&out, &row) {
            out.push(SpectralOutput {
                row,
                weighting: None,
                unit: format!("{}/s^2", unit_of(j)),
                description: format!("acceleration of {}", dof.name),
            });
        }
    }
    if let Ok(corners) = criteria::corners(model, system, params) {
        for corner in corners {
            if !present(&out, &corner.deflection) {
                out.push(SpectralOutput {
                    description: format!("suspension deflection across `{}`", corner.actuator),
                    row: corner.deflection,
                    weighting: None,
                    unit: "m".into(),
                });
            }
        }
    }
    let lookup = params.lookup();
    for tyre in model.tyres() {
        let (e, body, road) = (&model.elements[tyre.spring], tyre.body, tyre.road);
        let k = e.coefficient.value(params.values());
        let damping = tyre.damping(model, params.values());
        let mut row = OutputRow {
            name: format!("{}.load", e.name),
            c: vec![0.0; system.states.len()],
            du: vec![0.0; system.controls.len()],
            dw: vec![0.0; system.roads.len()],
            dw_rate: vec![0.0; system.roads.len()],
        };
        for (j, coefficient) in &body.kinematics.dofs {
            let c = coefficient.evaluate(&lookup);
            row.c[2 * j] -= k * c;
            row.c[2 * j + 1] -= damping * c;
        }
        row.dw[road] += k;
        row.dw_rate[road] += damping;
        if !present(&out, &row) {
            out.push(SpectralOutput {
                row,
                weighting: None,
                unit: "N".into(),
                description: format!("dynamic load of tyre `{}`, compression positive", e.name),
            });
        }
    }
    let weighted: Vec<(usize, &str)> = model
        .roles
        .comfort
        .iter()
        .map(|&j| (j, model.bodies[model.dofs[j].body].name.as_str()))
        .collect();
    for (j, place) in weighted {
        let dof = &model.dofs[j].name;
        out.push(SpectralOutput {
            row: acceleration_row(system, j, format!("{dof}_ddot_wk")),
            weighting: Some(WK),
            unit: format!("{}/s^2", unit_of(j)),
            description: format!(
                "ISO 2631-1 Wk-weighted vertical acceleration of {dof} ({place}): a_w"
            ),
        });
    }
    out
}

/// Settings of the quadrature (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralOptions {
    /// Simpson intervals of the first grid (even).
    pub initial_intervals: usize,
    /// Largest relative change of any output's mean square between successive grids.
    pub tolerance: f64,
    /// The finest grid tried.
    pub max_intervals: usize,
}

impl Default for SpectralOptions {
    fn default() -> Self {
        SpectralOptions {
            initial_intervals: 512,
            tolerance: 1e-7,
            max_intervals: 1 << 22,
        }
    }
}

/// The RMS of each output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RmsResult {
    /// The road.
    pub road: RoadSpectrum,
    /// The integration band, Hz.
    pub band_hz: (f64, f64),
    /// Output names.
    pub outputs: Vec<String>,
    /// RMS of each output, in its unit.
    pub rms: Vec<f64>,
    /// Simpson intervals of the final grid (log-spaced in frequency).
    pub intervals: usize,
    /// The largest relative change of a mean square between the last two grids.
    pub relative_change: f64,
}

impl RmsResult {
    /// The RMS of one output.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.outputs
            .iter()
            .position(|o| o == name)
            .map(|i| self.rms[i])
    }
}

/// The RMS of each of `outputs` of the linear model `system` (actuator forces zero) driven over `road`
/// through its road channels `channels` (see the module documentation).
pub fn rms(
    system: &NumericSystem,
    outputs: &[SpectralOutput],
    channels: &RoadChannels,
    road: &RoadSpectrum,
    options: &SpectralOptions,
) -> Result<RmsResult, SpectralError> {
    road.validate()?;
    if system.roads.is_empty() {
        return Err(SpectralError::NoRoad);
    }
    let nr = system.roads.len();
    if channels.delays.len() != nr || channels.tracks.len() != nr {
        return Err(SpectralError::Frequency(FrequencyError::DelayCount {
            expected: nr,
            found: channels.delays.len().min(channels.tracks.len()),
        }));
    }
    if let Some(d) = channels
        .delays
        .iter()
        .find(|d| !(d.is_finite() && **d >= 0.0))
    {
        return Err(SpectralError::InvalidRoad {
            name: "delay",
            value: *d,
            requirement: "finite and at least 0 (s)",
        });
    }
    let rows: Vec<OutputRow> = outputs.iter().map(|o| o.row.clone()).collect();
    let response = LinearResponse::with_outputs(system, &rows)?;
    let no = outputs.len();
    let (f_lo, f_hi) = road.band_hz();
    let (u_lo, u_hi) = (f_lo.ln(), f_hi.ln());
    let mut workspace = Workspace::new(response.state_count());
    let mut scratch = vec![Complex::<f64>::ZERO; no];
    let (mut left, mut right) = (
        vec![Complex::<f64>::ZERO; no],
        vec![Complex::<f64>::ZERO; no],
    );
    let cross = 2.0 * road.coherence.sqrt();
    let mut magnitude = vec![0.0; no];
    // The integrand over u = ln f: f G(f) |W|^2 S_H, for every output.
    let mut integrand = |u: f64, into: &mut [f64]| -> Result<(), SpectralError> {
        let f = u.exp().clamp(f_lo, f_hi);
        let omega = 2.0 * PI * f;
        left.fill(Complex::ZERO);
        right.fill(Complex::ZERO);
        magnitude.fill(0.0);
        for (c, (&tau, track)) in channels.delays.iter().zip(&channels.tracks).enumerate() {
            response.response_into(InputChannel::Road(c), omega, &mut workspace, &mut scratch)?;
            let shift = Complex::from_polar(1.0, -omega * tau);
            let sum = if *track == Track::Right {
                &mut right
            } else {
                &mut left
            };
            for ((s, h), a) in sum.iter_mut().zip(&scratch).zip(magnitude.iter_mut()) {
                *s += h * shift;
                *a += h.norm();
            }
        }
        let g = f * road.psd_hz(f);
        let (values, scales) = into.split_at_mut(no);
        for (k, o) in outputs.iter().enumerate() {
            let w = o.weighting.map_or(1.0, |w| w.response(f).norm_sqr());
            let (l, r): (Complex<f64>, Complex<f64>) = (left[k], right[k]);
            let s_h = l.norm_sqr() + r.norm_sqr() + cross * (l * r.conj()).re;
            values[k] = g * w * s_h.max(0.0);
            // What the mean square would be with every channel's response adding up in phase: a scale
            // against which an output the channels cancel (a symmetric car's roll on one profile) is 0.
            scales[k] = g * w * magnitude[k] * magnitude[k];
        }
        Ok(())
    };
    let mut m = options.initial_intervals.max(2);
    m += m % 2;
    // Per output its integrand, then its scale (see above).
    let width = 2 * no;
    let mut value = vec![0.0; width];
    // Simpson's sums: the two ends, the odd nodes and the interior even nodes.
    let mut ends = vec![0.0; width];
    integrand(u_lo, &mut value)?;
    ends.iter_mut().zip(&value).for_each(|(e, v)| *e += v);
    integrand(u_hi, &mut value)?;
    ends.iter_mut().zip(&value).for_each(|(e, v)| *e += v);
    let mut odd = vec![0.0; width];
    let mut even = vec![0.0; width];
    let h0 = (u_hi - u_lo) / m as f64;
    for i in 1..m {
        integrand(u_lo + i as f64 * h0, &mut value)?;
        let sums = if i % 2 == 1 { &mut odd } else { &mut even };
        sums.iter_mut().zip(&value).for_each(|(s, v)| *s += v);
    }
    let simpson = |h: f64, ends: &[f64], odd: &[f64], even: &[f64]| -> Vec<f64> {
        (0..width)
            .map(|k| h / 3.0 * (ends[k] + 4.0 * odd[k] + 2.0 * even[k]))
            .collect()
    };
    let mut current = simpson(h0, &ends, &odd, &even);
    loop {
        // Halve the step: the old nodes are all even now, the new midpoints odd.
        let h = (u_hi - u_lo) / (2 * m) as f64;
        for k in 0..width {
            even[k] += odd[k];
            odd[k] = 0.0;
        }
        for i in 0..m {
            integrand(u_lo + (2 * i + 1) as f64 * h, &mut value)?;
            odd.iter_mut().zip(&value).for_each(|(s, v)| *s += v);
        }
        m *= 2;
        let finer = simpson(h, &ends, &odd, &even);
        let (worst, change) = (0..no)
            .map(|k| {
                let (a, b) = (finer[k], current[k]);
                let scale = a.abs().max(b.abs()).max(1e-12 * finer[no + k]);
                let change = if scale == 0.0 {
                    0.0
                } else {
                    (a - b).abs() / scale
                };
                (k, change)
            })
            .fold((0, 0.0), |best, c| if c.1 > best.1 { c } else { best });
        current = finer;
        if change <= options.tolerance {
            return Ok(RmsResult {
                road: *road,
                band_hz: (f_lo, f_hi),
                outputs: outputs.iter().map(|o| o.row.name.clone()).collect(),
                rms: current[..no].iter().map(|v| v.max(0.0).sqrt()).collect(),
                intervals: m,
                relative_change: change,
            });
        }
        if m >= options.max_intervals {
            return Err(SpectralError::NotConverged {
                output: outputs[worst].row.name.clone(),
                change,
                intervals: m / 2,
                from_hz: f_lo,
                to_hz: f_hi,
            });
        }
    }
}
