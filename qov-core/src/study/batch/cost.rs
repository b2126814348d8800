//! The instruction-count model the packing uses to choose blocks of rows and runs of columns.

/// The most rows a block of [`Rows`](super::pack::Rows) computes together when the lanes' coefficients
/// differ, with entries of two registers (the cap [`block_limit`] takes for them; rows are then spread
/// evenly over the blocks they need): one chain of fused multiply-adds per row and lane vector, enough
/// independent chains to cover the FMA latency, few enough to stay in registers (the coefficients are
/// memory operands): with 8 lanes, 7 rows' 14 accumulators and z's column (2) take the sixteen AVX2
/// registers, where 8 rows' 16 would spill.
pub(super) const BLOCK: usize = 7;

/// The most rows a block computes together when every lane has the same coefficients, with entries of
/// two registers (the cap [`block_limit`] takes for them): each coefficient
/// is broadcast into a register of its own, so with 8 lanes (two AVX2 registers) the 6 rows' 12
/// accumulators, the column of z (2) and the broadcast coefficient (1) fit in the sixteen registers.
pub(super) const BLOCK_UNIFORM: usize = 6;

/// The AVX2 registers (32 bytes each) one entry of `L` lanes of `T` takes.
pub(super) fn vectors<T, const L: usize>() -> usize {
    (L * std::mem::size_of::<T>()).div_ceil(32)
}

/// The most rows a block takes with `L` lanes of `T`: its rows' accumulators, z's column and (for
/// shared coefficients) the broadcast coefficient in the sixteen AVX2 registers, as [`BLOCK`] and
/// [`BLOCK_UNIFORM`] are for entries of two registers ([`super::LANES`] of f64, [`super::LANES_F32`]
/// of f32); with four (32 f32 lanes), 3 rows with per-lane coefficients, 2 with shared ones.
pub(super) fn block_limit<T, const L: usize>(uniform: bool) -> usize {
    let v = vectors::<T, L>();
    let free = 16usize.saturating_sub(v + usize::from(uniform));
    (free / v).clamp(1, if uniform { BLOCK_UNIFORM } else { BLOCK })
}

/// The instructions of one block call beside its runs' and columns' (the call, the accumulators' set-up
/// and stores, the dispatch), as counted in the compiled block. The packing merges rows into a block,
/// and bridges gaps between column runs, when that costs fewer instructions: a proxy of the kernel's
/// time, which follows its vector instructions more than its integer ones.
pub(super) const BLOCK_CALL: usize = 40;

/// The instructions of one run of consecutive columns of a block beside its columns': the run's bounds
/// checks and the set-up, odd column and end of its loop.
pub(super) const BLOCK_RUN: usize = 30;

/// The instructions of one column of a block beside its loads and multiply-adds: the loop control, which
/// the compiled loop shares between the two columns it takes per turn.
pub(super) const BLOCK_COLUMN: usize = 2;

/// The instructions one column of a block of `size` rows costs with `L` lanes of `T` (in AVX2 vectors
/// of 32 bytes): its z vectors' loads and, per row, a multiply-add per vector and, for shared
/// coefficients, the coefficient's broadcast.
pub(super) fn column_cost<T, const L: usize>(size: usize, uniform: bool) -> usize {
    let vectors = vectors::<T, L>();
    BLOCK_COLUMN + vectors + size * (vectors + usize::from(uniform))
}

/// The instructions of a block of `size` rows over `cols` columns in `runs` runs (see [`column_cost`]).
pub(super) fn block_cost<T, const L: usize>(
    size: usize,
    cols: usize,
    runs: usize,
    uniform: bool,
) -> usize {
    BLOCK_CALL + runs * BLOCK_RUN + cols * column_cost::<T, L>(size, uniform)
}

/// The columns of `pattern` (a block's union of nonzero columns) as runs of consecutive columns
/// (first, count): the maximal runs of nonzero columns, joined across a gap of zero columns when the
/// gap's multiply-adds cost fewer instructions than another run.
pub(super) fn column_runs<T, const L: usize>(
    pattern: &[bool],
    size: usize,
    uniform: bool,
) -> Vec<(usize, usize)> {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for c in (0..pattern.len()).filter(|&c| pattern[c]) {
        match runs.last_mut() {
            Some((first, count))
                if (c - (*first + *count)) * column_cost::<T, L>(size, uniform) < BLOCK_RUN =>
            {
                *count = c + 1 - *first;
            }
            _ => runs.push((c, 1)),
        }
    }
    runs
}

/// The cost of a block of `size` rows over the nonzero columns `pattern` (see [`column_runs`]).
pub(super) fn pattern_cost<T, const L: usize>(
    pattern: &[bool],
    size: usize,
    uniform: bool,
) -> usize {
    let runs = column_runs::<T, L>(pattern, size, uniform);
    let cols = runs.iter().map(|&(_, n)| n).sum();
    block_cost::<T, L>(size, cols, runs.len(), uniform)
}
