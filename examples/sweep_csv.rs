//! A parameter sweep into a CSV: the skyhook gain against the suspension stiffness, one row per run.
//!
//! `cargo run --release --example sweep_csv -- sweep.csv` (stdout without a path).
#![forbid(unsafe_code)]

use qov::{Controller, Options, Plant, Road};
use std::io::Write as _;

/// The study's CSV: a header and one row per (ksp, csky) pair.
fn sweep() -> Result<String, Box<dyn std::error::Error>> {
    let plant = Plant::builtin("quarter-2dof")?;
    let options = Options {
        duration: 2.0,
        ..Options::default()
    };
    let mut csv = String::from("ksp,csky,zsp_peak_acceleration,suspension_min,suspension_max\n");
    for ksp in [15_000.0, 20_000.0, 25_000.0] {
        let variant = plant.clone().set("ksp", ksp)?;
        for csky in [0.0, 1_000.0, 2_000.0, 4_000.0] {
            let run = variant.simulate(Road::bump(), Controller::skyhook(csky), options)?;
            let m = run.metrics();
            let zsp = m.output("zsp")?;
            let deflection = m.suspension_deflection.as_ref().ok_or("no deflection")?;
            csv.push_str(&format!(
                "{ksp},{csky},{},{},{}\n",
                zsp.peak_acceleration.unwrap_or(f64::NAN),
                deflection.min,
                deflection.max
            ));
        }
    }
    Ok(csv)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let csv = sweep()?;
    match std::env::args().nth(1) {
        Some(path) => std::fs::write(&path, csv)?,
        None => std::io::stdout().write_all(csv.as_bytes())?,
    }
    Ok(())
}

#[test]
fn runs() {
    let csv = sweep().unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 4);
}
