//! Packing a per-lane matrix over z into [`Rows`]: blocks of consecutive rows over runs of
//! consecutive columns, chosen by the cost model of [`super::cost`].

use super::cost::{block_limit, column_runs, pattern_cost};
use super::float::{Lanes, Real};
use nalgebra::DMatrix;

/// One block of [`Rows`]: `size` rows from `row`, over the column runs `runs` (a range of
/// [`Rows::runs`]), its coefficients from `coef` in `coefs` (or `uniform`): the block's row count of
/// them per column, the runs' columns in order. Or, for a row that is z's column `copy` (one
/// coefficient, 1 in every lane, as a controller's velocity sensor is), a copy of that column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Block {
    pub(super) row: usize,
    pub(super) size: usize,
    pub(super) runs: (usize, usize),
    pub(super) coef: usize,
    pub(super) copy: Option<usize>,
}

/// The rows of a per-lane matrix over z, in blocks of consecutive rows (at most [`block_limit`], grown
/// while the rows share their columns, spread evenly over the blocks needed), each over runs of
/// consecutive columns that cover the columns nonzero in some row of the block and some lane (a short
/// gap of zeros inside a run is multiplied, not skipped): no column indices, so a column costs its
/// loads and multiply-adds and little else. When every lane's matrix is the same (the lanes of one parameter set), one coefficient per entry instead of one per
/// lane: one load per coefficient and row for all the lanes, instead of two.
#[derive(Debug, Clone)]
pub(super) struct Rows<T, const L: usize> {
    pub(super) rows: usize,
    pub(super) blocks: Vec<Block>,
    /// Every block's column runs, (first column, count).
    pub(super) runs: Vec<(usize, usize)>,
    pub(super) coefs: Vec<Lanes<T, L>>,
    /// The coefficients when every lane has the same matrix (then `coefs` is empty).
    pub(super) uniform: Option<Vec<T>>,
    /// Whether the coefficients are the matrices less [I 0], row r's product starting from z's entry r
    /// ([`Rows::pack_state`]).
    pub(super) increment: bool,
    /// The multiply-adds per lane the rows need: their entries nonzero in some lane (the zeros a block
    /// multiplies, and the copies, not counted).
    pub(super) fmas: usize,
}

impl<T: Real, const L: usize> Rows<T, L> {
    /// Packs lane l's matrix `lanes[l]` (all of the same shape) lane-wise.
    pub(super) fn pack(lanes: [&DMatrix<f64>; L]) -> Self {
        Self::pack_as(lanes, false)
    }

    /// Whether every lane has the same matrix (the same one, as a batch of one parameter set has).
    pub(super) fn same(lanes: &[&DMatrix<f64>; L]) -> bool {
        lanes
            .iter()
            .all(|m| std::ptr::eq(*m, lanes[0]) || *m == lanes[0])
    }

    /// [`Rows::pack`] of a state's step rows (row r's entry r is the state's step from itself), in a
    /// type that asks for it ([`Real::INCREMENT`]) as their difference from [I 0], each row's product
    /// then starting from z's entry of the row instead of from zero: the same product, but a coefficient
    /// near 1 keeps its small part in f32.
    pub(super) fn pack_state(lanes: [&DMatrix<f64>; L]) -> Self {
        if !T::INCREMENT {
            return Self::pack(lanes);
        }
        debug_assert!(
            lanes.iter().all(|m| m.nrows() <= m.ncols()),
            "a state's step rows have at least as many columns as rows"
        );
        Self::pack_as(lanes, true)
    }

    /// [`Rows::pack`], with `increment` of the matrices less [I 0] (subtracted as the entries are read,
    /// as [`Pairs::pack`] does).
    pub(super) fn pack_as(lanes: [&DMatrix<f64>; L], increment: bool) -> Self {
        let entry = |m: &DMatrix<f64>, r: usize, c: usize| {
            let v = m[(r, c)];
            if increment && r == c { v - 1.0 } else { v }
        };
        let same = Self::same(&lanes);
        let (rows, width) = lanes[0].shape();
        let limit = block_limit::<T, L>(same);
        let distinct = if same { &lanes[..1] } else { &lanes[..] };
        // Each row's columns nonzero in some lane.
        let patterns: Vec<Vec<bool>> = (0..rows)
            .map(|r| {
                (0..width)
                    .map(|c| distinct.iter().any(|m| entry(m, r, c) != 0.0))
                    .collect()
            })
            .collect();
        let count = |p: &[bool]| p.iter().filter(|&&b| b).count();
        // The column a row copies: its only nonzero, 1 in every lane.
        let copies: Vec<Option<usize>> = (0..rows)
            .map(|r| {
                let p = &patterns[r];
                let c = p.iter().position(|&b| b)?;
                (!increment && count(p) == 1 && distinct.iter().all(|m| m[(r, c)] == 1.0))
                    .then_some(c)
            })
            .collect();
        let mut out = Rows {
            rows,
            blocks: Vec::new(),
            runs: Vec::new(),
            coefs: Vec::new(),
            uniform: same.then(Vec::new),
            increment,
            fmas: 0,
        };
        let mut r0 = 0;
        while r0 < rows {
            if let Some(c) = copies[r0] {
                out.blocks.push(Block {
                    row: r0,
                    size: 1,
                    runs: (out.runs.len(), out.runs.len()),
                    coef: 0,
                    copy: Some(c),
                });
                r0 += 1;
                continue;
            }
            // Grow the block while a row shares enough of its columns: the block with the row (every
            // row of a block runs over all of the block's columns) must cost fewer instructions than
            // the two apart.
            let mut union = patterns[r0].clone();
            let mut size = 1;
            // At most `limit` rows, and rows spread evenly over the blocks that many rows need (14 rows
            // of at most 6 as 5, 5 and 4, not 6, 6 and 2, whose two rows' 4 accumulators would wait on
            // their multiply-adds' latency instead of filling the FMA units).
            let left = rows - r0;
            let even = left.div_ceil(left.div_ceil(limit));
            while r0 + size < rows && size < even && copies[r0 + size].is_none() {
                let next = &patterns[r0 + size];
                let merged: Vec<bool> = union.iter().zip(next).map(|(a, b)| *a || *b).collect();
                if pattern_cost::<T, L>(&merged, size + 1, same)
                    >= pattern_cost::<T, L>(&union, size, same)
                        + pattern_cost::<T, L>(next, 1, same)
                {
                    break;
                }
                union = merged;
                size += 1;
            }
            let first_run = out.runs.len();
            let coef = out.uniform.as_ref().map_or(out.coefs.len(), Vec::len);
            for (first, n) in column_runs::<T, L>(&union, size, same) {
                out.runs.push((first, n));
                for c in first..first + n {
                    for r in r0..r0 + size {
                        match &mut out.uniform {
                            Some(u) => u.push(T::of(entry(lanes[0], r, c))),
                            None => out
                                .coefs
                                .push(Lanes(std::array::from_fn(|l| T::of(entry(lanes[l], r, c))))),
                        }
                    }
                }
            }
            out.fmas += patterns[r0..r0 + size]
                .iter()
                .map(|p| count(p))
                .sum::<usize>();
            out.blocks.push(Block {
                row: r0,
                size,
                runs: (first_run, out.runs.len()),
                coef,
                copy: None,
            });
            r0 += size;
        }
        out
    }

    pub(super) fn len(&self) -> usize {
        self.rows
    }

    /// The column of z each row copies, when every row is a copy (as a quarter car's velocity
    /// sensors are): then z's entries can be read in place of the product.
    pub(super) fn copied_columns(&self) -> Option<Vec<usize>> {
        if self.blocks.len() != self.rows {
            return None;
        }
        self.blocks.iter().map(|b| b.copy).collect()
    }

    /// Multiply-adds per lane of one [`Rows::apply`] that its nonzero entries need.
    pub(super) fn fmas(&self) -> usize {
        self.fmas
    }
}
