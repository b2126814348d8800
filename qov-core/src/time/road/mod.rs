//! Road inputs: bump, step, sine, chirp, ISO 8608 random profiles and CSV profiles, per wheel with delays.
//!
//! A [`Profile`] is the road height under the first wheel as a function of time (a profile given over
//! distance is read at `speed * t`). A [`RoadInput`] feeds it to every road channel of a model, each
//! channel delayed by its own delay (a rear wheel `wheelbase / speed` behind the front one), and gives
//! the road velocities too, for dampers that end on a road. Evaluating a profile never allocates.

mod input;
mod iso8608;
mod profile;
mod table;

pub use input::RoadInput;
pub use iso8608::{
    ISO8608_MAX_SAMPLES, ISO8608_N0, ISO8608_WAVINESS, Iso8608, RoadClass, SplitMix64,
};
pub use profile::{Bump, Chirp, Profile, Sine, Step, Transient};
pub use table::{Axis, Table};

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
    /// A sampled profile would have more samples than the limit.
    #[error(
        "road `{road}`: a length of {length} m at a spacing of {spacing:e} m is {samples:.3e} samples, more than the limit of {max:.0e}; use a larger `spacing` or a shorter `length`"
    )]
    TooManySamples {
        /// The kind of road.
        road: &'static str,
        /// The profile's length, m.
        length: f64,
        /// The distance between samples, m.
        spacing: f64,
        /// length / spacing.
        samples: f64,
        /// The most samples a profile may have.
        max: f64,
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

/// `Ok` when `value` is finite and `ok` holds, else the out-of-range error of parameter `name`.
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
