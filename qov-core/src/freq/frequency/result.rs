//! Results: complex responses per output, and their magnitude and phase view, [`Transmissibility`].

use super::FrequencyError;
use nalgebra::Complex;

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
