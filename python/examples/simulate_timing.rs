//! The Rust side of `benches/overhead.py`: the same runs through `qov::Plant::simulate` directly, the
//! median wall time of each (`cargo run --release --example simulate_timing` in `python/`).

use qov::{Controller, Options, Plant, Road};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), qov::Error> {
    let plant = Plant::builtin("quarter-7dof")?;
    for (label, duration, repeat) in [("1 step", 1e-4, 200), ("10 s", 10.0, 5)] {
        let options = Options {
            dt: 1e-4,
            duration,
            ..Options::default()
        };
        let mut times = Vec::new();
        for _ in 0..repeat {
            let start = Instant::now();
            let run = plant.simulate(Road::bump(), Controller::passive(), options)?;
            times.push(start.elapsed().as_secs_f64());
            assert!(!run.trajectory().is_empty());
        }
        println!("{label:8} Plant::simulate {:9.3} ms", 1e3 * median(times));
    }
    Ok(())
}
