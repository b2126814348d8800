//! The back substitution shared by the one-frequency and the batched solve.
//!
//! Both solves eliminate `jw I - H` to an upper-triangular `U` in split real and imaginary arrays and then
//! solve `U x = y` with the same operations in the same order, on `f64` for one frequency and on a vector
//! of [`super::LANES`] frequencies for the batch; one generic function serves both, so the two paths give
//! the same bits per frequency by construction. The elimination steps are not shared: the one-frequency
//! solve skips a step whose sub-diagonal entry is zero, the batch eliminates it with a zero factor (a
//! branch per lane would serialise them), and the two differ in the sign of zeros and where infinities
//! meet that zero factor.

use std::ops::{Add, Mul, Sub, SubAssign};

/// Solves `U x = y` in place, `U` upper triangular (row-major `n x n`, real parts in `re`, imaginary in
/// `im`), `y` in `x_re`, `x_im` on entry and `x` on return, given the reciprocal pivots `1 / U[i][i]` in
/// `inv_re`, `inv_im`. Each row sums from the far end, so that the newest unknown `x[i + 1]` enters last.
#[inline(always)]
pub(super) fn back_substitute<T>(
    n: usize,
    (re, im): (&[T], &[T]),
    (x_re, x_im): (&mut [T], &mut [T]),
    (inv_re, inv_im): (&[T], &[T]),
) where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<Output = T> + SubAssign,
{
    for i in (0..n).rev() {
        let row = i * n;
        let (mut sr, mut si) = (x_re[i], x_im[i]);
        let len = n - i - 1;
        let (ur, ui) = (&re[row + i + 1..][..len], &im[row + i + 1..][..len]);
        let (vr, vi) = (&x_re[i + 1..][..len], &x_im[i + 1..][..len]);
        for j in (0..len).rev() {
            sr -= ur[j] * vr[j] - ui[j] * vi[j];
            si -= ur[j] * vi[j] + ui[j] * vr[j];
        }
        x_re[i] = sr * inv_re[i] - si * inv_im[i];
        x_im[i] = sr * inv_im[i] + si * inv_re[i];
    }
}
