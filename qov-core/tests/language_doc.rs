//! `docs/qov-language.md` against the implementation: its complete example loads, and the conventions it
//! states (state order, implicit outputs, lever arms, actuator and force signs, delays) hold for it.

use qov_core::assembly::{SymbolicSystem, assemble};
use std::collections::BTreeMap;

const DOC: &str = include_str!("../../docs/qov-language.md");

/// The first ```qov block after the heading "## A complete example".
fn complete_example() -> &'static str {
    let section = &DOC[DOC
        .find("## A complete example")
        .expect("the doc has a complete example")..];
    let start = section
        .find("```qov\n")
        .expect("a qov block in the example section")
        + "```qov\n".len();
    let end = section[start..].find("```").expect("the block is closed");
    &section[start..start + end]
}

fn system() -> (qov_core::Model, SymbolicSystem) {
    let model = qov_core::load("half-car.qov", complete_example())
        .unwrap_or_else(|d| panic!("{}", d.render()));
    let sys = assemble(&model).expect("the example assembles");
    (model, sys)
}

/// Row `row` (by name) of a matrix as column name -> entry text.
fn row(
    m: &qov_core::assembly::SymMatrix,
    rows: &[String],
    cols: &[String],
    row: &str,
) -> BTreeMap<String, String> {
    let r = rows
        .iter()
        .position(|n| n == row)
        .unwrap_or_else(|| panic!("no row {row}"));
    (0..m.cols())
        .filter(|&c| !m.get(r, c).is_zero())
        .map(|c| (cols[c].clone(), m.get(r, c).to_text()))
        .collect()
}

fn map(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
    pairs
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

#[test]
fn the_complete_example_loads() {
    let (model, sys) = system();
    assert_eq!(model.name, "half_car");
    assert_eq!(
        sys.states,
        [
            "zb",
            "zb_dot",
            "theta",
            "theta_dot",
            "zuf",
            "zuf_dot",
            "zur",
            "zur_dot"
        ]
    );
    assert_eq!(sys.controls, ["ff"]);
    assert_eq!(sys.roads, ["zrf", "zrr"]);
    assert_eq!(
        sys.outputs,
        [
            "zb",
            "theta",
            "zuf",
            "zur",
            "front_deflection",
            "front_tyre_force",
            "body_acceleration",
            "pitch_rate"
        ]
    );
}

#[test]
fn the_rear_road_is_delayed_by_the_wheelbase_over_the_speed() {
    let (model, _) = system();
    let values = model.default_values();
    let value = |n: &str| values[model.parameter_index(n).unwrap()];
    assert!(model.roads[0].delay.is_none());
    let delay = model.roads[1].delay.as_ref().expect("zrr has a delay");
    let got = delay.evaluate(&value);
    let want = (1.2 + 1.5) / 20.0;
    assert!(
        (got - want).abs() <= 1e-15 * want,
        "delay {got} s, expected {want} s"
    );
}

#[test]
fn the_stated_sign_conventions_hold() {
    let (_, sys) = system();
    let (states, outputs) = (&sys.states, &sys.outputs);
    // deflection(front, front_wheel) = zb + a*theta - zuf (pitch nose up: the front point rises by a*theta).
    assert_eq!(
        row(&sys.c, outputs, states, "front_deflection"),
        map(&[("zb", "1"), ("theta", "a"), ("zuf", "-1")])
    );
    // force(ktf) for `spring ktf = kt front_wheel -- zrf` is kt*(zrf - zuf).
    assert_eq!(
        row(&sys.c, outputs, states, "front_tyre_force"),
        map(&[("zuf", "-kt")])
    );
    assert_eq!(
        row(&sys.dw, outputs, &sys.roads, "front_tyre_force"),
        map(&[("zrf", "kt")])
    );
    // The actuator pushes the upper end (the front point, at +a) with -ff and the wheel with +ff.
    assert_eq!(
        row(&sys.bu, states, &sys.controls, "zb_dot"),
        map(&[("ff", "-1/mb")])
    );
    assert_eq!(
        row(&sys.bu, states, &sys.controls, "theta_dot"),
        map(&[("ff", "-a/iy")])
    );
    assert_eq!(
        row(&sys.bu, states, &sys.controls, "zuf_dot"),
        map(&[("ff", "1/mu")])
    );
    assert_eq!(row(&sys.bu, states, &sys.controls, "zur_dot"), map(&[]));
    // velocity(theta) is the pitch rate state.
    assert_eq!(
        row(&sys.c, outputs, states, "pitch_rate"),
        map(&[("theta_dot", "1")])
    );
    // Lever arms give a symmetric K with the heave-pitch coupling a*ksp - b*ksp.
    assert!(sys.stiffness.is_symmetric());
    let k = sys.stiffness.get(0, 1).to_text().replace(' ', "");
    assert_eq!(k, "a*ksp-b*ksp", "K[zb, theta]");
}

/// The first ```qov block after the heading "## Coefficient expressions and derived parameters".
fn expressions_example() -> &'static str {
    let section = &DOC[DOC
        .find("## Coefficient expressions and derived parameters")
        .expect("the doc has a section on coefficient expressions")..];
    let start = section
        .find("```qov\n")
        .expect("a qov block in the section")
        + "```qov\n".len();
    let end = section[start..].find("```").expect("the block is closed");
    &section[start..start + end]
}

#[test]
fn the_coefficient_expression_example_loads_and_writes_its_expressions_out() {
    let model = qov_core::load("motion-ratio.qov", expressions_example())
        .unwrap_or_else(|d| panic!("{}", d.render()));
    let sys = assemble(&model).expect("the example assembles");
    // The derived parameter is no symbol: the parameters are the six plain ones.
    let names: Vec<&str> = model.parameters.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["ms", "mu", "ku", "cu", "mr", "kt"]);
    assert_eq!(model.derived[0].name, "ks");
    assert_eq!(sys.a.get(1, 0).to_text(), "-ku*mr^2/ms");
    assert_eq!(sys.a.get(3, 2).to_text(), "-(2*kt + ku*mr^2)/mu");
    assert_eq!(sys.a.get(3, 3).to_text(), "-cu*mr^2/mu");
    assert_eq!(sys.bw.get(3, 0).to_text(), "2*kt/mu");
    // At the defaults: ks = 28125 * 0.64 = 18000 N/m, the tyres 180000 N/m.
    let values = model.default_values();
    let ks = model.derived[0].value.value(&values);
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs();
    assert!(close(ks, 18000.0), "{ks}");
    let stiffness = qov_core::assembly::dense::assemble(&model, &values).stiffness;
    assert!(close(stiffness[(0, 0)], 18000.0), "{stiffness}");
    assert!(close(stiffness[(1, 1)], 18000.0 + 180000.0), "{stiffness}");
}

/// Every ```qov block of the section "## Elements in series: nodes".
fn node_examples() -> Vec<&'static str> {
    let start = DOC
        .find("## Elements in series: nodes")
        .expect("the doc has a section on nodes");
    let section = &DOC[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    section
        .split("```qov\n")
        .skip(1)
        .map(|b| &b[..b.find("```").expect("the block is closed")])
        .collect()
}

#[test]
fn every_series_layout_in_the_section_on_nodes_loads_with_the_states_it_states() {
    let examples = node_examples();
    assert_eq!(examples.len(), 5, "one block per layout");
    let states: Vec<Vec<String>> = examples
        .iter()
        .map(|text| {
            let model =
                qov_core::load("nodes.qov", text).unwrap_or_else(|d| panic!("{}", d.render()));
            let sys = assemble(&model).expect("the example assembles");
            assert_eq!(sys.states, model.state_names());
            sys.states
        })
        .collect();
    let tail = |i: usize| states[i][4.min(states[i].len())..].to_vec();
    assert_eq!(tail(0), ["isd_dot"]);
    assert_eq!(tail(1), ["tip", "tip_dot"]);
    assert_eq!(states[2], ["z", "z_dot", "joint"]);
    assert_eq!(tail(3), ["mount"]);
    assert_eq!(states[4], ["zs", "zs_dot", "zu", "zu_dot"]);
    // The series tyre is one spring of kt1*kt2/(kt1 + kt2).
    let model = qov_core::load("tyre.qov", examples[4]).unwrap();
    let sys = assemble(&model).unwrap();
    assert_eq!(
        sys.a.get(3, 2).to_text(),
        "-(ks*kt1 + ks*kt2 + kt1*kt2)/(kt1*mu + kt2*mu)"
    );
}

/// The first ```qov block after the heading "## Roles".
fn roles_example() -> &'static str {
    let section = &DOC[DOC
        .find("## Roles")
        .expect("the doc has a section on roles")..];
    let start = section.find("```qov\n").expect("a qov block") + "```qov\n".len();
    let end = section[start..].find("```").expect("the block is closed");
    &section[start..start + end]
}

#[test]
fn the_roles_example_loads_with_the_roles_it_states() {
    let model = qov_core::load("cab-seat.qov", roles_example())
        .unwrap_or_else(|d| panic!("{}", d.render()));
    assert!(model.tyres().is_empty());
    assert_eq!(model.comfort_points(), ["z_seat", "z_head"]);
    assert_eq!(model.travel_limit(), Some(0.04));
    assert_eq!(model.roles.suspension, [0]);
}
