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
//! every output (`tests/sine_sweep.rs`). So RK4 is the default.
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
//!
//! Every frequency starts from rest, never from a neighbour's periodic state: a switched controller's
//! sampled system can have several attracting orbits, so a warm start would make a frequency's result
//! depend on the grid it was swept in (`a_skyhook_point_does_not_depend_on_the_frequencies_swept_with_it`).

mod options;
mod orbit;
mod reading;
mod result;
mod road;

pub use options::{SweepError, SweepOptions};
pub use result::{Convergence, Point, SweepResult};

use crate::model::Model;
use crate::system::NumericSystem;
use crate::system::state_space::StateSpace;
use crate::time::control::Controller;
use crate::time::integrate::rk4_largest_stable_dt;
use crate::time::road::{Profile, RoadError, RoadInput};
use crate::time::simulate::Integrator;
use options::check_settings;
use orbit::one;
use rayon::prelude::*;
use result::assemble;
use std::sync::atomic::{AtomicUsize, Ordering};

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

/// Checks the settings, frequencies, delays and extra outputs, and gathers what every frequency shares.
fn prepare<'a, M: StateSpace>(
    system: &'a M,
    delays: &'a [f64],
    frequencies: &[f64],
    options: &'a SweepOptions,
) -> Result<Shared<'a, M>, SweepError> {
    check_settings(options)?;
    let o = options;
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
    numeric.check()?;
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
        Integrator::Rk4 => rk4_largest_stable_dt(&numeric.a)?.map(|l| l.largest_stable_dt),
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
