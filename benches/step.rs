//! Derivative and RK4 step of the built-in models (2/3/7-DOF quarter cars and the full car with
//! passenger): generated code (sparse straight-line stages, and the step as one dense affine map) vs the
//! run-time evaluator vs a dense `SMatrix` product; the exact hold (ZOH) step in fixed-size arrays vs
//! `integrate::Hold` vs `SMatrix`; one closed-loop step (skyhook force from the state, then the step);
//! and the bounds of the 7-DOF kernels: the dependency-latency bound from the code's own dependency chains,
//! the scalar and SIMD throughput bounds from its operation counts, with latencies and the SIMD throughput
//! measured on this machine in the same run, and each kernel's ratio to them.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SMatrix, SVector};
use qov::core::assembly::{SymbolicSystem, assemble};
use qov::core::model::ParameterSet;
use qov::core::system::runtime::fmadd;
use qov::core::system::state_space::{Input, RuntimeModel, StateSpace};
use qov::core::time::control::{Controller, Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::integrate::{Hold, HoldStep, Rk4};
use qov::models::{FullCarPassenger, Quarter2Dof, Quarter3Dof, Quarter7Dof, builtin};
use qov_codegen::{Latencies, rk4_latency, rk4_work};
use std::hint::black_box;
use std::time::Instant;

const DT: f64 = 1e-4;

fn runtime(name: &str) -> (RuntimeModel, SymbolicSystem) {
    let b = builtin(name).expect("built-in model");
    let model = qov::core::load(b.file, b.text).expect("valid built-in");
    let sys = assemble(&model).expect("assembles");
    let params = ParameterSet::defaults(&model);
    (RuntimeModel::new(&sys, &params), sys)
}

/// RK4 on dense static matrices: the baseline a user would write with nalgebra.
fn dense_rk4<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    x: &mut SVector<f64, N>,
    dt: f64,
) {
    let f = |x: &SVector<f64, N>| a * x + b;
    let k1 = f(x);
    let k2 = f(&(*x + k1 * (0.5 * dt)));
    let k3 = f(&(*x + k2 * (0.5 * dt)));
    let k4 = f(&(*x + k3 * dt));
    *x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
}

macro_rules! bench_model {
    ($c:expr, $ty:ty, $name:literal) => {{
        const N: usize = <$ty>::STATES;
        const NU: usize = <$ty>::CONTROLS;
        const NR: usize = <$ty>::ROADS;
        let p = <$ty>::default();
        let system = p.system();
        let (rt, _) = runtime($name);
        let x0: [f64; N] = std::array::from_fn(|i| 1e-3 * (i as f64 + 1.0));
        // A road that keeps moving, so the loop-carried state never settles into an equilibrium.
        let road: Vec<f64> = (0..1024).map(|i| 0.01 * (i as f64 * 0.05).sin()).collect();
        let u = [250.0; NU];
        let w = [0.01; NR];
        let input = Input {
            controls: &u,
            roads: &w,
            road_rates: &[],
        };
        let mut group = $c.benchmark_group(concat!("derivative/", $name));
        group.bench_function("generated", |bch| {
            let mut dx = [0.0; N];
            bch.iter(|| {
                system.derivative_into(black_box(&x0), &u, &w, &[0.0; NR], &mut dx);
                black_box(dx[N - 1])
            })
        });
        group.bench_function("runtime", |bch| {
            let x = x0.to_vec();
            let mut dx = rt.zero_state();
            bch.iter(|| {
                rt.derivative(black_box(&x), &input, &mut dx);
                black_box(dx[N - 1])
            })
        });
        let a = p.a();
        let bvec: SVector<f64, N> = p.bu() * SVector::<f64, NU>::from_element(u[0])
            + p.bw() * SVector::<f64, NR>::from_element(w[0]);
        group.bench_function("dense_smatrix", |bch| {
            let x = SVector::<f64, N>::from_column_slice(&x0);
            bch.iter(|| black_box(a * black_box(x) + bvec)[N - 1])
        });
        group.finish();

        let mut group = $c.benchmark_group(concat!("rk4_step/", $name));
        // The road at each step's start, middle and end, built once: the kernels are timed, not the copies.
        let roads: Vec<[[f64; NR]; 3]> = (0..1024)
            .map(|i| [[road[i]; NR], [road[(i + 1) & 1023]; NR], [road[(i + 2) & 1023]; NR]])
            .collect();
        group.bench_function("generated", |bch| {
            let rk4 = system.rk4(DT);
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                rk4.step(&mut x, &u, &roads[i]);
                black_box(x[N - 1])
            })
        });
        group.bench_function("generated_affine", |bch| {
            let rk4 = system.rk4_affine(DT);
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                rk4.step(&mut x, &u, &roads[i]);
                black_box(x[N - 1])
            })
        });
        group.bench_function("generated_rk4_step", |bch| {
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                system.rk4_step(&mut x, &u, &roads[i], DT);
                black_box(x[N - 1])
            })
        });
        group.bench_function("generated_via_trait", |bch| {
            let mut rk4 = Rk4::new(&system);
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                let w = [road[i]; NR];
                let input = Input {
                    controls: &u,
                    roads: &w,
                    road_rates: &[],
                };
                rk4.step(&system, &mut x, [&input, &input, &input], DT);
                black_box(x[N - 1])
            })
        });
        group.bench_function("runtime", |bch| {
            let mut rk4 = Rk4::new(&rt);
            let mut x = x0.to_vec();
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                let w = [road[i]; NR];
                let input = Input {
                    controls: &u,
                    roads: &w,
                    road_rates: &[],
                };
                rk4.step(&rt, &mut x, [&input, &input, &input], DT);
                black_box(x[N - 1])
            })
        });
        let bu = p.bu();
        let bw = p.bw();
        group.bench_function("dense_smatrix", |bch| {
            let mut x = SVector::<f64, N>::from_column_slice(&x0);
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                let b = bu * SVector::<f64, NU>::from_element(u[0])
                    + bw * SVector::<f64, NR>::from_element(road[i]);
                dense_rk4(&a, &b, &mut x, DT);
                black_box(x[N - 1])
            })
        });
        group.finish();
    }};
}

fn steps(c: &mut Criterion) {
    bench_model!(c, Quarter2Dof, "quarter-2dof");
    bench_model!(c, Quarter3Dof, "quarter-3dof");
    bench_model!(c, Quarter7Dof, "quarter-7dof");
    bench_model!(c, FullCarPassenger, "full-car-passenger");
}

/// Nanoseconds per operation of a chain of `n` dependent operations (the latency of that operation).
fn chain_latency(op: impl Fn(f64) -> f64) -> f64 {
    const N: usize = 10_000_000;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut v = black_box(1.000_000_1);
        let t = Instant::now();
        for _ in 0..N {
            v = op(v);
        }
        black_box(v);
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / N as f64);
    }
    best
}

/// The hold matrices of quarter-7dof by column, for the bench's own variants of the fixed hold step.
struct Columns<const N: usize> {
    phi: [[f64; N]; N],
    inputs: [[f64; N]; 3],
}

impl<const N: usize> Columns<N> {
    fn new(system: &impl StateSpace, dt: f64) -> Self {
        let h = HoldStep::new(&system.numeric(), dt);
        let col = |m: &nalgebra::DMatrix<f64>, c: usize| std::array::from_fn(|r| m[(r, c)]);
        Columns {
            phi: std::array::from_fn(|c| col(&h.phi, c)),
            inputs: [col(&h.controls, 0), col(&h.road0, 0), col(&h.road1, 0)],
        }
    }

    /// The hold step with `K` partial sums over the columns.
    #[inline]
    fn step<const K: usize>(&self, x: &mut [f64; N], v: [f64; 3]) {
        let mut acc = [[0.0; N]; K];
        for (column, v) in self.inputs.iter().zip(v) {
            for i in 0..N {
                acc[0][i] = fmadd(column[i], v, acc[0][i]);
            }
        }
        for (j, column) in self.phi.iter().enumerate() {
            for i in 0..N {
                acc[j % K][i] = fmadd(column[i], x[j], acc[j % K][i]);
            }
        }
        for i in 0..N {
            x[i] = acc.iter().map(|a| a[i]).sum();
        }
    }
}

/// The exact hold step of one model: fixed-size (`FixedHold`, the system's `hold`) vs `integrate::Hold`
/// (run-time sized) vs the same matrices as dense `SMatrix` products.
macro_rules! bench_hold {
    ($c:expr, $ty:ty, $name:literal) => {{
        const N: usize = <$ty>::STATES;
        const NU: usize = <$ty>::CONTROLS;
        const NR: usize = <$ty>::ROADS;
        const NI: usize = NU + 2 * NR;
        let system = <$ty>::default().system();
        let (rt, _) = runtime($name);
        let x0: [f64; N] = std::array::from_fn(|i| 1e-3 * (i as f64 + 1.0));
        let road: Vec<f64> = (0..1025).map(|i| 0.01 * (i as f64 * 0.05).sin()).collect();
        let u = [250.0; NU];
        let fixed = system.hold(DT);
        let mut group = $c.benchmark_group(concat!("hold_step/", $name));
        group.bench_function("generated_fixed", |bch| {
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                fixed.step(&mut x, &u, &[road[i]; NR], &[road[i + 1]; NR]);
                black_box(x[N - 1])
            })
        });
        group.bench_function("runtime", |bch| {
            let mut hold = Hold::new(&rt, DT);
            let mut x = x0.to_vec();
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                hold.step(&mut x, &u, &[road[i]; NR], &[road[i + 1]; NR]);
                black_box(x[N - 1])
            })
        });
        let h = HoldStep::new(&system.numeric(), DT);
        let phi = SMatrix::<f64, N, N>::from_fn(|r, c| h.phi[(r, c)]);
        let gamma = SMatrix::<f64, N, NI>::from_fn(|r, c| match c {
            c if c < NU => h.controls[(r, c)],
            c if c < NU + NR => h.road0[(r, c - NU)],
            c => h.road1[(r, c - NU - NR)],
        });
        group.bench_function("dense_smatrix", |bch| {
            let mut x = SVector::<f64, N>::from_column_slice(&x0);
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                let v = SVector::<f64, NI>::from_fn(|c, _| match c {
                    c if c < NU => u[c],
                    c if c < NU + NR => road[i],
                    _ => road[i + 1],
                });
                x = phi * x + gamma * v;
                black_box(x[N - 1])
            })
        });
        group.finish();
    }};
}

/// The exact hold step of quarter-7dof with 1, 2 and 4 partial sums (`FixedHold` uses 2); and one
/// closed-loop step: the classical skyhook force from the state, then the generated RK4 step, the fixed
/// hold step or `integrate::Hold`.
fn holds(c: &mut Criterion) {
    bench_hold!(c, Quarter2Dof, "quarter-2dof");
    bench_hold!(c, Quarter3Dof, "quarter-3dof");
    bench_hold!(c, Quarter7Dof, "quarter-7dof");
    bench_hold!(c, FullCarPassenger, "full-car-passenger");
    const N: usize = Quarter7Dof::STATES;
    let p = Quarter7Dof::default();
    let system = p.system();
    let x0: [f64; N] = std::array::from_fn(|i| 1e-3 * (i as f64 + 1.0));
    let road: Vec<f64> = (0..1025).map(|i| 0.01 * (i as f64 * 0.05).sin()).collect();
    let fixed = system.hold(DT);
    let columns = Columns::<N>::new(&system, DT);
    let mut group = c.benchmark_group("hold_step_sums/quarter-7dof");
    for (name, k) in [("fixed_1_sum", 1), ("fixed_2_sums", 2), ("fixed_4_sums", 4)] {
        group.bench_function(name, |bch| {
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                let v = [250.0, road[i], road[i + 1]];
                match k {
                    1 => columns.step::<1>(&mut x, v),
                    2 => columns.step::<2>(&mut x, v),
                    _ => columns.step::<4>(&mut x, v),
                }
                black_box(x[N - 1])
            })
        });
    }
    group.finish();

    let b = builtin("quarter-7dof").expect("built-in model");
    let model = qov::core::load(b.file, b.text).expect("valid built-in");
    let controller = || {
        Suspension::new(
            &model,
            &p.parameter_values(),
            Law::Skyhook {
                gain: 5000.0,
                variant: SkyhookVariant::Classical,
            },
            Limits {
                semi_active: true,
                max_force: Some(2000.0),
            },
        )
        .expect("skyhook on quarter-7dof")
    };
    let rk4 = system.rk4(DT);
    let mut group = c.benchmark_group("closed_loop_step/quarter-7dof");
    group.bench_function("skyhook_rk4", |bch| {
        let mut law = controller();
        let (mut x, mut u) = (x0, [0.0]);
        let mut i = 0usize;
        bch.iter(|| {
            i = (i + 1) & 1023;
            law.forces(0.0, &x, &[], &mut u);
            let (w0, w1) = (road[i], road[i + 1]);
            rk4.step(&mut x, &u, &[[w0], [0.5 * (w0 + w1)], [w1]]);
            black_box(x[N - 1])
        })
    });
    let rk4_affine = system.rk4_affine(DT);
    group.bench_function("skyhook_rk4_affine", |bch| {
        let mut law = controller();
        let (mut x, mut u) = (x0, [0.0]);
        let mut i = 0usize;
        bch.iter(|| {
            i = (i + 1) & 1023;
            law.forces(0.0, &x, &[], &mut u);
            let (w0, w1) = (road[i], road[i + 1]);
            rk4_affine.step(&mut x, &u, &[[w0], [0.5 * (w0 + w1)], [w1]]);
            black_box(x[N - 1])
        })
    });
    group.bench_function("skyhook_fixed_hold", |bch| {
        let mut law = controller();
        let (mut x, mut u) = (x0, [0.0]);
        let mut i = 0usize;
        bch.iter(|| {
            i = (i + 1) & 1023;
            law.forces(0.0, &x, &[], &mut u);
            fixed.step(&mut x, &u, &[road[i]], &[road[i + 1]]);
            black_box(x[N - 1])
        })
    });
    group.bench_function("skyhook_integrate_hold", |bch| {
        let mut law = controller();
        let mut hold = Hold::new(&system, DT);
        let (mut x, mut u) = (x0, [0.0]);
        let mut i = 0usize;
        bch.iter(|| {
            i = (i + 1) & 1023;
            law.forces(0.0, &x, &[], &mut u);
            hold.step(&mut x, &u, &[road[i]], &[road[i + 1]]);
            black_box(x[N - 1])
        })
    });
    group.finish();
}

/// Nanoseconds per floating-point operation (a multiply-add counting two) when a loop the compiler
/// vectorises keeps many independent multiply-adds in flight: the SIMD throughput.
fn simd_flop_throughput() -> f64 {
    const N: usize = 2_000_000;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut v = black_box([1.0f64; 64]);
        let (m, a) = (black_box(0.999_999_9), black_box(1e-9));
        let t = Instant::now();
        for _ in 0..N {
            for x in v.iter_mut() {
                *x = fmadd(*x, m, a);
            }
        }
        black_box(v);
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / (N * v.len() * 2) as f64);
    }
    best
}

/// Median nanoseconds per step over 21 runs of 200 000 steps of `step` (given the state and the step's
/// index), the state starting at `x0` and kept in this function.
#[inline(never)]
fn median_step<const N: usize>(x0: [f64; N], mut step: impl FnMut(&mut [f64; N], usize)) -> f64 {
    let mut x = x0;
    let mut runs: Vec<f64> = (0..21)
        .map(|_| {
            let t = Instant::now();
            for i in 0..200_000 {
                step(&mut x, i & 1023);
                black_box(x[N - 1]);
            }
            t.elapsed().as_secs_f64() * 1e9 / 200_000.0
        })
        .collect();
    runs.sort_by(f64::total_cmp);
    runs[runs.len() / 2]
}

/// The measured costs the bounds are made of, in nanoseconds.
struct Costs {
    latency: Latencies,
    /// One core cycle: the measured FMA latency over its 4 cycles.
    cycle: f64,
    /// Per floating-point operation, vectorised.
    simd_flop: f64,
}

impl Costs {
    fn measure() -> Self {
        let latency = Latencies {
            add: chain_latency(|v| v + 1e-9),
            mul: chain_latency(|v| v * 1.000_000_01),
            fma: chain_latency(|v| fmadd(v, 1.000_000_01, 1e-9)),
        };
        Costs {
            cycle: latency.fma / 4.0,
            latency,
            simd_flop: simd_flop_throughput(),
        }
    }

    /// Scalar throughput bound, ns. Sapphire Rapids (Golden Cove) issues per cycle at most two scalar
    /// multiply-adds or multiplies (ports 0 and 1), two additions (ports 1 and 5), and three of all of
    /// them together. (Measuring this with a loop of independent chains fails: the compiler vectorises
    /// the chains.)
    fn scalar(&self, fma_or_mul: usize, add: usize) -> f64 {
        let (m, a) = (fma_or_mul as f64, add as f64);
        (m / 2.0).max(a / 2.0).max((m + a) / 3.0) * self.cycle
    }
}

/// Prints a kernel's time, its bounds and its ratios to them: to the latency bound, to the larger of the
/// latency and scalar throughput bounds (scalar code's limit) and to the larger of the latency and SIMD
/// throughput bounds (any code's limit).
fn report(kernel: &str, time: f64, latency: f64, scalar: f64, simd: f64) {
    println!(
        "bound {kernel}: measured {time:.2} ns; latency bound {latency:.2} ns, scalar throughput bound \
         {scalar:.2} ns, SIMD throughput bound {simd:.2} ns; ratio to latency {:.2}, to max(latency, \
         scalar) {:.2}, to max(latency, SIMD) {:.2}",
        time / latency,
        time / latency.max(scalar),
        time / latency.max(simd)
    );
}

fn bound(_: &mut Criterion) {
    let costs = Costs::measure();
    let l = &costs.latency;
    println!(
        "measured: latency add {:.3} ns, mul {:.3} ns, fma {:.3} ns (cycle {:.3} ns, {:.2} GHz); SIMD \
         throughput {:.4} ns/flop",
        l.add,
        l.mul,
        l.fma,
        costs.cycle,
        1.0 / costs.cycle,
        costs.simd_flop
    );
    for name in [
        "quarter-2dof",
        "quarter-3dof",
        "quarter-7dof",
        "full-car-passenger",
    ] {
        let (_, sys) = runtime(name);
        let work = rk4_work(&sys);
        println!(
            "work {name} rk4 step: {} fma, {} mul, {} add ({} operations, {} flops); latency bound {:.2} \
             ns, scalar throughput bound {:.2} ns",
            work.fma,
            work.mul,
            work.add,
            work.operations(),
            work.flops(),
            rk4_latency(&sys, l),
            costs.scalar(work.fma + work.mul, work.add)
        );
    }
    let (_, sys) = runtime("quarter-7dof");
    let work = rk4_work(&sys);
    let system = Quarter7Dof::default().system();
    let rk4 = system.rk4(DT);
    let x0: [f64; 14] = std::array::from_fn(|i| 1e-3 * (i as f64 + 1.0));
    let road: Vec<f64> = (0..1025).map(|i| 0.01 * (i as f64 * 0.05).sin()).collect();
    let time = median_step(x0, |x, i| {
        let w = road[i];
        rk4.step(x, &[250.0], &[[w]; 3]);
    });
    report(
        "quarter-7dof rk4 step",
        time,
        rk4_latency(&sys, l),
        costs.scalar(work.fma + work.mul, work.add),
        work.flops() as f64 * costs.simd_flop,
    );

    // The RK4 step as one affine map (`rk4_affine`): N (N + 4) multiply-adds (one control, the road at
    // three times), the same kernel as the hold step below. Its own latency bound is a dot product's; the
    // sparse pattern's (above) is the target.
    let (n, inputs) = (14usize, 4usize);
    let fmas = n * (n + inputs);
    let tree = l.mul + ((n + 1) as f64).log2().ceil() * l.add;
    let affine = system.rk4_affine(DT);
    let time = median_step(x0, |x, i| {
        let w = road[i];
        affine.step(x, &[250.0], &[[w]; 3]);
    });
    println!(
        "work quarter-7dof rk4 step as one affine map: {fmas} fma; ratio to the sparse pattern's latency \
         bound {:.2}",
        time / rk4_latency(&sys, l)
    );
    report(
        "quarter-7dof rk4 affine step",
        time,
        tree,
        costs.scalar(fmas, n),
        (2 * fmas) as f64 * costs.simd_flop,
    );

    // The hold step: N (N + inputs) multiply-adds. The inputs are known at the step's start, so the chain
    // through x is one dot product of N products and the inputs' sum, as a tree a multiply and
    // ceil(log2(N + 1)) additions deep (FixedHold's two partial sums are ceil(N / 2) multiply-adds and one
    // addition deep: it trades latency for fewer operations).
    let (n, inputs) = (14usize, 3usize);
    let fmas = n * (n + inputs);
    let tree = l.mul + ((n + 1) as f64).log2().ceil() * l.add;
    let sums = n.div_ceil(2) as f64 * l.fma + l.add;
    let fixed = system.hold(DT);
    let time = median_step(x0, |x, i| {
        fixed.step(x, &[250.0], &[road[i]], &[road[i + 1]]);
    });
    println!(
        "work quarter-7dof hold step: {fmas} fma; latency as a tree {tree:.2} ns, as FixedHold's two \
         partial sums {sums:.2} ns"
    );
    report(
        "quarter-7dof fixed hold step",
        time,
        tree,
        costs.scalar(fmas, n),
        (2 * fmas) as f64 * costs.simd_flop,
    );
}

criterion_group! {
    name = benches;
    // No plots: criterion draws them with plotters, whose text needs a font registered with it (qov registers
    // its own only for the report), so plotting would fail here.
    config = Criterion::default().without_plots();
    targets = bound, steps, holds
}
criterion_main!(benches);
