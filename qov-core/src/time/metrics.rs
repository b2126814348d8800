//! Time-domain metrics of simulated outputs: peak, overshoot, settling time, RMS, ride and road holding.
//!
//! Definitions (all over every sample of the run, the initial and the final state included; reduced
//! on the fly by [`crate::study::MetricsReducer`], or from a recorded trajectory by [`compute`]):
//!
//! - `peak` is the largest absolute value, `peak_to_peak` max - min, `rms` the root mean square.
//! - For a bump or step road of height h starting at t0, every output has a quasi-static reference
//!   g h, with g its static gain to the road (from -C A^-1 Bw + Dw: 1 for a body's displacement, 0 for a
//!   deflection or an acceleration), and a final value g h_final (h for a step, 0 after a bump).
//!   - `overshoot` (displacement and deflection outputs only, in metres of road) is the largest excursion
//!     beyond the reference in the input's direction, as a fraction of h: max s (y - g h) / |h|, s = sign h.
//!     For a step this is the classical overshoot; for a bump it says how far the output rises above
//!     the quasi-static response to the bump's top (negative when it stays below it).
//!   - `settling_time` is the time from t0 after which the output stays within a band around its final
//!     value: 2 % of |h| for displacements and deflections, 2 % of the output's own largest deviation for
//!     other outputs; `null` if it has not settled by the end of the run, 0 if it never left the band.
//!   - For other roads, and for a run that ends before the bump or step starts, both are `null` (the
//!     simulation entry points refuse such a run: [`crate::time::run::check`]).
//! - `peak_acceleration` and `rms_acceleration` are those of the output's own second derivative, for
//!   outputs that are displacements or deflections of bodies (a DOF's displacement gives that DOF's
//!   acceleration); `null` for the others.
//! - `suspension_deflection` is the range over the run of every deflection declared with a travel limit
//!   (`role travel NAME limit = 25 mm`): an actuator's stroke, its upper end's displacement minus its
//!   lower end's (zsp - zu for the quarter models), or a deflection output. `within_limit` says whether
//!   each stayed within its own limit; `limit` is the tightest. `null` without a travel role.
//! - Tyre load: every spring declared `role tyre` (a spring from a body to a road) is a tyre. Its dynamic load is k (z_road - z_body)
//!   (plus c (v_road - v_body) for a damper between the same two places), compression positive; its
//!   static load is the spring force under gravity (g = 9.80665 m/s^2 on every body's mass), from the
//!   static deflection K q = -M g: for a quarter model this is the total mass times g. The tyre would
//!   leave the road when static + dynamic load < 0 (the linear model itself keeps it attached).
//! - `iso2631` is the ISO 2631-1 Wk evaluation of the vertical acceleration at the first comfort point
//!   declared (`role comfort seat`), or at the DOF the run names; `null` without either.

use crate::lang::diagnostic::UnknownName;
use crate::model::Model;
use crate::study::Reduction;
use crate::system::NumericSystem;
use crate::time::iso2631::Evaluation;
use crate::time::road::Transient;
use crate::time::simulate::Trajectory;
use serde::Serialize;
use serde::ser::SerializeMap;

/// Standard gravity, m/s^2.
pub const GRAVITY: f64 = 9.806_65;

/// The suspension deflection limit of the paper's criterion 4, m (the built-in models declare it).
pub const DEFLECTION_LIMIT: f64 = 0.025;

/// The settling band, as a fraction.
pub const SETTLING_BAND: f64 = 0.02;

/// Name-value pairs serialised as a JSON object in their order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Named<T>(pub Vec<(String, T)>);

impl<T> Named<T> {
    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<&T> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
}

impl<T: Serialize> Serialize for Named<T> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// The metrics of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputMetrics {
    /// Largest absolute value.
    pub peak: f64,
    /// Largest value.
    pub max: f64,
    /// Smallest value.
    pub min: f64,
    /// max - min.
    pub peak_to_peak: f64,
    /// Root mean square.
    pub rms: f64,
    /// Overshoot as a fraction of the bump or step height (see the module documentation).
    pub overshoot: Option<f64>,
    /// 2 % settling time from the input's start, s.
    pub settling_time: Option<f64>,
    /// Largest absolute acceleration of the output, m/s^2.
    pub peak_acceleration: Option<f64>,
    /// RMS acceleration of the output, m/s^2.
    pub rms_acceleration: Option<f64>,
}

/// The suspension deflection's range against the limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeflectionMetrics {
    /// Smallest deflection (largest compression), m.
    pub min: f64,
    /// Largest deflection (largest extension), m.
    pub max: f64,
    /// Largest absolute deflection, m.
    pub peak: f64,
    /// The limit, m.
    pub limit: f64,
    /// Whether -limit <= deflection <= limit throughout.
    pub within_limit: bool,
    /// The deflections measured: one per actuator (`upper - lower`), or the model's
    /// `suspension_deflection` output.
    pub measured: Vec<String>,
}

/// Dynamic tyre load against the static load.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TyreLoad {
    /// Static load under gravity, N (compression positive).
    pub static_load: f64,
    /// Largest absolute dynamic load, N.
    pub max_dynamic_load: f64,
    /// Largest |dynamic| / static.
    pub max_load_ratio: f64,
    /// RMS dynamic / static.
    pub rms_load_ratio: f64,
    /// Smallest total (static + dynamic) load, N.
    pub min_total_load: f64,
    /// Whether the total load went below zero: the tyre would leave the road.
    pub leaves_road: bool,
    /// When it first would, s.
    pub lift_off_time: Option<f64>,
}

/// The ISO 2631-1 evaluation and where it was taken.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comfort {
    /// The DOF whose acceleration was weighted.
    pub location: String,
    /// The evaluation.
    #[serde(flatten)]
    pub evaluation: Evaluation,
}

/// Everything measured on one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Per output, in the model's output order.
    pub metrics: Named<OutputMetrics>,
    /// Suspension deflection range; `null` when the model has neither an actuator nor a
    /// `suspension_deflection` output.
    pub suspension_deflection: Option<DeflectionMetrics>,
    /// Comfort at the seat.
    pub iso2631: Option<Comfort>,
    /// Largest absolute actuator force, N.
    pub max_force: f64,
    /// Per tyre (a spring declared `role tyre`), by element name.
    pub tyre_load: Named<TyreLoad>,
}

impl Metrics {
    /// The metrics of output `name`, or an error naming the outputs there are.
    pub fn output(&self, name: &str) -> Result<&OutputMetrics, UnknownName> {
        self.metrics.get(name).ok_or_else(|| {
            UnknownName::new(
                "output",
                name,
                self.metrics.0.iter().map(|(n, _)| n.as_str()),
            )
        })
    }

    /// The load metrics of tyre `name` (a `role tyre` spring, by element name).
    pub fn tyre(&self, name: &str) -> Result<&TyreLoad, UnknownName> {
        self.tyre_load.get(name).ok_or_else(|| {
            UnknownName::new(
                "tyre",
                name,
                self.tyre_load.0.iter().map(|(n, _)| n.as_str()),
            )
        })
    }
}

/// What the metrics need besides the trajectory.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// The model.
    pub model: &'a Model,
    /// Parameter values in declaration order.
    pub values: &'a [f64],
    /// The numeric system at those values.
    pub numeric: &'a NumericSystem,
    /// The bump or step, if the road is one.
    pub transient: Option<Transient>,
    /// The DOF to evaluate comfort at (default: see the module documentation).
    pub comfort_dof: Option<&'a str>,
}

/// Static gain of every output to a unit height on every road channel (None if A is singular).
pub(crate) fn static_gains(numeric: &NumericSystem) -> Option<Vec<f64>> {
    let n = numeric.a.nrows();
    let w = nalgebra::DVector::from_element(numeric.bw.ncols(), 1.0);
    let rhs = -(&numeric.bw * &w);
    let x = if n == 0 {
        nalgebra::DVector::zeros(0)
    } else {
        numeric.a.clone().lu().solve(&rhs)?
    };
    let y = &numeric.c * x + &numeric.dw * w;
    Some(y.iter().copied().collect())
}

/// The DOF comfort is evaluated at by default: the first declared comfort point (`role comfort`).
pub fn comfort_dof(model: &Model) -> Option<usize> {
    model.roles.comfort.first().copied()
}

/// Computes every metric of a recorded run: its rows fed, in order, through the online reduction a
/// run that records nothing uses ([`crate::study::MetricsReducer`]), so both give the same numbers.
/// Settling and lift-off times count the rows `trajectory.interval` apart from the first.
pub fn compute(ctx: &Context<'_>, trajectory: &Trajectory) -> Metrics {
    let mut reduction = Reduction::everything(ctx, trajectory.interval);
    for i in 0..trajectory.len() {
        reduction.observe(&trajectory.row(i));
    }
    reduction.metrics(ctx.model)
}
