//! A run's parameter setup: the layout of z, the step matrix over it and the metrics' probes.

use super::cache::ByLanes;
use super::pack::Rows;
use super::{LANES, LANES_F32};
use crate::system::NumericSystem;
use crate::time::integrate::{HoldStep, Rk4Step};
use nalgebra::DMatrix;

/// The part of a run's setup that depends only on its parameter values: the step matrix (checked
/// against RK4's stability limit) and the metrics' probes. Runs that share parameters (a sweep over
/// controller gains, say) share one, which the batch then packs with one coefficient for all lanes
/// (and keeps, packed, for the setup's next batches).
#[derive(Debug, Clone)]
pub struct Setup {
    pub(super) lay: Layout,
    pub(super) step: DMatrix<f64>,
    pub(super) probes: DMatrix<f64>,
    /// The tyres' static loads (`None` when the stiffness matrix is singular).
    pub(super) statics: Option<Vec<f64>>,
    /// The step's and the probes' rows as the batches whose lanes all have this setup pack them.
    pub(super) packed: ByLanes<Packed<f64, LANES>, Packed<f32, LANES_F32>>,
}

/// A setup's step and probe rows packed for `L` lanes of `T`.
#[derive(Debug)]
pub(super) struct Packed<T, const L: usize> {
    pub(super) step: Rows<T, L>,
    pub(super) probes: Rows<T, L>,
}

// Setups are shared between the sweep's threads: their caches must keep them so.
const _: () = {
    const fn shared<S: Send + Sync>() {}
    shared::<Setup>();
};

/// The column layout of z: x, u, the roads and road velocities at the sample, then the step's later
/// road samples (ZOH: the roads at the end; RK4: roads and velocities at the middle, then at the end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Layout {
    pub(super) n: usize,
    pub(super) nu: usize,
    pub(super) nr: usize,
    pub(super) rk4: bool,
}

impl Layout {
    pub(super) fn u(&self) -> usize {
        self.n
    }
    pub(super) fn w(&self) -> usize {
        self.n + self.nu
    }
    pub(super) fn rate(&self) -> usize {
        self.n + self.nu + self.nr
    }
    pub(super) fn extra(&self) -> usize {
        self.n + self.nu + 2 * self.nr
    }
    pub(super) fn width(&self) -> usize {
        self.extra() + if self.rk4 { 4 } else { 1 } * self.nr
    }
}

/// A lane's step matrix over z.
pub(super) fn step_matrix(numeric: &NumericSystem, lay: Layout, dt: f64) -> (DMatrix<f64>, f64) {
    let (n, nr) = (lay.n, lay.nr);
    let mut s = DMatrix::zeros(n, lay.width());
    let mut put = |col: usize, m: &DMatrix<f64>| {
        if m.ncols() > 0 {
            s.view_mut((0, col), (n, m.ncols())).copy_from(m);
        }
    };
    if lay.rk4 {
        let r = Rk4Step::new(numeric, dt);
        put(0, &r.p);
        put(lay.u(), &r.controls);
        put(lay.w(), &r.roads[0]);
        put(lay.rate(), &r.road_rates[0]);
        put(lay.extra(), &r.roads[1]);
        put(lay.extra() + nr, &r.road_rates[1]);
        put(lay.extra() + 2 * nr, &r.roads[2]);
        put(lay.extra() + 3 * nr, &r.road_rates[2]);
        (s, r.spectral_radius_bound)
    } else {
        let h = HoldStep::new(numeric, dt);
        put(0, &h.phi);
        put(lay.u(), &h.controls);
        put(lay.w(), &h.road0);
        put(lay.extra(), &h.road1);
        (s, 0.0)
    }
}
