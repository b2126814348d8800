//! The ISO 2631 Wk filter's discretisation as rows over its own z, packed for a batch.

use super::cache::ByLanes;
use super::float::{Lanes, Real};
use super::pack::Rows;
use super::pairs::Pairs;
use super::{LANES, LANES_F32};
use crate::time::iso2631::WeightingFilter;
use nalgebra::DMatrix;

/// The Wk filter's discretisation, its zero entries dropped.
#[derive(Debug, Clone)]
pub(super) struct Filter {
    /// The filter's order m.
    pub(super) order: usize,
    /// Its feedthrough.
    pub(super) d: f64,
    /// One step as rows over [filter state (m), previous input, input]: the m new states, then the
    /// output from the new state (c times the state rows, plus d on the input).
    pub(super) step: DMatrix<f64>,
    /// The step packed for the sweep's lane types.
    pub(super) packed: ByLanes<FilterRows<f64, LANES>, FilterRows<f32, LANES_F32>>,
}

impl Filter {
    pub(super) fn new(f: &WeightingFilter) -> Self {
        let (phi, input0, input1, c, d) = f.parts();
        let m = input0.len();
        let state = |r: usize, k: usize| match k {
            k if k < m => phi[r * m + k],
            k if k == m => input0[r],
            _ => input1[r],
        };
        let step = DMatrix::from_fn(m + 1, m + 2, |r, k| {
            if r < m {
                state(r, k)
            } else {
                (0..m).map(|j| c[j] * state(j, k)).sum::<f64>() + if k == m + 1 { d } else { 0.0 }
            }
        });
        Filter {
            order: m,
            d,
            step,
            packed: ByLanes::default(),
        }
    }
}

/// The ISO 2631 filter's state rows in a batch: in 2x2 blocks where its realisation has them, else as
/// [`Rows`]; less the identity when `T` asks for it ([`Real::INCREMENT`]).
#[derive(Debug, Clone)]
pub(super) enum FilterState<T, const L: usize> {
    Pairs(Pairs<T, L>),
    Rows(Rows<T, L>),
}

/// The ISO 2631 filter's step in a batch: its state rows and its output row.
#[derive(Debug, Clone)]
pub(super) struct FilterRows<T, const L: usize> {
    pub(super) order: usize,
    pub(super) state: FilterState<T, L>,
    pub(super) output: Rows<T, L>,
}

impl<T: Real, const L: usize> FilterRows<T, L> {
    pub(super) fn pack(f: &Filter) -> Self {
        let m = f.order;
        let state = match Pairs::pack([&f.step; L], m, 2) {
            Some(p) => FilterState::Pairs(p),
            None => FilterState::Rows(Rows::pack_state([&f.step.rows(0, m).into_owned(); L])),
        };
        FilterRows {
            order: m,
            state,
            output: Rows::pack([&f.step.rows(m, 1).into_owned(); L]),
        }
    }

    /// Multiply-adds per lane of one [`FilterRows::apply`].
    pub(super) fn fmas(&self) -> usize {
        self.output.fmas()
            + match &self.state {
                FilterState::Pairs(p) => p.fmas(),
                FilterState::Rows(r) => r.fmas(),
            }
    }

    /// The filter's new state and output (rows 0..m, then m) from its z.
    #[inline(always)]
    pub(super) fn apply(&self, z: &[Lanes<T, L>], out: &mut [Lanes<T, L>]) {
        let (states, rest) = out.split_at_mut(self.order.min(out.len()));
        match &self.state {
            FilterState::Pairs(p) => p.apply(z, states),
            FilterState::Rows(r) => r.apply(z, states),
        }
        self.output.apply(z, rest);
    }
}

/// The Wk filter over a batch's run: its packed step, its z (its state, the previous input, the
/// input) and its step's result (the new state, then the output).
pub(super) struct WkRun<'a, T, const L: usize> {
    rows: &'a FilterRows<T, L>,
    d: T,
    order: usize,
    z: Vec<Lanes<T, L>>,
    out: Vec<Lanes<T, L>>,
}

impl<'a, T: Real, const L: usize> WkRun<'a, T, L> {
    /// A run of `filter` stepped by `rows` (its step packed for L lanes of T), from rest.
    pub(super) fn new(filter: &Filter, rows: &'a FilterRows<T, L>) -> Self {
        let m = filter.order;
        WkRun {
            rows,
            d: T::of(filter.d),
            order: m,
            z: vec![Lanes([T::ZERO; L]); m + 2],
            out: vec![Lanes([T::ZERO; L]); m + 1],
        }
    }

    /// The filter's step to sample i's input `a` (at the first sample, its feedthrough alone).
    #[inline(always)]
    pub(super) fn step(&mut self, a: Lanes<T, L>, i: usize) {
        let m = self.order;
        if i > 0 {
            self.z[m + 1] = a;
            self.rows.apply(&self.z, &mut self.out);
        } else {
            self.out[m] = Lanes(std::array::from_fn(|l| self.d * a[l]));
        }
    }

    /// Sample i's weighted output, after [`WkRun::step`]; the new state and `a` become the next
    /// step's state and previous input.
    #[inline(always)]
    pub(super) fn output(&mut self, a: Lanes<T, L>, i: usize) -> [T; L] {
        let m = self.order;
        if i > 0 {
            for (x, y) in self.z[..m].iter_mut().zip(&self.out) {
                *x = *y;
            }
        }
        let w = self.out[m].0;
        self.z[m] = a;
        w
    }
}
