//! The packed rows, the 2x2 pairs and the Wk filter's rows against dense products, in f64 and f32.

use super::cache::ByLanes;
use super::cost::{BLOCK_RUN, BLOCK_UNIFORM, block_cost, column_cost, column_runs, pattern_cost};
use super::filter::{Filter, FilterRows, FilterState};
use super::float::Lanes;
use super::pack::Rows;
use super::pairs::{PAIRS_TAIL, Pairs, in_block};
use crate::time::iso2631::WeightingFilter;
use nalgebra::DMatrix;

/// z of `columns` entries in 16 f32 lanes, entry (c, l) = `value(c, l)`, and the same values in f64.
fn f32_z(
    columns: std::ops::Range<usize>,
    value: impl Fn(usize, usize) -> f32,
) -> (Vec<Lanes<f32, 16>>, Vec<Lanes<f64, 16>>) {
    let z32: Vec<Lanes<f32, 16>> = columns
        .map(|c| Lanes(std::array::from_fn(|l| value(c, l))))
        .collect();
    let z64 = z32.iter().map(|v| Lanes(v.0.map(f64::from))).collect();
    (z32, z64)
}

/// The rows times z, densely, lane by lane.
fn dense<const L: usize>(m: [&DMatrix<f64>; L], z: &[Lanes<f64, L>]) -> Vec<[f64; L]> {
    (0..m[0].nrows())
        .map(|r| std::array::from_fn(|l| (0..m[l].ncols()).map(|c| m[l][(r, c)] * z[c][l]).sum()))
        .collect()
}

fn check<const L: usize>(m: [&DMatrix<f64>; L], uniform: bool) -> Rows<f64, L> {
    let width = m[0].ncols();
    let z: Vec<Lanes<f64, L>> = (0..width)
        .map(|c| {
            Lanes(std::array::from_fn(|l| {
                0.5 + c as f64 * 0.25 - l as f64 * 0.125
            }))
        })
        .collect();
    let rows = Rows::<f64, L>::pack(m);
    assert_eq!(rows.uniform.is_some(), uniform);
    let mut out = vec![Lanes([f64::NAN; L]); rows.len()];
    rows.apply(&z, &mut out);
    assert_like_dense(&out, m, &z);
    rows
}

/// `out` is the lanes' matrices `m` times `z`, to 1e-12 relative (or absolute below 1), row by row.
fn assert_like_dense<const L: usize>(
    out: &[Lanes<f64, L>],
    m: [&DMatrix<f64>; L],
    z: &[Lanes<f64, L>],
) {
    let want = dense(m, z);
    assert_eq!(out.len(), want.len());
    for (r, (got, want)) in out.iter().zip(want).enumerate() {
        for l in 0..L {
            assert!(
                (got[l] - want[l]).abs() <= 1e-12 * want[l].abs().max(1.0),
                "row {r}"
            );
        }
    }
}

#[test]
fn f32_state_rows_keep_the_small_part_of_a_step_near_the_identity() {
    // A step I + 1e-6 K over [x, u]: in f32 an entry 1 - 1e-6 k keeps the small part to only about
    // 6e-8 / 1e-6 = 6% of itself, its difference from the identity to f32's 6e-8 of itself.
    let small = 1e-6;
    let m = DMatrix::from_fn(6, 8, |r, c| {
        let k = 1.0 + 0.37 * r as f64 - 0.21 * c as f64;
        let k = if (r / 2 == c / 2) || c >= 6 { k } else { 0.0 };
        f64::from(u8::from(r == c)) + small * k
    });
    let (z32, z64) = f32_z(0..8, |c, l| 0.5 + 0.25 * c as f32 - 0.03 * l as f32);
    let want = dense([&m; 16], &z64);
    // The step's coefficients rounded to f32 as they are (not less the identity) give the change
    // to about 6e-8 / 1e-6 of itself: what the packing less the identity avoids.
    let mut rounded = 0.0f64;
    for r in 0..6 {
        for l in 0..16 {
            let got: f64 = (0..8)
                .map(|c| f64::from(m[(r, c)] as f32) * z64[c][l])
                .sum::<f64>();
            let change = want[r][l] - z64[r][l];
            rounded = rounded.max((got - z64[r][l] - change).abs() / change.abs());
        }
    }
    assert!(rounded > 1e-3, "{rounded}");
    // Less the identity, the product's sum is the change plus z's entry: compare before that sum.
    let mut changes = vec![Lanes([f32::NAN; 16]); 6];
    let zero = vec![Lanes([0.0f32; 16]); 6];
    Rows::<f32, 16>::pack_state([&m; 16]).apply_from(&z32, Some(&zero), &mut changes);
    let mut worst = 0.0f64;
    for r in 0..6 {
        for l in 0..16 {
            let change = want[r][l] - z64[r][l];
            worst = worst.max((f64::from(changes[r][l]) - change).abs() / change.abs());
        }
    }
    assert!(worst < 1e-5, "the change to {worst} relative");
    // And the whole product, the change added to z's entry, is that to f32's rounding of the sum
    // (one rounding per multiply-add into it, at most 4 columns per row).
    let mut out = vec![Lanes([f32::NAN; 16]); 6];
    Rows::<f32, 16>::pack_state([&m; 16]).apply(&z32, &mut out);
    for r in 0..6 {
        for l in 0..16 {
            let error = (f64::from(out[r][l]) - want[r][l]).abs();
            let bound = 4.0 * f64::from(f32::EPSILON) * want[r][l].abs();
            assert!(error <= bound, "row {r} lane {l}: {error}");
        }
    }
    // In f64 the state rows pack plainly, the product the dense one.
    let packed = Rows::<f64, 16>::pack_state([&m; 16]);
    assert!(!packed.increment);
    let mut out = vec![Lanes([f64::NAN; 16]); 6];
    packed.apply(&z64, &mut out);
    assert_like_dense(&out, [&m; 16], &z64);
    // The Wk filter's pairs in f32, less the identity (the own column added back): the same product,
    // to f32's rounding of it.
    let f = Filter::new(&WeightingFilter::new(&crate::time::iso2631::WK, 1e-4));
    let rows = FilterRows::<f32, 16>::pack(&f);
    assert!(matches!(rows.state, FilterState::Pairs(_)));
    let (fz32, fz64) = f32_z(0..f.order + 2, |c, l| {
        1.0 - 0.1 * c as f32 + 0.01 * l as f32
    });
    let mut fout = vec![Lanes([f32::NAN; 16]); f.order + 1];
    rows.apply(&fz32, &mut fout);
    let want = dense([&f.step; 16], &fz64);
    for r in 0..=f.order {
        for l in 0..16 {
            let scale = want[r][l].abs().max(fz64[r.min(f.order - 1)][l].abs());
            assert!(
                (f64::from(fout[r][l]) - want[r][l]).abs() <= 1e-6 * scale,
                "filter row {r}"
            );
        }
    }
}

#[test]
fn f32_state_rows_of_distinct_lanes_and_a_dense_filter_multiply_like_the_dense_rows() {
    // Per-lane matrices near the identity, packed less it: the product to f32's rounding of it.
    let near = |scale: f64| {
        DMatrix::from_fn(5, 7, |r, c| {
            f64::from(u8::from(r == c)) + scale * (0.3 + 0.1 * r as f64 - 0.05 * c as f64)
        })
    };
    let (a, b) = (near(1e-4), near(-2e-4));
    let lanes: [&DMatrix<f64>; 16] = std::array::from_fn(|l| if l % 3 == 0 { &a } else { &b });
    let rows = Rows::<f32, 16>::pack_state(lanes);
    assert!(rows.increment && rows.uniform.is_none());
    let (z32, z64) = f32_z(0..7, |c, l| 0.2 + 0.3 * c as f32 - 0.02 * l as f32);
    let mut out = vec![Lanes([f32::NAN; 16]); 5];
    rows.apply(&z32, &mut out);
    let want = dense(lanes, &z64);
    for r in 0..5 {
        for l in 0..16 {
            let bound = 8.0 * f64::from(f32::EPSILON) * want[r][l].abs();
            assert!(
                (f64::from(out[r][l]) - want[r][l]).abs() <= bound,
                "row {r} lane {l}"
            );
        }
    }
    // A filter whose state rows are not block diagonal takes `Rows` for them, less the identity in
    // f32, its output row plain.
    let step = DMatrix::from_fn(4, 5, |r, c| {
        let v = 0.01 * (1.0 + r as f64 + 0.5 * c as f64);
        if r < 3 && r == c { 1.0 - v } else { v }
    });
    let f = Filter {
        order: 3,
        d: 0.25,
        step,
        packed: ByLanes::default(),
    };
    let packed = FilterRows::<f32, 16>::pack(&f);
    let FilterState::Rows(state) = &packed.state else {
        panic!("a dense filter's state rows are not pairs");
    };
    assert!(state.increment && !packed.output.increment);
    let (fz32, fz64) = f32_z(0..5, |c, l| 1.0 - 0.2 * c as f32 + 0.05 * l as f32);
    let mut fout = vec![Lanes([f32::NAN; 16]); 4];
    packed.apply(&fz32, &mut fout);
    let want = dense([&f.step; 16], &fz64);
    for r in 0..4 {
        for l in 0..16 {
            let bound = 8.0 * f64::from(f32::EPSILON) * want[r][l].abs().max(1.0);
            assert!(
                (f64::from(fout[r][l]) - want[r][l]).abs() <= bound,
                "row {r} lane {l}"
            );
        }
    }
}

#[test]
fn pairs_multiply_like_the_dense_rows_and_refuse_entries_off_their_blocks() {
    // Five blocked columns (two 2x2 blocks and a last 1x1) and a tail of two.
    let m = DMatrix::from_fn(5, 7, |r, c| {
        if c >= 5 || in_block(r, c) {
            1.0 + 0.5 * r as f64 - 0.25 * c as f64
        } else {
            0.0
        }
    });
    let other = m.map(|v| -3.0 * v);
    let lanes = [&m, &other, &m, &other];
    let z: Vec<Lanes<f64, 4>> = (0..7)
        .map(|c| Lanes(std::array::from_fn(|l| 0.3 + c as f64 - 0.7 * l as f64)))
        .collect();
    let pairs = Pairs::<f64, 4>::pack(lanes, 5, 2).expect("block diagonal");
    assert_eq!(pairs.fmas(), 5 * 4);
    let mut out = vec![Lanes([f64::NAN; 4]); 5];
    pairs.apply(&z, &mut out);
    assert_like_dense(&out, lanes, &z);
    // A tail longer than the unrolled forms take is refused (such rows pack as `Rows`).
    let wide = DMatrix::from_fn(5, 10, |r, c| {
        if c >= 5 || in_block(r, c) {
            0.5 - 0.125 * r as f64 + 0.375 * c as f64
        } else {
            0.0
        }
    });
    assert!(Pairs::<f64, 4>::pack([&wide; 4], 5, 5).is_none());
    // The longest it takes, multiplied like the dense rows.
    let three = wide.columns(0, 5 + PAIRS_TAIL).into_owned();
    let z3: Vec<Lanes<f64, 4>> = (0..three.ncols())
        .map(|c| {
            Lanes(std::array::from_fn(|l| {
                1.5 - 0.2 * c as f64 + 0.3 * l as f64
            }))
        })
        .collect();
    let pairs = Pairs::<f64, 4>::pack([&three; 4], 5, PAIRS_TAIL).expect("block diagonal");
    let mut out = vec![Lanes([f64::NAN; 4]); 5];
    pairs.apply(&z3, &mut out);
    assert_like_dense(&out, [&three; 4], &z3);
    let mut coupled = m.clone();
    coupled[(1, 2)] = 1e-3;
    assert!(Pairs::<f64, 4>::pack([&m, &coupled, &m, &m], 5, 2).is_none());
    // The Wk filter's partial-fraction realisation is block diagonal: its state rows pack as pairs.
    let f = Filter::new(&WeightingFilter::new(&crate::time::iso2631::WK, 1e-3));
    let packed = FilterRows::<f64, 4>::pack(&f);
    assert!(matches!(packed.state, FilterState::Pairs(_)));
    let z: Vec<Lanes<f64, 4>> = (0..f.order + 2)
        .map(|c| Lanes(std::array::from_fn(|l| 1.0 - 0.1 * c as f64 + l as f64)))
        .collect();
    let mut out = vec![Lanes([f64::NAN; 4]); f.order + 1];
    packed.apply(&z, &mut out);
    assert_like_dense(&out, [&f.step; 4], &z);
}

#[test]
fn rows_pack_shared_and_per_lane_matrices_and_multiply_alike() {
    // A block-diagonal pattern (pairs of rows with their own columns) and a dense last row.
    let m = DMatrix::from_fn(9, 10, |r, c| {
        let pair = r < 8 && (c / 2 == r / 2 || c >= 8);
        if pair || r == 8 {
            1.0 + r as f64 + 0.1 * c as f64
        } else {
            0.0
        }
    });
    // The packing's instruction estimate is below both keeping the pairs apart (4 blocks of 2 rows
    // and the dense row) and every row alone (9 blocks).
    let cost = |rows: &Rows<f64, 4>, uniform: bool| -> usize {
        rows.blocks
            .iter()
            .map(|b| {
                let runs = &rows.runs[b.runs.0..b.runs.1];
                let cols = runs.iter().map(|&(_, n)| n).sum();
                block_cost::<f64, 4>(b.size, cols, runs.len(), uniform)
            })
            .sum()
    };
    let pattern = |r: usize| -> Vec<bool> { (0..10).map(|c| m[(r, c)] != 0.0).collect() };
    let other = m.map(|v| 2.0 * v);
    for (lanes, uniform) in [([&m; 4], true), ([&m, &other, &m, &m], false)] {
        let packed = check::<4>(lanes, uniform);
        let last = pattern_cost::<f64, 4>(&pattern(8), 1, uniform);
        let pairs_apart: usize = (0..4)
            .map(|k| pattern_cost::<f64, 4>(&pattern(2 * k), 2, uniform))
            .sum::<usize>()
            + last;
        let rows_alone: usize = (0..8)
            .map(|r| pattern_cost::<f64, 4>(&pattern(r), 1, uniform))
            .sum::<usize>()
            + last;
        assert!(cost(&packed, uniform) <= pairs_apart.min(rows_alone));
        assert!(packed.blocks.len() < 9, "{:?}", packed.blocks);
        // The multiply-adds counted are the nonzeros, not the zeros a block multiplies.
        let nonzeros: usize = (0..9)
            .map(|r| pattern(r).iter().filter(|&&b| b).count())
            .sum();
        assert_eq!(packed.fmas(), nonzeros);
    }
    // A gap of zero columns inside a block's columns is multiplied when that is cheaper than a
    // second run: two columns for one row (a few instructions each), not for six.
    let gapped = [true, false, false, true];
    assert!(2 * column_cost::<f64, 8>(1, true) < BLOCK_RUN);
    assert!(2 * column_cost::<f64, 8>(6, true) >= BLOCK_RUN);
    assert_eq!(column_runs::<f64, 8>(&gapped, 1, true), vec![(0, 4)]);
    assert_eq!(
        column_runs::<f64, 8>(&gapped, 6, true),
        vec![(0, 1), (3, 1)]
    );
    // Row 3 copies column 4 (its only entry, 1 in every lane): a copy, no multiply-add.
    let mut sparse = DMatrix::zeros(4, 9);
    for (r, c) in [(0, 0), (0, 2), (1, 8), (2, 0), (2, 5)] {
        sparse[(r, c)] = 1.0 + (r + c) as f64;
    }
    sparse[(3, 4)] = 1.0;
    let other_sparse = sparse.map(|v| -0.5 * v);
    // Multiplied like the dense product (`check`), with rows over gapped and joined runs.
    let packed = check::<8>([&sparse; 8], true);
    assert_eq!(packed.fmas(), 5);
    assert_eq!(packed.blocks.last().and_then(|b| b.copy), Some(4));
    check::<8>(
        std::array::from_fn(|l| if l == 3 { &other_sparse } else { &sparse }),
        false,
    );
    // Dense rows share every column: blocks of the most rows.
    let full = DMatrix::from_fn(14, 21, |r, c| (r * 21 + c) as f64 + 1.0);
    let dense_rows = check::<8>([&full; 8], true);
    assert_eq!(dense_rows.blocks.len(), 14usize.div_ceil(BLOCK_UNIFORM));
    assert_eq!(dense_rows.fmas(), 14 * 21);
}
