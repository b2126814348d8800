//! Multiplying packed [`Rows`] by z: one non-inlined kernel per block size, its accumulators in registers.

use super::cost::{BLOCK, BLOCK_UNIFORM};
use super::float::{Lanes, Real, fma};
use super::pack::Rows;

/// `kernel::<L, B>(args)` with the constant B equal to the block size `size`: one of `sizes`, else
/// `largest` (no block is larger).
macro_rules! by_size {
    ($size:expr, [$($n:literal),*], $largest:expr, $kernel:ident $args:tt) => {
        match $size {
            $($n => $kernel::<T, L, $n> $args,)*
            _ => $kernel::<T, L, $largest> $args,
        }
    };
}

impl<T: Real, const L: usize> Rows<T, L> {
    /// Every row times z into `out` (at least as long as the rows); packed less the identity
    /// ([`Rows::pack_state`]), plus z's entry of the row.
    #[inline(always)]
    pub(super) fn apply(&self, z: &[Lanes<T, L>], out: &mut [Lanes<T, L>]) {
        self.apply_from(z, self.increment.then_some(z), out);
    }

    /// Every row times z plus `init`'s entry of the row (when given and `T` packs increments, see
    /// [`start`]) into `out`.
    #[inline(always)]
    pub(super) fn apply_from(
        &self,
        z: &[Lanes<T, L>],
        init: Option<&[Lanes<T, L>]>,
        out: &mut [Lanes<T, L>],
    ) {
        for b in &self.blocks {
            if let Some(c) = b.copy {
                out[b.row] = z[c];
                continue;
            }
            let runs = &self.runs[b.runs.0..b.runs.1];
            let out = &mut out[b.row..b.row + b.size];
            let init = init.and_then(|i| i.get(b.row..b.row + b.size));
            if let Some(u) = &self.uniform {
                let coefs = &u[b.coef..];
                by_size!(
                    b.size,
                    [1, 2, 3, 4, 5],
                    BLOCK_UNIFORM,
                    block_uniform(runs, coefs, z, init, out)
                );
                continue;
            }
            let coefs = &self.coefs[b.coef..];
            by_size!(
                b.size,
                [1, 2, 3, 4, 5, 6],
                BLOCK,
                block(runs, coefs, z, init, out)
            );
        }
    }
}

/// The columns of the runs `runs` of z with their `B` coefficients each (from the start of `coefs`):
/// `column(coefficients, z's column)` for each, in order.
#[inline(always)]
pub(super) fn for_columns<'a, V: 'a, C, const B: usize>(
    runs: &[(usize, usize)],
    coefs: &'a [C],
    z: &'a [V],
    mut column: impl FnMut(&'a [C; B], &'a V),
) {
    let mut coefs = coefs;
    for &(first, count) in runs {
        let (Some(zs), Some((cs, rest))) = (
            z.get(first..first + count),
            coefs.split_at_checked(count * B),
        ) else {
            return;
        };
        coefs = rest;
        for (c, v) in cs.chunks_exact(B).zip(zs) {
            if let Ok(c) = <&[C; B]>::try_from(c) {
                column(c, v);
            }
        }
    }
}

/// The accumulators of a block of B rows: `init`'s B entries (only in a type that packs increments,
/// [`Rows::pack_state`]), else zero.
#[inline(always)]
pub(super) fn start<T: Real, const L: usize, const B: usize>(
    init: Option<&[Lanes<T, L>]>,
) -> [[T; L]; B] {
    match init {
        Some(z) if T::INCREMENT && z.len() >= B => std::array::from_fn(|b| z[b].0),
        _ => [[T::ZERO; L]; B],
    }
}

/// One block of B rows times z (plus `init`, when given): `coefs` holds B coefficients per column of
/// `runs`. Not inlined: on its own the compiler keeps the B x L accumulators in registers, one vector
/// load of z and B vector FMAs per column (inlined into the step loop it shuffles lanes instead).
#[inline(never)]
pub(super) fn block<T: Real, const L: usize, const B: usize>(
    runs: &[(usize, usize)],
    coefs: &[Lanes<T, L>],
    z: &[Lanes<T, L>],
    init: Option<&[Lanes<T, L>]>,
    out: &mut [Lanes<T, L>],
) {
    let mut acc = start::<T, L, B>(init);
    for_columns::<_, _, B>(runs, coefs, z, |c, v| {
        for b in 0..B {
            for l in 0..L {
                acc[b][l] = fma(c[b][l], v[l], acc[b][l]);
            }
        }
    });
    // One length check for the block (its B rows), not one per row.
    if let Some(out) = out.first_chunk_mut::<B>() {
        for (o, a) in out.iter_mut().zip(acc) {
            o.0 = a;
        }
    }
}

/// [`block`] with one coefficient for every lane (broadcast).
#[inline(never)]
pub(super) fn block_uniform<T: Real, const L: usize, const B: usize>(
    runs: &[(usize, usize)],
    coefs: &[T],
    z: &[Lanes<T, L>],
    init: Option<&[Lanes<T, L>]>,
    out: &mut [Lanes<T, L>],
) {
    let mut acc = start::<T, L, B>(init);
    for_columns::<_, _, B>(runs, coefs, z, |c, v| {
        for b in 0..B {
            for l in 0..L {
                acc[b][l] = fma(c[b], v[l], acc[b][l]);
            }
        }
    });
    // One length check for the block (its B rows), not one per row.
    if let Some(out) = out.first_chunk_mut::<B>() {
        for (o, a) in out.iter_mut().zip(acc) {
            o.0 = a;
        }
    }
}
