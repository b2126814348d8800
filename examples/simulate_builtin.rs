//! Simulate a built-in model with skyhook control and print its metrics.
//!
//! `cargo run --release --example simulate_builtin`
#![forbid(unsafe_code)]

use qov::{Controller, Options, Plant, Road};

fn main() -> qov::Result<()> {
    let plant = Plant::builtin("quarter-7dof")?.set("ksp", 25_000.0)?;
    let passive = plant.simulate(Road::bump(), Controller::passive(), Options::default())?;
    let skyhook = plant.simulate(
        Road::bump(),
        Controller::skyhook(5_000.0),
        Options::default(),
    )?;

    println!("quarter-7dof over the paper's 3 cm bump, ksp = 25 000 N/m");
    println!(
        "{:<6} {:>14} {:>14}",
        "output", "passive peak", "skyhook peak"
    );
    for name in ["z1", "z4", "zst", "zsp", "zu"] {
        let (p, s) = (
            passive.metrics().output(name)?,
            skyhook.metrics().output(name)?,
        );
        println!(
            "{name:<6} {:>12.2} mm {:>12.2} mm",
            1e3 * p.peak,
            1e3 * s.peak
        );
    }
    if let (Some(p), Some(s)) = (&passive.metrics().iso2631, &skyhook.metrics().iso2631) {
        println!(
            "ISO 2631-1 a_w at {}: passive {:.3} m/s^2, skyhook {:.3} m/s^2",
            p.location, p.evaluation.a_w, s.evaluation.a_w
        );
    }
    println!(
        "largest skyhook force: {:.0} N ({} engine)",
        skyhook.metrics().max_force,
        skyhook.engine().name()
    );
    Ok(())
}

#[test]
fn runs() {
    main().unwrap();
}
