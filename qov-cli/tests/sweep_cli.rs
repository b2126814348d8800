//! `qov sweep`, run as a user runs it: shards merged equal the whole study byte for byte (grid and random
//! sampling), a sweep over csky reproduces `qov sim`'s metrics for the same csky, generated code against
//! the run-time evaluator, the CSV's shape, and bad input refused with a clear message before any work
//! (and with nothing written).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;
use common::{column, fails, model_file, ok, qov, table};

const SHORT: [&str; 4] = ["--duration", "1", "--dt", "1e-3"];

fn study_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "sweep",
        "quarter-7dof",
        "--controller",
        "skyhook",
        "--vary",
        "csky=1000:8000:5",
        "--vary",
        "ksp=15000:30000:4",
        "--metric",
        "zsp.peak,zsp.settling_time,chassis_acceleration.settling_time,suspension.range,iso2631.vdv",
    ];
    v.extend(SHORT);
    v.extend_from_slice(extra);
    v
}

#[test]
fn shards_merged_equal_the_whole_study_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let whole = path("whole.csv");
    let summary = ok(&study_args(&["--out", &whole]));
    assert!(
        summary.contains("20 runs") && summary.contains("run-steps/s"),
        "{summary}"
    );
    let whole_text = std::fs::read_to_string(&whole).unwrap();
    // Stdout without --out is the same file.
    assert_eq!(ok(&study_args(&[])), whole_text);
    for n in [1usize, 3, 7] {
        let mut shards = Vec::new();
        for k in 1..=n {
            let file = path(&format!("shard-{k}-of-{n}.csv"));
            let shard = format!("{k}/{n}");
            ok(&study_args(&["--shard", &shard, "--out", &file]));
            shards.push(file);
        }
        shards.reverse();
        let merged = path(&format!("merged-{n}.csv"));
        let mut args = vec!["sweep", "--merge"];
        args.extend(shards.iter().map(String::as_str));
        args.extend(["--out", &merged]);
        assert!(ok(&args).contains("20 runs"));
        assert_eq!(
            std::fs::read(&merged).unwrap(),
            whole_text.as_bytes(),
            "{n} shards"
        );
        // And to stdout.
        let mut args = vec!["sweep", "--merge"];
        args.extend(shards.iter().map(String::as_str));
        assert_eq!(ok(&args), whole_text);
    }
    // No temporary file is left behind.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.starts_with(".qov-sweep-"), "{name} left behind");
    }
}

#[test]
fn random_sampling_shards_merge_too_and_the_seed_reproduces() {
    let dir = tempfile::tempdir().unwrap();
    let args = |seed: &str, extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "sweep",
            "quarter-7dof",
            "--vary",
            "ksp=15000:30000",
            "--vary",
            "msp=250:400",
            "--samples",
            "9",
            "--seed",
            seed,
            "--metric",
            "zsp.rms,tyre_load.kt.max_load_ratio",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.extend(SHORT.iter().map(|s| s.to_string()));
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let run = |seed: &str, extra: &[&str]| {
        ok(&args(seed, extra)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>())
    };
    let whole = run("5", &[]);
    assert_eq!(run("5", &[]), whole, "the same seed gives the same study");
    assert_ne!(run("6", &[]).replace("seed 6", "seed 5"), whole);
    let a = dir.path().join("a.csv").display().to_string();
    let b = dir.path().join("b.csv").display().to_string();
    run("5", &["--shard", "1/2", "--out", &a]);
    run("5", &["--shard", "2/2", "--out", &b]);
    assert_eq!(ok(&["sweep", "--merge", &b, &a]), whole);
    let (header, rows) = table(&whole);
    assert_eq!(
        header,
        [
            "run",
            "ksp",
            "msp",
            "zsp.rms",
            "tyre_load.kt.max_load_ratio"
        ]
    );
    assert_eq!(rows.len(), 9);
    for r in &rows {
        let ksp: f64 = r[1].parse().unwrap();
        let msp: f64 = r[2].parse().unwrap();
        assert!((15000.0..=30000.0).contains(&ksp) && (250.0..=400.0).contains(&msp));
    }
}

#[test]
fn a_sweep_over_csky_reproduces_qov_sim() {
    let metrics = [
        "zsp.peak_acceleration",
        "zsp.rms_acceleration",
        "zsp.overshoot",
        "zsp.settling_time",
        "chassis_acceleration.peak",
        "head_acceleration.rms",
        "suspension.min",
        "suspension.max",
        "tyre_load.kt.max_dynamic_load",
        "tyre_load.kt.rms_load_ratio",
        "iso2631.a_w",
        "iso2631.mtvv",
        "max_force",
    ];
    let list = metrics.join(",");
    let mut args = vec![
        "sweep",
        "quarter-7dof",
        "--controller",
        "skyhook",
        "--vary",
        "csky=4000:6000:3",
        "--metric",
        &list,
        "--duration",
        "2",
    ];
    args.extend(["--dt", "1e-4"]);
    let csv = ok(&args);
    let (header, rows) = table(&csv);
    assert_eq!(rows.len(), 3);
    for row in &rows {
        let csky = &row[column(&header, "csky")];
        let sim: Value = serde_json::from_str(&ok(&[
            "sim",
            "quarter-7dof",
            "--controller",
            "skyhook",
            "--csky",
            csky,
            "--duration",
            "2",
            "--dt",
            "1e-4",
            "--format",
            "json",
        ]))
        .unwrap();
        assert_eq!(sim["engine"], "generated");
        for name in metrics {
            let got: f64 = row[column(&header, name)].parse().unwrap();
            let parts: Vec<&str> = name.split('.').collect();
            let want = match parts.as_slice() {
                ["max_force"] => &sim["max_force"],
                ["suspension", s] => &sim["suspension_deflection"][s],
                ["iso2631", s] => &sim["iso2631"][s],
                ["tyre_load", t, s] => &sim["tyre_load"][t][s],
                [o, s] => &sim["metrics"][o][s],
                _ => unreachable!(),
            };
            let want = want.as_f64().unwrap_or_else(|| panic!("{name}: {want}"));
            // Both print the shortest text that reads back to the same f64, and the CSV's reads back
            // exactly; serde_json's parser (without its float_roundtrip feature) may be one ulp off.
            assert!(
                (got - want).abs() <= 2.0 * f64::EPSILON * want.abs(),
                "csky {csky}: {name}: sweep {got:e}, sim {want:e}"
            );
        }
    }
}

#[test]
fn a_model_file_runs_on_the_runtime_evaluator_with_the_same_numbers() {
    // A copy of the built-in model under another name is not a built-in: the run-time evaluator.
    let dir = tempfile::tempdir().unwrap();
    let copy: PathBuf = dir.path().join("my-quarter.qov");
    std::fs::copy(model_file("quarter-7dof"), &copy).unwrap();
    let copy = copy.display().to_string();
    let run = |model: &str| {
        let mut a = vec![
            "sweep",
            model,
            "--controller",
            "hybrid",
            "--vary",
            "alpha=0:1:3",
            "--vary",
            "kt=150000:250000:2",
        ];
        a.extend(SHORT);
        ok(&a)
    };
    let generated = run("quarter-7dof");
    let runtime = run(&copy);
    assert!(generated.contains("(generated code)"), "{generated}");
    assert!(runtime.contains("(runtime code)"), "{runtime}");
    let (h1, r1) = table(&generated);
    let (h2, r2) = table(&runtime);
    assert_eq!(h1, h2);
    assert_eq!(r1.len(), 6);
    for (a, b) in r1.iter().zip(&r2) {
        for (x, y) in a.iter().zip(b) {
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-12),
                "{x} vs {y}"
            );
        }
    }
}

#[test]
fn the_csv_says_what_the_study_was() {
    let csv = ok(&study_args(&[]));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "# qov sweep");
    assert_eq!(lines[1], "# runs: 20");
    for want in [
        "# model: quarter_7dof (generated code)",
        "# design: grid 5 x 4, the first range varying slowest",
        "# vary: csky=1000:8000:5 ksp=15000:30000:4",
        "# road: bump",
        "# controller: skyhook (classical, csky 1000 Ns/m) at the first run; varied: csky",
        "# integrator: rk4, dt 0.001 s, duration 1 s (1000 steps per run)",
        "# fixed parameters: m1=6.184 ",
    ] {
        assert!(
            lines.iter().any(|l| l.starts_with(want)),
            "no `{want}` in\n{csv}"
        );
    }
    let (header, rows) = table(&csv);
    assert_eq!(
        header,
        [
            "run",
            "csky",
            "ksp",
            "zsp.peak",
            "zsp.settling_time",
            "chassis_acceleration.settling_time",
            "suspension.range",
            "iso2631.vdv"
        ]
    );
    // The first range varies slowest; the grid hits both ends exactly.
    let pairs: Vec<(String, String)> = rows.iter().map(|r| (r[1].clone(), r[2].clone())).collect();
    assert_eq!(pairs[0], ("1000".into(), "15000".into()));
    assert_eq!(pairs[1], ("1000".into(), "20000".into()));
    assert_eq!(pairs[4], ("2750".into(), "15000".into()));
    assert_eq!(pairs[19], ("8000".into(), "30000".into()));
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i.to_string());
        assert_eq!(r.len(), header.len());
    }
    // The default metrics.
    let listed = ok(&["sweep", "quarter-7dof", "--list-metrics"]);
    assert!(
        listed.contains("zsp.peak_acceleration  (default)"),
        "{listed}"
    );
    assert!(listed.contains("iso2631.a_w  (default)"), "{listed}");
    assert!(listed.contains("tyre_load.kt.lift_off_time\n"), "{listed}");
    let mut a = vec!["sweep", "quarter-7dof", "--vary", "ksp=15000:30000:2"];
    a.extend(SHORT);
    let (header, _) = table(&ok(&a));
    assert_eq!(
        header,
        [
            "run",
            "ksp",
            "zsp.peak_acceleration",
            "zsp.rms_acceleration",
            "suspension.min",
            "suspension.max",
            "tyre_load.kt.rms_dynamic_load",
            "iso2631.a_w",
            "max_force"
        ]
    );
}

/// A study far too big to finish in the test's time: an error that comes back at once was found before
/// any work started.
fn huge<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "sweep",
        "quarter-7dof",
        "--controller",
        "skyhook",
        "--vary",
        "csky=1000:8000:1000",
        "--vary",
        "ksp=15000:30000:1000",
        "--duration",
        "10",
    ];
    v.extend_from_slice(extra);
    v
}

fn fails_at_once(args: &[&str]) -> String {
    let start = Instant::now();
    let e = fails(args);
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "qov {args:?} took {:?} to fail",
        start.elapsed()
    );
    e
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv").display().to_string();

    let e = fails_at_once(&huge(&["--vary", "kspp=1:2:3", "--out", &out]));
    assert!(
        e.contains("unknown parameter `kspp`") && e.contains("did you mean `ksp`?"),
        "{e}"
    );
    assert!(e.contains("csky, cgnd, alpha"), "{e}");
    let e = fails_at_once(&huge(&["--vary", "kps=1:2:3"]));
    assert!(e.contains("did you mean `ksp`?"), "{e}");
    let e = fails_at_once(&huge(&["--vary", "kt=2e5:2e5:3"]));
    assert!(e.contains("empty"), "{e}");
    let e = fails_at_once(&huge(&["--vary", "kt=3e5:2e5:3"]));
    assert!(e.contains("reversed"), "{e}");
    let e = fails_at_once(&huge(&["--vary", "kt=1e5:2e5:0"]));
    assert!(e.contains("COUNT is 0"), "{e}");
    let e = fails_at_once(&huge(&["--vary", "kt=1e5:inf:3"]));
    assert!(e.contains("finite"), "{e}");
    // A value at one end of the range is not a mass.
    let e = fails_at_once(&huge(&["--vary", "mu=-10:40:3"]));
    assert!(e.contains("at START = -10") && e.contains("mass"), "{e}");
    let e = fails_at_once(&huge(&["--vary", "csp=0:-1:3"]));
    assert!(e.contains("reversed"), "{e}");
    // A gain that is negative at an end: the controller refuses it at that corner.
    let mut a = huge(&[]);
    a[5] = "csky=-5:8000:1000";
    let e = fails_at_once(&a);
    assert!(e.contains("csky") && e.contains("non-negative"), "{e}");
    // The output cannot be written: its folder is a file.
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let inside = file.join("out.csv").display().to_string();
    let e = fails_at_once(&huge(&["--out", &inside]));
    assert!(
        e.contains("cannot write") && e.contains("not a folder"),
        "{e}"
    );
    let e = fails_at_once(&huge(&["--out", &dir.path().display().to_string()]));
    assert!(e.contains("is a folder"), "{e}");
    // Shards.
    for bad in ["0/4", "5/4", "1/0", "x/4", "3"] {
        let e = fails_at_once(&huge(&["--shard", bad]));
        assert!(e.contains("--shard"), "{bad}: {e}");
    }
    // RK4 beyond its stability limit at an end of a range.
    let e = fails_at_once(&huge(&["--vary", "kt=1e5:1e9:3", "--dt", "1e-3"]));
    assert!(
        e.contains("at the corner") && e.contains("stability"),
        "{e}"
    );
    // Metrics.
    let e = fails_at_once(&huge(&["--metric", "zsp.peak_accel"]));
    assert!(
        e.contains("did you mean `peak_acceleration`?") && e.contains("--list-metrics"),
        "{e}"
    );
    let e = fails_at_once(&huge(&["--metric", "zsp.overshoot", "--road", "sine"]));
    assert!(e.contains("bump or step"), "{e}");
    // Settings that contradict each other.
    let e = fails_at_once(&huge(&["--csky", "5000"]));
    assert!(e.contains("both set `csky`"), "{e}");
    let e = fails_at_once(&huge(&["--set", "ksp=20000"]));
    assert!(e.contains("both fixed by --set and varied"), "{e}");
    let e = fails_at_once(&huge(&["--seed", "3"]));
    assert!(e.contains("--samples"), "{e}");
    let e = fails_at_once(&["sweep", "quarter-7dof", "--vary", "csky=1:2:3"]);
    assert!(e.contains("passive controller does not use it"), "{e}");
    let e = fails_at_once(&["sweep", "quarter-7dof"]);
    assert!(e.contains("nothing is varied"), "{e}");
    let e = fails_at_once(&["sweep", "--vary", "ksp=1:2:3"]);
    assert!(e.contains("needs a MODEL"), "{e}");
    let e = fails_at_once(&huge(&["--samples", "10"]));
    assert!(e.contains("without COUNT"), "{e}");
    // Nothing was written.
    assert!(!Path::new(&out).exists());
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(name == "a-file", "{name} written");
    }
}

#[test]
fn a_merge_refuses_shards_that_do_not_make_the_study() {
    let dir = tempfile::tempdir().unwrap();
    let path = |n: &str| dir.path().join(n).display().to_string();
    let (a, b, c) = (path("a.csv"), path("b.csv"), path("c.csv"));
    ok(&study_args(&["--shard", "1/2", "--out", &a]));
    ok(&study_args(&["--shard", "2/2", "--out", &b]));
    let mut other = study_args(&["--shard", "2/2", "--out", &c]);
    other[5] = "csky=1000:9000:5";
    ok(&other);
    let e = fails(&["sweep", "--merge", &a]);
    assert!(e.contains("missing: 10-19"), "{e}");
    let e = fails(&["sweep", "--merge", &a, &b, &b]);
    assert!(e.contains("again in"), "{e}");
    let e = fails(&["sweep", "--merge", &a, &c]);
    assert!(
        e.contains("not a shard of the same study") && e.contains("csky=1000:9000:5"),
        "{e}"
    );
    let e = fails(&["sweep", "--merge", &a, &path("missing.csv")]);
    assert!(e.contains("cannot read"), "{e}");
    let merged = path("merged.csv");
    let e = fails(&["sweep", "--merge", &a, &c, "--out", &merged]);
    assert!(e.contains("not a shard"), "{e}");
    assert!(!Path::new(&merged).exists());
    // --merge takes only files and --out.
    let o = qov(&["sweep", "quarter-7dof", "--merge", &a, &b]);
    assert_eq!(o.status.code(), Some(2));
}

/// An --out that is a FIFO (like /dev/null, not a regular file) is refused before any work and left as
/// it was: writing beside it and renaming into place would replace it with a regular file.
#[test]
fn an_out_that_is_not_a_regular_file_is_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let out = fifo.display().to_string();
    for args in [
        vec![
            "sweep",
            "quarter-7dof",
            "--vary",
            "ksp=15000:30000:2",
            "--out",
            &out,
        ],
        vec!["export", "quarter-2dof", "--to", "python", "--out", &out],
    ] {
        let err = fails(&args);
        assert!(err.contains("not a regular file"), "{err}");
        use std::os::unix::fs::FileTypeExt;
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "{args:?} replaced the FIFO");
    }
    // sim and freq write files into their --out folder: one of those files being a FIFO is refused too.
    for (command, file) in [("sim", "metrics.json"), ("freq", "frequency_response.json")] {
        let folder = dir.path().join(command);
        std::fs::create_dir(&folder).unwrap();
        let fifo = folder.join(file);
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .expect("mkfifo runs")
                .success()
        );
        let out = folder.display().to_string();
        let err = fails(&[command, "quarter-2dof", "--out", &out]);
        assert!(err.contains("not a regular file"), "{command}: {err}");
        use std::os::unix::fs::FileTypeExt;
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "{command} replaced the FIFO");
    }
}

/// `--out -` is stdout, as without --out: the CSV is printed and no file named `-` is written.
#[test]
fn an_out_of_a_dash_prints_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["sweep", "quarter-2dof", "--vary", "ksp=15000:30000:3"];
    let plain = qov(&args);
    assert!(plain.status.success());
    let dashed = std::process::Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .args(["--out", "-"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        dashed.status.success(),
        "{}",
        String::from_utf8_lossy(&dashed.stderr)
    );
    assert_eq!(dashed.stdout, plain.stdout);
    assert!(String::from_utf8_lossy(&dashed.stdout).contains("run,ksp"));
    assert!(!dir.path().join("-").exists());
}
