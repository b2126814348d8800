//! ISO 2631-1 frequency weighting (Wk, vertical whole-body vibration) and comfort categories.
//!
//! The weighting is the standard's analog filter (ISO 2631-1:1997, Annex A, Eqs. (A.1)-(A.6)): a
//! band-limiting high pass at f1 and low pass at f2 (second-order Butterworth), an
//! acceleration-velocity transition (f3, f4, Q4) and an upward step (f5, Q5, f6, Q6), all multiplied.
//! The Wk parameters of Table A.2, as restated in ISO 8041:2005 Table 3.1 and reproduced in the
//! Larson Davis HVM200 reference manual, section 3 ("Parameters and transfer functions of the frequency
//! weightings (source: ISO 8041)", <https://www.easymanua.ls/larson-davis/hvm200/manual/686640?p=30>):
//! f1 = 0.4 Hz, Q1 = 1/sqrt 2, f2 = 100 Hz, Q2 = 1/sqrt 2, f3 = f4 = 12.5 Hz, Q4 = 0.63, f5 = 2.37 Hz,
//! Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91, K = 1.
//!
//! In the time domain the filter runs as an 8-state linear system discretised exactly for the sample
//! interval with the input interpolated linearly between samples (the first-order hold of
//! [`crate::time::integrate::hold_matrices`]). Unlike the bilinear transform, this has no frequency warping, so
//! it stays close to the analog weighting up to the band limit even at modest sampling rates.

use crate::time::integrate::hold_matrices;
use nalgebra::{Complex, DMatrix};
use serde::Serialize;
use std::f64::consts::PI;

/// The parameters of one ISO 2631-1 / ISO 8041 frequency weighting, frequencies in Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weighting {
    /// High-pass corner f1.
    pub f1: f64,
    /// High-pass quality factor Q1.
    pub q1: f64,
    /// Low-pass corner f2.
    pub f2: f64,
    /// Low-pass quality factor Q2.
    pub q2: f64,
    /// Acceleration-velocity transition: f3 (infinite for none), f4 and Q4.
    pub transition: Option<(f64, f64, f64)>,
    /// Upward step: f5, Q5, f6, Q6.
    pub step: Option<(f64, f64, f64, f64)>,
    /// Gain K.
    pub gain: f64,
}

/// Wk: vertical (z) vibration at the seat surface, for health, comfort and perception.
pub const WK: Weighting = Weighting {
    f1: 0.4,
    q1: std::f64::consts::FRAC_1_SQRT_2,
    f2: 100.0,
    q2: std::f64::consts::FRAC_1_SQRT_2,
    transition: Some((12.5, 12.5, 0.63)),
    step: Some((2.37, 0.91, 3.35, 0.91)),
    gain: 1.0,
};

/// A continuous state space (A, B, C, D) with one input and one output.
pub type StateSpaceParts = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64);

/// A section b(s)/a(s) = (b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0).
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Weighting {
    /// The analog frequency response H(j 2 pi f), straight from the standard's formulas.
    pub fn response(&self, f: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * f);
        let one = Complex::new(1.0, 0.0);
        let w = |hz: f64| 2.0 * PI * hz;
        let (w1, w2) = (w(self.f1), w(self.f2));
        let high = one / (one + w1 / (self.q1 * s) + (w1 / s).powi(2));
        let low = one / (one + s / (self.q2 * w2) + (s / w2).powi(2));
        let mut h = high * low * self.gain;
        if let Some((f3, f4, q4)) = self.transition {
            let (w3, w4) = (w(f3), w(f4));
            h *= (one + s / w3) / (one + s / (q4 * w4) + (s / w4).powi(2));
        }
        if let Some((f5, q5, f6, q6)) = self.step {
            let (w5, w6) = (w(f5), w(f6));
            h *= (one + s / (q5 * w5) + (s / w5).powi(2))
                / (one + s / (q6 * w6) + (s / w6).powi(2))
                * (w5 / w6).powi(2);
        }
        h
    }

    /// |H(j 2 pi f)|: the weighting factor at frequency f (Hz).
    pub fn factor(&self, f: f64) -> f64 {
        self.response(f).norm()
    }

    fn sections(&self) -> Vec<Biquad> {
        let w = |hz: f64| 2.0 * PI * hz;
        let (w1, w2) = (w(self.f1), w(self.f2));
        let mut out = vec![
            Biquad {
                b: [1.0, 0.0, 0.0],
                a: [w1 / self.q1, w1 * w1],
            },
            Biquad {
                b: [0.0, 0.0, w2 * w2],
                a: [w2 / self.q2, w2 * w2],
            },
        ];
        if let Some((f3, f4, q4)) = self.transition {
            let (w3, w4) = (w(f3), w(f4));
            let b1 = if w3.is_finite() { w4 * w4 / w3 } else { 0.0 };
            out.push(Biquad {
                b: [0.0, b1, w4 * w4],
                a: [w4 / q4, w4 * w4],
            });
        }
        if let Some((f5, q5, f6, q6)) = self.step {
            let (w5, w6) = (w(f5), w(f6));
            // (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) (w5/w6)^2, made monic.
            out.push(Biquad {
                b: [1.0, w5 / q5, w5 * w5],
                a: [w6 / q6, w6 * w6],
            });
        }
        out
    }

    /// The weighting as a continuous state space x' = A x + B a, y = C x + D a (two states per section):
    /// its partial fractions (A block diagonal, one 2 x 2 block per complex pole pair and one entry per
    /// real pole, so the discretised filter has a quarter of the cascade's coupling terms), or, where
    /// two poles coincide, the cascade of the sections.
    pub fn state_space(&self) -> StateSpaceParts {
        self.partial_fractions()
            .unwrap_or_else(|| self.cascade_state_space())
    }

    /// The poles of the sections' denominators s^2 + a1 s + a0, the upper one of each complex pair first.
    fn poles(&self) -> Vec<Complex<f64>> {
        let mut poles = Vec::new();
        for s in self.sections() {
            let (a1, a0) = (s.a[0], s.a[1]);
            let disc = a1 * a1 - 4.0 * a0;
            if disc < 0.0 {
                let p = Complex::new(-0.5 * a1, 0.5 * (-disc).sqrt());
                poles.extend([p, p.conj()]);
            } else {
                // The larger root without cancellation, the other from the product a0.
                let big = -0.5 * (a1 + a1.signum() * disc.sqrt());
                let other = if big != 0.0 { a0 / big } else { 0.0 };
                poles.extend([Complex::new(big, 0.0), Complex::new(other, 0.0)]);
            }
        }
        poles
    }

    /// H(s) = D + sum of r_i / (s - p_i) over distinct poles, realised with real coefficients; `None`
    /// where two poles (nearly) coincide.
    fn partial_fractions(&self) -> Option<StateSpaceParts> {
        let sections = self.sections();
        let poles = self.poles();
        let n = poles.len();
        let scale = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..i {
                if (poles[i] - poles[j]).norm() <= 1e-9 * scale {
                    return None;
                }
            }
        }
        let numerator = |s: Complex<f64>| {
            sections
                .iter()
                .map(|q| (s * q.b[0] + q.b[1]) * s + q.b[2])
                .product::<Complex<f64>>()
                * self.gain
        };
        let residue = |i: usize| {
            let p = poles[i];
            let others: Complex<f64> = (0..n).filter(|&j| j != i).map(|j| p - poles[j]).product();
            numerator(p) / others
        };
        let d = sections.iter().map(|q| q.b[0]).product::<f64>() * self.gain;
        let (mut a, mut b, mut c) = (
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, 1),
            DMatrix::zeros(1, n),
        );
        let mut i = 0;
        while i < n {
            let (p, r) = (poles[i], residue(i));
            if p.im != 0.0 {
                // r/(s - p) + conj(r)/(s - conj(p)) = (2 Re r s - 2 Re(r conj p)) / (s^2 - 2 Re p s + |p|^2),
                // in companion form: x1' = x2, x2' = -|p|^2 x1 + 2 Re p x2 + a.
                a[(i, i + 1)] = 1.0;
                a[(i + 1, i)] = -p.norm_sqr();
                a[(i + 1, i + 1)] = 2.0 * p.re;
                b[(i + 1, 0)] = 1.0;
                c[(0, i)] = -2.0 * (r * p.conj()).re;
                c[(0, i + 1)] = 2.0 * r.re;
                i += 2;
            } else {
                a[(i, i)] = p.re;
                b[(i, 0)] = 1.0;
                c[(0, i)] = r.re;
                i += 1;
            }
        }
        Some((a, b, c, d))
    }

    /// The weighting as the cascade of its sections (each section's input the previous one's output).
    fn cascade_state_space(&self) -> StateSpaceParts {
        let sections = self.sections();
        let n = 2 * sections.len();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 1);
        // The signal entering the current section, as c x + d a.
        let mut c = vec![0.0; n];
        let mut d = 1.0;
        for (k, s) in sections.iter().enumerate() {
            let (i, j) = (2 * k, 2 * k + 1);
            a[(i, j)] = 1.0;
            a[(j, i)] -= s.a[1];
            a[(j, j)] -= s.a[0];
            for (col, ci) in c.iter().enumerate() {
                a[(j, col)] += ci;
            }
            b[(j, 0)] += d;
            let [b2, b1, b0] = s.b;
            for ci in c.iter_mut() {
                *ci *= b2;
            }
            c[i] += b0 - b2 * s.a[1];
            c[j] += b1 - b2 * s.a[0];
            d *= b2;
        }
        let c = DMatrix::from_row_slice(1, n, &c) * self.gain;
        (a, b, c, d * self.gain)
    }
}

/// The diagonal blocks of a square matrix: the finest split into consecutive index ranges with no
/// entry coupling two of them (the whole range when the matrix is not block diagonal).
fn diagonal_blocks(a: &DMatrix<f64>) -> Vec<std::ops::Range<usize>> {
    let n = a.nrows();
    let mut blocks = Vec::new();
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        let mut k = start;
        while k < end {
            for j in 0..n {
                if a[(k, j)] != 0.0 || a[(j, k)] != 0.0 {
                    if j < start {
                        return std::iter::once(0..n).collect();
                    }
                    end = end.max(j + 1);
                }
            }
            k += 1;
        }
        blocks.push(start..end);
        start = end;
    }
    blocks
}

/// The weighting filter discretised for one sample interval; feed it samples one at a time.
#[derive(Debug, Clone)]
pub struct WeightingFilter {
    phi: Vec<f64>,
    input0: Vec<f64>,
    input1: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    x: Vec<f64>,
    next: Vec<f64>,
    previous: Option<f64>,
}

impl WeightingFilter {
    /// The filter for samples `dt` seconds apart, at rest.
    pub fn new(weighting: &Weighting, dt: f64) -> Self {
        let (a, b, c, d) = weighting.state_space();
        let n = a.nrows();
        // Each diagonal block on its own, so that the zeros between blocks stay exact zeros (the
        // discretisation of the whole matrix leaves rounding noise there).
        let mut phi = DMatrix::zeros(n, n);
        let mut gamma0 = DMatrix::zeros(n, 1);
        let mut gamma1 = DMatrix::zeros(n, 1);
        for block in diagonal_blocks(&a) {
            let (i, m) = (block.start, block.len());
            let h = hold_matrices(
                &a.view((i, i), (m, m)).into_owned(),
                &DMatrix::zeros(m, 0),
                &b.view((i, 0), (m, 1)).into_owned(),
                dt,
            );
            phi.view_mut((i, i), (m, m)).copy_from(&h.phi);
            gamma0.view_mut((i, 0), (m, 1)).copy_from(&h.gamma_foh0);
            gamma1.view_mut((i, 0), (m, 1)).copy_from(&h.gamma_foh1);
        }
        let row_major = |m: &DMatrix<f64>| -> Vec<f64> {
            (0..m.nrows())
                .flat_map(|r| (0..m.ncols()).map(move |col| m[(r, col)]))
                .collect()
        };
        WeightingFilter {
            phi: row_major(&phi),
            input0: gamma0.column(0).iter().copied().collect(),
            input1: gamma1.column(0).iter().copied().collect(),
            c: c.row(0).iter().copied().collect(),
            d,
            x: vec![0.0; n],
            next: vec![0.0; n],
            previous: None,
        }
    }

    /// The discretisation: phi (row-major), the coefficients of the previous and the current sample,
    /// and the output row c and feedthrough d (weighted = c x + d a).
    pub(crate) fn parts(&self) -> (&[f64], &[f64], &[f64], &[f64], f64) {
        (&self.phi, &self.input0, &self.input1, &self.c, self.d)
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.previous = None;
    }

    /// The weighted value at the sample `a`.
    pub fn process(&mut self, a: f64) -> f64 {
        if let Some(p) = self.previous {
            let n = self.x.len();
            for r in 0..n {
                let row = &self.phi[r * n..(r + 1) * n];
                let mut v = self.input0[r] * p + self.input1[r] * a;
                for (k, xk) in row.iter().zip(&self.x) {
                    v += k * xk;
                }
                self.next[r] = v;
            }
            std::mem::swap(&mut self.x, &mut self.next);
        }
        self.previous = Some(a);
        self.c.iter().zip(&self.x).map(|(c, x)| c * x).sum::<f64>() + self.d * a
    }

    /// Filters a whole signal from rest.
    pub fn apply(&mut self, signal: &[f64]) -> Vec<f64> {
        self.reset();
        signal.iter().map(|&a| self.process(a)).collect()
    }
}

/// The comfort reactions of ISO 2631-1:1997, Annex C (C.2.3), by the overall weighted r.m.s. value.
/// The bands overlap; a value in an overlap belongs to both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Comfort {
    /// Less than 0.315 m/s^2.
    NotUncomfortable,
    /// 0.315 to 0.63 m/s^2.
    ALittleUncomfortable,
    /// 0.5 to 1 m/s^2.
    FairlyUncomfortable,
    /// 0.8 to 1.6 m/s^2.
    Uncomfortable,
    /// 1.25 to 2.5 m/s^2.
    VeryUncomfortable,
    /// Greater than 2 m/s^2.
    ExtremelyUncomfortable,
}

impl Comfort {
    /// Every band with its range (m/s^2).
    pub const BANDS: [(Comfort, f64, f64); 6] = [
        (Comfort::NotUncomfortable, 0.0, 0.315),
        (Comfort::ALittleUncomfortable, 0.315, 0.63),
        (Comfort::FairlyUncomfortable, 0.5, 1.0),
        (Comfort::Uncomfortable, 0.8, 1.6),
        (Comfort::VeryUncomfortable, 1.25, 2.5),
        (Comfort::ExtremelyUncomfortable, 2.0, f64::INFINITY),
    ];

    /// The standard's words.
    pub fn label(self) -> &'static str {
        match self {
            Comfort::NotUncomfortable => "not uncomfortable",
            Comfort::ALittleUncomfortable => "a little uncomfortable",
            Comfort::FairlyUncomfortable => "fairly uncomfortable",
            Comfort::Uncomfortable => "uncomfortable",
            Comfort::VeryUncomfortable => "very uncomfortable",
            Comfort::ExtremelyUncomfortable => "extremely uncomfortable",
        }
    }

    /// The bands a weighted r.m.s. acceleration (m/s^2) falls in (one, or two in an overlap).
    pub fn of(a_w: f64) -> Vec<Comfort> {
        Comfort::BANDS
            .iter()
            .filter(|(_, lo, hi)| {
                if *lo == 0.0 {
                    a_w < *hi
                } else {
                    a_w >= *lo && (a_w <= *hi || hi.is_infinite())
                }
            })
            .map(|(c, _, _)| *c)
            .collect()
    }
}

/// The ISO 2631-1 evaluation of one weighted acceleration record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The weighting used (`Wk`).
    pub weighting: &'static str,
    /// Overall weighted r.m.s. acceleration a_w over the record, m/s^2 (section 6.1, Eq. (1)).
    pub a_w: f64,
    /// Crest factor: peak of the weighted signal over a_w (section 6.2.1).
    pub crest_factor: f64,
    /// Whether the basic method applies (crest factor at most 9, section 6.2.1).
    pub basic_method_applies: bool,
    /// Maximum transient vibration value: the largest 1 s running r.m.s., m/s^2 (section 6.3.1).
    pub mtvv: f64,
    /// Fourth-power vibration dose value, m/s^1.75 (section 6.3.2).
    pub vdv: f64,
    /// Comfort bands of a_w (Annex C).
    pub comfort: Vec<Comfort>,
    /// The comfort bands' words, joined with " / " when a_w lies in an overlap.
    pub category: String,
    /// Duration of the record, s.
    pub duration: f64,
}

/// Weights an acceleration record sampled every `dt` seconds with `weighting` and evaluates it.
pub fn evaluate(weighting: &Weighting, name: &'static str, signal: &[f64], dt: f64) -> Evaluation {
    let weighted = WeightingFilter::new(weighting, dt).apply(signal);
    let duration = dt * signal.len() as f64;
    let squares: f64 = weighted.iter().map(|v| v * v).sum();
    let a_w = if signal.is_empty() {
        0.0
    } else {
        (squares / signal.len() as f64).sqrt()
    };
    let peak = weighted.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let crest_factor = if a_w > 0.0 { peak / a_w } else { 0.0 };
    let vdv = (weighted.iter().map(|v| v.powi(4)).sum::<f64>() * dt).powf(0.25);
    // Running r.m.s. with linear integration over tau = 1 s, from the start of the record.
    let window = ((1.0 / dt).round() as usize).max(1);
    let mut running = 0.0f64;
    let mut mtvv = 0.0f64;
    for (i, v) in weighted.iter().enumerate() {
        running += v * v;
        if i >= window {
            running -= weighted[i - window] * weighted[i - window];
        }
        mtvv = mtvv.max((running.max(0.0) * dt / (window as f64 * dt)).sqrt());
    }
    let comfort = Comfort::of(a_w);
    let category = comfort
        .iter()
        .map(|c| c.label())
        .collect::<Vec<_>>()
        .join(" / ");
    Evaluation {
        weighting: name,
        a_w,
        crest_factor,
        basic_method_applies: crest_factor <= 9.0,
        mtvv,
        vdv,
        comfort,
        category,
        duration,
    }
}

/// Wk weighting factors of ISO 8041-1:2017 Annex B, Table B.8, at the exact one-third-octave band centres
/// 10^(n/10) Hz, n = -10 (0.1 Hz) to 26 (398 Hz), to four significant figures (transcribed in the
/// phonometry project's `tests/reference_data/vibration.py`, <https://github.com/jmrplens/phonometry>).
/// They agree with the three-figure Wk column of ISO 2631-1:1997 Table 3 (0.418 at 0.5 Hz, 1.054 at
/// 6.3 Hz, 0.132 at 80 Hz).
pub const WK_TABLE: [(i32, f64); 37] = [
    (-10, 0.03121),
    (-9, 0.04931),
    (-8, 0.07756),
    (-7, 0.1207),
    (-6, 0.1832),
    (-5, 0.2644),
    (-4, 0.3504),
    (-3, 0.4188),
    (-2, 0.4588),
    (-1, 0.4767),
    (0, 0.4825),
    (1, 0.4846),
    (2, 0.4935),
    (3, 0.5308),
    (4, 0.6335),
    (5, 0.8071),
    (6, 0.9648),
    (7, 1.039),
    (8, 1.054),
    (9, 1.037),
    (10, 0.9884),
    (11, 0.8989),
    (12, 0.7743),
    (13, 0.6373),
    (14, 0.5103),
    (15, 0.4031),
    (16, 0.316),
    (17, 0.2451),
    (18, 0.1857),
    (19, 0.1339),
    (20, 0.08873),
    (21, 0.05311),
    (22, 0.02922),
    (23, 0.01528),
    (24, 0.007795),
    (25, 0.003935),
    (26, 0.001978),
];

/// The tolerance on a weighting factor at frequency f (Hz) for the whole-body weightings, as
/// (upper, lower) fractions of the nominal factor: ISO 8041-1:2017 Tables 4 and 5, with transition
/// frequencies 10^-0.6, 10^-0.2, 10^1.8 and 10^2.2 Hz: +12 %/-11 % between the inner two, +26 %/-21 %
/// between an inner and an outer one, +26 %/-100 % outside.
pub fn tolerance(f: f64) -> (f64, f64) {
    let (ft1, ft2, ft3, ft4) = (
        10f64.powf(-0.6),
        10f64.powf(-0.2),
        10f64.powf(1.8),
        10f64.powf(2.2),
    );
    if f <= ft1 || f >= ft4 {
        (0.26, 1.0)
    } else if f < ft2 || f > ft3 {
        (0.26, 0.21)
    } else {
        (0.12, 0.11)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analog_wk_reproduces_table_b8() {
        for (n, factor) in WK_TABLE {
            let f = 10f64.powf(n as f64 / 10.0);
            let g = WK.factor(f);
            // Four significant figures: half a unit in the fourth figure.
            let half_unit = 0.5 * 10f64.powf(factor.log10().floor() - 3.0);
            assert!(
                (g - factor).abs() <= half_unit * 1.0001,
                "Wk at {f} Hz: {g} vs {factor}"
            );
        }
    }

    #[test]
    fn the_state_space_is_the_same_filter() {
        let parallel = WK.partial_fractions().expect("Wk's poles are distinct");
        for (a, b, c, d) in [parallel, WK.cascade_state_space()] {
            check_state_space(&a, &b, &c, d);
        }
        // The partial fractions are block diagonal: one 2 x 2 block per pole pair.
        let (a, ..) = WK.state_space();
        for i in 0..a.nrows() {
            for j in 0..a.ncols() {
                assert!(
                    i / 2 == j / 2 || a[(i, j)] == 0.0,
                    "A[{i}, {j}] = {}",
                    a[(i, j)]
                );
            }
        }
        // A weighting with a repeated pole falls back to the cascade.
        let repeated = Weighting {
            f2: 0.4,
            q2: WK.q1,
            transition: None,
            step: None,
            ..WK
        };
        assert!(repeated.partial_fractions().is_none());
        let (a, b, c, d) = repeated.state_space();
        check_state_space_of(&repeated, &a, &b, &c, d);
    }

    #[test]
    fn diagonal_blocks_split_only_where_nothing_couples() {
        let mut a = DMatrix::<f64>::zeros(5, 5);
        a[(0, 1)] = 1.0;
        a[(2, 2)] = -1.0;
        a[(4, 3)] = 2.0;
        assert_eq!(diagonal_blocks(&a), vec![0..2, 2..3, 3..5]);
        a[(3, 0)] = 1.0;
        assert_eq!(diagonal_blocks(&a), vec![0..5]);
        // The filter discretised block by block is the filter discretised whole.
        let dt = 1e-3;
        let (a, b, _, _) = WK.state_space();
        let whole = hold_matrices(&a, &DMatrix::zeros(a.nrows(), 0), &b, dt);
        let f = WeightingFilter::new(&WK, dt);
        let (phi, input0, input1, _, _) = f.parts();
        let n = a.nrows();
        for r in 0..n {
            for k in 0..n {
                assert!(
                    (phi[r * n + k] - whole.phi[(r, k)]).abs() < 1e-12,
                    "phi[{r}, {k}]"
                );
            }
            assert!((input0[r] - whole.gamma_foh0[(r, 0)]).abs() < 1e-12 * 1e3);
            assert!((input1[r] - whole.gamma_foh1[(r, 0)]).abs() < 1e-12 * 1e3);
        }
    }

    fn check_state_space(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: f64) {
        check_state_space_of(&WK, a, b, c, d);
    }

    fn check_state_space_of(
        w: &Weighting,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        d: f64,
    ) {
        for f in [0.3, 1.0, 5.0, 20.0, 150.0] {
            let s = Complex::new(0.0, 2.0 * PI * f);
            let n = a.nrows();
            let m = DMatrix::<Complex<f64>>::identity(n, n) * s - a.map(|v| Complex::new(v, 0.0));
            let x = m
                .lu()
                .solve(&b.map(|v| Complex::new(v, 0.0)))
                .expect("regular");
            let h = (c.map(|v| Complex::new(v, 0.0)) * x)[(0, 0)] + d;
            assert!(
                (h - w.response(f)).norm() < 1e-9 * w.factor(f).max(1e-3),
                "{f} Hz: {h} vs {}",
                w.response(f)
            );
        }
    }

    #[test]
    fn comfort_bands_overlap_as_the_standard_says() {
        assert_eq!(Comfort::of(0.2), vec![Comfort::NotUncomfortable]);
        assert_eq!(
            Comfort::of(0.55),
            vec![Comfort::ALittleUncomfortable, Comfort::FairlyUncomfortable]
        );
        assert_eq!(Comfort::of(3.0), vec![Comfort::ExtremelyUncomfortable]);
    }
}
