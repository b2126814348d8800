//! The spectral RMS (`qov_core::freq::spectral`) against a closed form and against long time-domain simulations
//! on ISO 8608 profiles.
//!
//! Run with `--nocapture` to see the numbers.

mod common;
use nalgebra::Complex;
use qov_core::assembly::assemble;
use qov_core::freq::frequency::{InputChannel, LinearResponse};
use qov_core::freq::spectral::{
    self, RoadChannels, RoadSpectrum, SpectralError, SpectralOptions, SpectralOutput,
    standard_outputs,
};
use qov_core::model::ParameterSet;
use qov_core::model::Track;
use qov_core::system::NumericSystem;
use qov_core::system::state_space::{RuntimeModel, StateSpace};
use qov_core::time::iso2631::WeightingFilter;
use qov_core::time::road::{ISO8608_N0, Iso8608, Profile, RoadClass, RoadInput};
use qov_core::time::simulate::{Integrator, Observer, Options, Sample, Simulation};
use std::f64::consts::PI;

fn load(name: &str, text: &str) -> (qov_core::Model, ParameterSet, NumericSystem, RuntimeModel) {
    common::at_defaults(name, text)
}

/// A mass on a spring and a damper to the road.
const ONE_DOF: &str = r#"
model one_dof "mass on a spring and a damper to the road"
param m = 250 kg
param k = 16000 N/m
param c = 900 N*s/m
mass body dof = x mass = m
road y
spring k body -- y
damper c body -- y
output deflection = deflection(body, y)
output speed = velocity(body)
"#;

#[test]
fn one_dof_on_a_white_velocity_road_matches_the_closed_form() {
    // Gd(n) = Gd(n0) (n0 / n)^2 at speed v is a road whose velocity is white: its one-sided PSD is
    // S_v = (2 pi f)^2 Gd(f / v) / v = 4 pi^2 Gd(n0) n0^2 v for every f. For H(s) = (b1 s + b0) /
    // (a2 s^2 + a1 s + a0) driven by it, sigma^2 = (S_v / 2) (b1^2 a0 + b0^2 a2) / (2 a0 a1 a2) (the
    // integral I2 of James, Nichols and Phillips, 1947). For m z'' + c z' + k z = -m zr'' (z = x - zr the
    // deflection), Z / V_r = -m s / (m s^2 + c s + k): sigma_z^2 = S_v m / (4 c), independent of k. For the
    // absolute velocity, X' / V_r = (c s + k) / (m s^2 + c s + k): sigma_v^2 = (S_v / 2) (c / 2m + k / 2c).
    let (model, params, numeric, _) = load("one-dof.qov", ONE_DOF);
    let (m, k, c) = (250.0, 16000.0, 900.0);
    // A band wide enough that what lies outside is below 1e-6 of either mean square: the deflection's
    // integrand falls as 1/f^2 above resonance (tail c / (pi^2 m f_max) = 4e-8 at f_max = 1e6 Hz), the
    // velocity's tends to S_v below it (tail f_min / 5.35 = 4e-8 at f_min = 2e-7 Hz).
    let road = RoadSpectrum {
        n_min: 1e-8,
        n_max: 5e4,
        ..RoadSpectrum::new(RoadClass::C, 20.0)
    };
    let s_v = 4.0 * PI * PI * RoadClass::C.gd_n0() * ISO8608_N0 * ISO8608_N0 * road.speed;
    let deflection = (s_v * m / (4.0 * c)).sqrt();
    let velocity = (s_v / 2.0 * (c / (2.0 * m) + k / (2.0 * c))).sqrt();
    let outputs = standard_outputs(&model, &numeric, &params);
    let result = spectral::rms(
        &numeric,
        &outputs,
        &RoadChannels::delayed(&[0.0]),
        &road,
        &SpectralOptions::default(),
    )
    .unwrap();
    let (d, v) = (
        result.get("deflection").unwrap(),
        result.get("speed").unwrap(),
    );
    eprintln!(
        "1-DOF on a white-velocity road: deflection rms {d:.9e} vs closed form {deflection:.9e} ({:.1e}), \
         velocity {v:.9e} vs {velocity:.9e} ({:.1e}); {} intervals, last change {:.1e}",
        d / deflection - 1.0,
        v / velocity - 1.0,
        result.intervals,
        result.relative_change
    );
    assert!((d / deflection - 1.0).abs() < 1e-6, "{d} vs {deflection}");
    assert!((v / velocity - 1.0).abs() < 1e-6, "{v} vs {velocity}");
    // The road itself: its RMS over the band is sqrt(Gd(n0) n0^2 (1/n_min - 1/n_max)).
    let band = RoadSpectrum::default();
    let height = (RoadClass::C.gd_n0() * 0.01 * (1.0 / 0.011 - 1.0 / 2.83)).sqrt();
    assert!((band.height_rms() / height - 1.0).abs() < 1e-14);
}

/// Sums of squares of every spectral output along a run, after `skip` s, frequency-weighted outputs
/// through the ISO 2631-1 filter.
struct MeanSquares<'a> {
    outputs: &'a [SpectralOutput],
    filters: Vec<Option<WeightingFilter>>,
    skip: f64,
    sums: Vec<f64>,
    count: usize,
}

impl<M: StateSpace> Observer<M> for MeanSquares<'_> {
    fn observe(&mut self, _model: &M, sample: &Sample<'_, M::State>) {
        let x = sample.state.as_ref();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
        let counted = sample.time >= self.skip;
        for ((o, filter), sum) in self
            .outputs
            .iter()
            .zip(&mut self.filters)
            .zip(&mut self.sums)
        {
            let r = &o.row;
            let mut y = dot(&r.c, x)
                + dot(&r.du, sample.controls)
                + dot(&r.dw, sample.roads)
                + dot(&r.dw_rate, sample.road_rates);
            if let Some(f) = filter {
                y = f.process(y);
            }
            if counted {
                *sum += y * y;
            }
        }
        if counted {
            self.count += 1;
        }
    }
}

#[test]
fn spectral_rms_matches_long_simulations_on_iso_8608_profiles_within_their_statistical_error() {
    let (model, params, numeric, runtime) = load(
        "quarter-7dof.qov",
        include_str!("../../models/quarter-7dof.qov"),
    );
    let outputs = standard_outputs(&model, &numeric, &params);
    // Class C at 20 m/s: profiles of 1000 m (50 s), sampled every 0.02 m (1 ms), so that the exact hold
    // integrator at dt = 1 ms, whose road is the linear interpolation between steps, reproduces the
    // sampled profile exactly. The first 5 s (the taper and the start from rest: the slowest mode decays
    // with tau = 0.65 s) are left out.
    let (length, dt, skip, seeds) = (1000.0, 1e-3, 5.0, 16u64);
    let profile = |seed| Iso8608 {
        class: RoadClass::C,
        speed: 20.0,
        length,
        seed,
        ..Iso8608::default()
    };
    // A profile is a sum of cosines at n_i = i / length, each carrying Gd(n_i) dn: the midpoint rule of
    // the PSD over bins of width dn = 1 / length around them. So the band they represent is from half a
    // bin below the first to half a bin above the last (at length 1000 m: 0.0105-2.8305 cycles/m); with
    // ISO 8608's 0.011-2.83 instead, the displacements' mean squares, dominated by the lowest bins
    // (Gd ~ 1/n^2), would come out 4.5 % lower than the profiles'.
    let road = profile(1);
    let dn = 1.0 / length;
    let first = (road.n_min * length).ceil() * dn;
    let last = (road.n_max * length).floor() * dn;
    let spectrum = RoadSpectrum {
        n_min: first - 0.5 * dn,
        n_max: last + 0.5 * dn,
        ..RoadSpectrum::from_iso8608(&road)
    };
    let result = spectral::rms(
        &numeric,
        &outputs,
        &RoadChannels::of(&model, params.values()).unwrap(),
        &spectrum,
        &SpectralOptions::default(),
    )
    .unwrap();

    // The runs are independent: in parallel.
    use rayon::prelude::*;
    let runs: Vec<Vec<f64>> = (1..=seeds)
        .into_par_iter()
        .map(|seed| {
            let table = profile(seed).table().unwrap();
            let input =
                RoadInput::for_model(&model, params.values(), Profile::Table(table)).unwrap();
            let options = Options {
                dt,
                duration: length / 20.0,
                integrator: Integrator::Zoh,
            };
            let mut sim =
                Simulation::new(&runtime, &input, qov_core::time::control::Passive, options)
                    .unwrap();
            let mut squares = MeanSquares {
                outputs: &outputs,
                filters: outputs
                    .iter()
                    .map(|o| o.weighting.map(|w| WeightingFilter::new(&w, dt)))
                    .collect(),
                skip,
                sums: vec![0.0; outputs.len()],
                count: 0,
            };
            sim.run(&mut squares).unwrap();
            squares
                .sums
                .iter()
                .map(|s| (s / squares.count as f64).sqrt())
                .collect()
        })
        .collect();
    // Each run's RMS is one independent estimate (independent phases); their spread over the runs gives the
    // standard error of their mean.
    let k = seeds as f64;
    eprintln!(
        "quarter-7dof, ISO 8608 class C at 20 m/s: spectral RMS ({} intervals, last change {:.1e}) against \
         {seeds} simulations of {} s each",
        result.intervals,
        result.relative_change,
        length / 20.0 - skip
    );
    eprintln!(
        "  {:<24} {:>12} {:>12} {:>9} {:>9} {:>7}",
        "output", "spectral", "simulated", "SE %", "diff %", "z"
    );
    let mut worst = 0.0f64;
    for (o, name) in result.outputs.iter().enumerate() {
        let values: Vec<f64> = runs.iter().map(|r| r[o]).collect();
        let mean = values.iter().sum::<f64>() / k;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt();
        let se = sd / k.sqrt();
        let spectral = result.rms[o];
        let z = (mean - spectral) / se;
        eprintln!(
            "  {name:<24} {spectral:>12.5e} {mean:>12.5e} {:>9.3} {:>+9.3} {z:>+7.2}",
            100.0 * se / spectral,
            100.0 * (mean - spectral) / spectral
        );
        worst = worst.max(z.abs());
        // Within four standard errors of the simulations' mean: with 16 runs the ratio is t-distributed
        // with 15 degrees of freedom, P(|t| > 4) = 0.001 per output. (The seeds are fixed, so the outcome
        // is too: seeds 1-16 give |t| <= 0.73; other blocks of 16 seeds gave at most 2.99, and all 96 seeds
        // 1-96 agree to within 0.6 % with |t| <= 2.1, with standard errors of 0.05-0.3 %.)
        assert!(
            z.abs() < 4.0,
            "{name}: spectral {spectral} vs simulated {mean} +- {se}"
        );
        // And within 2 % in any case.
        assert!((mean / spectral - 1.0).abs() < 0.02, "{name}");
    }
    eprintln!("  largest |z| = {worst:.2}");
}

#[test]
fn delayed_channels_add_as_phasors_and_bad_settings_are_errors() {
    // The half car at 20 m/s: the rear road is the front one tau = (a + b) / v = 0.105 s later. Against an
    // independent quadrature: the trapezoidal rule on a uniform grid of 40 000 frequencies over the band,
    // each output's response the phasor sum H_f + H_r e^(-jw tau) of the two channels' responses.
    let (model, params, numeric, _) =
        load("half-car.qov", include_str!("../../models/half-car.qov"));
    let channels = RoadChannels::of(&model, params.values()).unwrap();
    let delays = channels.delays.clone();
    assert_eq!(delays, [0.0, 2.1 / 20.0]);
    let outputs = standard_outputs(&model, &numeric, &params);
    let road = RoadSpectrum::default();
    let result = spectral::rms(
        &numeric,
        &outputs,
        &channels,
        &road,
        &SpectralOptions::default(),
    )
    .unwrap();
    let rows: Vec<_> = outputs.iter().map(|o| o.row.clone()).collect();
    let response = LinearResponse::with_outputs(&numeric, &rows).unwrap();
    let (lo, hi) = road.band_hz();
    let points = 40_000;
    let step = (hi - lo) / (points - 1) as f64;
    let mut squares = vec![0.0; outputs.len()];
    for i in 0..points {
        let f = lo + step * i as f64;
        let weight = if i == 0 || i + 1 == points { 0.5 } else { 1.0 } * step;
        let front = response.at(InputChannel::Road(0), f).unwrap();
        let rear = response.at(InputChannel::Road(1), f).unwrap();
        let shift = Complex::from_polar(1.0, -2.0 * PI * f * delays[1]);
        for (o, out) in outputs.iter().enumerate() {
            let h = front[o] + rear[o] * shift;
            let w = out.weighting.map_or(1.0, |w| w.response(f).norm_sqr());
            squares[o] += weight * w * h.norm_sqr() * road.psd_hz(f);
        }
    }
    let mut worst = 0.0f64;
    for (o, name) in result.outputs.iter().enumerate() {
        let reference = squares[o].sqrt();
        let deviation = (result.rms[o] / reference - 1.0).abs();
        assert!(deviation < 1e-4, "{name}: {} vs {reference}", result.rms[o]);
        worst = worst.max(deviation);
    }
    eprintln!(
        "half car, delayed rear road: {} outputs against a 40 000-point trapezoid, largest deviation {worst:.1e}",
        result.outputs.len()
    );
    // The delay matters: with both roads in phase the pitch is another number.
    let in_phase = spectral::rms(
        &numeric,
        &outputs,
        &RoadChannels::delayed(&[0.0, 0.0]),
        &road,
        &SpectralOptions::default(),
    )
    .unwrap();
    assert!((in_phase.get("theta").unwrap() / result.get("theta").unwrap() - 1.0).abs() > 0.1);

    // Wrong inputs.
    let err = spectral::rms(
        &numeric,
        &outputs,
        &RoadChannels::delayed(&[0.0]),
        &road,
        &SpectralOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, SpectralError::Frequency(_)), "{err}");
    let err = spectral::rms(
        &numeric,
        &outputs,
        &channels,
        &RoadSpectrum { speed: 0.0, ..road },
        &SpectralOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("speed"), "{err}");
    // An undamped resonance inside the band: the integral does not converge, and says so.
    let (model, params, numeric, _) = load("one-dof.qov", ONE_DOF);
    let mut undamped = params.clone();
    undamped.set(&model, "c", 0.0).unwrap();
    let numeric_undamped = NumericSystem::new(&assemble(&model).unwrap(), &undamped);
    let err = spectral::rms(
        &numeric_undamped,
        &standard_outputs(&model, &numeric, &params),
        &RoadChannels::delayed(&[0.0]),
        &road,
        &SpectralOptions {
            max_intervals: 1 << 14,
            ..SpectralOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            SpectralError::NotConverged { .. } | SpectralError::Frequency(_)
        ),
        "{err}"
    );
}

#[test]
fn the_tracks_coherence_enters_as_the_cross_spectrum() {
    // The full car: two channels on each track. With the same profile under both tracks (coherence 1) a
    // left-right symmetric car does not roll; with independent tracks it does. The mean square is
    // G (|H_L|^2 + |H_R|^2 + 2 sqrt(c) Re(H_L conj H_R)): linear in sqrt(c).
    let (model, params, numeric, _) =
        load("full-car.qov", include_str!("../../models/full-car.qov"));
    let channels = RoadChannels::of(&model, params.values()).unwrap();
    assert_eq!(
        channels.tracks,
        [Track::Left, Track::Right, Track::Left, Track::Right]
    );
    let outputs = standard_outputs(&model, &numeric, &params);
    let at = |coherence: f64| {
        spectral::rms(
            &numeric,
            &outputs,
            &channels,
            &RoadSpectrum {
                coherence,
                ..RoadSpectrum::default()
            },
            &SpectralOptions::default(),
        )
        .unwrap()
    };
    let (same, independent, quarter) = (at(1.0), at(0.0), at(0.25));
    let roll = |r: &spectral::RmsResult| r.get("phi").unwrap();
    eprintln!(
        "full car roll rms: one profile {:.3e} rad, independent tracks {:.3e} rad",
        roll(&same),
        roll(&independent)
    );
    assert!(
        roll(&same) < 1e-6 * roll(&independent),
        "{} {}",
        roll(&same),
        roll(&independent)
    );
    for (o, name) in same.outputs.iter().enumerate() {
        let (one, zero, q) = (
            same.rms[o].powi(2),
            independent.rms[o].powi(2),
            quarter.rms[o].powi(2),
        );
        let expected = zero + 0.5 * (one - zero);
        assert!(
            (q - expected).abs() <= 1e-6 * one.max(zero),
            "{name}: {q} vs {expected}"
        );
    }
    let err = spectral::rms(
        &numeric,
        &outputs,
        &channels,
        &RoadSpectrum {
            coherence: 1.5,
            ..RoadSpectrum::default()
        },
        &SpectralOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("coherence"), "{err}");
}
