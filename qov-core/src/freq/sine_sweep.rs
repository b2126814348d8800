//! Controller-in-the-loop frequency response: the paper's own method (section 5.2). For each frequency the
//! model is simulated with the road zr = A0 sin(w t) on every road channel (each channel delayed by its own
//! delay), with the controller in the loop, until the response is periodic; then each output's steady-state
//! amplitude ratio (half its peak-to-peak over the last period, divided by A0) and first-harmonic phase are
//! read off. For a linear model and the passive controller this is the linear frequency response, which is
//! what `tests/sine_sweep.rs` checks it against.
//!
//! **Time step.** Each period is cut into a whole number N of steps, dt = T / N, so that every period
//! starts exactly on a step and the Poincaré map below is sampled exactly. N is the smallest whole number
//! with N >= [`SweepOptions::min_steps_per_period`] (200) and dt <= [`SweepOptions::max_dt`]; for RK4 also
//! dt below its stability limit for the model's fastest mode. The largest step is 0.1 ms by default, the
//! step of `qov sim`: a linear model is reproduced to 3e-7 at 1 ms already, but a switching controller's
//! force is held over each step, and on quarter-7dof with the on-off skyhook at 0.46 Hz 1 ms puts the chassis
//! acceleration amplitude 4.7 % and |zsp/zr| 0.5 % below the values at 10 us, 0.1 ms 0.6 % and 0.1 %.
//!
//! **Integrator.** The default is RK4, with the road sine evaluated exactly at the start, middle and end of
//! each step and the control force held over the step (what a digital controller sampling at dt does, and
//! what [`crate::time::simulate`] does). Its stability limit is respected by construction (N is raised until dt is
//! below it). The exact hold discretisation ([`Integrator::Zoh`], [`crate::time::integrate::Hold`]) is available
//! too; it is exact for every mode whatever the step, but it sees the road as interpolated linearly between
//! steps, and the state's response to that interpolation error, which the outputs' direct road feedthrough
//! does not share, costs it accuracy: on quarter-7dof the wheel acceleration (kt/mu (zr - zu) + ...) is off
//! by about kt dt^2 / (12 mu) = 3.8e-4 at dt = 1 ms, where RK4 stays within 3e-7 of the linear response on
//! every output (`tests/sine_sweep.rs`). So RK4 is the default. Per step it costs about 110 ns on
//! quarter-7dof's generated code with the skyhook in the loop (`benches/freq.rs`).
//!
//! **Periodicity** is detected, not assumed: with x_k the state at t = kT, the Poincaré map x_k -> x_k+1 of
//! a stable, dissipative system contracts to its fixed point, the periodic orbit. After each period the
//! difference d_k = max_i |x_k+1,i - x_k,i| / s_i is formed, s_i being state i's half peak-to-peak over the
//! period (floored at 1e-9 of the largest such amplitude among the states of the same kind, displacement
//! or rate, so that a state that does not move cannot block convergence). The distance still to go to the
//! fixed point is estimated from the contraction ratio r = d_k / d_k-1 of the last two differences as
//! d_k / (1 - r), r capped at 0.999 (differences at round-off level fluctuate and say nothing about r).
//! The run is periodic when that estimate is below [`SweepOptions::tolerance`] (1e-6) for two consecutive
//! periods, counted only once the delayed road channels are all running.
//!
//! A switching controller whose force is held over each step is a sampled switched system, and such a
//! system often settles on a *subharmonic* orbit: on quarter-7dof with the classical on-off skyhook, 66 of
//! the 400 frequencies of `qov freq`'s grid repeat only every 2 to 9 periods, the periods differing by a
//! fraction of a percent where the force chatters on and off. So the same test is run on the m-th iterate of the map, x_k+m against x_k,
//! for every m up to [`SweepOptions::max_period_multiple`] (12), and the smallest m that passes is the
//! response's period in input periods ([`Convergence::period_multiple`]); the amplitudes are then read over
//! those m periods. A run that has not become periodic after [`SweepOptions::max_duration`] of simulated
//! time (and at least [`SweepOptions::min_periods`] periods) stops there and is reported as not converged for
//! that frequency ([`Convergence::converged`]), one more period's amplitudes still given; it is never
//! silently taken as periodic.
//!
//! **Read-off.** Once periodic, the orbit is run for its m more periods with every output evaluated at each
//! step's start (the state, the force applied from it, the road), so nothing of the run is stored: the
//! largest and smallest value of each output, each refined by the parabola through it and its two
//! neighbours (periodically wrapped), give the amplitude ratio (max - min) / (2 A0); the first harmonic
//! Y1 = (2 / mN) sum y_i e^(-j 2 pi i / N) gives the complex first-harmonic response j Y1 / A0 to the road
//! zr = A0 sin(w t), whose argument is the phase. Phases are against the undelayed profile (a road channel
//! with delay 0).
//!
//! Frequencies run in parallel (rayon), the controller cloned for each; a progress callback is told each
//! time one finishes.

use crate::freq::frequency::{OutputRow, Transmissibility, phase_deg};
use crate::model::Model;
use crate::system::NumericSystem;
use crate::system::state_space::{Input, StateSpace};
use crate::time::control::Controller;
use crate::time::integrate::{Hold, Rk4Map, rk4_largest_stable_dt};
use crate::time::road::{Profile, RoadError, RoadInput};
use crate::time::simulate::Integrator;
use nalgebra::Complex;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Settings of a sine sweep; the default is the paper's (A0 = 0.015 m) with the accuracy described in the
/// module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// Road amplitude A0, m.
    pub amplitude: f64,
    /// Fewest steps per period.
    pub min_steps_per_period: usize,
    /// Largest step, s.
    pub max_dt: f64,
    /// Most steps per period (a guard against a very low frequency asking for an enormous buffer).
    pub max_steps_per_period: usize,
    /// The integrator.
    pub integrator: Integrator,
    /// Periodic when the estimated distance to the periodic orbit, relative to each state's amplitude, is
    /// below this for two consecutive periods.
    pub tolerance: f64,
    /// Simulated time after which a frequency that is not periodic yet is given up, s.
    pub max_duration: f64,
    /// Fewest periods simulated before giving up (for low frequencies, whose periods are long).
    pub min_periods: usize,
    /// The longest subharmonic looked for: a response repeating every m <= this many input periods counts
    /// as periodic (see [`Convergence::period_multiple`]).
    pub max_period_multiple: usize,
    /// Outputs besides the model's own, as linear functions of states and inputs (e.g. the criteria's
    /// corner rows that are no model output); appended after the model's outputs.
    pub extra_outputs: Vec<OutputRow>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            amplitude: 0.015,
            min_steps_per_period: 200,
            max_dt: 1e-4,
            max_steps_per_period: 10_000_000,
            integrator: Integrator::Rk4,
            tolerance: 1e-6,
            max_duration: 60.0,
            min_periods: 20,
            max_period_multiple: 12,
            extra_outputs: Vec::new(),
        }
    }
}

/// Why a sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A setting is out of range.
    #[error("sine sweep setting `{name}` must be {requirement}, found {value}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A frequency is not positive and finite.
    #[error("the sine sweep needs positive, finite frequencies, found {value} Hz")]
    BadFrequency {
        /// The value.
        value: f64,
    },
    /// The model has no road input to drive.
    #[error("the model has no road input, so there is no road to drive with a sine")]
    NoRoad,
    /// The delays do not match the road channels.
    #[error("{found} road delays given for {expected} road channels")]
    DelayCount {
        /// The model's road channels.
        expected: usize,
        /// Delays given.
        found: usize,
    },
    /// An extra output row does not fit the model.
    #[error("extra output `{name}` does not fit the model's states and inputs")]
    OutputShape {
        /// Its name.
        name: String,
    },
    /// The frequency is so low that a period needs too many steps.
    #[error(
        "{frequency_hz} Hz needs {steps} steps per period at dt <= {max_dt} s (at most {max}); raise the largest step or drop the frequency"
    )]
    TooManySteps {
        /// The frequency.
        frequency_hz: f64,
        /// Steps one period needs.
        steps: usize,
        /// The largest step.
        max_dt: f64,
        /// The limit.
        max: usize,
    },
    /// The road could not be built (a bad delay).
    #[error(transparent)]
    Road(#[from] RoadError),
    /// The state became NaN or infinite.
    #[error(
        "at {frequency_hz} Hz the state `{state}` became {value} at t = {time} s (the controller or a parameter drives the model unstable)"
    )]
    NonFinite {
        /// The frequency.
        frequency_hz: f64,
        /// Simulated time, s.
        time: f64,
        /// The state.
        state: String,
        /// Its value.
        value: f64,
    },
}

/// How one frequency's run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    /// Whether the response became periodic (see the module documentation).
    pub converged: bool,
    /// The response's period in periods of the input: 1 for a response with the input's period; m > 1 for
    /// a subharmonic one that repeats only every m periods (a switching controller sampled at dt can settle
    /// into one). The amplitudes are read over these m periods. 1 when not converged.
    pub period_multiple: usize,
    /// Periods simulated.
    pub periods: usize,
    /// Steps per period.
    pub steps_per_period: usize,
    /// The step, s.
    pub dt: f64,
    /// The last estimate of the distance to the periodic orbit, relative to the states' amplitudes.
    pub residual: f64,
}

impl Convergence {
    /// Simulated time, s.
    pub fn simulated_time(&self) -> f64 {
        self.periods as f64 * self.steps_per_period as f64 * self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.periods * self.steps_per_period
    }
}

/// The steady state at one frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The frequency, Hz.
    pub frequency_hz: f64,
    /// Per output: half the peak-to-peak over the last period, divided by A0.
    pub amplitude_ratio: Vec<f64>,
    /// Per output: the first-harmonic response per unit road amplitude (phase against sin(w t)).
    pub first_harmonic: Vec<Complex<f64>>,
    /// Per output: the mean over the last period, divided by A0 (0 for a linear model at rest).
    pub mean: Vec<f64>,
    /// How the run ended.
    pub convergence: Convergence,
}

/// A sine sweep's result: per output and frequency, amplitude ratio and first harmonic.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// The reference road channel (the first), whose name the response is given against.
    pub input: String,
    /// A0, m.
    pub amplitude: f64,
    /// The frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Output names: the model's, then the extra ones.
    pub outputs: Vec<String>,
    /// `amplitude_ratio[output][frequency]`: half peak-to-peak / A0.
    pub amplitude_ratio: Vec<Vec<f64>>,
    /// `first_harmonic[output][frequency]`: complex first-harmonic response per unit road amplitude.
    pub first_harmonic: Vec<Vec<Complex<f64>>>,
    /// `mean[output][frequency]`: the mean over the last period / A0.
    pub mean: Vec<Vec<f64>>,
    /// Per frequency: how its run ended.
    pub convergence: Vec<Convergence>,
}

impl SweepResult {
    fn index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o == name)
    }

    /// One output's amplitude ratios.
    pub fn amplitude(&self, name: &str) -> Option<&[f64]> {
        self.index(name).map(|i| self.amplitude_ratio[i].as_slice())
    }

    /// One output's first-harmonic responses.
    pub fn harmonic(&self, name: &str) -> Option<&[Complex<f64>]> {
        self.index(name).map(|i| self.first_harmonic[i].as_slice())
    }

    /// Whether every frequency became periodic.
    pub fn all_converged(&self) -> bool {
        self.convergence.iter().all(|c| c.converged)
    }

    /// The frequencies that did not become periodic.
    pub fn not_converged(&self) -> Vec<f64> {
        self.frequency_hz
            .iter()
            .zip(&self.convergence)
            .filter(|(_, c)| !c.converged)
            .map(|(f, _)| *f)
            .collect()
    }

    /// Steps taken over all frequencies.
    pub fn total_steps(&self) -> usize {
        self.convergence.iter().map(Convergence::steps).sum()
    }

    /// The amplitude ratios as a [`Transmissibility`] (phases: the first harmonics'), for the criteria.
    pub fn transmissibility(&self) -> Transmissibility {
        Transmissibility {
            input: self.input.clone(),
            frequency_hz: self.frequency_hz.clone(),
            outputs: self.outputs.clone(),
            magnitude: self.amplitude_ratio.clone(),
            phase_deg: Some(
                self.first_harmonic
                    .iter()
                    .map(|s| s.iter().map(|z| phase_deg(*z)).collect())
                    .collect(),
            ),
        }
    }
}

/// Each road channel's delay (s) at parameter values `values` (declaration order): what [`run`] needs.
pub fn road_delays(model: &Model, values: &[f64]) -> Result<Vec<f64>, RoadError> {
    Ok(RoadInput::for_model(model, values, Profile::Flat)?
        .delays()
        .to_vec())
}

/// What every frequency's run shares.
struct Shared<'a, M: StateSpace> {
    system: &'a M,
    numeric: NumericSystem,
    delays: &'a [f64],
    options: &'a SweepOptions,
    rk4_limit: Option<f64>,
    state_names: Vec<String>,
    model_outputs: usize,
}

/// The sine sweep of `system` with `controller` in the loop (cloned for each frequency) over
/// `frequencies` (Hz, positive), every road channel driven by A0 sin(w (t - delay)) with its delay from
/// `delays` (see [`road_delays`]). Frequencies run in parallel; `progress(done, total)` is called each
/// time one finishes.
pub fn run<M, C>(
    system: &M,
    delays: &[f64],
    controller: &C,
    frequencies: &[f64],
    options: &SweepOptions,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> Result<SweepResult, SweepError>
where
    M: StateSpace + Sync,
    C: Controller + Clone + Send + Sync,
{
    let shared = prepare(system, delays, frequencies, options)?;
    let done = AtomicUsize::new(0);
    let total = frequencies.len();
    let points = frequencies
        .par_iter()
        .map(|&f| {
            let point = one(&shared, controller.clone(), f);
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(finished, total);
            }
            point
        })
        .collect::<Result<Vec<Point>, SweepError>>()?;
    Ok(assemble(&shared, frequencies, points))
}

/// One frequency (Hz) of a sweep, on the calling thread.
pub fn run_frequency<M, C>(
    system: &M,
    delays: &[f64],
    controller: C,
    frequency_hz: f64,
    options: &SweepOptions,
) -> Result<Point, SweepError>
where
    M: StateSpace,
    C: Controller,
{
    let shared = prepare(system, delays, &[frequency_hz], options)?;
    one(&shared, controller, frequency_hz)
}

fn prepare<'a, M: StateSpace>(
    system: &'a M,
    delays: &'a [f64],
    frequencies: &[f64],
    options: &'a SweepOptions,
) -> Result<Shared<'a, M>, SweepError> {
    let setting = |name, value: f64, ok: bool, requirement| {
        if value.is_finite() && ok {
            Ok(())
        } else {
            Err(SweepError::InvalidSetting {
                name,
                value,
                requirement,
            })
        }
    };
    let o = options;
    setting(
        "amplitude",
        o.amplitude,
        o.amplitude > 0.0,
        "a positive amplitude (m)",
    )?;
    setting("max_dt", o.max_dt, o.max_dt > 0.0, "a positive step (s)")?;
    setting(
        "tolerance",
        o.tolerance,
        o.tolerance > 0.0,
        "a positive relative tolerance",
    )?;
    setting(
        "max_duration",
        o.max_duration,
        o.max_duration > 0.0,
        "a positive time (s)",
    )?;
    let count = |name, value: usize, least: usize| {
        setting(
            name,
            value as f64,
            value >= least,
            "at least 1 (2 for steps)",
        )
    };
    count("min_steps_per_period", o.min_steps_per_period, 2)?;
    count("max_steps_per_period", o.max_steps_per_period, 2)?;
    count("min_periods", o.min_periods, 1)?;
    count("max_period_multiple", o.max_period_multiple, 1)?;
    if let Some(&value) = frequencies.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(SweepError::BadFrequency { value });
    }
    let roads = system.road_names();
    if roads.is_empty() {
        return Err(SweepError::NoRoad);
    }
    if delays.len() != roads.len() {
        return Err(SweepError::DelayCount {
            expected: roads.len(),
            found: delays.len(),
        });
    }
    // Checks the delays.
    RoadInput::new(Profile::Flat, delays.to_vec())?;
    let numeric = system.numeric();
    let (ns, nc, nr) = (
        numeric.states.len(),
        numeric.controls.len(),
        numeric.roads.len(),
    );
    for row in &o.extra_outputs {
        if row.c.len() != ns || row.du.len() != nc || row.dw.len() != nr || row.dw_rate.len() != nr
        {
            return Err(SweepError::OutputShape {
                name: row.name.clone(),
            });
        }
    }
    let rk4_limit = match o.integrator {
        Integrator::Rk4 => rk4_largest_stable_dt(&numeric.a).map(|l| l.largest_stable_dt),
        Integrator::Zoh => None,
    };
    Ok(Shared {
        system,
        state_names: system.state_names(),
        model_outputs: system.output_names().len(),
        numeric,
        delays,
        options,
        rk4_limit,
    })
}

fn assemble<M: StateSpace>(
    shared: &Shared<'_, M>,
    frequencies: &[f64],
    points: Vec<Point>,
) -> SweepResult {
    let mut outputs = shared.system.output_names();
    outputs.extend(shared.options.extra_outputs.iter().map(|r| r.name.clone()));
    let no = outputs.len();
    let per_output = |pick: &dyn Fn(&Point, usize) -> f64| -> Vec<Vec<f64>> {
        (0..no)
            .map(|o| points.iter().map(|p| pick(p, o)).collect())
            .collect()
    };
    SweepResult {
        input: shared.system.road_names()[0].clone(),
        amplitude: shared.options.amplitude,
        frequency_hz: frequencies.to_vec(),
        amplitude_ratio: per_output(&|p, o| p.amplitude_ratio[o]),
        mean: per_output(&|p, o| p.mean[o]),
        first_harmonic: (0..no)
            .map(|o| points.iter().map(|p| p.first_harmonic[o]).collect())
            .collect(),
        convergence: points.iter().map(|p| p.convergence).collect(),
        outputs,
    }
}

/// The road A0 sin(w (t - tau_c)) on every channel c, from t = tau_c on (0 before), as
/// [`Profile::Sine`] gives it through a [`RoadInput`], but read from a table of the period's half-step
/// phases instead of calling sin and cos three times a step.
struct SineRoad {
    amplitude: f64,
    omega: f64,
    dt: f64,
    steps: usize,
    /// (sin, cos) of 2 pi j / (2 steps), j = 0 .. 2 steps.
    table: Vec<(f64, f64)>,
    /// Per channel: its delay, and (sin, cos) of w tau.
    channels: Vec<(f64, f64, f64)>,
}

impl SineRoad {
    fn new(amplitude: f64, frequency_hz: f64, steps: usize, delays: &[f64]) -> Self {
        let omega = 2.0 * PI * frequency_hz;
        let table = (0..2 * steps)
            .map(|j| (PI * j as f64 / steps as f64).sin_cos())
            .collect();
        let channels = delays
            .iter()
            .map(|&tau| {
                let (s, c) = (omega * tau).sin_cos();
                (tau, s, c)
            })
            .collect();
        SineRoad {
            amplitude,
            omega,
            dt: 1.0 / (frequency_hz * steps as f64),
            steps,
            table,
            channels,
        }
    }

    /// Heights and rates at step `step` plus `half` half steps (0 or 1).
    #[inline]
    fn sample(&self, step: usize, half: usize, heights: &mut [f64], rates: &mut [f64]) {
        let (s, c) = self.table[(2 * (step % self.steps) + half) % (2 * self.steps)];
        let t = (step as f64 + 0.5 * half as f64) * self.dt;
        for ((&(tau, st, ct), h), r) in self.channels.iter().zip(heights).zip(rates) {
            if t < tau {
                (*h, *r) = (0.0, 0.0);
            } else {
                // sin(w t - w tau) and its derivative.
                *h = self.amplitude * (s * ct - c * st);
                *r = self.amplitude * self.omega * (c * ct + s * st);
            }
        }
    }
}

enum Stepper<S> {
    Rk4(Rk4Map<S>),
    Hold(Hold<S>),
}

/// The peak of periodic samples, refined by the parabola through the largest sample and its neighbours.
#[cfg(test)]
fn refined_max(y: &[f64]) -> f64 {
    let mut peak = Peak::new();
    for v in y {
        peak.push(*v);
    }
    peak.value()
}

/// The largest of a periodic sequence fed one value at a time, with its two neighbours (wrapping around),
/// refined at the end by the parabola through the three.
#[derive(Debug, Clone, Copy)]
struct Peak {
    best: f64,
    before: f64,
    after: f64,
    index: usize,
    first: f64,
    previous: f64,
    count: usize,
}

impl Peak {
    fn new() -> Self {
        Peak {
            best: f64::NEG_INFINITY,
            before: f64::NAN,
            after: f64::NAN,
            index: 0,
            first: f64::NAN,
            previous: f64::NAN,
            count: 0,
        }
    }

    #[inline]
    fn push(&mut self, v: f64) {
        let i = self.count;
        if i == 0 {
            self.first = v;
        }
        if v > self.best {
            (self.best, self.before, self.index) = (v, self.previous, i);
        } else if i == self.index + 1 {
            self.after = v;
        }
        self.previous = v;
        self.count += 1;
    }

    /// The refined peak (see [`parabola_top`]).
    fn value(&self) -> f64 {
        let before = if self.index == 0 {
            self.previous
        } else {
            self.before
        };
        let after = if self.index + 1 == self.count {
            self.first
        } else {
            self.after
        };
        parabola_top(before, self.best, after)
    }
}

/// The top of the parabola through (-1, before), (0, top), (1, after), for `top` the largest of the three;
/// the correction is at most a quarter of the larger step to a neighbour.
fn parabola_top(before: f64, top: f64, after: f64) -> f64 {
    let (a, b) = (top - before, top - after);
    if a + b > 0.0 {
        top + (a - b) * (a - b) / (8.0 * (a + b))
    } else {
        top
    }
}

/// Everything read off one output over the final period(s).
#[derive(Debug, Clone, Copy)]
struct Reading {
    high: Peak,
    low: Peak,
    re: f64,
    im: f64,
    sum: f64,
}

impl Reading {
    fn new() -> Self {
        Reading {
            high: Peak::new(),
            low: Peak::new(),
            re: 0.0,
            im: 0.0,
            sum: 0.0,
        }
    }

    #[inline]
    fn push(&mut self, v: f64, (sin, cos): (f64, f64)) {
        self.high.push(v);
        self.low.push(-v);
        self.re += v * cos;
        self.im -= v * sin;
        self.sum += v;
    }
}

/// Sees each step's start: the state, the force applied from it, the road heights and velocities.
type Observe<'a, S> = dyn FnMut(&S, &[f64], &[f64], &[f64]) + 'a;

fn one<M: StateSpace, C: Controller>(
    shared: &Shared<'_, M>,
    mut controller: C,
    frequency_hz: f64,
) -> Result<Point, SweepError> {
    let o = shared.options;
    let system = shared.system;
    let period = 1.0 / frequency_hz;
    let mut steps = ((period / o.max_dt) * (1.0 - 1e-12)).ceil() as usize;
    steps = steps.max(o.min_steps_per_period);
    if let Some(limit) = shared.rk4_limit {
        steps = steps.max((period / (0.999 * limit)).ceil() as usize);
    }
    if steps > o.max_steps_per_period {
        return Err(SweepError::TooManySteps {
            frequency_hz,
            steps,
            max_dt: o.max_dt,
            max: o.max_steps_per_period,
        });
    }
    let dt = period / steps as f64;
    let road = SineRoad::new(o.amplitude, frequency_hz, steps, shared.delays);
    let mut stepper = match o.integrator {
        Integrator::Rk4 => Stepper::Rk4(Rk4Map::from_numeric(&shared.numeric, dt)),
        Integrator::Zoh => {
            Stepper::Hold(Hold::from_numeric(&shared.numeric, system.zero_state(), dt))
        }
    };
    let (ns, nc, nr) = (
        shared.numeric.states.len(),
        shared.numeric.controls.len(),
        shared.numeric.roads.len(),
    );
    let multiples = o.max_period_multiple;
    let mut x = system.zero_state();
    let mut u = vec![0.0; nc];
    let (mut w, mut w_rate) = (vec![0.0; nr], vec![0.0; nr]);
    let (mut w_mid, mut w_mid_rate) = (vec![0.0; nr], vec![0.0; nr]);
    let (mut w_end, mut w_end_rate) = (vec![0.0; nr], vec![0.0; nr]);
    road.sample(0, 0, &mut w, &mut w_rate);
    // One step from the current state: the force from it, held; `observe` sees the step's start.
    let mut step = |step: usize,
                    x: &mut M::State,
                    observe: &mut Observe<'_, M::State>|
     -> Result<(), SweepError> {
        let t = step as f64 * dt;
        controller.forces(t, x.as_ref(), &w_rate, &mut u);
        observe(x, &u, &w, &w_rate);
        road.sample(step + 1, 0, &mut w_end, &mut w_end_rate);
        match &mut stepper {
            Stepper::Rk4(rk4) => {
                road.sample(step, 1, &mut w_mid, &mut w_mid_rate);
                rk4.step(
                    x,
                    &u,
                    [&w, &w_mid, &w_end],
                    [&w_rate, &w_mid_rate, &w_end_rate],
                );
            }
            Stepper::Hold(hold) => hold.step(x, &u, &w, &w_end),
        }
        std::mem::swap(&mut w, &mut w_end);
        std::mem::swap(&mut w_rate, &mut w_end_rate);
        match x.as_ref().iter().position(|v| !v.is_finite()) {
            Some(j) => Err(SweepError::NonFinite {
                frequency_hz,
                time: t + dt,
                state: shared.state_names[j].clone(),
                value: x.as_ref()[j],
            }),
            None => Ok(()),
        }
    };

    // The states at the starts of the last `multiples` + 1 periods, newest last.
    let mut starts: std::collections::VecDeque<Vec<f64>> =
        std::collections::VecDeque::with_capacity(multiples + 1);
    starts.push_back(x.as_ref().to_vec());
    let (mut low, mut high) = (vec![0.0; ns], vec![0.0; ns]);
    let mut amplitude = vec![0.0; ns];
    // Periods after which every channel's sine has started: only from then on is the input periodic.
    let max_delay = shared.delays.iter().copied().fold(0.0, f64::max);
    let first_periodic = (max_delay / period - 1e-9).ceil().max(0.0) as usize;
    // Per multiple m (index m - 1): the previous difference, the residual, periods in tolerance.
    let mut previous = vec![f64::NAN; multiples];
    let mut residual = vec![f64::INFINITY; multiples];
    let mut in_tolerance = vec![0usize; multiples];
    let mut periods = 0;
    let found = loop {
        let k = periods;
        low.fill(f64::INFINITY);
        high.fill(f64::NEG_INFINITY);
        let mut range = |x: &M::State, _: &[f64], _: &[f64], _: &[f64]| {
            for ((v, lo), hi) in x.as_ref().iter().zip(low.iter_mut()).zip(high.iter_mut()) {
                *lo = lo.min(*v);
                *hi = hi.max(*v);
            }
        };
        for i in 0..steps {
            step(k * steps + i, &mut x, &mut range)?;
        }
        periods += 1;
        if starts.len() > multiples {
            starts.pop_front();
        }
        starts.push_back(x.as_ref().to_vec());
        // Each state's half peak-to-peak over the period, floored per kind (displacements, rates).
        let mut largest = [0.0f64; 2];
        for (j, ((a, lo), hi)) in amplitude.iter_mut().zip(&low).zip(&high).enumerate() {
            *a = 0.5 * (hi - lo);
            largest[j % 2] = largest[j % 2].max(*a);
        }
        let mut winner = None;
        // The Poincaré map's m-th iterate: |x(t) - x(t - m T)| against each state's amplitude, once the
        // input has been periodic for m periods.
        let now = &starts[starts.len() - 1];
        for m in 1..=multiples {
            if starts.len() < m + 1 || periods < first_periodic + m {
                break;
            }
            let before = &starts[starts.len() - 1 - m];
            let difference = now
                .iter()
                .zip(before)
                .zip(&amplitude)
                .enumerate()
                .map(|(j, ((a, b), s))| {
                    let scale = s.max(1e-9 * largest[j % 2]);
                    if scale > 0.0 {
                        (a - b).abs() / scale
                    } else if a == b {
                        0.0
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(0.0, f64::max);
            let last = previous[m - 1];
            if last.is_finite() {
                let ratio = if last > 0.0 {
                    (difference / last).min(0.999)
                } else {
                    0.999
                };
                residual[m - 1] = difference / (1.0 - ratio);
                if residual[m - 1] <= o.tolerance {
                    in_tolerance[m - 1] += 1;
                } else {
                    in_tolerance[m - 1] = 0;
                }
                if winner.is_none() && in_tolerance[m - 1] >= 2 {
                    winner = Some(m);
                }
            }
            previous[m - 1] = difference;
        }
        if winner.is_some() {
            break winner;
        }
        if periods as f64 * period >= o.max_duration && periods >= o.min_periods {
            break None;
        }
    };

    // Read off: the periodic orbit (or, not converged, one more period) is run for m more periods, each
    // output observed at every step's start.
    let multiple = found.unwrap_or(1);
    let extra = &o.extra_outputs;
    let no = shared.model_outputs + extra.len();
    let mut readings = vec![Reading::new(); no];
    let mut y = system.zero_output();
    let phases: Vec<(f64, f64)> = (0..steps)
        .map(|i| (2.0 * PI * i as f64 / steps as f64).sin_cos())
        .collect();
    let model_outputs = shared.model_outputs;
    for q in 0..multiple {
        let k = periods + q;
        for (i, &phase) in phases.iter().enumerate() {
            let mut read = |x: &M::State, u: &[f64], w: &[f64], w_rate: &[f64]| {
                let input = Input {
                    controls: u,
                    roads: w,
                    road_rates: w_rate,
                };
                system.outputs(x, &input, &mut y);
                for (r, v) in readings.iter_mut().zip(y.as_ref()) {
                    r.push(*v, phase);
                }
                let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
                for (r, row) in readings[model_outputs..].iter_mut().zip(extra) {
                    let v = dot(&row.c, x.as_ref())
                        + dot(&row.du, u)
                        + dot(&row.dw, w)
                        + dot(&row.dw_rate, w_rate);
                    r.push(v, phase);
                }
            };
            step(k * steps + i, &mut x, &mut read)?;
        }
    }
    periods += multiple;
    let a0 = o.amplitude;
    let samples = (multiple * steps) as f64;
    let best = match found {
        Some(m) => residual[m - 1],
        None => residual.iter().copied().fold(f64::INFINITY, f64::min),
    };
    Ok(Point {
        frequency_hz,
        amplitude_ratio: readings
            .iter()
            .map(|r| 0.5 * (r.high.value() + r.low.value()) / a0)
            .collect(),
        // Y1 = (2/N) sum y_i e^{-j 2 pi i / N}; y = Im(Z e^{jwt}) has Y1 = Z / j, so Z = j Y1.
        first_harmonic: readings
            .iter()
            .map(|r| Complex::new(0.0, 1.0) * Complex::new(r.re, r.im) * (2.0 / samples) / a0)
            .collect(),
        mean: readings.iter().map(|r| r.sum / samples / a0).collect(),
        convergence: Convergence {
            converged: found.is_some(),
            period_multiple: multiple,
            periods,
            steps_per_period: steps,
            dt,
            residual: best,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refined_peaks_of_a_sampled_sine() {
        // The largest sample of a sine sampled 50 times a period, off its crest, refined by the parabola.
        let n = 50;
        let y: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * (i as f64 + 0.3) / n as f64).sin())
            .collect();
        let raw = y.iter().copied().fold(f64::MIN, f64::max);
        let refined = refined_max(&y);
        assert!(1.0 - raw > 3e-4, "{raw}");
        assert!((1.0 - refined).abs() < 1e-5, "{refined}");
    }
}
