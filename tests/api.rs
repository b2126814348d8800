//! The high-level API refuses every wrong input with an error, never a panic: a wrong parameter name, a
//! parameter set of another model, and models without a road or without an actuator.

use qov::core::freq::sine_sweep::SweepOptions;
use qov::core::freq::spectral::RoadSpectrum;
use qov::core::time::road::RoadClass;
use qov::{Controller, Error, ExportFormat, Options, Plant, Road};

/// A mass on a spring and damper to ground, pushed by a force: no road input.
const NO_ROAD: &str = "model no_road\nparam m1 = 10 kg\nparam k1 = 1000 N/m\nparam c1 = 20 N*s/m\n\
                       mass a dof = z mass = m1\nspring k1 a -- ground\ndamper c1 a -- ground\n\
                       actuator f a -- ground\n";
/// A mass on a spring to a road: no actuator.
const NO_ACTUATOR: &str = "model no_actuator\nparam m1 = 10 kg\nparam k1 = 1000 N/m\nparam c1 = 20 N*s/m\n\
                           mass a dof = z mass = m1\nroad zr\nspring k1 a -- zr\ndamper c1 a -- ground\n";

fn short() -> Options {
    Options {
        duration: 0.6,
        ..Options::default()
    }
}

fn sweep_options() -> SweepOptions {
    SweepOptions::default()
}

#[test]
fn a_wrong_parameter_name_is_an_error_naming_the_parameters() {
    let plant = Plant::builtin("quarter-7dof").unwrap();
    let err = plant.clone().set("kps", 1.0).unwrap_err();
    assert!(matches!(err, Error::Parameter(_)), "{err}");
    assert!(
        err.to_string().contains("kps") && err.to_string().contains("ksp"),
        "{err}"
    );
    assert!(plant.clone().assign("ksp").is_err());
    assert!(plant.clone().set("ksp", -1.0).is_err());
    assert!(plant.clone().set("ksp", f64::NAN).is_err());
    assert!(plant.parameter("nope").is_err());
    assert!(plant.clone().comfort_at("nope").is_err());
    assert!(
        Plant::builtin("quarter-9dof")
            .unwrap_err()
            .to_string()
            .contains("quarter-7dof")
    );
}

#[test]
fn a_parameter_set_of_another_model_is_an_error() {
    let seven = Plant::builtin("quarter-7dof").unwrap();
    let two = Plant::builtin("quarter-2dof").unwrap();
    let err = seven.with_parameters(two.parameters().clone()).unwrap_err();
    assert!(
        err.to_string().contains("not one of model `quarter_7dof`"),
        "{err}"
    );
}

#[test]
fn every_workflow_refuses_a_model_without_a_road() {
    let plant = Plant::from_text("no-road.qov", NO_ROAD).unwrap();
    let err = plant
        .simulate(Road::bump(), Controller::passive(), short())
        .unwrap_err();
    assert!(matches!(err, Error::NoRoad { .. }), "{err}");
    assert!(plant.frequency_response("zr", &[1.0]).is_err());
    let rms = plant.random_road_rms(&RoadSpectrum::new(RoadClass::C, 20.0));
    assert!(rms.is_err());
    let sweep = plant.sine_sweep(&Controller::skyhook(100.0), &[1.0], &sweep_options());
    assert!(sweep.is_err());
    // What needs no road still works: a flat road, the modes, the response to the force.
    assert!(
        plant
            .simulate(Road::flat(), Controller::passive(), short())
            .is_ok()
    );
    assert_eq!(plant.modes().unwrap().modes.len(), 1);
    assert!(plant.frequency_response("f", &[1.0]).is_ok());
}

#[test]
fn every_controller_refuses_a_model_without_an_actuator() {
    let plant = Plant::from_text("no-actuator.qov", NO_ACTUATOR).unwrap();
    for controller in [
        Controller::skyhook(100.0),
        Controller::groundhook(100.0),
        Controller::hybrid(100.0, 100.0, 0.5),
    ] {
        let err = plant
            .simulate(Road::bump(), controller, short())
            .unwrap_err();
        assert!(err.to_string().contains("has no actuator"), "{err}");
        assert!(
            plant
                .sine_sweep(&controller, &[1.0], &sweep_options())
                .is_err()
        );
    }
    assert!(plant.frequency_response("fd", &[1.0]).is_err());
    assert!(
        plant
            .simulate(Road::bump(), Controller::passive(), short())
            .is_ok()
    );
}

#[test]
fn wrong_names_and_settings_in_results_and_specs_are_errors() {
    let plant = Plant::builtin("quarter-2dof").unwrap();
    let run = plant
        .simulate(Road::bump(), Controller::passive(), short())
        .unwrap();
    assert!(run.metrics().output("zsp").is_ok());
    let err = run.metrics().output("zps").unwrap_err();
    assert!(err.to_string().contains("the outputs are zsp, zu"), "{err}");
    assert!(run.metrics().tyre("nope").is_err());
    assert!("bumpy".parse::<Road>().is_err());
    assert!("skyhok:csky=1".parse::<Controller>().is_err());
    assert!(plant.frequency_response("nope", &[1.0]).is_err());
    assert!(plant.frequency_response("zr", &[f64::NAN]).is_err());
    // Skyhook without a gain anywhere: the model has a `csky` parameter, so take one without.
    let bare = Plant::from_text("no-actuator.qov", NO_ACTUATOR).unwrap();
    let no_gain: Controller = "skyhook".parse().unwrap();
    assert!(bare.simulate(Road::bump(), no_gain, short()).is_err());
    let unstable = Options {
        dt: 0.05,
        ..short()
    };
    let err = plant
        .simulate(Road::bump(), Controller::passive(), unstable)
        .unwrap_err();
    assert!(matches!(err, Error::Simulate(_)), "{err}");
    assert!(plant.export(ExportFormat::Octave).unwrap().contains("ss("));
    assert!(
        plant
            .export(ExportFormat::Latex)
            .unwrap()
            .contains("\\begin{align}")
    );
}

#[test]
fn generated_and_runtime_engines_agree_through_the_plant() {
    let builtin = Plant::builtin("quarter-7dof")
        .unwrap()
        .set("ksp", 25_000.0)
        .unwrap();
    let file = Plant::from_text(
        "quarter-7dof.qov",
        qov::builtin("quarter-7dof").unwrap().text,
    )
    .unwrap()
    .set("ksp", 25_000.0)
    .unwrap();
    assert_eq!(builtin.engine(), qov::Engine::Generated);
    assert_eq!(file.engine(), qov::Engine::Runtime);
    let a = builtin
        .simulate(Road::bump(), Controller::skyhook(5_000.0), short())
        .unwrap();
    let b = file
        .simulate(Road::bump(), Controller::skyhook(5_000.0), short())
        .unwrap();
    for name in ["z1", "zsp", "zu"] {
        let (x, y) = (
            a.metrics().output(name).unwrap(),
            b.metrics().output(name).unwrap(),
        );
        let scale = x.peak.abs().max(1e-12);
        assert!(
            (x.peak - y.peak).abs() <= 1e-9 * scale,
            "{name}: {} vs {}",
            x.peak,
            y.peak
        );
        assert!(
            (x.rms - y.rms).abs() <= 1e-9 * x.rms.abs().max(1e-12),
            "{name}"
        );
    }
}

#[test]
fn too_many_frequencies_are_refused_before_any_work() {
    let plant = Plant::builtin("quarter-2dof").unwrap();
    let linear = plant
        .frequency_response("zr", &vec![1.0; 100_001])
        .unwrap_err()
        .to_string();
    assert!(linear.contains("limit of 100000"), "{linear}");
    let sweep = plant
        .sine_sweep(
            &Controller::skyhook(100.0),
            &vec![1.0; 10_001],
            &SweepOptions::default(),
        )
        .unwrap_err()
        .to_string();
    assert!(sweep.contains("limit of 10000"), "{sweep}");
}
