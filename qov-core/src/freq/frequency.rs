//! Linear frequency response of any input-output pair: transmissibility, magnitude and phase.
//!
//! For x' = A x + B u + B_rate u', y = C x + D u + D_rate u' (the rate terms are the road-velocity matrices
//! `Bw_rate`, `Dw_rate`, present when a damper ends on a road), the response of the outputs to a unit
//! harmonic input `u = e^{j w t}` is
//!
//! ```text
//! H(jw) = C (jw I - A)^-1 (B + jw B_rate) + D + jw D_rate
//! ```
//!
//! A is reduced once ([`LinearResponse::new`]): balanced by powers of two (`A_b = T^-1 A T`, `T` diagonal)
//! and brought to upper Hessenberg form by an orthogonal similarity (`A_b = Q H Q^T`). Then
//! `(jw I - A)^-1 = T Q (jw I - H)^-1 Q^T T^-1`, so `B~ = Q^T T^-1 B` and `C~ = C T Q` are formed once and each
//! frequency costs one Hessenberg solve, Gaussian elimination with partial pivoting that only ever compares
//! two rows: O(n^2) instead of the O(n^3) of a dense complex LU. [`LinearResponse::sweep`] solves
//! [`LANES`] frequencies at once, lane by lane the same operations, so their dependency chains overlap.
//! The Hessenberg form is used rather than the eigen decomposition because it needs no assumption on A: it
//! is backward stable for defective or nearly defective A, where an eigenvector basis is ill-conditioned.
//!
//! [`LinearResponse::road_profile_sweep`] gives the response to the road *profile*: every road channel
//! driven at once, each delayed by its own delay, `sum_c H_c(jw) e^(-jw tau_c)` (what the controller-in-the-
//! loop sine sweep of [`crate::freq::sine_sweep`] drives, and what [`crate::freq::spectral`] integrates).
//!
//! A [`FrequencyResponse`] holds the complex responses of every output; [`Transmissibility`] is its
//! magnitude (and phase) view, which is also what a simulated sine sweep produces, so the criteria of
//! [`crate::freq::criteria`] work on either.

use crate::system::NumericSystem;
use nalgebra::{Complex, DMatrix, linalg::Hessenberg};
use std::f64::consts::PI;

/// Why a frequency response could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrequencyError {
    /// No input of this name.
    #[error("unknown input `{name}`; the model's inputs are: {available}")]
    UnknownInput {
        /// The name given.
        name: String,
        /// The inputs, comma-separated.
        available: String,
    },
    /// A control and a road share the name.
    #[error("input name `{name}` is both a control and a road input")]
    AmbiguousInput {
        /// The name.
        name: String,
    },
    /// No output of this name.
    #[error("unknown output `{name}`; the outputs are: {available}")]
    UnknownOutput {
        /// The name given.
        name: String,
        /// The outputs, comma-separated.
        available: String,
    },
    /// A frequency is negative, NaN or infinite.
    #[error("frequency {value} Hz is not a finite, non-negative number")]
    BadFrequency {
        /// The value.
        value: f64,
    },
    /// jw is an eigenvalue of A (an undamped model exactly at resonance): the response is infinite.
    #[error(
        "the response is infinite at {frequency_hz} Hz: j*2*pi*f is an eigenvalue of A (an undamped resonance)"
    )]
    Singular {
        /// The frequency.
        frequency_hz: f64,
    },
    /// The state matrix has a non-finite entry.
    #[error("the state matrix has a non-finite entry; check the parameter values")]
    NonFinite,
    /// A grid cannot be built from these settings.
    #[error("{0}")]
    Grid(String),
    /// The road delays do not match the road channels.
    #[error("{found} road delays given for {expected} road channels")]
    DelayCount {
        /// The model's road channels.
        expected: usize,
        /// Delays given.
        found: usize,
    },
}

/// How the points of a frequency grid are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spacing {
    /// Equal ratios between neighbours (needs a positive lower end).
    Log,
    /// Equal steps.
    Linear,
}

/// `points` frequencies from `from` to `to` Hz inclusive, spaced as asked.
pub fn grid(
    from: f64,
    to: f64,
    points: usize,
    spacing: Spacing,
) -> Result<Vec<f64>, FrequencyError> {
    if !from.is_finite() || !to.is_finite() {
        return Err(FrequencyError::Grid(format!(
            "the frequency range must be finite, found {from} to {to} Hz"
        )));
    }
    if from < 0.0 {
        return Err(FrequencyError::Grid(format!(
            "the lower frequency must not be negative, found {from} Hz"
        )));
    }
    if from >= to {
        return Err(FrequencyError::Grid(format!(
            "the lower frequency must be below the upper one, found {from} to {to} Hz"
        )));
    }
    if points < 2 {
        return Err(FrequencyError::Grid(format!(
            "a frequency range needs at least 2 points, found {points}"
        )));
    }
    let last = (points - 1) as f64;
    Ok(match spacing {
        Spacing::Linear => (0..points)
            .map(|i| {
                if i + 1 == points {
                    to
                } else {
                    from + (to - from) * (i as f64 / last)
                }
            })
            .collect(),
        Spacing::Log => {
            if from <= 0.0 {
                return Err(FrequencyError::Grid(format!(
                    "log spacing needs a positive lower frequency, found {from} Hz (use linear spacing to start at 0)"
                )));
            }
            let (a, b) = (from.ln(), to.ln());
            (0..points)
                .map(|i| match i {
                    0 => from,
                    _ if i + 1 == points => to,
                    _ => (a + (b - a) * (i as f64 / last)).exp(),
                })
                .collect()
        }
    })
}

/// Checks a list of frequencies: each finite and non-negative.
pub fn check_frequencies(frequencies: &[f64]) -> Result<(), FrequencyError> {
    match frequencies.iter().find(|f| !f.is_finite() || **f < 0.0) {
        Some(&value) => Err(FrequencyError::BadFrequency { value }),
        None => Ok(()),
    }
}

/// One output as a linear function of state and inputs: `y = c x + du u + dw w + dw_rate w'`.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRow {
    /// Its name.
    pub name: String,
    /// Over the states.
    pub c: Vec<f64>,
    /// Over the controls.
    pub du: Vec<f64>,
    /// Over the roads.
    pub dw: Vec<f64>,
    /// Over the road rates.
    pub dw_rate: Vec<f64>,
}

impl OutputRow {
    /// Output `i` of a numeric system.
    pub fn of(system: &NumericSystem, i: usize) -> Self {
        let row = |m: &DMatrix<f64>| m.row(i).iter().copied().collect();
        OutputRow {
            name: system.outputs[i].clone(),
            c: row(&system.c),
            du: row(&system.du),
            dw: row(&system.dw),
            dw_rate: row(&system.dw_rate),
        }
    }

    /// Every output of a numeric system.
    pub fn all(system: &NumericSystem) -> Vec<Self> {
        (0..system.outputs.len())
            .map(|i| Self::of(system, i))
            .collect()
    }

    /// `self - other`, named `name`.
    pub fn minus(&self, other: &OutputRow, name: impl Into<String>) -> Self {
        let sub = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x - y).collect();
        OutputRow {
            name: name.into(),
            c: sub(&self.c, &other.c),
            du: sub(&self.du, &other.du),
            dw: sub(&self.dw, &other.dw),
            dw_rate: sub(&self.dw_rate, &other.dw_rate),
        }
    }

    /// Whether two rows are the same linear function (names aside), to a relative tolerance.
    pub fn same_as(&self, other: &OutputRow, tolerance: f64) -> bool {
        let all = |r: &OutputRow| {
            r.c.iter()
                .chain(&r.du)
                .chain(&r.dw)
                .chain(&r.dw_rate)
                .copied()
                .collect::<Vec<f64>>()
        };
        let (a, b) = (all(self), all(other));
        let scale = a.iter().chain(&b).fold(0.0_f64, |m, v| m.max(v.abs()));
        a.len() == b.len()
            && a.iter()
                .zip(&b)
                .all(|(x, y)| (x - y).abs() <= tolerance * scale)
    }
}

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
struct InputColumns {
    b: Vec<f64>,
    b_rate: Vec<f64>,
    d: Vec<f64>,
    d_rate: Vec<f64>,
}

/// The frequency response machinery of one numeric system: A reduced once, O(n^2) per frequency.
#[derive(Debug, Clone)]
pub struct LinearResponse {
    n: usize,
    /// -H, H the upper Hessenberg form, row-major, n x n.
    neg_h: Vec<f64>,
    /// `C T Q`, row-major, outputs x n.
    c: Vec<f64>,
    outputs: Vec<String>,
    controls: Vec<String>,
    roads: Vec<String>,
    inputs: Vec<InputColumns>,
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
        let a = &system.a;
        let n = a.nrows();
        if a.iter().any(|v| !v.is_finite()) {
            return Err(FrequencyError::NonFinite);
        }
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

    fn columns(&self, input: InputChannel) -> &InputColumns {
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
        // Back substitution, summing from the far end so that the newest unknown x[i + 1] enters last.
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

/// Complex responses of outputs to one input over a list of frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyResponse {
    /// The input's name.
    pub input: String,
    /// The frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Output names.
    pub outputs: Vec<String>,
    /// `values[output][frequency]`: the response per unit input.
    pub values: Vec<Vec<Complex<f64>>>,
}

impl FrequencyResponse {
    fn index(&self, name: &str) -> Result<usize, FrequencyError> {
        self.outputs
            .iter()
            .position(|o| o == name)
            .ok_or_else(|| FrequencyError::UnknownOutput {
                name: name.to_string(),
                available: self.outputs.join(", "),
            })
    }

    /// One output's complex response.
    pub fn output(&self, name: &str) -> Result<&[Complex<f64>], FrequencyError> {
        Ok(&self.values[self.index(name)?])
    }

    /// The ratio of two outputs' responses to the same input, e.g. seat-to-head `z1 / zst`, frequency by
    /// frequency (NaN-free only where the denominator is nonzero).
    pub fn ratio(
        &self,
        numerator: &str,
        denominator: &str,
    ) -> Result<Vec<Complex<f64>>, FrequencyError> {
        let (a, b) = (self.output(numerator)?, self.output(denominator)?);
        Ok(a.iter().zip(b).map(|(x, y)| x / y).collect())
    }

    /// Appends the ratio `numerator / denominator` as an output named `NUMERATOR/DENOMINATOR`.
    pub fn add_ratio(
        &mut self,
        numerator: &str,
        denominator: &str,
    ) -> Result<String, FrequencyError> {
        let values = self.ratio(numerator, denominator)?;
        let name = format!("{numerator}/{denominator}");
        self.outputs.push(name.clone());
        self.values.push(values);
        Ok(name)
    }

    /// Magnitudes and phases.
    pub fn transmissibility(&self) -> Transmissibility {
        Transmissibility {
            input: self.input.clone(),
            frequency_hz: self.frequency_hz.clone(),
            outputs: self.outputs.clone(),
            magnitude: self
                .values
                .iter()
                .map(|s| s.iter().map(|z| z.norm()).collect())
                .collect(),
            phase_deg: Some(
                self.values
                    .iter()
                    .map(|s| s.iter().map(|z| phase_deg(*z)).collect())
                    .collect(),
            ),
        }
    }
}

/// The phase of a complex number in degrees, in (-180, 180].
pub fn phase_deg(z: Complex<f64>) -> f64 {
    let p = z.arg().to_degrees();
    if p <= -180.0 { p + 360.0 } else { p }
}

/// Amplitude ratios (and phases where known) of outputs to one input over a frequency list: from
/// [`FrequencyResponse::transmissibility`] for a linear model, or from a simulated sine sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Transmissibility {
    /// The input's name.
    pub input: String,
    /// The frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Output names.
    pub outputs: Vec<String>,
    /// `magnitude[output][frequency]`, per unit input.
    pub magnitude: Vec<Vec<f64>>,
    /// `phase_deg[output][frequency]` in (-180, 180], when known.
    pub phase_deg: Option<Vec<Vec<f64>>>,
}

impl Transmissibility {
    /// One output's magnitudes.
    pub fn magnitude(&self, name: &str) -> Option<&[f64]> {
        self.outputs
            .iter()
            .position(|o| o == name)
            .map(|i| self.magnitude[i].as_slice())
    }

    /// One output's phases.
    pub fn phase(&self, name: &str) -> Option<&[f64]> {
        let i = self.outputs.iter().position(|o| o == name)?;
        self.phase_deg.as_ref().map(|p| p[i].as_slice())
    }

    /// Appends the ratio of two outputs as an output named `NUMERATOR/DENOMINATOR`: magnitudes divided,
    /// phases subtracted (for a linear response the same as [`FrequencyResponse::add_ratio`]; for a sine
    /// sweep the ratio of the amplitude ratios and the first harmonics' phase difference).
    pub fn add_ratio(
        &mut self,
        numerator: &str,
        denominator: &str,
    ) -> Result<String, FrequencyError> {
        let find = |name: &str| {
            self.outputs.iter().position(|o| o == name).ok_or_else(|| {
                FrequencyError::UnknownOutput {
                    name: name.to_string(),
                    available: self.outputs.join(", "),
                }
            })
        };
        let (a, b) = (find(numerator)?, find(denominator)?);
        let magnitude = self.magnitude[a]
            .iter()
            .zip(&self.magnitude[b])
            .map(|(x, y)| x / y)
            .collect();
        if let Some(phase) = &mut self.phase_deg {
            let difference = phase[a]
                .iter()
                .zip(&phase[b])
                .map(|(x, y)| {
                    let d = (x - y).rem_euclid(360.0);
                    if d > 180.0 { d - 360.0 } else { d }
                })
                .collect();
            phase.push(difference);
        }
        let name = format!("{numerator}/{denominator}");
        self.outputs.push(name.clone());
        self.magnitude.push(magnitude);
        Ok(name)
    }
}
