//! Frequency grids: log or linear spacing, and the check of a frequency list.

use super::FrequencyError;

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
