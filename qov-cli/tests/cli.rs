//! The `qov` binary, run as a user runs it: every subcommand, its formats, and its errors.

use serde_json::Value;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn qov(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the qov binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("stdout is UTF-8")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("stderr is UTF-8")
}

/// Runs qov and expects success; returns stdout.
fn ok(args: &[&str]) -> String {
    let o = qov(args);
    assert!(o.status.success(), "qov {args:?} failed:\n{}", stderr(&o));
    assert!(
        stderr(&o).is_empty(),
        "qov {args:?} wrote to stderr:\n{}",
        stderr(&o)
    );
    stdout(&o)
}

/// Runs qov and expects exit code 1 with no panic; returns stderr.
fn fails(args: &[&str]) -> String {
    let o = qov(args);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "qov {args:?} should exit 1; stderr:\n{err}"
    );
    assert!(!err.contains("panicked"), "qov {args:?} panicked:\n{err}");
    assert!(
        stdout(&o).is_empty(),
        "qov {args:?} wrote to stdout on failure"
    );
    err
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).unwrap_or_else(|e| panic!("qov {args:?} is not JSON: {e}"))
}

fn model_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(format!("{name}.qov"))
}

/// A model parsed from its .qov file by qov-core itself, independently of the binary.
fn parse_model(name: &str) -> qov::Model {
    let path = model_file(name);
    let text = std::fs::read_to_string(&path).expect("the model file exists");
    qov::load(&path.display().to_string(), &text).unwrap_or_else(|d| panic!("{}", d.render()))
}

fn default_value(model: &qov::Model, name: &str) -> f64 {
    model
        .parameters
        .iter()
        .find(|p| p.name == name)
        .expect("parameter exists")
        .value
}

fn matrix(v: &Value, key: &str) -> Vec<Vec<f64>> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("`{key}` is an array"))
        .iter()
        .map(|row| {
            row.as_array()
                .expect("rows are arrays")
                .iter()
                .map(|x| x.as_f64().expect("a number"))
                .collect()
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn list_shows_every_builtin_model() {
    let out = ok(&["list"]);
    let lines: Vec<&str> = out.lines().collect();
    let expected = [
        ("quarter-2dof", 2),
        ("quarter-3dof", 3),
        ("quarter-7dof", 7),
        ("half-car", 4),
        ("full-car", 7),
        ("full-car-passenger", 12),
    ];
    assert_eq!(lines.len(), expected.len(), "{out}");
    for (line, (name, dofs)) in lines.iter().zip(expected) {
        assert!(line.starts_with(name), "{line}");
        assert!(line.contains(&format!("{dofs} DOF")), "{line}");
    }
}

#[test]
fn every_subcommand_has_help() {
    for sub in [
        "list", "show", "ss", "check", "codegen", "export", "sim", "modes", "freq",
    ] {
        let out = ok(&[sub, "--help"]);
        assert!(out.contains("Usage: qov"), "{sub}: {out}");
    }
    assert!(ok(&["--help"]).contains("check"));
}

#[test]
fn show_prints_the_paper_notation() {
    let out = ok(&["show", "quarter-7dof"]);
    assert!(out.contains("x5 = -(k2 + k3)/m2"), "{out}");
    assert!(
        out.contains("row 14: x11 = ksp/mu   x12 = csp/mu   x13 = -(ksp + kt)/mu   x14 = -csp/mu"),
        "{out}"
    );
    // The Newton equation of z1, as qov-core builds it, and what it says.
    let model = parse_model("quarter-7dof");
    let system = qov::assemble(&model).expect("assembles");
    let z1 = &system.equations[0];
    assert_eq!(z1.dof, "z1");
    assert!(z1.text.starts_with("m1*z1'' = "), "{}", z1.text);
    assert!(
        z1.text.contains("k1") && z1.text.contains("z4"),
        "head-pelvis coupling: {}",
        z1.text
    );
    assert!(out.contains(&z1.text), "{out}");
    // Parameters with units and descriptions; the output block labelled by output name.
    assert!(out.contains("N*s/m"), "{out}");
    assert!(out.contains("head-pelvis stiffness"), "{out}");
    assert!(
        out.lines().any(|l| l.starts_with("tyre_force:")
            && l.contains("zu = -kt")
            && l.contains("zr = kt")),
        "{out}"
    );
    assert!(out.contains("row 12: fd = -1/msp"), "{out}");
    assert!(out.contains("row 14: zr = kt/mu"), "{out}");
}

#[test]
fn show_accepts_a_path_and_underscored_names() {
    let by_path = ok(&["show", model_file("quarter-2dof").to_str().unwrap()]);
    let by_name = ok(&["show", "quarter_2dof"]);
    let body = |s: &str| {
        s.lines()
            .filter(|l| !l.starts_with("source:"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(body(&by_path), body(&by_name));
}

#[test]
fn show_json_has_every_key() {
    let v = json(&["show", "quarter-7dof", "--format", "json"]);
    for key in [
        "name",
        "description",
        "parameters",
        "dofs",
        "states",
        "controls",
        "roads",
        "outputs",
        "equations",
        "A",
        "Bu",
        "Bw",
        "C",
        "D",
        "Bw_rate",
        "Dw_rate",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}`");
    }
    assert_eq!(v["name"], "quarter_7dof");
    assert_eq!(v["states"].as_array().unwrap().len(), 14);
    assert_eq!(v["equations"].as_array().unwrap().len(), 7);
    let m1 = &v["parameters"][0];
    assert_eq!(
        (
            m1["name"].as_str(),
            m1["unit"].as_str(),
            m1["role"].as_str()
        ),
        (Some("m1"), Some("kg"), Some("mass"))
    );
    let a = v["A"].as_array().unwrap();
    assert_eq!(a.len(), 45, "the 45 nonzeros of the paper's A table");
    let entry = a
        .iter()
        .find(|e| e["row"] == 5 && e["col"] == 4)
        .expect("A[5][4] is nonzero");
    assert_eq!(entry["text"], "-(k2 + k3)/m2");
    assert_eq!(
        (entry["row_name"].as_str(), entry["col_name"].as_str()),
        (Some("z3_dot"), Some("z3"))
    );
    assert!(entry["latex"].as_str().unwrap().contains("\\frac"));
    // D = [Du | Dw]: the tyre force's road column is the second (after the one control).
    let d = v["D"].as_array().unwrap();
    assert!(
        d.iter()
            .any(|e| e["row_name"] == "tyre_force" && e["col"] == 1 && e["text"] == "kt"),
        "{d:?}"
    );
}

#[test]
fn show_latex_is_a_fragment_with_equations_and_a() {
    let out = ok(&["show", "quarter-7dof", "--format", "latex"]);
    assert!(
        out.contains("\\begin{align}") && out.contains("\\end{align}"),
        "{out}"
    );
    assert!(out.contains("&="), "{out}");
    assert!(out.contains("A_{6,5} &= -\\frac{"), "{out}");
    assert!(!out.contains("\\documentclass"));
    let small = ok(&["show", "quarter-2dof", "--format", "latex"]);
    assert!(small.contains("\\begin{bmatrix}"), "{small}");
}

#[test]
fn ss_json_matches_the_closed_form_and_follows_set() {
    let model = parse_model("quarter-2dof");
    let (ksp, kt, mu) = (
        default_value(&model, "ksp"),
        default_value(&model, "kt"),
        default_value(&model, "mu"),
    );

    let v = json(&["ss", "quarter-2dof", "--format", "json"]);
    for key in [
        "states",
        "A",
        "Bu",
        "Bw",
        "C",
        "D",
        "inputs",
        "outputs",
        "parameters",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}`");
    }
    let a = matrix(&v, "A");
    assert_eq!(a.len(), 4);
    assert!(a.iter().all(|row| row.len() == 4));
    assert_eq!(v["states"][2], "zu");
    assert_eq!(v["states"][3], "zu_dot");
    assert!(
        close(a[3][2], -(ksp + kt) / mu),
        "{} vs {}",
        a[3][2],
        -(ksp + kt) / mu
    );
    assert_eq!(v["inputs"], serde_json::json!(["fd", "zr"]));
    let (c, d) = (matrix(&v, "C"), matrix(&v, "D"));
    assert_eq!(c.len(), v["outputs"].as_array().unwrap().len());
    assert!(d.iter().all(|row| row.len() == 2));

    let v = json(&[
        "ss",
        "quarter-2dof",
        "--format",
        "json",
        "--set",
        "ksp=25000",
    ]);
    let a = matrix(&v, "A");
    assert!(close(a[3][2], -(25000.0 + kt) / mu), "{}", a[3][2]);
    assert_eq!(v["parameters"]["ksp"], 25000.0);
}

#[test]
fn ss_reads_a_parameter_file_then_set() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("params.toml");
    std::fs::write(&path, "ksp = 30000\n\n[parameters]\nmu = 50\n").unwrap();
    let p = path.to_str().unwrap();
    let kt = default_value(&parse_model("quarter-2dof"), "kt");

    let v = json(&["ss", "quarter-2dof", "--format", "json", "--params", p]);
    assert!(close(matrix(&v, "A")[3][2], -(30000.0 + kt) / 50.0));
    assert_eq!(v["parameters"]["mu"], 50.0);

    let v = json(&[
        "ss",
        "quarter-2dof",
        "--format",
        "json",
        "--params",
        p,
        "--set",
        "ksp=25000",
    ]);
    assert!(
        close(matrix(&v, "A")[3][2], -(25000.0 + kt) / 50.0),
        "--set comes after --params"
    );
}

#[test]
fn ss_parameter_file_errors_name_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "ksp = 30000\nkt = = 5\n").unwrap();
    let err = fails(&["ss", "quarter-2dof", "--params", bad.to_str().unwrap()]);
    assert!(err.contains(&format!("{}:2:", bad.display())), "{err}");
    assert!(err.contains("invalid TOML"), "{err}");

    let wrong = dir.path().join("wrong.toml");
    std::fs::write(&wrong, "ksp = 30000\nkspp = 1\nmu = \"heavy\"\n").unwrap();
    let err = fails(&["ss", "quarter-2dof", "--params", wrong.to_str().unwrap()]);
    assert!(
        err.contains(&format!(
            "{}:2:1: unknown parameter `kspp`",
            wrong.display()
        )),
        "{err}"
    );
    assert!(err.contains("did you mean `ksp`?"), "{err}");
    assert!(
        err.contains(&format!(
            "{}:3:6: `mu` must be a number, found a string",
            wrong.display()
        )),
        "{err}"
    );

    let err = fails(&[
        "ss",
        "quarter-2dof",
        "--params",
        dir.path().join("missing.toml").to_str().unwrap(),
    ]);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn ss_text_prints_labelled_matrices() {
    let out = ok(&["ss", "quarter-2dof"]);
    assert!(out.contains("A (4 x 4)"), "{out}");
    assert!(out.contains("D = [Du | Dw]"), "{out}");
    assert!(out.contains("zu_dot"), "{out}");
    let out = ok(&["ss", "quarter-2dof", "--set", "ksp=25000"]);
    assert!(out.contains("ksp = 25000 (default 20000)"), "{out}");
}

#[test]
fn bad_set_gives_clear_errors() {
    let err = fails(&["ss", "quarter-2dof", "--set", "nope=1"]);
    assert!(err.contains("unknown parameter `nope`"), "{err}");
    assert!(err.contains("ksp"), "lists the parameters: {err}");

    let err = fails(&["ss", "quarter-2dof", "--set", "ksp=-5"]);
    assert!(
        err.contains("`ksp`") && err.contains("must be positive"),
        "{err}"
    );

    let err = fails(&["ss", "quarter-2dof", "--set", "ksp"]);
    assert!(err.contains("NAME=VALUE"), "{err}");

    let err = fails(&["ss", "quarter-2dof", "--set", "ksq=1"]);
    assert!(err.contains("did you mean `ksp`?"), "{err}");
}

#[test]
fn check_summarises_a_good_file() {
    // The A table of paper-model.md has 45 nonzeros: a 1 in each of the 7 odd rows, and 4+4+6+8+6+6+4.
    let nonzeros = qov::assemble(&parse_model("quarter-7dof"))
        .unwrap()
        .a
        .nonzero_count();
    assert_eq!(nonzeros, 45);
    let out = ok(&["check", model_file("quarter-7dof").to_str().unwrap()]);
    assert_eq!(
        out.trim_end(),
        "ok: quarter_7dof — 7 DOF, 14 states, 1 control, 1 road, 15 outputs, 45 nonzeros in A"
    );
    let out = ok(&["check", model_file("quarter-2dof").to_str().unwrap()]);
    assert!(
        out.starts_with("ok: quarter_2dof — 2 DOF, 4 states"),
        "{out}"
    );
}

#[test]
fn check_reports_diagnostics_with_positions() {
    let text = std::fs::read_to_string(model_file("quarter-2dof")).unwrap();
    let broken = text.replace(
        "spring ksp chassis -- wheel",
        "spring kspp chassis -- wheel",
    );
    assert_ne!(broken, text);
    let line = broken
        .lines()
        .position(|l| l.starts_with("spring kspp"))
        .unwrap()
        + 1;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.qov");
    std::fs::File::create(&path)
        .unwrap()
        .write_all(broken.as_bytes())
        .unwrap();

    let err = fails(&["check", path.to_str().unwrap()]);
    assert!(
        err.contains(&format!("{}:{line}:8", path.display())),
        "{err}"
    );
    assert!(err.contains("kspp"), "{err}");
    assert!(err.contains('^'), "a caret under the place: {err}");

    // The other subcommands report the same diagnostics.
    let err = fails(&["show", path.to_str().unwrap()]);
    assert!(
        err.contains(&format!("{}:{line}:8", path.display())),
        "{err}"
    );
}

#[test]
fn unknown_models_and_files_are_clear_errors() {
    let err = fails(&["show", "quarter-7dfo"]);
    assert!(err.contains("unknown model `quarter-7dfo`"), "{err}");
    assert!(
        err.contains("quarter-2dof, quarter-3dof, quarter-7dof"),
        "{err}"
    );
    assert!(err.contains("did you mean `quarter-7dof`?"), "{err}");

    let err = fails(&["ss", "nowhere/missing.qov"]);
    assert!(err.contains("cannot read `nowhere/missing.qov`"), "{err}");

    let err = fails(&["check", "missing.qov"]);
    assert!(err.contains("cannot read `missing.qov`"), "{err}");
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(qov(&[]).status.code(), Some(2));
    assert_eq!(
        qov(&["show", "quarter-7dof", "--format", "pdf"])
            .status
            .code(),
        Some(2)
    );
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(["show", "quarter-7dof"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{err}");
}

/// The motion-ratio quarter car of the root crate's tests: a derived parameter and coefficient expressions.
fn motion_ratio_model() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/models/motion-ratio.qov")
        .to_string_lossy()
        .into_owned()
}

#[test]
fn coefficient_expressions_through_the_command_line() {
    let file = motion_ratio_model();
    let show = ok(&["show", &file]);
    assert!(
        show.contains("Derived parameters (set their parameters instead)"),
        "{show}"
    );
    assert!(show.contains("ku * mr^2"), "{show}");
    assert!(show.contains("x3 = -(2*kt + ku*mr^2)/mu"), "{show}");
    // --set of a base parameter reaches the coefficients: -ku*mr^2/ms = -28125*0.25/400.
    let json: Value =
        serde_json::from_str(&ok(&["ss", &file, "--set", "mr=0.5", "--format", "json"])).unwrap();
    let a10 = json["A"][1][0].as_f64().unwrap();
    assert!((a10 - -28125.0 * 0.25 / 400.0).abs() <= 1e-12, "{a10}");
    let show: Value = serde_json::from_str(&ok(&["show", &file, "--format", "json"])).unwrap();
    assert_eq!(show["derived"][0]["name"], "ks");
    assert_eq!(show["derived"][0]["text"], "ku*mr^2");
    let err = fails(&["ss", &file, "--set", "ks=1"]);
    assert!(
        err.contains(
            "parameter `ks` is derived from ku, mr (`ks = ku * mr^2`); set ku or mr instead"
        ),
        "{err}"
    );
}
