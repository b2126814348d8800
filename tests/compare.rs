//! `qov compare`'s library side: the report's 2/3/7-DOF comparison is the comparison's time domain, and
//! the side-by-side rows are the closed forms of the two-mass quarter car.

use nalgebra::{Complex, Matrix4};
use qov::Plant;
use qov::core::study::compare::{CompareOptions, Comparison, Variant, compare};
use qov::core::study::report::StudyOptions;

/// The comparison of `specs` on the default options.
fn of(specs: &[&str]) -> Comparison {
    let variants: Vec<Variant<qov::models::Builtins>> =
        specs.iter().map(|s| Variant::parse(s).unwrap()).collect();
    compare(&variants, &CompareOptions::default()).unwrap()
}

/// The values of the row `quantity` of section `section`.
fn row(c: &Comparison, section: &str, quantity: &str) -> Vec<Option<f64>> {
    c.section(section)
        .find(|r| r.quantity == quantity)
        .unwrap_or_else(|| panic!("no row `{quantity}` in {section}"))
        .values
        .clone()
}

#[test]
fn the_reports_model_size_comparison_is_the_comparisons_time_domain() {
    let names = ["quarter-2dof", "quarter-3dof", "quarter-7dof"];
    let c = of(&names);
    let ours = c.study();
    // The report of the smallest model (its other sections are quick), comparing the three.
    let plant = Plant::builtin("quarter-2dof").unwrap();
    let report = plant
        .report_study(&StudyOptions { comparison: &names }, &mut |_| {})
        .unwrap();
    // The chassis of all three, and the seat of the two that have one.
    let seats = of(&names[1..]).study();
    for (dof, ours) in [("zsp", &ours), ("zst", &seats)] {
        let theirs = &report.figure(&format!("comparison_{dof}")).unwrap().data;
        let mine = &ours.figure(&format!("time_{dof}")).unwrap().data;
        assert_eq!(theirs.x.len(), mine.x.len());
        for (a, b) in theirs.x.iter().zip(&mine.x) {
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "time {a} vs {b}");
        }
        assert_eq!(theirs.columns.len(), mine.columns.len(), "{dof}");
        for ((name_a, a), (name_b, b)) in theirs.columns.iter().zip(&mine.columns) {
            assert_eq!(name_a, name_b);
            let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 1.0, "{name_a} moves by millimetres");
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-12 * scale, "{name_a}: {x} vs {y}");
            }
        }
    }
}

/// The 2-DOF quarter car's A from its two equations of motion, written by hand.
fn quarter_car_a(ms: f64, mu: f64, ks: f64, cs: f64, kt: f64) -> Matrix4<f64> {
    Matrix4::new(
        0.0,
        1.0,
        0.0,
        0.0,
        -ks / ms,
        -cs / ms,
        ks / ms,
        cs / ms,
        0.0,
        0.0,
        0.0,
        1.0,
        ks / mu,
        cs / mu,
        -(ks + kt) / mu,
        -cs / mu,
    )
}

/// |zs/zr| of the quarter car at `f` Hz: (ms s^2 + cs s + ks) zs = (cs s + ks) zu and
/// (mu s^2 + cs s + ks + kt) zu - (cs s + ks) zs = kt zr.
fn body_transmissibility(ms: f64, mu: f64, ks: f64, cs: f64, kt: f64, f: f64) -> f64 {
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
    let a = s * s * ms + s * cs + ks;
    let b = s * cs + ks;
    let c = s * s * mu + s * cs + ks + kt;
    (b * kt / (a * c - b * b)).norm()
}

#[test]
fn the_rows_of_two_quarter_cars_are_their_closed_forms() {
    let c = of(&["quarter-2dof", "quarter-2dof:--set ksp=40000,csp=2000"]);
    assert_eq!(
        c.labels(),
        ["quarter-2dof", "quarter-2dof ksp=40000,csp=2000"]
    );
    let grid = CompareOptions::default().frequencies_hz;
    for (i, (ks, cs)) in [(20_000.0, 1550.0), (40_000.0, 2000.0)]
        .into_iter()
        .enumerate()
    {
        let plant = &c.variants[i];
        assert_eq!(plant.states, 4);
        let (ms, mu, kt) = (400.754, 40.0, 180_000.0);
        // Modes: the eigenvalues of the hand-written A, lowest frequency first, to 1e-9 relative.
        let mut eig: Vec<Complex<f64>> = quarter_car_a(ms, mu, ks, cs, kt)
            .complex_eigenvalues()
            .iter()
            .copied()
            .filter(|l| l.im > 0.0)
            .collect();
        eig.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        for (j, l) in eig.iter().enumerate() {
            let f = row(&c, "modes", &format!("mode {} frequency", j + 1))[i].unwrap();
            let zeta = row(&c, "modes", &format!("mode {} damping ratio", j + 1))[i].unwrap();
            let (f0, z0) = (l.norm() / (2.0 * std::f64::consts::PI), -l.re / l.norm());
            assert!((f - f0).abs() <= 1e-9 * f0, "mode {j}: {f} vs {f0} Hz");
            assert!(
                (zeta - z0).abs() <= 1e-9 * z0,
                "mode {j}: zeta {zeta} vs {z0}"
            );
        }
        // The body transmissibility's peak: the closed form's largest value on the same grid (1e-9).
        let (at, peak) = grid
            .iter()
            .map(|f| (*f, body_transmissibility(ms, mu, ks, cs, kt, *f)))
            .fold((0.0, 0.0), |m, p| if p.1 > m.1 { p } else { m });
        let got = row(&c, "transmissibility", "zsp peak")[i].unwrap();
        assert!((got - peak).abs() <= 1e-9 * peak, "{got} vs {peak}");
        assert_eq!(
            row(&c, "transmissibility", "zsp peak frequency")[i],
            Some(at)
        );
    }
    // The stiffer, more damped car has the higher body mode and the higher body acceleration peak.
    let f1 = row(&c, "modes", "mode 1 frequency");
    assert!(f1[1] > f1[0]);
    let acc = row(&c, "bump", "zsp peak acceleration");
    assert!(acc[1] > acc[0]);
}

#[test]
fn the_time_domain_and_random_road_rows_are_the_plants_own_numbers() {
    let c = of(&["quarter-3dof", "quarter-7dof"]);
    let options = CompareOptions::default();
    for (i, name) in ["quarter-3dof", "quarter-7dof"].into_iter().enumerate() {
        let plant = Plant::builtin(name).unwrap();
        let run = plant
            .simulate(options.road.clone(), options.controller, options.options)
            .unwrap();
        let zsp = run.metrics().output("zsp").unwrap();
        assert_eq!(row(&c, "bump", "zsp peak")[i], Some(zsp.peak));
        assert_eq!(row(&c, "bump", "zsp rms")[i], Some(zsp.rms));
        let rms = plant.random_road_rms(&options.spectrum).unwrap();
        assert_eq!(row(&c, "random road", "zsp rms")[i], rms.get("zsp"));
    }
    // Outputs are matched by name: the seat `zst` is in both, the passenger's head only in the 7-DOF.
    assert!(c.shared_dofs.contains(&"zst".to_string()));
    assert!(!c.shared_dofs.contains(&"z1".to_string()));
}

#[test]
fn a_wrong_variant_names_the_fix() {
    let err = |spec: &str| {
        Variant::<qov::models::Builtins>::parse(spec)
            .unwrap_err()
            .to_string()
    };
    let e = err("quarter-7dof:--set");
    assert!(
        e.contains("names no assignment") && e.contains("MODEL:--set NAME=VALUE"),
        "{e}"
    );
    let e = err("quarter-7dof:--set nope=1");
    assert!(e.contains("nope"), "{e}");
    let e = err("quarter-7dof:--set ksp=1,,csp=2");
    assert!(e.contains("empty assignment"), "{e}");
    let e = err("quarter-9dof");
    assert!(e.contains("unknown model `quarter-9dof`"), "{e}");
    let e = err("quarter-7dof:missing-parameters.toml");
    assert!(e.contains("missing-parameters.toml"), "{e}");
    // A parameter file variant.
    let dir = std::env::temp_dir().join(format!("qov-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("soft.toml");
    std::fs::write(&file, "[parameters]\nksp = 10000\n").unwrap();
    let v = Variant::<qov::models::Builtins>::parse(&format!("quarter-2dof:{}", file.display()))
        .unwrap();
    assert_eq!(v.plant.parameter("ksp").unwrap(), 10_000.0);
    std::fs::remove_dir_all(&dir).unwrap();
    let none: Vec<Variant<qov::models::Builtins>> = Vec::new();
    let e = compare(&none, &CompareOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least one model"), "{e}");
}
