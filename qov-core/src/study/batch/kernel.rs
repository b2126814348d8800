//! The batched kernel: L lanes advanced sample by sample (controls, probes, the affine step), their
//! statistics reduced on the fly.

use super::control::Controls;
use super::filter::{FilterRows, WkRun};
use super::float::{FOLD, Lanes, Real};
use super::pack::Rows;
use super::plan::Plan;
use super::road::RoadSampler;
use super::setup::{Layout, Packed};
use super::stats::Statistics;
use super::{Lane, Outcome};

/// The state of a batch's run between samples.
struct Kernel<'a, T, const L: usize> {
    lay: Layout,
    /// The state's step rows over z.
    step: &'a Rows<T, L>,
    /// The metrics' probes as rows over z.
    probes: &'a Rows<T, L>,
    controls: Controls<T, L>,
    road: RoadSampler<'a, T, L>,
    /// The Wk filter and the probe of its input (with comfort metrics).
    filter: Option<(WkRun<'a, T, L>, usize)>,
    /// z at this sample: x, u, the roads and their velocities, the step's later road samples.
    z: Vec<Lanes<T, L>>,
    /// The next sample's z, which the step writes.
    next: Vec<Lanes<T, L>>,
    /// What the compensated state addition lost (only where T packs increments).
    carry: Vec<Lanes<T, L>>,
    /// The probes at this sample.
    pv: Vec<Lanes<T, L>>,
    stats: Statistics<T, L>,
    /// Whether each lane's state has stayed finite.
    finite: [bool; L],
}

impl<T: Real, const L: usize> Kernel<'_, T, L> {
    /// Sample i: the controls, the probes and the Wk filter's step, then (but at the last sample) the
    /// step to the next sample into `next`, then the statistics: the step's multiply-adds, which do
    /// not need the probes, run while the probes' and the filter's chains finish, instead of the
    /// statistics waiting on them.
    #[inline(always)]
    fn sample(&mut self, i: usize, last: bool) {
        let lay = self.lay;
        self.controls.apply(&mut self.z, lay);
        self.probes.apply(&self.z, &mut self.pv);
        let comfort = self.filter.as_mut().map(|(f, probe)| {
            let a = self.pv[*probe];
            f.step(a, i);
            a
        });
        if !last {
            self.advance(i);
        }
        let weighted = match (&mut self.filter, comfort) {
            (Some((f, _)), Some(a)) => Some(f.output(a, i)),
            _ => None,
        };
        let controls = &self.z[lay.u()..lay.u() + lay.nu];
        self.stats.observe(&self.pv, weighted, controls, i);
        if T::NARROW && (i % FOLD == FOLD - 1 || last) {
            self.stats.fold();
        }
    }

    /// Step i: its later road samples into z, the new state into `next`, then the next sample's road
    /// samples into `next` (its controls are recomputed, its later samples rewritten, at its turn).
    #[inline(always)]
    fn advance(&mut self, i: usize) {
        let (lay, n) = (self.lay, self.lay.n);
        self.road.later(&mut self.z, i, lay);
        if T::INCREMENT {
            // The state's change (with the rounding the last addition lost), then the new state by a
            // compensated addition (Fast2Sum): the error of x + change, in f32 much of a small step's
            // change, is carried to the next step instead of accumulating. Fast2Sum's lost part is
            // exact when x's exponent is at least the change's, as a state's is over its small step;
            // where it is not (a state at or crossing zero) the part is at most half a unit of the
            // sum's last place off, and the sum itself is still the rounded x + change.
            self.step
                .apply_from(&self.z, Some(&self.carry), &mut self.next[..n]);
            let states = self.z[..n].iter().zip(&mut self.next[..n]);
            for ((x, new), c) in states.zip(&mut self.carry) {
                let (x, d) = (x.0, new.0);
                let sum: [T; L] = std::array::from_fn(|l| x[l] + d[l]);
                c.0 = std::array::from_fn(|l| d[l] - (sum[l] - x[l]));
                new.0 = sum;
            }
        } else {
            self.step.apply(&self.z, &mut self.next[..n]);
        }
        self.road.next_start(&mut self.next, &self.z, i, lay);
    }

    /// Moves to the next sample (after sample i), checking the state's finiteness every 64 steps.
    #[inline(always)]
    fn next_sample(&mut self, i: usize) {
        std::mem::swap(&mut self.z, &mut self.next);
        if i % 64 == 63 {
            self.check_finite();
        }
    }

    /// Clears `finite` for every lane whose state is not finite.
    fn check_finite(&mut self) {
        for x in &self.z[..self.lay.n] {
            for l in 0..L {
                self.finite[l] &= x[l].is_finite();
            }
        }
    }
}

impl<'m> Plan<'m> {
    /// Simulates L lanes (all set up) and reduces their metrics.
    pub(super) fn simulate<T: Real, const L: usize>(
        &self,
        lanes: &[Lane<'_>; L],
        lay: Layout,
        steps: usize,
    ) -> [Outcome; L] {
        let n = lay.n;
        let width = lay.width();
        let pack = || Packed {
            step: Rows::<T, L>::pack_state(std::array::from_fn(|l| &lanes[l].setup.step)),
            probes: Rows::<T, L>::pack(std::array::from_fn(|l| &lanes[l].setup.probes)),
        };
        // A batch of one setup packs as the setup's next such batch would: packed once, kept.
        let one_setup = lanes.iter().all(|l| std::ptr::eq(l.setup, lanes[0].setup));
        let mut fresh = None;
        let packed = lanes[0].setup.packed.kept(one_setup, &mut fresh, pack);
        let statics: [&Option<Vec<f64>>; L] = std::array::from_fn(|l| &lanes[l].setup.statics);
        // The plan's filter packs the same for every batch: once per lane type.
        let mut fresh_filter = None;
        let filter = self.comfort.as_ref().map(|(_, f)| {
            let rows: &FilterRows<T, L> = f
                .packed
                .kept(true, &mut fresh_filter, || FilterRows::pack(f));
            WkRun::new(f, rows)
        });
        let shared = lanes.iter().all(|r| r.road == lanes[0].road);
        let table = if shared {
            self.table(lanes[0].road, steps)
        } else {
            None
        };
        let stats = Statistics::new(self, packed.probes.len(), statics);
        let comfort_probe = stats.comfort_probe();
        let mut kernel = Kernel {
            lay,
            step: &packed.step,
            probes: &packed.probes,
            controls: Controls::new(lanes, lay),
            road: RoadSampler::new(
                std::array::from_fn(|l| lanes[l].road),
                shared,
                table,
                lay.nr,
                self.options.dt,
            ),
            filter: filter.map(|f| (f, comfort_probe)),
            z: vec![Lanes([T::ZERO; L]); width],
            next: vec![Lanes([T::ZERO; L]); width],
            carry: vec![Lanes([T::ZERO; L]); if T::INCREMENT { n } else { 0 }],
            pv: vec![Lanes([T::ZERO; L]); packed.probes.len()],
            stats,
            finite: [true; L],
        };
        kernel.road.point(&mut kernel.z, 0, lay.w(), true);
        for i in 0..=steps {
            let last = i == steps;
            kernel.sample(i, last);
            if last {
                break;
            }
            kernel.next_sample(i);
        }
        kernel.check_finite();
        let finite = kernel.finite;
        kernel.stats.finish(self, statics, finite, steps)
    }
}
