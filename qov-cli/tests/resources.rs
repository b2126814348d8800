//! Resource limits on the command line: inputs that would overflow the stack, expand without bound or
//! allocate without bound end in a clear error (exit 1) in bounded time, and error output is capped.

mod common;

use std::io::Read;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `qov args` with extra environment variables, killing it after `limit`; returns the output and
/// the wall time.
fn qov_within(limit: Duration, env: &[(&str, &str)], args: &[&str]) -> (Output, Duration) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .env_remove("QOV_MAX_MEMORY")
        .env_remove("QOV_MAX_ERRORS")
        .envs(env.iter().copied())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the qov binary runs");
    // Read both pipes on threads so that a large output cannot block the child.
    let mut out = child.stdout.take().expect("stdout");
    let mut err = child.stderr.take().expect("stderr");
    let out = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = out.read_to_end(&mut v);
        v
    });
    let err = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = err.read_to_end(&mut v);
        v
    });
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for qov") {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("qov {args:?} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = start.elapsed();
    let output = Output {
        status,
        stdout: out.join().expect("stdout read"),
        stderr: err.join().expect("stderr read"),
    };
    (output, took)
}

/// Expects exit 1 with an `error:` on stderr, nothing on stdout, no panic or abort, within `limit`;
/// returns stderr.
fn refused(limit: Duration, env: &[(&str, &str)], args: &[&str]) -> String {
    let (o, _) = qov_within(limit, env, args);
    let err = String::from_utf8(o.stderr).expect("stderr is UTF-8");
    assert_eq!(o.status.code(), Some(1), "qov {args:?}; stderr:\n{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("overflow"),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "qov {args:?} wrote to stdout");
    err
}

const SECONDS_20: Duration = Duration::from_secs(20);

/// The built-in quarter car with a rigid body, so that `point ... x = EXPR` and `road ... delay = EXPR`
/// take expressions: `x` on line 12 and `delay` on line 14.
fn model(x: &str, delay: &str) -> String {
    format!(
        "model lever\n\
         param mb = 650 kg\nparam iy = 1100 kg*m^2\nparam a = 1.2 m\nparam k = 20000 N/m\n\
         param mu = 40 kg\nparam kt = 180000 N/m\nparam t = 0.1 s\n\
         param p0 = 0.1 1\nparam p1 = 0.1 1\n\
         rigid body heave = zb mass = mb pitch = th pitch_inertia = iy\n\
         point front on body x = {x}\n\
         mass wf dof = zf mass = mu\n\
         road rf delay = {delay}\n\
         spring kf = k front -- wf\nspring ktf = kt wf -- rf\n"
    )
}

fn write(dir: &Path, name: &str, text: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write a model file");
    path.display().to_string()
}

#[test]
fn deep_nesting_and_long_expressions_are_spanned_errors() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let cases = [
        (
            "parens.qov",
            model(&format!("{}a{}", "(".repeat(7_300), ")".repeat(7_300)), "t"),
            ":12:",
            "expression nested too deeply: more than 256 levels",
        ),
        (
            "delay.qov",
            model(
                "a",
                &format!("{}t{}", "(".repeat(50_000), ")".repeat(50_000)),
            ),
            ":14:",
            "expression nested too deeply",
        ),
        (
            "minus.qov",
            model(&format!("{}a", "- ".repeat(100_000)), "t"),
            ":12:",
            "expression nested too deeply",
        ),
        (
            "sum.qov",
            model(&vec!["a"; 15_000].join(" + "), "t"),
            ":12:",
            "expression too long: more than 1024 numbers and parameters",
        ),
    ];
    for (name, text, place, message) in cases {
        let path = write(dir.path(), name, text.as_bytes());
        let err = refused(SECONDS_20, &[], &["check", &path]);
        assert!(err.contains(message), "{name}: {err}");
        assert!(err.contains(&format!("{name}{place}")), "{name}: {err}");
        assert!(
            err.contains("^") && err.contains("= hint: "),
            "{name}: {err}"
        );
        assert!(
            err.ends_with(&format!("1 error in {path}\n")),
            "{name}: {err}"
        );
    }
}

#[test]
fn an_expanding_lever_arm_is_refused_in_well_under_a_second() {
    // a*(p0+...+p7)^4: (p0+...+p7)^3 has C(10, 3) = 120 distinct monomials, past the limit of 64.
    let dir = tempfile::tempdir().expect("a temporary folder");
    let text = "model m\nparam a = 1 m\nparam mb = 650 kg\nparam iy = 1100 kg*m^2\nparam k = 1 N/m\n\
        param p0 = 1 1\nparam p1 = 1 1\nparam p2 = 1 1\nparam p3 = 1 1\nparam p4 = 1 1\nparam p5 = 1 1\n\
        param p6 = 1 1\nparam p7 = 1 1\n\
        rigid body heave = zb mass = mb pitch = th pitch_inertia = iy\n\
        point front on body x = a*(p0+p1+p2+p3+p4+p5+p6+p7)*(p0+p1+p2+p3+p4+p5+p6+p7)*(p0+p1+p2+p3+p4+p5+p6+p7)*(p0+p1+p2+p3+p4+p5+p6+p7)\n\
        spring k front -- ground\n";
    let path = write(dir.path(), "expand.qov", text.as_bytes());
    let (o, took) = qov_within(SECONDS_20, &[], &["check", &path]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("lever arm too large: it expands to 120 terms, more than the limit of 64"),
        "{err}"
    );
    assert!(err.contains("expand.qov:15:25"), "{err}");
    // The debug binary, process start included.
    assert!(took < Duration::from_secs(1), "took {took:?}");
}

#[test]
fn a_simulation_too_large_to_record_is_refused_before_it_allocates() {
    // Only a recorded run is held to the limit: `--timing` records the whole run to time it.
    let err = refused(
        SECONDS_20,
        &[],
        &["sim", "quarter-2dof", "--duration", "10000", "--timing"],
    );
    assert!(
        err.contains(
            "recording 100000002 samples of 17 values each needs 12.7 GiB, more than the limit of 2.0 GiB"
        ),
        "{err}"
    );
    assert!(err.contains("QOV_MAX_MEMORY=8GiB"), "{err}");
    // The limit moves with the variable: 10002 samples of 17 values are 1.3 MiB.
    let err = refused(
        SECONDS_20,
        &[("QOV_MAX_MEMORY", "1MiB")],
        &["sim", "quarter-2dof", "--duration", "1", "--timing"],
    );
    assert!(
        err.contains("needs 1.3 MiB, more than the limit of 1.0 MiB"),
        "{err}"
    );
    let (o, _) = qov_within(
        SECONDS_20,
        &[("QOV_MAX_MEMORY", "2MiB")],
        &["sim", "quarter-2dof", "--duration", "1", "--timing"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = refused(
        SECONDS_20,
        &[("QOV_MAX_MEMORY", "lots")],
        &["sim", "quarter-2dof", "--duration", "1", "--timing"],
    );
    assert!(err.contains("QOV_MAX_MEMORY=`lots` is not a size"), "{err}");
}

#[test]
fn too_many_frequencies_are_refused_before_the_grid_is_made() {
    let err = refused(
        SECONDS_20,
        &[],
        &["freq", "quarter-2dof", "--points", "1000000000"],
    );
    assert!(
        err.contains("1000000000 frequencies is more than the limit of 100000"),
        "{err}"
    );
    assert!(err.contains("--points"), "{err}");
    let err = refused(
        SECONDS_20,
        &[],
        &[
            "freq",
            "quarter-2dof",
            "--points",
            "20000",
            "--controller",
            "skyhook",
        ],
    );
    assert!(
        err.contains("20000 frequencies is more than its limit of 10000"),
        "{err}"
    );
}

#[test]
fn error_output_is_capped_at_50_diagnostics() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = write(dir.path(), "many.qov", "$\n".repeat(120).as_bytes());
    let err = refused(SECONDS_20, &[], &["check", &path]);
    assert_eq!(
        err.matches("error: unexpected character").count(),
        50,
        "{err}"
    );
    assert!(err.contains("many.qov:50:1") && !err.contains("many.qov:51:1"));
    assert!(
        err.contains("... and 70 more errors (the first 50 are shown)"),
        "{err}"
    );
    assert!(err.contains("120 errors in"), "{err}");
    assert!(err.contains("(set QOV_MAX_ERRORS to print more)"), "{err}");
    let all = refused(SECONDS_20, &[("QOV_MAX_ERRORS", "500")], &["check", &path]);
    assert_eq!(all.matches("error: unexpected character").count(), 120);
    let bad = refused(SECONDS_20, &[("QOV_MAX_ERRORS", "all")], &["check", &path]);
    assert!(bad.contains("QOV_MAX_ERRORS=`all` is not a count"), "{bad}");
    // A 3 MB file of bad lines: reading stops after 1000 errors, and stderr stays small.
    let path = write(dir.path(), "huge.qov", "$\n".repeat(1_500_000).as_bytes());
    let err = refused(Duration::from_secs(60), &[], &["check", &path]);
    assert!(err.len() < 20_000, "{} bytes of stderr", err.len());
    assert!(
        err.contains("1001 errors in"),
        "{}",
        &err[err.len() - 300..]
    );
    // A 5 MB file is refused whole, in one error.
    let path = write(dir.path(), "five.qov", "$\n".repeat(2_500_000).as_bytes());
    let err = refused(Duration::from_secs(60), &[], &["check", &path]);
    assert!(
        err.starts_with("error: model text too large: 5000000 bytes, more than the limit of 4 MiB"),
        "{err}"
    );
    assert!(err.len() < 1_000, "{err}");
}

#[test]
fn a_byte_order_mark_is_accepted_and_a_nul_is_named() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let text = std::fs::read(common::model_file("quarter-2dof")).expect("the built-in model");
    let mut with_bom = b"\xef\xbb\xbf".to_vec();
    with_bom.extend_from_slice(&text);
    let path = write(dir.path(), "bom.qov", &with_bom);
    let out = common::ok(&["check", &path]);
    assert!(out.starts_with("ok: quarter_2dof"), "{out}");
    // The columns of line 1 do not count the mark.
    let path = write(dir.path(), "bom-bad.qov", b"\xef\xbb\xbfmodel $\n");
    let err = refused(SECONDS_20, &[], &["check", &path]);
    assert!(err.contains("bom-bad.qov:1:7"), "{err}");
    let path = write(dir.path(), "nul.qov", b"model a\0b\n");
    let (o, _) = qov_within(SECONDS_20, &[], &["check", &path]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!o.stderr.contains(&0), "a raw NUL on stderr");
    let err = String::from_utf8(o.stderr).expect("UTF-8");
    assert!(
        err.starts_with("error: unexpected character U+0000 (an invisible character)\n"),
        "{err}"
    );
    assert!(err.contains("nul.qov:1:8"), "{err}");
}
