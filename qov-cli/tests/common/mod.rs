//! Helpers the command-line test files share: run the `qov` binary as a user does and check how it ended.
#![allow(dead_code)] // each test file uses its own subset

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Runs the `qov` binary with `args` and no stdin.
pub fn qov(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the qov binary runs")
}

/// Expects success with nothing on stderr; returns stdout.
pub fn ok(args: &[&str]) -> String {
    let o = qov(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "qov {args:?} failed:\n{err}");
    assert!(err.is_empty(), "qov {args:?} wrote to stderr:\n{err}");
    String::from_utf8(o.stdout).unwrap()
}

/// Expects success and JSON on stdout.
pub fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).unwrap_or_else(|e| panic!("qov {args:?} is not JSON: {e}"))
}

/// Expects exit code `code`, an `error: ` message, nothing on stdout and no panic; returns stderr.
pub fn fails_with(code: i32, args: &[&str]) -> String {
    let o = qov(args);
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(code), "qov {args:?}; stderr:\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        o.stdout.is_empty(),
        "qov {args:?} wrote to stdout on failure"
    );
    err
}

/// Expects exit code 1 (a usage error is 2), as [`fails_with`].
pub fn fails(args: &[&str]) -> String {
    fails_with(1, args)
}

/// The path of a built-in model file under `models/`.
pub fn model_file(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(format!("{name}.qov"))
        .display()
        .to_string()
}

/// Header and records of a sweep CSV, comment lines skipped.
pub fn table(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// The index of the column `name`.
pub fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

// ---- external tools ---------------------------------------------------------------------------------
// Tests that run an outside program (Octave, python-control, Chromium) skip, saying why on stderr, when it
// is missing; with `QOV_REQUIRE_TOOLS=1` (`.ci/run` sets it, after `.ci/install-tools`) they fail instead.

/// Whether a missing tool fails the tests that need it (`QOV_REQUIRE_TOOLS=1`) rather than skipping them.
pub fn tools_required() -> bool {
    std::env::var_os("QOV_REQUIRE_TOOLS").is_some_and(|v| !v.is_empty() && v != "0")
}

/// Why `program args` is not usable (it is missing, or it fails), or None when it runs and succeeds.
pub fn tool_problem(program: &str, args: &[&str], what: &str) -> Option<String> {
    let found = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .output();
    match found {
        Ok(o) if o.status.success() => None,
        Ok(o) => Some(format!(
            "{what} is not usable (`{program} {}` failed: {})",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Err(e) => Some(format!("{what} is missing (`{program}`: {e})")),
    }
}

/// Fails with `why` and how to install the tool (`hint`) when tools are `required`; otherwise says on
/// stderr (past the test harness's capture, so `cargo test` shows it) that `test` is skipped, and returns
/// false.
pub fn skip_or_fail(test: &str, why: &str, hint: &str, required: bool) -> bool {
    assert!(!required, "{why}: {hint}");
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "skipped: {test}: {why}; {hint}, or set QOV_REQUIRE_TOOLS=1 to make this a failure"
    );
    false
}

/// Whether `program args` runs and succeeds; when it does not, [`skip_or_fail`] decides.
pub fn require_tool(program: &str, args: &[&str], what: &str, test: &str, hint: &str) -> bool {
    match tool_problem(program, args, what) {
        None => true,
        Some(why) => skip_or_fail(test, &why, hint, tools_required()),
    }
}
