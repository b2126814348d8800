//! Frequency grids: log or linear spacing, and the check of a frequency list.

use super::FrequencyError;

/// The highest frequency (Hz) a response is computed at: up to it the solve's squares of `2 pi f` and of
/// the matrix entries stay far inside f64's range; beyond it they overflow and the response would not be a
/// number.
pub const MAX_FREQUENCY_HZ: f64 = 1e100;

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
    if to > MAX_FREQUENCY_HZ {
        return Err(FrequencyError::AboveLimit {
            value: to,
            max: MAX_FREQUENCY_HZ,
        });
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

/// Checks a list of frequencies: each finite, non-negative and at most [`MAX_FREQUENCY_HZ`].
pub fn check_frequencies(frequencies: &[f64]) -> Result<(), FrequencyError> {
    if let Some(&value) = frequencies.iter().find(|f| !f.is_finite() || **f < 0.0) {
        return Err(FrequencyError::BadFrequency { value });
    }
    match frequencies.iter().find(|f| **f > MAX_FREQUENCY_HZ) {
        Some(&value) => Err(FrequencyError::AboveLimit {
            value,
            max: MAX_FREQUENCY_HZ,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frequency_beyond_the_limit_is_refused_with_the_limit() {
        assert!(check_frequencies(&[0.0, 1.0, MAX_FREQUENCY_HZ]).is_ok());
        for value in [1e101, 1e308] {
            let e = check_frequencies(&[1.0, value]).unwrap_err();
            assert_eq!(
                e,
                FrequencyError::AboveLimit {
                    value,
                    max: MAX_FREQUENCY_HZ
                }
            );
            let text = e.to_string();
            assert!(
                text.contains("1e100 Hz") && !text.contains("resonance"),
                "{text}"
            );
        }
        assert!(matches!(
            grid(1.0, 1e308, 10, Spacing::Log),
            Err(FrequencyError::AboveLimit { .. })
        ));
    }
}
