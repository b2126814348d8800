//! The Hessenberg reduction of A and the one-frequency response: [`LinearResponse`].

use super::{FrequencyError, FrequencyResponse, OutputRow, check_frequencies, solve};
use crate::system::NumericSystem;
use nalgebra::{Complex, DMatrix, linalg::Hessenberg};
use std::f64::consts::PI;

/// An input channel: a control (actuator force) or a road displacement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputChannel {
    /// Control `i`.
    Control(usize),
    /// Road `i`.
    Road(usize),
}

/// Per-frequency scratch space for [`LinearResponse`], so a sweep allocates nothing per frequency.
#[derive(Debug, Clone)]
pub struct Workspace {
    re: Vec<f64>,
    im: Vec<f64>,
    x_re: Vec<f64>,
    x_im: Vec<f64>,
    inv_re: Vec<f64>,
    inv_im: Vec<f64>,
}

impl Workspace {
    /// Space for an `n`-state model.
    pub fn new(n: usize) -> Self {
        Workspace {
            re: vec![0.0; n * n],
            im: vec![0.0; n * n],
            x_re: vec![0.0; n],
            x_im: vec![0.0; n],
            inv_re: vec![0.0; n],
            inv_im: vec![0.0; n],
        }
    }
}

/// One input's columns, transformed: `B~`, `B~_rate` over the Hessenberg coordinates, and the feedthrough
/// of every output.
#[derive(Debug, Clone)]
pub(super) struct InputColumns {
    pub(super) b: Vec<f64>,
    pub(super) b_rate: Vec<f64>,
    pub(super) d: Vec<f64>,
    pub(super) d_rate: Vec<f64>,
}

/// The frequency response machinery of one numeric system: A reduced once, O(n^2) per frequency.
#[derive(Debug, Clone)]
pub struct LinearResponse {
    pub(super) n: usize,
    /// -H, H the upper Hessenberg form, row-major, n x n.
    pub(super) neg_h: Vec<f64>,
    /// `C T Q`, row-major, outputs x n.
    pub(super) c: Vec<f64>,
    pub(super) outputs: Vec<String>,
    pub(super) controls: Vec<String>,
    pub(super) roads: Vec<String>,
    pub(super) inputs: Vec<InputColumns>,
}

impl LinearResponse {
    /// Reduces the system's A for its own outputs.
    pub fn new(system: &NumericSystem) -> Result<Self, FrequencyError> {
        Self::with_outputs(system, &OutputRow::all(system))
    }

    /// Reduces the system's A for the given outputs (e.g. its own plus derived ones).
    pub fn with_outputs(
        system: &NumericSystem,
        outputs: &[OutputRow],
    ) -> Result<Self, FrequencyError> {
        system.check()?;
        crate::freq::modal::check_stability(system)?;
        let a = &system.a;
        let n = a.nrows();
        let (balanced, t) = crate::freq::modal::balance(a);
        let (q, h) = if n == 0 {
            (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0))
        } else {
            Hessenberg::new(balanced).unpack()
        };
        let mut h_rows = vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                h_rows[i * n + j] = -h[(i, j)];
            }
        }
        // C~ = C T Q: row o, column j = sum_k c[o][k] t[k] q[k][j].
        let mut c = vec![0.0; outputs.len() * n];
        for (o, row) in outputs.iter().enumerate() {
            for j in 0..n {
                c[o * n + j] = (0..n).map(|k| row.c[k] * t[k] * q[(k, j)]).sum();
            }
        }
        // B~ = Q^T T^-1 b.
        let transform = |b: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|j| (0..n).map(|k| q[(k, j)] * b[k] / t[k]).sum())
                .collect()
        };
        let column =
            |m: &DMatrix<f64>, i: usize| -> Vec<f64> { m.column(i).iter().copied().collect() };
        let mut inputs = Vec::new();
        for i in 0..system.controls.len() {
            inputs.push(InputColumns {
                b: transform(&column(&system.bu, i)),
                b_rate: vec![0.0; n],
                d: outputs.iter().map(|r| r.du[i]).collect(),
                d_rate: vec![0.0; outputs.len()],
            });
        }
        for i in 0..system.roads.len() {
            inputs.push(InputColumns {
                b: transform(&column(&system.bw, i)),
                b_rate: transform(&column(&system.bw_rate, i)),
                d: outputs.iter().map(|r| r.dw[i]).collect(),
                d_rate: outputs.iter().map(|r| r.dw_rate[i]).collect(),
            });
        }
        Ok(LinearResponse {
            n,
            neg_h: h_rows,
            c,
            outputs: outputs.iter().map(|r| r.name.clone()).collect(),
            controls: system.controls.clone(),
            roads: system.roads.clone(),
            inputs,
        })
    }

    /// The number of states.
    pub fn state_count(&self) -> usize {
        self.n
    }

    /// The output names, in the order of every response.
    pub fn outputs(&self) -> &[String] {
        &self.outputs
    }

    /// Input names: controls, then roads.
    pub fn input_names(&self) -> Vec<String> {
        self.controls.iter().chain(&self.roads).cloned().collect()
    }

    /// The road inputs' names.
    pub fn roads(&self) -> &[String] {
        &self.roads
    }

    /// Finds an input by name.
    pub fn input(&self, name: &str) -> Result<InputChannel, FrequencyError> {
        let control = self.controls.iter().position(|c| c == name);
        let road = self.roads.iter().position(|r| r == name);
        match (control, road) {
            (Some(_), Some(_)) => Err(FrequencyError::AmbiguousInput {
                name: name.to_string(),
            }),
            (Some(i), None) => Ok(InputChannel::Control(i)),
            (None, Some(i)) => Ok(InputChannel::Road(i)),
            (None, None) => Err(FrequencyError::UnknownInput {
                name: name.to_string(),
                available: self.input_names().join(", "),
            }),
        }
    }

    /// The name of an input channel.
    pub fn input_name(&self, input: InputChannel) -> &str {
        match input {
            InputChannel::Control(i) => &self.controls[i],
            InputChannel::Road(i) => &self.roads[i],
        }
    }

    /// The transformed columns of an input.
    pub(super) fn columns(&self, input: InputChannel) -> &InputColumns {
        match input {
            InputChannel::Control(i) => &self.inputs[i],
            InputChannel::Road(i) => &self.inputs[self.controls.len() + i],
        }
    }

    /// The response of every output to a unit harmonic `input` at `omega` rad/s, written into `out`
    /// (one entry per output). O(n^2): one Hessenberg solve and the output products.
    pub fn response_into(
        &self,
        input: InputChannel,
        omega: f64,
        workspace: &mut Workspace,
        out: &mut [Complex<f64>],
    ) -> Result<(), FrequencyError> {
        let n = self.n;
        let columns = self.columns(input);
        let singular = || FrequencyError::Singular {
            frequency_hz: omega / (2.0 * PI),
        };
        // Real and imaginary parts in separate arrays (the row updates then vectorise).
        let Workspace {
            re,
            im,
            x_re,
            x_im,
            inv_re,
            inv_im,
        } = workspace;
        // M = jw I - H (upper Hessenberg), right-hand side b + jw b_rate.
        for i in 0..n {
            let start = i.saturating_sub(1);
            let row = i * n;
            re[row + start..row + n].copy_from_slice(&self.neg_h[row + start..row + n]);
            im[row + start..row + n].fill(0.0);
            im[row + i] = omega;
            x_re[i] = columns.b[i];
            x_im[i] = omega * columns.b_rate[i];
        }
        // Elimination with partial pivoting: only row k + 1 has a nonzero below the diagonal in column k,
        // so the pivot is one of two rows and each step updates one row.
        for k in 0..n.saturating_sub(1) {
            let (kk, bk) = (k * n + k, (k + 1) * n + k);
            if re[bk] == 0.0 && im[bk] == 0.0 {
                continue;
            }
            if re[bk] * re[bk] + im[bk] * im[bk] > re[kk] * re[kk] + im[kk] * im[kk] {
                for part in [&mut *re, &mut *im] {
                    let (upper, lower) = part.split_at_mut((k + 1) * n);
                    upper[kk..k * n + n].swap_with_slice(&mut lower[k..n]);
                }
                x_re.swap(k, k + 1);
                x_im.swap(k, k + 1);
            }
            let factor = Complex::new(re[bk], im[bk]) / Complex::new(re[kk], im[kk]);
            let (fr, fi) = (factor.re, factor.im);
            let (upper_re, lower_re) = re.split_at_mut((k + 1) * n);
            let (upper_im, lower_im) = im.split_at_mut((k + 1) * n);
            let len = n - k - 1;
            let (pr, pi) = (&upper_re[kk + 1..][..len], &upper_im[kk + 1..][..len]);
            let (nr, ni) = (&mut lower_re[k + 1..][..len], &mut lower_im[k + 1..][..len]);
            for j in 0..len {
                nr[j] -= fr * pr[j] - fi * pi[j];
                ni[j] -= fr * pi[j] + fi * pr[j];
            }
            let (xr, xi) = (x_re[k], x_im[k]);
            x_re[k + 1] -= fr * xr - fi * xi;
            x_im[k + 1] -= fr * xi + fi * xr;
        }
        // Reciprocal pivots first: independent divisions that pipeline, off the back substitution's chain.
        let (inv_re, inv_im) = (&mut *inv_re, &mut *inv_im);
        for i in 0..n {
            let (pr, pi) = (re[i * n + i], im[i * n + i]);
            let norm = pr * pr + pi * pi;
            if norm == 0.0 {
                return Err(singular());
            }
            inv_re[i] = pr / norm;
            inv_im[i] = -pi / norm;
        }
        solve::back_substitute(n, (re, im), (x_re, x_im), (inv_re, inv_im));
        for (o, y) in out.iter_mut().enumerate() {
            let row = &self.c[o * n..o * n + n];
            let mut yr = columns.d[o];
            let mut yi = omega * columns.d_rate[o];
            let (vr, vi) = (&x_re[..n], &x_im[..n]);
            for j in 0..n {
                yr += row[j] * vr[j];
                yi += row[j] * vi[j];
            }
            if !yr.is_finite() || !yi.is_finite() {
                return Err(singular());
            }
            *y = Complex::new(yr, yi);
        }
        Ok(())
    }

    /// The response of every output to `input` at frequency `f` Hz.
    pub fn at(
        &self,
        input: InputChannel,
        frequency_hz: f64,
    ) -> Result<Vec<Complex<f64>>, FrequencyError> {
        check_frequencies(&[frequency_hz])?;
        let mut out = vec![Complex::ZERO; self.outputs.len()];
        self.response_into(
            input,
            2.0 * PI * frequency_hz,
            &mut Workspace::new(self.n),
            &mut out,
        )?;
        Ok(out)
    }

    /// The response of every output to the road *profile* at `omega` rad/s: every road channel driven by
    /// the same unit harmonic, channel `c` delayed by `delays[c]` s, i.e. `sum_c H_c(jw) e^(-jw tau_c)`
    /// (what a vehicle driving over one road sees, the rear wheels a wheelbase behind). The phase is against
    /// an undelayed channel. `scratch` holds one response per output.
    pub fn road_profile_into(
        &self,
        omega: f64,
        delays: &[f64],
        workspace: &mut Workspace,
        scratch: &mut [Complex<f64>],
        out: &mut [Complex<f64>],
    ) -> Result<(), FrequencyError> {
        if delays.len() != self.roads.len() {
            return Err(FrequencyError::DelayCount {
                expected: self.roads.len(),
                found: delays.len(),
            });
        }
        out.fill(Complex::ZERO);
        for (c, &tau) in delays.iter().enumerate() {
            self.response_into(InputChannel::Road(c), omega, workspace, scratch)?;
            let shift = Complex::from_polar(1.0, -omega * tau);
            for (o, h) in out.iter_mut().zip(scratch.iter()) {
                *o += h * shift;
            }
        }
        Ok(())
    }

    /// [`LinearResponse::road_profile_into`] over a list of frequencies (Hz). The response is named after
    /// the first road channel (for one channel without delay it is [`LinearResponse::sweep`]'s).
    pub fn road_profile_sweep(
        &self,
        delays: &[f64],
        frequency_hz: &[f64],
    ) -> Result<FrequencyResponse, FrequencyError> {
        check_frequencies(frequency_hz)?;
        let Some(first) = self.roads.first() else {
            return Err(FrequencyError::UnknownInput {
                name: "(a road)".into(),
                available: self.input_names().join(", "),
            });
        };
        let mut workspace = Workspace::new(self.n);
        let no = self.outputs.len();
        let (mut scratch, mut out) = (vec![Complex::ZERO; no], vec![Complex::ZERO; no]);
        let mut values = vec![Vec::with_capacity(frequency_hz.len()); no];
        for &f in frequency_hz {
            self.road_profile_into(2.0 * PI * f, delays, &mut workspace, &mut scratch, &mut out)?;
            for (series, v) in values.iter_mut().zip(&out) {
                series.push(*v);
            }
        }
        Ok(FrequencyResponse {
            input: first.clone(),
            frequency_hz: frequency_hz.to_vec(),
            outputs: self.outputs.clone(),
            values,
        })
    }
}
