//! The batched sweep kernel alone, on one thread, for profilers: 800 runs of quarter-7dof (skyhook, the
//! paper's bump, RK4, 1000 steps of 1e-3 s, `qov sweep`'s default metrics), batched as `qov sweep` batches
//! them (ten stiffnesses, each shared by the 80 runs of its csky values), set up beforehand.
//!
//! `cargo run --release --example sweep_kernel` prints the median run-steps per second of 9 passes;
//! `benches/instructions.sh` runs one pass under callgrind and gives the instructions per 8-lane step.
//! Set `PASSES=N` for another number of passes, `METRICS=a,b` for other metrics than the defaults,
//! `PRECISION=f32` for the f32 kernel ([`LANES_F32`] lanes), `DISTINCT=1` for a stiffness per run (every
//! batch's coefficients per lane).
#![forbid(unsafe_code)]

use qov::core::model::ParameterSet;
use qov::core::study::Selection;
use qov::core::study::batch::{LANES, LANES_F32, Lane, Outcome, Plan, Setup};
use qov::core::system::NumericSystem;
use qov::core::system::state_space::StateSpace;
use qov::core::time::control::{Law, Limits, SkyhookVariant, Suspension};
use qov::core::time::road::{Bump, Profile, RoadInput};
use qov::core::time::simulate::{Integrator, Options};
use qov::models::{Visitor, builtin, with_generated};
use std::time::Instant;

const STIFFNESSES: usize = 10;
const GAINS: usize = 80;
const STEPS: usize = 1000;

fn main() {
    let b = builtin("quarter-7dof").expect("built-in");
    let model = qov::load(b.file, b.text).expect("valid");
    // METRICS=a,b selects metrics as `qov sweep --metrics` does (default: the sweep's defaults).
    let names: Vec<String> = std::env::var("METRICS")
        .map(|m| {
            m.split(',')
                .filter(|n| !n.is_empty())
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default();
    let selection = Selection::new(&model, &names, None, true, 1e-3).expect("metrics");
    let options = Options {
        dt: 1e-3,
        duration: STEPS as f64 * 1e-3,
        integrator: Integrator::Rk4,
    };
    let plan = Plan::new(&model, &selection, options).expect("batched metrics");
    struct Numeric;
    impl Visitor for Numeric {
        type Output = NumericSystem;
        fn visit<M: StateSpace + Sync>(self, s: &M) -> NumericSystem {
            s.numeric()
        }
    }
    // DISTINCT=1 gives every run a stiffness of its own (a setup per run, per-lane coefficients).
    let distinct = std::env::var("DISTINCT").is_ok_and(|d| d == "1");
    let mut setups: Vec<Setup> = Vec::new();
    let mut runs: Vec<(Suspension, RoadInput)> = Vec::new();
    for k in 0..STIFFNESSES {
        let mut p = ParameterSet::defaults(&model);
        for g in 0..GAINS {
            if g == 0 || distinct {
                p.set(&model, "ksp", 15000.0 + 1500.0 * k as f64 + g as f64)
                    .expect("ksp");
                let numeric = with_generated("quarter-7dof", p.iter(), Numeric)
                    .expect("built-in")
                    .expect("parameters");
                setups.push(plan.setup(&numeric, p.values()).expect("setup"));
            }
            let law = Law::Skyhook {
                gain: 1000.0 + 50.0 * g as f64,
                variant: SkyhookVariant::default(),
            };
            let controller =
                Suspension::new(&model, p.values(), law, Limits::default()).expect("controller");
            let road = RoadInput::for_model(&model, p.values(), Profile::Bump(Bump::default()))
                .expect("road");
            runs.push((controller, road));
        }
    }
    let lanes: Vec<Lane<'_>> = runs
        .iter()
        .enumerate()
        .map(|(i, (controller, road))| Lane {
            setup: &setups[if distinct { i } else { i / GAINS }],
            controller,
            road,
        })
        .collect();
    let passes: usize = std::env::var("PASSES")
        .ok()
        .and_then(|p| p.parse().ok())
        .unwrap_or(9)
        .max(1);
    let f32 = match std::env::var("PRECISION").as_deref() {
        Ok("f32") => true,
        Ok("f64") | Err(_) => false,
        Ok(other) => panic!("PRECISION={other}: expected f32 or f64"),
    };
    let width = if f32 { LANES_F32 } else { LANES };
    let mut seconds = Vec::with_capacity(passes);
    let mut sum = 0.0;
    for _ in 0..passes {
        let t = Instant::now();
        let out = if f32 {
            plan.run_lanes_in::<f32, LANES_F32>(&lanes)
        } else {
            plan.run_lanes::<LANES>(&lanes)
        };
        seconds.push(t.elapsed().as_secs_f64());
        for o in &out {
            match o {
                Outcome::Metrics(m) => sum += m.iter().flatten().sum::<f64>(),
                other => panic!("a run did not finish: {other:?}"),
            }
        }
    }
    seconds.sort_by(f64::total_cmp);
    let run_steps = (lanes.len() * STEPS) as f64;
    // The batch-steps of one pass, which benches/instructions.sh divides the instruction count by.
    println!(
        "batch-steps per pass: {}",
        lanes.len().div_ceil(width) * STEPS
    );
    println!(
        "batched kernel{}, one thread, {} runs x {STEPS} steps ({} batches of {width}): median of {passes} {:.3e} run-steps/s, best {:.3e} (checksum {sum:.6e})",
        if f32 { " in f32" } else { "" },
        lanes.len(),
        lanes.len() / width,
        run_steps / seconds[seconds.len() / 2],
        run_steps / seconds[0],
    );
}
