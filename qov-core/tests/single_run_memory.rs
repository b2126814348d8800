//! A run too long to record within the trajectory memory limit is measured when it records nothing
//! ([`Plant::simulate_summary`]): its metrics are those of a short recorded run of the same road.

use qov_core::Plant;
use qov_core::time::controller_spec::ControllerSpec;
use qov_core::time::road_spec::RoadSpec;
use qov_core::time::simulate::{Integrator, Options, SimulateError, set_max_trajectory_bytes};

const QUARTER_2DOF: &str = include_str!("../../models/quarter-2dof.qov");

fn plant(text: &str) -> Plant {
    Plant::from_text("model.qov", text).unwrap()
}

fn options(duration: f64, dt: f64, integrator: Integrator) -> Options {
    Options {
        dt,
        duration,
        integrator,
    }
}

#[test]
fn a_run_too_long_to_record_is_measured_when_nothing_is_recorded() {
    // 200 s at 1 ms: 200 002 samples of 17 values (27 MB) to record, against a limit of 1 MiB set in
    // this process (this file's only test: the limit holds for every thread).
    set_max_trajectory_bytes(1 << 20);
    let plant = plant(QUARTER_2DOF);
    let o = options(200.0, 1e-3, Integrator::Zoh);
    let err = plant
        .simulate(RoadSpec::bump(), ControllerSpec::passive(), o)
        .unwrap_err();
    assert!(
        matches!(
            err,
            qov_core::Error::Simulate(SimulateError::TooMuchMemory {
                samples: 200_002,
                values: 17,
                ..
            })
        ),
        "{err}"
    );
    let summary = plant
        .simulate_summary(RoadSpec::bump(), ControllerSpec::passive(), o)
        .unwrap();
    // The body rises over the bump and comes back to rest: the same peak as a short recorded run.
    set_max_trajectory_bytes(qov_core::time::simulate::DEFAULT_MAX_TRAJECTORY_BYTES);
    let short = plant
        .simulate(
            RoadSpec::bump(),
            ControllerSpec::passive(),
            options(4.0, 1e-3, Integrator::Zoh),
        )
        .unwrap();
    let (long, short) = (
        summary.metrics().output("zsp").unwrap(),
        short.metrics().output("zsp").unwrap(),
    );
    assert_eq!(long.peak.to_bits(), short.peak.to_bits());
    // Every one of the 200 001 samples was measured.
    let duration = summary
        .metrics()
        .iso2631
        .as_ref()
        .unwrap()
        .evaluation
        .duration;
    assert!((duration - 200.001).abs() < 1e-9, "{duration}");
}
