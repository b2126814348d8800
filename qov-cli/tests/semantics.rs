//! Runs that would show nothing of their road, ranges that could be misread, shard files that do not
//! belong to their study, names that collide, and names too long for a format width: each is refused
//! with a message naming the place and the fix, or written safely.

use std::path::Path;

mod common;
use common::{column, fails, json, ok, table};

/// A mass on a spring and a damper to the ground, pushed by a force: no road.
const NO_ROAD: &str = "model no_road\nparam m1 = 10 kg\nparam k1 = 1000 N/m\nparam c1 = 20 N*s/m\n\
                       mass a dof = z mass = m1\nspring k1 a -- ground\ndamper c1 a -- ground\n\
                       actuator f a -- ground\n";

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn a_run_that_ends_before_the_bump_is_refused() {
    // The bump starts at 0.5 s: a 0.3 s run would report overshoot -1 and settling 0 s of nothing.
    let e = fails(&["sim", "quarter-2dof", "--duration", "0.3"]);
    assert!(
        e.contains("ends at 0.3 s, before the bump starts at 0.5 s")
            && e.contains("duration above 0.5 s"),
        "{e}"
    );
    let e = fails(&[
        "sim",
        "quarter-2dof",
        "--road",
        "step:start=2",
        "--duration",
        "1",
    ]);
    assert!(e.contains("before the step starts at 2 s"), "{e}");
    let e = fails(&[
        "sweep",
        "quarter-2dof",
        "--vary",
        "ksp=15000:30000:2",
        "--duration",
        "0.1",
    ]);
    assert!(e.contains("before the bump starts at 0.5 s"), "{e}");
    // Past the start, overshoot and settling time are numbers again.
    let v = json(&[
        "sim",
        "quarter-2dof",
        "--duration",
        "2",
        "--dt",
        "1e-3",
        "--format",
        "json",
    ]);
    let zsp = &v["metrics"]["zsp"];
    assert!(
        zsp["overshoot"].is_f64() && zsp["settling_time"].is_f64(),
        "{zsp}"
    );
}

#[test]
fn a_road_for_a_model_without_one_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "no-road.qov", NO_ROAD);
    let e = fails(&["sim", &file, "--road", "bump", "--duration", "1"]);
    assert!(
        e.contains("model `no_road` has no road input") && e.contains("flat road"),
        "{e}"
    );
    let e = fails(&[
        "sweep",
        &file,
        "--vary",
        "k1=1000:2000:2",
        "--duration",
        "1",
    ]);
    assert!(e.contains("has no road input"), "{e}");
    // A flat road is what such a model takes.
    ok(&["sim", &file, "--road", "flat", "--duration", "1"]);
    ok(&[
        "sweep",
        &file,
        "--road",
        "flat",
        "--vary",
        "k1=1000:2000:2",
        "--duration",
        "1",
        "--metric",
        "z.peak",
    ]);
}

#[test]
fn a_step_that_misses_the_bump_or_the_end_is_refused() {
    // dt = 10 s would stretch 5 s to 10 s and step over the 0.25 s bump.
    let e = fails(&["sim", "quarter-2dof", "--integrator", "zoh", "--dt", "10"]);
    assert!(
        e.contains("dt = 10 s is longer than the bump's length (0.25 s)") && e.contains("0.025 s"),
        "{e}"
    );
    // 5 / 0.03 is 166.67 steps: the run would end at 5.01 s.
    let e = fails(&["sim", "quarter-2dof", "--integrator", "zoh", "--dt", "0.03"]);
    assert!(
        e.contains("does not divide the duration 5 s")
            && e.contains("end at 5.01 s")
            && e.contains("dt = 0.025 s"),
        "{e}"
    );
    let e = fails(&[
        "sweep",
        "quarter-2dof",
        "--vary",
        "ksp=15000:30000:2",
        "--integrator",
        "zoh",
        "--dt",
        "0.03",
    ]);
    assert!(e.contains("does not divide"), "{e}");
    let v = json(&[
        "sim",
        "quarter-2dof",
        "--integrator",
        "zoh",
        "--dt",
        "0.025",
        "--format",
        "json",
    ]);
    assert_eq!(v["steps"], 200);
    assert_eq!(v["duration"], 5.0);
    // The help says so.
    let help = ok(&["sim", "--help"]);
    assert!(help.contains("must divide --duration"), "{help}");
}

#[test]
fn a_range_matlab_would_read_otherwise_is_refused_with_both_spellings() {
    let e = fails(&[
        "sweep",
        "quarter-2dof",
        "--controller",
        "skyhook",
        "--vary",
        "csky=0:500:5000",
    ]);
    assert!(
        e.contains("5000 points from 0 to 500")
            && e.contains("`csky=0:5000:n=11`")
            && e.contains("`csky=0:500:n=5000`"),
        "{e}"
    );
    // `n=COUNT` is a count, always.
    let csv = ok(&[
        "sweep",
        "quarter-2dof",
        "--controller",
        "skyhook",
        "--vary",
        "csky=0:550:n=12",
        "--duration",
        "1",
        "--dt",
        "1e-3",
        "--metric",
        "zsp.peak",
    ]);
    assert!(csv.contains("# vary: csky=0:550:n=12"), "{csv}");
    let (header, rows) = table(&csv);
    let c = column(&header, "csky");
    let values: Vec<f64> = rows.iter().map(|r| r[c].parse().unwrap()).collect();
    let expected: Vec<f64> = (0..12).map(|i| 50.0 * i as f64).collect();
    assert_eq!(values, expected);
    let help = ok(&["sweep", "--help"]);
    assert!(help.contains("csky=0:500:n=5000"), "{help}");
}

#[test]
fn a_merge_checks_every_field_of_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let shard = |k: usize| {
        let out = dir.path().join(format!("s{k}.csv")).display().to_string();
        let o = common::qov(&[
            "sweep",
            "quarter-2dof",
            "--vary",
            "ksp=15000:30000:3",
            "--vary",
            "kt=1e5:2e5:2",
            "--duration",
            "1",
            "--dt",
            "1e-3",
            "--shard",
            &format!("{k}/2"),
            "--out",
            &out,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (a, b) = (shard(1), shard(2));
    let whole = ok(&["sweep", "--merge", &a, &b]);
    assert_eq!(table(&whole).1.len(), 6);
    let text = std::fs::read_to_string(&b).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| l.starts_with("4,")).unwrap();
    let edit = |column: usize, field: &str| {
        let mut f: Vec<&str> = lines[at].split(',').collect();
        f[column] = field;
        let mut out = lines.clone();
        let row = f.join(",");
        out[at] = &row;
        std::fs::write(&b, out.join("\n") + "\n").unwrap();
    };
    // Run 4 is ksp = 30000, kt = 100000.
    edit(3, "not-a-number");
    let e = fails(&["sweep", "--merge", &a, &b]);
    assert!(
        e.contains(&format!("line {}, column 4", at + 1))
            && e.contains("`not-a-number` is not a number"),
        "{e}"
    );
    edit(1, "20000");
    let e = fails(&["sweep", "--merge", &a, &b]);
    assert!(
        e.contains(&format!("line {}, column 2 (`ksp`)", at + 1))
            && e.contains("run 4 has `20000`")
            && e.contains("gives it 30000"),
        "{e}"
    );
}

#[test]
fn a_declared_name_that_is_a_generated_signal_name_is_refused_at_its_place() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "clash.qov",
        "model clash\nparam m = 10 kg\nparam k = 1000 N/m\nmass a dof = z mass = m\n\
         mass b dof = z_dot mass = m\nroad zr\nspring k a -- zr\nspring kb = k b -- a\n\
         output time = displacement(a)\n",
    );
    let e = fails(&["check", &file]);
    assert!(
        e.contains("the name `z_dot` is already the velocity state of DOF `z`"),
        "{e}"
    );
    assert!(e.contains("clash.qov:5:14") && e.contains("^^^^^"), "{e}");
    assert!(
        e.contains("clash.qov:9:8") && e.contains("time column"),
        "{e}"
    );
    assert!(e.contains("hint:"), "{e}");
    let e = fails(&["sim", &file, "--duration", "1"]);
    assert!(e.contains("clash.qov:5:14"), "{e}");
}

#[test]
fn latex_names_stay_apart() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "k.qov",
        "model k\nparam m = 10 kg\nparam ksp = 1000 N/m\nparam k_sp = 2000 N/m\nparam _k = 3 N/m\n\
         mass a dof = z mass = m\nroad zr\nspring ksp a -- zr\nspring k_sp a -- ground\n\
         spring _k a -- ground\n",
    );
    let tex = ok(&["export", &file, "--to", "latex"]);
    assert!(
        tex.contains("k_{sp}(z - z_{r})") && tex.contains("k_{\\_sp}z"),
        "{tex}"
    );
    assert!(!tex.contains("__{"), "{tex}");
}

#[test]
fn names_longer_than_a_format_width_are_written_whole() {
    let dir = tempfile::tempdir().unwrap();
    let dof = format!("z{}", "a".repeat(65_516));
    let param = format!("k{}", "b".repeat(65_535));
    let file = write(
        dir.path(),
        "long.qov",
        &format!(
            "model long\nparam m = 10 kg\nparam {param} = 1000 N/m\nmass a dof = {dof} mass = m\n\
             road zr\nspring {param} a -- zr\n"
        ),
    );
    let show = ok(&["show", &file]);
    assert!(show.contains(&dof), "the name is shown whole");
    for to in ["python", "octave"] {
        let script = ok(&["export", &file, "--to", to]);
        assert!(script.contains(&param), "{to}");
    }
}

#[test]
fn messages_read_right_when_their_list_is_empty() {
    let e = fails(&["sim", "quarter-2dof", "--road", "flat:height=1"]);
    assert!(e.contains("`--road flat` takes no settings"), "{e}");
    assert!(!e.contains("its settings are"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let bare = write(
        dir.path(),
        "bare.qov",
        "model bare\nparam m = 10 kg\nparam k = 1000 N/m\nmass a dof = z mass = m\nspring k a -- ground\n\
         output v = velocity(a)\noutput v = displacement(a)\n",
    );
    let e = fails(&["check", &bare]);
    assert!(e.contains("taken by the output declared at"), "{e}");
    let fixed = write(
        dir.path(),
        "fixed.qov",
        "model bare\nparam m = 10 kg\nparam k = 1000 N/m\nmass a dof = z mass = m\nspring k a -- ground\n",
    );
    let e = fails(&["freq", &fixed]);
    assert!(
        e.contains("no road input and no actuator") && !e.contains(": )"),
        "{e}"
    );
}
