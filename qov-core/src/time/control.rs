//! Controllers for the actuator inputs: passive, skyhook, groundhook and hybrid, reading named measurements.
//!
//! A controller never indexes the state vector by hand. [`ActuatorSensors::resolve`] reads each actuator's
//! two ends from the model (`actuator fd chassis -- wheel`: the upper end is the body the force pushes
//! down, the lower end the one it pushes up) and turns their kinematics into linear combinations of the
//! velocity states (and road velocities, for an end on a road), once, at the parameter values. So the
//! same law works per corner on a half or full car, where the ends are points at lever arms.
//!
//! Sign convention (the paper's, and the model language's): an actuator applies -u on its upper end and
//! +u on its lower end. With vs the upper (body) velocity and vu the lower (wheel) velocity, a positive
//! u = c vs pushes the body down while it moves up: a damper to the sky. The actuator's power into the
//! bodies is -u vs + u vu = -u (vs - vu), so it only dissipates while u (vs - vu) >= 0: the semi-active
//! constraint.

use std::sync::Arc;

use crate::model::{Kinematics, Model};

/// Why a controller could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A gain, weight or limit is out of range.
    #[error("controller setting `{name}` must be {requirement}, found {value}")]
    InvalidSetting {
        /// The setting (`csky`, `alpha`, ...).
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A feedback law needs an actuator and the model has none.
    #[error(
        "model `{model}` has no actuator, so the `{law}` controller has nothing to drive; use `passive` or add an `actuator` line"
    )]
    NoActuator {
        /// The model's name.
        model: String,
        /// The law asked for.
        law: &'static str,
    },
    /// The controller was built for another model.
    #[error("the controller drives {expected} actuators but the model has {found}")]
    ActuatorCount {
        /// Actuators the controller knows.
        expected: usize,
        /// Actuators of the model.
        found: usize,
    },
}

/// A linear measurement: a weighted sum of states and road velocities.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measurement {
    /// (state index, coefficient).
    pub states: Vec<(usize, f64)>,
    /// (road channel, coefficient) on the road velocities.
    pub roads: Vec<(usize, f64)>,
}

impl Measurement {
    /// The velocity of a place with kinematics `k`, at parameter values `values` (declaration order).
    pub fn velocity(model: &Model, values: &[f64], k: &Kinematics) -> Self {
        let lookup = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
        Measurement {
            states: k
                .dofs
                .iter()
                .map(|(j, c)| (2 * j + 1, c.evaluate(&lookup)))
                .filter(|(_, c)| *c != 0.0)
                .collect(),
            roads: k.road.map(|r| vec![(r, 1.0)]).unwrap_or_default(),
        }
    }

    /// Its value for state `x` and road velocities `road_rates` (empty slices read as 0).
    #[inline]
    pub fn value(&self, x: &[f64], road_rates: &[f64]) -> f64 {
        let mut v = 0.0;
        for &(i, c) in &self.states {
            v += c * x[i];
        }
        for &(r, c) in &self.roads {
            if let Some(rate) = road_rates.get(r) {
                v += c * rate;
            }
        }
        v
    }
}

/// The measurements a suspension controller reads for one actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorSensors {
    /// The actuator's name (e.g. `fd`).
    pub name: String,
    /// Velocity of the upper end (the body: chassis velocity vs), m/s.
    pub body_velocity: Measurement,
    /// Velocity of the lower end (the wheel: vu), m/s.
    pub wheel_velocity: Measurement,
}

impl ActuatorSensors {
    /// One set per actuator of `model`, at parameter values `values` (declaration order).
    pub fn resolve(model: &Model, values: &[f64]) -> Vec<Self> {
        model
            .actuators
            .iter()
            .map(|a| ActuatorSensors {
                name: a.name.clone(),
                body_velocity: Measurement::velocity(model, values, &a.upper.kinematics),
                wheel_velocity: Measurement::velocity(model, values, &a.lower.kinematics),
            })
            .collect()
    }

    /// The measurements at a state.
    #[inline]
    pub fn read(&self, x: &[f64], road_rates: &[f64]) -> Reading {
        Reading {
            body_velocity: self.body_velocity.value(x, road_rates),
            wheel_velocity: self.wheel_velocity.value(x, road_rates),
        }
    }
}

/// The measurements of one actuator at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reading {
    /// vs, m/s.
    pub body_velocity: f64,
    /// vu, m/s.
    pub wheel_velocity: f64,
}

impl Reading {
    /// The suspension deflection rate vs - vu, m/s.
    pub fn deflection_rate(&self) -> f64 {
        self.body_velocity - self.wheel_velocity
    }
}

/// Computes the actuator forces from the state; called once per step, the force held over the step.
pub trait Controller {
    /// Writes the force of every actuator (N, the model's actuator order) at time `t` for state `x` and
    /// road velocities `road_rates`.
    fn forces(&mut self, t: f64, x: &[f64], road_rates: &[f64], u: &mut [f64]);
}

/// No actuator force: the passive suspension.
#[derive(Debug, Clone, Copy, Default)]
pub struct Passive;

impl Controller for Passive {
    fn forces(&mut self, _t: f64, _x: &[f64], _road_rates: &[f64], u: &mut [f64]) {
        u.fill(0.0);
    }
}

/// The two readings of the paper's skyhook law, Eq. (12) (docs/paper-model.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkyhookVariant {
    /// As the paper's extracted text reads: fd = csky vs when vs vu > 0, else 0.
    Paper,
    /// Karnopp's classical on-off skyhook: fd = csky vs when vs (vs - vu) > 0, else 0.
    Classical,
}

impl Default for SkyhookVariant {
    /// The variant that reproduces the paper's time-domain findings, as measured by
    /// `models/tests/paper_time_domain.rs` on quarter-7dof with the 3 cm bump at csky = 5000 Ns/m
    /// (RK4, dt = 1e-4 s, 5 s):
    ///
    /// - both variants lower the overshoot and the 2 % settling time of every sprung mass's
    ///   displacement (settling -60 to -72 % classical, -56 % paper) and keep the tyre on the road;
    /// - the paper's "chassis acceleration gets worse with skyhook" holds only for the classical
    ///   variant: its chassis acceleration peak rises from 2.51 to 2.92 m/s^2 (+16 %), while the paper
    ///   variant's falls to 1.77 m/s^2 (-30 %);
    /// - the paper's "suspension deflection stays within +-2.5 cm" holds only for the classical
    ///   variant ([-2.24, 1.35] cm against passive [-2.24, 1.95] cm); the paper variant, which keeps
    ///   pushing while body and wheel move the same way, compresses the suspension to -2.66 cm.
    ///
    /// So the classical (Karnopp) on-off skyhook is the default.
    fn default() -> Self {
        SkyhookVariant::Classical
    }
}

impl SkyhookVariant {
    /// The force of this variant with gain `gain` for a reading.
    #[inline]
    pub fn force(self, gain: f64, r: &Reading) -> f64 {
        let vs = r.body_velocity;
        let on = match self {
            SkyhookVariant::Paper => vs * r.wheel_velocity > 0.0,
            SkyhookVariant::Classical => vs * r.deflection_rate() > 0.0,
        };
        if on { gain * vs } else { 0.0 }
    }

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SkyhookVariant::Paper => "paper",
            SkyhookVariant::Classical => "classical",
        }
    }
}

/// Groundhook (Valasek et al. 1997): a damper from the wheel to the ground, fd = -cgnd vu, switched on
/// only while it can be realised by the damper between body and wheel, -vu (vs - vu) > 0.
#[inline]
pub fn groundhook_force(gain: f64, r: &Reading) -> f64 {
    let vu = r.wheel_velocity;
    if -vu * r.deflection_rate() > 0.0 {
        -gain * vu
    } else {
        0.0
    }
}

/// A control law for one actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// No force.
    Passive,
    /// Skyhook with gain csky (Ns/m).
    Skyhook {
        /// csky, Ns/m.
        gain: f64,
        /// Which switching condition.
        variant: SkyhookVariant,
    },
    /// Groundhook with gain cgnd (Ns/m).
    Groundhook {
        /// cgnd, Ns/m.
        gain: f64,
    },
    /// Hybrid: alpha * skyhook + (1 - alpha) * groundhook (Ahmadian 2004).
    Hybrid {
        /// csky, Ns/m.
        sky_gain: f64,
        /// cgnd, Ns/m.
        ground_gain: f64,
        /// Weight of the skyhook part, 0 to 1.
        alpha: f64,
        /// The skyhook part's switching condition.
        variant: SkyhookVariant,
    },
}

impl Law {
    /// The law's name on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Passive => "passive",
            Law::Skyhook { .. } => "skyhook",
            Law::Groundhook { .. } => "groundhook",
            Law::Hybrid { .. } => "hybrid",
        }
    }

    /// The force for a reading, before limits.
    #[inline]
    pub fn force(&self, r: &Reading) -> f64 {
        match *self {
            Law::Passive => 0.0,
            Law::Skyhook { gain, variant } => variant.force(gain, r),
            Law::Groundhook { gain } => groundhook_force(gain, r),
            Law::Hybrid {
                sky_gain,
                ground_gain,
                alpha,
                variant,
            } => {
                alpha * variant.force(sky_gain, r)
                    + (1.0 - alpha) * groundhook_force(ground_gain, r)
            }
        }
    }

    fn validate(&self) -> Result<(), ControlError> {
        let gain = |name: &'static str, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(ControlError::InvalidSetting {
                    name,
                    value,
                    requirement: "a finite, non-negative damping coefficient (Ns/m)",
                })
            }
        };
        match *self {
            Law::Passive => Ok(()),
            Law::Skyhook { gain: g, .. } => gain("csky", g),
            Law::Groundhook { gain: g } => gain("cgnd", g),
            Law::Hybrid {
                sky_gain,
                ground_gain,
                alpha,
                ..
            } => {
                gain("csky", sky_gain)?;
                gain("cgnd", ground_gain)?;
                if (0.0..=1.0).contains(&alpha) {
                    Ok(())
                } else {
                    Err(ControlError::InvalidSetting {
                        name: "alpha",
                        value: alpha,
                        requirement: "between 0 (pure groundhook) and 1 (pure skyhook)",
                    })
                }
            }
        }
    }
}

/// Limits applied to every law's force.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// The semi-active constraint: the damper can only dissipate, so a force with u (vs - vu) < 0 is
    /// replaced by 0.
    pub semi_active: bool,
    /// Saturation: |u| is clipped to this (N).
    pub max_force: Option<f64>,
}

impl Limits {
    /// Applies the limits to a force.
    #[inline]
    pub fn apply(&self, force: f64, r: &Reading) -> f64 {
        let mut f = force;
        if self.semi_active && f * r.deflection_rate() < 0.0 {
            f = 0.0;
        }
        if let Some(max) = self.max_force {
            f = f.clamp(-max, max);
        }
        f
    }
}

/// A law with limits, driving every actuator of a model from its own measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct Suspension {
    law: Law,
    limits: Limits,
    sensors: Arc<[ActuatorSensors]>,
}

impl Suspension {
    /// The law `law` with `limits` on every actuator of `model`, at parameter values `values`.
    pub fn new(
        model: &Model,
        values: &[f64],
        law: Law,
        limits: Limits,
    ) -> Result<Self, ControlError> {
        Self::with_sensors(
            model,
            law,
            limits,
            ActuatorSensors::resolve(model, values).into(),
        )
    }

    /// [`Suspension::new`] with the measurements `sensors` already resolved ([`ActuatorSensors::resolve`]
    /// for `model`), shared with other suspensions: runs that differ only in their law or limits.
    pub fn with_sensors(
        model: &Model,
        law: Law,
        limits: Limits,
        sensors: Arc<[ActuatorSensors]>,
    ) -> Result<Self, ControlError> {
        law.validate()?;
        if let Some(max) = limits.max_force
            && !(max.is_finite() && max > 0.0)
        {
            return Err(ControlError::InvalidSetting {
                name: "max_force",
                value: max,
                requirement: "a positive force (N)",
            });
        }
        if law != Law::Passive && model.actuators.is_empty() {
            return Err(ControlError::NoActuator {
                model: model.name.clone(),
                law: law.name(),
            });
        }
        if sensors.len() != model.actuators.len() {
            return Err(ControlError::ActuatorCount {
                expected: sensors.len(),
                found: model.actuators.len(),
            });
        }
        Ok(Suspension {
            law,
            limits,
            sensors,
        })
    }

    /// The law.
    pub fn law(&self) -> &Law {
        &self.law
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The resolved measurements, one set per actuator.
    pub fn sensors(&self) -> &[ActuatorSensors] {
        &self.sensors
    }
}

impl Controller for Suspension {
    #[inline]
    fn forces(&mut self, _t: f64, x: &[f64], road_rates: &[f64], u: &mut [f64]) {
        for (s, f) in self.sensors.iter().zip(u.iter_mut()) {
            let r = s.read(x, road_rates);
            *f = self.limits.apply(self.law.force(&r), &r);
        }
    }
}

/// `skyhook (classical, csky 5000 Ns/m, semi-active, |force| <= 300 N)`: a law and its limits in the
/// words the command line and a sweep's header use.
pub fn describe(law: &Law, limits: &Limits) -> String {
    let mut parts = Vec::new();
    match *law {
        Law::Passive => return "passive".into(),
        Law::Skyhook { gain, variant } => {
            parts.push(variant.name().to_string());
            parts.push(format!("csky {gain} Ns/m"));
        }
        Law::Groundhook { gain } => parts.push(format!("cgnd {gain} Ns/m")),
        Law::Hybrid {
            sky_gain,
            ground_gain,
            alpha,
            variant,
        } => {
            parts.push(format!("alpha {alpha}"));
            parts.push(format!("{} csky {sky_gain} Ns/m", variant.name()));
            parts.push(format!("cgnd {ground_gain} Ns/m"));
        }
    }
    if limits.semi_active {
        parts.push("semi-active".into());
    }
    if let Some(m) = limits.max_force {
        parts.push(format!("|force| <= {m} N"));
    }
    format!("{} ({})", law.name(), parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reading(vs: f64, vu: f64) -> Reading {
        Reading {
            body_velocity: vs,
            wheel_velocity: vu,
        }
    }

    #[test]
    fn skyhook_variants_switch_on_their_conditions() {
        // Body and wheel moving up together, the body faster: both variants are on.
        let r = reading(0.2, 0.1);
        assert_eq!(SkyhookVariant::Paper.force(5000.0, &r), 1000.0);
        assert_eq!(SkyhookVariant::Classical.force(5000.0, &r), 1000.0);
        // Both up, the wheel faster: the paper's variant stays on, the classical one is off.
        let r = reading(0.1, 0.3);
        assert_eq!(SkyhookVariant::Paper.force(5000.0, &r), 500.0);
        assert_eq!(SkyhookVariant::Classical.force(5000.0, &r), 0.0);
        // Body up, wheel down: only the classical variant is on.
        let r = reading(0.1, -0.3);
        assert_eq!(SkyhookVariant::Paper.force(5000.0, &r), 0.0);
        assert_eq!(SkyhookVariant::Classical.force(5000.0, &r), 500.0);
    }

    #[test]
    fn limits_enforce_dissipation_and_saturation() {
        let limits = Limits {
            semi_active: true,
            max_force: Some(300.0),
        };
        // u (vs - vu) < 0: the damper would have to push energy in.
        assert_eq!(limits.apply(500.0, &reading(0.1, 0.3)), 0.0);
        assert_eq!(limits.apply(500.0, &reading(0.3, 0.1)), 300.0);
        assert_eq!(limits.apply(-500.0, &reading(0.1, 0.3)), -300.0);
        // Groundhook is dissipative by construction.
        for (vs, vu) in [(0.1, 0.3), (0.3, 0.1), (-0.2, 0.4), (0.2, -0.4)] {
            let r = reading(vs, vu);
            assert!(groundhook_force(4000.0, &r) * r.deflection_rate() >= 0.0);
        }
    }
}
