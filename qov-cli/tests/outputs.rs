//! What `--out` may and may not do to the user's files: nothing qov did not write is deleted or
//! overwritten without --force, inputs never; multi-file outputs are one unit; symbolic links are
//! followed; permissions follow the umask; `-` is stdout only for a single stream; leftovers of killed
//! runs are cleaned by the next run.

mod common;

use common::{fails, ok, qov};
use std::fs;
use std::io::BufRead as _;
use std::os::unix::fs::PermissionsExt as _;
use std::path::Path;
use std::process::{Command, Stdio};

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Runs qov in `dir`; returns (success, stdout, stderr).
fn qov_in(dir: &Path, args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn mode(path: &Path) -> u32 {
    fs::metadata(path).unwrap().permissions().mode() & 0o777
}

/// The id of a process that has ended.
fn dead_pid() -> u32 {
    let mut child = Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    pid
}

const SWEEP: [&str; 4] = ["sweep", "quarter-2dof", "--vary", "ksp=15000:30000:2"];

fn sweep_to(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = SWEEP.iter().map(|a| a.to_string()).collect();
    v.extend(["--duration".into(), "0.6".into(), "--out".into(), s(out)]);
    v.extend(extra.iter().map(|a| a.to_string()));
    v
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn a_report_into_a_users_folder_deletes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let docs = dir.path().join("mydocs");
    fs::create_dir(&docs).unwrap();
    fs::write(docs.join("thesis.tex"), "mine").unwrap();
    let e = fails(&["report", "quarter-2dof", "--out", &s(&docs)]);
    assert!(e.contains("thesis.tex") && e.contains("--force"), "{e}");
    assert_eq!(fs::read_to_string(docs.join("thesis.tex")).unwrap(), "mine");
    // A file the user put into a report qov wrote earlier survives too.
    let report = dir.path().join("report");
    fs::create_dir(&report).unwrap();
    fs::write(
        report.join(".qov-report"),
        "qov output: part of a report\nindex.html\n",
    )
    .unwrap();
    fs::write(report.join("index.html"), "<title>qov report: x</title>").unwrap();
    fs::write(report.join("notes.txt"), "mine").unwrap();
    let e = fails(&["report", "quarter-2dof", "--out", &s(&report)]);
    assert!(e.contains("notes.txt"), "{e}");
    assert_eq!(
        fs::read_to_string(report.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(names(dir.path()), ["mydocs", "report"]);
}

#[test]
fn a_user_file_in_a_sim_or_freq_folder_survives() {
    let dir = tempfile::tempdir().unwrap();
    for (command, extra) in [("sim", "--duration=0.6"), ("freq", "--points=5")] {
        let out = dir.path().join(command);
        fs::create_dir(&out).unwrap();
        fs::write(out.join("notes.txt"), "mine").unwrap();
        let e = fails(&[command, "quarter-2dof", extra, "--out", &s(&out)]);
        assert!(e.contains("notes.txt") && e.contains("--force"), "{e}");
        assert_eq!(names(&out), ["notes.txt"]);
        // --force is the user saying so: the folder is replaced.
        ok(&[command, "quarter-2dof", extra, "--out", &s(&out), "--force"]);
        assert!(!out.join("notes.txt").exists());
    }
}

#[test]
fn leftovers_of_a_killed_report_are_cleaned_by_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report");
    // A report of this version, the old report an earlier version left aside, and a dead run's
    // partial folder.
    fs::create_dir(&report).unwrap();
    fs::write(
        report.join(".qov-report"),
        "qov output: part of a report\nindex.html\n",
    )
    .unwrap();
    fs::write(report.join("index.html"), "old").unwrap();
    let legacy = dir.path().join(".report.old");
    fs::create_dir(&legacy).unwrap();
    fs::write(legacy.join("index.html"), "<title>qov report: old</title>").unwrap();
    let partial = dir.path().join(format!(".report.partial-{}", dead_pid()));
    fs::create_dir(&partial).unwrap();
    fs::write(partial.join("index.html"), "half").unwrap();
    let (success, _, err) = qov_in(dir.path(), &["report", "quarter-2dof", "--out", "report"]);
    assert!(success, "{err}");
    assert!(
        err.contains(".report.old") && err.contains(".report.partial-"),
        "{err}"
    );
    assert_eq!(names(dir.path()), ["report"]);
    assert!(
        fs::read_to_string(report.join("index.html"))
            .unwrap()
            .contains("<html")
    );
    let marker = fs::read_to_string(report.join(".qov-report")).unwrap();
    assert!(
        marker.contains("index.html") && marker.contains("modes.csv"),
        "{marker}"
    );
}

#[test]
fn sim_and_freq_never_leave_a_new_csv_beside_an_old_json() {
    let dir = tempfile::tempdir().unwrap();
    for (command, csv, json, a, b) in [
        (
            "sim",
            "timeseries.csv",
            "metrics.json",
            "--duration=0.6",
            "--duration=0.7",
        ),
        (
            "freq",
            "frequency_response.csv",
            "frequency_response.json",
            "--points=5",
            "--points=7",
        ),
    ] {
        let out = dir.path().join(command);
        ok(&[command, "quarter-2dof", a, "--out", &s(&out)]);
        let old_csv = fs::read(out.join(csv)).unwrap();
        // The JSON cannot be replaced (a folder is in its place): the CSV must not be replaced either.
        fs::remove_file(out.join(json)).unwrap();
        fs::create_dir(out.join(json)).unwrap();
        fs::write(out.join(json).join("x"), "x").unwrap();
        let e = fails(&[command, "quarter-2dof", b, "--out", &s(&out)]);
        assert!(e.contains(json), "{e}");
        assert_eq!(fs::read(out.join(csv)).unwrap(), old_csv, "{command}");
    }
}

#[test]
fn an_input_is_never_written_over() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.qov");
    let text = fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/quarter-2dof.qov"),
    )
    .unwrap();
    fs::write(&model, &text).unwrap();
    let params = dir.path().join("p.toml");
    fs::write(&params, "ksp = 21000\n").unwrap();
    for force in [false, true] {
        let f: &[&str] = if force { &["--force"] } else { &[] };
        let e = fails(
            &[
                &["export", &s(&model), "--to", "json", "--out", &s(&model)],
                f,
            ]
            .concat(),
        );
        assert!(e.contains("input"), "{e}");
        let e = fails(
            &[
                &[
                    "export",
                    "quarter-2dof",
                    "--to",
                    "json",
                    "--params",
                    &s(&params),
                    "--out",
                ],
                &[s(&params).as_str()][..],
                f,
            ]
            .concat(),
        );
        assert!(e.contains("input"), "{e}");
        let mut sweep = sweep_to(&params, f);
        sweep.extend(["--params".into(), s(&params)]);
        let e = fails(&refs(&sweep));
        assert!(e.contains("input"), "{e}");
        // A folder output that would delete the model with its folder.
        let e = fails(&[
            "sim",
            &s(&model),
            "--duration=0.6",
            "--out",
            &s(dir.path()),
            "--force",
        ]);
        assert!(e.contains("input") || e.contains("current folder"), "{e}");
    }
    assert_eq!(fs::read_to_string(&model).unwrap(), text);
    assert_eq!(fs::read_to_string(&params).unwrap(), "ksp = 21000\n");
    // --merge into one of its shards (a sweep CSV, which --out may otherwise replace).
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    ok(&refs(&sweep_to(&a, &["--shard", "1/2"])));
    ok(&refs(&sweep_to(&b, &["--shard", "2/2"])));
    let shard = fs::read(&a).unwrap();
    let e = fails(&["sweep", "--merge", &s(&a), &s(&b), "--out", &s(&a)]);
    assert!(e.contains("input"), "{e}");
    assert_eq!(fs::read(&a).unwrap(), shard);
}

#[test]
fn a_users_file_is_not_overwritten_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("results.csv");
    fs::write(&csv, "my,data\n1,2\n").unwrap();
    let e = fails(&refs(&sweep_to(&csv, &[])));
    assert!(e.contains("results.csv") && e.contains("--force"), "{e}");
    assert_eq!(fs::read_to_string(&csv).unwrap(), "my,data\n1,2\n");
    ok(&refs(&sweep_to(&csv, &["--force"])));
    assert!(fs::read_to_string(&csv).unwrap().starts_with("# qov sweep"));
    // A previous sweep CSV is replaced without --force.
    ok(&refs(&sweep_to(&csv, &[])));
    let script = dir.path().join("model.m");
    fs::write(&script, "% my own script\n").unwrap();
    let e = fails(&[
        "export",
        "quarter-2dof",
        "--to",
        "octave",
        "--out",
        &s(&script),
    ]);
    assert!(e.contains("model.m") && e.contains("--force"), "{e}");
    assert_eq!(fs::read_to_string(&script).unwrap(), "% my own script\n");
    // A previous export of any format is qov's.
    ok(&[
        "export",
        "quarter-2dof",
        "--to",
        "octave",
        "--out",
        &s(&script),
        "--force",
    ]);
    for to in ["python", "json", "latex", "modelica", "octave"] {
        ok(&["export", "quarter-3dof", "--to", to, "--out", &s(&script)]);
    }
}

#[test]
fn a_symbolic_link_at_out_is_followed_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.csv");
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    ok(&refs(&sweep_to(&link, &[])));
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        fs::read_to_string(&real)
            .unwrap()
            .starts_with("# qov sweep")
    );
    let real_m = dir.path().join("real.m");
    let link_m = dir.path().join("link.m");
    std::os::unix::fs::symlink(&real_m, &link_m).unwrap();
    ok(&[
        "export",
        "quarter-2dof",
        "--to",
        "octave",
        "--out",
        &s(&link_m),
    ]);
    assert!(
        fs::symlink_metadata(&link_m)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        fs::read_to_string(&real_m)
            .unwrap()
            .contains("Generated by qov")
    );
    let real_dir = dir.path().join("real-run");
    let link_dir = dir.path().join("run");
    ok(&[
        "sim",
        "quarter-2dof",
        "--duration=0.6",
        "--out",
        &s(&real_dir),
    ]);
    std::os::unix::fs::symlink("real-run", &link_dir).unwrap();
    ok(&[
        "sim",
        "quarter-2dof",
        "--duration=0.7",
        "--out",
        &s(&link_dir),
    ]);
    assert!(
        fs::symlink_metadata(&link_dir)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let csv = fs::read_to_string(real_dir.join("timeseries.csv")).unwrap();
    assert!(csv.trim_end().ends_with(|c: char| c.is_ascii_digit()));
    assert!(csv.lines().count() > 2000, "the second run's 0.2 s");
}

#[test]
fn files_get_the_umasks_permissions_and_a_replaced_file_keeps_its_mode() {
    let dir = tempfile::tempdir().unwrap();
    // What the umask gives a new file (the children inherit this process's umask).
    let reference = dir.path().join("reference");
    fs::File::create(&reference).unwrap();
    let umask_mode = mode(&reference);
    let (a, b, merged) = (
        dir.path().join("a.csv"),
        dir.path().join("b.csv"),
        dir.path().join("merged.csv"),
    );
    ok(&refs(&sweep_to(&a, &["--shard", "1/2"])));
    ok(&refs(&sweep_to(&b, &["--shard", "2/2"])));
    ok(&["sweep", "--merge", &s(&a), &s(&b), "--out", &s(&merged)]);
    let out = dir.path().join("run");
    ok(&["sim", "quarter-2dof", "--duration=0.6", "--out", &s(&out)]);
    let m = dir.path().join("model.m");
    ok(&["export", "quarter-2dof", "--to", "octave", "--out", &s(&m)]);
    for p in [
        &a,
        &b,
        &merged,
        &out.join("timeseries.csv"),
        &out.join("metrics.json"),
        &m,
    ] {
        assert_eq!(mode(p), umask_mode, "{}", p.display());
    }
    // An existing file keeps its mode when replaced.
    for p in [&a, &merged, &m] {
        fs::set_permissions(p, fs::Permissions::from_mode(0o604)).unwrap();
    }
    ok(&refs(&sweep_to(&a, &["--shard", "1/2"])));
    ok(&["sweep", "--merge", &s(&a), &s(&b), "--out", &s(&merged)]);
    ok(&["export", "quarter-2dof", "--to", "octave", "--out", &s(&m)]);
    for p in [&a, &merged, &m] {
        assert_eq!(mode(p), 0o604, "{}", p.display());
    }
}

#[test]
fn a_dash_is_stdout_for_a_single_stream_and_refused_for_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["sim", "quarter-2dof", "--duration=0.6", "--out", "-"][..],
        &["freq", "quarter-2dof", "--points=5", "--out", "-"],
        &[
            "freq",
            "quarter-2dof",
            "--rms",
            "--road",
            "iso8608",
            "--out",
            "-",
        ],
        &["report", "quarter-2dof", "--out", "-"],
    ] {
        let (success, _, err) = qov_in(dir.path(), args);
        assert!(
            !success && err.contains("--out -") && err.contains("stdout"),
            "{args:?}: {err}"
        );
    }
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
    // --merge's output is a single stream.
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    ok(&refs(&sweep_to(&a, &["--shard", "1/2"])));
    ok(&refs(&sweep_to(&b, &["--shard", "2/2"])));
    let merged = ok(&["sweep", "--merge", &s(&a), &s(&b), "--out", "-"]);
    assert_eq!(merged, ok(&["sweep", "--merge", &s(&a), &s(&b)]));
    assert!(merged.starts_with("# qov sweep"));
}

#[test]
fn export_into_a_missing_folder_creates_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new/folder/model.py");
    ok(&[
        "export",
        "quarter-2dof",
        "--to",
        "python",
        "--out",
        &s(&out),
    ]);
    assert!(fs::read_to_string(&out).unwrap().contains("control.ss"));
}

#[test]
fn temporary_files_of_killed_runs_are_removed_by_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let earlier = dir.path().join(".qov-sweep-Ab12Cd.tmp");
    let dead = dir
        .path()
        .join(format!(".qov-study.csv.{}.tmp", dead_pid()));
    fs::write(&earlier, "half a csv").unwrap();
    fs::write(&dead, "half a csv").unwrap();
    let (success, _, err) = qov_in(dir.path(), &refs(&sweep_to(Path::new("study.csv"), &[])));
    assert!(success, "{err}");
    assert!(
        err.contains(".qov-sweep-Ab12Cd.tmp") && err.contains(".qov-study.csv."),
        "{err}"
    );
    assert_eq!(names(dir.path()), ["study.csv"]);
    // In a sim folder: the earlier version's temporary files go with the previous output.
    let out = dir.path().join("run");
    ok(&["sim", "quarter-2dof", "--duration=0.6", "--out", &s(&out)]);
    fs::write(out.join(".qov-sim-Xy12.tmp"), "half").unwrap();
    let o = qov(&["sim", "quarter-2dof", "--duration=0.6", "--out", &s(&out)]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(".qov-sim-Xy12.tmp"));
    assert_eq!(names(&out), ["metrics.json", "timeseries.csv"]);
}

#[test]
fn a_sweep_without_out_streams_its_rows() {
    // Long enough that it is still running when its first rows have arrived.
    let mut child = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args([
            "sweep",
            "quarter-2dof",
            "--vary",
            "ksp=15000:30000:n=200000",
            "--duration",
            "0.6",
            "--dt",
            "1e-3",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let rows = std::io::BufReader::new(stdout)
            .lines()
            .map_while(Result::ok)
            .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()));
        for row in rows.take(3) {
            if send.send(row).is_err() {
                break;
            }
        }
    });
    let mut rows = Vec::new();
    while rows.len() < 3 {
        match receive.recv_timeout(std::time::Duration::from_secs(120)) {
            Ok(row) => rows.push(row),
            Err(_) => break,
        }
    }
    let running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        running && rows.len() == 3,
        "the rows came only at the end: {rows:?}"
    );
    // In run order.
    for (i, row) in rows.iter().enumerate() {
        assert!(row.starts_with(&format!("{i},")), "{row}");
    }
}
