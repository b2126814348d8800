//! Rows in 2x2 diagonal blocks with implied columns: the ISO 2631 filter's state step.

use super::float::{Lanes, Real, fma};
use nalgebra::DMatrix;

/// Rows over z in 2x2 diagonal blocks: row r reads its block's two columns (2k, 2k + 1 for k = r / 2; a
/// last 1x1 block for an odd count) and the `tail` columns (at most [`PAIRS_TAIL`]) that follow the `n`
/// blocked ones (the ISO 2631 filter's state rows over its state, previous and new input). Coefficients are per lane, so a
/// vector of them is a memory operand of its multiply-add (no broadcast), and the columns are implied
/// (no index loads): this is the filter's step in about half the instructions of [`Rows`] blocks.
#[derive(Debug, Clone)]
pub(super) struct Pairs<T, const L: usize> {
    pub(super) n: usize,
    pub(super) tail: usize,

    /// Per row: its two block coefficients, then its `tail` coefficients.
    pub(super) coefs: Vec<Lanes<T, L>>,
}

/// The longest tail [`Pairs`] takes: its unrolled forms' (a longer one packs as [`Rows`]).
pub(super) const PAIRS_TAIL: usize = 3;

/// Whether entry (r, c) of an n x n matrix lies in its 2x2 diagonal block.
pub(super) fn in_block(r: usize, c: usize) -> bool {
    r / 2 == c / 2
}

impl<T: Real, const L: usize> Pairs<T, L> {
    /// Packs the first `n` rows of the lanes' matrices (columns: n blocked, then `tail`), or `None` when
    /// a lane has an entry outside the 2x2 diagonal blocks or the tail is longer than [`PAIRS_TAIL`]. The
    /// rows are a state's step (row r's entry r is the state's step from itself): in a type that asks
    /// for it ([`Real::INCREMENT`]) they are packed less the identity, as [`Rows::pack_state`].
    pub(super) fn pack(lanes: [&DMatrix<f64>; L], n: usize, tail: usize) -> Option<Self> {
        if n == 0
            || tail > PAIRS_TAIL
            || lanes.iter().any(|m| m.nrows() < n || m.ncols() != n + tail)
        {
            return None;
        }
        for m in lanes {
            for r in 0..n {
                for c in 0..n {
                    if !in_block(r, c) && m[(r, c)] != 0.0 {
                        return None;
                    }
                }
            }
        }
        let mut coefs = Vec::with_capacity(n * (2 + tail));
        let entry = |l: usize, r: usize, c: usize| {
            let v = lanes[l][(r, c)];
            T::of(if T::INCREMENT && r == c { v - 1.0 } else { v })
        };
        for r in 0..n {
            let k = r & !1;
            let other = (k + 1).min(n - 1);
            coefs.push(Lanes(std::array::from_fn(|l| entry(l, r, k))));
            coefs.push(Lanes(std::array::from_fn(|l| {
                if other == k {
                    T::ZERO
                } else {
                    entry(l, r, other)
                }
            })));
            for t in 0..tail {
                coefs.push(Lanes(std::array::from_fn(|l| entry(l, r, n + t))));
            }
        }
        Some(Pairs { n, tail, coefs })
    }

    /// Multiply-adds per lane of one [`Pairs::apply`].
    pub(super) fn fmas(&self) -> usize {
        self.coefs.len()
    }

    /// The rows times z into `out`.
    #[inline(always)]
    pub(super) fn apply(&self, z: &[Lanes<T, L>], out: &mut [Lanes<T, L>]) {
        let (n, coefs) = (self.n, &self.coefs[..]);
        match self.tail {
            0 => pairs::<T, L, 2>(coefs, z, n, out),
            1 => pairs::<T, L, 3>(coefs, z, n, out),
            2 => pairs::<T, L, 4>(coefs, z, n, out),
            _ => pairs::<T, L, { 2 + PAIRS_TAIL }>(coefs, z, n, out),
        }
    }
}

/// [`Pairs::apply`] with W = 2 + the tail's length coefficients per row, unrolled, a block's two rows
/// per turn (they read the same two columns; the tail's columns are the same for every row); with
/// `T` packing increments ([`Real::INCREMENT`]), each row's own column of z added.
#[inline(never)]
pub(super) fn pairs<T: Real, const L: usize, const W: usize>(
    coefs: &[Lanes<T, L>],
    z: &[Lanes<T, L>],
    n: usize,
    out: &mut [Lanes<T, L>],
) {
    let Some(tail) = z.get(n..n + (W - 2)) else {
        return;
    };
    // A function, not a closure: a closure here is not inlined in f32.
    #[inline(always)]
    fn row<T: Real, const L: usize, const W: usize>(
        tail: &[Lanes<T, L>],
        c: &[Lanes<T, L>; W],
        q0: &Lanes<T, L>,
        q1: &Lanes<T, L>,
        own: &Lanes<T, L>,
    ) -> [T; L] {
        let mut acc = [T::ZERO; L];
        if T::INCREMENT {
            for l in 0..L {
                acc[l] = fma(c[0][l], q0[l], fma(c[1][l], q1[l], own[l]));
            }
        } else {
            for l in 0..L {
                acc[l] = fma(c[0][l], q0[l], c[1][l] * q1[l]);
            }
        }
        for a in 2..W {
            let v = &tail[a - 2];
            for l in 0..L {
                acc[l] = fma(c[a][l], v[l], acc[l]);
            }
        }
        acc
    }
    let (rows, _) = coefs.as_chunks::<W>();
    let n = n.min(rows.len()).min(out.len());
    let (blocks, last) = rows[..n].as_chunks::<2>();
    let (outs, last_out) = out[..n].as_chunks_mut::<2>();
    let (columns, last_column) = z[..n].as_chunks::<2>();
    for ((c, o), q) in blocks.iter().zip(outs).zip(columns) {
        o[0].0 = row(tail, &c[0], &q[0], &q[1], &q[0]);
        o[1].0 = row(tail, &c[1], &q[0], &q[1], &q[1]);
    }
    // The last 1x1 block of an odd count: its second coefficient is zero.
    if let ([c], [o], [q]) = (last, last_out, last_column) {
        o.0 = row(tail, c, q, q, q);
    }
}
