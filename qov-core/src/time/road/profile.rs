//! The analytic profiles (bump, step, sine, chirp) and [`Profile`], the road under the first wheel.

use super::{Axis, RoadError, Table, check};

/// The paper's road bump (docs/paper-model.md): a raised cosine of height `height` (m) that
/// starts at `start` (s) and lasts `duration` (s): zr = (h/2)(1 - cos(2 pi (t - t0)/T)) for
/// t0 <= t <= t0 + T, else 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump {
    /// Peak height, m (the paper's 3 cm).
    pub height: f64,
    /// Start time t0, s.
    pub start: f64,
    /// Duration T, s (the bump's length divided by the speed).
    pub duration: f64,
}

impl Default for Bump {
    fn default() -> Self {
        Bump {
            height: 0.03,
            start: 0.5,
            duration: 0.25,
        }
    }
}

/// A step of `height` (m) at `start` (s); with `rise` > 0 it rises as a half cosine over `rise` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Final height, m.
    pub height: f64,
    /// Start time, s.
    pub start: f64,
    /// Rise time, s (0 for an ideal step).
    pub rise: f64,
}

impl Default for Step {
    fn default() -> Self {
        Step {
            height: 0.03,
            start: 0.5,
            rise: 0.0,
        }
    }
}

/// zr = amplitude * sin(2 pi f (t - start)) from `start` on, 0 before (the paper's criterion 1 uses
/// 0.015 m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sine {
    /// Amplitude, m.
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency: f64,
    /// Start time, s.
    pub start: f64,
}

impl Default for Sine {
    fn default() -> Self {
        Sine {
            amplitude: 0.015,
            frequency: 1.0,
            start: 0.0,
        }
    }
}

/// A linear frequency sweep from `f_start` to `f_end` (Hz) over `sweep` seconds from `start`, of constant
/// amplitude; after the sweep it goes on at `f_end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chirp {
    /// Amplitude, m.
    pub amplitude: f64,
    /// Frequency at the start of the sweep, Hz.
    pub f_start: f64,
    /// Frequency at the end of the sweep, Hz.
    pub f_end: f64,
    /// Start time, s.
    pub start: f64,
    /// Sweep duration, s.
    pub sweep: f64,
}

impl Default for Chirp {
    fn default() -> Self {
        Chirp {
            amplitude: 0.01,
            f_start: 0.5,
            f_end: 20.0,
            start: 0.0,
            sweep: 10.0,
        }
    }
}

impl Chirp {
    fn phase_and_frequency(&self, tau: f64) -> (f64, f64) {
        let k = (self.f_end - self.f_start) / self.sweep;
        if tau <= self.sweep {
            let phase = 2.0 * std::f64::consts::PI * (self.f_start * tau + 0.5 * k * tau * tau);
            (phase, self.f_start + k * tau)
        } else {
            let at_end =
                2.0 * std::f64::consts::PI * (self.f_start + 0.5 * k * self.sweep) * self.sweep;
            (
                at_end + 2.0 * std::f64::consts::PI * self.f_end * (tau - self.sweep),
                self.f_end,
            )
        }
    }
}

/// A road profile under the first wheel, as a function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// zr = 0.
    Flat,
    /// The paper's raised-cosine bump.
    Bump(Bump),
    /// A step.
    Step(Step),
    /// A sine.
    Sine(Sine),
    /// A linear sweep.
    Chirp(Chirp),
    /// Samples, interpolated linearly (CSV files and ISO 8608 profiles).
    Table(Table),
}

/// A transient input's reference: its height and when it starts (for overshoot and settling time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transient {
    /// The step or bump height, m.
    pub height: f64,
    /// When it starts, s.
    pub start: f64,
    /// The road's final height, m (the step height, or 0 after a bump).
    pub final_height: f64,
}

impl Profile {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), RoadError> {
        match self {
            Profile::Flat | Profile::Table(_) => Ok(()),
            Profile::Bump(b) => {
                check("bump", "height", b.height, true, "a finite height (m)")?;
                check("bump", "start", b.start, b.start >= 0.0, "at least 0 (s)")?;
                check(
                    "bump",
                    "length",
                    b.duration,
                    b.duration > 0.0,
                    "a positive duration (s)",
                )
            }
            Profile::Step(s) => {
                check("step", "height", s.height, true, "a finite height (m)")?;
                check("step", "start", s.start, s.start >= 0.0, "at least 0 (s)")?;
                check("step", "rise", s.rise, s.rise >= 0.0, "at least 0 (s)")
            }
            Profile::Sine(s) => {
                check(
                    "sine",
                    "amplitude",
                    s.amplitude,
                    true,
                    "a finite amplitude (m)",
                )?;
                check(
                    "sine",
                    "frequency",
                    s.frequency,
                    s.frequency > 0.0,
                    "a positive frequency (Hz)",
                )?;
                check("sine", "start", s.start, s.start >= 0.0, "at least 0 (s)")
            }
            Profile::Chirp(c) => {
                check(
                    "chirp",
                    "amplitude",
                    c.amplitude,
                    true,
                    "a finite amplitude (m)",
                )?;
                check(
                    "chirp",
                    "f0",
                    c.f_start,
                    c.f_start >= 0.0,
                    "at least 0 (Hz)",
                )?;
                check("chirp", "f1", c.f_end, c.f_end >= 0.0, "at least 0 (Hz)")?;
                check("chirp", "start", c.start, c.start >= 0.0, "at least 0 (s)")?;
                check(
                    "chirp",
                    "sweep",
                    c.sweep,
                    c.sweep > 0.0,
                    "a positive duration (s)",
                )
            }
        }
    }

    /// Height (m) and vertical velocity (m/s) at time t.
    #[inline]
    pub fn evaluate(&self, t: f64) -> (f64, f64) {
        use std::f64::consts::PI;
        match self {
            Profile::Flat => (0.0, 0.0),
            Profile::Bump(b) => {
                let tau = t - b.start;
                if tau < 0.0 || tau > b.duration {
                    (0.0, 0.0)
                } else {
                    let arg = 2.0 * PI * tau / b.duration;
                    (
                        0.5 * b.height * (1.0 - arg.cos()),
                        b.height * PI / b.duration * arg.sin(),
                    )
                }
            }
            Profile::Step(s) => {
                let tau = t - s.start;
                if tau < 0.0 {
                    (0.0, 0.0)
                } else if tau >= s.rise {
                    (s.height, 0.0)
                } else {
                    let arg = PI * tau / s.rise;
                    (
                        0.5 * s.height * (1.0 - arg.cos()),
                        0.5 * s.height * PI / s.rise * arg.sin(),
                    )
                }
            }
            Profile::Sine(s) => {
                let tau = t - s.start;
                if tau < 0.0 {
                    (0.0, 0.0)
                } else {
                    let w = 2.0 * PI * s.frequency;
                    let (sin, cos) = (w * tau).sin_cos();
                    (s.amplitude * sin, s.amplitude * w * cos)
                }
            }
            Profile::Chirp(c) => {
                let tau = t - c.start;
                if tau < 0.0 {
                    (0.0, 0.0)
                } else {
                    let (phase, f) = c.phase_and_frequency(tau);
                    let (sin, cos) = phase.sin_cos();
                    (c.amplitude * sin, c.amplitude * 2.0 * PI * f * cos)
                }
            }
            Profile::Table(table) => {
                let scale = table.scale();
                let (h, slope) = table.at(t * scale);
                (h, slope * scale)
            }
        }
    }

    /// Height at time t, m.
    pub fn height(&self, t: f64) -> f64 {
        self.evaluate(t).0
    }

    /// The reference of a bump or step (for overshoot and settling time); `None` for other roads.
    pub fn transient(&self) -> Option<Transient> {
        match self {
            Profile::Bump(b) => Some(Transient {
                height: b.height,
                start: b.start,
                final_height: 0.0,
            }),
            Profile::Step(s) => Some(Transient {
                height: s.height,
                start: s.start,
                final_height: s.height,
            }),
            _ => None,
        }
    }

    /// A one-line description, e.g. `bump: height 0.03 m, start 0.5 s, length 0.25 s`.
    pub fn describe(&self) -> String {
        match self {
            Profile::Flat => "flat".into(),
            Profile::Bump(b) => format!(
                "bump: height {} m, start {} s, length {} s (raised cosine)",
                b.height, b.start, b.duration
            ),
            Profile::Step(s) => format!(
                "step: height {} m, start {} s, rise {} s",
                s.height, s.start, s.rise
            ),
            Profile::Sine(s) => format!(
                "sine: amplitude {} m, frequency {} Hz, start {} s",
                s.amplitude, s.frequency, s.start
            ),
            Profile::Chirp(c) => format!(
                "chirp: amplitude {} m, {} Hz to {} Hz over {} s from {} s",
                c.amplitude, c.f_start, c.f_end, c.sweep, c.start
            ),
            Profile::Table(t) => format!(
                "table: {} samples over {}",
                t.positions().len(),
                match t.axis() {
                    Axis::Time => "time".to_string(),
                    Axis::Distance { speed } => format!("distance at {speed} m/s"),
                }
            ),
        }
    }
}
