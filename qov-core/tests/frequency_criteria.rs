//! The criteria's plumbing: corners resolved from the actuators of any model (lever arms included), sampled
//! and refined peaks agreeing, and the table's comparison of two controllers' responses.

mod common;
use qov_core::freq::criteria::{
    self, Band, CriteriaError, CriteriaSpec, CriteriaTable, Method, output_peaks, percent_change,
};
use qov_core::freq::frequency::{LinearResponse, Spacing, Transmissibility, grid};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;

fn load(name: &str, text: &str) -> (qov_core::Model, NumericSystem, ParameterSet) {
    let (model, params, numeric, _) = common::at_defaults(name, text);
    (model, numeric, params)
}

#[test]
fn corners_of_a_half_car_follow_the_lever_arms_and_the_tyres() {
    let (model, numeric, params) = load("half-car.qov", include_str!("../../models/half-car.qov"));
    let corners = criteria::corners(&model, &numeric, &params).unwrap();
    assert_eq!(corners.len(), 2);
    let (a, b) = (params.get("a").unwrap(), params.get("b").unwrap());
    let state = |name: &str| numeric.states.iter().position(|s| s == name).unwrap();
    for (corner, actuator, road, lever, wheel, deflection) in [
        (&corners[0], "fdf", "zrf", a, "zuf", "front_deflection"),
        (&corners[1], "fdr", "zrr", -b, "zur", "rear_deflection"),
    ] {
        assert_eq!(corner.actuator, actuator);
        assert_eq!(corner.road, road, "the road its tyre stands on");
        // The mount's displacement zb + x theta is no model output: a row named after the actuator.
        assert_eq!(corner.sprung.name, format!("{actuator}.upper"));
        assert_eq!(corner.sprung.c[state("zb")], 1.0);
        assert_eq!(corner.sprung.c[state("theta")], lever);
        assert_eq!(corner.sprung.c.iter().filter(|v| **v != 0.0).count(), 2);
        // The wheel and the deflection match declared outputs and take their names.
        assert_eq!(corner.wheel.name, wheel);
        assert_eq!(corner.deflection.name, deflection);
        let c = criteria::evaluate_linear(&numeric, corner, &CriteriaSpec::default()).unwrap();
        assert_eq!(c.input, road);
        assert!(c.road_holding.peak.value > 1.0 && c.road_holding.passes);
    }
}

#[test]
fn a_model_without_a_suspension_actuator_has_no_criteria() {
    let text =
        "param m = 1 kg\nparam k = 4 N/m\nmass body dof = x mass = m\nroad y\nspring k body -- y\n";
    let (model, numeric, params) = load("plain.qov", text);
    let e = criteria::corners(&model, &numeric, &params).unwrap_err();
    assert!(matches!(e, CriteriaError::NoSuspension { .. }), "{e}");
    assert!(e.to_string().contains("no suspension actuator"));
}

#[test]
fn sampled_peaks_converge_to_the_refined_ones() {
    let (model, numeric, params) = load(
        "quarter-7dof.qov",
        include_str!("../../models/quarter-7dof.qov"),
    );
    let corner = &criteria::corners(&model, &numeric, &params).unwrap()[0];
    let spec = CriteriaSpec::default();
    let exact = criteria::evaluate_linear(&numeric, corner, &spec).unwrap();
    assert_eq!(exact.method, Method::Linear);
    let response = LinearResponse::new(&numeric).unwrap();
    let zr = response.input("zr").unwrap();
    let f = grid(0.0, 20.0, 20001, Spacing::Linear).unwrap();
    let table = response.sweep(zr, &f).unwrap().transmissibility();
    let sampled = criteria::evaluate_sampled(&table, corner, &spec).unwrap();
    assert_eq!(sampled.method, Method::Sampled);
    for (e, s) in [
        (&exact.ride_comfort.peak, &sampled.ride_comfort.peak),
        (&exact.road_holding.peak, &sampled.road_holding.peak),
        (
            &exact.suspension_deflection.peak,
            &sampled.suspension_deflection.peak,
        ),
    ] {
        // A 1 mHz grid: the sampled peak is below the true one, by at most the curvature over half a step.
        assert!(s.value <= e.value * (1.0 + 1e-12), "{s:?} above {e:?}");
        assert!((e.value - s.value) / e.value < 1e-5, "{s:?} vs {e:?}");
        assert!(
            (e.frequency_hz - s.frequency_hz).abs() <= 1e-3,
            "{s:?} vs {e:?}"
        );
    }
    // A table for another input, or missing the outputs, is refused.
    let mut other = table.clone();
    other.input = "fd".into();
    assert!(matches!(
        criteria::evaluate_sampled(&other, corner, &spec),
        Err(CriteriaError::WrongInput { .. })
    ));
    let mut missing = table.clone();
    missing.outputs[5] = "renamed".into();
    assert!(matches!(
        criteria::evaluate_sampled(&missing, corner, &spec),
        Err(CriteriaError::MissingOutput { .. })
    ));
}

#[test]
fn the_table_compares_a_controller_with_passive() {
    let (model, numeric, params) = load(
        "quarter-7dof.qov",
        include_str!("../../models/quarter-7dof.qov"),
    );
    let corner = &criteria::corners(&model, &numeric, &params).unwrap()[0];
    let spec = CriteriaSpec::default();
    let response = LinearResponse::new(&numeric).unwrap();
    let zr = response.input("zr").unwrap();
    let f = grid(0.0, 20.0, 2001, Spacing::Linear).unwrap();
    let passive = response.sweep(zr, &f).unwrap().transmissibility();
    // A stand-in for a controller's sweep: every sprung output halved, the wheel 10 % higher.
    let scaled = Transmissibility {
        magnitude: passive
            .outputs
            .iter()
            .zip(&passive.magnitude)
            .map(|(name, m)| {
                let k = if name == "zu" { 1.1 } else { 0.5 };
                m.iter().map(|v| v * k).collect()
            })
            .collect(),
        phase_deg: None,
        ..passive.clone()
    };
    let band = Band::new(0.0, 20.0);
    let mut table = CriteriaTable::default();
    table.push(
        "passive",
        criteria::evaluate_sampled(&passive, corner, &spec).unwrap(),
        output_peaks(&passive, band),
    );
    table.push(
        "halved",
        criteria::evaluate_sampled(&scaled, corner, &spec).unwrap(),
        output_peaks(&scaled, band),
    );
    assert!(table.changes(0).is_none(), "the baseline has no change");
    let changes = table.changes(1).unwrap();
    assert_eq!(
        (changes.baseline.as_str(), changes.controller.as_str()),
        ("passive", "halved")
    );
    assert!((changes.ride_comfort_percent + 50.0).abs() < 1e-9);
    assert!((changes.road_holding_percent - 10.0).abs() < 1e-9);
    assert!((changes.suspension_deflection_percent + 50.0).abs() < 1e-9);
    for (name, pct) in &changes.outputs {
        let expected = if name == "zu" { 10.0 } else { -50.0 };
        assert!((pct - expected).abs() < 1e-9, "{name}: {pct}");
    }
    assert_eq!(changes.outputs.len(), passive.outputs.len());
    assert_eq!(percent_change(2.0, 1.0), -50.0);
    let text = table.render();
    assert!(
        text.contains("vs passive") && text.contains("-50.0 %") && text.contains("+10.0 %"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 1 + 2 * 3);
}
