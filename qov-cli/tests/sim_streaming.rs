//! `qov sim` keeps no trajectory: its metrics and its `--out` files are those of the recorded run
//! (`--timing` records the whole run first), to the byte, and its memory does not grow with the duration.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Stdio};

mod common;
use common::{json, ok};

fn without_timing(mut v: Value) -> Value {
    v.as_object_mut()
        .expect("an object")
        .remove("timing")
        .expect("a timing");
    v
}

const BUMP_SKYHOOK: [&str; 10] = [
    "quarter-7dof",
    "--road",
    "bump",
    "--controller",
    "skyhook",
    "--duration",
    "1.5",
    "--dt",
    "1e-3",
    "--integrator=rk4",
];

const RANDOM_PASSIVE: [&str; 9] = [
    "quarter-7dof",
    "--road",
    "iso8608:class=D,seed=3",
    "--controller",
    "passive",
    "--duration",
    "1.5",
    "--dt",
    "1e-3",
];

fn sim(run: &[&str], extra: &[&str]) -> Vec<String> {
    let mut args = vec!["sim".to_string()];
    args.extend(run.iter().map(|s| s.to_string()));
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn refs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

#[test]
fn the_summary_is_the_recorded_runs() {
    for run in [&BUMP_SKYHOOK[..], &RANDOM_PASSIVE[..]] {
        let streamed = json(&refs(&sim(run, &["--format", "json"])));
        let recorded = json(&refs(&sim(run, &["--format", "json", "--timing"])));
        assert!(
            streamed.get("timing").is_none(),
            "{run:?}: a timing without --timing"
        );
        assert_eq!(streamed, without_timing(recorded), "{run:?}");
        assert!(streamed["metrics"]["zsp"]["rms"].as_f64().unwrap() > 0.0);
        // The text summary too.
        let text = ok(&refs(&sim(run, &[])));
        assert_eq!(text, ok(&refs(&sim(run, &["--timing"]))), "{run:?}");
        assert!(text.contains("ISO 2631-1 Wk"), "{text}");
    }
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(name).display()))
}

#[test]
fn out_files_written_as_the_run_goes_are_the_recorded_runs_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    for (k, run) in [&BUMP_SKYHOOK[..], &RANDOM_PASSIVE[..]].iter().enumerate() {
        for every in ["1", "7"] {
            let streamed = tmp.path().join(format!("streamed-{k}-{every}"));
            let recorded = tmp.path().join(format!("recorded-{k}-{every}"));
            let out = |dir: &Path, timing: bool| {
                let mut extra = vec![
                    "--out",
                    dir.to_str().unwrap(),
                    "--csv-every",
                    every,
                    "--format",
                    "json",
                ];
                if timing {
                    extra.push("--timing");
                }
                ok(&refs(&sim(run, &extra)))
            };
            out(&streamed, false);
            out(&recorded, true);
            let csv = read(&streamed, "timeseries.csv");
            assert!(
                csv == read(&recorded, "timeseries.csv"),
                "{run:?} --csv-every {every}: timeseries.csv differs"
            );
            // 1.5 s at 1 ms: 1501 samples, every 7th and the last, and the header.
            let lines = csv.iter().filter(|&&b| b == b'\n').count();
            let rows = if every == "1" { 1501 } else { 1500 / 7 + 2 };
            assert_eq!(lines, 1 + rows, "{run:?} --csv-every {every}");
            assert!(csv.starts_with(b"time,"));
            let last = String::from_utf8_lossy(&csv);
            let last = last.lines().last().unwrap();
            assert!(last.starts_with("1.5,"), "{last}");
            let metrics = |dir: &Path| -> Value {
                serde_json::from_slice(&read(dir, "metrics.json")).unwrap()
            };
            assert_eq!(
                metrics(&streamed),
                without_timing(metrics(&recorded)),
                "{run:?}"
            );
        }
    }
}

/// Runs the debug `qov` with `env`, reading its peak resident memory (`VmHWM`) while it runs; returns
/// whether it succeeded, its stderr and the peak in KiB.
fn peak_memory(args: &[&str], env: &[(&str, &str)]) -> (bool, String, u64) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .env_remove("QOV_MAX_MEMORY")
        .envs(env.iter().copied())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the qov binary runs");
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    let status = loop {
        if let Ok(text) = std::fs::read_to_string(&status_file)
            && let Some(kib) = text
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak = peak.max(kib);
        }
        if let Some(status) = child.try_wait().expect("wait for qov") {
            break status;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    let mut err = String::new();
    use std::io::Read as _;
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut err)
        .unwrap();
    (status.success(), err, peak)
}

#[cfg(target_os = "linux")]
#[test]
fn memory_does_not_grow_with_the_duration() {
    let run = |duration: &str, timing: bool, env: &[(&str, &str)]| {
        let mut args = vec![
            "sim",
            "quarter-2dof",
            "--duration",
            duration,
            "--dt",
            "1e-3",
            "--integrator",
            "zoh",
            "--format",
            "json",
        ];
        if timing {
            args.push("--timing");
        }
        peak_memory(&args, env)
    };
    // 200 s at 1 ms would record 200 002 samples of 17 values, 27 MB: more than a 1 MiB limit, which
    // only recording is held to.
    let small = [("QOV_MAX_MEMORY", "1MiB")];
    let (ok, err, long) = run("200", false, &small);
    assert!(ok, "{err}");
    let (ok, err, _) = run("200", true, &small);
    assert!(
        !ok && err.contains("more than the limit of 1.0 MiB"),
        "{err}"
    );
    let (ok, err, short) = run("20", false, &[]);
    assert!(ok, "{err}");
    let (ok, err, recorded) = run("200", true, &[]);
    assert!(ok, "{err}");
    // Ten times the duration, the same memory; the recorded run holds its 26 MiB.
    assert!(
        long < short + 4 * 1024,
        "200 s: {long} KiB, 20 s: {short} KiB"
    );
    assert!(
        recorded > long + 20 * 1024,
        "recorded: {recorded} KiB, streamed: {long} KiB"
    );
}
