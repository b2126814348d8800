//! The library's paper study on a two-mass quarter car: its passive transmissibility numbers agree with the
//! closed-form transfer functions of the quarter car, and its sections are all there.

use nalgebra::Complex;
use qov_core::Plant;
use qov_core::study::report::{Block, StudyOptions, paper_study};

const MS: f64 = 400.0;
const MU: f64 = 40.0;
const KS: f64 = 20_000.0;
const CS: f64 = 1_500.0;
const KT: f64 = 180_000.0;

const MODEL: &str = "model car\nparam ms = 400 kg\nparam mu = 40 kg\nparam ks = 20000 N/m\n\
                     param cs = 1500 N*s/m\nparam kt = 180000 N/m\nmass body dof = zs mass = ms\n\
                     mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\n\
                     damper cs body -- wheel\nspring kt wheel -- zr\nactuator fd body -- wheel\n";

/// |zs/zr| and |zu/zr| of the quarter car at `f` Hz, from its two equations of motion solved by hand:
/// (ms s^2 + cs s + ks) zs = (cs s + ks) zu and (mu s^2 + cs s + ks + kt) zu - (cs s + ks) zs = kt zr.
fn closed_form(f: f64) -> (f64, f64) {
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
    let a = s * s * MS + s * CS + KS;
    let b = s * CS + KS;
    let c = s * s * MU + s * CS + KS + KT;
    let det = a * c - b * b;
    ((b * KT / det).norm(), (a * KT / det).norm())
}

#[test]
fn passive_transmissibility_matches_the_closed_form_quarter_car() {
    let plant: Plant = Plant::from_text("car.qov", MODEL).unwrap();
    let mut steps = Vec::new();
    let options = StudyOptions { comparison: &[] };
    let study = paper_study(&plant, &options, &mut |s| steps.push(s.to_string())).unwrap();
    assert_eq!(steps.len(), 6, "{steps:?}");

    // Every passive point of both figures within 1e-9 relative of the closed form (the linear response is
    // exact; the tolerance covers rounding in the complex solve).
    for (stem, pick) in [("transmissibility_zs", 0), ("transmissibility_zu", 1)] {
        let figure = study.figure(stem).unwrap_or_else(|| panic!("no {stem}"));
        assert_eq!(figure.data.x.len(), 400);
        let (name, passive) = &figure.data.columns[0];
        assert!(name.ends_with("_passive"), "{name}");
        for (f, got) in figure.data.x.iter().zip(passive) {
            let expected = [closed_form(*f).0, closed_form(*f).1][pick];
            assert!(
                (got - expected).abs() <= 1e-9 * expected,
                "{stem} at {f} Hz: {got} vs {expected}"
            );
        }
        // The plotted passive curve is the CSV column.
        let points = &figure.series[0].points;
        assert!(points.iter().zip(passive).all(|(p, v)| p.1 == *v));
    }

    // The peaks table's passive |zs/zr| peak is the closed form's largest value on the same grid (shown
    // with 3 decimals, so within 5e-4).
    let figure = study.figure("transmissibility_zs").unwrap();
    let expected = figure
        .data
        .x
        .iter()
        .map(|f| closed_form(*f).0)
        .fold(0.0, f64::max);
    let peaks = study.table("transmissibility_peaks").unwrap();
    let row = peaks.rows.iter().find(|r| r[0] == "zs").unwrap();
    let shown: f64 = row[1].parse().unwrap();
    assert!((shown - expected).abs() <= 5e-4, "{shown} vs {expected}");

    // Each section is there, and every table's rows are as wide as its header.
    for table in [
        "bump_metrics",
        "gain_study_metrics",
        "criteria",
        "modes",
        "iso2631",
    ] {
        let t = study.table(table).unwrap_or_else(|| panic!("no {table}"));
        assert!(t.rows.iter().all(|r| r.len() == t.header.len()), "{table}");
    }
    assert!(study.figure("bump_zs_displacement").is_some());
    assert!(study.figure("gain_study").is_some());
    assert!(
        study
            .blocks
            .iter()
            .any(|b| matches!(b, Block::Data(d) if d.stem == "transmissibility_zs_sweep"))
    );
}

#[test]
fn a_model_without_an_actuator_is_refused() {
    let text = MODEL.replace("actuator fd body -- wheel\n", "");
    let plant: Plant = Plant::from_text("car.qov", &text).unwrap();
    let err = paper_study(&plant, &StudyOptions { comparison: &[] }, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("has no actuator"), "{err}");
}
