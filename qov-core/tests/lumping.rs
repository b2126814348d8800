//! The 2- and 3-DOF baselines are lumped reductions of the 7-DOF model (paper-model.md, "Baselines"):
//! the same vehicle, so the same total mass and the same shared suspension and tyre values.
//! Tolerance: 1e-12 relative.

mod common;
use qov_core::Model;

const QUARTER_2DOF: &str = include_str!("../../models/quarter-2dof.qov");
const QUARTER_3DOF: &str = include_str!("../../models/quarter-3dof.qov");
const QUARTER_7DOF: &str = include_str!("../../models/quarter-7dof.qov");

use common::model as load;

fn value(model: &Model, name: &str) -> f64 {
    let i = model
        .parameter_index(name)
        .unwrap_or_else(|| panic!("{} has no parameter `{name}`", model.name));
    model.parameters[i].value
}

fn assert_close(what: &str, actual: f64, expected: f64) {
    assert!(
        (actual - expected).abs() <= 1e-12 * expected.abs(),
        "{what}: {actual}, expected {expected}"
    );
}

fn total_mass(model: &Model) -> f64 {
    model.total_mass(&model.default_values())
}

#[test]
fn reductions_carry_the_same_total_mass() {
    let seven = load("quarter-7dof", QUARTER_7DOF);
    let three = load("quarter-3dof", QUARTER_3DOF);
    let two = load("quarter-2dof", QUARTER_2DOF);
    let reference = total_mass(&seven);
    // Table 1: 6.184 + 12.65 + 10.76 + 21.16 + 25 + 325 + 40 kg.
    assert_close("7-DOF total mass", reference, 440.754);
    assert_close("3-DOF total mass", total_mass(&three), reference);
    assert_close("2-DOF total mass", total_mass(&two), reference);
    assert_eq!(
        (seven.dof_count(), three.dof_count(), two.dof_count()),
        (7, 3, 2)
    );
}

#[test]
fn lumped_masses_are_the_sums_they_claim() {
    let seven = load("quarter-7dof", QUARTER_7DOF);
    let passenger: f64 = ["m1", "m2", "m3", "m4"]
        .iter()
        .map(|m| value(&seven, m))
        .sum();
    let three = load("quarter-3dof", QUARTER_3DOF);
    assert_close(
        "3-DOF mseat = mst + passenger",
        value(&three, "mseat"),
        value(&seven, "mst") + passenger,
    );
    let two = load("quarter-2dof", QUARTER_2DOF);
    assert_close(
        "2-DOF ms = msp + mst + passenger",
        value(&two, "ms"),
        value(&seven, "msp") + value(&seven, "mst") + passenger,
    );
}

#[test]
fn shared_suspension_and_tyre_values_are_equal() {
    let seven = load("quarter-7dof", QUARTER_7DOF);
    let three = load("quarter-3dof", QUARTER_3DOF);
    let two = load("quarter-2dof", QUARTER_2DOF);
    for name in ["kt", "ksp", "csp", "mu", "csky"] {
        for reduced in [&three, &two] {
            assert_close(
                &format!("{} {name}", reduced.name),
                value(reduced, name),
                value(&seven, name),
            );
        }
    }
    for name in ["kst", "cst", "msp"] {
        assert_close(
            &format!("3-DOF {name}"),
            value(&three, name),
            value(&seven, name),
        );
    }
}
