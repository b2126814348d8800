//! `qov sim`, run as a user runs it: the JSON interface, generated code against the run-time evaluator,
//! the output folder, roads, the parameter file's controller table, and bad input.

use serde_json::Value;
use std::path::PathBuf;

mod common;
use common::{fails_with, json, model_file, ok};

const SKYHOOK: [&str; 11] = [
    "--road",
    "bump",
    "--controller",
    "skyhook",
    "--csky",
    "5000",
    "--duration",
    "3",
    "--dt",
    "1e-4",
    "--format",
];

fn skyhook_json(model: &str, extra: &[&str]) -> Value {
    let mut args = vec!["sim", model];
    args.extend(SKYHOOK);
    args.push("json");
    args.extend(extra);
    json(&args)
}

#[test]
fn json_has_the_issues_keys() {
    let v = skyhook_json("quarter-7dof", &[]);
    assert_eq!(v["engine"], "generated");
    assert_eq!(v["controller"]["law"], "skyhook");
    assert_eq!(v["controller"]["variant"], "classical");
    let metrics = v["metrics"].as_object().unwrap();
    for name in [
        "z1",
        "z2",
        "z3",
        "z4",
        "zst",
        "zsp",
        "zu",
        "suspension_deflection",
        "tyre_force",
    ] {
        let m = metrics
            .get(name)
            .unwrap_or_else(|| panic!("no metrics for {name}"));
        for key in [
            "peak",
            "overshoot",
            "settling_time",
            "rms",
            "peak_acceleration",
            "rms_acceleration",
        ] {
            assert!(m.get(key).is_some(), "{name} lacks {key}");
        }
    }
    assert!(metrics["zsp"]["peak_acceleration"].as_f64().unwrap() > 0.0);
    assert!(metrics["chassis_acceleration"]["peak_acceleration"].is_null());
    let d = &v["suspension_deflection"];
    assert!(d["min"].as_f64().unwrap() < 0.0 && d["max"].as_f64().unwrap() > 0.0);
    assert_eq!(d["within_limit"], true);
    assert_eq!(v["iso2631"]["location"], "zst");
    assert_eq!(v["iso2631"]["weighting"], "Wk");
    assert!(v["iso2631"]["a_w"].as_f64().unwrap() > 0.0);
    assert!(v["iso2631"]["category"].is_string());
    assert!(v["max_force"].as_f64().unwrap() > 100.0);
    // Static tyre load of a quarter model: the total mass times g.
    let total: f64 = 6.184 + 12.65 + 10.76 + 21.16 + 25.0 + 325.0 + 40.0;
    let s = v["tyre_load"]["kt"]["static_load"].as_f64().unwrap();
    assert!((s - total * 9.80665).abs() < 1e-6, "{s}");
    assert_eq!(v["tyre_load"]["kt"]["leaves_road"], false);
}

fn assert_same_numbers(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-12),
                "{path}: {x} vs {y}"
            );
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (k, v) in x {
                assert_same_numbers(v, &y[k], &format!("{path}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                assert_same_numbers(p, q, &format!("{path}[{i}]"));
            }
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn generated_code_and_the_run_time_evaluator_give_the_same_metrics() {
    let file = model_file("quarter-7dof");
    for extra in [&["--set", "ksp=25000"][..], &["--integrator", "zoh"][..]] {
        let generated = skyhook_json("quarter-7dof", extra);
        let runtime = skyhook_json(&file, extra);
        assert_eq!(generated["engine"], "generated");
        assert_eq!(runtime["engine"], "runtime");
        for key in [
            "metrics",
            "suspension_deflection",
            "iso2631",
            "max_force",
            "tyre_load",
        ] {
            assert_same_numbers(&generated[key], &runtime[key], key);
        }
    }
}

#[test]
fn out_writes_the_time_series_and_the_metrics_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_s = out.display().to_string();
    let stdout = json(&[
        "sim",
        "quarter-7dof",
        "--controller",
        "skyhook",
        "--duration",
        "1",
        "--format",
        "json",
        "--out",
        &out_s,
        "--csv-every",
        "10",
    ]);
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(written, stdout);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..4], ["time", "zr", "z1", "z1_dot"]);
    for column in [
        "zu_dot",
        "z1_ddot",
        "zsp_ddot",
        "zu_ddot",
        "fd",
        "suspension_deflection",
    ] {
        assert!(header.contains(&column), "no column {column}: {header:?}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // 1 s at 1e-4 s, every 10th step: 1001 rows, the last at t = 1.
    assert_eq!(rows.len(), 1001);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert!((rows[1000][0] - 1.0).abs() < 1e-12);
    // The road column is the bump.
    let at = |t: f64| rows.iter().find(|r| (r[0] - t).abs() < 1e-9).unwrap()[1];
    assert!((at(0.625) - 0.03).abs() < 1e-12);
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn an_unwritable_out_folder_fails_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let out: PathBuf = file.join("run");
    let out_s = out.display().to_string();
    // A run that would take long (and would fail on its step) must not start: the folder error comes first.
    let t = std::time::Instant::now();
    let err = fails_with(
        1,
        &[
            "sim",
            "quarter-7dof",
            "--duration",
            "100000",
            "--dt",
            "1",
            "--out",
            &out_s,
        ],
    );
    assert!(
        err.contains("cannot write") && err.contains("a-file"),
        "{err}"
    );
    assert!(t.elapsed().as_secs_f64() < 5.0);
    assert!(!out.exists());
}

#[test]
fn bad_input_is_refused_with_a_clear_message() {
    // RK4 step beyond the stability limit: the message names the largest stable step.
    let err = fails_with(1, &["sim", "quarter-7dof", "--dt", "0.05"]);
    assert!(err.contains("RK4's stability limit"), "{err}");
    assert!(err.contains("dt <= 1.5082e-2 s"), "{err}");
    assert!(err.contains("--integrator zoh"), "{err}");
    // The exact integrator takes that step.
    ok(&[
        "sim",
        "quarter-7dof",
        "--dt",
        "0.05",
        "--integrator",
        "zoh",
        "--format",
        "json",
    ]);
    // A NaN parameter.
    let err = fails_with(1, &["sim", "quarter-7dof", "--set", "k1=NaN"]);
    assert!(err.contains("k1") && err.contains("finite"), "{err}");
    // An unknown controller: a usage error (exit 2) listing the controllers.
    let err = fails_with(2, &["sim", "quarter-7dof", "--controller", "skyhok"]);
    assert!(
        err.contains("possible values: passive, skyhook, groundhook, hybrid"),
        "{err}"
    );
    assert!(err.contains("'skyhook'"), "{err}");
    // Road mistakes.
    let err = fails_with(1, &["sim", "quarter-7dof", "--road", "bumpy"]);
    assert!(err.contains("did you mean `bump`"), "{err}");
    let err = fails_with(
        1,
        &[
            "sim",
            "quarter-7dof",
            "--road",
            "sine",
            "--bump-height",
            "0.1",
        ],
    );
    assert!(
        err.contains("--bump-height applies to --road bump"),
        "{err}"
    );
    let err = fails_with(1, &["sim", "quarter-7dof", "--road", "bump:heigth=0.1"]);
    assert!(err.contains("did you mean `height`"), "{err}");
    let err = fails_with(1, &["sim", "quarter-7dof", "--road", "bump:length=0"]);
    assert!(err.contains("length") && err.contains("positive"), "{err}");
    let err = fails_with(1, &["sim", "quarter-7dof", "--road", "iso8608:class=J"]);
    assert!(err.contains("ISO 8608 road class"), "{err}");
    // Controller mistakes.
    let err = fails_with(
        1,
        &[
            "sim",
            "quarter-7dof",
            "--controller",
            "hybrid",
            "--alpha",
            "1.5",
        ],
    );
    assert!(err.contains("alpha"), "{err}");
    let err = fails_with(1, &["sim", "quarter-7dof", "--dt", "-1"]);
    assert!(err.contains("--dt must be a positive"), "{err}");
    // A negative bump is a pothole, and fine.
    ok(&[
        "sim",
        "quarter-7dof",
        "--bump-height",
        "-0.02",
        "--duration",
        "1",
    ]);
}

#[test]
fn roads_bumps_and_random_profiles_are_settable_and_reproducible() {
    let base = ["sim", "quarter-2dof", "--format", "json", "--duration", "2"];
    let run = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend(extra);
        json(&a)
    };
    let peak = |v: &Value| v["metrics"]["zsp"]["peak"].as_f64().unwrap();
    // The bump flags and the inline settings say the same.
    let a = run(&["--bump-height", "0.05", "--bump-length", "0.3"]);
    let b = run(&["--road", "bump:height=0.05,length=0.3"]);
    assert_eq!(peak(&a), peak(&b));
    assert!(peak(&a) > peak(&run(&[])));
    let err = fails_with(
        1,
        &[
            "sim",
            "quarter-2dof",
            "--road",
            "bump:height=0.05",
            "--bump-height",
            "0.05",
        ],
    );
    assert!(err.contains("say the same thing"), "{err}");
    // ISO 8608: the same seed gives the same run, another seed another, a rougher class more motion.
    let c1 = run(&["--road", "iso8608:class=C,speed=20,seed=1"]);
    let c1_again = run(&["--road", "iso8608:class=C", "--speed", "20", "--seed", "1"]);
    let c2 = run(&["--road", "iso8608:class=C,speed=20,seed=2"]);
    let e1 = run(&["--road", "iso8608:class=E,speed=20,seed=1"]);
    assert_eq!(c1["metrics"], c1_again["metrics"]);
    assert_ne!(peak(&c1), peak(&c2));
    // Same phases, class E is 4x C's Gd twice over: every height 4 times larger, and so the response.
    assert!(
        (peak(&e1) / peak(&c1) - 4.0).abs() < 1e-9,
        "{} {}",
        peak(&e1),
        peak(&c1)
    );
    assert!(c1["metrics"]["zsp"]["overshoot"].is_null());
    // Sine and chirp.
    let s = run(&[
        "--road",
        "sine",
        "--amplitude",
        "0.015",
        "--frequency",
        "1.2",
    ]);
    assert!(
        peak(&s) > 0.015,
        "near the sprung resonance the body moves more than the road"
    );
    run(&["--road", "chirp:f0=0.5,f1=15"]);
}

#[test]
fn a_csv_road_over_distance_matches_the_same_bump_over_time() {
    let dir = tempfile::tempdir().unwrap();
    // The paper's bump, 0.25 s at 10 m/s = 2.5 m long, starting 5 m in, sampled every 1 cm.
    let mut text = String::from("distance,height\n");
    for i in 0..=1500 {
        let x = i as f64 * 0.01;
        let h = if (5.0..=7.5).contains(&x) {
            0.015 * (1.0 - (2.0 * std::f64::consts::PI * (x - 5.0) / 2.5).cos())
        } else {
            0.0
        };
        text.push_str(&format!("{x},{h}\n"));
    }
    let path = dir.path().join("bump.csv");
    std::fs::write(&path, text).unwrap();
    let spec = format!("csv:{},speed=10", path.display());
    let csv = json(&[
        "sim",
        "quarter-7dof",
        "--road",
        &spec,
        "--format",
        "json",
        "--duration",
        "3",
    ]);
    let bump = json(&["sim", "quarter-7dof", "--format", "json", "--duration", "3"]);
    let p = |v: &Value| v["metrics"]["zsp"]["peak"].as_f64().unwrap();
    assert!(
        (p(&csv) / p(&bump) - 1.0).abs() < 1e-3,
        "{} vs {}",
        p(&csv),
        p(&bump)
    );
    let err = fails_with(
        1,
        &[
            "sim",
            "quarter-7dof",
            "--road",
            &format!("csv:{}", path.display()),
        ],
    );
    assert!(err.contains("speed"), "{err}");
}

#[test]
fn the_parameter_file_sets_model_parameters_and_the_controller() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.toml");
    std::fs::write(
        &path,
        "ksp = 25000\n[controller]\nkind = \"skyhook\"\ncsky = 4000\nvariant = \"paper\"\nsemi_active = true\nmax_force = 300\n",
    )
    .unwrap();
    let p = path.display().to_string();
    let v = json(&[
        "sim",
        "quarter-7dof",
        "--params",
        &p,
        "--format",
        "json",
        "--duration",
        "2",
    ]);
    assert_eq!(v["controller"]["law"], "skyhook");
    assert_eq!(v["controller"]["csky"], 4000.0);
    assert_eq!(v["controller"]["variant"], "paper");
    assert_eq!(v["controller"]["semi_active"], true);
    assert!(v["max_force"].as_f64().unwrap() <= 300.0 + 1e-9);
    // The flags win over the file.
    let v = json(&[
        "sim",
        "quarter-7dof",
        "--params",
        &p,
        "--csky",
        "6000",
        "--format",
        "json",
        "--duration",
        "1",
    ]);
    assert_eq!(v["controller"]["csky"], 6000.0);
    // The model's own csky parameter is the gain when nothing else sets it.
    let v = json(&[
        "sim",
        "quarter-2dof",
        "--controller",
        "skyhook",
        "--set",
        "csky=4500",
        "--format",
        "json",
        "--duration",
        "1",
    ]);
    assert_eq!(v["controller"]["csky"], 4500.0);
    // Mistakes in the file are reported with their place.
    std::fs::write(&path, "[controller]\nvariant = \"karnopp\"\ncsk = 1\n").unwrap();
    let err = fails_with(1, &["sim", "quarter-7dof", "--params", &p]);
    assert!(err.contains("p.toml:2:"), "{err}");
    assert!(err.contains("unknown controller setting `csk`"), "{err}");
}

#[test]
fn text_output_reads_as_a_summary() {
    let out = ok(&[
        "sim",
        "quarter-3dof",
        "--controller",
        "groundhook",
        "--cgnd",
        "3000",
        "--duration",
        "2",
    ]);
    assert!(
        out.contains("deflection against the travel limit (chassis - wheel)"),
        "{out}"
    );
    assert!(out.contains("ISO 2631-1 Wk at zst"), "{out}");
    assert!(out.contains("tyre `kt`"), "{out}");
}

#[test]
fn half_and_full_cars_run_per_corner_with_delayed_rear_roads() {
    for model in ["half-car", "full-car-passenger"] {
        let generated = skyhook_json(model, &[]);
        let runtime = skyhook_json(&model_file(model), &[]);
        assert_eq!(generated["engine"], "generated");
        for key in ["metrics", "suspension_deflection", "tyre_load"] {
            assert_same_numbers(&generated[key], &runtime[key], key);
        }
        // One deflection per actuator, one static load per tyre, adding up to the car's weight.
        let corners = generated["suspension_deflection"]["measured"]
            .as_array()
            .unwrap()
            .len();
        let tyres = generated["tyre_load"].as_object().unwrap();
        assert_eq!(corners, tyres.len());
        assert!(corners == 2 || corners == 4);
        assert!(
            tyres
                .values()
                .all(|t| t["static_load"].as_f64().unwrap() > 1000.0)
        );
    }
}

/// The left and right tracks of a full car: equal tracks excite no roll; independent ones do.
#[test]
fn iso8608_track_coherence_sets_the_roll_of_a_full_car() {
    let roll = |coherence: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_qov"))
            .args([
                "sim",
                "full-car",
                "--road",
                &format!("iso8608:class=C,speed=20,coherence={coherence}"),
            ])
            .args(["--duration", "2", "--dt", "1e-3", "--format", "json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        json["metrics"]["phi"]["rms"].as_f64().unwrap()
    };
    let equal = roll("1");
    let independent = roll("0");
    // Equal tracks and a left/right-symmetric car: roll stays at rounding level.
    assert!(equal < 1e-12, "roll rms with equal tracks {equal}");
    assert!(
        independent > 1e-3,
        "roll rms with independent tracks {independent}"
    );
    // A model without a right track refuses the option.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_qov"))
        .args([
            "sim",
            "quarter-7dof",
            "--road",
            "iso8608:coherence=0.5",
            "--duration",
            "1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("right track"));
}

#[test]
fn timing_repeat_reports_the_runs_and_leaves_the_results_alone() {
    // The repeats record into the first run's memory; the metrics printed are the last run's and must
    // be the single run's, to the bit.
    let args = [
        "sim",
        "quarter-2dof",
        "--controller",
        "skyhook",
        "--duration",
        "0.8",
        "--format",
        "json",
        "--timing",
    ];
    let once = json(&args);
    let mut repeated_args = args.to_vec();
    repeated_args.extend(["--repeat", "3"]);
    let repeated = json(&repeated_args);
    assert_eq!(once["timing"]["runs"], 1);
    assert_eq!(repeated["timing"]["runs"], 3);
    let t = &repeated["timing"];
    for key in [
        "ns_per_step",
        "loop_ns_per_step",
        "derive_ns_per_step",
        "first_ns_per_step",
    ] {
        assert!(t[key].as_f64().is_some_and(|v| v > 0.0), "{key}: {t}");
    }
    let strip = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("timing");
        v
    };
    assert_eq!(strip(repeated), strip(once));
}

/// --repeat only means something with --timing, and at least once: otherwise a usage error, for both
/// commands that take it.
#[test]
fn repeat_needs_timing_and_a_positive_count() {
    for (args, says) in [
        (vec!["sim", "quarter-2dof", "--repeat", "3"], "--timing"),
        (vec!["freq", "quarter-2dof", "--repeat", "3"], "--timing"),
        (
            vec!["sim", "quarter-2dof", "--timing", "--repeat", "0"],
            "--repeat",
        ),
        (
            vec!["freq", "quarter-2dof", "--timing", "--repeat", "0"],
            "--repeat",
        ),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_qov"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
