//! ISO 8608 road classes and random profiles synthesised from them, with a portable seeded generator.

use super::{Axis, RoadError, Table, check};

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
/// The most samples (length / spacing) a sampled ISO 8608 profile may have.
pub const ISO8608_MAX_SAMPLES: f64 = 5e7;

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
        let samples = self.length / self.spacing;
        if samples > ISO8608_MAX_SAMPLES {
            return Err(RoadError::TooManySamples {
                road: "iso8608",
                length: self.length,
                spacing: self.spacing,
                samples,
                max: ISO8608_MAX_SAMPLES,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_profile_of_too_many_samples_names_the_count_and_the_limit() {
        let road = Iso8608 {
            spacing: 1e-9,
            ..Iso8608::default()
        };
        let e = road.table().unwrap_err();
        assert_eq!(
            e,
            RoadError::TooManySamples {
                road: "iso8608",
                length: 200.0,
                spacing: 1e-9,
                samples: 200.0 / 1e-9,
                max: ISO8608_MAX_SAMPLES,
            }
        );
        let text = e.to_string();
        // The count is length / spacing, not the length in metres.
        assert!(text.contains("2.000e11 samples"), "{text}");
        assert!(text.contains("limit of 5e7"), "{text}");
        assert!(text.contains("`spacing`"), "{text}");
        // Under the limit it is accepted (and not sampled here: only the check is under test).
        let at_limit = Iso8608 {
            length: 1000.0,
            spacing: 2.5e-5,
            n_max: 2.83,
            ..Iso8608::default()
        };
        assert!(at_limit.validate().is_ok());
    }
}
