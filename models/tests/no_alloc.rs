//! Stepping a generated model allocates nothing: a counting global allocator watches 10 000 RK4 steps, and
//! the whole simulation loop (skyhook over the bump, both integrators, recording every sample).
//!
//! The allocator wrapper needs `unsafe` (GlobalAlloc is an unsafe trait); it only forwards to the
//! system allocator and counts.

use qov_core::system::state_space::{Input, StateSpace};
use qov_core::time::integrate::Rk4;
use qov_models::Quarter7Dof;
use std::alloc::{GlobalAlloc, Layout, System};

struct Counting;

thread_local! {
    /// Allocations made by this thread (the test harness and other tests allocate on theirs).
    static MINE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

fn count() {
    let _ = MINE.try_with(|c| c.set(c.get() + 1));
}

/// Allocations by the calling thread so far.
fn mine() -> usize {
    MINE.with(|c| c.get())
}

// SAFETY: forwards every call unchanged to `System`, which upholds GlobalAlloc's contract.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same layout contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr was allocated by System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ten_thousand_rk4_steps_allocate_nothing() {
    let system = Quarter7Dof::default().system();
    let mut rk4 = Rk4::new(&system);
    let mut x = system.zero_state();
    let dt = 1e-4;
    let before = mine();
    for n in 0..10_000 {
        let t = n as f64 * dt;
        let road = |t: f64| [0.01 * (t * 10.0).sin()];
        let (w0, w1, w2) = (road(t), road(t + 0.5 * dt), road(t + dt));
        // Skyhook-like force on the chassis velocity, held over the step.
        let u = [if x[11] * (x[11] - x[13]) > 0.0 {
            5000.0 * x[11]
        } else {
            0.0
        }];
        let inputs = [
            &Input {
                controls: &u,
                roads: &w0,
                road_rates: &[],
            },
            &Input {
                controls: &u,
                roads: &w1,
                road_rates: &[],
            },
            &Input {
                controls: &u,
                roads: &w2,
                road_rates: &[],
            },
        ];
        rk4.step(&system, &mut x, inputs, dt);
    }
    let after = mine();
    assert_eq!(
        after - before,
        0,
        "the step loop allocated {} times",
        after - before
    );
    // Control: the counter does see an allocation.
    let v = std::hint::black_box(vec![1.0f64; 16]);
    assert!(mine() > after, "the counting allocator is not active");
    drop(v);
    // The run did something: the wheel moved with the road.
    assert!(x.iter().all(|v| v.is_finite()));
    assert!(x[12].abs() > 1e-5, "wheel displacement {}", x[12]);
}

/// The generated fixed-size steps, in a closed loop with the classical skyhook force: 10 000 steps each
/// of `...Rk4::step`, the affine RK4 step and the fixed hold step allocate nothing (building them may).
#[test]
fn ten_thousand_fixed_size_steps_allocate_nothing() {
    let system = Quarter7Dof::default().system();
    let dt = 1e-4;
    let rk4 = system.rk4(dt);
    let hold = system.hold(dt);
    let affine = system.rk4_affine(dt);
    let skyhook = |x: &[f64; 14]| {
        if x[11] * (x[11] - x[13]) > 0.0 {
            5000.0 * x[11]
        } else {
            0.0
        }
    };
    let road = |t: f64| 0.01 * (t * 10.0).sin();
    let (mut a, mut b, mut c) = (
        system.zero_state(),
        system.zero_state(),
        system.zero_state(),
    );
    let before = mine();
    for n in 0..10_000 {
        let t = n as f64 * dt;
        let u = [skyhook(&a)];
        rk4.step(
            &mut a,
            &u,
            &[[road(t)], [road(t + 0.5 * dt)], [road(t + dt)]],
        );
        let u = [skyhook(&b)];
        hold.step(&mut b, &u, &[road(t)], &[road(t + dt)]);
        let u = [skyhook(&c)];
        affine.step(
            &mut c,
            &u,
            &[[road(t)], [road(t + 0.5 * dt)], [road(t + dt)]],
        );
    }
    let after = mine();
    assert_eq!(
        after - before,
        0,
        "the steps allocated {} times",
        after - before
    );
    // Both moved the wheel with the road, and agree (both are accurate at this step; the switching
    // force may switch a step apart, hence the loose tolerance).
    assert!(a[12].abs() > 1e-5, "wheel displacement {}", a[12]);
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for ((p, q), r) in a.iter().zip(&b).zip(&c) {
        assert!((p - q).abs() < 1e-2 * scale, "{p} vs {q}");
        assert!((p - r).abs() < 1e-2 * scale, "{p} vs {r}");
    }
}

/// The whole simulation loop (road, skyhook controller, integrator, finiteness check and the recorder
/// writing every sample into its reserved storage) on the generated 7-DOF allocates nothing, for both
/// integrators.
#[test]
fn the_simulation_loop_with_skyhook_and_a_bump_allocates_nothing() {
    use qov_core::time::control::{Law, Limits, SkyhookVariant, Suspension};
    use qov_core::time::road::{Bump, Profile, RoadInput};
    use qov_core::time::simulate::{Integrator, Options, Recorder, Simulation};

    let b = qov_models::builtin("quarter-7dof").unwrap();
    let model = qov_core::load(b.file, b.text).unwrap();
    let p = Quarter7Dof::default();
    let system = p.system();
    let values = p.parameter_values();
    let road = RoadInput::for_model(&model, &values, Profile::Bump(Bump::default())).unwrap();
    for integrator in [Integrator::Rk4, Integrator::Zoh] {
        let controller = Suspension::new(
            &model,
            &values,
            Law::Skyhook {
                gain: 5000.0,
                variant: SkyhookVariant::default(),
            },
            Limits {
                semi_active: true,
                max_force: Some(2000.0),
            },
        )
        .unwrap();
        let options = Options {
            dt: 1e-4,
            duration: 1.0,
            integrator,
        };
        let mut sim = Simulation::new(&system, &road, controller, options).unwrap();
        let mut recorder = Recorder::new(&system, sim.steps(), options.dt, 1);
        let before = mine();
        sim.run(&mut recorder).unwrap();
        let after = mine();
        assert_eq!(
            after - before,
            0,
            "{integrator:?}: the simulation loop allocated {} times",
            after - before
        );
        let t = recorder.finish();
        assert_eq!(t.len(), 10_001);
        // The run did something: the skyhook pushed, the chassis rose over the bump.
        assert!(t.controls.iter().any(|u| u.abs() > 10.0));
        assert!(t.state(10).fold(0.0f64, f64::max) > 0.01);
    }
}
