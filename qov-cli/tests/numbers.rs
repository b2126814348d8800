//! The numbers of a parameter set on the command line: a matrix entry out of range is a fast error that
//! names the entry and the parameters, in `sim`, `modes`, `freq`, `sweep` and `report` alike (several of
//! these never ended); a mode lost in rounding is an error, not a confident wrong table; a stiff tyre in a
//! file gives what `--set` gives; `freq --at` and the ISO 8608 sample bound name their limits. Every run
//! here is stopped after a deadline, so a hang fails the test instead of stalling it.

mod common;

use common::model_file;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `qov args`, killing it after `limit`; panics if it had to be killed.
fn bounded(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the qov binary runs");
    let started = Instant::now();
    loop {
        if child.try_wait().expect("waits").is_some() {
            return child.wait_with_output().expect("output");
        }
        if started.elapsed() > limit {
            child.kill().expect("kills");
            let _ = child.wait();
            panic!("qov {args:?} did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Expects a fast failure (exit 1, an `error: ` message, no panic); returns stderr.
fn refused(args: &[&str]) -> String {
    let o = bounded(args, Duration::from_secs(60));
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(1), "qov {args:?}; stderr:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    err
}

/// quarter-2dof's file with `param NAME = ...` replaced.
fn quarter_with(dir: &std::path::Path, name: &str, value: &str) -> String {
    let text = std::fs::read_to_string(model_file("quarter-2dof")).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("param {name} ")))
        .expect("the parameter's line");
    let unit_at = line.find(" kg").or_else(|| line.find(" N/m")).unwrap();
    let changed = format!("param {name} = {value}{}", &line[unit_at..]);
    let path = dir.join(format!("quarter-{name}.qov"));
    std::fs::write(&path, text.replace(line, &changed)).unwrap();
    path.display().to_string()
}

#[test]
fn sim_with_a_subnormal_mass_is_a_fast_error_naming_entry_and_parameter() {
    for integrator in ["rk4", "zoh"] {
        let err = refused(&[
            "sim",
            "quarter-2dof",
            "--set",
            "ms=1e-320",
            "--integrator",
            integrator,
        ]);
        assert!(err.contains("A[zsp_dot, zsp]"), "{err}");
        assert!(err.contains("ms = 1e-320"), "{err}");
        assert!(err.contains("not a finite number"), "{err}");
    }
}

#[test]
fn sweep_and_report_on_a_model_whose_a_overflows_end_with_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let model = quarter_with(dir.path(), "ms", "1e-320");
    let err = refused(&[
        "sweep",
        &model,
        "--vary",
        "ksp=15000:25000:2",
        "--duration",
        "0.6",
    ]);
    assert!(err.contains("A[zsp_dot, zsp]"), "{err}");
    let out = dir.path().join("report");
    let err = refused(&["report", &model, "--out", out.to_str().unwrap()]);
    assert!(err.contains("A[zsp_dot, zsp]"), "{err}");
    assert!(!out.exists(), "a refused report writes no folder");
}

#[test]
fn modes_with_out_of_range_values_are_errors_not_tables() {
    // kt = 1e300 gave a damped frequency of -7.8e134 Hz; ms = 1e308 a positive real eigenvalue; both exit 0.
    let err = refused(&["modes", "quarter-2dof", "--set", "kt=1e300"]);
    assert!(
        err.contains("A[zu_dot, zu]") && err.contains("kt = 1e300"),
        "{err}"
    );
    let err = refused(&["modes", "quarter-2dof", "--set", "ms=1e308"]);
    assert!(
        err.contains("A[zsp_dot, zsp]") && err.contains("ms = 1e308"),
        "{err}"
    );
    // kt = 1e40: in range, but the body's mode is lost in rounding.
    let err = refused(&["modes", "quarter-2dof", "--set", "kt=1e40"]);
    assert!(
        err.contains("DOF `zsp`") && err.contains("not resolved"),
        "{err}"
    );
    let err = refused(&["freq", "quarter-2dof", "--set", "kt=1e40"]);
    assert!(err.contains("DOF `zsp`"), "{err}");
}

#[test]
fn a_stiff_tyre_in_a_file_is_what_set_gives() {
    let dir = tempfile::tempdir().unwrap();
    let model = quarter_with(dir.path(), "kt", "1e14");
    // The file was refused: "DOF `zu` ... has no restoring stiffness".
    let o = bounded(&["check", &model], Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let from_file = bounded(
        &["modes", &model, "--format", "json"],
        Duration::from_secs(60),
    );
    let from_set = bounded(
        &[
            "modes",
            "quarter-2dof",
            "--set",
            "kt=1e14",
            "--format",
            "json",
        ],
        Duration::from_secs(60),
    );
    assert!(from_file.status.success() && from_set.status.success());
    let parse = |o: &Output| -> serde_json::Value { serde_json::from_slice(&o.stdout).unwrap() };
    let (a, b) = (parse(&from_file), parse(&from_set));
    assert_eq!(a["modes"], b["modes"]);
}

#[test]
fn freq_at_an_overflowing_frequency_names_the_limit_not_a_resonance() {
    let err = refused(&["freq", "quarter-2dof", "--at", "1e308"]);
    assert!(
        err.contains("1e100 Hz") && !err.contains("resonance"),
        "{err}"
    );
}

#[test]
fn an_iso8608_road_of_too_many_samples_names_the_count() {
    let err = refused(&[
        "sim",
        "quarter-2dof",
        "--road",
        "iso8608:spacing=1e-9",
        "--duration",
        "1",
    ]);
    // The count is length / spacing, not the length in metres.
    assert!(
        err.contains("spacing of 1e-9 m is 2.100e10 samples"),
        "{err}"
    );
    assert!(err.contains("limit of 5e7"), "{err}");
}
