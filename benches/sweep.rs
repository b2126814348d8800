//! A 10 000-run sweep: quarter-7dof with the default (classical) skyhook over the paper's bump, csky from
//! 1000 to 8000 Ns/m x ksp from 15 000 to 30 000 N/m on a 100 x 100 grid, 1 s at dt = 1e-3 s with RK4
//! (1000 steps a run, 10^7 run-steps), on every core, each run set up as `qov sweep` sets it up (the
//! parameters set by name on the generated type, the controller and road built per run, RK4's step
//! checked against the run's fastest mode) and reduced on the fly to `qov sweep`'s default metrics.
//!
//! Reported as run-steps per second (criterion's throughput, and best of 3 by hand), with three parts
//! of it measured alone: the same runs without metrics (the observer `()`), the per-run setup (runs
//! of one step), and within the setup RK4's step check (`rk4_step_check` of each run's A, which
//! `Simulation::new` runs for every RK4 run) beside the eigenvalue limit it skips when the spectral
//! radius bound decides (`rk4_largest_stable_dt`).
//!
//! Then the same sweep on the batched kernel (`qov::core::study::batch`, what `qov sweep --kernel auto` picks
//! for these metrics), 8 and 4 runs per step, and in f32 16 (`--precision f32`), side by side with the
//! scalar path: the whole sweep with
//! each run set up as `qov sweep` sets it up, and the kernel alone on runs set up beforehand. And its
//! bound: the multiply-adds one lane does per step (counted from the packed matrices: the dense RK4 step
//! over [x, u, roads], the metrics' probes, the controller's measurements) against this CPU's FMA
//! throughput, both as the data sheet gives it (2 FMA ports x 4 f64 lanes of AVX2 per cycle, 8 with AVX-512) and as
//! measured here on a chain-free FMA loop written like the kernel's lanes.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use qov::core::model::ParameterSet;
use qov::core::study::batch::{LANES_F32, Lane, Outcome, Plan, Real, Run, Setup};
use qov::core::study::{self, Design, Range, RunList, Selection};
use qov::core::system::NumericSystem;
use qov::core::system::state_space::StateSpace;
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::integrate::rk4_largest_stable_dt;
use qov::core::time::road::{Bump, Profile, RoadInput};
use qov::core::time::simulate::{Integrator, Options, Simulation, rk4_step_check};
use qov::models::{Visitor, builtin, with_generated};
use std::hint::black_box;
use std::time::Instant;

const DT: f64 = 1e-3;
const DURATION: f64 = 1.0;

struct Sweep {
    model: qov::Model,
    base: ParameterSet,
    runs: RunList,
    selection: Selection,
}

fn sweep() -> Sweep {
    let b = builtin("quarter-7dof").expect("built-in");
    let model = qov::load(b.file, b.text).expect("valid");
    let runs = RunList::new(
        vec![
            Range::parse("csky=1000:8000:100").expect("range"),
            Range::parse("ksp=15000:30000:100").expect("range"),
        ],
        Design::Grid,
    )
    .expect("run list");
    let selection = Selection::new::<&str>(&model, &[], None, true, DT).expect("metrics");
    Sweep {
        base: ParameterSet::defaults(&model),
        model,
        runs,
        selection,
    }
}

/// What a run does with its system: the metrics, nothing, or only the setup.
#[derive(Clone, Copy, PartialEq)]
enum Work {
    Metrics,
    Bare,
}

struct Job<'a> {
    s: &'a Sweep,
    values: &'a [f64],
    road: &'a RoadInput,
    controller: Suspension,
    options: Options,
    work: Work,
}

impl Visitor for Job<'_> {
    type Output = f64;
    fn visit<M: StateSpace + Sync>(self, system: &M) -> f64 {
        match self.work {
            Work::Metrics => study::simulate(
                system,
                &self.s.model,
                self.values,
                self.road,
                self.controller,
                self.options,
                &self.s.selection,
            )
            .expect("run")
            .iter()
            .flatten()
            .sum(),
            Work::Bare => {
                let mut sim =
                    Simulation::new(system, self.road, self.controller, self.options).expect("sim");
                sim.run(&mut ()).expect("run");
                sim.state().as_ref()[10]
            }
        }
    }
}

/// The whole sweep on every core; `duration` s a run.
fn run_sweep(s: &Sweep, work: Work, duration: f64) -> f64 {
    let options = Options {
        dt: DT,
        duration,
        integrator: Integrator::Rk4,
    };
    let mut total = 0.0;
    study::run_ordered(
        0..s.runs.len(),
        1024,
        |run| {
            let (params, controller, road) = setup_run(s, run);
            let values = params.values();
            let job = Job {
                s,
                values,
                road: &road,
                controller,
                options,
                work,
            };
            with_generated("quarter-7dof", params.iter(), job).expect("built-in")
        },
        |_, v| {
            total += v;
            Ok(())
        },
    )
    .expect("sweep");
    total
}

/// Run `run`'s parameters, controller and road, as `qov sweep` sets them up.
fn setup_run(s: &Sweep, run: usize) -> (ParameterSet, Suspension, RoadInput) {
    let v = s.runs.run_values(run);
    let mut params = s.base.clone();
    params.set(&s.model, "csky", v[0]).expect("csky");
    params.set(&s.model, "ksp", v[1]).expect("ksp");
    let values = params.values();
    let controller = Suspension::new(
        &s.model,
        values,
        Law::Skyhook {
            gain: v[0],
            variant: SkyhookVariant::default(),
        },
        Limits::default(),
    )
    .expect("controller");
    let road =
        RoadInput::for_model(&s.model, values, Profile::Bump(Bump::default())).expect("road");
    (params, controller, road)
}

/// Run `run` set up as `qov sweep` sets it up: parameters, controller, road and numeric matrices.
fn prepare(s: &Sweep, run: usize) -> (ParameterSet, Suspension, RoadInput, NumericSystem) {
    let (params, controller, road) = setup_run(s, run);
    struct Numeric;
    impl Visitor for Numeric {
        type Output = NumericSystem;
        fn visit<M: StateSpace + Sync>(self, system: &M) -> NumericSystem {
            system.numeric()
        }
    }
    let numeric = with_generated("quarter-7dof", params.iter(), Numeric)
        .expect("built-in")
        .expect("parameters");
    (params, controller, road, numeric)
}

/// The batch's view of prepared runs.
fn as_runs(prepared: &[(ParameterSet, Suspension, RoadInput, NumericSystem)]) -> Vec<Run<'_>> {
    prepared
        .iter()
        .map(|(p, c, r, n)| Run {
            numeric: n,
            values: p.values(),
            controller: c,
            road: r,
        })
        .collect()
}

fn options(duration: f64) -> Options {
    Options {
        dt: DT,
        duration,
        integrator: Integrator::Rk4,
    }
}

/// Sums the outcomes' metrics (so the work cannot be dropped).
fn total(outcomes: &[Outcome]) -> f64 {
    outcomes
        .iter()
        .map(|o| match o {
            Outcome::Metrics(m) => m.iter().flatten().sum(),
            _ => f64::NAN,
        })
        .sum()
}

/// The whole sweep on the batched kernel, L runs per step in `T`, on every core, each run set up as
/// `qov sweep` sets it up.
fn run_batched<T: Real, const L: usize>(s: &Sweep, plan: &Plan<'_>) -> f64 {
    let mut sum = 0.0;
    study::run_ordered(
        0..s.runs.len().div_ceil(L),
        1024 / L,
        |b| {
            let prepared: Vec<_> = (b * L..((b + 1) * L).min(s.runs.len()))
                .map(|run| prepare(s, run))
                .collect();
            Ok::<_, ()>(total(&plan.run_in::<T, L>(&as_runs(&prepared))))
        },
        |_, v| {
            sum += v;
            Ok(())
        },
    )
    .expect("sweep");
    sum
}

/// The batched kernel alone on runs set up beforehand, on every core.
fn kernel<const L: usize>(plan: &Plan<'_>, runs: &[Run<'_>]) -> f64 {
    use rayon::prelude::*;
    runs.par_chunks(L * 16)
        .map(|chunk| total(&plan.run::<L>(chunk)))
        .sum()
}

/// The kernel alone on lanes whose setups are shared as `qov sweep` shares them: the runs of one
/// stiffness (they differ in csky only) take one [`Setup`], so a batch's lanes share its matrices.
fn kernel_shared<T: Real, const L: usize>(plan: &Plan<'_>, lanes: &[Lane<'_>]) -> f64 {
    use rayon::prelude::*;
    lanes
        .par_chunks(L * 16)
        .map(|chunk| total(&plan.run_lanes_in::<T, L>(chunk)))
        .sum()
}

/// Lane-FMAs per second of one thread on independent chains of `[$t; $lanes]` fused multiply-adds, as
/// the kernel writes its lanes (whatever vector width the compiler picks for them). Six chains: twelve
/// AVX2 accumulators for 8 f64 or 16 f32 lanes, enough to cover the FMA latency and few enough to stay
/// in the sixteen registers (twelve chains spill and measured half the rate).
macro_rules! fma_throughput {
    ($t:ty, $lanes:expr, $a:expr, $b:expr) => {{
        const CHAINS: usize = 6;
        const ITERS: usize = 20_000_000;
        let (a, b): ($t, $t) = (black_box($a), black_box($b));
        let seconds = best_of(3, || {
            let mut acc = [[1.0 as $t; $lanes]; CHAINS];
            for _ in 0..ITERS {
                for chain in acc.iter_mut() {
                    for x in chain.iter_mut() {
                        *x = x.mul_add(a, b);
                    }
                }
            }
            f64::from(black_box(acc).iter().flatten().sum::<$t>())
        });
        (ITERS * CHAINS * $lanes) as f64 / seconds
    }};
}

/// [`fma_throughput!`] on the f64 kernel's lanes, `[f64; 8]`.
fn fma_throughput() -> f64 {
    fma_throughput!(f64, 8, 0.999_999_9, 1e-9)
}

/// [`fma_throughput!`] on the f32 kernel's lanes, `[f32; 16]` (the same twelve AVX2 registers).
fn fma_throughput_f32() -> f64 {
    fma_throughput!(f32, 16, 0.999_999, 1e-9)
}

fn best_of(n: usize, f: impl Fn() -> f64) -> f64 {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn bench(c: &mut Criterion) {
    let s = sweep();
    let runs = s.runs.len() as f64;
    let steps = (DURATION / DT).round();
    let run_steps = runs * steps;

    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.throughput(Throughput::Elements(run_steps as u64));
    group.bench_function(
        "quarter-7dof 100x100 csky x ksp, 1000 steps, default metrics",
        |b| b.iter(|| run_sweep(&s, Work::Metrics, DURATION)),
    );
    let plan = Plan::new(&s.model, &s.selection, options(DURATION)).expect("batched metrics");
    group.bench_function("batched L=8, set up per run as qov sweep", |b| {
        b.iter(|| run_batched::<f64, 8>(&s, &plan))
    });
    group.bench_function("batched L=4, set up per run as qov sweep", |b| {
        b.iter(|| run_batched::<f64, 4>(&s, &plan))
    });
    group.bench_function("batched f32 L=16, set up per run as qov sweep", |b| {
        b.iter(|| run_batched::<f32, LANES_F32>(&s, &plan))
    });
    group.finish();

    let threads = rayon::current_num_threads();
    let metrics = best_of(3, || run_sweep(&s, Work::Metrics, DURATION));
    let bare = best_of(3, || run_sweep(&s, Work::Bare, DURATION));
    let setup = best_of(3, || run_sweep(&s, Work::Bare, DT));
    // RK4's stability check alone, on the A of the first 1000 runs, one thread.
    let matrices: Vec<_> = (0..1000)
        .map(|run| {
            let v = s.runs.run_values(run);
            let p = [("csky", v[0]), ("ksp", v[1])];
            struct A;
            impl Visitor for A {
                type Output = qov::core::nalgebra::DMatrix<f64>;
                fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
                    system.numeric().a
                }
            }
            with_generated("quarter-7dof", p, A)
                .expect("built-in")
                .expect("parameters")
        })
        .collect();
    let check = best_of(3, || {
        matrices
            .iter()
            .filter(|a| rk4_step_check(a, DT).is_ok())
            .count() as f64
    }) / matrices.len() as f64;
    let eigenvalues = best_of(3, || {
        matrices
            .iter()
            .map(|a| {
                rk4_largest_stable_dt(a)
                    .ok()
                    .flatten()
                    .map_or(0.0, |l| l.largest_stable_dt)
            })
            .sum()
    }) / matrices.len() as f64;
    // The batched kernel, side by side with the scalar runs above.
    let batched8 = best_of(3, || run_batched::<f64, 8>(&s, &plan));
    let batched4 = best_of(3, || run_batched::<f64, 4>(&s, &plan));
    let batched_f32 = best_of(3, || run_batched::<f32, LANES_F32>(&s, &plan));
    let kernel_runs = 2000;
    let prepared: Vec<_> = (0..kernel_runs).map(|run| prepare(&s, run)).collect();
    let lanes = as_runs(&prepared);
    let kernel_steps = kernel_runs as f64 * steps;
    let one_step = Plan::new(&s.model, &s.selection, options(DT)).expect("batched metrics");
    let k8 = best_of(3, || kernel::<8>(&plan, &lanes));
    let k4 = best_of(3, || kernel::<4>(&plan, &lanes));
    let k8_setup = best_of(3, || kernel::<8>(&one_step, &lanes));
    // The same runs ordered as qov sweep batches them: by stiffness (the second range), each
    // stiffness's setup built once.
    let mut by_ksp: Vec<usize> = (0..kernel_runs).collect();
    by_ksp.sort_by_key(|&k| (k % 100, k / 100));
    let setups: Vec<Setup> = (0..100.min(kernel_runs))
        .map(|k| {
            let (p, _, _, n) = &prepared[k];
            plan.setup(n, p.values()).expect("setup")
        })
        .collect();
    let shared: Vec<Lane<'_>> = by_ksp
        .iter()
        .map(|&k| Lane {
            setup: &setups[k % 100],
            controller: &prepared[k].1,
            road: &prepared[k].2,
        })
        .collect();
    let k8_shared = best_of(3, || kernel_shared::<f64, 8>(&plan, &shared));
    let k16_shared_f32 = best_of(3, || kernel_shared::<f32, LANES_F32>(&plan, &shared));
    let work = plan.work(&lanes[0]);
    let fmas = work.step + work.probes + work.sensors + work.filter;
    let ghz = 3.5;
    // f64 lanes per FMA instruction: 8 with AVX-512, else 4 (AVX2).
    let width = if cfg!(target_feature = "avx512f") {
        8.0
    } else {
        4.0
    };
    let peak = threads as f64 * 2.0 * width * ghz * 1e9;
    let measured = fma_throughput() * threads as f64;
    let measured_f32 = fma_throughput_f32() * threads as f64;
    let steady = kernel_steps / (k8 - k8_setup).max(1e-12);
    println!(
        "batched kernel (qov::core::study::batch), same sweep: L=8 {batched8:.3} s = {:.3e} run-steps/s, L=4 {batched4:.3} s = {:.3e} run-steps/s; {:.2}x and {:.2}x the scalar path ({metrics:.3} s)",
        run_steps / batched8,
        run_steps / batched4,
        metrics / batched8,
        metrics / batched4,
    );
    println!(
        "  kernel alone on {kernel_runs} runs set up beforehand: L=8 {:.3e} run-steps/s, L=4 {:.3e}; its per-batch setup (runs of one step) {:.1} us per run per thread; the step loop alone {steady:.3e} run-steps/s",
        kernel_steps / k8,
        kernel_steps / k4,
        k8_setup * threads as f64 * 1e6 / kernel_runs as f64,
    );
    println!(
        "  multiply-adds per lane and step: {} step ({} rows over z's {} columns, zeros dropped) + {} probes + {} sensors + {} Wk filter = {fmas}",
        work.step, work.states, work.width, work.probes, work.sensors, work.filter
    );
    println!(
        "  kernel alone on the same runs batched as qov sweep batches them (lanes sharing their setup): L=8 {:.3e} run-steps/s",
        kernel_steps / k8_shared,
    );
    println!(
        "  FMA bound on {threads} cores: data sheet {:.3e} lane-FMA/s (2 ports x {width} lanes x {ghz} GHz) = {:.3e} run-steps/s; measured {:.3e} lane-FMA/s = {:.3e} run-steps/s",
        peak,
        peak / fmas as f64,
        measured,
        measured / fmas as f64,
    );
    println!(
        "  ratio to the bound: step loop {:.2}x the data-sheet bound ({:.2}x the measured one); whole sweep (L=8) {:.2}x ({:.2}x)",
        peak / fmas as f64 / steady,
        measured / fmas as f64 / steady,
        peak / fmas as f64 / (run_steps / batched8),
        measured / fmas as f64 / (run_steps / batched8),
    );
    println!(
        "f32 lanes (L={LANES_F32}, qov sweep --precision f32), same sweep: {batched_f32:.3} s = {:.3e} run-steps/s, {:.2}x the f64 L=8; kernel alone on the shared setups {:.3e} run-steps/s ({:.2}x f64's)",
        run_steps / batched_f32,
        batched8 / batched_f32,
        kernel_steps / k16_shared_f32,
        k8_shared / k16_shared_f32,
    );
    println!(
        "  f32 FMA bound on {threads} cores: measured {measured_f32:.3e} lane-FMA/s = {:.3e} run-steps/s; kernel alone (shared setups) {:.2}x it, whole sweep {:.2}x",
        measured_f32 / fmas as f64,
        measured_f32 / fmas as f64 / (kernel_steps / k16_shared_f32),
        measured_f32 / fmas as f64 / (run_steps / batched_f32),
    );
    println!(
        "sweep: {} runs x {steps} steps = {run_steps:.0} run-steps on {threads} threads (RK4, dt = {DT} s, {DURATION} s)",
        s.runs.len()
    );
    println!(
        "  with the default metrics reduced on the fly: {metrics:.3} s = {:.3e} run-steps/s ({:.1} ns per run-step per thread)",
        run_steps / metrics,
        metrics * threads as f64 * 1e9 / run_steps
    );
    println!(
        "  without metrics (observer ()):               {bare:.3} s = {:.3e} run-steps/s",
        run_steps / bare
    );
    println!(
        "  per-run setup alone (runs of one step):      {setup:.3} s = {:.1} us per run per thread",
        setup * threads as f64 * 1e6 / runs
    );
    println!(
        "  of which RK4's step check (rk4_step_check): {:.1} us per run; the eigenvalue limit it skips here (rk4_largest_stable_dt): {:.1} us",
        check * 1e6,
        eigenvalues * 1e6
    );
}

criterion_group! {
    name = benches;
    // No plots: criterion's plotters backend needs fonts this machine may not have.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
