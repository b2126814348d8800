//! Define a model with `#[derive(qov::Model)]` and compute its frequency response.
//!
//! `cargo run --release --example derive_frequency`
#![forbid(unsafe_code)]

use qov::core::freq::frequency::{LinearResponse, Spacing, grid};
use qov::core::system::state_space::StateSpace;

/// A quarter car: body on a suspension, wheel on a tyre.
#[derive(Debug, Clone, Copy, PartialEq, qov::Model)]
#[qov(mass body  dof = zs mass = ms)]
#[qov(mass wheel dof = zu mass = mu)]
#[qov(road zr)]
#[qov(spring k  body  -- wheel)]
#[qov(damper c  body  -- wheel)]
#[qov(spring kt wheel -- zr)]
#[qov(output deflection = deflection(body, wheel))]
struct QuarterCar {
    /// body mass
    #[qov(400 kg)]
    ms: f64,
    /// wheel mass
    #[qov(40 kg)]
    mu: f64,
    /// suspension stiffness
    #[qov(20000 N/m)]
    k: f64,
    /// suspension damping
    #[qov(1500 N*s/m)]
    c: f64,
    /// tyre stiffness
    #[qov(180000 N/m)]
    kt: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let car = QuarterCar {
        c: 1200.0,
        ..QuarterCar::default()
    };
    // The generated system's numeric matrices, evaluated at the struct's values.
    let numeric = car.system().numeric();
    let response = LinearResponse::new(&numeric)?;
    let frequencies = grid(0.5, 20.0, 40, Spacing::Log)?;
    let result = response.sweep(response.input("zr")?, &frequencies)?;
    let body = result.output("zs")?;
    let (peak_at, peak) = frequencies
        .iter()
        .zip(body)
        .map(|(f, h)| (*f, h.norm()))
        .fold((0.0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
    println!("|zs/zr| of the derived quarter car (c = {} Ns/m)", car.c);
    for (f, h) in frequencies.iter().zip(body).step_by(5) {
        println!("{f:>7.3} Hz  {:>8.4}", h.norm());
    }
    println!("largest on the grid: {peak:.3} at {peak_at:.2} Hz");
    Ok(())
}

#[test]
fn runs() {
    main().unwrap();
}
