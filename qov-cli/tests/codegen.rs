//! `qov codegen quarter-2dof` prints exactly the generated code, snapshotted for review.

use std::process::Command;

#[test]
fn codegen_of_quarter_2dof() {
    let out = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(["codegen", "quarter-2dof"])
        .output()
        .expect("qov runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let code = String::from_utf8(out.stdout).expect("utf-8");
    // It is real Rust.
    syn::parse_file(&code).expect("the printed code parses as a Rust file");
    insta::assert_snapshot!(code);
}

#[test]
fn codegen_of_a_bad_model_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.qov");
    std::fs::write(&path, "param m = 1 kg\nmass a dof = z mass = m\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_qov"))
        .arg("codegen")
        .arg(&path)
        .output()
        .expect("qov runs");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("connected to nothing"), "{err}");
    assert!(out.stdout.is_empty());
}
