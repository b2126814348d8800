//! A Modelica model of a qov model, for the Modelica Standard Library 4.x.
//!
//! - **Point-mass models** (every DOF a heave, no inerter) become a network of
//!   `Modelica.Mechanics.Translational` components: a `Components.Mass` per body, a `Components.Spring` or
//!   `Components.Damper` per element, `Components.Fixed` for the ground, a `Sources.Position` per road
//!   channel driven by a `RealInput`, and a `Sources.Force2` per actuator, all joined by `connect`.
//! - **Rigid bodies in pitch or roll** (half and full cars), and models with inerters (the MSL has no
//!   translational inerter), cannot be drawn with 1-D components: a spring at a lever arm moves with
//!   `zb + a*theta`, which no flange carries. Those become an equation-based model: `Real` DOFs, `der()`,
//!   and Newton's equations: the symbolic M, C, K and the forces of the actuators and roads.
//!
//! Either way the positions are displacements from static equilibrium, upward positive (no gravity, springs
//! at zero deflection), the inputs are the actuator forces and road displacements of `qov ss`, and the
//! outputs are the model's outputs in `qov ss` order.

mod components;
mod equations;
mod header;
mod names;

use super::Export;
use components::{Network, components};
use equations::equations;
use names::Names;

/// The Modelica package path of the translational components.
const TRANSLATIONAL: &str = "Modelica.Mechanics.Translational";

/// The Modelica model.
pub fn modelica(e: &Export<'_>) -> String {
    let mut names = Names::new(e.model);
    match Network::of(e.model) {
        Some(network) => components(e, &network, &mut names),
        None => equations(e, &mut names),
    }
}

#[cfg(test)]
mod tests {
    use super::header::{modelica_unit, unit_attribute};
    use super::names::{Names, identifier};
    use crate::model::units::Dimension;

    #[test]
    fn units_in_modelica_syntax() {
        assert_eq!(modelica_unit(Dimension::ONE), "1");
        assert_eq!(modelica_unit(Dimension::new(1, 2, -1)), "kg.m2.s-1");
        assert_eq!(unit_attribute("m/s^2"), "m/s2");
    }

    #[test]
    fn identifiers_avoid_keywords_and_each_other() {
        let builtin = crate::load(
            "t.qov",
            "param m = 1 kg\nparam k = 1 N/m\nmass end dof = der mass = m\nspring k end -- ground\n",
        )
        .expect("a valid model");
        let mut names = Names::new(&builtin);
        assert_eq!(names.claim("end"), "end_1");
        assert_eq!(names.claim("k"), "k_1");
        assert_eq!(names.claim("wheel"), "wheel");
        assert_eq!(names.claim("wheel"), "wheel_1");
        assert_eq!(identifier("my car"), "my_car");
        assert_eq!(identifier("2dof"), "_2dof");
    }
}
