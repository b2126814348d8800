//! [`LANES`] frequencies solved at once, lane by lane the same operations as the one-frequency solve.

use super::{
    FrequencyError, FrequencyResponse, InputChannel, LinearResponse, check_frequencies, solve,
};
use nalgebra::Complex;
use std::f64::consts::PI;

/// Frequencies solved together by [`LinearResponse::response_batch`] (and so by [`LinearResponse::sweep`]).
pub const LANES: usize = 8;

/// The frequencies of a batch, one per lane (one AVX-512 register).
type Lanes = wide::f64x8;

/// Scratch space for [`LinearResponse::response_batch`].
#[derive(Debug, Clone)]
pub struct BatchWorkspace {
    re: Vec<Lanes>,
    im: Vec<Lanes>,
    x_re: Vec<Lanes>,
    x_im: Vec<Lanes>,
    inv_re: Vec<Lanes>,
    inv_im: Vec<Lanes>,
}

impl BatchWorkspace {
    /// Space for an `n`-state model.
    pub fn new(n: usize) -> Self {
        let zeros = |k: usize| vec![Lanes::ZERO; k];
        BatchWorkspace {
            re: zeros(n * n),
            im: zeros(n * n),
            x_re: zeros(n),
            x_im: zeros(n),
            inv_re: zeros(n),
            inv_im: zeros(n),
        }
    }
}

impl LinearResponse {
    /// The response of every output to `input` over a list of frequencies (Hz).
    pub fn sweep(
        &self,
        input: InputChannel,
        frequency_hz: &[f64],
    ) -> Result<FrequencyResponse, FrequencyError> {
        check_frequencies(frequency_hz)?;
        let mut workspace = BatchWorkspace::new(self.n);
        let mut values = vec![Vec::with_capacity(frequency_hz.len()); self.outputs.len()];
        let mut out = vec![[Complex::ZERO; LANES]; self.outputs.len()];
        for chunk in frequency_hz.chunks(LANES) {
            // A short last chunk repeats its last frequency in the spare lanes.
            let omegas: [f64; LANES] =
                std::array::from_fn(|l| 2.0 * PI * chunk[l.min(chunk.len() - 1)]);
            self.response_batch(input, omegas, &mut workspace, &mut out)?;
            for (series, v) in values.iter_mut().zip(&out) {
                series.extend_from_slice(&v[..chunk.len()]);
            }
        }
        Ok(FrequencyResponse {
            input: self.input_name(input).to_string(),
            frequency_hz: frequency_hz.to_vec(),
            outputs: self.outputs.clone(),
            values,
        })
    }

    /// [`LinearResponse::response_into`] for [`LANES`] frequencies at once: the same operations, each on
    /// a `wide::f64x8` of the lanes, so that the frequencies' independent dependency chains overlap
    /// (a single frequency's solve is latency-bound: each elimination step waits for a division).
    /// `out[output][lane]`.
    pub fn response_batch(
        &self,
        input: InputChannel,
        omegas: [f64; LANES],
        workspace: &mut BatchWorkspace,
        out: &mut [[Complex<f64>; LANES]],
    ) -> Result<(), FrequencyError> {
        let n = self.n;
        let columns = self.columns(input);
        let BatchWorkspace {
            re,
            im,
            x_re,
            x_im,
            inv_re,
            inv_im,
        } = workspace;
        let w = Lanes::new(omegas);
        for i in 0..n {
            let row = i * n;
            for j in i.saturating_sub(1)..n {
                re[row + j] = Lanes::splat(self.neg_h[row + j]);
                im[row + j] = Lanes::ZERO;
            }
            im[row + i] = w;
            x_re[i] = Lanes::splat(columns.b[i]);
            x_im[i] = w * columns.b_rate[i];
        }
        // Every lane's pivoting and division without branches: the row swap is a select per lane, so
        // each step is a few full-width vector operations on all the lanes.
        for k in 0..n.saturating_sub(1) {
            let (kk, bk) = (k * n + k, (k + 1) * n + k);
            let below = re[bk] * re[bk] + im[bk] * im[bk];
            let above = re[kk] * re[kk] + im[kk] * im[kk];
            let swap = below.simd_gt(above);
            let (upper_re, lower_re) = re.split_at_mut((k + 1) * n);
            let (upper_im, lower_im) = im.split_at_mut((k + 1) * n);
            let len = n - k;
            let (pr, pi) = (&mut upper_re[kk..][..len], &mut upper_im[kk..][..len]);
            let (nr, ni) = (&mut lower_re[k..][..len], &mut lower_im[k..][..len]);
            let exchange = |t: &mut Lanes, b: &mut Lanes| {
                let (tv, bv) = (*t, *b);
                *t = swap.bitselect(bv, tv);
                *b = swap.bitselect(tv, bv);
            };
            for j in 0..len {
                exchange(&mut pr[j], &mut nr[j]);
                exchange(&mut pi[j], &mut ni[j]);
            }
            {
                let (upper, lower) = x_re.split_at_mut(k + 1);
                exchange(&mut upper[k], &mut lower[0]);
                let (upper, lower) = x_im.split_at_mut(k + 1);
                exchange(&mut upper[k], &mut lower[0]);
            }
            // factor = b / a (zero where b is zero: nothing to eliminate, even when a is zero too).
            let (br, bi, ar, ai) = (nr[0], ni[0], pr[0], pi[0]);
            let norm = ar * ar + ai * ai;
            let zero = (br.simd_eq(Lanes::ZERO)) & (bi.simd_eq(Lanes::ZERO));
            let fr = zero.bitselect(Lanes::ZERO, (br * ar + bi * ai) / norm);
            let fi = zero.bitselect(Lanes::ZERO, (bi * ar - br * ai) / norm);
            for j in 1..len {
                let (pr, pi) = (pr[j], pi[j]);
                nr[j] -= fr * pr - fi * pi;
                ni[j] -= fr * pi + fi * pr;
            }
            let (xr, xi) = (x_re[k], x_im[k]);
            x_re[k + 1] -= fr * xr - fi * xi;
            x_im[k + 1] -= fr * xi + fi * xr;
        }
        let mut singular = Lanes::ZERO.simd_ne(Lanes::ZERO);
        for i in 0..n {
            let (pr, pi) = (re[i * n + i], im[i * n + i]);
            let norm = pr * pr + pi * pi;
            singular |= norm.simd_eq(Lanes::ZERO);
            inv_re[i] = pr / norm;
            inv_im[i] = -pi / norm;
        }
        let fail = |mask: Lanes| -> Result<(), FrequencyError> {
            match mask.to_bitmask() {
                0 => Ok(()),
                bits => Err(FrequencyError::Singular {
                    frequency_hz: omegas[bits.trailing_zeros() as usize] / (2.0 * PI),
                }),
            }
        };
        fail(singular)?;
        solve::back_substitute(n, (re, im), (x_re, x_im), (inv_re, inv_im));
        let mut finite = Lanes::ZERO.simd_eq(Lanes::ZERO);
        for (o, y) in out.iter_mut().enumerate() {
            let row = &self.c[o * n..o * n + n];
            let mut yr = Lanes::splat(columns.d[o]);
            let mut yi = w * columns.d_rate[o];
            for j in 0..n {
                yr += x_re[j] * row[j];
                yi += x_im[j] * row[j];
            }
            finite &= yr.is_finite() & yi.is_finite();
            let (yr, yi) = (yr.to_array(), yi.to_array());
            for l in 0..LANES {
                y[l] = Complex::new(yr[l], yi[l]);
            }
        }
        fail(!finite)
    }
}
