//! 10 s of quarter-7dof with the default skyhook (csky = 5000 Ns/m) over the paper's bump at dt = 1e-4 s
//! (100 000 steps): generated code against the run-time evaluator, RK4 against the exact hold
//! integrator, with and without recording the trajectory. Each run is also timed by hand (best of 5) and
//! printed as ns per step, the number `benches/peers/run.sh` compares with Python.

use criterion::{Criterion, criterion_group, criterion_main};
use qov::core::model::ParameterSet;
use qov::core::system::state_space::{RuntimeModel, StateSpace};
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::road::{Bump, Profile, RoadInput};
use qov::core::time::simulate::{Integrator, Options, Recorder, Simulation};
use qov::models::{Quarter7Dof, builtin};
use std::hint::black_box;
use std::time::Instant;

const DT: f64 = 1e-4;
const DURATION: f64 = 10.0;

struct Setup {
    model: qov::Model,
    road: RoadInput,
    controller: Suspension,
}

fn setup() -> Setup {
    let b = builtin("quarter-7dof").expect("built-in");
    let model = qov::load(b.file, b.text).expect("valid");
    let values = model.default_values();
    let road = RoadInput::for_model(&model, &values, Profile::Bump(Bump::default())).expect("road");
    let controller = Suspension::new(
        &model,
        &values,
        Law::Skyhook {
            gain: 5000.0,
            variant: SkyhookVariant::default(),
        },
        Limits::default(),
    )
    .expect("controller");
    Setup {
        model,
        road,
        controller,
    }
}

fn options(integrator: Integrator) -> Options {
    Options {
        dt: DT,
        duration: DURATION,
        integrator,
    }
}

/// One whole run; returns the chassis displacement at the end so nothing is optimised away.
fn run<M: StateSpace>(system: &M, s: &Setup, integrator: Integrator, record: bool) -> f64 {
    let mut sim =
        Simulation::new(system, &s.road, s.controller.clone(), options(integrator)).expect("sim");
    if record {
        let mut rec = Recorder::new(system, sim.steps(), DT, 1);
        sim.run(&mut rec).expect("run");
        black_box(rec.finish().len());
    } else {
        sim.run(&mut ()).expect("run");
    }
    sim.state().as_ref()[10]
}

fn ns_per_step(f: impl Fn() -> f64) -> f64 {
    let steps = (DURATION / DT).round();
    (0..5)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64() * 1e9 / steps
        })
        .fold(f64::INFINITY, f64::min)
}

fn sim(c: &mut Criterion) {
    let s = setup();
    let generated = Quarter7Dof::default().system();
    let sys = qov::assemble(&s.model).expect("assembles");
    let runtime = RuntimeModel::new(&sys, &ParameterSet::defaults(&s.model));
    for (label, integrator) in [("rk4", Integrator::Rk4), ("zoh", Integrator::Zoh)] {
        for record in [false, true] {
            let g = ns_per_step(|| run(&generated, &s, integrator, record));
            let r = ns_per_step(|| run(&runtime, &s, integrator, record));
            println!(
                "sim quarter-7dof skyhook {label}{}: generated {g:.1} ns/step, runtime {r:.1} ns/step",
                if record { " +record" } else { "" }
            );
        }
    }
    let mut group = c.benchmark_group("sim_10s_quarter7dof_skyhook");
    group.sample_size(10);
    for (label, integrator) in [("rk4", Integrator::Rk4), ("zoh", Integrator::Zoh)] {
        group.bench_function(format!("generated/{label}"), |b| {
            b.iter(|| run(&generated, &s, integrator, false))
        });
        group.bench_function(format!("generated/{label}/record"), |b| {
            b.iter(|| run(&generated, &s, integrator, true))
        });
        group.bench_function(format!("runtime/{label}"), |b| {
            b.iter(|| run(&runtime, &s, integrator, false))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion draws them with plotters, whose text needs a font registered with it (qov registers
    // its own only for the report), so plotting would fail here.
    config = Criterion::default().without_plots();
    targets = sim
}
criterion_main!(benches);
