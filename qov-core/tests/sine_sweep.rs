//! The controller-in-the-loop sine sweep (`qov_core::freq::sine_sweep`) against the linear frequency response:
//! with the passive controller a linear model's steady-state amplitude ratios and first-harmonic phases are
//! |H(jw)| and arg H(jw), which `qov_core::freq::frequency` computes independently (Hessenberg solve, no time
//! stepping). Also: road delays, detection of periodicity and its failure, progress, errors.
//!
//! Run with `--nocapture` to see the largest deviations found.

mod common;
use qov_core::freq::frequency::{LinearResponse, Spacing, grid};
use qov_core::freq::sine_sweep::{self, SweepError, SweepOptions};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;
use qov_core::system::state_space::RuntimeModel;
use qov_core::time::control::{Law, Limits, Passive, SkyhookVariant, Suspension};
use qov_core::time::simulate::Integrator;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Loaded {
    model: qov_core::Model,
    params: ParameterSet,
    numeric: NumericSystem,
    runtime: RuntimeModel,
}

fn load(name: &str, text: &str) -> Loaded {
    let model = common::model(name, text);
    let symbolic = common::system(&model);
    let params = ParameterSet::defaults(&model);
    Loaded {
        numeric: NumericSystem::new(&symbolic, &params),
        runtime: RuntimeModel::new(&symbolic, &params),
        model,
        params,
    }
}

fn quarter_7dof() -> Loaded {
    load(
        "quarter-7dof.qov",
        include_str!("../../models/quarter-7dof.qov"),
    )
}

/// The largest relative deviation of the sweep's amplitude ratios from |H| and of its phases from arg H
/// (degrees), over every output and frequency; panics past the tolerances.
fn compare_with_linear(
    loaded: &Loaded,
    frequencies: &[f64],
    options: &SweepOptions,
    amplitude_tolerance: f64,
    phase_tolerance_deg: f64,
) -> (f64, f64) {
    let delays = sine_sweep::road_delays(&loaded.model, loaded.params.values()).unwrap();
    let sweep = sine_sweep::run(
        &loaded.runtime,
        &delays,
        &Passive,
        frequencies,
        options,
        None,
    )
    .unwrap();
    assert!(sweep.all_converged(), "{:?}", sweep.not_converged());
    let linear = LinearResponse::new(&loaded.numeric)
        .unwrap()
        .road_profile_sweep(&delays, frequencies)
        .unwrap();
    assert_eq!(sweep.outputs, linear.outputs);
    let (mut worst_amplitude, mut worst_phase) = (0.0f64, 0.0f64);
    for (o, name) in sweep.outputs.iter().enumerate() {
        for (i, f) in frequencies.iter().enumerate() {
            let h = linear.values[o][i];
            let a = sweep.amplitude_ratio[o][i];
            let relative = (a - h.norm()).abs() / h.norm();
            let harmonic = sweep.first_harmonic[o][i];
            let phase = (harmonic / h).arg().to_degrees().abs();
            assert!(
                relative <= amplitude_tolerance,
                "{name} at {f} Hz: sweep {a} vs linear {} ({:.3e})",
                h.norm(),
                relative
            );
            assert!(
                phase <= phase_tolerance_deg,
                "{name} at {f} Hz: phase {phase} deg off"
            );
            // The first harmonic's magnitude is the amplitude ratio for a sinusoidal response.
            assert!((harmonic.norm() - a).abs() <= amplitude_tolerance * a);
            worst_amplitude = worst_amplitude.max(relative);
            worst_phase = worst_phase.max(phase);
        }
    }
    (worst_amplitude, worst_phase)
}

#[test]
fn passive_sweep_agrees_with_the_linear_response_within_one_percent() {
    let loaded = quarter_7dof();
    // Every one of the 15 outputs at 40 frequencies, with both integrators, at dt <= 1 ms (the default
    // 0.1 ms is for switching controllers; a linear model needs no less, and this keeps a debug build's
    // test quick); then a few frequencies at the default settings. The requirement is 1 %.
    let frequencies = grid(0.3, 20.0, 40, Spacing::Log).unwrap();
    let coarse = SweepOptions {
        max_dt: 1e-3,
        ..SweepOptions::default()
    };
    let rk4 = compare_with_linear(&loaded, &frequencies, &coarse, 0.01, 0.5);
    let zoh = compare_with_linear(
        &loaded,
        &frequencies,
        &SweepOptions {
            integrator: Integrator::Zoh,
            ..coarse.clone()
        },
        0.01,
        0.5,
    );
    let default = compare_with_linear(
        &loaded,
        &[0.5, 1.0, 2.0, 4.7, 10.0, 20.0],
        &SweepOptions::default(),
        0.01,
        0.5,
    );
    eprintln!(
        "quarter-7dof passive sweep vs linear, 15 outputs: largest deviation over 40 frequencies 0.3-20 Hz \
         at dt <= 1 ms: rk4 {:.2e} (phase {:.2e} deg), zoh {:.2e} (phase {:.2e} deg); over 6 frequencies \
         at the default dt <= 0.1 ms: rk4 {:.2e} (phase {:.2e} deg)",
        rk4.0, rk4.1, zoh.0, zoh.1, default.0, default.1
    );
    // Tighter than required, to catch a regression in the read-off or the detection of periodicity. RK4:
    // the remaining transient (tolerance 1e-6) and the parabolic peak refinement. The hold integrator: its
    // road is the linear interpolation of the sine, which puts the wheel acceleration off by about
    // kt dt^2 / (12 mu) = 3.75e-4 at dt = 1 ms (f < 5 Hz).
    assert!(rk4.0 < 1e-5 && default.0 < 1e-5, "{rk4:?} {default:?}");
    assert!(zoh.0 < 4.5e-4, "{zoh:?}");
}

#[test]
fn delayed_road_channels_match_the_sum_of_the_channels_responses() {
    // The half car: the rear road is the front one delayed by (a + b) / speed = 0.105 s.
    let loaded = load("half-car.qov", include_str!("../../models/half-car.qov"));
    let delays = sine_sweep::road_delays(&loaded.model, loaded.params.values()).unwrap();
    assert_eq!(delays.len(), 2);
    assert!((delays[1] - 2.1 / 20.0).abs() < 1e-15 && delays[0] == 0.0);
    // 4.76 Hz: the delay is half a period, the pitch response is at its largest and heave cancels.
    let frequencies = [0.8, 1.7, 4.7619, 9.0, 13.0];
    let (amplitude, phase) =
        compare_with_linear(&loaded, &frequencies, &SweepOptions::default(), 1e-5, 1e-3);
    eprintln!(
        "half-car with delayed rear road: largest deviation {amplitude:.2e}, phase {phase:.2e} deg"
    );
}

/// A mass on a spring to the road, no damper: a transient never decays.
const UNDAMPED: &str = r#"
model undamped "a mass on a spring to the road"
param m = 10 kg
param k = 4000 N/m
mass body dof = x mass = m
road y
spring k body -- y
"#;

#[test]
fn a_response_that_never_becomes_periodic_is_reported_not_faked() {
    let loaded = load("undamped.qov", UNDAMPED);
    let options = SweepOptions {
        max_duration: 20.0,
        ..SweepOptions::default()
    };
    let sweep = sine_sweep::run(
        &loaded.runtime,
        &[0.0],
        &Passive,
        &[1.0, 5.0],
        &options,
        None,
    )
    .unwrap();
    assert!(!sweep.all_converged());
    assert_eq!(sweep.not_converged(), vec![1.0, 5.0]);
    for c in &sweep.convergence {
        assert!(!c.converged && c.residual > options.tolerance, "{c:?}");
        assert!(c.simulated_time() >= 20.0 - 1e-9, "{c:?}");
    }
    // A low frequency still gets its minimum number of periods (and one more to read it off).
    let slow = sine_sweep::run(&loaded.runtime, &[0.0], &Passive, &[0.5], &options, None).unwrap();
    assert_eq!(slow.convergence[0].periods, options.min_periods + 1);
    assert!(!slow.convergence[0].converged);
}

#[test]
fn progress_is_reported_once_per_frequency() {
    let loaded = quarter_7dof();
    let frequencies = grid(1.0, 10.0, 9, Spacing::Log).unwrap();
    let calls = AtomicUsize::new(0);
    let highest = AtomicUsize::new(0);
    let progress = |done: usize, total: usize| {
        assert_eq!(total, 9);
        calls.fetch_add(1, Ordering::Relaxed);
        highest.fetch_max(done, Ordering::Relaxed);
    };
    let skyhook = Suspension::new(
        &loaded.model,
        loaded.params.values(),
        Law::Skyhook {
            gain: 5000.0,
            variant: SkyhookVariant::Classical,
        },
        Limits::default(),
    )
    .unwrap();
    let sweep = sine_sweep::run(
        &loaded.runtime,
        &[0.0],
        &skyhook,
        &frequencies,
        &SweepOptions::default(),
        Some(&progress),
    )
    .unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), 9);
    assert_eq!(highest.load(Ordering::Relaxed), 9);
    assert!(sweep.all_converged(), "{:?}", sweep.convergence);
    assert_eq!(sweep.frequency_hz, frequencies);
    // The same frequency alone gives the same numbers (the sweep's order and threads do not matter).
    let alone = sine_sweep::run_frequency(
        &loaded.runtime,
        &[0.0],
        skyhook.clone(),
        frequencies[4],
        &SweepOptions::default(),
    )
    .unwrap();
    let zsp = sweep.outputs.iter().position(|o| o == "zsp").unwrap();
    assert_eq!(alone.amplitude_ratio[zsp], sweep.amplitude_ratio[zsp][4]);
}

#[test]
fn bad_settings_are_errors() {
    let loaded = quarter_7dof();
    let run = |frequencies: &[f64], delays: &[f64], options: &SweepOptions| {
        sine_sweep::run(
            &loaded.runtime,
            delays,
            &Passive,
            frequencies,
            options,
            None,
        )
        .unwrap_err()
    };
    let default = SweepOptions::default();
    assert!(matches!(
        run(&[1.0, 0.0], &[0.0], &default),
        SweepError::BadFrequency { value } if value == 0.0
    ));
    assert!(matches!(
        run(&[1.0], &[0.0, 0.1], &default),
        SweepError::DelayCount {
            expected: 1,
            found: 2
        }
    ));
    assert!(matches!(
        run(&[1.0], &[-1.0], &default),
        SweepError::Road(_)
    ));
    let e = run(
        &[1.0],
        &[0.0],
        &SweepOptions {
            amplitude: -0.01,
            ..default.clone()
        },
    );
    assert!(e.to_string().contains("amplitude"), "{e}");
    // 1e-4 Hz at dt <= 1 ms: ten million steps a period.
    let e = run(&[1e-4], &[0.0], &default);
    assert!(matches!(e, SweepError::TooManySteps { .. }), "{e}");
    let mut wrong = qov_core::freq::frequency::OutputRow::of(&loaded.numeric, 0);
    wrong.c.pop();
    let e = run(
        &[1.0],
        &[0.0],
        &SweepOptions {
            extra_outputs: vec![wrong],
            ..default
        },
    );
    assert!(matches!(e, SweepError::OutputShape { .. }), "{e}");
}

#[test]
fn a_skyhook_point_does_not_depend_on_the_frequencies_swept_with_it() {
    // Near 2.69 Hz on the 400-point grid of `qov freq` the on-off skyhook has several attracting orbits:
    // in the 400-point sweep with each frequency started from its lower neighbour's periodic state instead
    // of rest, the wheel acceleration amplitude there moved by 6 %. Every frequency starts from rest, so a
    // frequency swept among its neighbours gives exactly the numbers it gives alone.
    let loaded = quarter_7dof();
    let grid = grid(0.1, 20.0, 400, Spacing::Log).unwrap();
    let at = grid
        .iter()
        .position(|f| (f - 2.6928622156152175).abs() < 1e-9)
        .unwrap();
    let frequencies = &grid[at - 3..=at];
    let skyhook = Suspension::new(
        &loaded.model,
        loaded.params.values(),
        Law::Skyhook {
            gain: 5000.0,
            variant: SkyhookVariant::Classical,
        },
        Limits::default(),
    )
    .unwrap();
    let options = SweepOptions::default();
    let sweep = sine_sweep::run(
        &loaded.runtime,
        &[0.0],
        &skyhook,
        frequencies,
        &options,
        None,
    )
    .unwrap();
    assert!(sweep.all_converged(), "{:?}", sweep.convergence);
    let alone = sine_sweep::run_frequency(
        &loaded.runtime,
        &[0.0],
        skyhook.clone(),
        frequencies[3],
        &options,
    )
    .unwrap();
    for (o, name) in sweep.outputs.iter().enumerate() {
        assert_eq!(
            alone.amplitude_ratio[o], sweep.amplitude_ratio[o][3],
            "{name} at {} Hz",
            frequencies[3]
        );
        assert_eq!(
            alone.first_harmonic[o], sweep.first_harmonic[o][3],
            "{name}"
        );
    }
    assert_eq!(alone.convergence, sweep.convergence[3]);
}
