//! Coefficient expressions and derived parameters: a twin-tyre quarter car against the built-in one with
//! its tyre stiffness doubled, a motion-ratio spring against a plain spring of that value, a derived
//! parameter following its base through `set`, and a generated type against the run-time path.

use qov::core::system::numeric::NumericSystem;
use qov::{Controller, Error, Options, Plant, Road};

const TWIN: &str = include_str!("models/twin-tyre.qov");
const MOTION_RATIO: &str = include_str!("models/motion-ratio.qov");

qov::model!("tests/models/motion-ratio.qov", name = MotionRatio);

/// The largest entry-wise difference of two matrices, relative to the larger one's largest entry.
fn relative_difference(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    let scale = a.amax().max(b.amax()).max(f64::MIN_POSITIVE);
    (a - b).amax() / scale
}

fn short() -> Options {
    Options {
        duration: 2.0,
        ..Options::default()
    }
}

/// The built-in quarter car's text on the run-time engine, so both sides take the same arithmetic path.
fn quarter_2dof() -> Plant {
    Plant::from_text(
        "quarter-2dof.qov",
        qov::builtin("quarter-2dof").unwrap().text,
    )
    .unwrap()
}

#[test]
fn twin_tyres_equal_the_quarter_car_with_its_tyre_stiffness_doubled() {
    let twin = Plant::from_text("twin-tyre.qov", TWIN).unwrap();
    let kt = twin.parameter("kt").unwrap();
    let single = quarter_2dof().set("kt", 2.0 * kt).unwrap();
    let (a, b) = (twin.numeric(), single.numeric());
    for (name, x, y) in [
        ("A", &a.a, &b.a),
        ("Bw", &a.bw, &b.bw),
        ("C", &a.c, &b.c),
        ("Dw", &a.dw, &b.dw),
    ] {
        let d = relative_difference(x, y);
        assert!(d <= 1e-12, "{name} differs by {d:e}");
    }
    // The symbolic A shows the expression: the wheel's row has -(ksp + 2*kt)/mu.
    let row = twin.symbolic().a.get(3, 2).to_text();
    assert_eq!(row, "-(ksp + 2*kt)/mu");
    // A bump, passive: every output's trajectory agrees to 1e-12 of its peak.
    let x = twin
        .simulate(Road::bump(), Controller::passive(), short())
        .unwrap();
    let y = single
        .simulate(Road::bump(), Controller::passive(), short())
        .unwrap();
    for name in ["zsp", "zu", "tyre_force", "chassis_acceleration"] {
        let p = x.trajectory().output_by_name(name).unwrap();
        let q = y.trajectory().output_by_name(name).unwrap();
        assert_eq!(p.len(), q.len());
        let peak = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak > 0.0, "{name} does not move");
        let worst = p
            .iter()
            .zip(&q)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
        assert!(worst <= 1e-12 * peak, "{name}: {worst:e} of {peak:e}");
    }
}

/// The motion-ratio model with its expressions written out as plain parameters of the same values.
fn plain_motion_ratio(ku: f64, cu: f64, mr: f64, kt: f64) -> String {
    format!(
        "model plain\nparam ms = 400 kg\nparam mu = 40 kg\nparam ks = {} N/m\nparam cs = {} N*s/m\n\
         param k2 = {} N/m\nmass chassis dof = zs mass = ms\nmass wheel dof = zu mass = mu\nroad zr\n\
         spring ks chassis -- wheel\ndamper cs chassis -- wheel\nspring tyres = k2 wheel -- zr\n\
         actuator fd chassis -- wheel\noutput tyre_force = force(tyres)\n\
         output deflection = deflection(chassis, wheel)\n",
        ku * mr * mr,
        cu * mr * mr,
        2.0 * kt
    )
}

#[test]
fn a_motion_ratio_spring_equals_a_plain_spring_of_its_value() {
    let ratio = Plant::from_text("motion-ratio.qov", MOTION_RATIO).unwrap();
    let plain = Plant::from_text(
        "plain.qov",
        &plain_motion_ratio(28125.0, 1000.0, 0.8, 90000.0),
    )
    .unwrap();
    let d = relative_difference(&ratio.numeric().a, &plain.numeric().a);
    assert!(d <= 1e-12, "A differs by {d:e}");
    // The wheel rate ku*mr^2 = 28125 * 0.64 = 18000 N/m, the derived parameter's value.
    let ks = ratio.parameters().derived(ratio.model(), "ks").unwrap();
    assert!((ks - 18000.0).abs() <= 1e-9, "{ks}");
    assert_eq!(
        ratio.symbolic().a.get(1, 0).to_text(),
        "-ku*mr^2/ms",
        "the symbolic A writes the derived parameter out"
    );
}

#[test]
fn a_derived_parameter_follows_a_set_of_its_base() {
    let ratio = Plant::from_text("motion-ratio.qov", MOTION_RATIO)
        .unwrap()
        .assign("mr=0.5")
        .unwrap()
        .set("kt", 100_000.0)
        .unwrap();
    let plain = Plant::from_text(
        "plain.qov",
        &plain_motion_ratio(28125.0, 1000.0, 0.5, 100_000.0),
    )
    .unwrap();
    let d = relative_difference(&ratio.numeric().a, &plain.numeric().a);
    assert!(d <= 1e-12, "A differs by {d:e}");
    // -ks/ms with ks = 28125 * 0.25 = 7031.25 N/m.
    let a10 = ratio.numeric().a[(1, 0)];
    assert!((a10 - -7031.25 / 400.0).abs() <= 1e-12, "{a10}");
    let ks = ratio.parameters().derived(ratio.model(), "ks").unwrap();
    assert_eq!(ks, 7031.25);
}

#[test]
fn a_derived_parameter_cannot_be_set_by_name() {
    let plant = Plant::from_text("motion-ratio.qov", MOTION_RATIO).unwrap();
    let e = plant.clone().set("ks", 1.0).unwrap_err();
    assert!(matches!(e, Error::Parameter(_)), "{e:?}");
    assert_eq!(
        e.to_string(),
        "parameter `ks` is derived from ku, mr (`ks = ku * mr^2`); set ku or mr instead"
    );
    let e = plant.assign("ks=1").unwrap_err();
    assert!(e.to_string().contains("set ku or mr instead"), "{e}");
}

#[test]
fn a_set_that_makes_a_coefficient_invalid_is_refused() {
    let text = "param m = 10 kg\nparam k0 = 1000 N/m\nparam k1 = 400 N/m\nmass a dof = z mass = m\n\
                spring k = k0 - k1 a -- ground\n";
    let plant = Plant::from_text("difference.qov", text).unwrap();
    let e = plant.clone().set("k1", 1000.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "with `k1` = 1000, the spring coefficient `k0 - k1` is 0; it is a stiffness, must be positive"
    );
    // The refused value is not kept.
    let ok = plant.set("k1", 600.0).unwrap();
    assert_eq!(ok.numeric().a[(1, 0)], -400.0 / 10.0);
}

#[test]
fn the_generated_type_agrees_with_the_run_time_path() {
    let runtime = Plant::from_text("motion-ratio.qov", MOTION_RATIO).unwrap();
    let numeric = NumericSystem::new(runtime.symbolic(), runtime.parameters());
    let generated = MotionRatio::default().system();
    assert_eq!(
        MotionRatio::PARAMETER_NAMES,
        ["ms", "mu", "ku", "cu", "mr", "kt"]
    );
    let x = [0.013, -0.21, -0.004, 0.37];
    let (u, w) = ([35.0], [0.02]);
    let dx = generated.derivative(&x, &u, &w);
    let xv = nalgebra::DVector::from_row_slice(&x);
    let expected = &numeric.a * xv
        + &numeric.bu * nalgebra::DVector::from_row_slice(&u)
        + &numeric.bw * nalgebra::DVector::from_row_slice(&w);
    for i in 0..4 {
        let scale = expected.amax();
        assert!(
            (dx[i] - expected[i]).abs() <= 1e-9 * scale,
            "dx[{i}] = {} vs {}",
            dx[i],
            expected[i]
        );
    }
    // With a base parameter changed, the generated type's derived coefficients follow it too.
    let mut p = MotionRatio::default();
    p.set("mr", 0.5).unwrap();
    let changed = runtime.set("mr", 0.5).unwrap();
    let a = changed.numeric().a;
    let dx = p.system().derivative(&[1.0, 0.0, 0.0, 0.0], &[0.0], &[0.0]);
    assert!(
        (dx[1] - a[(1, 0)]).abs() <= 1e-9 * a[(1, 0)].abs(),
        "{} vs {}",
        dx[1],
        a[(1, 0)]
    );
}

/// A quarter car declared by attributes, its tyre spring an expression.
#[derive(Debug, Clone, Copy, PartialEq, qov::Model)]
#[qov(mass body dof = zs mass = ms)]
#[qov(mass wheel dof = zu mass = mu)]
#[qov(road zr)]
#[qov(spring ks = k/mr^2 body -- wheel)]
#[qov(spring tyres = 2*kt wheel -- zr)]
struct DerivedQuarter {
    /// body mass
    #[qov(400 kg)]
    ms: f64,
    /// wheel mass
    #[qov(40 kg)]
    mu: f64,
    /// spring rate at the unit
    #[qov(12800 N/m)]
    k: f64,
    /// motion ratio
    #[qov(0.8 1)]
    mr: f64,
    /// stiffness of one tyre
    #[qov(90000 N/m)]
    kt: f64,
}

#[test]
fn a_derived_model_type_takes_expressions() {
    // k/mr^2 = 12800/0.64 = 20000 N/m; the wheel row: -(20000 + 180000)/40.
    let dx = DerivedQuarter::default()
        .system()
        .derivative(&[0.0, 0.0, 0.01, 0.0], &[], &[0.0]);
    assert!(
        (dx[3] - -(20_000.0 + 180_000.0) * 0.01 / 40.0).abs() <= 1e-9,
        "{}",
        dx[3]
    );
    assert!(
        (dx[1] - 20_000.0 * 0.01 / 400.0).abs() <= 1e-12,
        "{}",
        dx[1]
    );
}

#[test]
fn exports_write_the_expressions_out() {
    use qov::ExportFormat;
    let plant = Plant::from_text("motion-ratio.qov", MOTION_RATIO).unwrap();
    let export = |f| plant.export(f).unwrap();
    // Modelica: each component's coefficient is the expression over the declared parameters.
    let modelica = export(ExportFormat::Modelica);
    assert!(
        modelica.contains("Spring spring_ks(c = ku*mr^2, s_rel0 = 0)"),
        "{modelica}"
    );
    assert!(
        modelica.contains("Damper damper_cs(d = cu*mr^2)"),
        "{modelica}"
    );
    assert!(
        modelica.contains("Spring spring_tyres(c = 2*kt, s_rel0 = 0)"),
        "{modelica}"
    );
    assert!(
        !modelica.contains("parameter SI.TranslationalSpringConstant ks"),
        "{modelica}"
    );
    // LaTeX: the derived parameter by name in Newton's equations, written out in the matrices.
    let latex = export(ExportFormat::Latex);
    assert!(
        latex.contains(r"-k_{s}(z_{s} - z_{u}) - \left(c_{u} m_{r}^{2}\right)"),
        "{latex}"
    );
    assert!(
        latex.contains(r"-\frac{2 k_{t} + k_{u} m_{r}^{2}}{m_{u}}"),
        "{latex}"
    );
    // JSON, Octave and Python: the numeric matrices at the base values, which list no derived parameter.
    let json: serde_json::Value = serde_json::from_str(&export(ExportFormat::Json)).unwrap();
    let params = json["parameters"].as_object().unwrap();
    assert_eq!(params.len(), 6);
    assert!(!params.contains_key("ks"));
    let a = &json["A"];
    let a10 = a[1][0].as_f64().unwrap();
    assert!((a10 - -28125.0 * 0.64 / 400.0).abs() <= 1e-12, "{a10}");
    for f in [ExportFormat::Octave, ExportFormat::Python] {
        let text = export(f);
        assert!(text.contains("-45"), "A(2,1) = -18000/400 = -45 in\n{text}");
    }
}

/// Passive sweeps of the motion ratio: each row is what `simulate` gives with the ratio set, and a
/// derived parameter is not a varied name.
#[test]
fn a_sweep_of_a_base_parameter_reaches_the_expressions() {
    use qov::core::study::sweep::{Kernel, SweepStudy};
    let plant = Plant::from_text("motion-ratio.qov", MOTION_RATIO).unwrap();
    let options = Options {
        dt: 1e-3,
        duration: 1.0,
        ..Options::default()
    };
    let study = SweepStudy {
        vary: vec!["mr=0.5:0.9:3".into()],
        options,
        metrics: vec!["zs.peak".into(), "max_force".into()],
        kernel: Kernel::Scalar,
        ..SweepStudy::default()
    };
    let rows = plant.sweep(&study).unwrap();
    assert_eq!(rows.len(), 3);
    for row in rows.iter() {
        let run = plant
            .clone()
            .set("mr", row.values[0])
            .unwrap()
            .simulate(Road::bump(), Controller::passive(), options)
            .unwrap();
        let zs = run.metrics().output("zs").unwrap().peak;
        assert_eq!(row.metrics[0], Some(zs));
    }
    let mut derived = study.clone();
    derived.vary = vec!["ks=1000:2000:2".into()];
    let e = plant.sweep(&derived).unwrap_err();
    assert!(e.to_string().contains("set ku or mr instead"), "{e}");
}
