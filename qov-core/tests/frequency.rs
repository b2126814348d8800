//! The linear frequency response against closed forms (1-DOF, 2-DOF quarter car) and against an independent
//! dense complex solve of (jw I - A) x = b for every model file under `models/`.

use nalgebra::{Complex, DMatrix, DVector};
use qov_core::assembly::assemble;
use qov_core::freq::frequency::{
    FrequencyError, InputChannel, LinearResponse, Spacing, grid, phase_deg,
};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;
use std::f64::consts::PI;

fn system(name: &str, text: &str, sets: &[&str]) -> NumericSystem {
    let model = qov_core::load(name, text).unwrap_or_else(|d| panic!("{}", d.render()));
    let symbolic = assemble(&model).expect("assembles");
    let mut params = ParameterSet::defaults(&model);
    for s in sets {
        params.assign(&model, s).expect("valid --set");
    }
    NumericSystem::new(&symbolic, &params)
}

fn relative(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// A mass on a spring and a damper to the road: the damper ends on the road, so road velocity enters
/// (Bw_rate, and Dw_rate for the acceleration).
const ONE_DOF: &str = r#"
model one_dof "mass on a spring and a damper to the road"
param m = 250 kg
param k = 16000 N/m
param c = 900 N*s/m
mass body dof = x mass = m
road y
spring k body -- y
damper c body -- y
output acc = acceleration(body)
output spring_force = force(k)
"#;

#[test]
fn one_dof_transmissibility_and_phase_match_the_closed_form() {
    let sys = system("one_dof.qov", ONE_DOF, &[]);
    assert!(
        sys.bw_rate.iter().any(|v| *v != 0.0),
        "the damper to the road must give a road-rate term"
    );
    let (m, k, c) = (250.0, 16000.0, 900.0);
    let response = LinearResponse::new(&sys).unwrap();
    let input = response.input("y").unwrap();
    let frequencies = grid(0.01, 100.0, 500, Spacing::Log).unwrap();
    let r = response.sweep(input, &frequencies).unwrap();
    let t = r.transmissibility();
    let (x, acc, force) = (
        r.output("x").unwrap(),
        r.output("acc").unwrap(),
        r.output("spring_force").unwrap(),
    );
    let mut worst = 0.0_f64;
    for (i, &f) in frequencies.iter().enumerate() {
        let w = 2.0 * PI * f;
        // |X/Y| = sqrt((k^2 + (c w)^2) / ((k - m w^2)^2 + (c w)^2)),
        // arg X/Y = atan2(c w, k) - atan2(c w, k - m w^2).
        let magnitude =
            ((k * k + (c * w).powi(2)) / ((k - m * w * w).powi(2) + (c * w).powi(2))).sqrt();
        let phase = ((c * w).atan2(k) - (c * w).atan2(k - m * w * w)).to_degrees();
        let exact = Complex::new(k, c * w) / Complex::new(k - m * w * w, c * w);
        let e_mag = (t.magnitude("x").unwrap()[i] - magnitude).abs() / magnitude;
        let e_phase = (t.phase("x").unwrap()[i] - phase).abs() / phase.abs().max(1.0);
        let e_x = relative(x[i], exact);
        // Acceleration = (jw)^2 X; the spring's force on its first end (the body) = k (Y - X).
        let e_acc = relative(acc[i], -w * w * exact);
        let e_force = relative(force[i], k * (Complex::new(1.0, 0.0) - exact));
        for (what, e) in [
            ("|X/Y|", e_mag),
            ("phase", e_phase),
            ("X/Y", e_x),
            ("acc", e_acc),
            ("force", e_force),
        ] {
            assert!(e < 1e-9, "{what} at {f} Hz: relative error {e:e}");
            worst = worst.max(e);
        }
        assert!((phase_deg(exact) - phase).abs() < 1e-9);
    }
    eprintln!(
        "1-DOF: worst relative error {worst:e} over {} frequencies",
        frequencies.len()
    );
}

#[test]
fn two_dof_sprung_transmissibility_matches_the_closed_form() {
    let text = include_str!("../../models/quarter-2dof.qov");
    for sets in [&[][..], &["csp=400", "ksp=35000", "mu=55"][..]] {
        let model = qov_core::load("quarter-2dof.qov", text).unwrap();
        let mut params = ParameterSet::defaults(&model);
        for s in sets {
            params.assign(&model, s).unwrap();
        }
        let p = |n: &str| params.get(n).unwrap();
        let (ms, mu, ks, cs, kt) = (p("ms"), p("mu"), p("ksp"), p("csp"), p("kt"));
        let sys = NumericSystem::new(&assemble(&model).unwrap(), &params);
        let response = LinearResponse::new(&sys).unwrap();
        let input = response.input("zr").unwrap();
        let frequencies = grid(0.05, 40.0, 300, Spacing::Log).unwrap();
        let r = response.sweep(input, &frequencies).unwrap();
        for (i, &f) in frequencies.iter().enumerate() {
            let w = 2.0 * PI * f;
            // ms zs'' = -P (zs - zu), mu zu'' = P (zs - zu) - kt (zu - zr), with P = ks + cs s, s = jw:
            //   Zs/Zr = kt P / ((ms s^2 + P)(mu s^2 + P + kt) - P^2)
            //   Zu/Zr = kt (ms s^2 + P) / ((ms s^2 + P)(mu s^2 + P + kt) - P^2)
            let s = Complex::new(0.0, w);
            let pp = ks + cs * s;
            let den = (ms * s * s + pp) * (mu * s * s + pp + kt) - pp * pp;
            let zs = kt * pp / den;
            let zu = kt * (ms * s * s + pp) / den;
            let e_s = relative(r.output("zsp").unwrap()[i], zs);
            let e_u = relative(r.output("zu").unwrap()[i], zu);
            let e_d = relative(r.output("suspension_deflection").unwrap()[i], zs - zu);
            assert!(
                e_s < 1e-9 && e_u < 1e-9 && e_d < 1e-9,
                "{sets:?} at {f} Hz: {e_s:e} {e_u:e} {e_d:e}"
            );
        }
    }
}

/// The reference: a dense complex LU of (jw I - A) per frequency, on the unreduced, unbalanced A. Returns each
/// output's value and its normwise scale `|d| + w |d_rate| + sum_j |c_j| max_j |x_j|`. A backward-stable
/// solve bounds the error of x normwise (|dx| <= kappa eps max|x|), so an output that is tiny against that
/// scale (the chest's response at 57 Hz to the rear actuator of a full car, 1e-11 against states of 1e-4; or
/// a small difference of large terms) has a relative error of kappa eps times the ratio, by any method.
fn dense(sys: &NumericSystem, input: usize, w: f64) -> Vec<(Complex<f64>, f64)> {
    let n = sys.a.nrows();
    let nc = sys.controls.len();
    let (b, b_rate, d, d_rate): (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) = if input < nc {
        let col = |m: &DMatrix<f64>| m.column(input).iter().copied().collect::<Vec<f64>>();
        (
            col(&sys.bu),
            vec![0.0; n],
            col(&sys.du),
            vec![0.0; sys.outputs.len()],
        )
    } else {
        let r = input - nc;
        let col = |m: &DMatrix<f64>| m.column(r).iter().copied().collect::<Vec<f64>>();
        (
            col(&sys.bw),
            col(&sys.bw_rate),
            col(&sys.dw),
            col(&sys.dw_rate),
        )
    };
    let m = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(-sys.a[(i, j)], if i == j { w } else { 0.0 })
    });
    let rhs = DVector::from_fn(n, |i, _| Complex::new(b[i], w * b_rate[i]));
    let x = m.lu().solve(&rhs).expect("jw I - A is regular");
    (0..sys.outputs.len())
        .map(|o| {
            let mut y = Complex::new(d[o], w * d_rate[o]);
            let largest = x.iter().fold(0.0_f64, |m, v| m.max(v.norm()));
            let mut scale = d[o].abs() + (w * d_rate[o]).abs();
            for j in 0..n {
                y += sys.c[(o, j)] * x[j];
                scale += sys.c[(o, j)].abs() * largest;
            }
            (y, scale)
        })
        .collect()
}

/// Every `.qov` file under `models/`: the built-in models.
fn builtin_files() -> Vec<(String, String)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("models/ exists")
        .filter_map(|e| {
            let path = e.ok()?.path();
            (path.extension()? == "qov").then(|| {
                (
                    path.display().to_string(),
                    std::fs::read_to_string(&path).unwrap(),
                )
            })
        })
        .collect();
    files.sort();
    assert!(files.len() >= 3, "found {} model files", files.len());
    files
}

#[test]
fn hessenberg_response_equals_a_dense_solve_for_every_builtin() {
    // xorshift64*: reproducible "random" frequencies, log-uniform in 0.2-60 Hz.
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    for (path, text) in builtin_files() {
        let sys = system(&path, &text, &[]);
        let response = LinearResponse::new(&sys).unwrap();
        let (mut worst, mut worst_plain) = (0.0_f64, 0.0_f64);
        for input in 0..sys.controls.len() + sys.roads.len() {
            let channel = if input < sys.controls.len() {
                InputChannel::Control(input)
            } else {
                InputChannel::Road(input - sys.controls.len())
            };
            for _ in 0..200 {
                let f = (0.2_f64.ln() + uniform() * (60.0_f64 / 0.2).ln()).exp();
                let fast = response.at(channel, f).unwrap();
                let reference = dense(&sys, input, 2.0 * PI * f);
                for (o, (a, (b, scale))) in fast.iter().zip(&reference).enumerate() {
                    // Relative to the value, or to its normwise scale where that is larger (see `dense`).
                    let e = (a - b).norm() / b.norm().max(*scale);
                    assert!(
                        e < 1e-10,
                        "{path}: output {} at {f} Hz: {a} vs {b} ({e:e})",
                        sys.outputs[o]
                    );
                    worst = worst.max(e);
                    worst_plain = worst_plain.max(relative(*a, *b));
                }
            }
        }
        eprintln!(
            "{path}: worst difference to the dense solve {worst:e} (plain relative {worst_plain:e})"
        );
    }
}

#[test]
fn batched_sweep_equals_a_dense_solve_for_every_builtin() {
    // `sweep` solves LANES frequencies at once with branch-free pivoting; 203 log-spaced frequencies
    // (a short last batch) from 0.1 to 100 Hz, each output against the dense complex LU within the same
    // normwise 1e-10 as the one-at-a-time solve above.
    let frequencies: Vec<f64> = (0..203)
        .map(|k| 0.1 * 1000f64.powf(k as f64 / 202.0))
        .collect();
    for (path, text) in builtin_files() {
        let sys = system(&path, &text, &[]);
        let response = LinearResponse::new(&sys).unwrap();
        for input in 0..sys.controls.len() + sys.roads.len() {
            let channel = if input < sys.controls.len() {
                InputChannel::Control(input)
            } else {
                InputChannel::Road(input - sys.controls.len())
            };
            let swept = response.sweep(channel, &frequencies).unwrap();
            for (i, &f) in frequencies.iter().enumerate() {
                let reference = dense(&sys, input, 2.0 * PI * f);
                for (o, (b, scale)) in reference.iter().enumerate() {
                    let a = swept.output(&sys.outputs[o]).unwrap()[i];
                    let e = (a - b).norm() / b.norm().max(*scale);
                    assert!(
                        e < 1e-10,
                        "{path}: output {} at {f} Hz: {a} vs {b} ({e:e})",
                        sys.outputs[o]
                    );
                }
            }
        }
    }
}

#[test]
fn seat_to_head_is_the_ratio_of_two_responses() {
    let sys = system(
        "quarter-7dof.qov",
        include_str!("../../models/quarter-7dof.qov"),
        &[],
    );
    let response = LinearResponse::new(&sys).unwrap();
    let zr = response.input("zr").unwrap();
    let frequencies = [0.5, 2.0, 4.5, 8.0];
    let mut r = response.sweep(zr, &frequencies).unwrap();
    let name = r.add_ratio("z1", "zst").unwrap();
    assert_eq!(name, "z1/zst");
    let t = r.transmissibility();
    for (i, f) in frequencies.iter().enumerate() {
        let ratio = r.output("z1").unwrap()[i] / r.output("zst").unwrap()[i];
        assert_eq!(r.output("z1/zst").unwrap()[i], ratio, "at {f} Hz");
        assert_eq!(t.magnitude("z1/zst").unwrap()[i], ratio.norm());
    }
    // An unknown output is an error naming the outputs.
    assert!(matches!(
        r.ratio("z9", "zst"),
        Err(FrequencyError::UnknownOutput { .. })
    ));
}

#[test]
fn bad_inputs_and_grids_are_refused_with_reasons() {
    let sys = system("one_dof.qov", ONE_DOF, &[]);
    let response = LinearResponse::new(&sys).unwrap();
    let e = response.input("zr").unwrap_err();
    assert!(
        e.to_string().contains("unknown input `zr`") && e.to_string().contains('y'),
        "{e}"
    );
    for (from, to, points, spacing, needle) in [
        (2.0, 1.0, 10, Spacing::Log, "below the upper"),
        (1.0, 1.0, 10, Spacing::Linear, "below the upper"),
        (0.1, 20.0, 1, Spacing::Log, "at least 2 points"),
        (0.0, 20.0, 10, Spacing::Log, "positive lower"),
        (-1.0, 20.0, 10, Spacing::Linear, "negative"),
        (f64::NAN, 20.0, 10, Spacing::Linear, "finite"),
    ] {
        let e = grid(from, to, points, spacing).unwrap_err();
        assert!(e.to_string().contains(needle), "{from}..{to}: {e}");
    }
    let g = grid(0.0, 20.0, 5, Spacing::Linear).unwrap();
    assert_eq!(g, [0.0, 5.0, 10.0, 15.0, 20.0]);
    let g = grid(0.1, 10.0, 3, Spacing::Log).unwrap();
    assert_eq!((g[0], g[2]), (0.1, 10.0));
    assert!((g[1] - 1.0).abs() < 1e-15);
    let input = response.input("y").unwrap();
    assert!(matches!(
        response.at(input, -1.0),
        Err(FrequencyError::BadFrequency { .. })
    ));
    // Zero frequency is allowed: the static transmissibility of a grounded model is 1.
    assert!((response.at(input, 0.0).unwrap()[0] - Complex::new(1.0, 0.0)).norm() < 1e-14);
}

#[test]
fn an_undamped_resonance_is_reported_not_returned_as_garbage() {
    // Undamped 1-DOF, exactly at w^2 = k/m with k/m = 4 (so w = 2 rad/s is exact in floating point).
    let text =
        "param m = 1 kg\nparam k = 4 N/m\nmass body dof = x mass = m\nroad y\nspring k body -- y\n";
    let sys = system("undamped.qov", text, &[]);
    let response = LinearResponse::new(&sys).unwrap();
    let input = response.input("y").unwrap();
    let e = response.at(input, 2.0 / (2.0 * PI));
    match e {
        Err(FrequencyError::Singular { .. }) => {}
        // Rounding in 2/(2 pi) * 2 pi may miss the pole by an ulp: then the value is huge, not wrong.
        Ok(v) => assert!(v[0].norm() > 1e12, "{v:?}"),
        Err(other) => panic!("{other}"),
    }
}

#[test]
fn batched_sweep_equals_the_single_frequency_solve() {
    for (path, text) in builtin_files() {
        let sys = system(&path, &text, &[]);
        let response = LinearResponse::new(&sys).unwrap();
        let input = InputChannel::Road(0);
        // 4 lanes per batch: 7 frequencies leave a short last batch.
        let frequencies = [0.0, 0.3, 1.1, 2.9, 7.5, 11.0, 19.0];
        let swept = response.sweep(input, &frequencies).unwrap();
        for (i, &f) in frequencies.iter().enumerate() {
            let single = response.at(input, f).unwrap();
            for (o, v) in single.iter().enumerate() {
                let b = swept.values[o][i];
                // The same operations in the same order on each lane: equal to rounding (in practice, bitwise).
                assert!(
                    (b - v).norm() <= 4.0 * f64::EPSILON * v.norm(),
                    "{path} {f} Hz: {b} vs {v}"
                );
            }
        }
        assert_eq!(swept.frequency_hz, frequencies);
    }
}
