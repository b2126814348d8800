//! The paper's time-domain findings (docs/paper-model.md, "What the paper reports"), reproduced on
//! the generated `Quarter7Dof` with the 3 cm raised-cosine bump, passive against skyhook at
//! csky = 5000 Ns/m, for both skyhook variants; and the default variant is the one that reproduces them.
//!
//! Run with `--nocapture` to see the measured table.

use qov_core::model::ParameterSet;
use qov_core::system::state_space::StateSpace;
use qov_core::time::control::{Law, Limits, Passive, SkyhookVariant, Suspension};
use qov_core::time::metrics::{self, Context, Metrics};
use qov_core::time::road::{Bump, Profile, RoadInput};
use qov_core::time::simulate::{Integrator, Options, Recorder, Simulation};
use qov_core::{Model, time::control::Controller};
use qov_models::{Quarter7Dof, builtin};

const SPRUNG: [&str; 6] = ["z1", "z2", "z3", "z4", "zst", "zsp"];

fn model() -> Model {
    let b = builtin("quarter-7dof").unwrap();
    qov_core::load(b.file, b.text).unwrap()
}

fn run<C: Controller>(model: &Model, controller: C, integrator: Integrator) -> Metrics {
    let p = Quarter7Dof::default();
    let system = p.system();
    let values = p.parameter_values();
    let profile = Profile::Bump(Bump::default());
    let road = RoadInput::for_model(model, &values, profile.clone()).unwrap();
    let options = Options {
        dt: 1e-4,
        duration: 5.0,
        integrator,
    };
    let mut sim = Simulation::new(&system, &road, controller, options).unwrap();
    let mut recorder = Recorder::new(&system, sim.steps(), options.dt, 1);
    sim.run(&mut recorder).unwrap();
    let trajectory = recorder.finish();
    let numeric = system.numeric();
    metrics::compute(
        &Context {
            model,
            values: &values,
            numeric: &numeric,
            transient: profile.transient(),
            comfort_dof: None,
        },
        &trajectory,
    )
}

fn skyhook(model: &Model, variant: SkyhookVariant) -> Suspension {
    let values = ParameterSet::defaults(model);
    Suspension::new(
        model,
        values.values(),
        Law::Skyhook {
            gain: 5000.0,
            variant,
        },
        Limits::default(),
    )
    .unwrap()
}

fn pct(new: f64, old: f64) -> f64 {
    100.0 * (new - old) / old.abs()
}

/// Which of the paper's time-domain findings one skyhook run reproduces against passive.
#[derive(Debug, Default)]
struct Findings {
    /// Overshoot falls for every sprung mass's displacement.
    overshoot_falls: bool,
    /// 2 % settling time falls for every sprung mass's displacement.
    settling_falls: bool,
    /// The chassis acceleration peak rises.
    chassis_acceleration_rises: bool,
    /// The tyre displacement follows the road for both suspensions.
    tyre_follows_road: bool,
    /// The suspension deflection stays within +-2.5 cm for both.
    deflection_within_limit: bool,
    /// The maximum suspension deflection falls.
    deflection_max_falls: bool,
}

impl Findings {
    fn all(&self) -> bool {
        self.overshoot_falls
            && self.settling_falls
            && self.chassis_acceleration_rises
            && self.tyre_follows_road
            && self.deflection_within_limit
            && self.deflection_max_falls
    }
}

/// RMS of the bump over the 5 s run: h^2 * 3/8 over the bump's 0.25 s.
fn bump_rms() -> f64 {
    let b = Bump::default();
    (b.height * b.height * 0.375 * b.duration / 5.0).sqrt()
}

fn report(name: &str, passive: &Metrics, active: &Metrics) -> Findings {
    let h = Bump::default().height;
    let mut f = Findings {
        overshoot_falls: true,
        settling_falls: true,
        ..Findings::default()
    };
    println!(
        "\n== {name} skyhook vs passive (quarter-7dof, 3 cm bump, csky = 5000 Ns/m, dt = 1e-4 s) =="
    );
    println!(
        "{:<5} {:>9} {:>9} | {:>9} {:>9} | {:>8} {:>8} {:>7} | {:>8} {:>8} {:>7}",
        "dof",
        "peak pas",
        "peak sky",
        "OS pas",
        "OS sky",
        "Ts pas",
        "Ts sky",
        "Ts %",
        "acc pas",
        "acc sky",
        "acc %"
    );
    for n in SPRUNG {
        let (p, a) = (
            passive.metrics.get(n).unwrap(),
            active.metrics.get(n).unwrap(),
        );
        let (po, ao) = (p.overshoot.unwrap(), a.overshoot.unwrap());
        let (pt, at) = (p.settling_time.unwrap(), a.settling_time.unwrap());
        let (pa, aa) = (p.peak_acceleration.unwrap(), a.peak_acceleration.unwrap());
        println!(
            "{n:<5} {:>8.2}mm {:>7.2}mm | {po:>9.3} {ao:>9.3} | {pt:>7.3}s {at:>7.3}s {:>6.1}% | {pa:>8.3} {aa:>8.3} {:>6.1}%",
            1e3 * p.peak,
            1e3 * a.peak,
            pct(at, pt),
            pct(aa, pa)
        );
        f.overshoot_falls &= ao < po;
        f.settling_falls &= at < pt;
    }
    let (pa, aa) = (
        passive
            .metrics
            .get("zsp")
            .unwrap()
            .peak_acceleration
            .unwrap(),
        active
            .metrics
            .get("zsp")
            .unwrap()
            .peak_acceleration
            .unwrap(),
    );
    f.chassis_acceleration_rises = aa > pa;
    println!(
        "chassis acceleration peak: {pa:.3} -> {aa:.3} m/s^2 ({:+.1}%)",
        pct(aa, pa)
    );
    // "Almost equal to the road profile": the wheel's peak within 15 % of the bump height and the tyre
    // deflection's RMS under a quarter of the road's, for both suspensions.
    f.tyre_follows_road = true;
    for (label, m) in [("passive", passive), (name, active)] {
        let zu = m.metrics.get("zu").unwrap().peak;
        let ratio = m.metrics.get("tyre_deflection").unwrap().rms / bump_rms();
        let td = m.metrics.get("tyre_deflection").unwrap().peak;
        println!(
            "tyre ({label}): zu peak {:.2} mm ({:+.1}% of h), |zu - zr| peak {:.2} mm, rms(zu - zr)/rms(zr) {ratio:.3}",
            1e3 * zu,
            pct(zu, h),
            1e3 * td
        );
        f.tyre_follows_road &= (zu - h).abs() < 0.15 * h && ratio < 0.25;
    }
    let (pd, ad) = (
        passive.suspension_deflection.as_ref().unwrap(),
        active.suspension_deflection.as_ref().unwrap(),
    );
    println!(
        "suspension deflection: passive [{:.2}, {:.2}] mm, {name} [{:.2}, {:.2}] mm: max {:+.1}%, |peak| {:+.1}%",
        1e3 * pd.min,
        1e3 * pd.max,
        1e3 * ad.min,
        1e3 * ad.max,
        pct(ad.max, pd.max),
        pct(ad.peak, pd.peak)
    );
    f.deflection_within_limit = pd.within_limit && ad.within_limit;
    // "Its maximum falls": the largest deflection (extension, zsp - zu > 0) falls, and the largest
    // compression does not grow by more than 0.01 % (measured: the classical variant is off during the
    // first compression, which it leaves unchanged to 0.3 micrometres).
    f.deflection_max_falls = ad.max < pd.max && ad.peak <= pd.peak * (1.0 + 1e-4);
    let c = |m: &Metrics| m.iso2631.as_ref().unwrap().evaluation.a_w;
    println!(
        "seat Wk a_w: {:.4} -> {:.4} m/s^2; max force {:.0} N",
        c(passive),
        c(active),
        active.max_force
    );
    println!(
        "  largest compression: passive {:.4} mm, {name} {:.4} mm",
        1e3 * pd.min,
        1e3 * ad.min
    );
    println!("{f:?}");
    f
}

#[test]
fn the_default_skyhook_variant_reproduces_the_papers_time_domain_findings() {
    let model = model();
    let passive = run(&model, Passive, Integrator::Rk4);
    let paper = report(
        "paper",
        &passive,
        &run(
            &model,
            skyhook(&model, SkyhookVariant::Paper),
            Integrator::Rk4,
        ),
    );
    let classical = report(
        "classical",
        &passive,
        &run(
            &model,
            skyhook(&model, SkyhookVariant::Classical),
            Integrator::Rk4,
        ),
    );
    // Measured, not assumed: the classical variant reproduces every finding, the paper variant does
    // not (its chassis acceleration peak falls and its suspension deflection exceeds 2.5 cm).
    assert!(classical.all(), "classical: {classical:?}");
    assert!(!paper.all(), "paper: {paper:?}");
    assert!(paper.overshoot_falls && paper.settling_falls && paper.tyre_follows_road);
    assert!(!paper.chassis_acceleration_rises && !paper.deflection_within_limit);
    assert_eq!(SkyhookVariant::default(), SkyhookVariant::Classical);
}

#[test]
fn the_findings_hold_with_the_exact_hold_integrator_too() {
    let model = model();
    let passive = run(&model, Passive, Integrator::Zoh);
    let sky = run(
        &model,
        skyhook(&model, SkyhookVariant::default()),
        Integrator::Zoh,
    );
    assert!(report("default (zoh)", &passive, &sky).all());
    // And the two integrators agree on the numbers (the control force is sampled at the same instants).
    let rk4 = run(
        &model,
        skyhook(&model, SkyhookVariant::default()),
        Integrator::Rk4,
    );
    for n in SPRUNG {
        let (a, b) = (sky.metrics.get(n).unwrap(), rk4.metrics.get(n).unwrap());
        assert!(
            (a.peak - b.peak).abs() < 1e-6 * b.peak,
            "{n}: {} vs {}",
            a.peak,
            b.peak
        );
    }
}
