//! `qov report` into a temporary folder: every figure, CSV and the index exist, and the CSV numbers agree
//! with the library's own results computed here independently of the report code.

use qov::core::freq::frequency::{LinearResponse, Spacing, grid};
use qov::core::freq::modal;
use std::path::Path;
use std::process::Command;

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn report_writes_every_figure_and_its_numbers_agree_with_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let run = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(["report", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("zsp bump peak"), "{stdout}");

    // Every figure has its SVG, PNG and CSV, and the index shows it.
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    let mut figures = 0;
    for entry in std::fs::read_dir(&out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "svg") {
            figures += 1;
            let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
            assert!(out.join(format!("{stem}.png")).is_file(), "{stem}.png");
            assert!(out.join(format!("{stem}.csv")).is_file(), "{stem}.csv");
            assert!(
                index.contains(&format!("src=\"{stem}.svg\"")),
                "index.html lacks {stem}"
            );
            let svg = std::fs::read_to_string(&path).unwrap();
            assert!(
                svg.contains("[s]") || svg.contains("[Hz]"),
                "{stem}: no axis label with a unit"
            );
        }
    }
    // 7 DOFs x (displacement, acceleration), the gain study, 3 comparisons, 7 + 2 transmissibilities.
    assert!(figures >= 14 + 1 + 3 + 9, "only {figures} figures");
    for table in ["bump_metrics", "gain_study_metrics", "modes", "iso2631"] {
        assert!(out.join(format!("{table}.csv")).is_file(), "{table}.csv");
    }
    // No staging folder left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");

    let b = qov::builtin("quarter-7dof").unwrap();
    let model = qov::load(b.file, b.text).unwrap();
    let system = qov::assemble(&model).unwrap();
    let params = qov::ParameterSet::defaults(&model);
    let numeric = qov::NumericSystem::new(&system, &params);

    // The modes table equals the modal analysis.
    let (_, rows) = read_csv(&out.join("modes.csv"));
    let modes = modal::analyse(&numeric).unwrap();
    assert_eq!(rows.len(), modes.modes.len());
    for (row, mode) in rows.iter().zip(&modes.modes) {
        let f: f64 = row[0].parse().unwrap();
        assert!(
            (f - mode.frequency_hz).abs() < 1e-3,
            "{f} vs {}",
            mode.frequency_hz
        );
        assert_eq!(row[3], mode.dominant);
    }

    // The transmissibility CSV equals the linear response at its frequencies (printed in full precision).
    let (header, rows) = read_csv(&out.join("transmissibility_zsp.csv"));
    assert_eq!(header, ["frequency_hz", "zsp_passive"]);
    let frequencies = grid(0.1, 20.0, 400, Spacing::Log).unwrap();
    assert_eq!(rows.len(), frequencies.len());
    let response = LinearResponse::new(&numeric).unwrap();
    let fr = response
        .sweep(response.input("zr").unwrap(), &frequencies)
        .unwrap();
    for (row, expected) in rows.iter().zip(fr.output("zsp").unwrap()) {
        let got: f64 = row[1].parse().unwrap();
        assert!(
            (got - expected.norm()).abs() <= 1e-12 * expected.norm(),
            "{got} vs {}",
            expected.norm()
        );
    }

    // The bump CSV's passive chassis curve agrees with `qov sim` run separately.
    let sim = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args([
            "sim",
            "quarter-7dof",
            "--road",
            "bump",
            "--controller",
            "passive",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
    let peak = json["metrics"]["zsp"]["peak"].as_f64().unwrap() * 1e3;
    let (header, rows) = read_csv(&out.join("bump_zsp_displacement.csv"));
    let col = header.iter().position(|h| h == "zsp_passive_mm").unwrap();
    let csv_peak = rows
        .iter()
        .map(|r| r[col].parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max);
    // The CSV holds every 10th sample (dt = 1e-4 s): its peak is within 1e-4 relative of the full one.
    assert!(
        (csv_peak - peak).abs() <= 1e-4 * peak,
        "csv {csv_peak} mm vs sim {peak} mm"
    );
}

#[test]
fn report_into_an_unwritable_place_fails_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(["report", "--out"])
        .arg(file.join("report"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("cannot"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}
