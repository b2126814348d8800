//! The running statistics of a batch's probes, per lane, and the metrics they finish as.

use super::Outcome;
use super::float::{Lanes, Real, fma, fold, max, min};
use super::plan::{Pick, Plan};
use crate::study::{ComfortStatistic, Statistic, SuspensionStatistic, TyreStatistic};

/// Running statistics of one probe, per lane.
#[derive(Debug, Clone, Copy)]
pub(super) struct Stats<T, const L: usize> {
    pub(super) max: [T; L],
    pub(super) min: [T; L],
    pub(super) peak: [T; L],
    pub(super) sum_sq: [T; L],
}

impl<T: Real, const L: usize> Stats<T, L> {
    /// No sample yet.
    pub(super) fn new() -> Self {
        Stats {
            max: [-T::INFINITY; L],
            min: [T::INFINITY; L],
            peak: [T::ZERO; L],
            sum_sq: [T::ZERO; L],
        }
    }

    /// The statistics in f64 (exact).
    pub(super) fn widen(&self) -> Stats<f64, L> {
        Stats {
            max: self.max.map(T::get),
            min: self.min.map(T::get),
            peak: self.peak.map(T::get),
            sum_sq: self.sum_sq.map(T::get),
        }
    }
}

/// The running sums of the Wk-weighted acceleration, per lane.
#[derive(Debug, Clone, Copy)]
struct Comfort<T, const L: usize> {
    sum_sq: [T; L],
    sum_4: [T; L],
    peak: [T; L],
}

/// The statistics of a batch's run, per lane: every probe's (in the plan's probe order: output values,
/// accelerations, suspension deflections, the comfort DOF's acceleration, tyre loads), the weighted
/// acceleration's and the largest force; in a narrow T, the running sums folded into f64 every
/// [`super::float::FOLD`] samples (else unused), so that their rounding does not grow with the run.
pub(super) struct Statistics<T, const L: usize> {
    /// Where the suspension's and the tyres' probes start.
    suspension_probe: usize,
    suspensions: usize,
    tyre_probe: usize,
    force_wanted: bool,
    values: Vec<Stats<T, L>>,
    accelerations: Vec<Stats<T, L>>,
    suspension: Stats<T, L>,
    tyres: Vec<Stats<T, L>>,
    /// The tyres' static loads in f64 for the metrics, in T for the lift-off test.
    static_load: Vec<[f64; L]>,
    static_lanes: Vec<[T; L]>,
    /// The first lift-off sample, counted in f64 whatever T is (f32 would count exactly only to 2^24).
    lift_off: Vec<[f64; L]>,
    force: [T; L],
    comfort: Comfort<T, L>,
    value_folded: Vec<[f64; L]>,
    acc_folded: Vec<[f64; L]>,
    tyre_folded: Vec<[f64; L]>,
    comfort_folded: ([f64; L], [f64; L]),
}

impl<T: Real, const L: usize> Statistics<T, L> {
    /// No sample yet, for `plan`'s probes (`probes` rows) and the lanes' tyre static loads `statics`.
    pub(super) fn new(plan: &Plan<'_>, probes: usize, statics: [&Option<Vec<f64>>; L]) -> Self {
        let (nv, na, nt) = (
            plan.values.len(),
            plan.accelerations.len(),
            plan.tyres.len(),
        );
        let comfort = usize::from(plan.comfort.is_some());
        let suspensions = if plan.suspension {
            probes - nv - na - comfort - nt
        } else {
            0
        };
        let static_load: Vec<[f64; L]> = (0..nt)
            .map(|t| std::array::from_fn(|l| statics[l].as_ref().map_or(f64::INFINITY, |s| s[t])))
            .collect();
        Statistics {
            suspension_probe: nv + na,
            suspensions,
            tyre_probe: nv + na + suspensions + comfort,
            force_wanted: plan.force,
            values: vec![Stats::new(); nv],
            accelerations: vec![Stats::new(); na],
            suspension: Stats::new(),
            tyres: vec![Stats::new(); nt],
            static_lanes: static_load.iter().map(|s| s.map(T::of)).collect(),
            static_load,
            lift_off: vec![[f64::INFINITY; L]; nt],
            force: [T::ZERO; L],
            comfort: Comfort {
                sum_sq: [T::ZERO; L],
                sum_4: [T::ZERO; L],
                peak: [T::ZERO; L],
            },
            value_folded: vec![[0.0; L]; nv],
            acc_folded: vec![[0.0; L]; na],
            tyre_folded: vec![[0.0; L]; nt],
            comfort_folded: ([0.0; L], [0.0; L]),
        }
    }

    /// The probe of the comfort DOF's acceleration (the Wk filter's input), after the suspension's.
    pub(super) fn comfort_probe(&self) -> usize {
        self.suspension_probe + self.suspensions
    }

    /// Sample i's statistics: its probes `pv`, its weighted acceleration `weighted` (with comfort
    /// metrics) and its control forces `controls`.
    ///
    /// Each probe is read by value, so that the compiler knows the stores do not alias it and
    /// vectorises the updates; each statistic is updated in a copy and stored whole.
    #[inline(always)]
    pub(super) fn observe(
        &mut self,
        pv: &[Lanes<T, L>],
        weighted: Option<[T; L]>,
        controls: &[Lanes<T, L>],
        i: usize,
    ) {
        for (k, s) in self.values.iter_mut().enumerate() {
            let v = pv[k].0;
            let mut t = *s;
            for l in 0..L {
                t.max[l] = max(t.max[l], v[l]);
                t.min[l] = min(t.min[l], v[l]);
                t.sum_sq[l] = fma(v[l], v[l], t.sum_sq[l]);
            }
            *s = t;
        }
        let nv = self.values.len();
        for (k, s) in self.accelerations.iter_mut().enumerate() {
            let v = pv[nv + k].0;
            let mut t = *s;
            for l in 0..L {
                t.peak[l] = max(t.peak[l], v[l].abs());
                t.sum_sq[l] = fma(v[l], v[l], t.sum_sq[l]);
            }
            *s = t;
        }
        let sp = self.suspension_probe;
        for v in &pv[sp..sp + self.suspensions] {
            let v = v.0;
            let mut t = self.suspension;
            for l in 0..L {
                t.max[l] = max(t.max[l], v[l]);
                t.min[l] = min(t.min[l], v[l]);
            }
            self.suspension = t;
        }
        if let Some(w) = weighted {
            let c = &mut self.comfort;
            for l in 0..L {
                let sq = w[l] * w[l];
                c.sum_sq[l] += sq;
                c.sum_4[l] = fma(sq, sq, c.sum_4[l]);
                c.peak[l] = max(c.peak[l], w[l].abs());
            }
        }
        if self.force_wanted {
            for u in controls {
                let u = u.0;
                let mut f = self.force;
                for l in 0..L {
                    f[l] = max(f[l], u[l].abs());
                }
                self.force = f;
            }
        }
        self.observe_tyres(pv, i);
    }

    /// Sample i's tyre-load statistics and lift-off.
    #[inline(always)]
    fn observe_tyres(&mut self, pv: &[Lanes<T, L>], i: usize) {
        let now = i as f64;
        for (t, s) in self.tyres.iter_mut().enumerate() {
            let d = pv[self.tyre_probe + t].0;
            let st = self.static_lanes[t];
            let (mut u, mut lift) = (*s, self.lift_off[t]);
            for l in 0..L {
                u.peak[l] = max(u.peak[l], d[l].abs());
                u.min[l] = min(u.min[l], d[l]);
                u.sum_sq[l] = fma(d[l], d[l], u.sum_sq[l]);
                // The first sample with a negative total load (samples count up), as a select.
                let at = if st[l] + d[l] < T::ZERO {
                    now
                } else {
                    f64::INFINITY
                };
                lift[l] = min(lift[l], at);
            }
            (*s, self.lift_off[t]) = (u, lift);
        }
    }

    /// Folds the running sums into f64 (for a narrow T).
    #[inline(always)]
    pub(super) fn fold(&mut self) {
        for (s, f) in self.values.iter_mut().zip(&mut self.value_folded) {
            fold(&mut s.sum_sq, f);
        }
        for (s, f) in self.accelerations.iter_mut().zip(&mut self.acc_folded) {
            fold(&mut s.sum_sq, f);
        }
        for (s, f) in self.tyres.iter_mut().zip(&mut self.tyre_folded) {
            fold(&mut s.sum_sq, f);
        }
        fold(&mut self.comfort.sum_sq, &mut self.comfort_folded.0);
        fold(&mut self.comfort.sum_4, &mut self.comfort_folded.1);
    }

    /// The metrics of every lane after `steps` steps, as the scalar reducer finishes them, in f64 (a
    /// narrow T's sums all folded); a lane not `finite` is [`Outcome::NonFinite`].
    pub(super) fn finish(
        self,
        plan: &Plan<'_>,
        statics: [&Option<Vec<f64>>; L],
        finite: [bool; L],
        steps: usize,
    ) -> [Outcome; L] {
        let widen = |s: &[Stats<T, L>], folded: &[[f64; L]]| -> Vec<Stats<f64, L>> {
            s.iter()
                .zip(folded)
                .map(|(s, f)| {
                    let mut w = s.widen();
                    if T::NARROW {
                        w.sum_sq = *f;
                    }
                    w
                })
                .collect()
        };
        let (sum_sq, sum_4) = if T::NARROW {
            self.comfort_folded
        } else {
            (
                self.comfort.sum_sq.map(T::get),
                self.comfort.sum_4.map(T::get),
            )
        };
        let done = Finished {
            values: widen(&self.values, &self.value_folded),
            accelerations: widen(&self.accelerations, &self.acc_folded),
            tyres: widen(&self.tyres, &self.tyre_folded),
            suspension: self.suspension.widen(),
            force: self.force.map(T::get),
            comfort_peak: self.comfort.peak.map(T::get),
            comfort_sum_sq: sum_sq,
            comfort_sum_4: sum_4,
            static_load: self.static_load,
            lift_off: self.lift_off,
            samples: (steps + 1) as f64,
            metric_dt: plan.metric_dt,
        };
        std::array::from_fn(|l| {
            if !finite[l] {
                return Outcome::NonFinite;
            }
            let values: Vec<Option<f64>> = plan
                .picks
                .iter()
                .map(|&pick| done.metric(pick, l, statics[l].is_some()))
                .collect();
            // A narrow T's statistic can overflow where f64's would not: hand the run back, for the
            // scalar path (in f64) to give its numbers or its error.
            if T::NARROW && values.iter().flatten().any(|v| !v.is_finite()) {
                return Outcome::NonFinite;
            }
            Outcome::Metrics(values)
        })
    }
}

/// A batch's statistics at the end of the run, in f64.
struct Finished<const L: usize> {
    values: Vec<Stats<f64, L>>,
    accelerations: Vec<Stats<f64, L>>,
    tyres: Vec<Stats<f64, L>>,
    suspension: Stats<f64, L>,
    force: [f64; L],
    comfort_peak: [f64; L],
    comfort_sum_sq: [f64; L],
    comfort_sum_4: [f64; L],
    static_load: Vec<[f64; L]>,
    lift_off: Vec<[f64; L]>,
    samples: f64,
    metric_dt: f64,
}

impl<const L: usize> Finished<L> {
    /// The RMS of a sum of squares over the run's samples.
    fn rms(&self, sum_sq: f64) -> f64 {
        (sum_sq / self.samples).sqrt()
    }

    /// Lane l's value of the metric `pick` (`None` where undefined; a tyre's values need the lane's
    /// static loads, `statics`).
    fn metric(&self, pick: Pick, l: usize, statics: bool) -> Option<f64> {
        match pick {
            Pick::Value(k, s) => {
                let t = &self.values[k];
                let (max, min) = (t.max[l], t.min[l]);
                match s {
                    Statistic::Peak => Some(max.abs().max(min.abs())),
                    Statistic::Max => Some(max),
                    Statistic::Min => Some(min),
                    Statistic::PeakToPeak => Some(max - min),
                    Statistic::Rms => Some(self.rms(t.sum_sq[l])),
                    _ => None,
                }
            }
            Pick::Acceleration(k, s) => {
                let t = &self.accelerations[k];
                match s {
                    Statistic::PeakAcceleration => Some(t.peak[l]),
                    Statistic::RmsAcceleration => Some(self.rms(t.sum_sq[l])),
                    _ => None,
                }
            }
            Pick::Suspension(s) => {
                let t = &self.suspension;
                Some(match s {
                    SuspensionStatistic::Min => t.min[l],
                    SuspensionStatistic::Max => t.max[l],
                    SuspensionStatistic::Peak => t.min[l].abs().max(t.max[l].abs()),
                    SuspensionStatistic::Range => t.max[l] - t.min[l],
                })
            }
            Pick::Comfort(s) => {
                let a_w = self.rms(self.comfort_sum_sq[l]);
                Some(match s {
                    ComfortStatistic::AW => a_w,
                    ComfortStatistic::CrestFactor => {
                        if a_w > 0.0 {
                            self.comfort_peak[l] / a_w
                        } else {
                            0.0
                        }
                    }
                    ComfortStatistic::Vdv => (self.comfort_sum_4[l] * self.metric_dt).powf(0.25),
                    ComfortStatistic::Mtvv => return None,
                })
            }
            Pick::Force => Some(self.force[l]),
            Pick::Tyre(k, s) => statics.then(|| self.tyre(k, s, l)).flatten(),
            Pick::Undefined => None,
        }
    }

    /// Lane l's value `s` of tyre `k`.
    fn tyre(&self, k: usize, s: TyreStatistic, l: usize) -> Option<f64> {
        let t = &self.tyres[k];
        let st = self.static_load[k][l];
        let r = self.rms(t.sum_sq[l]);
        match s {
            TyreStatistic::StaticLoad => Some(st),
            TyreStatistic::MaxDynamicLoad => Some(t.peak[l]),
            TyreStatistic::RmsDynamicLoad => Some(r),
            TyreStatistic::MaxLoadRatio => Some(t.peak[l] / st),
            TyreStatistic::RmsLoadRatio => Some(r / st),
            TyreStatistic::MinTotalLoad => Some(st + t.min[l]),
            TyreStatistic::LiftOffTime => {
                let i = self.lift_off[k][l];
                i.is_finite().then_some(i * self.metric_dt)
            }
        }
    }
}
