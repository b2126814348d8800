//! The paper's frequency-domain findings that the linear (passive) response can check, on quarter-7dof at
//! its Table 1 values (section 3.3, section 5.2). The switching-controller findings (skyhook lowering the
//! peaks by about 50 %) need the controller-in-the-loop sweep and are not here yet.
//!
//! What this finds, printed by `cargo test -p qov-models --test paper_frequency -- --nocapture`:
//!
//! - road holding: peak |zu/zr| = 1.708 at 10.15 Hz, below 2 as the paper says, and in its 9-12 Hz;
//! - ride comfort: peak |zsp/zr| = 2.251 at 0.966 Hz, inside 0-4 Hz, but *above* the paper's target of 2
//!   for the passive suspension (the paper states the target, and that skyhook lowers the peaks);
//! - suspension deflection for zr = 0.015 sin(w t): 2.65 cm at 1.08 Hz, just over the +-2.5 cm limit;
//! - modes: the chassis mode (the one where the chassis moves most) at 1.017 Hz (paper: 1-1.5 Hz), wheel hop
//!   at 11.08 Hz (paper: about 10 Hz; the |zu/zr| peak sits at 10.15 Hz); the passenger-dominated modes are
//!   at 1.02, 1.90, 6.54, 15.5 and 28.6 Hz, so only two of five lie in the paper's 1-5 Hz body band; the
//!   three above it are heavily damped (zeta 0.58-0.86), and the seat-to-head transmissibility |z1/zst|
//!   peaks (1.39) at 4.65 Hz, inside the band.

use qov_core::freq::criteria::{self, Band, CriteriaSpec};
use qov_core::freq::frequency::{LinearResponse, Spacing, grid};
use qov_core::freq::modal;
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;
use qov_models::builtin;

fn quarter_7dof() -> (qov_core::Model, NumericSystem, ParameterSet) {
    let b = builtin("quarter-7dof").unwrap();
    let model = qov_core::load(b.file, b.text).unwrap();
    let params = ParameterSet::defaults(&model);
    let numeric = NumericSystem::new(&qov_core::assembly::assemble(&model).unwrap(), &params);
    (model, numeric, params)
}

/// The largest magnitude of `output`'s response to zr on a fine grid: an independent check of the refined
/// peaks (a refined peak must not be below any sample, and the best sample must be within the curvature
/// error of a 0.5 mHz step).
fn grid_peak(numeric: &NumericSystem, output: &str, band: Band) -> (f64, f64) {
    let response = LinearResponse::new(numeric).unwrap();
    let zr = response.input("zr").unwrap();
    let points = ((band.to_hz - band.from_hz) / 5e-4) as usize + 1;
    let f = grid(band.from_hz, band.to_hz, points, Spacing::Linear).unwrap();
    let t = response.sweep(zr, &f).unwrap().transmissibility();
    let m = t.magnitude(output).unwrap();
    let best = (0..m.len()).max_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap();
    (m[best], f[best])
}

#[test]
fn passive_criteria_road_holding_below_two_and_ride_peak_in_zero_to_four_hz() {
    let (model, numeric, params) = quarter_7dof();
    let corners = criteria::corners(&model, &numeric, &params).unwrap();
    assert_eq!(corners.len(), 1);
    let corner = &corners[0];
    // Resolved from the actuator `fd chassis -- wheel`, named after the matching model outputs.
    assert_eq!(
        (
            corner.sprung.name.as_str(),
            corner.wheel.name.as_str(),
            corner.deflection.name.as_str(),
            corner.road.as_str()
        ),
        ("zsp", "zu", "suspension_deflection", "zr")
    );
    let spec = CriteriaSpec::default();
    let c = criteria::evaluate_linear(&numeric, corner, &spec).unwrap();
    let (ride, road, deflection) = (
        &c.ride_comfort.peak,
        &c.road_holding.peak,
        &c.suspension_deflection,
    );
    eprintln!(
        "passive quarter-7dof: ride |zsp/zr| peak {:.4} at {:.4} Hz; road |zu/zr| peak {:.4} at {:.4} Hz; \
         deflection {:.5} m at {:.4} Hz",
        ride.value,
        ride.frequency_hz,
        road.value,
        road.frequency_hz,
        deflection.amplitude_m,
        deflection.peak.frequency_hz
    );

    // Road holding: below 2 over 0-15 Hz, the peak near wheel hop (the paper: 9-12 Hz).
    assert!(c.road_holding.passes && road.value < 2.0, "{road:?}");
    assert!((9.0..=12.0).contains(&road.frequency_hz), "{road:?}");
    assert!(!road.at_band_edge);
    // Ride comfort: a true resonance peak inside 0-4 Hz (not rising at a band end).
    assert!(
        !ride.at_band_edge && (0.5..=1.5).contains(&ride.frequency_hz),
        "{ride:?}"
    );
    // What we find and report: the passive peak is above the paper's target of 2 (2.25); the deflection
    // amplitude for the 1.5 cm sine just exceeds 2.5 cm. Both are the passive baseline the controllers are
    // compared with, so they are pinned here to catch a change of model or method.
    assert!(
        (ride.value - 2.2509).abs() < 1e-3 && !c.ride_comfort.passes,
        "{ride:?}"
    );
    assert!(
        (deflection.amplitude_m - 0.02654).abs() < 1e-4,
        "{deflection:?}"
    );

    // The refined peaks against an independent fine grid (0.5 mHz).
    for (output, band, peak) in [
        ("zsp", spec.ride_band, ride),
        ("zu", spec.road_band, road),
        (
            "suspension_deflection",
            spec.deflection_band,
            &deflection.peak,
        ),
    ] {
        let (value, at) = grid_peak(&numeric, output, band);
        assert!(
            peak.value >= value * (1.0 - 1e-12),
            "{output}: {peak:?} below grid {value}"
        );
        assert!(
            (peak.value - value) / value < 1e-6,
            "{output}: {peak:?} vs {value}"
        );
        assert!(
            (peak.frequency_hz - at).abs() < 1e-3,
            "{output}: {peak:?} vs {at} Hz"
        );
    }
}

#[test]
fn resonances_in_the_papers_bands_and_what_falls_outside() {
    let (_, numeric, _) = quarter_7dof();
    let modes = modal::analyse(&numeric).unwrap();
    let index = |d: &str| modes.dofs.iter().position(|x| x == d).unwrap();
    let (zsp, zu) = (index("zsp"), index("zu"));
    for m in &modes.modes {
        eprintln!(
            "mode {:8.4} Hz  zeta {:.4}  dominant {:4}  |zsp| {:.3}  |zu| {:.3}",
            m.frequency_hz,
            m.damping_ratio,
            m.dominant,
            m.shape[zsp].norm(),
            m.shape[zu].norm()
        );
    }
    // Chassis: the mode in which the chassis moves most, relative to the mode's largest component.
    let chassis = modes
        .modes
        .iter()
        .max_by(|a, b| a.shape[zsp].norm().total_cmp(&b.shape[zsp].norm()))
        .unwrap();
    assert!(
        (1.0..=1.5).contains(&chassis.frequency_hz),
        "chassis mode at {} Hz",
        chassis.frequency_hz
    );
    // Wheel hop: the mode dominated by the wheel, near 10 Hz.
    let hop = modes.dominated_by("zu").expect("a wheel-hop mode");
    assert!(
        (9.0..=12.0).contains(&hop.frequency_hz),
        "{}",
        hop.frequency_hz
    );
    // Passenger and seat modes: report which are in the paper's 1-5 Hz band.
    let body: Vec<f64> = modes
        .modes
        .iter()
        .filter(|m| ["z1", "z2", "z3", "z4", "zst"].contains(&m.dominant.as_str()))
        .map(|m| m.frequency_hz)
        .collect();
    let expected = [1.0167, 1.9014, 6.5388, 15.516, 28.573];
    assert_eq!(body.len(), expected.len(), "{body:?}");
    for (f, e) in body.iter().zip(expected) {
        assert!((f - e).abs() < 1e-3 * e, "{body:?}");
    }
    let inside = body.iter().filter(|f| (1.0..=5.0).contains(*f)).count();
    eprintln!(
        "passenger/seat modes {body:?}: {inside} of {} in 1-5 Hz",
        body.len()
    );
    assert_eq!(inside, 2);

    // Seat-to-head transmissibility |z1/zst| to the road: its peak is the seated body's resonance.
    let response = LinearResponse::new(&numeric).unwrap();
    let zr = response.input("zr").unwrap();
    let (z1, zst) = (
        response.outputs().iter().position(|o| o == "z1").unwrap(),
        response.outputs().iter().position(|o| o == "zst").unwrap(),
    );
    let peak = criteria::refine_peak(Band::new(0.5, 20.0), |f| {
        let y = response.at(zr, f).unwrap();
        (y[z1] / y[zst]).norm()
    });
    eprintln!(
        "seat-to-head |z1/zst| peak {:.4} at {:.3} Hz",
        peak.value, peak.frequency_hz
    );
    assert!(
        !peak.at_band_edge && (1.0..=5.0).contains(&peak.frequency_hz),
        "{peak:?}"
    );
}

/// The paper's frequency-domain findings with the switching controller in the loop (section 5.2, Figure 4):
/// skyhook at csky = 5000 Ns/m against passive, from the controller-in-the-loop sine sweep
/// (`qov_core::freq::sine_sweep`, zr = 0.015 sin(w t), RK4 at dt <= 1e-4 s, periodicity detected per frequency)
/// on the generated `Quarter7Dof`, and the exact linear response for passive, on the same grid (61 points,
/// 0.3-20 Hz, log: coarse, to keep the test quick in a debug build), both judged by the same sampled
/// criteria (`criteria::evaluate_sampled`).
///
/// What this finds on `qov freq`'s default grid (400 points, 0.1-20 Hz: `qov freq quarter-7dof --controller
/// passive --controller skyhook`); this test's grid finds the same to within 1.5 points (`--nocapture`),
/// except for the chassis, whose skyhook "peak" is no resonance but its value at the grid's lower end
/// (0.956 at 0.3 Hz here, so -57.4 %):
///
/// | peak of       | passive | classical skyhook | change  | paper-variant skyhook | change  |
/// |---------------|---------|-------------------|---------|-----------------------|---------|
/// | head z1       | 3.008   | 1.136 at 1.02 Hz  | -62.2 % | 1.032 at 1.05 Hz      | -65.7 % |
/// | chest z2      | 3.111   | 1.171             | -62.4 % | 1.080                 | -65.3 % |
/// | stomach z3    | 3.071   | 1.157             | -62.3 % | 1.061                 | -65.4 % |
/// | pelvis z4     | 3.004   | 1.135             | -62.2 % | 1.030                 | -65.7 % |
/// | seat zst      | 2.955   | 1.120             | -62.1 % | 1.007                 | -65.9 % |
/// | chassis zsp   | 2.251   | 0.993 (no peak)   | -55.9 % | 0.995 (no peak)       | -55.8 % |
/// | wheel zu      | 1.708   | 1.676 at 9.6 Hz   | -1.9 %  | 1.915 at 9.9 Hz       | +12.1 % |
///
/// So the paper's "peaks drop by roughly 50 %" holds, and more: 56-66 %. With skyhook the chassis has no
/// resonance peak left: its largest ratio is the quasi-static 1 at the low end of the range. Road holding
/// stays below 2 for both variants and improves slightly (-1.9 %) only with the classical one, the default
/// (the paper: "slightly improved"). The skyhook body peaks lie at 1.0-1.05 Hz, on the lower edge of the
/// paper's 1-5 Hz body band, and the wheel-hop peak at 9.6-9.9 Hz near its 10 Hz; the passive peaks sit at
/// 0.97-1.0 Hz, just below the paper's 1-1.5 Hz chassis band (the chassis mode itself is at 1.017 Hz, see
/// the modes test above). Ride comfort |zsp/zr| < 2 fails for passive (2.25) and holds with skyhook.
#[test]
fn skyhook_lowers_the_body_seat_and_chassis_peaks_and_keeps_road_holding_below_two() {
    use qov_core::freq::criteria::{CriteriaTable, output_peaks};
    use qov_core::freq::sine_sweep::{self, SweepOptions};
    use qov_core::time::control::{Law, Limits, SkyhookVariant, Suspension};

    let (model, numeric, params) = quarter_7dof();
    let system = qov_models::Quarter7Dof::default().system();
    let frequencies = grid(0.3, 20.0, 61, Spacing::Log).unwrap();
    let delays = sine_sweep::road_delays(&model, params.values()).unwrap();
    let corner = criteria::corners(&model, &numeric, &params)
        .unwrap()
        .remove(0);
    let spec = CriteriaSpec::default();
    let everything = Band::new(0.0, 20.0);

    let passive = LinearResponse::new(&numeric)
        .unwrap()
        .road_profile_sweep(&delays, &frequencies)
        .unwrap()
        .transmissibility();
    let body = ["z1", "z2", "z3", "z4", "zst", "zsp"];
    for (variant, expected) in [
        (
            SkyhookVariant::Classical,
            [-62.2, -62.4, -62.3, -62.2, -62.1, -57.5, -1.9],
        ),
        (
            SkyhookVariant::Paper,
            [-65.7, -65.3, -65.4, -65.7, -65.9, -57.4, 12.1],
        ),
    ] {
        let skyhook = Suspension::new(
            &model,
            params.values(),
            Law::Skyhook {
                gain: 5000.0,
                variant,
            },
            Limits::default(),
        )
        .unwrap();
        let sweep = sine_sweep::run(
            &system,
            &delays,
            &skyhook,
            &frequencies,
            &SweepOptions::default(),
            None,
        )
        .unwrap();
        // Every frequency became periodic (some only every few periods: the sampled switching).
        assert!(sweep.all_converged(), "{:?}", sweep.not_converged());
        let subharmonic = sweep
            .convergence
            .iter()
            .filter(|c| c.period_multiple > 1)
            .count();
        let sweep = sweep.transmissibility();

        let mut table = CriteriaTable::new("passive");
        for (name, t) in [("passive", &passive), ("skyhook", &sweep)] {
            let c = criteria::evaluate_sampled(t, &corner, &spec).unwrap();
            table.push(name, c, output_peaks(t, everything));
        }
        let changes = table.changes(1).unwrap();
        let change = |name: &str| {
            changes
                .outputs
                .iter()
                .find(|(o, _)| o == name)
                .map(|(_, v)| *v)
                .unwrap()
        };
        let peak = |t: &qov_core::freq::frequency::Transmissibility, name: &str| {
            criteria::sampled_peak(&t.frequency_hz, t.magnitude(name).unwrap(), everything).unwrap()
        };
        eprintln!(
            "{variant:?} skyhook, csky 5000 Ns/m ({subharmonic} of 61 frequencies subharmonic):"
        );
        for (name, e) in body.iter().chain(&["zu"]).zip(expected) {
            let (p, s) = (peak(&passive, name), peak(&sweep, name));
            eprintln!(
                "  {name:4} passive {:.4} at {:.3} Hz, skyhook {:.4} at {:.3} Hz{}: {:+.1} %",
                p.value,
                p.frequency_hz,
                s.value,
                s.frequency_hz,
                if s.at_band_edge { " (range end)" } else { "" },
                change(name)
            );
            // The percentages found, to within the grid's resolution.
            assert!(
                (change(name) - e).abs() < 1.5,
                "{name}: {} vs {e}",
                change(name)
            );
        }
        // "Substantially": every body, seat and chassis peak falls by more than 40 %.
        for name in body {
            assert!(change(name) < -40.0, "{name}: {:+.1} %", change(name));
        }
        // The body and seat peaks stay resonances, at about 1 Hz (1.0-1.05 Hz on the fine grid), the lower
        // edge of the paper's 1-5 Hz body band; the chassis has none left: its largest ratio is the
        // quasi-static one at the low end.
        for name in &body[..4] {
            let s = peak(&sweep, name);
            assert!(
                !s.at_band_edge && (0.95..=5.0).contains(&s.frequency_hz),
                "{name}: {s:?}"
            );
        }
        let chassis = peak(&sweep, "zsp");
        assert!(
            chassis.at_band_edge && chassis.frequency_hz == frequencies[0],
            "{chassis:?}"
        );
        assert!(chassis.value < 1.0);
        // Road holding below 2, the wheel-hop peak near 10 Hz.
        let rows = &table.rows;
        for row in rows {
            let road = &row.criteria.road_holding;
            assert!(
                road.passes && road.peak.value < 2.0,
                "{}: {road:?}",
                row.controller
            );
            assert!((9.0..=12.0).contains(&road.peak.frequency_hz), "{road:?}");
        }
        // Ride comfort: with skyhook the sprung peak is below the paper's 2; passive is not.
        assert!(!rows[0].criteria.ride_comfort.passes && rows[1].criteria.ride_comfort.passes);
        match variant {
            SkyhookVariant::Classical => assert!(changes.road_holding_percent < 0.0),
            SkyhookVariant::Paper => assert!(changes.road_holding_percent > 0.0),
        }
    }
}
