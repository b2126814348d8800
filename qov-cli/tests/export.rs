//! `qov export`: the Octave and Python scripts run in the real tools (Octave with its control package,
//! python-control) and must give qov's eigenvalues and matrices; the Modelica models are checked for
//! structure and, by evaluating their equations (and, for component networks, the MSL components'
//! equations) at random states, for agreement with qov's state space; the texts of quarter-2dof are
//! snapshots; bad input is refused before any work.
//!
//! When a tool is missing, the tests that need it say on stderr that they are skipped and why, and pass;
//! with `QOV_REQUIRE_TOOLS=1` in the environment (`.ci/run` sets it, after `.ci/install-tools`) a missing
//! tool fails them instead.

mod common;

use nalgebra::{Complex, DMatrix};
use serde_json::Value;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::process::{Command, Output, Stdio};

const INSTALL_HINT: &str = "run `.ci/install-tools` (it installs Octave with its control package and \
                            python-control; CI runs it from .ci/run)";

/// Eigenvalues must agree to this, relative.
const EIGENVALUE_TOLERANCE: f64 = 1e-9;
/// Matrices must agree to this, relative.
const MATRIX_TOLERANCE: f64 = 1e-12;

fn qov(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the qov binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Runs qov and expects success; returns stdout.
fn ok(args: &[&str]) -> String {
    let o = qov(args);
    assert!(
        o.status.success(),
        "qov {args:?} failed:\n{}",
        text(&o.stderr)
    );
    text(&o.stdout)
}

/// Runs qov and expects exit code 1, nothing on stdout, no panic; returns stderr.
fn fails(args: &[&str]) -> String {
    let o = qov(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "qov {args:?}: {err}");
    assert!(!err.contains("panicked"), "qov {args:?} panicked:\n{err}");
    assert!(o.stdout.is_empty(), "qov {args:?} wrote to stdout");
    err
}

fn builtin_names() -> Vec<&'static str> {
    qov::BUILTIN.iter().map(|b| b.name).collect()
}

/// The model, its symbolic system and its numeric state space at the defaults (qov's own path).
fn numeric(name: &str) -> (qov::Model, qov::SymbolicSystem, qov::NumericSystem) {
    let b = qov::builtin(name).expect("a built-in model");
    let model = qov::load(b.file, b.text).expect("the built-in models validate");
    let system = qov::assemble(&model).expect("the built-in models assemble");
    let n = qov::NumericSystem::new(&system, &qov::ParameterSet::defaults(&model));
    (model, system, n)
}

fn json_matrix(v: &Value, key: &str) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v[key]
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
        .collect();
    let cols = rows.first().map_or(0, Vec::len);
    DMatrix::from_fn(rows.len(), cols, |r, c| rows[r][c])
}

/// A, B = [Bu Bw], C, D = [Du Dw] from `qov ss --format json`.
fn ss_json(args: &[&str]) -> BTreeMap<&'static str, DMatrix<f64>> {
    let mut full = vec!["ss"];
    full.extend_from_slice(args);
    full.extend_from_slice(&["--format", "json"]);
    let v: Value = serde_json::from_str(&ok(&full)).expect("ss prints JSON");
    let (bu, bw) = (json_matrix(&v, "Bu"), json_matrix(&v, "Bw"));
    let mut b = DMatrix::zeros(bu.nrows(), bu.ncols() + bw.ncols());
    b.columns_mut(0, bu.ncols()).copy_from(&bu);
    b.columns_mut(bu.ncols(), bw.ncols()).copy_from(&bw);
    BTreeMap::from([
        ("A", json_matrix(&v, "A")),
        ("B", b),
        ("C", json_matrix(&v, "C")),
        ("D", json_matrix(&v, "D")),
    ])
}

/// The largest relative difference of two matrices (0 where both are 0); panics on a shape mismatch.
fn matrix_difference(what: &str, ours: &DMatrix<f64>, theirs: &DMatrix<f64>) -> f64 {
    assert_eq!(ours.shape(), theirs.shape(), "{what}: shapes differ");
    ours.iter()
        .zip(theirs.iter())
        .map(|(a, b)| {
            let scale = a.abs().max(b.abs());
            if scale == 0.0 {
                0.0
            } else {
                (a - b).abs() / scale
            }
        })
        .fold(0.0, f64::max)
}

/// Matches each of `ours` with its nearest unused eigenvalue of `theirs` (both sorted first) and returns
/// the largest relative difference.
fn eigenvalue_difference(what: &str, ours: &[Complex<f64>], theirs: &[Complex<f64>]) -> f64 {
    assert_eq!(
        ours.len(),
        theirs.len(),
        "{what}: {} eigenvalues from qov, {} from the tool",
        ours.len(),
        theirs.len()
    );
    let sorted = |v: &[Complex<f64>]| {
        let mut v = v.to_vec();
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    };
    let ours = sorted(ours);
    let mut theirs: Vec<Option<Complex<f64>>> = sorted(theirs).into_iter().map(Some).collect();
    let mut worst: f64 = 0.0;
    for lambda in &ours {
        let (k, nearest) = theirs
            .iter()
            .enumerate()
            .filter_map(|(k, t)| t.map(|t| (k, t)))
            .min_by(|(_, a), (_, b)| (a - lambda).norm().total_cmp(&(b - lambda).norm()))
            .expect("as many eigenvalues on both sides");
        theirs[k] = None;
        worst = worst.max((nearest - lambda).norm() / lambda.norm());
    }
    worst
}

/// What a tool printed for one exported script: eigenvalues of A and the system's A, B, C, D.
#[derive(Debug, Default)]
struct Printed {
    eigenvalues: Vec<Complex<f64>>,
    matrices: BTreeMap<String, DMatrix<f64>>,
}

fn number(word: &str) -> f64 {
    match word {
        "Inf" | "inf" => f64::INFINITY,
        "-Inf" | "-inf" => f64::NEG_INFINITY,
        "NaN" | "nan" => f64::NAN,
        w => w
            .parse()
            .unwrap_or_else(|_| panic!("`{w}` is not a number")),
    }
}

/// Parses the drivers' printout: `case NAME`, `eig RE IM`, `matrix NAME ROWS COLS` then ROWS*COLS values.
fn parse_printout(out: &str) -> BTreeMap<String, Printed> {
    let mut cases: BTreeMap<String, Printed> = BTreeMap::new();
    let mut current: Option<String> = None;
    let mut lines = out.lines().map(str::trim).filter(|l| !l.is_empty());
    while let Some(line) = lines.next() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["case", name] => {
                current = Some(name.to_string());
                cases.entry(name.to_string()).or_default();
            }
            ["eig", re, im] => {
                let case = current.as_ref().expect("a case line first");
                cases
                    .get_mut(case)
                    .expect("the case exists")
                    .eigenvalues
                    .push(Complex::new(number(re), number(im)));
            }
            ["matrix", name, rows, cols] => {
                let (rows, cols): (usize, usize) =
                    (rows.parse().expect("rows"), cols.parse().expect("cols"));
                let values: Vec<f64> = (0..rows * cols)
                    .map(|_| number(lines.next().expect("a value line")))
                    .collect();
                let m = DMatrix::from_row_slice(rows, cols, &values);
                let case = current.as_ref().expect("a case line first");
                cases
                    .get_mut(case)
                    .expect("the case exists")
                    .matrices
                    .insert(name.to_string(), m);
            }
            _ => {} // a tool's chatter
        }
    }
    cases
}

/// One exported script to run: a case name, the qov arguments after `export MODEL`, and the model.
struct Case {
    name: String,
    model: &'static str,
    sets: Vec<&'static str>,
}

fn cases() -> Vec<Case> {
    let mut cases: Vec<Case> = builtin_names()
        .into_iter()
        .map(|m| Case {
            name: m.replace('-', "_"),
            model: m,
            sets: Vec::new(),
        })
        .collect();
    // Parameters reach the numbers.
    cases.push(Case {
        name: "quarter_2dof_set".into(),
        model: "quarter-2dof",
        sets: vec!["ksp=25000", "mu=45.5"],
    });
    cases
}

fn export_args<'a>(case: &'a Case, to: &'a str, out: &'a str) -> Vec<&'a str> {
    let mut args = vec!["export", case.model, "--to", to, "--out", out];
    for s in &case.sets {
        args.push("--set");
        args.push(s);
    }
    args
}

fn set_args(case: &Case) -> Vec<&str> {
    case.sets.iter().flat_map(|s| ["--set", *s]).collect()
}

/// Checks a tool's printout against qov for every case; returns the report lines.
fn check_against_qov(tool: &str, printed: &BTreeMap<String, Printed>) -> Vec<String> {
    let mut report = Vec::new();
    for case in cases() {
        let got = printed
            .get(&case.name)
            .unwrap_or_else(|| panic!("{tool} printed nothing for {}", case.name));
        let expected = {
            let mut args = vec![case.model];
            args.extend(set_args(&case));
            ss_json(&args)
        };
        // qov's own eigenvalues: nalgebra's, of the numeric A at the same parameters.
        let ours: Vec<Complex<f64>> = expected["A"]
            .clone()
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect();
        let eig = eigenvalue_difference(&format!("{tool} {}", case.name), &ours, &got.eigenvalues);
        assert!(
            eig <= EIGENVALUE_TOLERANCE,
            "{tool}, {}: eigenvalues differ from qov's by {eig:e} relative (limit {EIGENVALUE_TOLERANCE:e})",
            case.name
        );
        // Bit for bit against qov's own numbers (the JSON above goes through serde_json's float parser,
        // which may be an ulp off without its `float_roundtrip` feature).
        let own = {
            let b = qov::builtin(case.model).expect("a built-in model");
            let model = qov::load(b.file, b.text).expect("valid");
            let system = qov::assemble(&model).expect("assembles");
            let mut params = qov::ParameterSet::defaults(&model);
            for s in &case.sets {
                params.assign(&model, s).expect("a valid --set");
            }
            let n = qov::NumericSystem::new(&system, &params);
            [
                ("A", n.a.clone()),
                ("B", n.b()),
                ("C", n.c.clone()),
                ("D", n.d()),
            ]
        };
        for (name, m) in &own {
            let theirs = &got.matrices[*name];
            assert!(
                m.shape() == theirs.shape()
                    && m.iter()
                        .zip(theirs.iter())
                        .all(|(a, b)| a.to_bits() == b.to_bits() || a == b),
                "{tool}, {}: {name} does not read back bit for bit",
                case.name
            );
        }
        let mut worst_matrix: f64 = 0.0;
        for (name, m) in &expected {
            let theirs = got
                .matrices
                .get(*name)
                .unwrap_or_else(|| panic!("{tool} printed no {name} for {}", case.name));
            let d = matrix_difference(&format!("{tool} {} {name}", case.name), m, theirs);
            assert!(
                d <= MATRIX_TOLERANCE,
                "{tool}, {}: {name} differs from `qov ss` by {d:e} relative",
                case.name
            );
            worst_matrix = worst_matrix.max(d);
        }
        report.push(format!(
            "{tool:<6} {:<22} {:>2} eigenvalues, max relative difference {eig:.2e}; A, B, C, D against `qov ss` JSON {worst_matrix:.2e}, against qov's f64s bit-exact",
            case.name,
            ours.len()
        ));
    }
    report
}

/// Whether `program args` runs and succeeds; when it does not, the test named `test` is skipped or fails.
fn require_tool(program: &str, args: &[&str], what: &str, test: &str) -> bool {
    common::require_tool(program, args, what, test, INSTALL_HINT)
}

#[test]
fn a_missing_tool_skips_its_test_unless_tools_are_required() {
    let qov = env!("CARGO_BIN_EXE_qov");
    assert_eq!(common::tool_problem(qov, &["--version"], "qov"), None);
    let missing =
        common::tool_problem("qov-test-no-such-tool", &[], "a tool").expect("it is missing");
    assert!(missing.starts_with("a tool is missing"), "{missing}");
    // A tool that runs but fails is not usable either.
    let failing = common::tool_problem(qov, &["no-such-subcommand"], "qov").expect("it fails");
    assert!(failing.starts_with("qov is not usable"), "{failing}");
    // Required, a missing tool fails the test and says how to install it.
    let failed =
        std::panic::catch_unwind(|| common::skip_or_fail("a test", &missing, INSTALL_HINT, true));
    let message = failed.expect_err("a required tool that is missing fails the test");
    let message = message
        .downcast_ref::<String>()
        .expect("a formatted panic message");
    assert!(
        message.contains(&missing) && message.contains(".ci/install-tools"),
        "{message}"
    );
}

/// Whether Octave can load its control package (`test` names the test that is skipped when it cannot).
fn octave_available(test: &str) -> bool {
    require_tool(
        "octave-cli",
        &[
            "--no-gui",
            "--norc",
            "--quiet",
            "--eval",
            "pkg load control",
        ],
        "Octave (octave-cli) with its control package",
        test,
    )
}

/// Whether python-control >= 0.10 with numpy can be imported (`test` as for `octave_available`).
fn python_control_available(test: &str) -> bool {
    require_tool(
        "python3",
        &[
            "-c",
            "import control, numpy; assert tuple(map(int, control.__version__.split('.')[:2])) >= (0, 10)",
        ],
        "python-control >= 0.10 with numpy",
        test,
    )
}

/// Runs exported Octave scripts (case name, path) in one Octave and parses what the driver prints.
fn run_octave(scripts: &[(String, String)], dir: &Path) -> BTreeMap<String, Printed> {
    let mut driver = String::from("pkg load control\n");
    for (case, path) in scripts {
        driver.push_str(&format!(
            "clear -variables\nsource('{path}');\nprintf('case {case}\\n');\n\
             e = eig(sys.a);\nprintf('eig %.17g %.17g\\n', [real(e(:)) imag(e(:))]');\n"
        ));
        for (name, field) in [("A", "a"), ("B", "b"), ("C", "c"), ("D", "d")] {
            driver.push_str(&format!(
                "M = sys.{field};\nprintf('matrix {name} %d %d\\n', rows(M), columns(M));\nprintf('%.17g\\n', M.');\n"
            ));
        }
    }
    let driver_path = dir.join("driver.m");
    std::fs::write(&driver_path, driver).expect("the driver is written");
    let run = Command::new("octave-cli")
        .args(["--no-gui", "--norc", "--quiet"])
        .arg(&driver_path)
        .stdin(Stdio::null())
        .output()
        .expect("octave-cli runs");
    let stdout = text(&run.stdout);
    assert!(
        run.status.success(),
        "Octave failed on the exported scripts (is its control package installed? {INSTALL_HINT}):\n{}\n{stdout}",
        text(&run.stderr)
    );
    parse_printout(&stdout)
}

/// Runs exported Python scripts (case name, path) in one Python and parses what the driver prints.
fn run_python(scripts: &[(String, String)], dir: &Path) -> BTreeMap<String, Printed> {
    let mut driver = String::from(
        "import runpy\nimport numpy as np\n\n\
         def show(case, path):\n\
         \x20   sys = runpy.run_path(path)['sys']\n\
         \x20   print('case', case)\n\
         \x20   for v in np.linalg.eigvals(sys.A):\n\
         \x20       print('eig', repr(float(v.real)), repr(float(v.imag)))\n\
         \x20   for name, m in (('A', sys.A), ('B', sys.B), ('C', sys.C), ('D', sys.D)):\n\
         \x20       m = np.asarray(m, dtype=float)\n\
         \x20       print('matrix', name, m.shape[0], m.shape[1])\n\
         \x20       for x in m.ravel():\n\
         \x20           print(repr(float(x)))\n\n",
    );
    for (case, path) in scripts {
        driver.push_str(&format!("show({case:?}, {path:?})\n"));
    }
    let driver_path = dir.join("driver.py");
    std::fs::write(&driver_path, driver).expect("the driver is written");
    let run = Command::new("python3")
        .arg(&driver_path)
        .stdin(Stdio::null())
        .output()
        .expect("python3 runs");
    assert!(
        run.status.success(),
        "Python failed on the exported scripts ({INSTALL_HINT}):\n{}",
        text(&run.stderr)
    );
    parse_printout(&text(&run.stdout))
}

/// Exports every case to `to` in `dir`; returns (case name, path) pairs.
fn export_cases(to: &str, extension: &str, dir: &Path) -> Vec<(String, String)> {
    cases()
        .iter()
        .map(|case| {
            let path = dir.join(format!("{}.{extension}", case.name));
            let shown = path.display().to_string();
            ok(&export_args(case, to, &shown));
            (case.name.clone(), shown)
        })
        .collect()
}

#[test]
fn octave_scripts_give_qovs_eigenvalues_and_matrices() {
    if !octave_available("octave_scripts_give_qovs_eigenvalues_and_matrices") {
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary folder");
    let printed = run_octave(&export_cases("octave", "m", dir.path()), dir.path());
    for line in check_against_qov("octave", &printed) {
        println!("{line}");
    }
}

#[test]
fn python_scripts_give_qovs_eigenvalues_and_matrices() {
    if !python_control_available("python_scripts_give_qovs_eigenvalues_and_matrices") {
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary folder");
    let printed = run_python(&export_cases("python", "py", dir.path()), dir.path());
    for line in check_against_qov("python", &printed) {
        println!("{line}");
    }
}

#[test]
fn the_python_script_names_every_signal() {
    let script = ok(&["export", "quarter-7dof", "--to", "python"]);
    let (_, _, n) = numeric("quarter-7dof");
    let list = |names: &[String]| {
        names
            .iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    assert!(script.contains(&format!("state_names = [{}]", list(&n.states))));
    assert!(script.contains(&format!("input_names = [{}]", list(&n.inputs()))));
    assert!(script.contains(&format!("output_names = [{}]", list(&n.outputs))));
    assert!(script.contains("states=state_names, inputs=input_names, outputs=output_names"));
}

#[test]
fn the_octave_script_names_every_signal_in_both_dialects() {
    let script = ok(&["export", "quarter-7dof", "--to", "octave"]);
    let (_, _, n) = numeric("quarter-7dof");
    let list = |names: &[String]| {
        names
            .iter()
            .map(|s| format!("'{s}'"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    assert!(script.contains(&format!("state_names = {{{}}};", list(&n.states))));
    assert!(script.contains(&format!("input_names = {{{}}};", list(&n.inputs()))));
    assert!(script.contains(&format!("output_names = {{{}}};", list(&n.outputs))));
    // MATLAB's long property names, which Octave's control package accepts too.
    assert!(script.contains(
        "'StateName', state_names, 'InputName', input_names, 'OutputName', output_names"
    ));
    assert!(script.contains("if exist('OCTAVE_VERSION', 'builtin')\n  pkg load control\nend"));
}

#[test]
fn json_and_latex_are_those_of_ss_and_show() {
    for model in builtin_names() {
        assert_eq!(
            ok(&["export", model, "--to", "json", "--set", "csky=4000"]),
            ok(&["ss", model, "--format", "json", "--set", "csky=4000"]),
            "{model}"
        );
        assert_eq!(
            ok(&["export", model, "--to", "latex"]),
            ok(&["show", model, "--format", "latex"]),
            "{model}"
        );
    }
}

// ---- Modelica ----------------------------------------------------------------------------------------

/// A tiny evaluator for the expressions the Modelica export writes: numbers, names (with dots),
/// `+ - * / ^`, parentheses and `der(...)`, which is looked up as the name `der(x)`.
struct Expression<'a> {
    chars: Vec<char>,
    at: usize,
    env: &'a HashMap<String, f64>,
}

impl Expression<'_> {
    fn evaluate(text: &str, env: &HashMap<String, f64>) -> f64 {
        let mut e = Expression {
            chars: text.chars().collect(),
            at: 0,
            env,
        };
        let v = e.sum();
        e.skip();
        assert_eq!(e.at, e.chars.len(), "unparsed text in `{text}`");
        v
    }

    fn skip(&mut self) {
        while self.chars.get(self.at).is_some_and(|c| c.is_whitespace()) {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip();
        self.chars.get(self.at).copied()
    }

    fn eat(&mut self, c: char) {
        assert_eq!(self.peek(), Some(c), "expected `{c}` at {}", self.at);
        self.at += 1;
    }

    fn sum(&mut self) -> f64 {
        let mut v = self.product();
        while let Some(op @ ('+' | '-')) = self.peek() {
            self.at += 1;
            let r = self.product();
            v = if op == '+' { v + r } else { v - r };
        }
        v
    }

    fn product(&mut self) -> f64 {
        let mut v = self.unary();
        while let Some(op @ ('*' | '/')) = self.peek() {
            self.at += 1;
            let r = self.unary();
            v = if op == '*' { v * r } else { v / r };
        }
        v
    }

    fn unary(&mut self) -> f64 {
        if self.peek() == Some('-') {
            self.at += 1;
            return -self.unary();
        }
        let base = self.primary();
        if self.peek() == Some('^') {
            self.at += 1;
            let exponent = self.unary();
            return base.powf(exponent);
        }
        base
    }

    fn name(&mut self) -> String {
        self.skip();
        let start = self.at;
        while self
            .chars
            .get(self.at)
            .is_some_and(|c| c.is_alphanumeric() || *c == '_' || *c == '.')
        {
            self.at += 1;
        }
        self.chars[start..self.at].iter().collect()
    }

    /// `der(x)` or `der(der(x))` as a lookup key.
    fn derivative_key(&mut self) -> String {
        self.eat('(');
        let inner = self.name();
        let inner = if inner == "der" {
            self.derivative_key()
        } else {
            inner
        };
        self.eat(')');
        format!("der({inner})")
    }

    fn primary(&mut self) -> f64 {
        match self.peek() {
            Some('(') => {
                self.at += 1;
                let v = self.sum();
                self.eat(')');
                v
            }
            Some(c) if c.is_ascii_digit() || c == '.' => {
                let start = self.at;
                while self
                    .chars
                    .get(self.at)
                    .is_some_and(|c| c.is_ascii_digit() || *c == '.' || *c == 'e' || *c == 'E')
                    || (matches!(self.chars.get(self.at), Some('-' | '+'))
                        && matches!(self.chars.get(self.at - 1), Some('e' | 'E')))
                {
                    self.at += 1;
                }
                let s: String = self.chars[start..self.at].iter().collect();
                s.parse().unwrap_or_else(|_| panic!("`{s}` is a number"))
            }
            _ => {
                let name = self.name();
                assert!(!name.is_empty(), "a name at {}", self.at);
                let key = if name == "der" {
                    self.derivative_key()
                } else {
                    name
                };
                *self
                    .env
                    .get(&key)
                    .unwrap_or_else(|| panic!("`{key}` has no value"))
            }
        }
    }
}

/// The parts of an exported Modelica model the checks look at.
#[derive(Debug, Default)]
struct Modelica {
    class: String,
    parameters: Vec<(String, String, f64)>,
    /// (class, instance, modifiers) of every component.
    components: Vec<(String, String, String)>,
    connects: Vec<(String, String)>,
    /// `lhs = rhs` equations (not connects).
    equations: Vec<(String, String)>,
}

impl Modelica {
    /// The instances of a class, in declaration order.
    fn declared(&self, class: &str) -> Vec<String> {
        self.components
            .iter()
            .filter(|(c, _, _)| c == class)
            .map(|(_, i, _)| i.clone())
            .collect()
    }
}

fn parse_modelica(text: &str) -> Modelica {
    let mut m = Modelica::default();
    let mut in_equations = false;
    for line in text.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with("//") {
            continue;
        }
        if let Some(rest) = line.strip_prefix("model ") {
            m.class = rest.split_whitespace().next().expect("a class name").into();
            continue;
        }
        if line == "equation" {
            in_equations = true;
            continue;
        }
        if let Some(rest) = line.strip_prefix("end ") {
            assert_eq!(
                rest,
                format!("{};", m.class),
                "the model ends with its own name"
            );
            continue;
        }
        assert!(line.ends_with(';'), "every statement ends with `;`: {line}");
        let line = &line[..line.len() - 1];
        if in_equations {
            if let Some(args) = line.strip_prefix("connect(") {
                let args = args.strip_suffix(')').expect("connect(...)");
                let (a, b) = args.split_once(", ").expect("two connectors");
                m.connects.push((a.into(), b.into()));
            } else {
                let (lhs, rhs) = line.split_once(" = ").expect("an equation");
                m.equations.push((lhs.into(), rhs.into()));
            }
        } else if let Some(rest) = line.strip_prefix("parameter ") {
            let mut words = rest.split_whitespace();
            let ty = words.next().expect("a type").to_string();
            let name = words.next().expect("a name").to_string();
            assert_eq!(words.next(), Some("="), "`parameter {ty} {name} = value`");
            let value: f64 = words.next().expect("a value").parse().expect("a number");
            m.parameters.push((ty, name, value));
        } else if line.starts_with("Modelica.")
            || line.starts_with("SI.")
            || line.starts_with("Real ")
        {
            let (class, rest) = line.split_once(' ').expect("a declaration");
            let instance_end = rest.find(['(', ' ']).unwrap_or(rest.len());
            let instance = rest[..instance_end].to_string();
            let modifiers = if rest[instance_end..].starts_with('(') {
                let close = rest
                    .find(") ")
                    .or_else(|| rest.rfind(')'))
                    .expect("modifiers close");
                rest[instance_end + 1..close].to_string()
            } else {
                String::new()
            };
            m.components.push((class.into(), instance, modifiers));
        } else if line != "import Modelica.Units.SI" {
            panic!("unexpected declaration: {line}");
        }
    }
    m
}

/// Brackets balance and strings close, outside comments.
fn assert_balanced(text: &str) {
    for (n, line) in text.lines().enumerate() {
        let mut depth: i32 = 0;
        let mut in_string = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (in_string, c) {
                (true, '\\') => {
                    chars.next();
                }
                (true, '"') => in_string = false,
                (true, _) => {}
                (false, '"') => in_string = true,
                (false, '/') if chars.peek() == Some(&'/') => break,
                (false, '(') => depth += 1,
                (false, ')') => depth -= 1,
                _ => {}
            }
            assert!(depth >= 0, "line {}: `)` before `(`: {line}", n + 1);
        }
        assert!(
            !in_string,
            "line {}: a string does not close: {line}",
            n + 1
        );
        assert_eq!(depth, 0, "line {}: brackets do not balance: {line}", n + 1);
    }
}

/// A reproducible pseudo-random number in [-1, 1).
fn random(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// A random state and input (and road velocity), and qov's x' and y for them.
struct Point {
    x: Vec<f64>,
    inputs: Vec<f64>,
    road_rates: Vec<f64>,
    derivative: Vec<f64>,
    outputs: Vec<f64>,
}

fn random_point(n: &qov::NumericSystem, seed: &mut u64) -> Point {
    let x: Vec<f64> = (0..n.states.len()).map(|_| random(seed) * 0.01).collect();
    let mut inputs: Vec<f64> = n.controls.iter().map(|_| random(seed) * 100.0).collect();
    inputs.extend(n.roads.iter().map(|_| random(seed) * 0.01));
    let road_rates: Vec<f64> = n.roads.iter().map(|_| random(seed) * 0.1).collect();
    let xv = nalgebra::DVector::from_column_slice(&x);
    let uv = nalgebra::DVector::from_column_slice(&inputs);
    let rv = nalgebra::DVector::from_column_slice(&road_rates);
    let derivative = (&n.a * &xv + n.b() * &uv + &n.bw_rate * &rv)
        .iter()
        .copied()
        .collect();
    let outputs = (&n.c * &xv + n.d() * &uv + &n.dw_rate * &rv)
        .iter()
        .copied()
        .collect();
    Point {
        x,
        inputs,
        road_rates,
        derivative,
        outputs,
    }
}

fn assert_close(what: &str, got: f64, expected: f64, scale: f64) {
    assert!(
        (got - expected).abs() <= 1e-9 * scale.max(expected.abs()).max(1e-300),
        "{what}: Modelica gives {got}, qov {expected}"
    );
}

/// The parameters of the export are the model's, with its values, typed by what they are.
fn check_parameters(model: &qov::Model, m: &Modelica) {
    assert_eq!(m.parameters.len(), model.parameters.len());
    for (p, (ty, name, value)) in model.parameters.iter().zip(&m.parameters) {
        assert!(
            name == &p.name || name.starts_with(&format!("{}_", p.name)),
            "{name} is {}",
            p.name
        );
        assert_eq!(value.to_bits(), p.value.to_bits(), "{name}");
        let expected = match p.unit.unit_name().as_str() {
            "kg" => "SI.Mass",
            "kg*m^2" => "SI.MomentOfInertia",
            "N/m" => "SI.TranslationalSpringConstant",
            "N*s/m" => "SI.TranslationalDampingConstant",
            "m" => "SI.Length",
            "m/s" => "SI.Velocity",
            "s" => "SI.Time",
            _ => "Real",
        };
        assert_eq!(ty, expected, "{name}");
    }
}

/// Point-mass models: a network of MSL Translational components. The check builds the network from the
/// declarations and connects, applies the MSL components' own equations (quoted beside each), and
/// compares the masses' accelerations and the outputs with qov's at random states.
fn check_network(name: &str, model: &qov::Model, n: &qov::NumericSystem, m: &Modelica) {
    const T: &str = "Modelica.Mechanics.Translational.";
    let class_of: HashMap<&str, &str> = m
        .components
        .iter()
        .map(|(c, i, _)| (i.as_str(), c.as_str()))
        .collect();
    let modifier = |instance: &str, key: &str| -> Option<String> {
        let (_, _, mods) = m.components.iter().find(|(_, i, _)| i == instance)?;
        mods.split(", ")
            .find_map(|kv| kv.strip_prefix(&format!("{key} = ")).map(str::to_string))
    };
    let count = |class: &str| {
        m.components
            .iter()
            .filter(|(c, _, _)| c == &format!("{T}{class}"))
            .count()
    };
    // One Mass per body (so per DOF), bound to its mass parameter; one Spring or Damper per element.
    assert_eq!(count("Components.Mass"), model.bodies.len(), "{name}");
    for body in &model.bodies {
        assert_eq!(class_of[body.name.as_str()], format!("{T}Components.Mass"));
        assert_eq!(
            modifier(&body.name, "m").as_deref(),
            Some(model.parameters[body.mass].name.as_str()),
            "{name}: {}",
            body.name
        );
    }
    assert_eq!(
        count("Components.Spring") + count("Components.Damper"),
        model.elements.len(),
        "{name}"
    );
    assert_eq!(count("Sources.Force2"), model.actuators.len(), "{name}");
    assert_eq!(count("Sources.Position"), model.roads.len(), "{name}");
    // Every component is connected, and only through connectors it has.
    let flanges = |class: &str| -> &[&str] {
        match class.strip_prefix(T).unwrap_or("") {
            "Components.Mass" | "Components.Spring" | "Components.Damper" | "Sources.Force2" => {
                &["flange_a", "flange_b", "f"]
            }
            "Components.Fixed" => &["flange"],
            "Sources.Position" => &["flange", "s_ref"],
            _ => &[],
        }
    };
    for (a, b) in &m.connects {
        for end in [a, b] {
            if let Some((instance, connector)) = end.split_once('.') {
                let class = class_of
                    .get(instance)
                    .unwrap_or_else(|| panic!("{name}: `{instance}` is not declared"));
                assert!(
                    flanges(class).contains(&connector),
                    "{name}: {class} has no `{connector}`"
                );
            } else {
                assert!(
                    class_of[end.as_str()].starts_with("Modelica.Blocks.Interfaces.RealInput"),
                    "{name}: `{end}` is an input"
                );
            }
        }
    }
    for (class, instance, _) in &m.components {
        if class.starts_with(T) && !class.ends_with("Components.Mass") {
            assert!(
                m.connects
                    .iter()
                    .any(|(a, b)| a.starts_with(&format!("{instance}."))
                        || b.starts_with(&format!("{instance}."))),
                "{name}: `{instance}` is connected"
            );
        }
    }
    assert_eq!(
        m.connects.len(),
        2 * model.elements.len() + 3 * model.actuators.len() + model.roads.len(),
        "{name}: connects"
    );

    // Nodes: flanges joined by connects (a small union-find).
    let mut parent: HashMap<String, String> = HashMap::new();
    fn root(parent: &mut HashMap<String, String>, x: &str) -> String {
        let p = parent.get(x).cloned().unwrap_or_else(|| x.to_string());
        if p == x {
            return p;
        }
        let r = root(parent, &p);
        parent.insert(x.to_string(), r.clone());
        r
    }
    for (a, b) in &m.connects {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra != rb {
            parent.insert(ra, rb);
        }
    }
    let params: HashMap<String, f64> = model
        .parameters
        .iter()
        .map(|p| (p.name.clone(), p.value))
        .collect();
    let mut seed = 0x5eed_u64;
    for _ in 0..3 {
        let point = random_point(n, &mut seed);
        let mut env: HashMap<String, f64> = params.clone();
        for (i, input) in n.inputs().iter().enumerate() {
            env.insert(input.clone(), point.inputs[i]);
        }
        // Node motion: a Mass's flanges move with it (PartialRigid, L = 0); Fixed: s = s0 = 0;
        // Position with exact = true: s = s_ref.
        let mut motion: HashMap<String, (f64, f64)> = HashMap::new();
        for (d, dof) in model.dofs.iter().enumerate() {
            let body = &model.bodies[dof.body].name;
            let (s, v) = (point.x[2 * d], point.x[2 * d + 1]);
            env.insert(format!("{body}.s"), s);
            env.insert(format!("{body}.v"), v);
            env.insert(format!("{body}.a"), point.derivative[2 * d + 1]);
            for flange in ["flange_a", "flange_b"] {
                motion.insert(root(&mut parent, &format!("{body}.{flange}")), (s, v));
            }
        }
        for (class, instance, _) in &m.components {
            if class.ends_with("Components.Fixed") {
                motion.insert(root(&mut parent, &format!("{instance}.flange")), (0.0, 0.0));
            }
            if class.ends_with("Sources.Position") {
                let (input, _) = m
                    .connects
                    .iter()
                    .find(|(_, b)| *b == format!("{instance}.s_ref"))
                    .expect("the source is driven");
                // Velocity unused here: no damper ends on a road in these models.
                motion.insert(
                    root(&mut parent, &format!("{instance}.flange")),
                    (env[input.as_str()], f64::NAN),
                );
            }
        }
        // Cut forces into each component's flanges; a node's forces sum to zero, so a mass is pushed by
        // minus the sum of the others' flange forces at its node.
        let mut pushed: HashMap<String, f64> = HashMap::new();
        let mut add = |node: String, f: f64| *pushed.entry(node).or_default() -= f;
        for (class, instance, _) in &m.components {
            let node = |parent: &mut HashMap<String, String>, flange: &str| {
                root(parent, &format!("{instance}.{flange}"))
            };
            let (na, nb) = (node(&mut parent, "flange_a"), node(&mut parent, "flange_b"));
            let f = if class.ends_with("Components.Spring") {
                // Spring.mo: f = c*(s_rel - s_rel0); PartialCompliant: s_rel = flange_b.s - flange_a.s,
                // flange_b.f = f, flange_a.f = -f.
                let c = params[&modifier(instance, "c").expect("c = ...")];
                assert_eq!(modifier(instance, "s_rel0").as_deref(), Some("0"));
                let f = c * (motion[&nb].0 - motion[&na].0);
                env.insert(format!("{instance}.f"), f);
                Some((-f, f))
            } else if class.ends_with("Components.Damper") {
                // Damper.mo: f = d*v_rel, v_rel = der(s_rel); flange_b.f = f, flange_a.f = -f.
                let d = params[&modifier(instance, "d").expect("d = ...")];
                let f = d * (motion[&nb].1 - motion[&na].1);
                env.insert(format!("{instance}.f"), f);
                Some((-f, f))
            } else if class.ends_with("Sources.Force2") {
                // Force2.mo: flange_a.f = f; flange_b.f = -f.
                let (input, _) = m
                    .connects
                    .iter()
                    .find(|(_, b)| *b == format!("{instance}.f"))
                    .expect("the force is driven");
                let f = env[input.as_str()];
                Some((f, -f))
            } else {
                None
            };
            if let Some((fa, fb)) = f {
                add(na, fa);
                add(nb, fb);
            }
        }
        // Mass.mo: m*a = flange_a.f + flange_b.f.
        for (d, dof) in model.dofs.iter().enumerate() {
            let body = &model.bodies[dof.body];
            let mass = params[&model.parameters[body.mass].name];
            let force: f64 = ["flange_a", "flange_b"]
                .iter()
                .map(|f| root(&mut parent, &format!("{}.{f}", body.name)))
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .map(|node| pushed.get(&node).copied().unwrap_or(0.0))
                .sum();
            let expected = point.derivative[2 * d + 1];
            assert_close(
                &format!("{name}: acceleration of {}", body.name),
                force / mass,
                expected,
                expected.abs(),
            );
        }
        check_outputs(name, n, m, &env, &point);
    }
}

/// Each output's equation, found by the output's declared Modelica name (in `qov ss` order), evaluated.
fn check_outputs(
    name: &str,
    n: &qov::NumericSystem,
    m: &Modelica,
    env: &HashMap<String, f64>,
    point: &Point,
) {
    let declared = m.declared("Modelica.Blocks.Interfaces.RealOutput");
    assert_eq!(declared.len(), n.outputs.len(), "{name}: outputs");
    let scale = point.outputs.iter().fold(0.0_f64, |s, y| s.max(y.abs()));
    for ((o, modelica), expected) in n.outputs.iter().zip(&declared).zip(&point.outputs) {
        let Some((_, rhs)) = m.equations.iter().find(|(lhs, _)| lhs == modelica) else {
            // In the equation-based form the DOFs' displacements are the states themselves.
            assert!(
                m.connects.is_empty() && n.states.contains(o),
                "{name}: no equation for output {o}"
            );
            continue;
        };
        let got = Expression::evaluate(rhs, env);
        assert_close(
            &format!("{name}: output {o}"),
            got,
            *expected,
            scale.max(1.0) * 1e-3,
        );
    }
}

/// Rigid-body models: Newton's equations. The check evaluates every equation at random states with
/// qov's x' and y and wants zero residuals.
fn check_equations(name: &str, model: &qov::Model, n: &qov::NumericSystem, m: &Modelica) {
    let dofs = model.dof_count();
    let others = model.outputs.len() - dofs;
    // Balanced: one equation per unknown (each DOF and its velocity, and the other outputs).
    assert_eq!(m.equations.len(), 2 * dofs + others, "{name}: equations");
    assert!(m.connects.is_empty(), "{name}: no components to connect");
    // Modelica names by declaration order (they differ from qov's where a name would clash).
    let inputs = m.declared("Modelica.Blocks.Interfaces.RealInput");
    let outputs = m.declared("Modelica.Blocks.Interfaces.RealOutput");
    let velocities: Vec<String> = m
        .components
        .iter()
        .filter(|(c, _, _)| c == "SI.Velocity" || c == "SI.AngularVelocity")
        .map(|(_, i, _)| i.clone())
        .collect();
    assert_eq!(velocities.len(), dofs, "{name}: one velocity per DOF");
    let positions = &outputs[..dofs];
    let mut seed = 0xfeed_u64;
    for _ in 0..3 {
        let point = random_point(n, &mut seed);
        let mut env: HashMap<String, f64> = model
            .parameters
            .iter()
            .zip(&m.parameters)
            .map(|(p, (_, modelica, _))| (modelica.clone(), p.value))
            .collect();
        for (i, input) in inputs.iter().enumerate() {
            env.insert(input.clone(), point.inputs[i]);
        }
        let roads = &inputs[n.controls.len()..];
        for (road, rate) in roads.iter().zip(&point.road_rates) {
            env.insert(format!("der({road})"), *rate);
        }
        for d in 0..dofs {
            let (q, v) = (&positions[d], &velocities[d]);
            env.insert(q.clone(), point.x[2 * d]);
            env.insert(format!("der({q})"), point.derivative[2 * d]);
            env.insert(v.clone(), point.x[2 * d + 1]);
            env.insert(format!("der({v})"), point.derivative[2 * d + 1]);
        }
        for (o, y) in outputs.iter().zip(&point.outputs) {
            env.entry(o.clone()).or_insert(*y);
        }
        for (d, dof) in model.dofs.iter().enumerate() {
            let (q, v) = (&positions[d], &velocities[d]);
            assert!(
                m.equations
                    .iter()
                    .any(|(l, r)| *l == format!("der({q})") && r == v),
                "{name}: der({q}) = {v}"
            );
            // Newton's equation of this DOF: M's row has its diagonal term, so the left side names
            // der(v); with inerters other rows may too, so every such equation must hold.
            let mut found = false;
            for (lhs, rhs) in m
                .equations
                .iter()
                .filter(|(l, _)| l.contains(&format!("der({v})")) && !l.starts_with("der("))
            {
                found = true;
                let (l, r) = (
                    Expression::evaluate(lhs, &env),
                    Expression::evaluate(rhs, &env),
                );
                let inertia = env[&m.parameters[dof.inertia].1];
                let scale = inertia * point.derivative[2 * d + 1].abs();
                assert_close(
                    &format!("{name}: Newton's equation `{lhs} = ...`"),
                    l,
                    r,
                    scale,
                );
            }
            assert!(found, "{name}: no Newton equation for {}", dof.name);
        }
        check_outputs(name, n, m, &env, &point);
    }
}

#[test]
fn modelica_models_are_complete_and_agree_with_the_state_space() {
    for name in builtin_names() {
        let text = ok(&["export", name, "--to", "modelica"]);
        assert_balanced(&text);
        let m = parse_modelica(&text);
        let (model, _, n) = numeric(name);
        assert_eq!(m.class, model.name);
        check_parameters(&model, &m);
        // Inputs and outputs, by name, in `qov ss` order.
        assert_eq!(
            m.declared("Modelica.Blocks.Interfaces.RealInput"),
            n.inputs()
        );
        assert_eq!(
            m.declared("Modelica.Blocks.Interfaces.RealOutput"),
            n.outputs
        );
        let point_masses = model
            .dofs
            .iter()
            .all(|d| d.kind == qov::core::model::DofKind::Heave);
        if point_masses {
            assert!(text.contains("Built from Modelica.Mechanics.Translational components"));
            check_network(name, &model, &n, &m);
        } else {
            assert!(text.contains("// An equation-based model, not a network of components:"));
            check_equations(name, &model, &n, &m);
        }
    }
}

#[test]
fn the_modelica_actuator_follows_qovs_sign_convention() {
    let text = ok(&["export", "quarter-7dof", "--to", "modelica"]);
    // -fd on the chassis (upper end, flange_a of Force2), +fd on the wheel (lower end, flange_b).
    assert!(text.contains("connect(force_fd.flange_a, chassis.flange_a);"));
    assert!(text.contains("connect(force_fd.flange_b, wheel.flange_a);"));
    assert!(text.contains("connect(fd, force_fd.f);"));
    assert!(text.contains("Sources.Force2 sets flange_a.f = f and flange_b.f = -f"));
}

// ---- Snapshots ---------------------------------------------------------------------------------------

fn snapshot_text(to: &str) -> String {
    ok(&["export", "quarter-2dof", "--to", to]).replace(env!("CARGO_PKG_VERSION"), "[version]")
}

#[test]
fn snapshot_octave() {
    insta::assert_snapshot!("quarter_2dof_octave", snapshot_text("octave"));
}

#[test]
fn snapshot_python() {
    insta::assert_snapshot!("quarter_2dof_python", snapshot_text("python"));
}

#[test]
fn snapshot_json() {
    insta::assert_snapshot!("quarter_2dof_json", snapshot_text("json"));
}

#[test]
fn snapshot_latex() {
    insta::assert_snapshot!("quarter_2dof_latex", snapshot_text("latex"));
}

#[test]
fn snapshot_modelica() {
    insta::assert_snapshot!("quarter_2dof_modelica", snapshot_text("modelica"));
}

#[test]
fn snapshot_modelica_half_car() {
    insta::assert_snapshot!(
        "half_car_modelica",
        ok(&["export", "half-car", "--to", "modelica"])
            .replace(env!("CARGO_PKG_VERSION"), "[version]")
    );
}

// ---- Files and bad input -----------------------------------------------------------------------------

#[test]
fn out_writes_the_file_whole_and_leaves_nothing_else() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("model.m");
    let shown = path.display().to_string();
    let said = ok(&["export", "quarter-3dof", "--to", "octave", "--out", &shown]);
    assert!(said.contains(&shown), "{said}");
    let written = std::fs::read_to_string(&path).expect("the file is there");
    assert_eq!(written, ok(&["export", "quarter-3dof", "--to", "octave"]));
    // Overwritten whole on a second run; no temporary file is left beside it.
    ok(&["export", "quarter-2dof", "--to", "octave", "--out", &shown]);
    assert_eq!(
        std::fs::read_to_string(&path).expect("the file is there"),
        ok(&["export", "quarter-2dof", "--to", "octave"])
    );
    let entries: Vec<String> = std::fs::read_dir(dir.path())
        .expect("the folder lists")
        .map(|e| {
            e.expect("an entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    assert_eq!(entries, ["model.m"]);
}

#[test]
fn a_failed_export_leaves_an_existing_file_alone() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("model.py");
    // A previous export (a file of the user's is not replaced at all: see the output tests).
    let previous = ok(&["export", "quarter-3dof", "--to", "python"]);
    std::fs::write(&path, &previous).expect("written");
    let shown = path.display().to_string();
    let err = fails(&[
        "export",
        "quarter-2dof",
        "--to",
        "python",
        "--out",
        &shown,
        "--set",
        "ksp=-1",
    ]);
    assert!(err.contains("ksp"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&path).expect("still there"),
        previous
    );
    let entries = std::fs::read_dir(dir.path())
        .expect("the folder lists")
        .count();
    assert_eq!(entries, 1, "no temporary file is left");
}

#[test]
fn bad_input_is_a_clear_error() {
    // An unknown format: clap's usage error, exit 2, listing the formats.
    let o = qov(&["export", "quarter-2dof", "--to", "matlab"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("invalid value 'matlab'"), "{err}");
    assert!(
        err.contains("octave, python, json, latex, modelica"),
        "{err}"
    );
    // --to is required.
    assert_eq!(qov(&["export", "quarter-2dof"]).status.code(), Some(2));

    let err = fails(&["export", "quarter-9dof", "--to", "octave"]);
    assert!(err.contains("unknown model `quarter-9dof`"), "{err}");
    assert!(err.contains("built-in models: quarter-2dof"), "{err}");

    let err = fails(&["export", "quarter-2dof", "--to", "octave", "--set", "kk=1"]);
    assert!(err.contains("unknown parameter `kk`"), "{err}");
}

#[test]
fn an_unwritable_out_is_an_error_before_any_work() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    // A missing folder is created; one that cannot be (a file is in its place) is the error.
    let blocker = dir.path().join("no");
    std::fs::write(&blocker, "").expect("written");
    let missing = dir.path().join("no/such/folder/model.m");
    let shown = missing.display().to_string();
    // The model is unknown too: the path is checked first, so that is the error reported.
    let err = fails(&["export", "no-such-model", "--to", "octave", "--out", &shown]);
    assert!(err.contains(&format!("cannot write `{shown}`")), "{err}");
    assert!(!err.contains("unknown model"), "{err}");

    let folder = dir.path().display().to_string();
    let err = fails(&["export", "quarter-2dof", "--to", "octave", "--out", &folder]);
    assert!(err.contains("it is a folder"), "{err}");

    // A file in the way of a folder.
    let file = dir.path().join("plain");
    std::fs::write(&file, "").expect("written");
    let under = file.join("model.m").display().to_string();
    let err = fails(&[
        "export",
        "quarter-2dof",
        "--to",
        "modelica",
        "--out",
        &under,
    ]);
    assert!(err.contains("cannot write"), "{err}");
    assert!(!Path::new(&under).exists());
}

// ---- A model that tests the corners -------------------------------------------------------------------

/// Names that clash in Modelica's one namespace (keywords, a body named like its DOF, an element like
/// its parameter), an inerter (so the Modelica form is equations) and tyre damping (so the road velocity
/// is an input of the scripts, after the roads).
const CORNERS: &str = r#"
model time "corner cases: clashing names, an inerter, tyre damping"
param end = 300    kg     "body mass, named like a Modelica keyword"
param mu  = 40     kg
param k   = 20000  N/m
param c   = 1500   N*s/m
param b   = 30     kg     "inerter"
param kt  = 180000 N/m
param ct  = 200    N*s/m  "tyre damping: the road's velocity enters"
mass body dof = body mass = end  "a body named like its DOF"
mass der  dof = zu   mass = mu   "a body named like a Modelica operator"
road zr
spring k  body -- der
damper c  body -- der
inerter b body -- der
spring kt der -- zr
damper ct der -- zr
actuator fd body -- der
output initial = deflection(body, der)
output k_force = force(k)
output tyre    = force(ct)
output acceleration_of_body = acceleration(body)
"#;

#[test]
fn clashing_names_inerters_and_tyre_damping_export_everywhere() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let file = dir.path().join("corners.qov");
    std::fs::write(&file, CORNERS).expect("written");
    let file = file.display().to_string();
    let model = qov::load(&file, CORNERS).unwrap_or_else(|d| panic!("{}", d.render()));
    let system = qov::assemble(&model).expect("assembles");
    let n = qov::NumericSystem::new(&system, &qov::ParameterSet::defaults(&model));
    assert!(system.uses_road_rate());

    // Scripts: B = [Bu Bw Bw_rate], D = [Du Dw Dw_rate], the road velocity named after the road.
    let mut scripts = Vec::new();
    for (to, extension) in [("octave", "m"), ("python", "py")] {
        let path = dir.path().join(format!("corners.{extension}"));
        let shown = path.display().to_string();
        ok(&["export", &file, "--to", to, "--out", &shown]);
        let script = std::fs::read_to_string(&path).expect("written");
        assert!(
            script.contains("zr_dot"),
            "{to}: the road velocity is an input"
        );
        assert!(script.contains("B = [Bu Bw Bw_rate]"), "{to}");
        scripts.push((to, vec![("corners".to_string(), shown)]));
    }
    let b = {
        let mut b = DMatrix::zeros(n.states.len(), 3);
        b.columns_mut(0, 2).copy_from(&n.b());
        b.columns_mut(2, 1).copy_from(&n.bw_rate);
        b
    };
    let d = {
        let mut d = DMatrix::zeros(n.outputs.len(), 3);
        d.columns_mut(0, 2).copy_from(&n.d());
        d.columns_mut(2, 1).copy_from(&n.dw_rate);
        d
    };
    let ours: Vec<Complex<f64>> = n.a.clone().complex_eigenvalues().iter().copied().collect();
    const TEST: &str =
        "clashing_names_inerters_and_tyre_damping_export_everywhere (its Octave or Python part)";
    for (tool, list) in scripts {
        let printed = if tool == "octave" {
            if !octave_available(TEST) {
                continue;
            }
            run_octave(&list, dir.path())
        } else {
            if !python_control_available(TEST) {
                continue;
            }
            run_python(&list, dir.path())
        };
        let got = &printed["corners"];
        let eig = eigenvalue_difference(tool, &ours, &got.eigenvalues);
        assert!(eig <= EIGENVALUE_TOLERANCE, "{tool}: eigenvalues {eig:e}");
        for (name, m) in [("A", &n.a), ("B", &b), ("C", &n.c), ("D", &d)] {
            assert_eq!(
                matrix_difference(&format!("{tool} {name}"), m, &got.matrices[name]),
                0.0,
                "{tool}: {name}"
            );
        }
    }

    // Modelica: equations (inerter), every name a legal, distinct identifier, and the equations hold.
    let text = ok(&["export", &file, "--to", "modelica"]);
    assert_balanced(&text);
    assert!(text.contains("it has inerters"), "{text}");
    let m = parse_modelica(&text);
    assert_eq!(m.class, "time_model");
    let params: Vec<&str> = m.parameters.iter().map(|(_, n, _)| n.as_str()).collect();
    assert_eq!(params, ["end_1", "mu", "k", "c", "b", "kt", "ct"]);
    let mut all: Vec<&str> = params.clone();
    all.extend(m.components.iter().map(|(_, i, _)| i.as_str()));
    let unique: std::collections::HashSet<&str> = all.iter().copied().collect();
    assert_eq!(unique.len(), all.len(), "distinct names: {all:?}");
    for name in &all {
        assert!(
            !["end", "der", "time", "initial", "model"].contains(name),
            "`{name}` is reserved in Modelica"
        );
    }
    check_parameters(&model, &m);
    check_equations("corners", &model, &n, &m);
}

#[test]
fn an_out_of_a_dash_prints_the_export() {
    // `--out -` is stdout, as for `qov sweep`: the same text as without --out, and no file named `-`.
    let dir = tempfile::tempdir().expect("a temporary folder");
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_qov"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .expect("qov runs");
        assert!(out.status.success(), "{}", text(&out.stderr));
        text(&out.stdout)
    };
    let plain = run(&["export", "quarter-2dof", "--to", "json"]);
    let dashed = run(&["export", "quarter-2dof", "--to", "json", "--out", "-"]);
    assert!(plain.contains("\"A\""), "{plain}");
    assert_eq!(dashed, plain);
    assert!(!dir.path().join("-").exists());
}
