//! `qov compare` as a user runs it: its three formats agree with each other and with `qov modes`, and
//! a wrong variant or option is an error naming the fix.

use serde_json::Value;
use std::process::{Command, Output, Stdio};

fn qov(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the qov binary runs")
}

/// Runs qov and expects success; returns stdout.
fn ok(args: &[&str]) -> String {
    let o = qov(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "qov {args:?} failed:\n{err}");
    String::from_utf8(o.stdout).expect("stdout is UTF-8")
}

/// Runs qov and expects exit code 1; returns stderr.
fn fails(args: &[&str]) -> String {
    let o = qov(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "qov {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(o.stdout.is_empty());
    err
}

const VARIANTS: [&str; 3] = ["quarter-2dof", "quarter-2dof:--set", "ksp=30000"];

#[test]
fn text_json_and_csv_show_the_same_rows() {
    let mut args = vec!["compare"];
    args.extend(VARIANTS);
    args.extend(["--points", "50"]);
    let text = ok(&args);
    for heading in [
        "variants:",
        "modes:",
        "time domain: bump",
        "transmissibility from zr over 0.1 to 50 Hz:",
        "random road: ISO 8608 class C at 20 m/s:",
    ] {
        assert!(text.contains(heading), "no `{heading}` in\n{text}");
    }
    assert!(text.contains("quarter-2dof ksp=30000"), "{text}");

    let json: Value =
        serde_json::from_str(&ok(&[&args[..], &["--format", "json"]].concat())).unwrap();
    assert_eq!(json["labels"][1], "quarter-2dof ksp=30000");
    let rows = json["rows"].as_array().unwrap();
    let csv = ok(&[&args[..], &["--format", "csv"]].concat());
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("section,quantity,unit,quarter-2dof,quarter-2dof ksp=30000")
    );
    let lines: Vec<&str> = lines.collect();
    assert_eq!(lines.len(), rows.len());
    for (line, row) in lines.iter().zip(rows) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[1], row["quantity"].as_str().unwrap());
        for (cell, value) in cells[3..].iter().zip(row["values"].as_array().unwrap()) {
            match value.as_f64() {
                // serde_json reads decimals to within one unit in the last place.
                Some(v) => assert!(
                    (cell.parse::<f64>().unwrap() - v).abs() <= 4.0 * f64::EPSILON * v.abs(),
                    "{line}: {v}"
                ),
                None => assert!(cell.is_empty(), "{line}"),
            }
        }
    }

    // The modes rows are `qov modes`' numbers, variant by variant.
    for (i, set) in [None, Some("ksp=30000")].into_iter().enumerate() {
        let mut modes_args = vec!["modes", "quarter-2dof", "--format", "json"];
        if let Some(s) = set {
            modes_args.extend(["--set", s]);
        }
        let modes: Value = serde_json::from_str(&ok(&modes_args)).unwrap();
        for (j, m) in modes["modes"].as_array().unwrap().iter().enumerate() {
            let quantity = format!("mode {} frequency", j + 1);
            let row = rows
                .iter()
                .find(|r| r["quantity"] == quantity.as_str())
                .unwrap();
            let ours = row["values"][i].as_f64().unwrap();
            let theirs = m["frequency_hz"].as_f64().unwrap();
            assert!(
                (ours - theirs).abs() <= 1e-12 * theirs,
                "{quantity}: {ours} vs {theirs}"
            );
        }
    }
}

#[test]
fn a_controller_compares_its_sine_sweep() {
    let json: Value = serde_json::from_str(&ok(&[
        "compare",
        "quarter-2dof",
        "quarter-3dof",
        "--controller",
        "skyhook:csky=4000",
        "--points",
        "4",
        "--from",
        "1",
        "--to",
        "8",
        "--format",
        "json",
    ]))
    .unwrap();
    assert_eq!(json["controller"], "skyhook:csky=4000");
    let force = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["quantity"] == "max actuator force")
        .unwrap();
    // A skyhook damper pushes: its largest force is not zero in either car.
    for v in force["values"].as_array().unwrap() {
        assert!(v.as_f64().unwrap() > 10.0, "{force}");
    }
}

#[test]
fn wrong_variants_and_options_name_the_fix() {
    let e = fails(&["compare", "quarter-2dof", "quarter-2dof:--set"]);
    assert!(e.contains("names no assignment"), "{e}");
    let e = fails(&["compare", "quarter-2dof", "quarter-2dof:--set", "nope=3"]);
    assert!(e.contains("nope"), "{e}");
    let e = fails(&["compare", "quarter-2dof", "quarter-9dof"]);
    assert!(e.contains("unknown model `quarter-9dof`"), "{e}");
    let e = fails(&["compare", "quarter-2dof", "--controller", "skyhok"]);
    assert!(e.contains("--controller skyhok"), "{e}");
    let e = fails(&["compare", "quarter-2dof", "--from", "10", "--to", "1"]);
    assert!(e.contains("--from/--to/--points"), "{e}");
    let e = fails(&["compare", "quarter-2dof", "--random-road", "bump"]);
    assert!(e.contains("--random-road bump"), "{e}");
    let e = fails(&["compare", "quarter-2dof", "--duration", "0.2"]);
    assert!(e.contains("0.2"), "{e}");
}

#[test]
fn out_writes_a_report_folder_of_the_same_numbers_and_refuses_a_foreign_one() {
    let dir = std::env::temp_dir().join(format!("qov-compare-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("cmp");
    let out_arg = out.to_str().unwrap();
    let mut args = vec!["compare"];
    args.extend(VARIANTS);
    args.extend(["--points", "40", "--duration", "2"]);
    let csv = ok(&[&args[..], &["--format", "csv", "--out", out_arg]].concat());
    // stdout is the CSV alone; the folder holds the overlaid figures, the tables and the page.
    assert!(csv.starts_with("section,quantity,unit,"), "{csv}");
    for name in [
        "index.html",
        "modes.csv",
        "time_domain.csv",
        "transmissibility.csv",
        "random_road.csv",
        "time_zsp.svg",
        "time_zsp.png",
        "transmissibility_zsp.svg",
        "transmissibility_zsp.png",
        "transmissibility_zsp.csv",
    ] {
        assert!(out.join(name).is_file(), "no {name} in {}", out.display());
    }
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("quarter-2dof ksp=30000"), "{page}");
    assert!(page.contains("href=\"transmissibility.csv\""), "{page}");
    // The page's modes table is the CSV's modes rows, cell for cell (4 significant digits).
    let table = std::fs::read_to_string(out.join("modes.csv")).unwrap();
    let stdout_modes: Vec<&str> = csv.lines().filter(|l| l.starts_with("modes,")).collect();
    let table_rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(table_rows.len(), stdout_modes.len(), "{table}");
    for (t, s) in table_rows.iter().zip(&stdout_modes) {
        let t: Vec<&str> = t.split(',').collect();
        let s: Vec<&str> = s.split(',').collect();
        assert_eq!(t[0], s[1]);
        for (shown, exact) in t[2..].iter().zip(&s[3..]) {
            let (shown, exact): (f64, f64) = (shown.parse().unwrap(), exact.parse().unwrap());
            assert!(
                (shown - exact).abs() <= 5e-4 * exact.abs(),
                "{t:?} vs {s:?}"
            );
        }
    }
    // A second run replaces the folder qov wrote; a folder of the user's is refused and kept.
    ok(&[&args[..], &["--out", out_arg]].concat());
    let theirs = dir.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("notes.txt"), "mine").unwrap();
    let e = fails(&[&args[..], &["--out", theirs.to_str().unwrap()]].concat());
    assert!(e.contains("--force"), "{e}");
    assert_eq!(
        std::fs::read_to_string(theirs.join("notes.txt")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
