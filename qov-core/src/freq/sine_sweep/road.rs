//! The sine road of a sweep, read from a table of the period's half-step phases.

use std::f64::consts::PI;

/// The road A0 sin(w (t - tau_c)) on every channel c, from t = tau_c on (0 before), as
/// [`Profile::Sine`] gives it through a [`RoadInput`], but read from a table of the period's half-step
/// phases instead of calling sin and cos three times a step.
pub(super) struct SineRoad {
    amplitude: f64,
    omega: f64,
    dt: f64,
    steps: usize,
    /// (sin, cos) of 2 pi j / (2 steps), j = 0 .. 2 steps.
    table: Vec<(f64, f64)>,
    /// Per channel: its delay, and (sin, cos) of w tau.
    channels: Vec<(f64, f64, f64)>,
}

impl SineRoad {
    pub(super) fn new(amplitude: f64, frequency_hz: f64, steps: usize, delays: &[f64]) -> Self {
        let omega = 2.0 * PI * frequency_hz;
        let table = (0..2 * steps)
            .map(|j| (PI * j as f64 / steps as f64).sin_cos())
            .collect();
        let channels = delays
            .iter()
            .map(|&tau| {
                let (s, c) = (omega * tau).sin_cos();
                (tau, s, c)
            })
            .collect();
        SineRoad {
            amplitude,
            omega,
            dt: 1.0 / (frequency_hz * steps as f64),
            steps,
            table,
            channels,
        }
    }

    /// Heights and rates at step `step` plus `half` half steps (0 or 1).
    #[inline]
    pub(super) fn sample(&self, step: usize, half: usize, heights: &mut [f64], rates: &mut [f64]) {
        let (s, c) = self.table[(2 * (step % self.steps) + half) % (2 * self.steps)];
        let t = (step as f64 + 0.5 * half as f64) * self.dt;
        for ((&(tau, st, ct), h), r) in self.channels.iter().zip(heights).zip(rates) {
            if t < tau {
                (*h, *r) = (0.0, 0.0);
            } else {
                // sin(w t - w tau) and its derivative.
                *h = self.amplitude * (s * ct - c * st);
                *r = self.amplitude * self.omega * (c * ct + s * st);
            }
        }
    }
}
