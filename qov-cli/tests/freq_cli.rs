//! `qov modes` and `qov freq` run as a user runs them: their JSON keys, formats, files and errors, with the
//! numbers checked against closed forms computed here.

use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;

mod common;
use common::{fails, json, ok, qov};

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// quarter-2dof's defaults, read from its file here rather than trusted from the binary.
fn quarter_2dof_values() -> (f64, f64, f64, f64, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/quarter-2dof.qov");
    let text = std::fs::read_to_string(&path).unwrap();
    let model = qov::load(&path.display().to_string(), &text).unwrap();
    let p = |n: &str| model.parameters.iter().find(|p| p.name == n).unwrap().value;
    (p("ms"), p("mu"), p("ksp"), p("csp"), p("kt"))
}

#[test]
fn modes_json_of_the_undamped_two_dof_solves_the_characteristic_equation() {
    let v = json(&[
        "modes",
        "quarter-2dof",
        "--format",
        "json",
        "--set",
        "csp=0",
    ]);
    let (ms, mu, ks, _, kt) = quarter_2dof_values();
    let (a, b, c) = (ms * mu, -(ms * (ks + kt) + mu * ks), ks * kt);
    let high = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    let expected = [
        (c / (a * high)).sqrt() / (2.0 * PI),
        high.sqrt() / (2.0 * PI),
    ];
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2);
    for (m, f) in modes.iter().zip(expected) {
        let got = m["frequency_hz"].as_f64().unwrap();
        assert!((got - f).abs() < 1e-10 * f, "{got} vs {f}");
        assert_eq!(m["damping_ratio"].as_f64(), Some(0.0));
        assert_eq!(numbers(&m["shape"]).len(), 2);
    }
    assert_eq!(modes[0]["dominant"], "zsp");
    assert_eq!(modes[1]["dominant"], "zu");
    assert_eq!(v["overdamped"].as_array().map(Vec::len), Some(0));
    assert_eq!(v["dofs"], serde_json::json!(["zsp", "zu"]));
}

#[test]
fn modes_of_the_seven_dof_are_sorted_and_its_real_eigenvalues_are_time_constants() {
    let v = json(&["modes", "quarter-7dof", "--format", "json"]);
    let modes = v["modes"].as_array().unwrap();
    let f: Vec<f64> = modes
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    assert!(f.windows(2).all(|w| w[0] <= w[1]), "{f:?}");
    for m in modes {
        let shape = numbers(&m["shape"]);
        assert_eq!(shape.len(), 7);
        let dominant = m["dominant"].as_str().unwrap();
        let i = v["dofs"]
            .as_array()
            .unwrap()
            .iter()
            .position(|d| d == dominant)
            .unwrap();
        assert_eq!(shape[i], 1.0, "the dominant DOF's component is exactly 1");
        let zeta = m["damping_ratio"].as_f64().unwrap();
        assert!(zeta > 0.0 && zeta < 1.0);
    }
    // 14 states = 2 x 6 oscillatory + 2 real.
    let real = v["overdamped"].as_array().unwrap();
    assert_eq!(2 * modes.len() + real.len(), 14);
    for r in real {
        let (l, tau) = (
            r["eigenvalue"].as_f64().unwrap(),
            r["time_constant_s"].as_f64().unwrap(),
        );
        assert!(l < 0.0 && (tau * l + 1.0).abs() < 1e-12);
    }
    let text = ok(&["modes", "quarter-7dof"]);
    assert!(text.contains("6 oscillatory modes, 2 overdamped"), "{text}");
}

#[test]
fn freq_json_matches_the_two_dof_closed_form() {
    let v = json(&[
        "freq",
        "quarter-2dof",
        "--at",
        "0.5,1,2.5,10,17",
        "--format",
        "json",
    ]);
    let (ms, mu, ks, cs, kt) = quarter_2dof_values();
    let f = numbers(&v["frequency_hz"]);
    assert_eq!(f, [0.5, 1.0, 2.5, 10.0, 17.0]);
    let zsp = numbers(&v["transmissibility"]["zsp"]);
    let phase = numbers(&v["phase_deg"]["zsp"]);
    for (i, f) in f.iter().enumerate() {
        // Zs/Zr = kt P / ((ms s^2 + P)(mu s^2 + P + kt) - P^2), P = ks + cs s, s = jw, with complex
        // arithmetic written out: (a + jb) for each factor.
        let w = 2.0 * PI * f;
        let mul = |(a, b): (f64, f64), (c, d): (f64, f64)| (a * c - b * d, a * d + b * c);
        let p = (ks, cs * w);
        let first = (ks - ms * w * w, cs * w);
        let second = (ks + kt - mu * w * w, cs * w);
        let prod = mul(first, second);
        let p2 = mul(p, p);
        let den = (prod.0 - p2.0, prod.1 - p2.1);
        let num = (kt * p.0, kt * p.1);
        let magnitude = (num.0.hypot(num.1)) / den.0.hypot(den.1);
        let arg = (num.1.atan2(num.0) - den.1.atan2(den.0)).to_degrees();
        let arg = (arg + 540.0) % 360.0 - 180.0;
        assert!((zsp[i] - magnitude).abs() < 1e-9 * magnitude, "{f} Hz");
        assert!(
            (phase[i] - arg).abs() < 1e-7,
            "{f} Hz: {} vs {arg}",
            phase[i]
        );
    }
    assert_eq!(v["input"], "zr");
    assert_eq!(v["controller"], "passive");
}

#[test]
fn freq_default_grid_every_output_ratio_and_criteria() {
    let v = json(&[
        "freq",
        "quarter-7dof",
        "--format",
        "json",
        "--ratio",
        "z1/zst",
    ]);
    let f = numbers(&v["frequency_hz"]);
    assert_eq!(f.len(), 400);
    assert_eq!((f[0], f[399]), (0.1, 20.0));
    let ratio = f[1] / f[0];
    assert!(
        f.windows(2).all(|w| (w[1] / w[0] - ratio).abs() < 1e-12),
        "log spacing"
    );
    let t = v["transmissibility"].as_object().unwrap();
    for name in [
        "z1",
        "z2",
        "z3",
        "z4",
        "zst",
        "zsp",
        "zu",
        "suspension_deflection",
        "tyre_force",
        "head_acceleration",
        "z1/zst",
    ] {
        assert_eq!(numbers(&t[name]).len(), 400, "{name}");
        assert_eq!(numbers(&v["phase_deg"][name]).len(), 400, "{name}");
    }
    // Seat-to-head is the ratio of the head's and the seat's transmissibility.
    let (z1, zst, r) = (numbers(&t["z1"]), numbers(&t["zst"]), numbers(&t["z1/zst"]));
    for i in 0..400 {
        assert!((r[i] - z1[i] / zst[i]).abs() < 1e-12 * r[i]);
    }
    let corner = &v["criteria"]["corners"][0];
    assert_eq!(corner["actuator"], "fd");
    assert_eq!(corner["ride_comfort"]["output"], "zsp");
    assert_eq!(corner["road_holding"]["output"], "zu");
    assert_eq!(corner["road_holding"]["passes"], true);
    let ride = corner["ride_comfort"]["peak"]["frequency_hz"]
        .as_f64()
        .unwrap();
    assert!((0.0..=4.0).contains(&ride));
    let d = &corner["suspension_deflection"];
    assert_eq!(d["input_amplitude_m"].as_f64(), Some(0.015));
    // --amplitude scales the deflection criterion linearly.
    let v2 = json(&[
        "freq",
        "quarter-7dof",
        "--format",
        "json",
        "--at",
        "1",
        "--amplitude",
        "0.03",
    ]);
    let d2 = &v2["criteria"]["corners"][0]["suspension_deflection"];
    let (a1, a2) = (
        d["amplitude_m"].as_f64().unwrap(),
        d2["amplitude_m"].as_f64().unwrap(),
    );
    assert!((a2 - 2.0 * a1).abs() < 1e-12 * a2, "{a1} {a2}");
}

#[test]
fn csv_and_out_dir_carry_the_same_numbers_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new/sub");
    let out_s = out.to_str().unwrap();
    let args = [
        "freq",
        "quarter-3dof",
        "--from",
        "0",
        "--to",
        "20",
        "--points",
        "41",
        "--spacing",
        "linear",
        "--out",
        out_s,
    ];
    let csv = ok(&[&args[..], &["--format", "csv"]].concat());
    let v = json(&[&args[..], &["--format", "json"]].concat());
    assert_eq!(
        std::fs::read_to_string(out.join("frequency_response.csv")).unwrap(),
        csv
    );
    let written: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("frequency_response.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(written, v);
    let leftovers: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "frequency_hz");
    assert_eq!(header[1..3], ["zst", "zst_phase_deg"]);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 41);
    assert_eq!(rows[0][0], 0.0);
    // At 0 Hz a grounded model follows the road: every displacement transmissibility is 1.
    assert!((rows[0][1] - 1.0).abs() < 1e-12);
    let zu = numbers(&v["transmissibility"]["zu"]);
    let col = header.iter().position(|h| *h == "zu").unwrap();
    for (row, z) in rows.iter().zip(&zu) {
        // serde_json's default float parsing may be one ulp off the shortest round-trip text both print.
        assert!(
            (row[col] - z).abs() <= 4.0 * f64::EPSILON * z.abs(),
            "{} vs {z}",
            row[col]
        );
    }
}

#[test]
fn an_unwritable_out_dir_fails_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let inside = file.join("sub");
    // The model does not exist either: the folder is checked first, so that is the error reported.
    for target in [&file, &inside] {
        let err = fails(&["freq", "no-such-model", "--out", target.to_str().unwrap()]);
        assert!(
            err.contains("cannot write") && err.contains(target.to_str().unwrap()),
            "{err}"
        );
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

#[test]
fn bad_options_are_clear_errors() {
    for (args, needle) in [
        (&["--from", "5", "--to", "1"][..], "below the upper"),
        (&["--points", "1"][..], "at least 2 points"),
        (&["--from", "0"][..], "log spacing needs a positive"),
        (&["--from", "-1", "--spacing", "linear"][..], "negative"),
        (&["--amplitude", "-0.01"][..], "positive"),
        (&["--at", "1,-2"][..], "-2"),
        (&["--input", "zz"][..], "unknown input `zz`"),
        (
            &["--controller", "skyhook", "--controller", "skyhook"][..],
            "given twice",
        ),
        (
            &["--controller", "skyhook", "--input", "fd"][..],
            "drives the road",
        ),
        (
            &[
                "--simulate",
                "--from",
                "0",
                "--spacing",
                "linear",
                "--points",
                "3",
            ][..],
            "positive",
        ),
        (&["--road", "bump", "--rms"][..], "qov sim --road bump"),
        (&["--road", "iso8608:seed=2", "--rms"][..], "draws none"),
        (&["--road", "iso8608:clas=C", "--rms"][..], "class"),
        (
            &["--road", "iso8608:class=Q", "--rms"][..],
            "ISO 8608 road class",
        ),
        (&["--road", "iso8608:speed=-3", "--rms"][..], "speed"),
        (
            &["--road", "iso8608", "--rms", "--controller", "skyhook"][..],
            "qov sim",
        ),
        (&["--amplitude", "0"][..], "positive"),
        (&["--ratio", "z1"][..], "NUMERATOR/DENOMINATOR"),
        (&["--ratio", "z1/zz"][..], "unknown output `zz`"),
        (&["--set", "ksp=-1"][..], "ksp"),
    ] {
        let err = fails(&[&["freq", "quarter-7dof"][..], args].concat());
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    // A list of frequencies and a grid exclude each other (a usage error, exit code 2); so do --rms and
    // --simulate, and --rms needs --road and the other way round.
    for args in [
        &["--at", "1", "--from", "2"][..],
        &["--rms"][..],
        &["--road", "iso8608"][..],
        &["--road", "iso8608", "--rms", "--simulate"][..],
        &["--controller", "semiactive"][..],
    ] {
        let o = qov(&[&["freq", "quarter-7dof"][..], args].concat());
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    // A control input works (per newton); the criteria then need the road and say so.
    let v = json(&[
        "freq",
        "quarter-7dof",
        "--input",
        "fd",
        "--at",
        "1,2",
        "--format",
        "json",
    ]);
    assert!(v["criteria"].is_null());
    assert_eq!(v["units"]["zsp"], "m/N");
    assert!(v["notes"][0].as_str().unwrap().contains("road `zr`"));
    let err = fails(&["modes", "quarter-7dof", "--set", "m1=0"]);
    assert!(err.contains("m1"), "{err}");
}

/// Frequencies spread over the range, a few of them near the body and wheel-hop resonances (a debug build
/// simulates every one).
const SWEEP_AT: &str = "0.5,0.9,1.0,1.1,1.5,2.5,4,6,9,10,11,14";

#[test]
fn passive_and_skyhook_side_by_side_with_the_change_against_passive() {
    let args = [
        "freq",
        "quarter-7dof",
        "--controller",
        "passive",
        "--controller",
        "skyhook",
        "--at",
        SWEEP_AT,
        "--ratio",
        "z1/zst",
    ];
    let v = json(&[&args[..], &["--format", "json"]].concat());
    // The top level is the first controller's, the exact linear response.
    assert_eq!(v["controller"], "passive");
    assert_eq!(v["method"], "linear");
    let controllers = v["controllers"].as_object().unwrap();
    assert_eq!(controllers.len(), 2);
    assert_eq!(
        v["transmissibility"],
        controllers["passive"]["transmissibility"]
    );
    let sky = &controllers["skyhook"];
    assert_eq!(sky["method"], "sine_sweep");
    assert_eq!(sky["settings"]["csky"].as_f64(), Some(5000.0));
    assert_eq!(sky["settings"]["variant"], "classical");
    assert_eq!(sky["sine_sweep"]["all_periodic"], true);
    assert_eq!(numbers(&sky["sine_sweep"]["steps_per_period"]).len(), 12);
    // Skyhook lowers the head's and the chassis's peaks by more than 40 %, in the JSON's changes.
    let changes = &v["criteria"]["changes"][0];
    assert_eq!(changes["controller"], "skyhook");
    assert_eq!(changes["baseline"], "passive");
    let change = |name: &str| {
        changes["outputs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p[0] == name)
            .and_then(|p| p[1].as_f64())
            .unwrap()
    };
    for name in ["z1", "z2", "z3", "z4", "zst", "zsp"] {
        assert!(change(name) < -40.0, "{name}: {}", change(name));
    }
    assert!(changes["ride_comfort_percent"].as_f64().unwrap() < -40.0);
    assert_eq!(v["criteria"]["method"], "sampled");
    assert_eq!(v["criteria"]["rows"].as_array().unwrap().len(), 2);
    // Every amplitude ratio is per metre of road: at 0.5 Hz the body follows the road closely.
    let z1 = numbers(&sky["transmissibility"]["z1"]);
    assert!(z1[0] > 0.9 && z1[0] < 1.5, "{z1:?}");
    // A ratio of two outputs of the sweep: their amplitude ratios divided, first-harmonic phases subtracted.
    let zst = numbers(&sky["transmissibility"]["zst"]);
    let ratio = numbers(&sky["transmissibility"]["z1/zst"]);
    let (p1, pst, pr) = (
        numbers(&sky["phase_deg"]["z1"]),
        numbers(&sky["phase_deg"]["zst"]),
        numbers(&sky["phase_deg"]["z1/zst"]),
    );
    for i in 0..12 {
        assert!((ratio[i] - z1[i] / zst[i]).abs() < 1e-12 * ratio[i]);
        let d = (p1[i] - pst[i] - pr[i]).rem_euclid(360.0);
        assert!(
            d < 1e-9 || 360.0 - d < 1e-9,
            "{} {} {}",
            p1[i],
            pst[i],
            pr[i]
        );
    }

    // The text: both controllers described, the change column, the criteria against passive.
    let text = ok(&args);
    assert!(text.contains("controller-in-the-loop sine sweep"), "{text}");
    assert!(text.contains("periodic at 12 of 12 frequencies"), "{text}");
    assert!(
        text.contains("skyhook peak") && text.contains("change"),
        "{text}"
    );
    assert!(text.contains("vs passive"), "{text}");
    // CSV: the first controller's columns, then the others' prefixed with their name.
    let csv = ok(&[&args[..], &["--format", "csv"]].concat());
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header[1], "z1");
    assert!(header.contains(&"skyhook:z1") && header.contains(&"skyhook:z1_phase_deg"));
    assert_eq!(csv.lines().count(), 13);
}

#[test]
fn simulated_passive_sweep_agrees_with_the_linear_response() {
    let at = ["--at", "0.7,1.0,3.0,10.0"];
    let linear = json(&[&["freq", "quarter-7dof", "--format", "json"][..], &at].concat());
    let simulated = json(
        &[
            &["freq", "quarter-7dof", "--format", "json", "--simulate"][..],
            &at,
        ]
        .concat(),
    );
    assert_eq!(simulated["method"], "sine_sweep");
    let names = linear["outputs"].as_array().unwrap();
    assert_eq!(names.len(), 15);
    for name in names {
        let name = name.as_str().unwrap();
        let (a, b) = (
            numbers(&linear["transmissibility"][name]),
            numbers(&simulated["transmissibility"][name]),
        );
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() <= 0.01 * x,
                "{name}: linear {x} vs simulated {y}"
            );
        }
    }
}

#[test]
fn random_road_rms_of_a_one_dof_matches_the_closed_form() {
    // On Gd(n) = Gd(n0) (n0/n)^2 the road velocity is white, S_v = 4 pi^2 Gd(n0) n0^2 v (one-sided, per
    // Hz); a mass on a spring and a damper to the road then has a deflection of mean square S_v m / (4 c).
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("one.qov");
    std::fs::write(
        &file,
        "model one \"1-DOF\"\nparam m = 250 kg\nparam k = 16000 N/m\nparam c = 900 N*s/m\n\
         mass body dof = x mass = m\nroad y\nspring k body -- y\ndamper c body -- y\n\
         output deflection = deflection(body, y)\n",
    )
    .unwrap();
    let out = dir.path().join("rms");
    let args = [
        "freq",
        file.to_str().unwrap(),
        "--road",
        "iso8608:class=D,speed=15,nmin=1e-8,nmax=5e4",
        "--rms",
        "--out",
        out.to_str().unwrap(),
    ];
    let v = json(&[&args[..], &["--format", "json"]].concat());
    let s_v = 4.0 * PI * PI * 1024e-6 * 0.01 * 15.0;
    let expected = (s_v * 250.0 / (4.0 * 900.0)).sqrt();
    let got = v["rms"]["deflection"].as_f64().unwrap();
    assert!((got / expected - 1.0).abs() < 1e-6, "{got} vs {expected}");
    assert_eq!(v["road"]["class"], "D");
    assert_eq!(v["units"]["deflection"], "m");
    assert_eq!(v["method"], "spectral");
    // The files hold the same numbers.
    let csv = std::fs::read_to_string(out.join("rms.csv")).unwrap();
    assert!(csv.starts_with("output,rms,unit\n"), "{csv}");
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("rms.json")).unwrap()).unwrap();
    assert_eq!(written, v);
}

#[test]
fn random_road_rms_of_the_seven_dof_reports_comfort_and_tyre_load() {
    let v = json(&[
        "freq",
        "quarter-7dof",
        "--road",
        "iso8608:class=C,speed=20",
        "--rms",
        "--format",
        "json",
    ]);
    let rms = v["rms"].as_object().unwrap();
    for name in [
        "z1",
        "zsp",
        "zu",
        "suspension_deflection",
        "tyre_force",
        "chassis_acceleration",
        "z2_ddot",
        "zst_ddot_wk",
        "z1_ddot_wk",
    ] {
        assert!(rms[name].as_f64().unwrap() > 0.0, "{name}");
    }
    // Wk weighs less than 1 almost everywhere below 4 Hz, where the seat's acceleration mostly is.
    assert!(rms["zst_ddot_wk"].as_f64() < rms["seat_acceleration"].as_f64());
    assert_eq!(v["iso2631"][0]["output"], "zst_ddot_wk");
    assert!(
        v["iso2631"][0]["category"]
            .as_str()
            .unwrap()
            .contains("uncomfortable")
    );
    let (lo, hi) = (
        v["band_hz"][0].as_f64().unwrap(),
        v["band_hz"][1].as_f64().unwrap(),
    );
    assert!((lo - 0.22).abs() < 1e-12 && (hi - 56.6).abs() < 1e-9);
    // Class D is four times class C in Gd: every RMS doubles.
    let d = json(&[
        "freq",
        "quarter-7dof",
        "--road",
        "iso8608:class=D,speed=20",
        "--rms",
        "--format",
        "json",
    ]);
    for (name, value) in rms {
        let ratio = d["rms"][name].as_f64().unwrap() / value.as_f64().unwrap();
        assert!((ratio - 2.0).abs() < 1e-9, "{name}: {ratio}");
    }
    let text = ok(&["freq", "quarter-7dof", "--road", "iso8608", "--rms"]);
    assert!(text.contains("ISO 2631-1 at zst: a_w = "), "{text}");
}

#[test]
fn timing_repeat_reports_the_runs_and_leaves_the_response_alone() {
    let args = [
        "freq",
        "quarter-2dof",
        "--points",
        "40",
        "--format",
        "json",
        "--timing",
    ];
    let once = json(&args);
    let mut repeated_args = args.to_vec();
    repeated_args.extend(["--repeat", "4"]);
    let repeated = json(&repeated_args);
    let t = &repeated["timing"]["passive"];
    assert_eq!(t["runs"], 4, "{t}");
    assert_eq!(once["timing"]["passive"]["runs"], 1);
    assert!(
        t["first_ns_per_frequency"]
            .as_f64()
            .is_some_and(|v| v > 0.0),
        "{t}"
    );
    assert_eq!(repeated["transmissibility"], once["transmissibility"]);
    assert_eq!(repeated["phase_deg"], once["phase_deg"]);
}
