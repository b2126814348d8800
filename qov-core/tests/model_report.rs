//! The report of a model it is given: a three-mass seat on a cab floor, labelled in its own names, with
//! the sections its roles call for and none of the paper's; its transmissibility against an independent
//! solve of the equations of motion.

use qov_core::Plant;
use qov_core::study::report::{Block, ModelStudyOptions, Study};
use qov_core::time::controller_spec::ControllerSpec;
use qov_core::time::simulate::{Integrator, Options};

const SEAT: &str = include_str!("../../tests/models/cab-seat.qov");

const FREQUENCIES: [f64; 4] = [0.5, 3.0, 11.0, 30.0];

fn options(controller: Option<ControllerSpec>, gains: Vec<f64>) -> ModelStudyOptions {
    ModelStudyOptions {
        controller,
        gains,
        options: Options {
            dt: 1e-3,
            duration: 1.5,
            integrator: Integrator::Rk4,
        },
        frequency_hz: FREQUENCIES.to_vec(),
        ..ModelStudyOptions::default()
    }
}

fn study(text: &str, options: &ModelStudyOptions) -> Study {
    let plant: Plant = Plant::from_text("cab-seat.qov", text).unwrap();
    plant.model_study(options, &mut |_| {}).unwrap()
}

/// Every text of the study: headings, paragraphs, captions, titles, labels, stems, headers, cells.
fn texts(s: &Study) -> Vec<String> {
    let mut out = vec![s.intro.clone(), s.controller.clone()];
    for (k, v) in &s.summary {
        out.push(k.clone());
        out.push(v.clone());
    }
    for b in &s.blocks {
        match b {
            Block::Heading(t) | Block::Paragraph(t) => out.push(t.clone()),
            Block::Figure(f) => {
                out.extend([f.stem.clone(), f.caption.clone(), f.title.clone()]);
                out.extend([f.x_label.clone(), f.y_label.clone()]);
                out.extend(f.series.iter().map(|s| s.label.clone()));
                out.extend(f.data.columns.iter().map(|c| c.0.clone()));
            }
            Block::Table(t) => {
                out.push(t.stem.clone());
                out.extend(t.header.iter().cloned());
                out.extend(t.rows.iter().flatten().cloned());
            }
            Block::Data(d) => out.push(d.stem.clone()),
        }
    }
    out
}

fn headings(s: &Study) -> Vec<&str> {
    s.blocks
        .iter()
        .filter_map(|b| match b {
            Block::Heading(t) => Some(t.as_str()),
            _ => None,
        })
        .collect()
}

#[test]
fn the_seat_models_report_is_in_its_own_names_without_the_papers_sections() {
    let text = format!(
        "{SEAT}role travel seat_travel limit = 40 mm\nrole comfort seat\nrole comfort head\n"
    );
    let s = study(
        &text,
        &options(Some(ControllerSpec::skyhook(800.0)), vec![400.0, 800.0]),
    );
    assert_eq!(
        headings(&s),
        [
            "Time response to the road",
            "Travel limits",
            "Transmissibility",
            "Modes",
            "ISO 2631-1 at the comfort points",
            "Controller gain study",
        ]
    );
    let all = texts(&s).join("\n");
    for foreign in [
        "7-DOF",
        "2/3",
        "3-DOF",
        "2-DOF",
        "zsp",
        "zu",
        "zst",
        "quarter",
        "chassis",
        "wheel",
        "tyre",
        "Road holding",
        "Figure 4",
        "paper",
    ] {
        assert!(
            !all.contains(foreign),
            "`{foreign}` in the report of the seat model"
        );
    }
    for name in ["z_seat", "z_torso", "z_head", "seat_travel"] {
        assert!(s.figure(&format!("time_{name}")).is_some(), "time_{name}");
        assert!(
            s.figure(&format!("transmissibility_{name}")).is_some(),
            "transmissibility_{name}"
        );
    }
    // Every run is labelled by its controller; each time figure has passive and skyhook.
    let f = s.figure("time_z_head").unwrap();
    let labels: Vec<&str> = f.series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(labels, ["passive", "skyhook"]);
    let iso = s.table("iso2631").unwrap();
    let points: Vec<&str> = iso.rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(points, ["z_seat", "z_seat", "z_head", "z_head"]);
    // The gain study's row at the controller's own gain is the controller's run.
    let gains = s.table("gain_study").unwrap();
    let travel = s.table("criteria_travel").unwrap();
    let skyhook = travel.rows.iter().find(|r| r[0] == "skyhook").unwrap();
    let at_800 = gains.rows.iter().find(|r| r[0] == "800").unwrap();
    let peak: f64 = skyhook[2]
        .parse::<f64>()
        .unwrap()
        .abs()
        .max(skyhook[3].parse::<f64>().unwrap().abs());
    let gain_peak: f64 = at_800[2].parse().unwrap();
    assert!((peak - gain_peak).abs() <= 1e-3, "{peak} vs {gain_peak}");
    // The mode shapes name the model's DOFs.
    assert_eq!(
        s.table("mode_shapes").unwrap().header,
        ["natural frequency [Hz]", "z_seat", "z_torso", "z_head"]
    );
}

#[test]
fn a_model_without_roles_has_no_criteria_and_no_comfort_section() {
    let s = study(SEAT, &options(None, vec![]));
    assert_eq!(
        headings(&s),
        ["Time response to the road", "Transmissibility", "Modes"]
    );
}

#[test]
fn a_tyre_role_adds_road_holding_and_a_limit_decides_the_verdict() {
    let with = |limit: &str| {
        study(
            &format!("{SEAT}role tyre k_seat\nrole travel fa limit = {limit}\n"),
            &options(None, vec![]),
        )
    };
    let (wide, tight) = (with("1 m"), with("0.1 mm"));
    assert!(headings(&wide).contains(&"Road holding"));
    let verdict = |s: &Study| s.table("criteria_travel").unwrap().rows[0][5].clone();
    assert_eq!(verdict(&wide), "within");
    assert_eq!(verdict(&tight), "EXCEEDED");
    let road = wide.table("criteria_road_holding").unwrap();
    assert_eq!(road.rows[0][0], "k_seat");
    // Static load: the three masses' weight, 65 kg * g.
    let load: f64 = road.rows[0][2].parse().unwrap();
    assert!((load - 65.0 * 9.806_65).abs() < 0.05, "{load}");
}

/// |z / floor| of each DOF, solved here: (K - w^2 M + j w C) Z = (k_seat + j w c_seat) e_seat.
fn independent(f: f64) -> [f64; 3] {
    let w = 2.0 * std::f64::consts::PI * f;
    let (m, k, c) = (
        [20.0, 40.0, 5.0],
        [30000.0, 60000.0, 120000.0],
        [600.0, 900.0, 300.0],
    );
    // Complex numbers as (re, im); a 3x3 tridiagonal system solved by Gaussian elimination.
    type C = (f64, f64);
    let add = |a: C, b: C| (a.0 + b.0, a.1 + b.1);
    let mul = |a: C, b: C| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: C, b: C| {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let z = |i: usize| (k[i], w * c[i]);
    let neg = |a: C| (-a.0, -a.1);
    let inertia = |i: usize| (-w * w * m[i], 0.0);
    let mut a = [
        [add(inertia(0), add(z(0), z(1))), neg(z(1)), (0.0, 0.0)],
        [neg(z(1)), add(inertia(1), add(z(1), z(2))), neg(z(2))],
        [(0.0, 0.0), neg(z(2)), add(inertia(2), z(2))],
    ];
    let mut b = [z(0), (0.0, 0.0), (0.0, 0.0)];
    for p in 0..3 {
        for r in p + 1..3 {
            let factor = div(a[r][p], a[p][p]);
            let pivot = a[p];
            for (entry, &above) in a[r].iter_mut().zip(&pivot).skip(p) {
                *entry = add(*entry, neg(mul(factor, above)));
            }
            b[r] = add(b[r], neg(mul(factor, b[p])));
        }
    }
    let mut x = [(0.0, 0.0); 3];
    for r in (0..3).rev() {
        let mut s = b[r];
        for col in r + 1..3 {
            s = add(s, neg(mul(a[r][col], x[col])));
        }
        x[r] = div(s, a[r][r]);
    }
    x.map(|v| v.0.hypot(v.1))
}

#[test]
fn the_transmissibility_figures_match_an_independent_solve() {
    let s = study(SEAT, &options(None, vec![]));
    for (i, name) in ["z_seat", "z_torso", "z_head"].iter().enumerate() {
        let f = s.figure(&format!("transmissibility_{name}")).unwrap();
        for (&(hz, got), &expected_hz) in f.series[0].points.iter().zip(&FREQUENCIES) {
            assert_eq!(hz, expected_hz);
            let expected = independent(hz)[i];
            // Both are exact solves of the same linear system: 1e-9 relative is far above rounding.
            assert!(
                (got - expected).abs() <= 1e-9 * expected,
                "{name} at {hz} Hz: {got} vs {expected}"
            );
        }
    }
}
