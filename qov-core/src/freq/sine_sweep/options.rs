//! The settings of a sine sweep and why one could not run.

use crate::freq::frequency::OutputRow;
use crate::time::road::RoadError;
use crate::time::simulate::Integrator;

/// Settings of a sine sweep; the default is the paper's (A0 = 0.015 m) with the accuracy described in the
/// module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// Road amplitude A0, m.
    pub amplitude: f64,
    /// Fewest steps per period.
    pub min_steps_per_period: usize,
    /// Largest step, s.
    pub max_dt: f64,
    /// Most steps per period (a guard against a very low frequency asking for an enormous buffer).
    pub max_steps_per_period: usize,
    /// The integrator.
    pub integrator: Integrator,
    /// Periodic when the estimated distance to the periodic orbit, relative to each state's amplitude, is
    /// below this for two consecutive periods.
    pub tolerance: f64,
    /// Simulated time after which a frequency that is not periodic yet is given up, s.
    pub max_duration: f64,
    /// Fewest periods simulated before giving up (for low frequencies, whose periods are long).
    pub min_periods: usize,
    /// The longest subharmonic looked for: a response repeating every m <= this many input periods counts
    /// as periodic (see [`Convergence::period_multiple`]).
    pub max_period_multiple: usize,
    /// Outputs besides the model's own, as linear functions of states and inputs (e.g. the criteria's
    /// corner rows that are no model output); appended after the model's outputs.
    pub extra_outputs: Vec<OutputRow>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            amplitude: 0.015,
            min_steps_per_period: 200,
            max_dt: 1e-4,
            max_steps_per_period: 10_000_000,
            integrator: Integrator::Rk4,
            tolerance: 1e-6,
            max_duration: 60.0,
            min_periods: 20,
            max_period_multiple: 12,
            extra_outputs: Vec::new(),
        }
    }
}

/// Why a sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A setting is out of range.
    #[error("sine sweep setting `{name}` must be {requirement}, found {value}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A frequency is not positive and finite.
    #[error("the sine sweep needs positive, finite frequencies, found {value} Hz")]
    BadFrequency {
        /// The value.
        value: f64,
    },
    /// The model has no road input to drive.
    #[error("the model has no road input, so there is no road to drive with a sine")]
    NoRoad,
    /// The delays do not match the road channels.
    #[error("{found} road delays given for {expected} road channels")]
    DelayCount {
        /// The model's road channels.
        expected: usize,
        /// Delays given.
        found: usize,
    },
    /// An extra output row does not fit the model.
    #[error("extra output `{name}` does not fit the model's states and inputs")]
    OutputShape {
        /// Its name.
        name: String,
    },
    /// The frequency is so low that a period needs too many steps.
    #[error(
        "{frequency_hz} Hz needs {steps} steps per period at dt <= {max_dt} s (at most {max}); raise the largest step or drop the frequency"
    )]
    TooManySteps {
        /// The frequency.
        frequency_hz: f64,
        /// Steps one period needs.
        steps: usize,
        /// The largest step.
        max_dt: f64,
        /// The limit.
        max: usize,
    },
    /// The road could not be built (a bad delay).
    #[error(transparent)]
    Road(#[from] RoadError),
    /// The model's numbers cannot be computed with (an entry out of range, an iteration's bound reached).
    #[error(transparent)]
    Numbers(Box<crate::system::numeric::NumericError>),
    /// The state became NaN or infinite.
    #[error(
        "at {frequency_hz} Hz the state `{state}` became {value} at t = {time} s (the controller or a parameter drives the model unstable)"
    )]
    NonFinite {
        /// The frequency.
        frequency_hz: f64,
        /// Simulated time, s.
        time: f64,
        /// The state.
        state: String,
        /// Its value.
        value: f64,
    },
}

/// Checks that every setting is in range.
pub(super) fn check_settings(options: &SweepOptions) -> Result<(), SweepError> {
    let setting = |name, value: f64, ok: bool, requirement| {
        if value.is_finite() && ok {
            Ok(())
        } else {
            Err(SweepError::InvalidSetting {
                name,
                value,
                requirement,
            })
        }
    };
    let o = options;
    setting(
        "amplitude",
        o.amplitude,
        o.amplitude > 0.0,
        "a positive amplitude (m)",
    )?;
    setting("max_dt", o.max_dt, o.max_dt > 0.0, "a positive step (s)")?;
    setting(
        "tolerance",
        o.tolerance,
        o.tolerance > 0.0,
        "a positive relative tolerance",
    )?;
    setting(
        "max_duration",
        o.max_duration,
        o.max_duration > 0.0,
        "a positive time (s)",
    )?;
    let count = |name, value: usize, least: usize| {
        setting(
            name,
            value as f64,
            value >= least,
            "at least 1 (2 for steps)",
        )
    };
    count("min_steps_per_period", o.min_steps_per_period, 2)?;
    count("max_steps_per_period", o.max_steps_per_period, 2)?;
    count("min_periods", o.min_periods, 1)?;
    count("max_period_multiple", o.max_period_multiple, 1)?;
    Ok(())
}

impl From<crate::system::numeric::NumericError> for SweepError {
    fn from(e: crate::system::numeric::NumericError) -> Self {
        SweepError::Numbers(Box::new(e))
    }
}
