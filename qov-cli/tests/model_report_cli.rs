//! `qov report MODEL`: the report of a model file in its own names, its flags, and the refusals.

use std::process::Command;

/// The seat model (tests/models/cab-seat.qov) with its travel limit and comfort point declared.
fn seat() -> String {
    format!(
        "{}role travel seat_travel limit = 40 mm\nrole comfort head\n",
        include_str!("../../tests/models/cab-seat.qov")
    )
}

fn qov(dir: &std::path::Path, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_qov"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_model_files_report_is_written_in_its_own_names() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("seat.qov"), seat()).unwrap();
    let (ok, stdout, stderr) = qov(
        dir.path(),
        &[
            "report",
            "seat.qov",
            "--out",
            "rep",
            "--duration",
            "1",
            "--dt",
            "1e-3",
            "--set",
            "k_neck=100000",
            "--controller",
            "skyhook",
            "--csky",
            "800",
            "--gain-study",
            "400,800",
        ],
    );
    assert!(ok, "{stderr}");
    assert!(stdout.contains("qov report: cab_seat"), "{stdout}");
    assert!(stdout.contains("travel (passive)"), "{stdout}");
    assert!(stdout.contains("z_head a_w (passive)"), "{stdout}");
    assert!(!stdout.contains("zsp"), "{stdout}");
    let rep = dir.path().join("rep");
    for file in [
        "time_z_seat.svg",
        "time_z_torso.png",
        "time_z_head.csv",
        "time_seat_travel.csv",
        "transmissibility_z_head.csv",
        "criteria_travel.csv",
        "iso2631.csv",
        "gain_study.csv",
        "mode_shapes.csv",
        "index.html",
    ] {
        assert!(rep.join(file).exists(), "no {file}");
    }
    assert!(!rep.join("criteria_road_holding.csv").exists());
    let index = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(!index.contains("2/3/7") && !index.contains("7-DOF"));
    // The parameter set by --set is the one the report used and shows.
    assert!(index.contains("100000"), "the page shows k_neck = 100000");
    let gains = std::fs::read_to_string(rep.join("gain_study.csv")).unwrap();
    assert!(gains.starts_with("gain [Ns/m],z_head a_w [m/s^2],travel peak [mm],max force [N]\n"));
    assert_eq!(gains.lines().count(), 3, "{gains}");
}

#[test]
fn the_model_reports_flags_are_refused_where_they_cannot_apply() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("seat.qov"), seat()).unwrap();
    let (ok, _, stderr) = qov(dir.path(), &["report", "--road", "sine", "--out", "rep"]);
    assert!(
        !ok && stderr.contains("--road is a setting of a model's report"),
        "{stderr}"
    );
    let (ok, _, stderr) = qov(
        dir.path(),
        &["report", "seat.qov", "--gain-study", "1,2", "--out", "rep"],
    );
    assert!(
        !ok && stderr.contains("give one with --controller"),
        "{stderr}"
    );
    assert!(!dir.path().join("rep").exists());
}

#[test]
fn a_role_on_the_wrong_element_is_a_diagnostic_with_its_place() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("seat.qov"),
        format!("{}role tyre k_cush\n", seat()),
    )
    .unwrap();
    let (ok, _, stderr) = qov(dir.path(), &["report", "seat.qov", "--out", "rep"]);
    assert!(!ok, "{stderr}");
    assert!(
        stderr.contains("spring `k_cush` (torso -- seat) does not join a body to a road"),
        "{stderr}"
    );
    assert!(stderr.contains("seat.qov:25:11"), "{stderr}");
}
