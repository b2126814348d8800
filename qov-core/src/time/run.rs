//! One whole time-domain run: a simulation recorded from start to end, then its metrics. Generic over
//! [`StateSpace`], so generated types and the run-time evaluator give the same numbers.

use crate::model::Model;
use crate::system::state_space::StateSpace;
use crate::time::control::Suspension;
use crate::time::metrics::{self, Context, Metrics};
use crate::time::road::RoadInput;
use crate::time::simulate::{
    Observer, Options, Recorder, Sample, SimulateError, Simulation, Trajectory,
};
use std::time::Instant;

/// Everything a run needs besides the dynamics.
#[derive(Debug, Clone)]
pub struct RunPlan<'a> {
    /// The model.
    pub model: &'a Model,
    /// Its parameter values in declaration order.
    pub values: Vec<f64>,
    /// The road under every channel.
    pub road: RoadInput,
    /// The controller of the actuators.
    pub controller: Suspension,
    /// Step, duration and integrator.
    pub options: Options,
    /// The DOF whose acceleration ISO 2631-1 weighs (default: the seat, else the sprung mass).
    pub comfort_at: Option<&'a str>,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The metrics of every output, the deflection, the tyres, comfort and the force.
    pub metrics: Metrics,
    /// Every sample.
    pub trajectory: Trajectory,
    /// Wall time of the run, s.
    pub seconds: f64,
    /// Of `seconds`, the end-of-run pass deriving accelerations and outputs from the stored samples.
    pub derive_seconds: f64,
}

/// The recorder, with the time its end-of-run pass takes.
struct Timed<M: StateSpace> {
    inner: Recorder<M>,
    derive_seconds: f64,
}

impl<M: StateSpace> Observer<M> for Timed<M> {
    #[inline]
    fn observe(&mut self, model: &M, sample: &Sample<'_, M::State>) {
        self.inner.observe(model, sample);
    }

    fn end(&mut self, model: &M) {
        let start = Instant::now();
        self.inner.end(model);
        self.derive_seconds = start.elapsed().as_secs_f64();
    }
}

/// Runs `plan` on `system` (generated code or the run-time evaluator), recording into `storage` (an
/// earlier run's trajectory, whose memory is reused, or `Trajectory::default()`), and computes the metrics.
pub fn simulate_on<M: StateSpace>(
    system: &M,
    plan: &RunPlan<'_>,
    storage: Trajectory,
) -> Result<Outcome, SimulateError> {
    let mut sim = Simulation::new(system, &plan.road, plan.controller.clone(), plan.options)?;
    // The trajectory is reserved whole below: its size is checked against the memory limit first.
    Recorder::check_memory(system, sim.steps(), 1)?;
    let mut recorder = Timed {
        inner: Recorder::reusing(system, sim.steps(), plan.options.dt, 1, storage),
        derive_seconds: 0.0,
    };
    let start = Instant::now();
    sim.run(&mut recorder)?;
    let seconds = start.elapsed().as_secs_f64();
    let derive_seconds = recorder.derive_seconds;
    let trajectory = recorder.inner.finish();
    let numeric = system.numeric();
    let metrics = metrics::compute(
        &Context {
            model: plan.model,
            values: &plan.values,
            numeric: &numeric,
            transient: plan.road.profile().transient(),
            comfort_dof: plan.comfort_at,
        },
        &trajectory,
    );
    Ok(Outcome {
        metrics,
        trajectory,
        seconds,
        derive_seconds,
    })
}
