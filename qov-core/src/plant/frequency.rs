//! The frequency study and the random-road RMS study on a plant ([`crate::freq::study`]): the linear
//! responses from A reduced once, the sine sweeps on the plant's engine (a built-in model's generated
//! type, else the run-time evaluator), and the criteria judged on them.

use super::Plant;
use super::error::Result;
use crate::freq::criteria::{self, Corner, CornerCriteria, CriteriaError, CriteriaSpec};
use crate::freq::criteria::{Band, CriteriaTable};
use crate::freq::frequency::{InputChannel, LinearResponse, OutputRow, Transmissibility};
use crate::freq::sine_sweep::{self, SweepOptions, SweepResult};
use crate::freq::spectral::{self, RoadChannels, RoadSpectrum, SpectralOptions};
use crate::freq::study::{
    ControllerResponse, FrequencyStudy, MAX_FREQUENCY_POINTS, MAX_SWEEP_FREQUENCIES,
    ResponseMethod, RmsStudy, StudyError, StudyResult, SweepProgress as Progress, ratio_unit,
    unit_of,
};
use crate::system::NumericSystem;
use crate::system::engine::{Registry, Visitor};
use crate::system::state_space::StateSpace;
use crate::time::control::Suspension;
use crate::time::controller_spec::ControllerSpec;
use std::time::Instant;

/// What every controller's response shares: the input, the linear response, the corners, the units.
struct Setup {
    input: String,
    input_is_road: bool,
    channel: InputChannel,
    linear: LinearResponse,
    corners: Vec<Corner>,
    /// The corners' rows that are not model outputs (the sweep records them too).
    extra: Vec<OutputRow>,
    /// Per output, its unit per unit input.
    units: Vec<String>,
    /// The input's unit: `m` for a road, `N` for a force.
    per: &'static str,
    delays: Vec<f64>,
    /// Whether every road channel is driven at once (each with its delay): so when a sweep is in the study.
    profile: bool,
    notes: Vec<String>,
}

impl<R: Registry> Plant<R> {
    /// Every controller's frequency response, the outputs' units, the paper's criteria per corner (each
    /// peak's change against passive) and notes: the exact linear response for passive, the
    /// controller-in-the-loop sine sweep for a switching controller (and for passive with `simulate`).
    pub fn frequency_study(&self, study: &FrequencyStudy) -> Result<StudyResult> {
        self.frequency_study_with_progress(study, None)
    }

    /// [`Plant::frequency_study`], reporting each sine-swept frequency to `progress`.
    pub fn frequency_study_with_progress(
        &self,
        study: &FrequencyStudy,
        progress: Option<Progress<'_>>,
    ) -> Result<StudyResult> {
        self.check_study_size(study)?;
        let numeric = self.checked_numeric()?;
        let mut setup = self.study_setup(study, &numeric)?;
        let mut responses = Vec::new();
        for spec in &study.controllers {
            responses.push(self.controller_response(study, &setup, spec, progress)?);
        }
        let mut units = std::mem::take(&mut setup.units);
        for (a, b) in &study.ratios {
            let outputs = &responses[0].table.outputs;
            units.push(ratio_unit(outputs, &units, setup.per, a, b));
        }
        let criteria = judge(study, &numeric, &mut setup, &mut responses)?;
        note_not_periodic(study, &responses, &mut setup.notes);
        Ok(StudyResult {
            model: self.model.name.clone(),
            input: setup.input,
            input_is_road: setup.input_is_road,
            amplitude: study.amplitude,
            responses,
            units,
            criteria,
            notes: setup.notes,
        })
    }

    /// Refuses a study with more frequencies than [`MAX_FREQUENCY_POINTS`], or than
    /// [`MAX_SWEEP_FREQUENCIES`] when a sine sweep is in it, before anything is computed.
    fn check_study_size(&self, study: &FrequencyStudy) -> Result<(), StudyError> {
        let points = study.frequencies.len();
        if points > MAX_FREQUENCY_POINTS {
            return Err(StudyError::TooManyFrequencies {
                points,
                max: MAX_FREQUENCY_POINTS,
            });
        }
        if points > MAX_SWEEP_FREQUENCIES && self.sweep_count(study) > 0 {
            return Err(StudyError::TooManySweepFrequencies {
                points,
                max: MAX_SWEEP_FREQUENCIES,
            });
        }
        Ok(())
    }

    /// How many of the study's controllers are answered by the sine sweep (each simulates every frequency).
    pub fn sweep_count(&self, study: &FrequencyStudy) -> usize {
        study
            .controllers
            .iter()
            .filter(|c| study.method_of(c, &self.controller) == ResponseMethod::SineSweep)
            .count()
    }

    /// The RMS of the standard outputs on a random road from its spectral density, with their units and
    /// descriptions and the road channels.
    pub fn random_road_study(&self, road: &RoadSpectrum) -> Result<RmsStudy> {
        let numeric = self.checked_numeric()?;
        let channels = RoadChannels::of(&self.model, self.params.values())?;
        let outputs = spectral::standard_outputs(&self.model, &numeric, &self.params);
        let started = Instant::now();
        let result = spectral::rms(
            &numeric,
            &outputs,
            &channels,
            road,
            &SpectralOptions::default(),
        )?;
        let seconds = started.elapsed().as_secs_f64();
        Ok(RmsStudy {
            result,
            units: outputs.iter().map(|o| o.unit.clone()).collect(),
            descriptions: outputs.iter().map(|o| o.description.clone()).collect(),
            channels,
            seconds,
        })
    }

    /// The input, the corners and their rows, the units, the linear response and the road delays; and
    /// the checks a sine sweep needs of the input.
    fn study_setup(&self, study: &FrequencyStudy, numeric: &NumericSystem) -> Result<Setup> {
        let model = &*self.model;
        let mut notes = Vec::new();
        let input = match &study.input {
            Some(name) => name.clone(),
            None => numeric
                .roads
                .first()
                .cloned()
                .ok_or_else(|| StudyError::NoRoadInput {
                    model: model.name.clone(),
                    inputs: numeric.inputs(),
                })?,
        };
        let profile = self.sweep_count(study) > 0;
        // The corners (suspension actuators) fix the sprung, wheel and deflection rows of the criteria.
        let corners = criteria::corners(model, numeric, &self.params).unwrap_or_else(|e| {
            notes.push(format!("no criteria: {e}"));
            Vec::new()
        });
        let mut rows = OutputRow::all(numeric);
        let mut units: Vec<String> = model
            .outputs
            .iter()
            .map(|o| unit_of(model, &o.measure))
            .collect();
        let mut extra = Vec::new();
        for corner in &corners {
            for row in corner.rows() {
                if !rows.iter().any(|r| r.name == row.name) {
                    rows.push(row.clone());
                    extra.push(row);
                    units.push("m".into());
                }
            }
        }
        let linear = LinearResponse::with_outputs(numeric, &rows)?;
        let channel = linear.input(&input).map_err(StudyError::Input)?;
        let input_is_road = numeric.roads.iter().any(|r| r == &input);
        let delays = sine_sweep::road_delays(model, self.params.values())?;
        if profile {
            check_sweep_input(numeric, &input, input_is_road, &mut notes)?;
        }
        let per = if input_is_road { "m" } else { "N" };
        let units = units.into_iter().map(|u| format!("{u}/{per}")).collect();
        Ok(Setup {
            input,
            input_is_road,
            channel,
            linear,
            corners,
            extra,
            units,
            per,
            delays,
            profile,
            notes,
        })
    }

    /// One controller's response: the linear one (timed `study.repeat` times) or the sine sweep, with the
    /// study's ratios added.
    fn controller_response(
        &self,
        study: &FrequencyStudy,
        setup: &Setup,
        spec: &ControllerSpec,
        progress: Option<Progress<'_>>,
    ) -> Result<ControllerResponse> {
        let (law, limits) = self.law(spec)?;
        let method = study.method_of(spec, &self.controller);
        let (mut table, convergence, seconds, first_seconds, runs) = match method {
            ResponseMethod::Linear => {
                let compute = || {
                    if setup.profile {
                        setup
                            .linear
                            .road_profile_sweep(&setup.delays, &study.frequencies)
                    } else {
                        setup.linear.sweep(setup.channel, &study.frequencies)
                    }
                };
                // Timed: the complex responses, not their conversion to magnitudes.
                let mut started = Instant::now();
                let response = compute()?;
                let mut times = vec![started.elapsed().as_secs_f64()];
                for _ in 1..study.repeat {
                    started = Instant::now();
                    std::hint::black_box(compute()?);
                    times.push(started.elapsed().as_secs_f64());
                }
                let first = times[0];
                times.sort_by(f64::total_cmp);
                let median = times[times.len() / 2];
                let runs = study.repeat.max(1);
                (response.transmissibility(), Vec::new(), median, first, runs)
            }
            ResponseMethod::SineSweep => {
                let started = Instant::now();
                let suspension = Suspension::new(&self.model, self.params.values(), law, limits)?;
                let options = SweepOptions {
                    amplitude: study.amplitude,
                    extra_outputs: setup.extra.clone(),
                    ..SweepOptions::default()
                };
                let work = SweepWork {
                    delays: &setup.delays,
                    controller: &suspension,
                    frequencies: &study.frequencies,
                    options: &options,
                    progress,
                };
                let (result, _) = self.on_engine(work)?;
                let result = result?;
                let seconds = started.elapsed().as_secs_f64();
                (
                    result.transmissibility(),
                    result.convergence,
                    seconds,
                    seconds,
                    1,
                )
            }
        };
        for (a, b) in &study.ratios {
            table.add_ratio(a, b).map_err(|source| StudyError::Ratio {
                numerator: a.clone(),
                denominator: b.clone(),
                source,
            })?;
        }
        Ok(ControllerResponse {
            name: law.name(),
            method,
            law,
            limits,
            table,
            convergence,
            criteria: Vec::new(),
            seconds,
            first_seconds,
            runs,
        })
    }
}

/// The sine sweep drives every road channel at once, each with its delay: the input must be the first.
fn check_sweep_input(
    numeric: &NumericSystem,
    input: &str,
    input_is_road: bool,
    notes: &mut Vec<String>,
) -> Result<(), StudyError> {
    if !input_is_road {
        return Err(StudyError::SweepOfForce {
            input: input.to_string(),
        });
    }
    if numeric.roads.len() > 1 && input != numeric.roads[0] {
        return Err(StudyError::SweepInputNotFirst {
            first: numeric.roads[0].clone(),
            input: input.to_string(),
        });
    }
    if numeric.roads.len() > 1 {
        notes.push(format!(
            "every road channel ({}) carries the same sine, each delayed by its own delay; phases are \
             against an undelayed channel, and every corner's criteria are judged on this response \
             (each channel has the amplitude A0)",
            numeric.roads.join(", ")
        ));
    }
    Ok(())
}

/// The criteria: on the exact linear response when nothing is sampled, else every controller on its
/// sampled amplitude ratios (the passive one too, so that the percentages compare like with like).
fn judge(
    study: &FrequencyStudy,
    numeric: &NumericSystem,
    setup: &mut Setup,
    responses: &mut [ControllerResponse],
) -> Result<CriteriaTable, StudyError> {
    let spec = CriteriaSpec {
        amplitude_m: study.amplitude,
        ..CriteriaSpec::default()
    };
    let mut table = CriteriaTable::new("passive");
    let everything = Band::new(f64::NEG_INFINITY, f64::INFINITY);
    for corner in &setup.corners {
        if !setup.profile && corner.road != setup.input {
            setup.notes.push(format!(
                "no criteria for actuator `{}`: they are judged on the response to its road `{}`, not `{}`",
                corner.actuator, corner.road, setup.input
            ));
            continue;
        }
        let evaluated: Result<Vec<CornerCriteria>, CriteriaError> = responses
            .iter()
            .map(|r| {
                if setup.profile {
                    evaluate_on(&r.table, corner, &spec)
                } else {
                    criteria::evaluate_linear(numeric, corner, &spec)
                }
            })
            .collect();
        let evaluated = match evaluated {
            Ok(e) => e,
            Err(e @ CriteriaError::EmptyBand { .. }) => {
                setup.notes.push(format!(
                    "no criteria for actuator `{}`: they are judged on the sampled amplitude ratios, and {e}",
                    corner.actuator
                ));
                continue;
            }
            Err(e) => return Err(StudyError::Criteria(e)),
        };
        for (response, evaluated) in responses.iter_mut().zip(evaluated) {
            response.criteria.push(evaluated.clone());
            let peaks = criteria::output_peaks(&response.table, everything);
            table.push(response.name, evaluated, peaks);
        }
    }
    Ok(table)
}

/// A note per sine sweep that did not become periodic at some frequencies.
fn note_not_periodic(
    study: &FrequencyStudy,
    responses: &[ControllerResponse],
    notes: &mut Vec<String>,
) {
    let swept = responses
        .iter()
        .filter(|r| r.method == ResponseMethod::SineSweep);
    for r in swept {
        let failed: Vec<String> = r
            .table
            .frequency_hz
            .iter()
            .zip(&r.convergence)
            .filter(|(_, c)| !c.converged)
            .map(|(f, _)| format!("{f:.4}"))
            .collect();
        if !failed.is_empty() {
            let o = SweepOptions::default();
            notes.push(format!(
                "{}: the response did not become periodic (repeating every 1 to {} periods of the input) \
                 within {} s and {} periods at {} of {} frequencies ({} Hz); their amplitudes are one more \
                 period's, not a steady state's",
                r.name,
                o.max_period_multiple,
                o.max_duration,
                o.min_periods,
                failed.len(),
                study.frequencies.len(),
                failed.join(", ")
            ));
        }
    }
}

/// A sampled table judged for a corner: every road channel carries the same amplitude, so the table (whose
/// input is the first channel) is the response per unit of the corner's road too.
fn evaluate_on(
    table: &Transmissibility,
    corner: &Corner,
    spec: &CriteriaSpec,
) -> Result<CornerCriteria, CriteriaError> {
    if table.input == corner.road {
        return criteria::evaluate_sampled(table, corner, spec);
    }
    let relabelled = Transmissibility {
        input: corner.road.clone(),
        ..table.clone()
    };
    criteria::evaluate_sampled(&relabelled, corner, spec)
}

/// The sine sweep as work on whichever state space the plant's engine provides.
struct SweepWork<'a> {
    delays: &'a [f64],
    controller: &'a Suspension,
    frequencies: &'a [f64],
    options: &'a SweepOptions,
    progress: Option<Progress<'a>>,
}

impl Visitor for SweepWork<'_> {
    type Output = Result<SweepResult, sine_sweep::SweepError>;
    fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
        sine_sweep::run(
            system,
            self.delays,
            self.controller,
            self.frequencies,
            self.options,
            self.progress,
        )
    }
}
