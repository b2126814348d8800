//! The road samples of a batch: a study's shared road tabulated once, or each lane's sampled per step.

use super::float::{Lanes, Real, broadcast};
use super::setup::Layout;
use crate::time::road::RoadInput;
use std::sync::OnceLock;

/// The most road samples (heights and velocities of every channel) a [`Plan`] keeps in its table; a
/// longer run samples its shared road step by step instead.
pub(super) const ROAD_TABLE_LIMIT: usize = 1 << 21;

/// The road samples of a run at every step's start and middle: point 2i is step i's start, 2i + 1 its
/// middle; point k's nr heights, then its nr velocities, from 2 nr k on.
#[derive(Debug, Clone)]
pub(super) struct RoadTable {
    pub(super) points: Vec<f64>,
    /// `points` in f32, made when an f32 batch first wants them.
    pub(super) narrow: OnceLock<Vec<f32>>,
}

/// The time of road point k (2i: the start of step i, 2i + 1: its middle), as the scalar path computes it.
#[inline]
pub(super) fn point_time(k: usize, dt: f64) -> f64 {
    let i = k / 2;
    if k % 2 == 1 {
        i as f64 * dt + 0.5 * dt
    } else if i == 0 {
        0.0
    } else {
        (i - 1) as f64 * dt + dt
    }
}

impl RoadTable {
    pub(super) fn new(road: &RoadInput, steps: usize, dt: f64) -> Self {
        let nr = road.channels();
        let points = 2 * steps + 1;
        let mut table = vec![0.0; 2 * points * nr];
        for (k, point) in table.chunks_exact_mut(2 * nr.max(1)).enumerate() {
            let (heights, rates) = point.split_at_mut(nr);
            road.sample(point_time(k, dt), heights, rates);
        }
        RoadTable {
            points: table,
            narrow: OnceLock::new(),
        }
    }

    /// The points in T (f64's own, f32's converted once), or `None` for another type.
    pub(super) fn points_in<T: Real>(&self) -> Option<&[T]> {
        let wide: &dyn std::any::Any = &self.points;
        if let Some(p) = wide.downcast_ref::<Vec<T>>() {
            return Some(p);
        }
        let narrow: &dyn std::any::Any = self
            .narrow
            .get_or_init(|| self.points.iter().map(|&v| v as f32).collect());
        narrow.downcast_ref::<Vec<T>>().map(Vec::as_slice)
    }
}

/// Where a batch's road samples come from: the plan's table of the study's road (broadcast), one road
/// sampled for every lane, or each lane's own road.
pub(super) struct RoadSampler<'a, T, const L: usize> {
    /// The table in T, point k's heights then velocities at 2 nr k.
    points: Option<&'a [T]>,
    /// Whether every lane has the same road.
    shared: bool,
    roads: [&'a RoadInput; L],
    heights: Vec<f64>,
    rates: Vec<f64>,
    nr: usize,
    dt: f64,
}

impl<'a, T: Real, const L: usize> RoadSampler<'a, T, L> {
    /// The samples of `roads` with `nr` channels at step `dt`, from `table` when the roads are one
    /// (`shared`) and the plan has tabulated it.
    pub(super) fn new(
        roads: [&'a RoadInput; L],
        shared: bool,
        table: Option<&'a RoadTable>,
        nr: usize,
        dt: f64,
    ) -> Self {
        RoadSampler {
            points: table.and_then(RoadTable::points_in::<T>),
            shared,
            roads,
            heights: vec![0.0; nr],
            rates: vec![0.0; nr],
            nr,
            dt,
        }
    }

    /// Writes road point k into z's columns from `col`: its heights, then (`with_rates`) its
    /// velocities, as the table holds them.
    pub(super) fn point(&mut self, z: &mut [Lanes<T, L>], k: usize, col: usize, with_rates: bool) {
        let nr = self.nr;
        let rcol = with_rates.then_some(col + nr);
        if let Some(t) = self.points {
            let count = if with_rates { 2 * nr } else { nr };
            broadcast(&mut z[col..col + count], &t[2 * nr * k..]);
        } else if self.shared {
            self.roads[0].sample(point_time(k, self.dt), &mut self.heights, &mut self.rates);
            for ch in 0..nr {
                z[col + ch] = Lanes([T::of(self.heights[ch]); L]);
                if let Some(rc) = rcol {
                    z[rc + ch] = Lanes([T::of(self.rates[ch]); L]);
                }
            }
        } else {
            for (l, road) in self.roads.iter().enumerate() {
                road.sample(point_time(k, self.dt), &mut self.heights, &mut self.rates);
                for ch in 0..nr {
                    z[col + ch][l] = T::of(self.heights[ch]);
                    if let Some(rc) = rcol {
                        z[rc + ch][l] = T::of(self.rates[ch]);
                    }
                }
            }
        }
    }

    /// Step i's later road samples into z (ZOH: the end's heights; RK4: the middle's and the end's
    /// heights and velocities).
    #[inline(always)]
    pub(super) fn later(&mut self, z: &mut [Lanes<T, L>], i: usize, lay: Layout) {
        let nr = self.nr;
        let (mid, end) = (lay.extra(), lay.extra() + 2 * nr);
        match (self.points, lay.rk4) {
            (Some(t), true) => {
                // The middle's and the end's heights and velocities: consecutive in the table as in z.
                broadcast(&mut z[mid..end + 2 * nr], &t[2 * nr * (2 * i + 1)..]);
            }
            (Some(t), false) => broadcast(&mut z[mid..mid + nr], &t[2 * nr * (2 * i + 2)..]),
            (None, true) => {
                self.point(z, 2 * i + 1, mid, true);
                self.point(z, 2 * i + 2, end, true);
            }
            (None, false) => self.point(z, 2 * i + 2, mid, false),
        }
    }

    /// The heights and velocities at the end of step i, the next sample's, into `next` (from z's
    /// later samples for RK4).
    #[inline(always)]
    pub(super) fn next_start(
        &mut self,
        next: &mut [Lanes<T, L>],
        z: &[Lanes<T, L>],
        i: usize,
        lay: Layout,
    ) {
        let nr = self.nr;
        if lay.rk4 {
            let end = lay.extra() + 2 * nr;
            next[lay.w()..lay.extra()].copy_from_slice(&z[end..end + 2 * nr]);
        } else if let Some(t) = self.points {
            broadcast(&mut next[lay.w()..lay.extra()], &t[2 * nr * (2 * i + 2)..]);
        } else {
            self.point(next, 2 * i + 2, lay.w(), true);
        }
    }
}
