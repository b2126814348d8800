//! The metrics of a study: their names, what each measures, and the selection a study computes.

use crate::lang::diagnostic::did_you_mean;
use crate::model::{DofKind, Kinematics, Measure, Model};
use crate::study::StudyError;
use crate::time::iso2631::{WK, WeightingFilter};
use crate::time::metrics::comfort_dof;

/// A statistic of one output over the run (see [`crate::time::metrics::OutputMetrics`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// Largest absolute value.
    Peak,
    /// Largest value.
    Max,
    /// Smallest value.
    Min,
    /// max - min.
    PeakToPeak,
    /// Root mean square.
    Rms,
    /// Overshoot as a fraction of the bump or step height.
    Overshoot,
    /// 2 % settling time from the input's start, s.
    SettlingTime,
    /// Largest absolute acceleration.
    PeakAcceleration,
    /// RMS acceleration.
    RmsAcceleration,
}

const STATISTICS: [(&str, Statistic); 9] = [
    ("peak", Statistic::Peak),
    ("max", Statistic::Max),
    ("min", Statistic::Min),
    ("peak_to_peak", Statistic::PeakToPeak),
    ("rms", Statistic::Rms),
    ("overshoot", Statistic::Overshoot),
    ("settling_time", Statistic::SettlingTime),
    ("peak_acceleration", Statistic::PeakAcceleration),
    ("rms_acceleration", Statistic::RmsAcceleration),
];

/// A statistic of the suspension deflection (see [`crate::time::metrics::DeflectionMetrics`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SuspensionStatistic {
    /// Smallest deflection, m.
    Min,
    /// Largest deflection, m.
    Max,
    /// Largest absolute deflection, m.
    Peak,
    /// max - min, m.
    Range,
}

const SUSPENSION: [(&str, SuspensionStatistic); 4] = [
    ("min", SuspensionStatistic::Min),
    ("max", SuspensionStatistic::Max),
    ("peak", SuspensionStatistic::Peak),
    ("range", SuspensionStatistic::Range),
];

/// An ISO 2631-1 value (see [`crate::time::iso2631::Evaluation`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ComfortStatistic {
    /// Overall weighted r.m.s. acceleration, m/s^2.
    AW,
    /// Peak of the weighted signal over a_w.
    CrestFactor,
    /// Maximum transient vibration value, m/s^2.
    Mtvv,
    /// Fourth-power vibration dose value, m/s^1.75.
    Vdv,
}

const COMFORT: [(&str, ComfortStatistic); 4] = [
    ("a_w", ComfortStatistic::AW),
    ("crest_factor", ComfortStatistic::CrestFactor),
    ("mtvv", ComfortStatistic::Mtvv),
    ("vdv", ComfortStatistic::Vdv),
];

/// A tyre-load value (see [`crate::time::metrics::TyreLoad`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TyreStatistic {
    /// Static load under gravity, N.
    StaticLoad,
    /// Largest absolute dynamic load, N.
    MaxDynamicLoad,
    /// RMS dynamic load, N.
    RmsDynamicLoad,
    /// Largest |dynamic| / static.
    MaxLoadRatio,
    /// RMS dynamic / static.
    RmsLoadRatio,
    /// Smallest total load, N.
    MinTotalLoad,
    /// When the total load first goes below zero, s.
    LiftOffTime,
}

const TYRE: [(&str, TyreStatistic); 7] = [
    ("static_load", TyreStatistic::StaticLoad),
    ("max_dynamic_load", TyreStatistic::MaxDynamicLoad),
    ("rms_dynamic_load", TyreStatistic::RmsDynamicLoad),
    ("max_load_ratio", TyreStatistic::MaxLoadRatio),
    ("rms_load_ratio", TyreStatistic::RmsLoadRatio),
    ("min_total_load", TyreStatistic::MinTotalLoad),
    ("lift_off_time", TyreStatistic::LiftOffTime),
];

/// What one metric measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// A statistic of an output (index into [`Model::outputs`]).
    Output {
        /// The output.
        output: usize,
        /// The statistic.
        statistic: Statistic,
    },
    /// A statistic of the suspension deflection.
    Suspension(SuspensionStatistic),
    /// An ISO 2631-1 value at the comfort DOF.
    Comfort(ComfortStatistic),
    /// The largest absolute actuator force, N.
    MaxForce,
    /// A tyre-load value of a `role tyre` spring (index into [`Model::elements`]).
    Tyre {
        /// The spring.
        element: usize,
        /// The value.
        statistic: TyreStatistic,
    },
}

const PREFIXES: [&str; 4] = ["suspension", "iso2631", "max_force", "tyre_load"];

/// `did you mean `x`?` for a near name: within the edit distance of [`did_you_mean`], else two
/// neighbouring characters swapped (`kps` for `ksp`), else the one name the text begins
/// (`peak_acc` for `peak_acceleration`).
pub fn suggest<'a>(what: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let all: Vec<&str> = candidates.into_iter().collect();
    let swapped = |c: &str| {
        let (a, b): (Vec<char>, Vec<char>) = (what.chars().collect(), c.chars().collect());
        a.len() == b.len()
            && (0..a.len().saturating_sub(1)).any(|i| {
                a[i] != a[i + 1]
                    && a[i] == b[i + 1]
                    && a[i + 1] == b[i]
                    && a[..i] == b[..i]
                    && a[i + 2..] == b[i + 2..]
            })
    };
    did_you_mean(what, all.iter().copied())
        .or_else(|| {
            all.iter()
                .find(|c| swapped(c))
                .map(|c| format!("did you mean `{c}`?"))
        })
        .or_else(|| {
            let mut starts = all
                .iter()
                .filter(|c| !what.is_empty() && c.starts_with(what));
            match (starts.next(), starts.next()) {
                (Some(c), None) => Some(format!("did you mean `{c}`?")),
                _ => None,
            }
        })
}

/// `did you mean `x`? (one of a, b, c)`.
fn hint<'a>(what: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let all: Vec<&str> = candidates.collect();
    let h = suggest(what, all.iter().copied())
        .map(|h| format!("{h} "))
        .unwrap_or_default();
    format!("{h}(one of {})", all.join(", "))
}

fn lookup<T: Copy>(table: &[(&'static str, T)], name: &str) -> Option<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

fn names<'a, T>(table: &'a [(&'static str, T)]) -> impl Iterator<Item = &'static str> + 'a {
    table.iter().map(|(n, _)| *n)
}

fn is_length(model: &Model, k: &Kinematics) -> bool {
    k.dofs
        .iter()
        .all(|(j, _)| model.dofs[*j].kind == DofKind::Heave)
}

/// Whether an output is a length (a displacement or deflection of heave DOFs): overshoot applies.
pub(crate) fn output_is_length(model: &Model, measure: &Measure) -> bool {
    match measure {
        Measure::Displacement(p) => is_length(model, &p.kinematics),
        Measure::Deflection(p, q) => {
            is_length(model, &p.kinematics) && is_length(model, &q.kinematics)
        }
        _ => false,
    }
}

/// Whether an output has an acceleration: a displacement or deflection of bodies (no road end).
fn output_has_acceleration(measure: &Measure) -> bool {
    match measure {
        Measure::Displacement(p) => p.kinematics.road.is_none(),
        Measure::Deflection(p, q) => p.kinematics.road.is_none() && q.kinematics.road.is_none(),
        _ => false,
    }
}

/// Whether the model has a deflection with a declared travel limit to measure.
fn has_suspension(model: &Model) -> bool {
    !model.roles.travel.is_empty()
}

/// The DOF of the sprung mass: the body on the upper end of the first actuator declared
/// `role suspension`, else the heaviest body.
fn sprung_dof(model: &Model) -> Option<usize> {
    if let Some(&a) = model.roles.suspension.first()
        && let Some((j, _)) = model.actuators[a].upper.kinematics.dofs.first()
    {
        return model.bodies[model.dofs[*j].body].dofs.first().copied();
    }
    let values = model.default_values();
    model
        .bodies
        .iter()
        .filter(|b| !b.dofs.is_empty())
        .max_by(|a, b| values[a.mass].total_cmp(&values[b.mass]))
        .and_then(|b| b.dofs.first().copied())
}

/// The metrics of a study: names and what they measure, the comfort DOF, and the Wk filter for the
/// study's step.
#[derive(Debug, Clone)]
pub struct Selection {
    metrics: Vec<(String, Quantity)>,
    comfort_dof: Option<usize>,
    transient: bool,
    dt: f64,
    filter: Option<WeightingFilter>,
}

impl Selection {
    /// The metrics named (the defaults of [`Selection::default_names`] when `names` is empty), for
    /// `model` simulated with step `dt` on a road that is a bump or step (`transient`) or not.
    /// `comfort_at` names the DOF for ISO 2631 (default: [`crate::time::metrics::comfort_dof`]).
    pub fn new<S: AsRef<str>>(
        model: &Model,
        names: &[S],
        comfort_at: Option<&str>,
        transient: bool,
        dt: f64,
    ) -> Result<Self, StudyError> {
        let comfort_dof =
            match comfort_at {
                Some(name) => Some(model.dof_index(name).ok_or_else(|| {
                    StudyError::UnusableMetric {
                        name: "iso2631".into(),
                        reason: format!(
                            "the comfort DOF `{name}` is not a DOF of `{}`; its DOFs are {}",
                            model.name,
                            model
                                .dofs
                                .iter()
                                .map(|d| d.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    }
                })?),
                None => comfort_dof(model),
            }
            .filter(|&j| j < model.dof_count());
        let owned: Vec<String> = if names.is_empty() {
            Self::default_names(model, comfort_dof.is_some())
        } else {
            names
                .iter()
                .map(|s| s.as_ref().trim().to_string())
                .collect()
        };
        let mut metrics: Vec<(String, Quantity)> = Vec::with_capacity(owned.len());
        for name in owned {
            if metrics.iter().any(|(n, _)| *n == name) {
                return Err(StudyError::UnusableMetric {
                    name,
                    reason: "it is asked for twice".into(),
                });
            }
            let q = Self::parse(model, &name, comfort_dof, transient)?;
            metrics.push((name, q));
        }
        let filter = metrics
            .iter()
            .any(|(_, q)| matches!(q, Quantity::Comfort(_)))
            .then(|| WeightingFilter::new(&WK, dt));
        Ok(Selection {
            metrics,
            comfort_dof,
            transient,
            dt,
            filter,
        })
    }

    /// The default metrics: peak and RMS acceleration of the sprung mass, the suspension deflection's
    /// min and max, every tyre's RMS dynamic load, the Wk-weighted RMS acceleration at the comfort DOF
    /// and the largest actuator force (each when the model has what it measures).
    pub fn default_names(model: &Model, comfort: bool) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(j) = sprung_dof(model) {
            let dof = &model.dofs[j].name;
            out.push(format!("{dof}.peak_acceleration"));
            out.push(format!("{dof}.rms_acceleration"));
        }
        if has_suspension(model) {
            out.push("suspension.min".into());
            out.push("suspension.max".into());
        }
        for t in model.tyres() {
            out.push(format!(
                "tyre_load.{}.rms_dynamic_load",
                model.elements[t.spring].name
            ));
        }
        if comfort {
            out.push("iso2631.a_w".into());
        }
        if !model.actuators.is_empty() {
            out.push("max_force".into());
        }
        out
    }

    /// Every metric name the model offers (on a bump or step road when `transient`).
    pub fn available(model: &Model, comfort: bool, transient: bool) -> Vec<String> {
        let mut out = Vec::new();
        for o in &model.outputs {
            for (s, stat) in STATISTICS {
                if Self::statistic_applies(model, &o.measure, stat, transient).is_ok() {
                    out.push(format!("{}.{s}", o.name));
                }
            }
        }
        if has_suspension(model) {
            out.extend(names(&SUSPENSION).map(|s| format!("suspension.{s}")));
        }
        if comfort {
            out.extend(names(&COMFORT).map(|s| format!("iso2631.{s}")));
        }
        if !model.actuators.is_empty() {
            out.push("max_force".into());
        }
        for tyre in model.tyres() {
            let t = &model.elements[tyre.spring].name;
            out.extend(names(&TYRE).map(|s| format!("tyre_load.{t}.{s}")));
        }
        out
    }

    fn statistic_applies(
        model: &Model,
        measure: &Measure,
        statistic: Statistic,
        transient: bool,
    ) -> Result<(), String> {
        match statistic {
            Statistic::Overshoot | Statistic::SettlingTime if !transient => Err(
                "overshoot and settling time are measured against a bump or step road (--road bump or step)"
                    .into(),
            ),
            Statistic::Overshoot if !output_is_length(model, measure) => {
                Err("overshoot is defined for displacements and deflections only".into())
            }
            Statistic::PeakAcceleration | Statistic::RmsAcceleration
                if !output_has_acceleration(measure) =>
            {
                Err("only displacements and deflections of bodies have an acceleration here".into())
            }
            _ => Ok(()),
        }
    }

    fn parse(
        model: &Model,
        name: &str,
        comfort: Option<usize>,
        transient: bool,
    ) -> Result<Quantity, StudyError> {
        let unknown = |reason: String| StudyError::UnknownMetric {
            name: name.to_string(),
            model: model.name.clone(),
            reason,
        };
        let unusable = |reason: String| StudyError::UnusableMetric {
            name: name.to_string(),
            reason,
        };
        let (head, tail) = name.split_once('.').unwrap_or((name, ""));
        match head {
            "max_force" => {
                if !tail.is_empty() {
                    return Err(unknown("`max_force` takes no statistic".into()));
                }
                if model.actuators.is_empty() {
                    return Err(unusable("the model has no actuator".into()));
                }
                Ok(Quantity::MaxForce)
            }
            "suspension" => {
                if !has_suspension(model) {
                    return Err(unusable(
                        "the model declares no travel limit (`role travel NAME limit = 25 mm`)"
                            .into(),
                    ));
                }
                lookup(&SUSPENSION, tail)
                    .map(Quantity::Suspension)
                    .ok_or_else(|| {
                        unknown(format!(
                            "`{tail}` is not a statistic of the suspension deflection; {}",
                            hint(tail, names(&SUSPENSION))
                        ))
                    })
            }
            "iso2631" => {
                if comfort.is_none() {
                    return Err(unusable(
                        "the model has no DOF to evaluate comfort at".into(),
                    ));
                }
                lookup(&COMFORT, tail)
                    .map(Quantity::Comfort)
                    .ok_or_else(|| {
                        unknown(format!(
                            "`{tail}` is not an ISO 2631 value; {}",
                            hint(tail, names(&COMFORT))
                        ))
                    })
            }
            "tyre_load" => {
                let (tyre, stat) = tail.split_once('.').unwrap_or((tail, ""));
                let all: Vec<usize> = model.tyres().iter().map(|t| t.spring).collect();
                let Some(element) = all
                    .iter()
                    .copied()
                    .find(|&e| model.elements[e].name == tyre)
                else {
                    if all.is_empty() {
                        return Err(unusable(
                            "the model declares no tyre (`role tyre SPRING`)".into(),
                        ));
                    }
                    return Err(unknown(format!(
                        "`{tyre}` is not a tyre (a spring declared `role tyre`); {}",
                        hint(tyre, all.iter().map(|&e| model.elements[e].name.as_str()))
                    )));
                };
                lookup(&TYRE, stat)
                    .map(|statistic| Quantity::Tyre { element, statistic })
                    .ok_or_else(|| {
                        unknown(format!(
                            "`{stat}` is not a tyre-load value; {}",
                            hint(stat, names(&TYRE))
                        ))
                    })
            }
            output => {
                let Some(index) = model.output_index(output) else {
                    let candidates = model
                        .outputs
                        .iter()
                        .map(|o| o.name.as_str())
                        .chain(PREFIXES);
                    return Err(unknown(format!(
                        "`{output}` is not an output; {}",
                        hint(output, candidates)
                    )));
                };
                let Some(statistic) = lookup(&STATISTICS, tail) else {
                    return Err(unknown(format!(
                        "`{tail}` is not a statistic of an output; write OUTPUT.STAT, STAT {}",
                        hint(tail, names(&STATISTICS))
                    )));
                };
                Self::statistic_applies(model, &model.outputs[index].measure, statistic, transient)
                    .map_err(unusable)?;
                Ok(Quantity::Output {
                    output: index,
                    statistic,
                })
            }
        }
    }

    /// The metric names, in order (the CSV's metric columns).
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.metrics.iter().map(|(n, _)| n.as_str())
    }

    /// The metrics, in order.
    pub fn quantities(&self) -> impl Iterator<Item = Quantity> + '_ {
        self.metrics.iter().map(|(_, q)| *q)
    }

    /// Number of metrics.
    pub fn len(&self) -> usize {
        self.metrics.len()
    }

    /// Whether no metric is selected (never: the defaults are used then).
    pub fn is_empty(&self) -> bool {
        self.metrics.is_empty()
    }

    /// The DOF comfort is evaluated at.
    pub fn comfort_dof(&self) -> Option<usize> {
        self.comfort_dof
    }

    /// The step the selection was made for, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Whether the road is a bump or step (overshoot and settling time are measured).
    pub fn transient(&self) -> bool {
        self.transient
    }

    /// The Wk filter for the study's step (when an ISO 2631 metric is selected).
    pub(crate) fn filter(&self) -> Option<&WeightingFilter> {
        self.filter.as_ref()
    }
}
