//! One whole time-domain run and its metrics: recorded from start to end and measured from the record
//! ([`simulate_on`]), or measured as it goes with every row handed on and none kept ([`stream_on`], in
//! memory independent of the run's length). Both give the same numbers, to the bit. Generic over
//! [`StateSpace`], so generated types and the run-time evaluator give the same numbers.

use crate::model::Model;
use crate::study::MetricsReducer;
use crate::system::state_space::StateSpace;
use crate::time::control::Suspension;
use crate::time::metrics::{self, Context, Metrics};
use crate::time::road::{Profile, RoadInput};
use crate::time::simulate::{
    Observer, Options, Recorder, RowSink, Sample, SimulateError, Simulation, Trajectory,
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

/// Why a run's road and timing would give an empty or misleading result; each names the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A road profile for a model that has no road input.
    #[error(
        "model `{model}` has no road input, so the road `{road}` would not drive it; use a flat road, or add a `road` line and a spring or damper to it"
    )]
    NoRoad {
        /// The model's name.
        model: String,
        /// The road asked for.
        road: String,
    },
    /// The run ends before the road's event starts, so nothing would move.
    #[error(
        "the run ends at {duration} s, before the {kind} starts at {start} s, so it would show nothing of it; \
         give a duration above {start} s (e.g. {suggested} s), or start the {kind} earlier (`{kind}:start=...`)"
    )]
    EndsBeforeEvent {
        /// `bump`, `step`, `sine` or `chirp`.
        kind: &'static str,
        /// The run's duration, s.
        duration: f64,
        /// When the event starts, s.
        start: f64,
        /// A duration that shows the event, s.
        suggested: f64,
    },
    /// The step is longer than the road's event, which the samples would step over.
    #[error(
        "the step dt = {dt} s is longer than the {kind}'s {what} ({length} s), so the samples would step over it; \
         give a step of at most {suggested} s (a tenth of it)"
    )]
    StepLongerThanEvent {
        /// `bump` or `step`.
        kind: &'static str,
        /// `length` or `rise`.
        what: &'static str,
        /// The step, s.
        dt: f64,
        /// The event's length, s.
        length: f64,
        /// A step that resolves it, s.
        suggested: f64,
    },
    /// The step does not divide the duration, so the run would end elsewhere.
    #[error(
        "the step dt = {dt} s does not divide the duration {duration} s: {steps} steps would end at {end} s; \
         give a step that divides it (e.g. dt = {suggested} s) or a duration that is a whole number of steps"
    )]
    StepDoesNotDivide {
        /// The step, s.
        dt: f64,
        /// The duration asked for, s.
        duration: f64,
        /// The whole number of steps the run would take.
        steps: usize,
        /// Where those steps would end, s.
        end: f64,
        /// The largest step at most `dt` that divides the duration, s.
        suggested: f64,
    },
}

/// The road's event: its kind, when it starts, and the length a step must not exceed.
struct Event {
    kind: &'static str,
    start: f64,
    /// `length` or `rise`, and its value, s.
    length: Option<(&'static str, f64)>,
}

fn event(profile: &Profile) -> Option<Event> {
    let (kind, start, length) = match profile {
        Profile::Bump(b) => ("bump", b.start, Some(("length", b.duration))),
        Profile::Step(s) => ("step", s.start, (s.rise > 0.0).then_some(("rise", s.rise))),
        Profile::Sine(s) => ("sine", s.start, None),
        Profile::Chirp(c) => ("chirp", c.start, None),
        Profile::Flat | Profile::Table(_) => return None,
    };
    Some(Event {
        kind,
        start,
        length,
    })
}

/// Checks that a run of `options` on `model` over `profile` can show the road: the model has a road
/// input unless the road is flat, the run lasts past the event's start, the step is no longer than the
/// event (a bump's length, a step's rise) and divides the duration (to 1e-6 of a step).
pub fn check_timing(model: &Model, profile: &Profile, options: &Options) -> Result<(), PlanError> {
    if model.roads.is_empty() && !matches!(profile, Profile::Flat) {
        return Err(PlanError::NoRoad {
            model: model.name.clone(),
            road: profile.describe(),
        });
    }
    let (dt, duration) = (options.dt, options.duration);
    if !(dt.is_finite() && dt > 0.0 && duration.is_finite() && duration > 0.0) {
        // Refused with its own message when the simulation starts.
        return Ok(());
    }
    if let Some(Event {
        kind,
        start,
        length,
    }) = event(profile)
    {
        if duration <= start {
            return Err(PlanError::EndsBeforeEvent {
                kind,
                duration,
                start,
                suggested: suggest_duration(profile, start),
            });
        }
        if let Some((what, length)) = length
            && dt > length
        {
            return Err(PlanError::StepLongerThanEvent {
                kind,
                what,
                dt,
                length,
                suggested: dividing_step(length / 10.0, duration),
            });
        }
    }
    let ratio = duration / dt;
    let steps = ratio.round();
    if (ratio - steps).abs() > 1e-6 || steps < 1.0 {
        let steps = steps.max(1.0);
        return Err(PlanError::StepDoesNotDivide {
            dt,
            duration,
            steps: steps as usize,
            end: steps * dt,
            suggested: dividing_step(dt, duration),
        });
    }
    Ok(())
}

/// The largest round step (1, 2, 2.5 or 5 times a power of ten) at most `dt` that divides `duration`,
/// else the largest step at most `dt` that does.
fn dividing_step(dt: f64, duration: f64) -> f64 {
    let divides = |c: f64| {
        let r = duration / c;
        (r - r.round()).abs() <= 1e-6 && r.round() >= 1.0
    };
    let top = dt.log10().floor() as i32;
    for k in (top - 12..=top).rev() {
        for m in [5.0, 2.5, 2.0, 1.0] {
            let c = m * 10f64.powi(k);
            let c = if k < 0 { m / 10f64.powi(-k) } else { c };
            if c <= dt * (1.0 + 1e-12) && divides(c) {
                return c;
            }
        }
    }
    duration / (duration / dt).ceil().max(1.0)
}

/// A duration that shows the whole event and a while after it, s.
fn suggest_duration(profile: &Profile, start: f64) -> f64 {
    let length = match profile {
        Profile::Bump(b) => b.duration,
        Profile::Step(s) => s.rise,
        _ => 0.0,
    };
    (start + length + 2.0).ceil()
}

/// [`check_timing`] of a plan: its model, its road and its options.
pub fn check(plan: &RunPlan<'_>) -> Result<(), PlanError> {
    check_timing(plan.model, plan.road.profile(), &plan.options)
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
    let metrics = metrics::compute(&context(plan, &numeric), &trajectory);
    Ok(Outcome {
        metrics,
        trajectory,
        seconds,
        derive_seconds,
    })
}

/// What a run that keeps no trajectory produced.
#[derive(Debug, Clone)]
pub struct Summary {
    /// The metrics of every output, the deflection, the tyres, comfort and the force.
    pub metrics: Metrics,
    /// Wall time of the run, s (the metrics reduced, and the rows handed on, as it goes).
    pub seconds: f64,
}

/// The metrics context of `plan` on a system with numeric matrices `numeric`.
fn context<'a>(plan: &'a RunPlan<'_>, numeric: &'a crate::system::NumericSystem) -> Context<'a> {
    Context {
        model: plan.model,
        values: &plan.values,
        numeric,
        transient: plan.road.profile().transient(),
        comfort_dof: plan.comfort_at,
    }
}

/// Runs `plan` on `system` reducing every metric as it goes, and hands each row (the initial state,
/// every step, the final state, with its accelerations and outputs) to `sink` as it is produced; keeps
/// nothing of the trajectory, so its memory does not grow with the run's length.
pub fn stream_on<M: StateSpace, S: RowSink>(
    system: &M,
    plan: &RunPlan<'_>,
    sink: &mut S,
) -> Result<Summary, SimulateError> {
    let mut sim = Simulation::new(system, &plan.road, plan.controller.clone(), plan.options)?;
    let numeric = system.numeric();
    let ctx = context(plan, &numeric);
    let mut reducer = MetricsReducer::new(system, &ctx, plan.options.dt, sink);
    let start = Instant::now();
    sim.run(&mut reducer)?;
    let metrics = reducer.finish();
    Ok(Summary {
        metrics,
        seconds: start.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Plant;
    use crate::system::state_space::RuntimeModel;
    use crate::time::controller_spec::ControllerSpec;
    use crate::time::road_spec::RoadSpec;
    use crate::time::simulate::Integrator;

    const CAR: &str = "model car\nparam ms = 400 kg\nparam mu = 40 kg\nparam ks = 20000 N/m\n\
        param cs = 1500 N*s/m\nparam kt = 180000 N/m\nmass body dof = zs mass = ms\n\
        mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\n\
        damper cs body -- wheel\nspring kt wheel -- zr\n";
    const NO_ROAD: &str = "model still\nparam m = 10 kg\nparam k = 1000 N/m\n\
        mass a dof = z mass = m\nspring k a -- ground\n";

    fn options(dt: f64, duration: f64) -> Options {
        Options {
            dt,
            duration,
            integrator: Integrator::Zoh,
        }
    }

    fn plant(text: &str) -> Plant {
        Plant::from_text("car.qov", text).unwrap()
    }

    fn timing(text: &str, road: RoadSpec, o: Options) -> Result<(), PlanError> {
        let plant = plant(text);
        check_timing(plant.model(), &road.profile(o.duration).unwrap(), &o)
    }

    #[test]
    fn a_run_that_ends_before_the_bump_is_refused_and_its_metrics_are_null() {
        let e = timing(CAR, RoadSpec::bump(), options(1e-3, 0.3)).unwrap_err();
        assert!(
            matches!(e, PlanError::EndsBeforeEvent { start, .. } if start == 0.5),
            "{e}"
        );
        assert!(
            e.to_string().contains("before the bump starts at 0.5 s"),
            "{e}"
        );
        let step = RoadSpec::step().with("start", 2).unwrap();
        assert!(timing(CAR, step, options(1e-3, 1.0)).is_err());
        assert!(timing(CAR, RoadSpec::bump(), options(1e-3, 0.6)).is_ok());
        // The plant refuses it too, and the metrics of such a run (run directly) are undefined.
        let plant = plant(CAR);
        let o = options(1e-3, 0.3);
        let plan = plant
            .run_plan(&RoadSpec::bump(), &ControllerSpec::passive(), o)
            .unwrap();
        let err = plant
            .simulate_plan(&plan, Trajectory::default())
            .unwrap_err();
        assert!(matches!(err, crate::Error::Plan(_)), "{err}");
        let system = RuntimeModel::new(plant.symbolic(), plant.parameters());
        let outcome = simulate_on(&system, &plan, Trajectory::default()).unwrap();
        let zs = outcome.metrics.output("zs").unwrap();
        assert_eq!((zs.overshoot, zs.settling_time), (None, None));
        assert_eq!(zs.peak, 0.0);
        // Past the bump's start both are numbers.
        let plan = plant
            .run_plan(
                &RoadSpec::bump(),
                &ControllerSpec::passive(),
                options(1e-3, 2.0),
            )
            .unwrap();
        let (outcome, _) = plant.simulate_plan(&plan, Trajectory::default()).unwrap();
        let zs = outcome.metrics.output("zs").unwrap();
        assert!(zs.overshoot.is_some() && zs.settling_time.is_some());
    }

    #[test]
    fn a_road_for_a_model_without_one_is_refused() {
        let e = timing(NO_ROAD, RoadSpec::bump(), options(1e-3, 1.0)).unwrap_err();
        assert!(matches!(e, PlanError::NoRoad { .. }), "{e}");
        assert!(timing(NO_ROAD, RoadSpec::flat(), options(1e-3, 1.0)).is_ok());
        // A plan built by hand (as the command line builds it) goes through the same check.
        let plant = plant(NO_ROAD);
        let flat = plant
            .run_plan(
                &RoadSpec::flat(),
                &ControllerSpec::passive(),
                options(1e-3, 1.0),
            )
            .unwrap();
        let road = RoadSpec::bump()
            .input(plant.model(), plant.parameters().values(), 1.0)
            .unwrap();
        let plan = RunPlan { road, ..flat };
        let err = plant
            .simulate_plan(&plan, Trajectory::default())
            .unwrap_err();
        assert!(matches!(err, crate::Error::NoRoad { .. }), "{err}");
    }

    #[test]
    fn a_step_longer_than_the_bump_or_not_dividing_the_duration_is_refused() {
        let e = timing(CAR, RoadSpec::bump(), options(10.0, 5.0)).unwrap_err();
        assert!(
            matches!(e, PlanError::StepLongerThanEvent { length, .. } if length == 0.25),
            "{e}"
        );
        let e = timing(CAR, RoadSpec::bump(), options(0.03, 5.0)).unwrap_err();
        match e {
            PlanError::StepDoesNotDivide {
                steps,
                end,
                suggested,
                ..
            } => {
                // 5 / 0.03 = 166.67 rounds to 167 steps, 5.01 s; 0.025 divides 5 exactly (200 steps).
                assert_eq!(steps, 167);
                assert!((end - 5.01).abs() < 1e-12, "{end}");
                assert_eq!(suggested, 0.025);
            }
            other => panic!("{other}"),
        }
        for (dt, duration) in [(1e-4, 5.0), (1e-3, 0.6), (0.2, 1.0), (3e-4, 0.9)] {
            assert!(
                timing(CAR, RoadSpec::bump(), options(dt, duration)).is_ok(),
                "dt {dt}, duration {duration}"
            );
        }
        // Without an event only the division is checked.
        assert!(timing(CAR, RoadSpec::flat(), options(10.0, 5.0)).is_err());
        assert!(timing(CAR, RoadSpec::flat(), options(2.5, 5.0)).is_ok());
    }
}
