//! The results of a sine sweep: per frequency a [`Point`] and how its run ended, over all a [`SweepResult`].

use super::Shared;
use crate::freq::frequency::{Transmissibility, phase_deg};
use crate::system::state_space::StateSpace;
use nalgebra::Complex;

/// How one frequency's run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    /// Whether the response became periodic (see the module documentation).
    pub converged: bool,
    /// The response's period in periods of the input: 1 for a response with the input's period; m > 1 for
    /// a subharmonic one that repeats only every m periods (a switching controller sampled at dt can settle
    /// into one). The amplitudes are read over these m periods. 1 when not converged.
    pub period_multiple: usize,
    /// Periods simulated.
    pub periods: usize,
    /// Steps per period.
    pub steps_per_period: usize,
    /// The step, s.
    pub dt: f64,
    /// The last estimate of the distance to the periodic orbit, relative to the states' amplitudes.
    pub residual: f64,
}

impl Convergence {
    /// Simulated time, s.
    pub fn simulated_time(&self) -> f64 {
        self.periods as f64 * self.steps_per_period as f64 * self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.periods * self.steps_per_period
    }
}

/// The steady state at one frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The frequency, Hz.
    pub frequency_hz: f64,
    /// Per output: half the peak-to-peak over the last period, divided by A0.
    pub amplitude_ratio: Vec<f64>,
    /// Per output: the first-harmonic response per unit road amplitude (phase against sin(w t)).
    pub first_harmonic: Vec<Complex<f64>>,
    /// Per output: the mean over the last period, divided by A0 (0 for a linear model at rest).
    pub mean: Vec<f64>,
    /// How the run ended.
    pub convergence: Convergence,
}

/// A sine sweep's result: per output and frequency, amplitude ratio and first harmonic.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// The reference road channel (the first), whose name the response is given against.
    pub input: String,
    /// A0, m.
    pub amplitude: f64,
    /// The frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Output names: the model's, then the extra ones.
    pub outputs: Vec<String>,
    /// `amplitude_ratio[output][frequency]`: half peak-to-peak / A0.
    pub amplitude_ratio: Vec<Vec<f64>>,
    /// `first_harmonic[output][frequency]`: complex first-harmonic response per unit road amplitude.
    pub first_harmonic: Vec<Vec<Complex<f64>>>,
    /// `mean[output][frequency]`: the mean over the last period / A0.
    pub mean: Vec<Vec<f64>>,
    /// Per frequency: how its run ended.
    pub convergence: Vec<Convergence>,
}

impl SweepResult {
    fn index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o == name)
    }

    /// One output's amplitude ratios.
    pub fn amplitude(&self, name: &str) -> Option<&[f64]> {
        self.index(name).map(|i| self.amplitude_ratio[i].as_slice())
    }

    /// One output's first-harmonic responses.
    pub fn harmonic(&self, name: &str) -> Option<&[Complex<f64>]> {
        self.index(name).map(|i| self.first_harmonic[i].as_slice())
    }

    /// Whether every frequency became periodic.
    pub fn all_converged(&self) -> bool {
        self.convergence.iter().all(|c| c.converged)
    }

    /// The frequencies that did not become periodic.
    pub fn not_converged(&self) -> Vec<f64> {
        self.frequency_hz
            .iter()
            .zip(&self.convergence)
            .filter(|(_, c)| !c.converged)
            .map(|(f, _)| *f)
            .collect()
    }

    /// Steps taken over all frequencies.
    pub fn total_steps(&self) -> usize {
        self.convergence.iter().map(Convergence::steps).sum()
    }

    /// The amplitude ratios as a [`Transmissibility`] (phases: the first harmonics'), for the criteria.
    pub fn transmissibility(&self) -> Transmissibility {
        Transmissibility {
            input: self.input.clone(),
            frequency_hz: self.frequency_hz.clone(),
            outputs: self.outputs.clone(),
            magnitude: self.amplitude_ratio.clone(),
            phase_deg: Some(
                self.first_harmonic
                    .iter()
                    .map(|s| s.iter().map(|z| phase_deg(*z)).collect())
                    .collect(),
            ),
        }
    }
}

/// The points of every frequency gathered per output.
pub(super) fn assemble<M: StateSpace>(
    shared: &Shared<'_, M>,
    frequencies: &[f64],
    points: Vec<Point>,
) -> SweepResult {
    let mut outputs = shared.system.output_names();
    outputs.extend(shared.options.extra_outputs.iter().map(|r| r.name.clone()));
    let no = outputs.len();
    let per_output = |pick: &dyn Fn(&Point, usize) -> f64| -> Vec<Vec<f64>> {
        (0..no)
            .map(|o| points.iter().map(|p| pick(p, o)).collect())
            .collect()
    };
    SweepResult {
        input: shared.system.road_names()[0].clone(),
        amplitude: shared.options.amplitude,
        frequency_hz: frequencies.to_vec(),
        amplitude_ratio: per_output(&|p, o| p.amplitude_ratio[o]),
        mean: per_output(&|p, o| p.mean[o]),
        first_harmonic: (0..no)
            .map(|o| points.iter().map(|p| p.first_harmonic[o]).collect())
            .collect(),
        convergence: points.iter().map(|p| p.convergence).collect(),
        outputs,
    }
}
