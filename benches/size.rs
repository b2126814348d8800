//! How qov scales with the size of a model: a chain of N masses in series, each pair joined by a spring
//! and a damper, the first on a tyre spring to the road (the .qov text is generated here). For N = 10 and
//! 100, and with `QOV_BENCH_LARGE=1` in the environment also 500 and 1000:
//!
//! - `check`: load, validate and assemble the model text (`Plant::from_text`), what `qov check` does;
//! - `modes`: the numeric system and every mode with its shape (`Plant::modes`), what `qov modes` does;
//! - `freq`: the response of every output to the road at 1000 log-spaced frequencies, 0.1-100 Hz
//!   (`Plant::frequency_response`: the stability check, the Hessenberg reduction and the sweep).
//!
//! `modes` and `freq` start from a loaded plant, so they do not include `check`'s time.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use qov::Plant;
use qov::core::freq::frequency::{Spacing, grid};
use std::hint::black_box;

/// The chain's text: `n` masses of 50 kg, springs of 1e5 N/m and dampers of 300 N s/m between
/// neighbours, a tyre of 2e5 N/m under the first, two outputs.
fn chain(n: usize) -> String {
    let mut text = format!(
        "model chain_{n} \"{n} masses in series on a tyre spring\"\nparam m = 50 kg\n\
         param k = 100000 N/m\nparam c = 300 N*s/m\nparam kt = 200000 N/m\n"
    );
    for i in 1..=n {
        text += &format!("mass m{i} dof = z{i} mass = m\n");
    }
    text += "road zr\nspring tyre = kt m1 -- zr\n";
    for i in 2..=n {
        text += &format!(
            "spring k{i} = k m{} -- m{i}\ndamper c{i} = c m{} -- m{i}\n",
            i - 1,
            i - 1
        );
    }
    text += &format!(
        "output top_acceleration = acceleration(m{n})\noutput tyre_deflection = deflection(m1, zr)\n"
    );
    text
}

fn sizes() -> Vec<usize> {
    if std::env::var_os("QOV_BENCH_LARGE").is_some_and(|v| v == "1") {
        vec![10, 100, 500, 1000]
    } else {
        vec![10, 100]
    }
}

fn bench(c: &mut Criterion) {
    let frequencies = grid(0.1, 100.0, 1000, Spacing::Log).expect("a valid grid");
    let mut group = c.benchmark_group("chain");
    group.sample_size(10);
    for n in sizes() {
        let text = chain(n);
        group.bench_with_input(BenchmarkId::new("check", n), &text, |b, text| {
            b.iter(|| Plant::from_text("chain.qov", black_box(text)).expect("the chain loads"))
        });
        let plant = Plant::from_text("chain.qov", &text).expect("the chain loads");
        group.bench_with_input(BenchmarkId::new("modes", n), &plant, |b, plant| {
            b.iter(|| {
                let modes = plant.modes().expect("the chain's modes");
                assert_eq!(2 * modes.modes.len() + modes.overdamped.len(), 2 * n);
                modes
            })
        });
        group.bench_with_input(BenchmarkId::new("freq", n), &plant, |b, plant| {
            b.iter(|| {
                plant
                    .frequency_response("zr", black_box(&frequencies))
                    .expect("the chain's response")
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion draws them with plotters, whose text needs a font registered with it.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
