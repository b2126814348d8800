//! The numbers of a parameter set: every workflow refuses non-finite or out-of-range matrices before it
//! iterates on them, naming the entry and the parameters; a passive plant that is not stable or whose
//! modes are not resolved is an error in the analyses that rest on A's eigenvalues; large but finite
//! stiffness ratios are the same in a model file and through `set`. Each case is a small model and ends
//! within seconds (before the check, several of them never ended).

use qov_core::Plant;
use qov_core::freq::sine_sweep::SweepOptions;
use qov_core::freq::spectral::RoadSpectrum;
use qov_core::system::numeric::{EntryFault, NumericError};
use qov_core::time::controller_spec::ControllerSpec;
use qov_core::time::road::RoadClass;
use qov_core::time::road_spec::RoadSpec;
use qov_core::time::simulate::{Integrator, Options};
use std::time::{Duration, Instant};

fn quarter(ms: &str, kt: &str) -> String {
    format!(
        "model quarter\nparam ms = {ms} kg\nparam mu = 40 kg\nparam ks = 20000 N/m\n\
         param cs = 1500 N*s/m\nparam kt = {kt} N/m\nmass body dof = zs mass = ms\n\
         mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\ndamper cs body -- wheel\n\
         spring kt wheel -- zr\nactuator fd body -- wheel\n"
    )
}

fn plant(text: &str) -> Plant {
    Plant::from_text("quarter.qov", text).unwrap_or_else(|e| panic!("{e}"))
}

/// The numeric error inside a refused call, and a check that the call was quick.
fn numbers<T: std::fmt::Debug>(started: Instant, result: qov_core::Result<T>) -> NumericError {
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "took {:?}",
        started.elapsed()
    );
    match result.unwrap_err() {
        qov_core::Error::Numbers(e) => *e,
        qov_core::Error::Modal(qov_core::freq::modal::ModalError::Numbers(e)) => *e,
        qov_core::Error::Frequency(qov_core::freq::frequency::FrequencyError::Numbers(e)) => *e,
        qov_core::Error::Simulate(qov_core::time::simulate::SimulateError::Numbers(e)) => *e,
        other => panic!("not a numeric error: {other}"),
    }
}

fn assert_entry(e: &NumericError, want: (&str, &str, &str), fault: EntryFault, parameter: &str) {
    match e {
        NumericError::Entry {
            matrix,
            row,
            column,
            fault: f,
            parameters,
            ..
        } => {
            assert_eq!((*matrix, row.as_str(), column.as_str()), want, "{e}");
            assert_eq!(*f, fault, "{e}");
            assert!(parameters.iter().any(|(n, _)| n == parameter), "{e}");
        }
        other => panic!("{other}"),
    }
    let text = e.to_string();
    assert!(
        text.contains(&format!("{}[{}, {}]", want.0, want.1, want.2)),
        "{text}"
    );
    assert!(text.contains(&format!("{parameter} = ")), "{text}");
}

#[test]
fn every_workflow_refuses_an_infinite_entry_by_name_without_iterating_on_it() {
    // ks / ms with ms = 1e-320 is infinite: RK4's step check spun in its eigenvalue iteration on it.
    for p in [
        plant(&quarter("400", "180000")).set("ms", 1e-320).unwrap(),
        plant(&quarter("1e-320", "180000")),
    ] {
        let want = ("A", "zs_dot", "zs");
        for integrator in [Integrator::Rk4, Integrator::Zoh] {
            let options = Options {
                integrator,
                duration: 0.6,
                ..Options::default()
            };
            let t = Instant::now();
            let r = p.simulate(RoadSpec::bump(), ControllerSpec::passive(), options);
            assert_entry(&numbers(t, r), want, EntryFault::NonFinite, "ms");
        }
        let t = Instant::now();
        assert_entry(&numbers(t, p.modes()), want, EntryFault::NonFinite, "ms");
        let t = Instant::now();
        let r = p.frequency_response("zr", &[1.0, 10.0]);
        assert_entry(&numbers(t, r), want, EntryFault::NonFinite, "ms");
        let t = Instant::now();
        let r = p.random_road_rms(&RoadSpectrum::new(RoadClass::C, 20.0));
        assert_entry(&numbers(t, r), want, EntryFault::NonFinite, "ms");
        let t = Instant::now();
        let r = p.sine_sweep(&ControllerSpec::passive(), &[1.0], &SweepOptions::default());
        assert_entry(&numbers(t, r), want, EntryFault::NonFinite, "ms");
    }
}

#[test]
fn an_overflowing_or_vanishing_entry_is_refused_by_every_workflow_alike() {
    // kt = 1e300: (ks + kt) / mu = 2.5e298 is finite, but its square is not. ms = 1e308: ks / ms = 2e-304
    // is lost beside kt / mu = 4500 (the modes had a positive real eigenvalue, exit 0).
    for (set, value, want, fault) in [
        ("kt", 1e300, ("A", "zu_dot", "zu"), EntryFault::TooLarge),
        ("ms", 1e308, ("A", "zs_dot", "zs"), EntryFault::TooSmall),
    ] {
        let p = plant(&quarter("400", "180000")).set(set, value).unwrap();
        let t = Instant::now();
        assert_entry(&numbers(t, p.modes()), want, fault, set);
        let t = Instant::now();
        let r = p.simulate(
            RoadSpec::bump(),
            ControllerSpec::passive(),
            Options::default(),
        );
        assert_entry(&numbers(t, r), want, fault, set);
        let t = Instant::now();
        assert_entry(
            &numbers(t, p.frequency_response("zr", &[1.0])),
            want,
            fault,
            set,
        );
    }
}

#[test]
fn a_mode_lost_in_the_rounding_of_a_stiff_tyre_is_an_error_in_the_analyses() {
    // kt = 1e40: every entry in range, but the body's 1.1 Hz mode is far below the rounding of A's
    // eigenvalues (1e3 eps ||A_balanced|| ~ 5e6 1/s); the modes showed a wrong body mode.
    let p = plant(&quarter("400", "180000")).set("kt", 1e40).unwrap();
    for e in [
        numbers(Instant::now(), p.modes()),
        numbers(Instant::now(), p.frequency_response("zr", &[1.0])),
    ] {
        match &e {
            NumericError::Unresolved { dof, .. } | NumericError::Unstable { dof, .. } => {
                assert_eq!(dof, "zs", "{e}")
            }
            other => panic!("{other}"),
        }
    }
}

#[test]
fn a_large_finite_stiffness_ratio_is_the_same_in_a_file_and_through_set() {
    // kt / ks = 5e9: the file was refused ("no restoring stiffness") while `set` computed.
    let in_file = plant(&quarter("400", "1e14"));
    let set = plant(&quarter("400", "180000")).set("kt", 1e14).unwrap();
    let (a, b) = (in_file.modes().unwrap(), set.modes().unwrap());
    assert_eq!(a, b);
    // The body's mode is the closed form's: sqrt(ks / ms) for a rigid tyre, damped by cs.
    let body = a.dominated_by("zs").unwrap();
    let (k, c, m): (f64, f64, f64) = (20000.0, 1500.0, 400.0);
    let wn = (k / m).sqrt();
    assert!(
        (body.frequency_hz - wn / (2.0 * std::f64::consts::PI)).abs() < 1e-6,
        "{body:?}"
    );
    assert!(
        (body.damping_ratio - c / (2.0 * (k * m).sqrt())).abs() < 1e-6,
        "{body:?}"
    );
}
