//! The control laws in a batch: per-lane gains and the controllers' velocity measurements as rows over z.

use super::Lane;
use super::float::{Lanes, Real, max, min};
use super::pack::Rows;
use super::setup::Layout;
use crate::time::control::{Law, Measurement, SkyhookVariant, Suspension};
use nalgebra::DMatrix;

/// The per-lane law: force = sky_weight * skyhook + ground_weight * groundhook, then the limits.
#[derive(Debug, Clone, Copy)]
pub(super) struct Gains {
    pub(super) sky_gain: f64,
    pub(super) ground_gain: f64,
    pub(super) sky_weight: f64,
    pub(super) ground_weight: f64,
    pub(super) paper: bool,
    pub(super) semi_active: bool,
    pub(super) max_force: f64,
}

impl Gains {
    pub(super) fn of(s: &Suspension) -> Self {
        let (sky_gain, ground_gain, sky_weight, ground_weight, variant) = match *s.law() {
            Law::Passive => (0.0, 0.0, 0.0, 0.0, SkyhookVariant::Classical),
            Law::Skyhook { gain, variant } => (gain, 0.0, 1.0, 0.0, variant),
            Law::Groundhook { gain } => (0.0, gain, 0.0, 1.0, SkyhookVariant::Classical),
            Law::Hybrid {
                sky_gain,
                ground_gain,
                alpha,
                variant,
            } => (sky_gain, ground_gain, alpha, 1.0 - alpha, variant),
        };
        Gains {
            sky_gain,
            ground_gain,
            sky_weight,
            ground_weight,
            paper: variant == SkyhookVariant::Paper,
            semi_active: s.limits().semi_active,
            max_force: s.limits().max_force.unwrap_or(f64::INFINITY),
        }
    }
}

/// A measurement as a row over z.
pub(super) fn measurement_row(m: &Measurement, lay: Layout, row: &mut [f64]) {
    for &(i, c) in &m.states {
        row[i] += c;
    }
    for &(r, c) in &m.roads {
        if r < lay.nr {
            row[lay.rate() + r] += c;
        }
    }
}

/// The controller's measurements as rows over z: body then wheel velocity, per actuator.
pub(super) fn sensor_matrix(controller: &Suspension, lay: Layout) -> DMatrix<f64> {
    let width = lay.width();
    let mut m = DMatrix::zeros(2 * lay.nu, width);
    for (a, s) in controller.sensors().iter().enumerate() {
        let mut body = vec![0.0; width];
        let mut wheel = vec![0.0; width];
        measurement_row(&s.body_velocity, lay, &mut body);
        measurement_row(&s.wheel_velocity, lay, &mut wheel);
        for c in 0..width {
            m[(2 * a, c)] = body[c];
            m[(2 * a + 1, c)] = wheel[c];
        }
    }
    m
}

/// The lanes' controllers in a batch: their velocity measurements as rows over z and their laws as
/// per-lane gains, evaluated branch-free.
pub(super) struct Controls<T, const L: usize> {
    /// Whether every lane is passive (no force to compute).
    passive: bool,
    /// Body then wheel velocity per actuator, as rows over z.
    sensors: Rows<T, L>,
    /// The column of z each measurement is, when every one is a state: read in place of the product.
    columns: Option<Vec<usize>>,
    /// The measurements at the sample (when not read from z).
    measured: Vec<Lanes<T, L>>,
    sky_gain: [T; L],
    ground_gain: [T; L],
    sky_weight: [T; L],
    ground_weight: [T; L],
    max_force: [T; L],
    paper: [bool; L],
    semi: [bool; L],
}

impl<T: Real, const L: usize> Controls<T, L> {
    /// The controllers of `lanes`, over z laid out as `lay`.
    pub(super) fn new(lanes: &[Lane<'_>; L], lay: Layout) -> Self {
        let passive = lanes.iter().all(|r| *r.controller.law() == Law::Passive);
        // One matrix when every lane measures the same (a sweep over gains), then packed as shared.
        let same_sensors = lanes
            .iter()
            .all(|r| r.controller.sensors() == lanes[0].controller.sensors());
        let sensor_mats: Vec<DMatrix<f64>> = lanes
            .iter()
            .take(if same_sensors { 1 } else { L })
            .map(|run| sensor_matrix(run.controller, lay))
            .collect();
        let sensors = Rows::<T, L>::pack(std::array::from_fn(|l| {
            &sensor_mats[l.min(sensor_mats.len() - 1)]
        }));
        let columns = sensors.copied_columns();
        let gains: [Gains; L] = std::array::from_fn(|l| Gains::of(lanes[l].controller));
        let lane =
            |f: fn(&Gains) -> f64| -> [T; L] { std::array::from_fn(|l| T::of(f(&gains[l]))) };
        Controls {
            passive,
            measured: vec![Lanes([T::ZERO; L]); 2 * lay.nu],
            sensors,
            columns,
            sky_gain: lane(|g| g.sky_gain),
            ground_gain: lane(|g| g.ground_gain),
            sky_weight: lane(|g| g.sky_weight),
            ground_weight: lane(|g| g.ground_weight),
            max_force: lane(|g| g.max_force),
            paper: std::array::from_fn(|l| gains[l].paper),
            semi: std::array::from_fn(|l| gains[l].semi_active),
        }
    }

    /// Writes every lane's control forces at the sample z into z's control columns.
    #[inline(always)]
    pub(super) fn apply(&mut self, z: &mut [Lanes<T, L>], lay: Layout) {
        if self.passive {
            return;
        }
        if self.columns.is_none() {
            self.sensors.apply(z, &mut self.measured);
        }
        for a in 0..lay.nu {
            let (vs, vu) = match &self.columns {
                Some(c) => (z[c[2 * a]], z[c[2 * a + 1]]),
                None => (self.measured[2 * a], self.measured[2 * a + 1]),
            };
            let mut u = [T::ZERO; L];
            for l in 0..L {
                let rate = vs[l] - vu[l];
                let q = if self.paper[l] { vu[l] } else { rate };
                let sky = if vs[l] * q > T::ZERO {
                    self.sky_gain[l] * vs[l]
                } else {
                    T::ZERO
                };
                let ground = if -vu[l] * rate > T::ZERO {
                    -self.ground_gain[l] * vu[l]
                } else {
                    T::ZERO
                };
                let mut f = self.sky_weight[l] * sky + self.ground_weight[l] * ground;
                if self.semi[l] && f * rate < T::ZERO {
                    f = T::ZERO;
                }
                u[l] = min(max(f, -self.max_force[l]), self.max_force[l]);
            }
            z[lay.u() + a] = Lanes(u);
        }
    }
}
