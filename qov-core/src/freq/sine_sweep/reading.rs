//! What is read off each output over the final period(s): refined peaks, first harmonic and mean.

/// The peak of periodic samples, refined by the parabola through the largest sample and its neighbours.
#[cfg(test)]
fn refined_max(y: &[f64]) -> f64 {
    let mut peak = Peak::new();
    for v in y {
        peak.push(*v);
    }
    peak.value()
}

/// The largest of a periodic sequence fed one value at a time, with its two neighbours (wrapping around),
/// refined at the end by the parabola through the three.
#[derive(Debug, Clone, Copy)]
pub(super) struct Peak {
    best: f64,
    before: f64,
    after: f64,
    index: usize,
    first: f64,
    previous: f64,
    count: usize,
}

impl Peak {
    fn new() -> Self {
        Peak {
            best: f64::NEG_INFINITY,
            before: f64::NAN,
            after: f64::NAN,
            index: 0,
            first: f64::NAN,
            previous: f64::NAN,
            count: 0,
        }
    }

    #[inline]
    fn push(&mut self, v: f64) {
        let i = self.count;
        if i == 0 {
            self.first = v;
        }
        if v > self.best {
            (self.best, self.before, self.index) = (v, self.previous, i);
        } else if i == self.index + 1 {
            self.after = v;
        }
        self.previous = v;
        self.count += 1;
    }

    /// The refined peak (see [`parabola_top`]).
    pub(super) fn value(&self) -> f64 {
        let before = if self.index == 0 {
            self.previous
        } else {
            self.before
        };
        let after = if self.index + 1 == self.count {
            self.first
        } else {
            self.after
        };
        parabola_top(before, self.best, after)
    }
}

/// The top of the parabola through (-1, before), (0, top), (1, after), for `top` the largest of the three;
/// the correction is at most a quarter of the larger step to a neighbour.
fn parabola_top(before: f64, top: f64, after: f64) -> f64 {
    let (a, b) = (top - before, top - after);
    if a + b > 0.0 {
        top + (a - b) * (a - b) / (8.0 * (a + b))
    } else {
        top
    }
}

/// Everything read off one output over the final period(s).
#[derive(Debug, Clone, Copy)]
pub(super) struct Reading {
    pub(super) high: Peak,
    pub(super) low: Peak,
    pub(super) re: f64,
    pub(super) im: f64,
    pub(super) sum: f64,
}

impl Reading {
    pub(super) fn new() -> Self {
        Reading {
            high: Peak::new(),
            low: Peak::new(),
            re: 0.0,
            im: 0.0,
            sum: 0.0,
        }
    }

    #[inline]
    pub(super) fn push(&mut self, v: f64, (sin, cos): (f64, f64)) {
        self.high.push(v);
        self.low.push(-v);
        self.re += v * cos;
        self.im -= v * sin;
        self.sum += v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn refined_peaks_of_a_sampled_sine() {
        // The largest sample of a sine sampled 50 times a period, off its crest, refined by the parabola.
        let n = 50;
        let y: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * (i as f64 + 0.3) / n as f64).sin())
            .collect();
        let raw = y.iter().copied().fold(f64::MIN, f64::max);
        let refined = refined_max(&y);
        assert!(1.0 - raw > 3e-4, "{raw}");
        assert!((1.0 - refined).abs() < 1e-5, "{refined}");
    }
}
