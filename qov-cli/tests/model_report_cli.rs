//! `qov report MODEL`: the report of a model file in its own names, its flags, and the refusals.

use std::process::Command;

const SEAT: &str = "\
model cab_seat \"a seat on a cab floor, a torso on its cushion, a head on the neck\"
param m_seat  = 20     kg
param m_torso = 40     kg
param m_head  = 5      kg
param k_seat  = 30000  N/m
param c_seat  = 600    N*s/m
param k_cush  = 60000  N/m
param c_cush  = 900    N*s/m
param k_neck  = 120000 N/m
param c_neck  = 300    N*s/m
mass seat  dof = z_seat  mass = m_seat
mass torso dof = z_torso mass = m_torso
mass head  dof = z_head  mass = m_head
road floor \"cab floor\"
spring k_seat seat  -- floor
damper c_seat seat  -- floor
spring k_cush torso -- seat
damper c_cush torso -- seat
spring k_neck head  -- torso
damper c_neck head  -- torso
actuator fa seat -- floor \"active seat force\"
output seat_travel = deflection(seat, floor)
role travel seat_travel limit = 40 mm
role comfort head
";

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
    std::fs::write(dir.path().join("seat.qov"), SEAT).unwrap();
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
    std::fs::write(dir.path().join("seat.qov"), SEAT).unwrap();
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
        format!("{SEAT}role tyre k_cush\n"),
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
