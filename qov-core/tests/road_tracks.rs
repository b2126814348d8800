//! Left and right wheel tracks: `road ... track = right`, a right-track profile in `RoadInput`, and ISO 8608
//! track pairs with a stated coherence.

use qov_core::model::Track;
use qov_core::time::road::{Iso8608, Profile, RoadInput, Sine};

const CAR: &str = r#"
param m = 400 kg
param mu = 40 kg
param k = 20000 N/m
param kt = 180000 N/m
param I = 300 kg*m^2
param w = 0.8 m
param tau = 0.1 s
rigid body heave = z mass = m roll = phi roll_inertia = I
point l on body y = w
point r on body y = -w
mass wl dof = zl mass = mu
mass wr dof = zr_ mass = mu
road left
road right track = right
road right_late delay = tau track = right
spring k l -- wl
spring k2 = k r -- wr
spring kt wl -- left
spring kt2 = kt wr -- right
spring kt3 = kt wr -- right_late
"#;

#[test]
fn roads_follow_their_declared_track() {
    let model = qov_core::load("car.qov", CAR).unwrap_or_else(|d| panic!("{}", d.render()));
    let tracks: Vec<Track> = model.roads.iter().map(|r| r.track).collect();
    assert_eq!(tracks, [Track::Left, Track::Right, Track::Right]);

    let values = model.default_values();
    let left = Profile::Sine(Sine {
        amplitude: 0.01,
        frequency: 1.0,
        ..Sine::default()
    });
    let right = Profile::Sine(Sine {
        amplitude: 0.02,
        frequency: 2.0,
        ..Sine::default()
    });
    let road = RoadInput::for_model(&model, &values, left.clone())
        .unwrap()
        .with_right_track(right.clone())
        .unwrap();
    let (mut h, mut r) = ([0.0; 3], [0.0; 3]);
    for t in [0.0, 0.13, 0.5, 1.7] {
        road.sample(t, &mut h, &mut r);
        assert_eq!(h[0], left.evaluate(t).0);
        assert_eq!(h[1], right.evaluate(t).0);
        assert_eq!(h[2], right.evaluate(t - 0.1).0, "the delayed right channel");
    }
    // Without a right-track profile every channel follows the left one.
    let same = RoadInput::for_model(&model, &values, left.clone()).unwrap();
    same.sample(0.3, &mut h, &mut r);
    assert_eq!(h[1], left.evaluate(0.3).0);
}

#[test]
fn an_unknown_track_is_an_error_at_its_name() {
    let text = CAR.replace("road right track = right", "road right track = middle");
    let err = qov_core::load("car.qov", &text).unwrap_err();
    let (line, column, message) = err.positions()[0].clone();
    assert_eq!((line, column), (15, 20), "{message}");
    assert!(message.contains("unknown track `middle`"), "{message}");
}

#[test]
fn coherence_one_gives_equal_tracks() {
    let iso = Iso8608 {
        length: 100.0,
        ..Iso8608::default()
    };
    let left = iso.table().unwrap();
    let right = iso.right_track(1.0).unwrap();
    for (a, b) in left.heights().iter().zip(right.heights()) {
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1e-6), "{a} vs {b}");
    }
    assert!(iso.right_track(1.5).is_err());
    assert!(iso.right_track(f64::NAN).is_err());
}

/// The Fourier coefficient of a sampled profile at spatial frequency n (cycles/m), over its whole length.
fn coefficient(heights: &[f64], spacing: f64, n: f64) -> (f64, f64) {
    let (mut re, mut im) = (0.0, 0.0);
    for (k, h) in heights.iter().enumerate() {
        let phase = 2.0 * std::f64::consts::PI * n * k as f64 * spacing;
        re += h * phase.cos();
        im -= h * phase.sin();
    }
    (re, im)
}

#[test]
fn the_squared_coherence_of_a_track_pair_is_the_stated_one() {
    // Over an ensemble of seeds, |E[L R*]|^2 / (E|L|^2 E|R|^2) at a component frequency estimates the
    // squared coherence; with 300 seeds its standard error is about (1 - c) * sqrt(2 c / 300) ~ 0.03 here.
    let c = 0.5;
    let n = 0.5; // cycles/m, a component of a 20 m profile (a multiple of 1/20)
    let (mut cross_re, mut cross_im, mut pl, mut pr) = (0.0, 0.0, 0.0, 0.0);
    for seed in 0..300 {
        let iso = Iso8608 {
            length: 20.0,
            seed,
            taper: 0.0,
            ..Iso8608::default()
        };
        let l = coefficient(iso.table().unwrap().heights(), iso.spacing, n);
        let r = coefficient(iso.right_track(c).unwrap().heights(), iso.spacing, n);
        cross_re += l.0 * r.0 + l.1 * r.1;
        cross_im += l.1 * r.0 - l.0 * r.1;
        pl += l.0 * l.0 + l.1 * l.1;
        pr += r.0 * r.0 + r.1 * r.1;
    }
    let gamma2 = (cross_re * cross_re + cross_im * cross_im) / (pl * pr);
    assert!(
        (gamma2 - c).abs() < 0.1,
        "estimated squared coherence {gamma2}, stated {c}"
    );
    // And the right track has the class's power: the ratio of mean powers is 1 within the ensemble's error.
    assert!((pr / pl - 1.0).abs() < 0.2, "power ratio {}", pr / pl);
}
