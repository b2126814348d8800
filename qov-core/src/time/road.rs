//! Road inputs: bump, step, sine, chirp, ISO 8608 random profiles and CSV profiles, per wheel with delays.
//!
//! A [`Profile`] is the road height under the first wheel as a function of time (a profile given over
//! distance is read at `speed * t`). A [`RoadInput`] feeds it to every road channel of a model, each
//! channel delayed by its own delay (a rear wheel `wheelbase / speed` behind the front one), and gives
//! the road velocities too, for dampers that end on a road. Evaluating a profile never allocates.

use crate::model::{Model, Track};

/// Why a road could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoadError {
    /// A road parameter is out of range.
    #[error("road `{road}`: `{name}` must be {requirement}, found {value}")]
    InvalidParameter {
        /// The kind of road (`bump`, `sine`, ...).
        road: &'static str,
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// Not an ISO 8608 class letter.
    #[error(
        "`{text}` is not an ISO 8608 road class: use one letter from A (very good) to H (very poor)"
    )]
    UnknownClass {
        /// The text given.
        text: String,
    },
    /// A profile over distance needs the vehicle speed.
    #[error(
        "the profile is given over distance, so it needs the vehicle speed (m/s) to become a time history"
    )]
    MissingSpeed,
    /// A CSV profile could not be read.
    #[error("line {line}: {message}")]
    Csv {
        /// The 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A road channel's delay is not a finite, non-negative time.
    #[error(
        "road channel `{channel}` has delay {value} s at these parameters; a delay must be finite and at least 0"
    )]
    BadDelay {
        /// The channel's name.
        channel: String,
        /// The delay.
        value: f64,
    },
}

fn check(
    road: &'static str,
    name: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), RoadError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(RoadError::InvalidParameter {
            road,
            name,
            value,
            requirement,
        })
    }
}

/// The paper's road bump (shared/docs/paper-model.md): a raised cosine of height `height` (m) that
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

/// What a table's first column is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Axis {
    /// Time, s.
    Time,
    /// Distance along the road, m, driven over at `speed` m/s.
    Distance {
        /// Vehicle speed, m/s.
        speed: f64,
    },
}

/// A profile given by samples, interpolated linearly, held at its end values outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    axis: Axis,
    positions: Vec<f64>,
    heights: Vec<f64>,
    /// `Some((first, spacing))` when the positions are uniform, for O(1) lookup.
    uniform: Option<(f64, f64)>,
}

impl Table {
    /// A table from strictly increasing positions (s or m) and heights (m).
    pub fn new(axis: Axis, positions: Vec<f64>, heights: Vec<f64>) -> Result<Self, RoadError> {
        if let Axis::Distance { speed } = axis {
            check("csv", "speed", speed, speed > 0.0, "a positive speed (m/s)")?;
        }
        if positions.len() != heights.len() || positions.is_empty() {
            return Err(RoadError::Csv {
                line: 0,
                message: "a profile needs at least one (position, height) row".into(),
            });
        }
        if let Some(bad) = positions.iter().chain(&heights).find(|v| !v.is_finite()) {
            return Err(RoadError::Csv {
                line: 0,
                message: format!("positions and heights must be finite, found {bad}"),
            });
        }
        for (i, w) in positions.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(RoadError::Csv {
                    line: i + 2,
                    message: format!(
                        "positions must increase strictly, but sample {} ({}) follows {}",
                        i + 2,
                        w[1],
                        w[0]
                    ),
                });
            }
        }
        let n = positions.len();
        let uniform = if n >= 2 {
            let spacing = (positions[n - 1] - positions[0]) / (n - 1) as f64;
            let tolerance = 1e-9 * spacing;
            positions
                .iter()
                .enumerate()
                .all(|(i, p)| (p - (positions[0] + i as f64 * spacing)).abs() <= tolerance)
                .then_some((positions[0], spacing))
        } else {
            None
        };
        Ok(Table {
            axis,
            positions,
            heights,
            uniform,
        })
    }

    /// A table sampled uniformly from `first` with `spacing`.
    pub fn uniform(
        axis: Axis,
        first: f64,
        spacing: f64,
        heights: Vec<f64>,
    ) -> Result<Self, RoadError> {
        let positions = (0..heights.len())
            .map(|i| first + i as f64 * spacing)
            .collect();
        Self::new(axis, positions, heights)
    }

    /// What the first column is.
    pub fn axis(&self) -> Axis {
        self.axis
    }

    /// The sample positions (s or m).
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// The sample heights (m).
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// The segment index i such that positions[i] <= p < positions[i + 1] (p inside the range).
    fn segment(&self, p: f64) -> usize {
        let last = self.positions.len() - 2;
        match self.uniform {
            Some((first, spacing)) => (((p - first) / spacing).floor().max(0.0) as usize).min(last),
            None => self
                .positions
                .partition_point(|&x| x <= p)
                .saturating_sub(1)
                .min(last),
        }
    }

    /// Height and slope (per unit of the axis) at position p.
    fn at(&self, p: f64) -> (f64, f64) {
        let n = self.positions.len();
        if n == 1 || p <= self.positions[0] {
            return (self.heights[0], 0.0);
        }
        if p >= self.positions[n - 1] {
            return (self.heights[n - 1], 0.0);
        }
        let i = self.segment(p);
        let (x0, x1) = (self.positions[i], self.positions[i + 1]);
        let (y0, y1) = (self.heights[i], self.heights[i + 1]);
        let slope = (y1 - y0) / (x1 - x0);
        (y0 + slope * (p - x0), slope)
    }

    fn scale(&self) -> f64 {
        match self.axis {
            Axis::Time => 1.0,
            Axis::Distance { speed } => speed,
        }
    }

    /// Reads a CSV profile: two columns (position, height), an optional header row, `#` comments.
    ///
    /// The axis is `axis` when given; otherwise the header's first name decides (`t`, `time`, `time_s` for
    /// time; `x`, `s`, `distance`, `distance_m`, `position` for distance), and without a header the
    /// first column is time. A distance profile needs `speed`.
    pub fn from_csv(text: &str, axis: Option<Axis>, speed: Option<f64>) -> Result<Self, RoadError> {
        let mut positions = Vec::new();
        let mut heights = Vec::new();
        let mut header_axis: Option<bool> = None; // Some(true) = distance
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let fields: Vec<&str> = content.split([',', ';', '\t']).map(str::trim).collect();
            if fields.len() < 2 {
                return Err(RoadError::Csv {
                    line,
                    message: format!("expected two columns (position, height), found `{content}`"),
                });
            }
            let numbers = (fields[0].parse::<f64>(), fields[1].parse::<f64>());
            match numbers {
                (Ok(p), Ok(h)) => {
                    if !p.is_finite() || !h.is_finite() {
                        return Err(RoadError::Csv {
                            line,
                            message: format!("values must be finite numbers, found `{content}`"),
                        });
                    }
                    if let Some(&previous) = positions.last()
                        && p <= previous
                    {
                        return Err(RoadError::Csv {
                            line,
                            message: format!(
                                "the first column must increase strictly, but {p} follows {previous}"
                            ),
                        });
                    }
                    positions.push(p);
                    heights.push(h);
                }
                _ if positions.is_empty() && header_axis.is_none() => {
                    let name = fields[0].trim_matches('"').to_ascii_lowercase();
                    header_axis = Some(match name.as_str() {
                        "t" | "time" | "time_s" | "t_s" | "time [s]" => false,
                        "x" | "s" | "distance" | "distance_m" | "position" | "x_m"
                        | "distance [m]" => true,
                        _ => {
                            return Err(RoadError::Csv {
                                line,
                                message: format!(
                                    "header column `{}` names neither time (`time`, `t`) nor distance \
                                     (`distance`, `x`)",
                                    fields[0]
                                ),
                            });
                        }
                    });
                }
                _ => {
                    return Err(RoadError::Csv {
                        line,
                        message: format!("expected two numbers, found `{content}`"),
                    });
                }
            }
        }
        let distance = match axis {
            Some(Axis::Distance { .. }) => true,
            Some(Axis::Time) => false,
            None => header_axis.unwrap_or(false),
        };
        let axis = if distance {
            let speed = match axis {
                Some(Axis::Distance { speed }) => speed,
                _ => speed.ok_or(RoadError::MissingSpeed)?,
            };
            Axis::Distance { speed }
        } else {
            Axis::Time
        };
        if positions.is_empty() {
            return Err(RoadError::Csv {
                line: text.lines().count().max(1),
                message: "no data rows".into(),
            });
        }
        Self::new(axis, positions, heights)
    }
}

/// ISO 8608 road classes, by their degree of unevenness Gd(n0) at n0 = 0.1 cycles/m.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum RoadClass {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl RoadClass {
    /// Every class, A to H.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// The class's geometric-mean degree of unevenness Gd(n0), m^3 (= m^2 per cycle/m), at n0 = 0.1
    /// cycles/m.
    ///
    /// ISO 8608:2016, Table 1 (classification of roads): 16, 64, 256, 1024, 4096, 16384, 65536 and
    /// 262144 x 10^-6 m^3 for A to H, each class 4 times the one before (the class limits are the
    /// geometric means times 2 and divided by 2); the fitted PSD is Gd(n) = Gd(n0) (n/n0)^-w with
    /// waviness w = 2 (Annex B). Also tabulated in P. Mucka, "Simulated road profiles according to
    /// ISO 8608 in vibration analysis", J. Testing and Evaluation 46(1), 2018, pp. 405-418.
    pub fn gd_n0(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// The class's letter.
    pub fn letter(self) -> char {
        (b'A' + self as u8) as char
    }

    /// Parses one letter, A to H, either case.
    pub fn parse(text: &str) -> Result<Self, RoadError> {
        let t = text.trim();
        let mut chars = t.chars();
        match (chars.next().map(|c| c.to_ascii_uppercase()), chars.next()) {
            (Some(c @ 'A'..='H'), None) => Ok(RoadClass::ALL[(c as u8 - b'A') as usize]),
            _ => Err(RoadError::UnknownClass {
                text: text.to_string(),
            }),
        }
    }
}

/// The reference spatial frequency of ISO 8608, cycles/m.
pub const ISO8608_N0: f64 = 0.1;
/// The waviness of ISO 8608's fitted PSD.
pub const ISO8608_WAVINESS: f64 = 2.0;

/// SplitMix64 (Steele, Lea and Flood 2014): a tiny, fully specified generator, so a seed gives the same
/// road on every platform and every version of qov (a library generator's stream may change between
/// releases).
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// An ISO 8608 random profile: a sum of cosines at the spatial frequencies n_i = i / length between
/// `n_min` and `n_max`, of amplitudes sqrt(2 Gd(n_i) dn) (so the one-sided PSD is Gd(n)) and phases
/// uniform in [0, 2 pi) drawn from `seed`; sampled every `spacing` metres and faded in over the first
/// `taper` metres with a half cosine, so that the run starts from a level road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso8608 {
    /// The road class.
    pub class: RoadClass,
    /// Vehicle speed, m/s.
    pub speed: f64,
    /// Profile length, m (the profile repeats with this period).
    pub length: f64,
    /// Seed of the phases.
    pub seed: u64,
    /// Lowest spatial frequency, cycles/m (ISO 8608's range starts at 0.011).
    pub n_min: f64,
    /// Highest spatial frequency, cycles/m (ISO 8608's range ends at 2.83).
    pub n_max: f64,
    /// Sample spacing, m.
    pub spacing: f64,
    /// Fade-in length, m.
    pub taper: f64,
}

impl Default for Iso8608 {
    fn default() -> Self {
        Iso8608 {
            class: RoadClass::C,
            speed: 20.0,
            length: 200.0,
            seed: 1,
            n_min: 0.011,
            n_max: 2.83,
            spacing: 0.02,
            taper: 5.0,
        }
    }
}

impl Iso8608 {
    /// The PSD Gd(n) = Gd(n0) (n / n0)^-2, m^3.
    pub fn psd(&self, n: f64) -> f64 {
        self.class.gd_n0() * (n / ISO8608_N0).powf(-ISO8608_WAVINESS)
    }

    /// The (spatial frequency, amplitude, phase) of every component.
    pub fn components(&self) -> Vec<(f64, f64, f64)> {
        let dn = 1.0 / self.length;
        let first = (self.n_min * self.length).ceil().max(1.0) as u64;
        let last = (self.n_max * self.length).floor() as u64;
        let mut rng = SplitMix64::new(self.seed);
        (first..=last)
            .map(|i| {
                let n = i as f64 * dn;
                let amplitude = (2.0 * self.psd(n) * dn).sqrt();
                let phase = 2.0 * std::f64::consts::PI * rng.next_f64();
                (n, amplitude, phase)
            })
            .collect()
    }

    fn validate(&self) -> Result<(), RoadError> {
        check(
            "iso8608",
            "speed",
            self.speed,
            self.speed > 0.0,
            "a positive speed (m/s)",
        )?;
        check(
            "iso8608",
            "length",
            self.length,
            self.length > 0.0,
            "a positive length (m)",
        )?;
        check(
            "iso8608",
            "n_min",
            self.n_min,
            self.n_min > 0.0,
            "a positive spatial frequency (cycles/m)",
        )?;
        check(
            "iso8608",
            "n_max",
            self.n_max,
            self.n_max > self.n_min,
            "a spatial frequency above n_min (cycles/m)",
        )?;
        check(
            "iso8608",
            "spacing",
            self.spacing,
            self.spacing > 0.0 && self.spacing <= 0.25 / self.n_max,
            "positive and at most a quarter of the shortest wavelength, 0.25 / n_max (m)",
        )?;
        check(
            "iso8608",
            "taper",
            self.taper,
            self.taper >= 0.0,
            "at least 0 (m)",
        )?;
        if (self.length / self.spacing) > 5e7 {
            return Err(RoadError::InvalidParameter {
                road: "iso8608",
                name: "length",
                value: self.length,
                requirement: "at most 5e7 samples long (length / spacing)",
            });
        }
        Ok(())
    }

    /// The right track of a car whose left track is `self.table()`: the same PSD, with a squared coherence
    /// `coherence` (0: independent tracks, 1: equal tracks) at every spatial frequency. Each component is
    /// `sqrt(c)` times the left track's plus `sqrt(1 - c)` times an independent one with its own phase, so the
    /// power per component is unchanged and the cross-spectrum carries the fraction `c` of it.
    pub fn right_track(&self, coherence: f64) -> Result<Table, RoadError> {
        check(
            "iso8608",
            "coherence",
            coherence,
            (0.0..=1.0).contains(&coherence),
            "between 0 (independent tracks) and 1 (equal tracks)",
        )?;
        self.validate()?;
        let left = self.components();
        let independent = Iso8608 {
            // A seed of its own for the independent part, reproducible from the left track's seed.
            seed: self.seed ^ 0x9e37_79b9_7f4a_7c15,
            ..*self
        }
        .components();
        let (kl, ki) = (coherence.sqrt(), (1.0 - coherence).sqrt());
        let components: Vec<(f64, f64, f64)> = left
            .iter()
            .map(|&(n, a, phi)| (n, kl * a, phi))
            .chain(independent.iter().map(|&(n, a, phi)| (n, ki * a, phi)))
            .filter(|(_, a, _)| *a != 0.0)
            .collect();
        self.synthesize(&components)
    }

    /// Samples the profile into a table over distance.
    pub fn table(&self) -> Result<Table, RoadError> {
        self.validate()?;
        self.synthesize(&self.components())
    }

    /// Sums cosine components (spatial frequency, amplitude, phase) into a table over distance, with the
    /// fade-in taper.
    fn synthesize(&self, components: &[(f64, f64, f64)]) -> Result<Table, RoadError> {
        let samples = (self.length / self.spacing).ceil() as usize + 1;
        let mut heights = vec![0.0; samples];
        // Each cosine by rotating its phasor one sample at a time (re-anchored exactly every 1024
        // samples), so a long profile costs a few multiplications per sample and component.
        const ANCHOR: usize = 1024;
        for &(n, a, phi) in components {
            let step = 2.0 * std::f64::consts::PI * n * self.spacing;
            let (ds, dc) = step.sin_cos();
            let (mut s, mut c) = (0.0, 0.0);
            for (k, h) in heights.iter_mut().enumerate() {
                if k % ANCHOR == 0 {
                    (s, c) = (step * k as f64 + phi).sin_cos();
                }
                *h += a * c;
                (c, s) = (c * dc - s * ds, s * dc + c * ds);
            }
        }
        for (k, h) in heights.iter_mut().enumerate() {
            let x = k as f64 * self.spacing;
            if x < self.taper {
                *h *= 0.5 * (1.0 - (std::f64::consts::PI * x / self.taper).cos());
            }
        }
        Table::uniform(
            Axis::Distance { speed: self.speed },
            0.0,
            self.spacing,
            heights,
        )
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
                t.positions.len(),
                match t.axis {
                    Axis::Time => "time".to_string(),
                    Axis::Distance { speed } => format!("distance at {speed} m/s"),
                }
            ),
        }
    }
}

/// The road under every channel of a model: the left track's profile, optionally a different right track's,
/// each channel following its track (`road ... track = right`) with its own delay.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadInput {
    profile: Profile,
    right: Option<Profile>,
    delays: Vec<f64>,
    tracks: Vec<Track>,
}

impl RoadInput {
    /// A profile with explicit per-channel delays (s).
    pub fn new(profile: Profile, delays: Vec<f64>) -> Result<Self, RoadError> {
        profile.validate()?;
        for (i, d) in delays.iter().enumerate() {
            if !d.is_finite() || *d < 0.0 {
                return Err(RoadError::BadDelay {
                    channel: format!("#{i}"),
                    value: *d,
                });
            }
        }
        let tracks = vec![Track::Left; delays.len()];
        Ok(RoadInput {
            profile,
            right: None,
            delays,
            tracks,
        })
    }

    /// A profile for every road channel of `model`, each delayed by its `delay = ...` expression
    /// evaluated at the parameter values `values` (declaration order); no delay means 0.
    pub fn for_model(model: &Model, values: &[f64], profile: Profile) -> Result<Self, RoadError> {
        profile.validate()?;
        let lookup = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
        let mut delays = Vec::with_capacity(model.roads.len());
        for road in &model.roads {
            let d = road.delay.as_ref().map_or(0.0, |e| e.evaluate(&lookup));
            if !d.is_finite() || d < 0.0 {
                return Err(RoadError::BadDelay {
                    channel: road.name.clone(),
                    value: d,
                });
            }
            delays.push(d);
        }
        let tracks = model.roads.iter().map(|r| r.track).collect();
        Ok(RoadInput {
            profile,
            right: None,
            delays,
            tracks,
        })
    }

    /// The same road with a different profile under the right track (channels declared `track = right`).
    pub fn with_right_track(mut self, right: Profile) -> Result<Self, RoadError> {
        right.validate()?;
        self.right = Some(right);
        Ok(self)
    }

    /// The right track's profile, when it differs from the left's.
    pub fn right_track(&self) -> Option<&Profile> {
        self.right.as_ref()
    }

    /// The profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Each channel's delay, s.
    pub fn delays(&self) -> &[f64] {
        &self.delays
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.delays.len()
    }

    /// Writes every channel's height and velocity at time t.
    #[inline]
    pub fn sample(&self, t: f64, heights: &mut [f64], rates: &mut [f64]) {
        for (((d, track), h), r) in self
            .delays
            .iter()
            .zip(&self.tracks)
            .zip(heights.iter_mut())
            .zip(rates.iter_mut())
        {
            let profile = match (track, &self.right) {
                (Track::Right, Some(right)) => right,
                _ => &self.profile,
            };
            let (height, rate) = profile.evaluate(t - d);
            *h = height;
            *r = rate;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bump_is_the_papers_raised_cosine() {
        let p = Profile::Bump(Bump::default());
        assert_eq!(p.height(0.4), 0.0);
        assert!((p.height(0.625) - 0.03).abs() < 1e-15);
        assert!(p.height(0.76).abs() < 1e-15);
        // The velocity is the derivative of the height.
        let (t, h) = (0.55, 1e-6);
        let numeric = (p.height(t + h) - p.height(t - h)) / (2.0 * h);
        assert!((numeric - p.evaluate(t).1).abs() < 1e-6);
    }

    #[test]
    fn classes_are_powers_of_four() {
        assert_eq!(RoadClass::A.gd_n0(), 16e-6);
        assert_eq!(RoadClass::C.gd_n0(), 256e-6);
        assert_eq!(RoadClass::H.gd_n0(), 262144e-6);
        assert_eq!(RoadClass::parse("c").unwrap(), RoadClass::C);
        assert!(RoadClass::parse("I").is_err());
    }

    #[test]
    fn tables_interpolate_linearly_and_hold_their_ends() {
        let t = Table::new(Axis::Time, vec![0.0, 1.0, 3.0], vec![0.0, 1.0, 0.0]).unwrap();
        let p = Profile::Table(t);
        assert_eq!(p.evaluate(0.5), (0.5, 1.0));
        assert_eq!(p.evaluate(2.0), (0.5, -0.5));
        assert_eq!(p.evaluate(-1.0), (0.0, 0.0));
        assert_eq!(p.evaluate(5.0), (0.0, 0.0));
        let csv = "distance,height\n0,0\n10,0.1\n";
        let p = Profile::Table(Table::from_csv(csv, None, Some(5.0)).unwrap());
        // At 5 m/s, 1 s is 5 m: half-way up, rising at 0.01 m/m * 5 m/s.
        let (h, r) = p.evaluate(1.0);
        assert!((h - 0.05).abs() < 1e-15 && (r - 0.05).abs() < 1e-15);
        assert!(matches!(
            Table::from_csv("t,h\n0,0\n0,1\n", None, None),
            Err(RoadError::Csv { line: 3, .. })
        ));
    }
}
