//! Derivative and RK4 step of the built-in quarter models: generated code vs the run-time evaluator vs a
//! dense `SMatrix` product; the exact hold step in fixed-size arrays vs `integrate::Hold`; one closed-loop
//! step (skyhook force, then RK4 or the hold); and the bounds of the generated 7-DOF RK4 step and of the
//! hold step: the dependency-latency bound from the code's own dependency chains and the throughput
//! bounds from its operation counts, with latencies and throughputs measured on this machine in the same
//! run, and each kernel's ratio to them.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SMatrix, SVector};
use qov::core::assemble::{SymbolicSystem, assemble};
use qov::core::evaluate::ParameterSet;
use qov::core::codegen::runtime::fmadd;
use qov::core::codegen::{Latencies, rk4_latency, rk4_work};
use qov::core::control::{Controller, Law, Limits, SkyhookVariant, Suspension};
use qov::core::integrate::{Hold, Rk4};
use qov::core::state_space::{Input, RuntimeModel, StateSpace};
use qov::models::{FullCarPassenger, Quarter2Dof, Quarter3Dof, Quarter7Dof, builtin};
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
        group.bench_function("generated_chained", |bch| {
            let rk4 = system.rk4(DT);
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                rk4.step_chained(&mut x, &u, &roads[i]);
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
fn chain_latency(op: fn(f64) -> f64) -> f64 {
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
        let h = qov::core::hold_fixed::HoldStep::new(&system.numeric(), dt);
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

/// The exact hold step of quarter-7dof: fixed-size (`FixedHold`, and the bench's variants with 1 and 2
/// partial sums) vs `integrate::Hold`; and one closed-loop step: the classical skyhook force from the
/// state, then the generated RK4 step, the fixed hold step or `integrate::Hold`.
fn holds(c: &mut Criterion) {
    const N: usize = Quarter7Dof::STATES;
    let p = Quarter7Dof::default();
    let system = p.system();
    let x0: [f64; N] = std::array::from_fn(|i| 1e-3 * (i as f64 + 1.0));
    let road: Vec<f64> = (0..1025).map(|i| 0.01 * (i as f64 * 0.05).sin()).collect();
    let fixed = system.hold(DT);
    let columns = Columns::<N>::new(&system, DT);
    let mut group = c.benchmark_group("hold_step/quarter-7dof");
    group.bench_function("fixed", |bch| {
        let mut x = x0;
        let mut i = 0usize;
        bch.iter(|| {
            i = (i + 1) & 1023;
            fixed.step(&mut x, &[250.0], &[road[i]], &[road[i + 1]]);
            black_box(x[N - 1])
        })
    });
    for (name, k) in [("fixed_1_sum", 1), ("fixed_2_sums", 2)] {
        group.bench_function(name, |bch| {
            let mut x = x0;
            let mut i = 0usize;
            bch.iter(|| {
                i = (i + 1) & 1023;
                let v = [250.0, road[i], road[i + 1]];
                if k == 1 {
                    columns.step::<1>(&mut x, v);
                } else {
                    columns.step::<2>(&mut x, v);
                }
                black_box(x[N - 1])
            })
        });
    }
    group.bench_function("integrate_hold", |bch| {
        let mut hold = Hold::new(&system, DT);
        let mut x = x0;
        let mut i = 0usize;
        bch.iter(|| {
            i = (i + 1) & 1023;
            hold.step(&mut x, &[250.0], &[road[i]], &[road[i + 1]]);
            black_box(x[N - 1])
        })
    });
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

/// Nanoseconds per operation when `CHAINS` independent dependency chains of `op` are interleaved: the
/// throughput of scalar `op` for enough chains. Every chain has its own constant, and the loop is checked
/// in the assembly to stay scalar (`vfmadd231sd`, `vaddsd`).
#[inline(never)]
fn scalar_throughput(op: fn(f64, f64) -> f64) -> f64 {
    const N: usize = 2_000_000;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let k = black_box([1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0, 2.1]);
        let mut v = black_box([0.1f64; 12]);
        let t = Instant::now();
        for _ in 0..N {
            // A rotation (each chain reads its neighbour's constant) keeps the lanes from being packed.
            for j in 0..12 {
                v[j] = op(v[j], k[(j * 5) % 12]);
            }
        }
        black_box(v);
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / (N * 12) as f64);
    }
    best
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

/// Median nanoseconds per call of `f` over 21 runs of 200 000 calls.
fn median_ns(mut f: impl FnMut()) -> f64 {
    let mut runs: Vec<f64> = (0..21)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..200_000 {
                f();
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
    /// Per scalar FMA (or multiply) with many in flight.
    fma: f64,
    /// Per scalar addition with many in flight.
    add: f64,
    /// Per floating-point operation, vectorised.
    simd_flop: f64,
}

impl Costs {
    fn measure() -> Self {
        Costs {
            latency: Latencies {
                add: chain_latency(|v| v + 1e-9),
                mul: chain_latency(|v| v * 1.000_000_01),
                fma: chain_latency(|v| fmadd(v, 1.000_000_01, 1e-9)),
            },
            fma: scalar_throughput(|v, k| fmadd(v, k, 1e-9)),
            add: scalar_throughput(|v, k| v + k),
            simd_flop: simd_flop_throughput(),
        }
    }

    /// Scalar throughput bound: the multiply-adds and multiplies on their ports, the additions on
    /// theirs, whichever takes longer (x86 cores of this kind issue them on partly separate ports).
    fn scalar(&self, fma_or_mul: usize, add: usize) -> f64 {
        (fma_or_mul as f64 * self.fma).max(add as f64 * self.add)
    }
}

fn report(kernel: &str, time: f64, latency: f64, scalar: f64, simd: f64) {
    println!(
        "bound {kernel}: measured {time:.2} ns; latency bound {latency:.2} ns, scalar throughput bound \
         {scalar:.2} ns, SIMD throughput bound {simd:.2} ns; ratio to latency {:.2}, to max(latency, \
         scalar throughput) {:.2}",
        time / latency,
        time / latency.max(scalar)
    );
}

fn bound(_: &mut Criterion) {
    let costs = Costs::measure();
    let l = &costs.latency;
    println!(
        "measured: latency add {:.3} ns, mul {:.3} ns, fma {:.3} ns; scalar throughput fma {:.3} ns, add \
         {:.3} ns; SIMD {:.4} ns/flop",
        l.add, l.mul, l.fma, costs.fma, costs.add, costs.simd_flop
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
            "work {name} rk4 step: {} fma, {} mul, {} add ({} operations, {} flops)",
            work.fma,
            work.mul,
            work.add,
            work.operations(),
            work.flops()
        );
    }
    let (_, sys) = runtime("quarter-7dof");
    let work = rk4_work(&sys);
    let system = Quarter7Dof::default().system();
    let rk4 = system.rk4(DT);
    let mut x: [f64; 14] = std::array::from_fn(|i| 1e-3 * (i as f64 + 1.0));
    let mut i = 0usize;
    let road: Vec<f64> = (0..1024).map(|i| 0.01 * (i as f64 * 0.05).sin()).collect();
    let time = median_ns(|| {
        i = (i + 1) & 1023;
        let w = road[i];
        rk4.step(&mut x, &[250.0], &[[w]; 3]);
        black_box(x[13]);
    });
    report(
        "quarter-7dof rk4 step",
        time,
        rk4_latency(&sys, l),
        costs.scalar(work.fma + work.mul, work.add),
        work.flops() as f64 * costs.simd_flop,
    );

    // The hold step: N (N + inputs) multiply-adds; the chain through x is one dot product of N + inputs
    // terms, as a tree a multiply and ceil(log2(N + inputs)) additions deep (FixedHold's four partial sums
    // are ceil(N / 4) multiply-adds and two additions deep).
    let (n, inputs) = (14usize, 3usize);
    let fmas = n * (n + inputs);
    let tree = l.mul + ((n + inputs) as f64).log2().ceil() * l.add;
    let sums = n.div_ceil(4) as f64 * l.fma + 2.0 * l.add;
    let fixed = system.hold(DT);
    let time = median_ns(|| {
        i = (i + 1) & 1023;
        fixed.step(&mut x, &[250.0], &[road[i]], &[road[(i + 1) & 1023]]);
        black_box(x[13]);
    });
    println!(
        "work quarter-7dof hold step: {fmas} fma; latency as a tree {tree:.2} ns, as FixedHold's four \
         partial sums {sums:.2} ns"
    );
    report(
        "quarter-7dof fixed hold step",
        time,
        tree,
        costs.scalar(fmas, n * 3),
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
