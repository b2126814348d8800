//! A parameter sweep into a CSV: the skyhook gain against the suspension stiffness, one row per run, on
//! every core and on the batched kernel (as `qov sweep` runs it).
//!
//! `cargo run --release --example sweep_csv -- sweep.csv` (stdout without a path).
#![forbid(unsafe_code)]

use qov::core::study::sweep::SweepStudy;
use qov::core::time::controller_spec::ControllerKind;
use qov::{Controller, Options, Plant, Road};
use std::io::Write as _;

/// The study: 3 stiffnesses x 4 gains over the paper's bump, three metrics per run.
fn study() -> SweepStudy {
    SweepStudy {
        vary: vec!["ksp=15000:25000:3".into(), "csky=500:4000:4".into()],
        road: Road::bump(),
        // Skyhook, its gain the varied `csky`.
        controller: Controller {
            kind: Some(ControllerKind::Skyhook),
            ..Controller::default()
        },
        options: Options {
            duration: 2.0,
            ..Options::default()
        },
        metrics: vec![
            "zsp.peak_acceleration".into(),
            "suspension.min".into(),
            "suspension.max".into(),
        ],
        ..SweepStudy::default()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rows = Plant::builtin("quarter-2dof")?.sweep(&study())?;
    eprintln!("{} runs on the {} kernel", rows.len(), rows.kernel());
    let csv = rows.csv();
    match std::env::args().nth(1) {
        Some(path) => std::fs::write(path, csv)?,
        None => std::io::stdout().write_all(csv.as_bytes())?,
    }
    Ok(())
}

#[test]
fn runs() {
    let rows = Plant::builtin("quarter-2dof")
        .unwrap()
        .sweep(&study())
        .unwrap();
    assert_eq!(rows.len(), 3 * 4);
    // Row 5 is the second stiffness with the second gain (the first range varies slowest).
    assert_eq!(rows.rows()[5].values, [20_000.0, 1_666.6666666666667]);
    assert!(rows.csv().lines().any(|l| l.starts_with("run,ksp,csky,")));
}
