//! `Plant::sweep`: each row of a small study is the metrics `Plant::simulate` gives for that run's
//! settings (to the bit on the scalar kernel, to 1e-9 relative on the batched one), and a varied name
//! that is neither a parameter nor a controller gain is an error.

use qov::core::study::sweep::{Kernel, SweepStudy, SweepStudyError};
use qov::core::time::metrics::Metrics;
use qov::{Controller, Error, Options, Plant, Road};

const METRICS: [&str; 5] = [
    "zsp.peak",
    "zsp.rms",
    "zsp.peak_acceleration",
    "zsp.rms_acceleration",
    "max_force",
];

fn options() -> Options {
    Options {
        dt: 1e-3,
        duration: 1.0,
        ..Options::default()
    }
}

/// One run's metrics, `None` where undefined.
type Row = Vec<Option<f64>>;

/// Skyhook on quarter-7dof, csky x ksp: six runs.
fn study(kernel: Kernel) -> SweepStudy {
    SweepStudy {
        vary: vec!["csky=1000:8000:3".into(), "ksp=15000:30000:2".into()],
        controller: Controller {
            kind: Some(qov::core::time::controller_spec::ControllerKind::Skyhook),
            ..Controller::default()
        },
        options: options(),
        metrics: METRICS.iter().map(|m| m.to_string()).collect(),
        kernel,
        ..SweepStudy::default()
    }
}

/// The selected metrics of one `Plant::simulate` run, in `METRICS` order.
fn expected(m: &Metrics) -> Row {
    let zsp = m.output("zsp").unwrap();
    vec![
        Some(zsp.peak),
        Some(zsp.rms),
        zsp.peak_acceleration,
        zsp.rms_acceleration,
        Some(m.max_force),
    ]
}

/// Every row of a sweep of quarter-7dof on `kernel`, beside the metrics `simulate` gives for its run.
fn rows_and_simulations(kernel: Kernel) -> Vec<(Row, Row)> {
    let plant = Plant::builtin("quarter-7dof").unwrap();
    let rows = plant.sweep(&study(kernel)).unwrap();
    assert_eq!(rows.names(), ["csky", "ksp"]);
    assert_eq!(rows.metrics(), METRICS);
    assert_eq!(rows.len(), 6);
    let name = match kernel {
        Kernel::Scalar => "scalar",
        _ => "batched",
    };
    assert_eq!(rows.kernel(), name);
    rows.iter()
        .enumerate()
        .map(|(i, row)| {
            assert_eq!(row.run, i);
            let (csky, ksp) = (row.values[0], row.values[1]);
            let run = plant
                .clone()
                .set("ksp", ksp)
                .unwrap()
                .simulate(Road::bump(), Controller::skyhook(csky), options())
                .unwrap();
            (row.metrics.clone(), expected(run.metrics()))
        })
        .collect()
}

#[test]
fn the_scalar_kernel_gives_simulate_s_metrics_to_the_bit() {
    for (row, simulated) in rows_and_simulations(Kernel::Scalar) {
        assert_eq!(row, simulated);
    }
}

#[test]
fn the_batched_kernel_gives_simulate_s_metrics_to_rounding() {
    for (row, simulated) in rows_and_simulations(Kernel::Auto) {
        for ((got, want), name) in row.iter().zip(&simulated).zip(METRICS) {
            let (got, want) = (got.unwrap(), want.unwrap());
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(got.abs()) + 1e-15,
                "{name}: {got} against {want}"
            );
        }
    }
}

#[test]
fn a_wrong_varied_name_is_an_error() {
    let plant = Plant::builtin("quarter-7dof").unwrap();
    let mut study = study(Kernel::Auto);
    study.vary = vec!["kspp=15000:30000:2".into()];
    match plant.sweep(&study) {
        Err(Error::Sweep(SweepStudyError::UnknownVaried { name, hint, .. })) => {
            assert_eq!(name, "kspp");
            assert!(hint.is_some_and(|h| h.contains("ksp")));
        }
        other => panic!("expected an unknown varied name, got {other:?}"),
    }
}
