//! The frequency study through the plant: the passive response against the closed form of a two-DOF
//! quarter car, the switching controllers on the sine sweep, and the spectral road spec.

use qov_core::Plant;
use qov_core::freq::study::{FrequencyStudy, ResponseMethod};
use qov_core::time::controller_spec::ControllerSpec;
use qov_core::time::road_spec::RoadSpec;

const MS: f64 = 400.0;
const MU: f64 = 40.0;
const KS: f64 = 20_000.0;
const CS: f64 = 1_500.0;
const KT: f64 = 180_000.0;

fn quarter_car() -> Plant {
    let text = format!(
        "model car\nparam ms = {MS} kg\nparam mu = {MU} kg\nparam ks = {KS} N/m\nparam cs = {CS} N*s/m\n\
         param kt = {KT} N/m\nparam csky = 3000 N*s/m\nmass body dof = zs mass = ms\n\
         mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\ndamper cs body -- wheel\n\
         spring kt wheel -- zr\nactuator fd body -- wheel\nrole suspension fd\n"
    );
    Plant::from_text("car.qov", &text).expect("a valid model")
}

/// (re, im) products and quotients, enough for the closed form.
fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

/// |zs/zr| of the two-DOF quarter car: with s = j w, zs/zr = kt (cs s + ks) / det, det the determinant
/// of [[ms s^2 + cs s + ks, -(cs s + ks)], [-(cs s + ks), mu s^2 + cs s + ks + kt]].
fn body_transmissibility(f_hz: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let coupling = (KS, CS * w);
    let body = (KS - MS * w * w, CS * w);
    let wheel = (KS + KT - MU * w * w, CS * w);
    let (p, q) = (mul(body, wheel), mul(coupling, coupling));
    let det = (p.0 - q.0, p.1 - q.1);
    let num = (KT * coupling.0, KT * coupling.1);
    (num.0.hypot(num.1)) / det.0.hypot(det.1)
}

#[test]
fn the_passive_study_matches_the_two_dof_closed_form() {
    let frequencies = vec![0.3, 1.0, 1.2, 3.0, 10.0, 11.0, 25.0];
    let study = FrequencyStudy {
        frequencies: frequencies.clone(),
        ..FrequencyStudy::default()
    };
    let result = quarter_car().frequency_study(&study).unwrap();
    assert_eq!(result.input, "zr");
    assert!(result.input_is_road);
    let passive = result.first();
    assert_eq!(passive.method, ResponseMethod::Linear);
    assert_eq!(passive.name, "passive");
    let t = &passive.table;
    let zs = t
        .outputs
        .iter()
        .position(|o| o == "zs")
        .expect("zs is an output");
    assert_eq!(result.units[zs], "m/m");
    for (i, f) in frequencies.iter().enumerate() {
        let expected = body_transmissibility(*f);
        let got = t.magnitude[zs][i];
        // The Hessenberg-reduced response is exact to rounding: a relative 1e-9 is far above it.
        assert!(
            (got - expected).abs() <= 1e-9 * expected,
            "{f} Hz: {got} vs {expected}"
        );
    }
    // The suspension actuator between body and wheel is a corner: the criteria are judged on the linear response.
    assert_eq!(passive.criteria.len(), 1);
    assert_eq!(result.criteria.rows.len(), 1);
}

#[test]
fn a_switching_controller_is_swept_and_compared_with_passive() {
    let study = FrequencyStudy {
        controllers: vec![ControllerSpec::passive(), ControllerSpec::skyhook(3_000.0)],
        frequencies: vec![0.5, 1.2, 4.0],
        ratios: vec![("zs".into(), "zu".into())],
        ..FrequencyStudy::default()
    };
    let plant = quarter_car();
    assert_eq!(plant.sweep_count(&study), 1);
    let result = plant.frequency_study(&study).unwrap();
    let [passive, skyhook] = &result.responses[..] else {
        panic!("two responses")
    };
    assert_eq!(skyhook.method, ResponseMethod::SineSweep);
    assert_eq!(skyhook.convergence.len(), 3);
    assert!(skyhook.steps() > 0);
    // With a sweep in the study the passive response drives the road as the sweep does: one channel here,
    // so it is the plain response, and the ratio is the quotient of the two outputs.
    let zs = passive
        .table
        .outputs
        .iter()
        .position(|o| o == "zs")
        .unwrap();
    let ratio = passive
        .table
        .outputs
        .iter()
        .position(|o| o == "zs/zu")
        .unwrap();
    assert_eq!(result.units[ratio], "1");
    for i in 0..3 {
        let expected = body_transmissibility(passive.table.frequency_hz[i]);
        assert!((passive.table.magnitude[zs][i] - expected).abs() <= 1e-9 * expected);
    }
    // Skyhook damps the body resonance.
    assert!(skyhook.table.magnitude[zs][1] < passive.table.magnitude[zs][1]);
    assert_eq!(result.criteria.rows.len(), 2);
}

#[test]
fn a_force_input_is_refused_for_the_sweep() {
    let study = FrequencyStudy {
        controllers: vec![ControllerSpec::skyhook(3_000.0)],
        frequencies: vec![1.0],
        input: Some("fd".into()),
        ..FrequencyStudy::default()
    };
    let err = quarter_car()
        .frequency_study(&study)
        .unwrap_err()
        .to_string();
    assert!(err.contains("drives the road"), "{err}");
}

#[test]
fn the_spectral_road_spec_reads_the_settings_and_refuses_profile_ones() {
    let road = RoadSpec::spectrum_of("iso8608:class=B,speed=15,coherence=0.5").unwrap();
    assert_eq!(format!("{:?}", road.class), "B");
    assert_eq!((road.speed, road.coherence), (15.0, 0.5));
    let err = |t: &str| RoadSpec::spectrum_of(t).unwrap_err().to_string();
    assert!(
        err("iso8608:seed=2").contains("draws none"),
        "{}",
        err("iso8608:seed=2")
    );
    assert!(
        err("bump").contains("qov sim --road bump"),
        "{}",
        err("bump")
    );
    assert!(err("iso8608:speed=x").contains("finite number"));
    let study = quarter_car().random_road_study(&road).unwrap();
    assert_eq!(study.channels.delays, [0.0]);
    assert_eq!(study.units.len(), study.result.outputs.len());
    assert!(study.result.rms.iter().all(|v| *v > 0.0));
}
