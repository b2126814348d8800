//! One frequency of a sweep: the run to the periodic orbit (see the module documentation of
//! [`super`]), then the read-off over its period(s).

use super::reading::Reading;
use super::road::SineRoad;
use super::{Point, Shared, SweepError};
use crate::system::state_space::{Input, StateSpace};
use crate::time::control::Controller;
use crate::time::integrate::{Hold, Rk4Map};
use crate::time::simulate::Integrator;
use nalgebra::Complex;
use std::collections::VecDeque;
use std::f64::consts::PI;

/// The integrator of one frequency's run.
enum Stepper<S> {
    Rk4(Rk4Map<S>),
    Hold(Hold<S>),
}

/// Sees each step's start: the state, the force applied from it, the road heights and velocities.
type Observe<'a, S> = dyn FnMut(&S, &[f64], &[f64], &[f64]) + 'a;

/// The steady state of the sweep at `frequency_hz`, with `controller` in the loop.
pub(super) fn one<M: StateSpace, C: Controller>(
    shared: &Shared<'_, M>,
    controller: C,
    frequency_hz: f64,
) -> Result<Point, SweepError> {
    let o = shared.options;
    let period = 1.0 / frequency_hz;
    let steps = steps_per_period(shared, frequency_hz, period)?;
    let dt = period / steps as f64;
    let mut run = Run::new(shared, controller, frequency_hz, steps, dt);
    let mut x = shared.system.zero_state();
    // Periods after which every channel's sine has started: only from then on is the input periodic.
    let max_delay = shared.delays.iter().copied().fold(0.0, f64::max);
    let first_periodic = (max_delay / period - 1e-9).ceil().max(0.0) as usize;
    let mut periodicity = Periodicity::new(o.max_period_multiple, x.as_ref(), first_periodic);
    let mut periods = 0;
    let found = loop {
        let k = periods;
        periodicity.start_period();
        let mut range =
            |x: &M::State, _: &[f64], _: &[f64], _: &[f64]| periodicity.range(x.as_ref());
        for i in 0..steps {
            run.step(k * steps + i, &mut x, &mut range)?;
        }
        periods += 1;
        let winner = periodicity.end_period(x.as_ref(), periods, o.tolerance);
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
    let readings = read_off(shared, &mut run, &mut x, periods, multiple)?;
    periods += multiple;
    let best = match found {
        Some(m) => periodicity.residual[m - 1],
        None => periodicity
            .residual
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
    };
    let samples = (multiple * steps) as f64;
    let convergence = super::Convergence {
        converged: found.is_some(),
        period_multiple: multiple,
        periods,
        steps_per_period: steps,
        dt,
        residual: best,
    };
    Ok(point(
        frequency_hz,
        o.amplitude,
        &readings,
        samples,
        convergence,
    ))
}

/// Steps per period: the fewest with dt at most the largest step, at least the fewest allowed, and (RK4)
/// dt below the stability limit.
fn steps_per_period<M: StateSpace>(
    shared: &Shared<'_, M>,
    frequency_hz: f64,
    period: f64,
) -> Result<usize, SweepError> {
    let o = shared.options;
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
    Ok(steps)
}

/// The stepping of one frequency's run: the controller, the road, the integrator and their buffers.
struct Run<'s, M: StateSpace, C> {
    controller: C,
    road: SineRoad,
    stepper: Stepper<M::State>,
    frequency_hz: f64,
    steps: usize,
    dt: f64,
    state_names: &'s [String],
    u: Vec<f64>,
    w: Vec<f64>,
    w_rate: Vec<f64>,
    w_mid: Vec<f64>,
    w_mid_rate: Vec<f64>,
    w_end: Vec<f64>,
    w_end_rate: Vec<f64>,
}

impl<'s, M: StateSpace, C: Controller> Run<'s, M, C> {
    fn new(
        shared: &'s Shared<'_, M>,
        controller: C,
        frequency_hz: f64,
        steps: usize,
        dt: f64,
    ) -> Self {
        let o = shared.options;
        let road = SineRoad::new(o.amplitude, frequency_hz, steps, shared.delays);
        let stepper = match o.integrator {
            Integrator::Rk4 => Stepper::Rk4(Rk4Map::from_numeric(&shared.numeric, dt)),
            Integrator::Zoh => Stepper::Hold(Hold::from_numeric(
                &shared.numeric,
                shared.system.zero_state(),
                dt,
            )),
        };
        let (nc, nr) = (shared.numeric.controls.len(), shared.numeric.roads.len());
        let mut run = Run {
            controller,
            road,
            stepper,
            frequency_hz,
            steps,
            dt,
            state_names: &shared.state_names,
            u: vec![0.0; nc],
            w: vec![0.0; nr],
            w_rate: vec![0.0; nr],
            w_mid: vec![0.0; nr],
            w_mid_rate: vec![0.0; nr],
            w_end: vec![0.0; nr],
            w_end_rate: vec![0.0; nr],
        };
        run.road.sample(0, 0, &mut run.w, &mut run.w_rate);
        run
    }

    /// One step from the current state: the force from it, held; `observe` sees the step's start.
    #[inline]
    fn step(
        &mut self,
        step: usize,
        x: &mut M::State,
        observe: &mut Observe<'_, M::State>,
    ) -> Result<(), SweepError> {
        let t = step as f64 * self.dt;
        self.controller
            .forces(t, x.as_ref(), &self.w_rate, &mut self.u);
        observe(x, &self.u, &self.w, &self.w_rate);
        self.road
            .sample(step + 1, 0, &mut self.w_end, &mut self.w_end_rate);
        match &mut self.stepper {
            Stepper::Rk4(rk4) => {
                self.road
                    .sample(step, 1, &mut self.w_mid, &mut self.w_mid_rate);
                rk4.step(
                    x,
                    &self.u,
                    [&self.w, &self.w_mid, &self.w_end],
                    [&self.w_rate, &self.w_mid_rate, &self.w_end_rate],
                );
            }
            Stepper::Hold(hold) => hold.step(x, &self.u, &self.w, &self.w_end),
        }
        std::mem::swap(&mut self.w, &mut self.w_end);
        std::mem::swap(&mut self.w_rate, &mut self.w_end_rate);
        match x.as_ref().iter().position(|v| !v.is_finite()) {
            Some(j) => Err(SweepError::NonFinite {
                frequency_hz: self.frequency_hz,
                time: t + self.dt,
                state: self.state_names[j].clone(),
                value: x.as_ref()[j],
            }),
            None => Ok(()),
        }
    }
}

/// The periodicity test: the states at the starts of the last periods, each state's range over the
/// current period, and per multiple m the Poincaré map's m-th iterate's last difference and residual.
struct Periodicity {
    multiples: usize,
    first_periodic: usize,
    /// The states at the starts of the last `multiples` + 1 periods, newest last.
    starts: VecDeque<Vec<f64>>,
    low: Vec<f64>,
    high: Vec<f64>,
    amplitude: Vec<f64>,
    /// Per multiple m (index m - 1): the previous difference, the residual, periods in tolerance.
    previous: Vec<f64>,
    residual: Vec<f64>,
    in_tolerance: Vec<usize>,
}

impl Periodicity {
    fn new(multiples: usize, x: &[f64], first_periodic: usize) -> Self {
        let ns = x.len();
        let mut starts = VecDeque::with_capacity(multiples + 1);
        starts.push_back(x.to_vec());
        Periodicity {
            multiples,
            first_periodic,
            starts,
            low: vec![0.0; ns],
            high: vec![0.0; ns],
            amplitude: vec![0.0; ns],
            previous: vec![f64::NAN; multiples],
            residual: vec![f64::INFINITY; multiples],
            in_tolerance: vec![0usize; multiples],
        }
    }

    /// Resets the states' ranges for a new period.
    fn start_period(&mut self) {
        self.low.fill(f64::INFINITY);
        self.high.fill(f64::NEG_INFINITY);
    }

    /// Widens the states' ranges by a step's state.
    #[inline]
    fn range(&mut self, x: &[f64]) {
        for ((v, lo), hi) in x.iter().zip(self.low.iter_mut()).zip(self.high.iter_mut()) {
            *lo = lo.min(*v);
            *hi = hi.max(*v);
        }
    }

    /// After `periods` periods ending in state `x`: the smallest multiple m whose residual has been in
    /// `tolerance` for two consecutive periods, if any.
    fn end_period(&mut self, x: &[f64], periods: usize, tolerance: f64) -> Option<usize> {
        let multiples = self.multiples;
        if self.starts.len() > multiples {
            self.starts.pop_front();
        }
        self.starts.push_back(x.to_vec());
        // Each state's half peak-to-peak over the period, floored per kind (displacements, rates).
        let mut largest = [0.0f64; 2];
        for (j, ((a, lo), hi)) in self
            .amplitude
            .iter_mut()
            .zip(&self.low)
            .zip(&self.high)
            .enumerate()
        {
            *a = 0.5 * (hi - lo);
            largest[j % 2] = largest[j % 2].max(*a);
        }
        let mut winner = None;
        // The Poincaré map's m-th iterate: |x(t) - x(t - m T)| against each state's amplitude, once the
        // input has been periodic for m periods.
        let starts = &self.starts;
        let now = &starts[starts.len() - 1];
        for m in 1..=multiples {
            if starts.len() < m + 1 || periods < self.first_periodic + m {
                break;
            }
            let before = &starts[starts.len() - 1 - m];
            let difference = now
                .iter()
                .zip(before)
                .zip(&self.amplitude)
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
            let last = self.previous[m - 1];
            if last.is_finite() {
                let ratio = if last > 0.0 {
                    (difference / last).min(0.999)
                } else {
                    0.999
                };
                self.residual[m - 1] = difference / (1.0 - ratio);
                if self.residual[m - 1] <= tolerance {
                    self.in_tolerance[m - 1] += 1;
                } else {
                    self.in_tolerance[m - 1] = 0;
                }
                if winner.is_none() && self.in_tolerance[m - 1] >= 2 {
                    winner = Some(m);
                }
            }
            self.previous[m - 1] = difference;
        }
        winner
    }
}

/// Runs `multiple` more periods from period `periods` on, reading every output (the model's and the
/// extra ones) at each step's start.
fn read_off<M: StateSpace, C: Controller>(
    shared: &Shared<'_, M>,
    run: &mut Run<'_, M, C>,
    x: &mut M::State,
    periods: usize,
    multiple: usize,
) -> Result<Vec<Reading>, SweepError> {
    let system = shared.system;
    let steps = run.steps;
    let extra = &shared.options.extra_outputs;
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
            run.step(k * steps + i, x, &mut read)?;
        }
    }
    Ok(readings)
}

/// The point of a frequency from its readings over `samples` steps, per unit road amplitude `a0`.
fn point(
    frequency_hz: f64,
    a0: f64,
    readings: &[Reading],
    samples: f64,
    convergence: super::Convergence,
) -> Point {
    Point {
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
        convergence,
    }
}
