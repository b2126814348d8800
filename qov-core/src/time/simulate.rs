//! Time-domain simulation of a state-space model with road inputs and a controller.
//!
//! [`Simulation`] steps any [`StateSpace`] model (generated or run-time) with a fixed step, a
//! [`RoadInput`] and a [`Controller`]. Each step: read the road at the step's start, compute the control
//! forces from the state (held over the step), hand the sample to an [`Observer`], advance with RK4 or
//! the exact hold discretisation, and check that the new state is finite. Both integrators are applied
//! as one affine map of the state and the step's inputs, formed once from the model's matrices, so a
//! step is one matrix-vector product whatever the model's implementation (the model itself is evaluated
//! only for the recorded accelerations and outputs): in fixed-size arrays for the generated models that
//! have such steps ([`StateSpace::fixed_rk4`], [`StateSpace::fixed_hold`]: up to
//! [`crate::system::fixed_step::FIXED_STEP_STATES`] states), else the run-time maps ([`Rk4Map`], [`Hold`]). The
//! two forms are the same matrices summed in a different order: they agree to rounding. Nothing in the
//! step loop
//! allocates: every buffer is made by [`Simulation::new`], and [`Recorder`] reserves its storage up front.

use crate::system::fixed_step::FixedStep;
use crate::system::state_space::{Input, StateSpace};
use crate::time::control::Controller;
use crate::time::integrate::{
    Hold, RK4_SMALLEST_STABILITY_RADIUS, Rk4Map, rk4_largest_stable_dt, spectral_radius_bound,
};
use crate::time::road::RoadInput;

/// The fixed-step integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Classical fourth-order Runge-Kutta (conditionally stable; the step is checked first).
    #[default]
    Rk4,
    /// Exact discretisation: control forces held over the step, road interpolated linearly
    /// (see [`crate::time::integrate::Hold`]); stable for any step.
    Zoh,
}

impl Integrator {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::Zoh => "zoh",
        }
    }
}

/// Step size, duration and integrator of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Step, s.
    pub dt: f64,
    /// Simulated time, s (rounded to a whole number of steps).
    pub duration: f64,
    /// The integrator.
    pub integrator: Integrator,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            dt: 1e-4,
            duration: 5.0,
            integrator: Integrator::Rk4,
        }
    }
}

impl Options {
    /// The number of steps: duration / dt, rounded.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

impl Options {
    /// The number of steps, after checking that the step and the duration are positive finite times
    /// and give between 1 and [`MAX_STEPS`] steps.
    pub fn checked_steps(&self) -> Result<usize, SimulateError> {
        for (name, value) in [("dt", self.dt), ("duration", self.duration)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimulateError::BadTime { name, value });
            }
        }
        let steps = self.steps();
        if steps == 0 {
            return Err(SimulateError::TooShort {
                duration: self.duration,
                dt: self.dt,
            });
        }
        if steps > MAX_STEPS {
            return Err(SimulateError::TooManySteps {
                steps,
                dt: self.dt,
                max: MAX_STEPS,
            });
        }
        Ok(steps)
    }
}

/// Checks RK4's step `dt` against the fastest mode of `a` ([`SimulateError::StepTooLarge`] beyond it).
pub fn rk4_step_check(a: &nalgebra::DMatrix<f64>, dt: f64) -> Result<(), SimulateError> {
    rk4_step_check_within(a, dt, spectral_radius_bound(a, dt))
}

/// [`rk4_step_check`] given an upper bound `radius` (1/s) of A's spectral radius: when `radius dt` is
/// at most [`RK4_SMALLEST_STABILITY_RADIUS`], every eigenvalue of the closed left half-plane is inside
/// RK4's stability region whatever its direction, so the step passes without A's eigenvalues (the
/// decision they give, at a fraction of the cost; but for an eigenvalue within 1e-12 rad of the
/// imaginary axis on its right, which [`rk4_largest_stable_dt`] counts as on the axis and its
/// direction's bisection may give a tiny radius, where the shortcut passes the step as the axis
/// would); otherwise, or for a NaN bound (a non-finite A), they decide.
pub(crate) fn rk4_step_check_within(
    a: &nalgebra::DMatrix<f64>,
    dt: f64,
    radius: f64,
) -> Result<(), SimulateError> {
    if radius * dt <= RK4_SMALLEST_STABILITY_RADIUS {
        return Ok(());
    }
    if let Some(limit) = rk4_largest_stable_dt(a)?
        && dt > limit.largest_stable_dt
    {
        return Err(SimulateError::StepTooLarge {
            dt,
            largest_stable_dt: limit.largest_stable_dt,
            eigenvalue_re: limit.eigenvalue.re,
            eigenvalue_im: limit.eigenvalue.im,
        });
    }
    Ok(())
}

/// Why a simulation could not start or did not finish.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    /// The step or the duration is not a positive finite time.
    #[error("{name} must be a positive, finite time in seconds, found {value}")]
    BadTime {
        /// `dt` or `duration`.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// The duration is shorter than one step.
    #[error("the duration {duration} s is shorter than one step of {dt} s")]
    TooShort {
        /// Duration, s.
        duration: f64,
        /// Step, s.
        dt: f64,
    },
    /// More steps than can be stored.
    #[error(
        "{steps} steps of {dt} s is too many (at most {max}); use a larger step or a shorter duration"
    )]
    TooManySteps {
        /// Steps asked for.
        steps: usize,
        /// Step, s.
        dt: f64,
        /// The limit.
        max: usize,
    },
    /// RK4 would be unstable at this step.
    #[error(
        "dt = {dt} s is beyond RK4's stability limit for this model: its mode with eigenvalue {eigenvalue_re:.4} {sign} {eigenvalue_im_abs:.4}i 1/s needs dt <= {largest_stable_dt:.4e} s; use a step of at most {largest_stable_dt:.4e} s, or the exact ZOH integrator",
        sign = if *eigenvalue_im >= 0.0 { '+' } else { '-' },
        eigenvalue_im_abs = eigenvalue_im.abs()
    )]
    StepTooLarge {
        /// The step asked for, s.
        dt: f64,
        /// The largest stable step, s.
        largest_stable_dt: f64,
        /// Real part of the binding eigenvalue, 1/s.
        eigenvalue_re: f64,
        /// Imaginary part of the binding eigenvalue, 1/s.
        eigenvalue_im: f64,
    },
    /// The model's numbers cannot be computed with (an entry of its matrices not finite or out of range,
    /// or an iteration on them that reached its bound).
    #[error(transparent)]
    Numbers(Box<crate::system::numeric::NumericError>),
    /// The road input does not fit the model.
    #[error("the road input has {found} channels but the model has {expected} road inputs")]
    RoadChannels {
        /// The model's road inputs.
        expected: usize,
        /// The road input's channels.
        found: usize,
    },
    /// An initial state of the wrong length.
    #[error("the initial state has {found} values but the model has {expected} states")]
    StateLength {
        /// The model's states.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// The recorded trajectory would need more memory than the limit.
    #[error(
        "recording {samples} samples of {values} values each needs {needed}, more than the limit of {limit}; use a larger step (--dt) or a shorter duration (--duration), or raise the limit with {MAX_MEMORY_VAR}=SIZE (e.g. {MAX_MEMORY_VAR}=8GiB)",
        needed = format_bytes(*bytes),
        limit = format_bytes(*max)
    )]
    TooMuchMemory {
        /// Samples to record.
        samples: usize,
        /// Values stored per sample.
        values: usize,
        /// Bytes needed.
        bytes: u64,
        /// The limit, bytes.
        max: u64,
    },
    /// `QOV_MAX_MEMORY` is not a size.
    #[error(
        "{MAX_MEMORY_VAR}=`{text}` is not a size: write a number of bytes, optionally with KB, MB, GB, KiB, MiB or GiB (e.g. 8GiB)"
    )]
    BadMemoryLimit {
        /// The variable's value.
        text: String,
    },
    /// The state became NaN or infinite.
    #[error(
        "the state `{state}` became {value} at t = {time} s; the run is stopped (a parameter, the road or the controller drives the model unstable)"
    )]
    NonFinite {
        /// Simulated time, s.
        time: f64,
        /// The state's name.
        state: String,
        /// Its value.
        value: f64,
    },
}

/// The most steps a run may have (the recorder stores every sample).
pub const MAX_STEPS: usize = 100_000_000;

/// The default limit of a recorded trajectory's memory, in bytes (2 GiB).
pub const DEFAULT_MAX_TRAJECTORY_BYTES: u64 = 2 << 30;

/// The environment variable that sets the trajectory memory limit, e.g. `QOV_MAX_MEMORY=8GiB`.
pub const MAX_MEMORY_VAR: &str = "QOV_MAX_MEMORY";

/// The limit set by [`set_max_trajectory_bytes`]; 0 means not set (then the environment or the default).
static MAX_TRAJECTORY_BYTES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Sets the trajectory memory limit of this process, in bytes, over `QOV_MAX_MEMORY` and the default.
pub fn set_max_trajectory_bytes(bytes: u64) {
    MAX_TRAJECTORY_BYTES.store(bytes.max(1), std::sync::atomic::Ordering::Relaxed);
}

/// The trajectory memory limit in bytes: set by [`set_max_trajectory_bytes`], else `QOV_MAX_MEMORY`,
/// else [`DEFAULT_MAX_TRAJECTORY_BYTES`]; a `QOV_MAX_MEMORY` that is not a size is an error.
pub fn max_trajectory_bytes() -> Result<u64, SimulateError> {
    let set = MAX_TRAJECTORY_BYTES.load(std::sync::atomic::Ordering::Relaxed);
    if set > 0 {
        return Ok(set);
    }
    match std::env::var(MAX_MEMORY_VAR) {
        Err(_) => Ok(DEFAULT_MAX_TRAJECTORY_BYTES),
        Ok(text) => parse_bytes(&text).ok_or(SimulateError::BadMemoryLimit { text }),
    }
}

/// A size in bytes: a number, optionally followed by `B`, `KB`, `MB`, `GB` (powers of 1000) or `KiB`,
/// `MiB`, `GiB`, `TiB` (powers of 1024); at least one byte.
pub fn parse_bytes(text: &str) -> Option<u64> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '_'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let number: f64 = number.replace('_', "").parse().ok()?;
    let scale: f64 = match unit.trim() {
        "" | "B" => 1.0,
        "KB" | "kB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        "TB" => 1e12,
        "KiB" => 1024.0,
        "MiB" => 1024.0 * 1024.0,
        "GiB" => 1024.0 * 1024.0 * 1024.0,
        "TiB" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return None,
    };
    let bytes = number * scale;
    (bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

/// A byte count for messages: `1.5 GiB`, `12.0 MiB`, `512 B`.
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// One sample of a run: the state at a step's start and the inputs applied from it.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a, S> {
    /// Step index (0 is the initial state).
    pub index: usize,
    /// Time, s.
    pub time: f64,
    /// The state.
    pub state: &'a S,
    /// Actuator forces applied from this instant, N.
    pub controls: &'a [f64],
    /// Road heights, m.
    pub roads: &'a [f64],
    /// Road velocities, m/s.
    pub road_rates: &'a [f64],
}

/// Sees every sample of a run (`()` ignores them).
pub trait Observer<M: StateSpace> {
    /// Called for the initial state, after every step, and for the final state.
    fn observe(&mut self, model: &M, sample: &Sample<'_, M::State>);

    /// Called once when [`Simulation::run`] returns, after the last sample it showed (also when the run
    /// stops on an error); does nothing unless the observer defers work.
    #[inline]
    fn end(&mut self, _model: &M) {}
}

impl<M: StateSpace> Observer<M> for () {
    #[inline]
    fn observe(&mut self, _model: &M, _sample: &Sample<'_, M::State>) {}
}

enum Stepper<S> {
    Rk4(Rk4Map<S>),
    Hold(Hold<S>),
    /// A generated model's fixed-size step; `rk4` says whether it reads the road mid-step.
    Fixed {
        step: Box<dyn FixedStep<S>>,
        rk4: bool,
    },
}

/// A run in progress: model, road, controller, integrator workspace and state.
pub struct Simulation<'a, M: StateSpace, C: Controller> {
    model: &'a M,
    road: &'a RoadInput,
    controller: C,
    options: Options,
    steps: usize,
    stepper: Stepper<M::State>,
    state: M::State,
    index: usize,
    state_names: Vec<String>,
    controls: Vec<f64>,
    roads: Vec<f64>,
    road_rates: Vec<f64>,
    mid_roads: Vec<f64>,
    mid_rates: Vec<f64>,
    end_roads: Vec<f64>,
    end_rates: Vec<f64>,
}

impl<'a, M: StateSpace, C: Controller> Simulation<'a, M, C> {
    /// Sets up a run from the zero state; checks the times, the road's channels and (for RK4) the step
    /// against the fastest mode of A.
    pub fn new(
        model: &'a M,
        road: &'a RoadInput,
        controller: C,
        options: Options,
    ) -> Result<Self, SimulateError> {
        let steps = options.checked_steps()?;
        let road_names = model.road_names();
        if road.channels() != road_names.len() {
            return Err(SimulateError::RoadChannels {
                expected: road_names.len(),
                found: road.channels(),
            });
        }
        // The numbers first: no integrator or step check iterates on a matrix the check refuses.
        let numeric = model.numeric();
        numeric.check()?;
        let stepper = match options.integrator {
            Integrator::Rk4 => {
                rk4_step_check(&numeric.a, options.dt)?;
                match model.fixed_rk4(options.dt) {
                    Some(step) => Stepper::Fixed { step, rk4: true },
                    None => Stepper::Rk4(Rk4Map::new(model, options.dt)),
                }
            }
            Integrator::Zoh => match model.fixed_hold(options.dt) {
                Some(step) => Stepper::Fixed { step, rk4: false },
                None => Stepper::Hold(Hold::new(model, options.dt)),
            },
        };
        let nr = road_names.len();
        let mut sim = Simulation {
            model,
            road,
            controller,
            options,
            steps,
            stepper,
            state: model.zero_state(),
            index: 0,
            state_names: model.state_names(),
            controls: vec![0.0; model.control_names().len()],
            roads: vec![0.0; nr],
            road_rates: vec![0.0; nr],
            mid_roads: vec![0.0; nr],
            mid_rates: vec![0.0; nr],
            end_roads: vec![0.0; nr],
            end_rates: vec![0.0; nr],
        };
        sim.road.sample(0.0, &mut sim.roads, &mut sim.road_rates);
        Ok(sim)
    }

    /// Replaces the state (only before the first step, to start from a given initial condition).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), SimulateError> {
        let s = self.state.as_mut();
        if s.len() != x.len() {
            return Err(SimulateError::StateLength {
                expected: s.len(),
                found: x.len(),
            });
        }
        s.copy_from_slice(x);
        Ok(())
    }

    /// The current state.
    pub fn state(&self) -> &M::State {
        &self.state
    }

    /// The current time, s.
    pub fn time(&self) -> f64 {
        self.index as f64 * self.options.dt
    }

    /// The options.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// The number of steps of the whole run.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    fn update_controls(&mut self) {
        let t = self.time();
        self.controller
            .forces(t, self.state.as_ref(), &self.road_rates, &mut self.controls);
    }

    fn emit<O: Observer<M>>(&self, observer: &mut O) {
        observer.observe(
            self.model,
            &Sample {
                index: self.index,
                time: self.time(),
                state: &self.state,
                controls: &self.controls,
                roads: &self.roads,
                road_rates: &self.road_rates,
            },
        );
    }

    /// Advances one step with the current control forces held; then checks the state.
    fn advance(&mut self) -> Result<(), SimulateError> {
        let dt = self.options.dt;
        let t = self.time();
        self.road
            .sample(t + dt, &mut self.end_roads, &mut self.end_rates);
        // RK4 also reads the road mid-step.
        if matches!(
            self.stepper,
            Stepper::Rk4(_) | Stepper::Fixed { rk4: true, .. }
        ) {
            self.road
                .sample(t + 0.5 * dt, &mut self.mid_roads, &mut self.mid_rates);
        }
        match &mut self.stepper {
            Stepper::Rk4(rk4) => {
                rk4.step(
                    &mut self.state,
                    &self.controls,
                    [&self.roads, &self.mid_roads, &self.end_roads],
                    [&self.road_rates, &self.mid_rates, &self.end_rates],
                );
            }
            Stepper::Hold(hold) => {
                hold.step(
                    &mut self.state,
                    &self.controls,
                    &self.roads,
                    &self.end_roads,
                );
            }
            Stepper::Fixed { step, .. } => {
                step.advance(
                    &mut self.state,
                    &self.controls,
                    [&self.roads, &self.mid_roads, &self.end_roads],
                );
            }
        }
        self.index += 1;
        std::mem::swap(&mut self.roads, &mut self.end_roads);
        std::mem::swap(&mut self.road_rates, &mut self.end_rates);
        // Branch-free over the state (vectorises); the failing state is looked up only on failure.
        if !self
            .state
            .as_ref()
            .iter()
            .fold(true, |ok, v| ok & v.is_finite())
        {
            return Err(self.non_finite());
        }
        Ok(())
    }

    #[cold]
    fn non_finite(&self) -> SimulateError {
        let x = self.state.as_ref();
        let i = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
        SimulateError::NonFinite {
            time: self.time(),
            state: self.state_names.get(i).cloned().unwrap_or_default(),
            value: x.get(i).copied().unwrap_or(f64::NAN),
        }
    }

    /// Takes one step: control forces from the current state, held over the step.
    pub fn step(&mut self) -> Result<(), SimulateError> {
        self.update_controls();
        self.advance()
    }

    /// Runs every remaining step, showing the observer each sample (the current one first, the final one
    /// last). The loop allocates nothing (unless the observer does, or the run fails).
    pub fn run<O: Observer<M>>(&mut self, observer: &mut O) -> Result<(), SimulateError> {
        let result = self.run_steps(observer);
        observer.end(self.model);
        result
    }

    fn run_steps<O: Observer<M>>(&mut self, observer: &mut O) -> Result<(), SimulateError> {
        while self.index < self.steps {
            self.update_controls();
            self.emit(observer);
            self.advance()?;
        }
        self.update_controls();
        self.emit(observer);
        Ok(())
    }
}

/// A recorded run: every `every`-th sample of time, roads, states, DOF accelerations, control forces and
/// outputs, flat and row-major (one row per sample).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Sample interval, s.
    pub interval: f64,
    /// State names.
    pub state_names: Vec<String>,
    /// Road channel names.
    pub road_names: Vec<String>,
    /// Actuator names.
    pub control_names: Vec<String>,
    /// Output names.
    pub output_names: Vec<String>,
    /// Times, s.
    pub times: Vec<f64>,
    /// Road heights (samples x roads).
    pub roads: Vec<f64>,
    /// Road velocities (samples x roads).
    pub road_rates: Vec<f64>,
    /// States (samples x states).
    pub states: Vec<f64>,
    /// Accelerations of the DOFs, the derivative of each velocity state (samples x states/2).
    pub accelerations: Vec<f64>,
    /// Actuator forces (samples x actuators).
    pub controls: Vec<f64>,
    /// Outputs (samples x outputs).
    pub outputs: Vec<f64>,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    fn column(data: &[f64], width: usize, j: usize) -> impl Iterator<Item = f64> + '_ {
        data.chunks_exact(width.max(1)).map(move |row| row[j])
    }

    /// The series of state `j`.
    pub fn state(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        Self::column(&self.states, self.state_names.len(), j)
    }

    /// The series of output `j`.
    pub fn output(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        Self::column(&self.outputs, self.output_names.len(), j)
    }

    /// The acceleration series of DOF `j`.
    pub fn acceleration(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        let width = match self.times.len() {
            0 => 1,
            n => self.accelerations.len() / n,
        };
        Self::column(&self.accelerations, width, j)
    }

    /// The series of actuator `j`'s force.
    pub fn control(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        Self::column(&self.controls, self.control_names.len(), j)
    }

    /// The series of road channel `j`.
    pub fn road(&self, j: usize) -> impl Iterator<Item = f64> + '_ {
        Self::column(&self.roads, self.road_names.len(), j)
    }

    /// The names of the columns.
    pub fn columns(&self) -> Columns {
        Columns {
            state_names: self.state_names.clone(),
            road_names: self.road_names.clone(),
            control_names: self.control_names.clone(),
            output_names: self.output_names.clone(),
        }
    }

    /// Sample `i` (`i < len()`) as a row; its index is `i`, its time the recorded one.
    pub fn row(&self, i: usize) -> Row<'_> {
        let (ns, nr, nc, no) = (
            self.state_names.len(),
            self.road_names.len(),
            self.control_names.len(),
            self.output_names.len(),
        );
        // The DOFs' accelerations: as many per sample as the model has DOFs (node states have none).
        let nd = self.accelerations.len() / self.times.len().max(1);
        Row {
            index: i,
            time: self.times[i],
            roads: &self.roads[i * nr..(i + 1) * nr],
            road_rates: &self.road_rates[i * nr..(i + 1) * nr],
            states: &self.states[i * ns..(i + 1) * ns],
            accelerations: &self.accelerations[i * nd..(i + 1) * nd],
            controls: &self.controls[i * nc..(i + 1) * nc],
            outputs: &self.outputs[i * no..(i + 1) * no],
        }
    }

    /// The series of output `name`, if there is one.
    pub fn output_by_name(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.output_names.iter().position(|n| n == name)?;
        Some(self.output(j).collect())
    }
}

/// The names of a trajectory's columns: states, road channels, actuators and outputs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Columns {
    /// State names.
    pub state_names: Vec<String>,
    /// Road channel names.
    pub road_names: Vec<String>,
    /// Actuator names.
    pub control_names: Vec<String>,
    /// Output names.
    pub output_names: Vec<String>,
}

impl Columns {
    /// The columns of `model`'s runs.
    pub fn of<M: StateSpace>(model: &M) -> Self {
        Columns {
            state_names: model.state_names(),
            road_names: model.road_names(),
            control_names: model.control_names(),
            output_names: model.output_names(),
        }
    }
}

/// One sample with what is derived from it: a row of a [`Trajectory`], recorded or not.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    /// Step index (0 is the initial state).
    pub index: usize,
    /// Time, s.
    pub time: f64,
    /// Road heights, m.
    pub roads: &'a [f64],
    /// Road velocities, m/s.
    pub road_rates: &'a [f64],
    /// The state.
    pub states: &'a [f64],
    /// The DOF accelerations, the derivative of each velocity state (empty where not derived).
    pub accelerations: &'a [f64],
    /// Actuator forces, N.
    pub controls: &'a [f64],
    /// The outputs (empty where not derived).
    pub outputs: &'a [f64],
}

/// Sees every row of a run as it is produced (`()` ignores them), e.g. to write it out.
pub trait RowSink {
    /// Called once before the first row, with the names of the columns.
    fn begin(&mut self, _columns: &Columns) {}

    /// Called for every sample, in order.
    fn row(&mut self, row: &Row<'_>);
}

impl RowSink for () {
    #[inline]
    fn row(&mut self, _row: &Row<'_>) {}
}

/// What a run's samples need derived: the model's derivative (for the accelerations) and outputs, each
/// evaluated only when asked for, into buffers made once.
pub(crate) struct Derive<M: StateSpace> {
    derivative: Option<M::State>,
    output: Option<M::Output>,
    accelerations: Vec<f64>,
}

impl<M: StateSpace> Derive<M> {
    /// Buffers for `model`'s accelerations (when `accelerations`) and outputs (when `outputs`).
    pub(crate) fn new(model: &M, accelerations: bool, outputs: bool) -> Self {
        let derivative = accelerations.then(|| model.zero_state());
        let n = if accelerations { model.dof_count() } else { 0 };
        Derive {
            derivative,
            output: outputs.then(|| model.zero_output()),
            accelerations: vec![0.0; n],
        }
    }

    /// The row of sample `s`: its accelerations and outputs evaluated as [`Recorder`] derives them.
    #[inline]
    pub(crate) fn row<'a>(&'a mut self, model: &M, s: &Sample<'a, M::State>) -> Row<'a> {
        let input = Input {
            controls: s.controls,
            roads: s.roads,
            road_rates: s.road_rates,
        };
        if let Some(dx) = self.derivative.as_mut() {
            model.derivative(s.state, &input, dx);
            for (a, pair) in self
                .accelerations
                .iter_mut()
                .zip(dx.as_ref().chunks_exact(2))
            {
                *a = pair[1];
            }
        }
        if let Some(y) = self.output.as_mut() {
            model.outputs(s.state, &input, y);
        }
        Row {
            index: s.index,
            time: s.time,
            roads: s.roads,
            road_rates: s.road_rates,
            states: s.state.as_ref(),
            accelerations: &self.accelerations,
            controls: s.controls,
            outputs: self.output.as_ref().map_or(&[], |y| y.as_ref()),
        }
    }
}

/// `values` appended to `v`: one value (a quarter car's road or force) as a push, not a call to memmove.
#[inline(always)]
fn append(v: &mut Vec<f64>, values: &[f64]) {
    match *values {
        [a] => v.push(a),
        _ => v.extend_from_slice(values),
    }
}

/// `v` emptied, with room for `n` values.
fn emptied(mut v: Vec<f64>, n: usize) -> Vec<f64> {
    v.clear();
    v.reserve(n);
    v
}

/// An observer that records a [`Trajectory`], with its storage reserved up front.
///
/// In the step loop it stores only what the step produced (time, roads, road velocities, state, control
/// forces); when the run ends ([`Observer::end`]) it derives every sample's accelerations and outputs from
/// the stored rows in one tight pass (the same numbers as computing them per step, off the step loop).
pub struct Recorder<M: StateSpace> {
    every: usize,
    steps: usize,
    /// The index of the next sample to record (a multiple of `every`: no division per sample).
    next: usize,
    derived: usize,
    state: M::State,
    derivative: M::State,
    output: M::Output,
    trajectory: Trajectory,
}

impl<M: StateSpace> Recorder<M> {
    /// A recorder for a run of `steps` steps of `dt`, keeping every `every`-th sample (and the last).
    pub fn new(model: &M, steps: usize, dt: f64, every: usize) -> Self {
        Self::reusing(model, steps, dt, every, Trajectory::default())
    }

    /// The samples and values per sample a recorder of `steps` steps keeping every `every`-th stores.
    pub fn size(model: &M, steps: usize, every: usize) -> (usize, usize) {
        let (ns, nr, nc, no) = (
            model.state_names().len(),
            model.road_names().len(),
            model.control_names().len(),
            model.output_names().len(),
        );
        (
            steps / every.max(1) + 2,
            1 + 2 * nr + ns + model.dof_count() + nc + no,
        )
    }

    /// Checks that a recorder of `steps` steps keeping every `every`-th fits in
    /// [`max_trajectory_bytes`] ([`SimulateError::TooMuchMemory`] if not), before anything is allocated.
    pub fn check_memory(model: &M, steps: usize, every: usize) -> Result<(), SimulateError> {
        let (samples, values) = Self::size(model, steps, every);
        let bytes = (samples as u64)
            .saturating_mul(values as u64)
            .saturating_mul(std::mem::size_of::<f64>() as u64);
        let max = max_trajectory_bytes()?;
        if bytes > max {
            return Err(SimulateError::TooMuchMemory {
                samples,
                values,
                bytes,
                max,
            });
        }
        Ok(())
    }

    /// [`Recorder::new`] recording into `storage`, an earlier run's trajectory, whose contents it
    /// drops and whose memory it keeps (a run after run records into memory already in use, without
    /// the operating system's cost of handing out fresh pages).
    pub fn reusing(model: &M, steps: usize, dt: f64, every: usize, storage: Trajectory) -> Self {
        let every = every.max(1);
        let samples = steps / every + 2;
        let state_names = model.state_names();
        let (ns, nr, nc, no) = (
            state_names.len(),
            model.road_names().len(),
            model.control_names().len(),
            model.output_names().len(),
        );
        Recorder {
            every,
            steps,
            next: 0,
            derived: 0,
            state: model.zero_state(),
            derivative: model.zero_state(),
            output: model.zero_output(),
            trajectory: Trajectory {
                interval: dt * every as f64,
                road_names: model.road_names(),
                control_names: model.control_names(),
                output_names: model.output_names(),
                times: emptied(storage.times, samples),
                roads: emptied(storage.roads, samples * nr),
                road_rates: emptied(storage.road_rates, samples * nr),
                states: emptied(storage.states, samples * ns),
                accelerations: emptied(storage.accelerations, samples * model.dof_count()),
                controls: emptied(storage.controls, samples * nc),
                outputs: emptied(storage.outputs, samples * no),
                state_names,
            },
        }
    }

    /// Derives the accelerations and outputs of every sample stored since the last time.
    fn derive(&mut self, model: &M) {
        let t = &mut self.trajectory;
        let (ns, nr, nc) = (
            t.state_names.len(),
            t.road_names.len(),
            t.control_names.len(),
        );
        let dofs = model.dof_count();
        for i in self.derived..t.times.len() {
            self.state
                .as_mut()
                .copy_from_slice(&t.states[i * ns..(i + 1) * ns]);
            let input = Input {
                controls: &t.controls[i * nc..(i + 1) * nc],
                roads: &t.roads[i * nr..(i + 1) * nr],
                road_rates: &t.road_rates[i * nr..(i + 1) * nr],
            };
            model.derivative(&self.state, &input, &mut self.derivative);
            model.outputs(&self.state, &input, &mut self.output);
            // Every second entry of the derivative: pairs, a length the extend knows (no check per
            // value, as a skip and a step_by had).
            t.accelerations.extend(
                self.derivative
                    .as_ref()
                    .chunks_exact(2)
                    .take(dofs)
                    .map(|pair| pair[1]),
            );
            t.outputs.extend_from_slice(self.output.as_ref());
        }
        self.derived = t.times.len();
    }

    /// The recorded run. Its accelerations and outputs are derived in [`Observer::end`], which
    /// [`Simulation::run`] calls; a caller feeding [`Observer::observe`] by hand calls `end` first.
    pub fn finish(self) -> Trajectory {
        debug_assert_eq!(
            self.derived,
            self.trajectory.times.len(),
            "Recorder::finish before Observer::end: accelerations and outputs not derived"
        );
        self.trajectory
    }
}

impl<M: StateSpace> Observer<M> for Recorder<M> {
    #[inline]
    fn observe(&mut self, _model: &M, s: &Sample<'_, M::State>) {
        if s.index != self.next && s.index != self.steps {
            if s.index < self.next {
                return;
            }
            // Samples were skipped (the run was stepped by hand first): realign to the multiples.
            self.next = s.index.next_multiple_of(self.every);
            if s.index != self.next {
                return;
            }
        }
        self.next = s.index + self.every;
        let t = &mut self.trajectory;
        t.times.push(s.time);
        append(&mut t.roads, s.roads);
        append(&mut t.road_rates, s.road_rates);
        t.states.extend_from_slice(s.state.as_ref());
        append(&mut t.controls, s.controls);
    }

    fn end(&mut self, model: &M) {
        self.derive(model);
    }
}

impl From<crate::system::numeric::NumericError> for SimulateError {
    fn from(e: crate::system::numeric::NumericError) -> Self {
        SimulateError::Numbers(Box::new(e))
    }
}
