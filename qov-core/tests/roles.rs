//! Roles in the model language: the analyses read the declared tyre, travel limit, comfort points and
//! suspension actuator, and a model without a role has no such result.

use qov_core::Plant;
use qov_core::time::controller_spec::ControllerSpec;
use qov_core::time::road_spec::RoadSpec;
use qov_core::time::simulate::Options;

/// A seat on a cab floor carrying a torso and a head: the seat's spring ends on a road (the floor), so
/// a guess of "any spring to a road" would take it for a tyre.
const SEAT: &str = include_str!("../../tests/models/cab-seat.qov");

fn run(text: &str) -> qov_core::plant::Run {
    let plant: Plant = Plant::from_text("cab-seat.qov", text).unwrap();
    plant
        .simulate(
            RoadSpec::bump(),
            ControllerSpec::passive(),
            Options::default(),
        )
        .unwrap()
}

#[test]
fn without_roles_there_is_no_tyre_no_travel_limit_and_no_comfort_point() {
    let plant: Plant = Plant::from_text("cab-seat.qov", SEAT).unwrap();
    assert!(plant.model().tyres().is_empty());
    let r = run(SEAT);
    let m = r.metrics();
    assert!(m.tyre_load.0.is_empty(), "{:?}", m.tyre_load);
    assert!(m.suspension_deflection.is_none());
    assert!(m.iso2631.is_none());
}

#[test]
fn the_declared_comfort_points_are_where_iso_2631_is_taken() {
    let text = format!("{SEAT}role comfort head\nrole comfort seat\n");
    let plant: Plant = Plant::from_text("cab-seat.qov", &text).unwrap();
    assert_eq!(plant.model().comfort_points(), vec!["z_head", "z_seat"]);
    let r = run(&text);
    let c = r.metrics().iso2631.as_ref().unwrap();
    assert_eq!(c.location, "z_head");
    assert!(c.evaluation.a_w > 0.0);
}

#[test]
fn a_declared_limit_decides_the_travel_verdict() {
    // The bump's seat travel peaks at some tens of millimetres; a 1 m limit holds it, a 0.1 mm one not.
    let wide = run(&format!("{SEAT}role travel seat_travel limit = 1 m\n"));
    let tight = run(&format!("{SEAT}role travel seat_travel limit = 0.1 mm\n"));
    let (w, t) = (
        wide.metrics().suspension_deflection.as_ref().unwrap(),
        tight.metrics().suspension_deflection.as_ref().unwrap(),
    );
    let peak = wide.metrics().output("seat_travel").unwrap().peak;
    assert!(peak > 1e-4 && peak < 1.0, "peak {peak}");
    // The deflection measured is the output's own: same peak to the last bit of rounding.
    assert!(
        (w.peak - peak).abs() <= 1e-15 * peak.max(1.0),
        "{} vs {peak}",
        w.peak
    );
    assert_eq!(w.measured, vec!["seat_travel".to_string()]);
    assert_eq!((w.limit, w.within_limit), (1.0, true));
    assert!((t.limit - 1e-4).abs() < 1e-18);
    assert!(!t.within_limit);
    // An actuator's stroke (seat - floor) is the same deflection.
    let stroke = run(&format!("{SEAT}role travel fa limit = 25 mm\n"));
    let s = stroke.metrics().suspension_deflection.as_ref().unwrap();
    assert_eq!(s.measured, vec!["seat - floor".to_string()]);
    assert!(
        (s.peak - peak).abs() <= 1e-12 * peak,
        "{} vs {peak}",
        s.peak
    );
    assert_eq!(s.within_limit, peak <= 0.025);
}

#[test]
fn each_travel_is_judged_against_its_own_limit() {
    // Two limits on the same deflection: the tighter one fails, so the verdict fails; `limit` is it.
    let text =
        format!("{SEAT}role travel seat_travel limit = 1 m\nrole travel fa limit = 0.1 mm\n");
    let r = run(&text);
    let d = r.metrics().suspension_deflection.as_ref().unwrap();
    assert!((d.limit - 1e-4).abs() < 1e-18);
    assert!(!d.within_limit);
    assert_eq!(d.measured.len(), 2);
}

#[test]
fn a_declared_tyre_is_the_only_tyre() {
    let r = run(&format!("{SEAT}role tyre k_seat\n"));
    let loads = &r.metrics().tyre_load.0;
    assert_eq!(loads.len(), 1);
    assert_eq!(loads[0].0, "k_seat");
    // The static load is the weight of the three masses, 65 kg * g (to 1e-9 relative).
    let g = qov_core::time::metrics::GRAVITY;
    let expected = 65.0 * g;
    assert!(
        (loads[0].1.static_load - expected).abs() <= 1e-9 * expected,
        "{} vs {expected}",
        loads[0].1.static_load
    );
}

#[test]
fn the_built_in_models_declare_their_roles() {
    let plant: Plant = Plant::from_text(
        "quarter-7dof.qov",
        include_str!("../../models/quarter-7dof.qov"),
    )
    .unwrap();
    let m = plant.model();
    let tyres: Vec<&str> = m
        .tyres()
        .iter()
        .map(|t| m.elements[t.spring].name.as_str())
        .collect();
    assert_eq!(tyres, vec!["kt"]);
    assert_eq!(m.comfort_points(), vec!["zst", "z1"]);
    assert_eq!(m.travel_limit(), Some(0.025));
    assert_eq!(m.roles.suspension, vec![0]);
    for (name, text) in [
        (
            "quarter-2dof",
            include_str!("../../models/quarter-2dof.qov"),
        ),
        (
            "quarter-3dof",
            include_str!("../../models/quarter-3dof.qov"),
        ),
        ("half-car", include_str!("../../models/half-car.qov")),
        ("full-car", include_str!("../../models/full-car.qov")),
        (
            "full-car-passenger",
            include_str!("../../models/full-car-passenger.qov"),
        ),
    ] {
        let p: Plant = Plant::from_text(name, text).unwrap();
        let m = p.model();
        assert_eq!(m.tyres().len(), m.roads.len(), "{name}");
        assert_eq!(m.roles.travel.len(), m.actuators.len(), "{name}");
        assert_eq!(m.roles.suspension.len(), m.actuators.len(), "{name}");
        assert!(!m.roles.comfort.is_empty(), "{name}");
    }
}
