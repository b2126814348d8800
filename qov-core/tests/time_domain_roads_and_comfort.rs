//! The time-domain Wk filter against the ISO 8041-1 tabulated factors within the standard's tolerance,
//! ISO 2631-1's evaluation quantities against their definitions, ISO 8608 profiles against their
//! spectrum, and road channels delayed per wheel.

use qov_core::model::ParameterSet;
use qov_core::system::state_space::RuntimeModel;
use qov_core::time::control::Passive;
use qov_core::time::iso2631::{self, WK, WK_TABLE, WeightingFilter, tolerance};
use qov_core::time::road::{Bump, Iso8608, Profile, RoadClass, RoadInput};
use qov_core::time::simulate::{Integrator, Options, Recorder, Simulation};
use std::f64::consts::PI;

/// The steady-state gain of the discretised filter for a sine of frequency f: filter a long sine, then
/// project the output's last whole periods on sin and cos.
fn discrete_gain(f: f64) -> f64 {
    let dt = (1.0 / (200.0 * f)).min(1e-3);
    let period = 1.0 / f;
    let settle = 8.0f64.max(2.0 * period);
    let cycles = 5.0;
    let n_settle = (settle / dt).round() as usize;
    let n_fit = (cycles * period / dt).round() as usize;
    let mut filter = WeightingFilter::new(&WK, dt);
    let w = 2.0 * PI * f;
    let (mut s, mut c, mut ss, mut cc) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..n_settle + n_fit {
        let t = i as f64 * dt;
        let y = filter.process((w * t).sin());
        if i >= n_settle {
            let (si, ci) = (w * t).sin_cos();
            s += y * si;
            c += y * ci;
            ss += si * si;
            cc += ci * ci;
        }
    }
    ((s / ss).powi(2) + (c / cc).powi(2)).sqrt()
}

#[test]
fn the_time_domain_wk_filter_matches_the_tabulated_factors() {
    for (n, factor) in WK_TABLE {
        let f = 10f64.powf(n as f64 / 10.0);
        let g = discrete_gain(f);
        let (up, down) = tolerance(f);
        let rel = g / factor - 1.0;
        // ISO 8041-1 Tables 4 and 5: the standard's tolerance ...
        assert!(rel <= up && rel >= -down, "{f:.3} Hz: {g} vs {factor}");
        // ... and in fact within 0.5 % (the fit over five periods and the sampled input).
        assert!(
            rel.abs() < 5e-3,
            "{f:.3} Hz: {g} vs {factor} ({:+.3} %)",
            100.0 * rel
        );
    }
}

#[test]
fn the_evaluation_quantities_follow_their_definitions() {
    // A 1 m/s^2 sine at 6.31 Hz (Wk's peak, factor 1.054) for 20 s: a_w = 1.054 / sqrt 2 once settled,
    // crest factor sqrt 2, MTVV = a_w, VDV = (T * 3/8)^(1/4) * 1.054.
    let (f, dt, duration) = (10f64.powf(0.8), 1e-3, 20.0);
    let n = (duration / dt) as usize;
    let signal: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * f * i as f64 * dt).sin())
        .collect();
    let e = iso2631::evaluate(&WK, "Wk", &signal, dt);
    let amplitude = 1.054;
    assert!((e.a_w - amplitude / 2f64.sqrt()).abs() < 0.01, "{e:?}");
    // (The filter's start-up transient adds a little to the peak.)
    assert!((e.crest_factor / 2f64.sqrt() - 1.0).abs() < 0.05, "{e:?}");
    assert!((e.mtvv / e.a_w - 1.0).abs() < 0.02, "{e:?}");
    let vdv = amplitude * (duration * 3.0 / 8.0).powf(0.25);
    assert!((e.vdv / vdv - 1.0).abs() < 0.01, "{} vs {vdv}", e.vdv);
    assert!(e.basic_method_applies);
    // 0.745 m/s^2 is both fairly uncomfortable (0.5-1) and nothing else.
    assert_eq!(e.category, "fairly uncomfortable");
}

#[test]
fn iso8608_profiles_have_the_classes_spectrum_and_are_reproducible() {
    let road = Iso8608 {
        class: RoadClass::C,
        length: 100.0,
        taper: 0.0,
        ..Iso8608::default()
    };
    let table = road.table().unwrap();
    let (x, h) = (table.positions(), table.heights());
    // Drop the closing sample (x = length repeats x = 0).
    let (x, h) = (&x[..x.len() - 1], &h[..h.len() - 1]);
    let n = h.len() as f64;
    // The variance is the PSD's integral over the band, sum Gd(n_i) dn (the profile is periodic).
    let variance = h.iter().map(|v| v * v).sum::<f64>() / n;
    let expected: f64 = road.components().iter().map(|(_, a, _)| a * a / 2.0).sum();
    assert!(
        (variance / expected - 1.0).abs() < 1e-6,
        "{variance} vs {expected}"
    );
    // ... close to the midpoint rule for the integral of Gd(n0) (n/n0)^-2 over the components' band (the lowest
    // component of a 100 m profile is at 1/50 cycles/m).
    let comps = road.components();
    let dn = 1.0 / road.length;
    let (lo, hi) = (comps[0].0 - dn / 2.0, comps[comps.len() - 1].0 + dn / 2.0);
    let integral = RoadClass::C.gd_n0() * 0.01 * (1.0 / lo - 1.0 / hi);
    assert!(
        (variance / integral - 1.0).abs() < 0.05,
        "{variance} vs {integral}"
    );
    // The Fourier coefficient at a component's frequency is that component's amplitude sqrt(2 Gd dn):
    // the PSD estimate at n is Gd(n), falling with n^-2 (waviness 2).
    for target in [0.1, 0.5, 1.0, 2.0] {
        let (freq, amplitude, _) = road
            .components()
            .into_iter()
            .min_by(|a, b| (a.0 - target).abs().total_cmp(&(b.0 - target).abs()))
            .unwrap();
        let (mut c, mut s) = (0.0, 0.0);
        for (xi, hi) in x.iter().zip(h) {
            c += hi * (2.0 * PI * freq * xi).cos();
            s += hi * (2.0 * PI * freq * xi).sin();
        }
        let measured = 2.0 / n * (c * c + s * s).sqrt();
        let psd = measured * measured / (2.0 * (1.0 / road.length));
        assert!((measured / amplitude - 1.0).abs() < 1e-6, "at {freq}");
        assert!((psd / road.psd(freq) - 1.0).abs() < 1e-5, "PSD at {freq}");
    }
    // The same seed gives the same road, another seed another; the class scales the heights.
    assert_eq!(road.table().unwrap(), table);
    let other = Iso8608 { seed: 7, ..road }.table().unwrap();
    assert_ne!(other.heights(), table.heights());
    let rough = Iso8608 {
        class: RoadClass::E,
        ..road
    }
    .table()
    .unwrap();
    for (a, b) in rough.heights().iter().zip(table.heights()) {
        assert!((a - 4.0 * b).abs() <= 1e-12 * a.abs().max(1e-9));
    }
}

#[test]
fn road_channels_are_delayed_per_wheel() {
    // Two wheels, each on its own tyre; the rear road channel lags by wheelbase / speed.
    let text = "
model two_wheels
param m = 300 kg
param mu = 40 kg
param k = 20000 N/m
param c = 1500 N*s/m
param kt = 180000 N/m
param wheelbase = 2.5 m
param speed = 10 m/s
mass front dof = zf mass = m
mass rear  dof = zr_ mass = m
mass fw dof = zuf mass = mu
mass rw dof = zur mass = mu
road front_road
road rear_road delay = wheelbase / speed
spring kf = k front -- fw
damper cf = c front -- fw
spring kr = k rear -- rw
damper cr = c rear -- rw
spring ktf = kt fw -- front_road
spring ktr = kt rw -- rear_road
";
    let model = qov_core::load("two.qov", text).unwrap_or_else(|d| panic!("{}", d.render()));
    let sys = qov_core::assembly::assemble(&model).unwrap();
    let mut params = ParameterSet::defaults(&model);
    params.set(&model, "speed", 12.5).unwrap();
    let rt = RuntimeModel::new(&sys, &params);
    let road =
        RoadInput::for_model(&model, params.values(), Profile::Bump(Bump::default())).unwrap();
    assert_eq!(road.delays(), &[0.0, 0.2]);
    let options = Options {
        dt: 1e-3,
        duration: 2.0,
        integrator: Integrator::Zoh,
    };
    let mut sim = Simulation::new(&rt, &road, Passive, options).unwrap();
    let mut rec = Recorder::new(&rt, sim.steps(), options.dt, 1);
    sim.run(&mut rec).unwrap();
    let t = rec.finish();
    let front: Vec<f64> = t.road(0).collect();
    let rear: Vec<f64> = t.road(1).collect();
    let lag = 200; // 0.2 s at 1 ms
    for i in lag..front.len() {
        assert!((rear[i] - front[i - lag]).abs() < 1e-12);
    }
    // Identical corners: the rear body repeats the front one 0.2 s later.
    let zf: Vec<f64> = t.state(0).collect();
    let zr: Vec<f64> = t.state(2).collect();
    for i in lag..zf.len() {
        assert!((zr[i] - zf[i - lag]).abs() < 1e-12, "{i}");
    }
}
