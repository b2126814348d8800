//! Linear frequency response of quarter-7dof at 2000 frequencies: the Hessenberg-reduced O(n^2) solve per
//! frequency (`qov_core::freq::frequency::LinearResponse`) against a dense complex LU of (jw I - A) per frequency,
//! the O(n^3) baseline a user would write with nalgebra. All compute every output (15) for the road input;
//! `hessenberg` solves one frequency at a time (`response_into`), `hessenberg_batched` eight at once (`sweep`,
//! result vectors included).
//! Prints ns per frequency of each and their ratio, measured in the same run.
//!
//! Then the controller-in-the-loop sine sweep (`qov_core::freq::sine_sweep`): 400 log-spaced frequencies
//! 0.1-20 Hz on the generated `Quarter7Dof`, classical skyhook at csky = 5000 Ns/m, zr = 0.015 sin(w t),
//! default settings (RK4, dt <= 1e-4 s, periodicity detected per frequency), on all cores (rayon) and on
//! one; prints the wall time, the steps and ns per step.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Complex, DMatrix, DVector};
use qov::core::assembly::assemble;
use qov::core::freq::frequency::{LinearResponse, Spacing, Workspace, grid};
use qov::core::freq::sine_sweep::{self, SweepOptions, SweepResult};
use qov::core::model::ParameterSet;
use qov::core::system::NumericSystem;
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::models::builtin;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

const POINTS: usize = 2000;

fn system() -> NumericSystem {
    let b = builtin("quarter-7dof").expect("built-in model");
    let model = qov::core::load(b.file, b.text).expect("valid built-in");
    NumericSystem::new(
        &assemble(&model).expect("assembles"),
        &ParameterSet::defaults(&model),
    )
}

/// The baseline: per frequency, a dense complex LU of jw I - A, solved for the road column, then C x + D.
struct Dense {
    a: DMatrix<f64>,
    b: DVector<Complex<f64>>,
    c: DMatrix<Complex<f64>>,
    d: DVector<Complex<f64>>,
}

impl Dense {
    fn new(sys: &NumericSystem) -> Self {
        Dense {
            a: sys.a.clone(),
            b: sys.bw.column(0).map(|v| Complex::new(v, 0.0)),
            c: sys.c.map(|v| Complex::new(v, 0.0)),
            d: sys.dw.column(0).map(|v| Complex::new(v, 0.0)),
        }
    }

    fn response(&self, w: f64) -> DVector<Complex<f64>> {
        let n = self.a.nrows();
        let m = DMatrix::from_fn(n, n, |i, j| {
            Complex::new(-self.a[(i, j)], if i == j { w } else { 0.0 })
        });
        let x = m.lu().solve(&self.b).expect("regular");
        &self.c * x + &self.d
    }
}

fn sweep_fast(
    response: &LinearResponse,
    omegas: &[f64],
    ws: &mut Workspace,
    out: &mut [Complex<f64>],
) -> f64 {
    let zr = response.input("zr").unwrap();
    let mut acc = 0.0;
    for &w in omegas {
        response.response_into(zr, w, ws, out).unwrap();
        acc += out[0].re;
    }
    acc
}

fn sweep_dense(dense: &Dense, omegas: &[f64]) -> f64 {
    omegas.iter().map(|&w| dense.response(w)[0].re).sum()
}

fn best_ns_per_frequency(mut run: impl FnMut() -> f64) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..15 {
        let t = Instant::now();
        black_box(run());
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / POINTS as f64);
    }
    best
}

fn bench(c: &mut Criterion) {
    let sys = system();
    let frequencies = grid(0.1, 100.0, POINTS, Spacing::Log).unwrap();
    let omegas: Vec<f64> = frequencies.iter().map(|f| 2.0 * PI * f).collect();
    let response = LinearResponse::new(&sys).unwrap();
    let dense = Dense::new(&sys);
    let mut ws = Workspace::new(response.state_count());
    let mut out = vec![Complex::ZERO; response.outputs().len()];

    // Same answers, or the comparison means nothing.
    let zr = response.input("zr").unwrap();
    for &w in omegas.iter().step_by(97) {
        response.response_into(zr, w, &mut ws, &mut out).unwrap();
        let reference = dense.response(w);
        for (a, b) in out.iter().zip(reference.iter()) {
            assert!(
                (a - b).norm() <= 1e-9 * b.norm().max(1e-6),
                "{a} vs {b} at {w} rad/s"
            );
        }
    }

    let mut group = c.benchmark_group("frequency_response/quarter-7dof/2000");
    group.throughput(Throughput::Elements(POINTS as u64));
    group.bench_function("hessenberg", |b| {
        b.iter(|| sweep_fast(&response, black_box(&omegas), &mut ws, &mut out))
    });
    group.bench_function("hessenberg_batched", |b| {
        b.iter(|| response.sweep(zr, black_box(&frequencies)).unwrap())
    });
    group.bench_function("dense_lu", |b| {
        b.iter(|| sweep_dense(&dense, black_box(&omegas)))
    });
    group.finish();
    c.bench_function("frequency_response/quarter-7dof/reduce_once", |b| {
        b.iter(|| LinearResponse::new(black_box(&sys)).unwrap())
    });

    let fast = best_ns_per_frequency(|| sweep_fast(&response, &omegas, &mut ws, &mut out));
    let batched =
        best_ns_per_frequency(|| response.sweep(zr, &frequencies).unwrap().values[0][0].re);
    let slow = best_ns_per_frequency(|| sweep_dense(&dense, &omegas));
    let t = Instant::now();
    let mut reductions = 0;
    while t.elapsed().as_secs_f64() < 0.2 {
        black_box(LinearResponse::new(&sys).unwrap());
        reductions += 1;
    }
    let reduce = t.elapsed().as_secs_f64() * 1e9 / reductions as f64;
    println!(
        "quarter-7dof, {POINTS} frequencies, {} outputs: hessenberg {fast:.1} ns/frequency one at a time, \
         {batched:.1} ns/frequency batched ({} lanes, `sweep`); dense complex LU {slow:.1} ns/frequency; \
         ratio dense/batched {:.1}x, dense/single {:.1}x; one-off reduction {:.1} us",
        response.outputs().len(),
        qov::core::freq::frequency::LANES,
        slow / batched,
        slow / fast,
        reduce / 1e3
    );
}

fn skyhook_sweep(frequencies: &[f64]) -> SweepResult {
    let b = builtin("quarter-7dof").expect("built-in model");
    let model = qov::core::load(b.file, b.text).expect("valid built-in");
    let params = ParameterSet::defaults(&model);
    let skyhook = Suspension::new(
        &model,
        params.values(),
        Law::Skyhook {
            gain: 5000.0,
            variant: SkyhookVariant::Classical,
        },
        Limits::default(),
    )
    .expect("a valid controller");
    let system = qov::models::Quarter7Dof::default().system();
    sine_sweep::run(
        &system,
        &[0.0],
        &skyhook,
        frequencies,
        &SweepOptions::default(),
        None,
    )
    .expect("the sweep runs")
}

fn bench_sweep(c: &mut Criterion) {
    let frequencies = grid(0.1, 20.0, 400, Spacing::Log).unwrap();
    let mut group = c.benchmark_group("sine_sweep/quarter-7dof");
    group.sample_size(10);
    group.measurement_time(std::time::Duration::from_secs(40));
    group.bench_function("skyhook/400", |b| {
        b.iter(|| skyhook_sweep(black_box(&frequencies)))
    });
    group.finish();

    let timed = |threads: Option<usize>| {
        let mut best = (f64::INFINITY, 0);
        for _ in 0..3 {
            let run = || {
                let t = Instant::now();
                let result = skyhook_sweep(&frequencies);
                (t.elapsed().as_secs_f64(), result)
            };
            let (seconds, result) = match threads {
                Some(n) => rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .expect("a thread pool")
                    .install(run),
                None => run(),
            };
            assert!(result.all_converged(), "{:?}", result.not_converged());
            if seconds < best.0 {
                best = (seconds, result.total_steps());
            }
        }
        best
    };
    let (all, steps) = timed(None);
    let (one, _) = timed(Some(1));
    println!(
        "quarter-7dof controller-in-the-loop skyhook sweep, 400 frequencies 0.1-20 Hz: {all:.2} s on {} \
         threads, {one:.2} s on one ({:.1} M RK4 steps, {:.1} ns per step on one thread)",
        rayon::current_num_threads(),
        steps as f64 / 1e6,
        one * 1e9 / steps as f64
    );
}

criterion_group! {
    name = benches;
    // No plots: criterion draws them with plotters, whose text needs a font registered with it (qov registers
    // its own only for the report), so plotting would fail here.
    config = Criterion::default().without_plots();
    targets = bench, bench_sweep
}
criterion_main!(benches);
