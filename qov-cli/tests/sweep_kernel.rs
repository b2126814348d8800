//! `qov sweep --kernel`: the batched kernel (eight runs per step) gives the scalar kernel's metrics for
//! every control law and both integrators, its shards merge into the whole study byte for byte, it says
//! which kernel ran, refuses a metric it has no batched form for (while `auto` falls back to the scalar
//! kernel), and bad values are clear errors; in f32 (`--precision f32`, sixteen runs per step) it gives
//! the metrics to 1e-4 of each column's scale, and says so in its header.
//!
//! Tolerance: the two kernels take the same samples and definitions but order the arithmetic
//! differently (one affine step per lane against four derivative evaluations, fused multiply-adds), so
//! they agree to rounding: 1e-9 relative, with an absolute floor of 1e-12 times the column's largest
//! magnitude for values that pass through zero.

mod common;
use common::{fails_with, ok, qov, table};

/// Every metric with a batched form that quarter-7dof has (outputs, accelerations, suspension, comfort,
/// force, tyre loads).
const METRICS: &str = "zsp.peak,zsp.max,zsp.min,zsp.peak_to_peak,zsp.rms,zsp.peak_acceleration,\
zsp.rms_acceleration,head_acceleration.rms,tyre_force.peak,suspension.min,suspension.max,suspension.peak,\
suspension.range,iso2631.a_w,iso2631.crest_factor,iso2631.vdv,max_force,tyre_load.kt.static_load,\
tyre_load.kt.max_dynamic_load,tyre_load.kt.rms_dynamic_load,tyre_load.kt.max_load_ratio,\
tyre_load.kt.rms_load_ratio,tyre_load.kt.min_total_load,tyre_load.kt.lift_off_time";

/// A 3 x 3 study (nine runs: one full batch of eight and one of a single run) with `extra` arguments.
fn study<'a>(kernel: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "sweep",
        "quarter-7dof",
        "--vary",
        "ksp=15000:30000:3",
        "--vary",
        "kt=150000:250000:3",
        "--metric",
        METRICS,
        "--duration",
        "1.5",
        "--dt",
        "1e-3",
        "--kernel",
        kernel,
    ];
    v.extend_from_slice(extra);
    v
}

fn assert_close(batched: &str, scalar: &str, what: &str) {
    assert!(batched.contains("# kernel: batched"), "{what}:\n{batched}");
    assert!(scalar.contains("# kernel: scalar"), "{what}:\n{scalar}");
    assert!(table(batched).1.len() >= 9, "{what}");
    compare(batched, scalar, what, |_, x, y, scale| {
        1e-9 * x.abs().max(y.abs()) + 1e-12 * scale
    });
}

/// The two CSVs have the same header and rows, every entry within `bound(column, x, y, scale)` (scale:
/// the column's largest magnitude in `scalar`), an empty entry in both or neither. Gives the largest
/// difference relative to its column's scale.
fn compare(
    batched: &str,
    scalar: &str,
    what: &str,
    bound: impl Fn(&str, f64, f64, f64) -> f64,
) -> f64 {
    let (h1, r1) = table(batched);
    let (h2, r2) = table(scalar);
    assert_eq!(h1, h2, "{what}");
    assert_eq!(r1.len(), r2.len(), "{what}");
    let mut worst = 0.0f64;
    for c in 0..h1.len() {
        let scale = r2
            .iter()
            .filter_map(|r| r[c].parse::<f64>().ok())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in r1.iter().zip(&r2) {
            let (x, y) = (&a[c], &b[c]);
            if x.is_empty() || y.is_empty() {
                assert_eq!(x, y, "{what}: {} defined in one kernel only", h1[c]);
                continue;
            }
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(
                (x - y).abs() <= bound(&h1[c], x, y, scale),
                "{what}: run {}: {}: batched {x:e}, scalar {y:e} (scale {scale:e})",
                a[0],
                h1[c]
            );
            if scale > 0.0 {
                worst = worst.max((x - y).abs() / scale);
            }
        }
    }
    worst
}

#[test]
fn the_batched_kernel_gives_the_scalar_kernels_metrics_for_every_law_and_integrator() {
    let laws: [&[&str]; 6] = [
        &["--controller", "passive"],
        &["--controller", "skyhook", "--csky", "4000"],
        &[
            "--controller",
            "skyhook",
            "--variant",
            "paper",
            "--semi-active",
        ],
        &["--controller", "groundhook", "--cgnd", "3000"],
        &["--controller", "hybrid", "--alpha", "0.3"],
        &["--controller", "hybrid", "--max-force", "200"],
    ];
    for integrator in ["rk4", "zoh"] {
        for law in laws {
            let mut extra = vec!["--integrator", integrator];
            extra.extend_from_slice(law);
            let what = format!("{integrator} {law:?}");
            let batched = ok(&study("batched", &extra));
            let scalar = ok(&study("scalar", &extra));
            assert_close(&batched, &scalar, &what);
            // `auto` picks the batched kernel for these metrics, to the bit.
            assert_eq!(ok(&study("auto", &extra)), batched, "{what}");
        }
    }
    // The limits matter in these runs: 200 N caps the hybrid force the unlimited law exceeds.
    let capped = ok(&study(
        "batched",
        &["--controller", "hybrid", "--max-force", "200"],
    ));
    let free = ok(&study("batched", &["--controller", "hybrid"]));
    let force = |csv: &str| -> Vec<f64> {
        let (h, rows) = table(csv);
        let c = h.iter().position(|n| n == "max_force").unwrap();
        rows.iter().map(|r| r[c].parse().unwrap()).collect()
    };
    assert!(force(&capped).iter().all(|&f| f <= 200.0), "{capped}");
    assert!(force(&free).iter().any(|&f| f > 200.0), "{free}");
}

/// The sweep `args` on the batched kernel and on the scalar one (`--kernel` appended): their CSVs.
fn on_both_kernels(args: &[&str]) -> (String, String) {
    let run = |kernel| ok(&[args, &["--kernel", kernel]].concat());
    (run("batched"), run("scalar"))
}

/// A quarter car whose tyre has damping: the road velocity enters the dynamics (Bw_rate), the tyre load
/// and the suspension, paths that quarter-7dof (springs only to the road) never takes.
const ROAD_DAMPER: &str = "
model road_damper \"a quarter car whose tyre has damping\"
param ms = 300 kg
param mu = 40 kg
param ks = 20000 N/m
param cs = 1500 N*s/m
param kt = 180000 N/m
param ct = 300 N*s/m
mass body  dof = zs mass = ms
mass wheel dof = zu mass = mu
road zr
spring ks body -- wheel
damper cs body -- wheel
spring kt wheel -- zr
damper ct wheel -- zr
actuator f body -- wheel
role tyre kt
role travel f limit = 25 mm
role comfort body
role suspension f
";

#[test]
fn a_damper_on_the_road_agrees_too() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("road_damper.qov");
    std::fs::write(&file, ROAD_DAMPER).unwrap();
    let file = file.display().to_string();
    for integrator in ["rk4", "zoh"] {
        for law in [
            &["--controller", "passive"][..],
            &["--controller", "skyhook", "--csky", "3000"],
        ] {
            let mut args = vec![
                "sweep",
                file.as_str(),
                "--vary",
                "ct=100:500:3",
                "--vary",
                "ks=15000:25000:3",
                "--metric",
                "zs.peak_acceleration,zs.rms_acceleration,suspension.min,suspension.max,\
tyre_load.kt.rms_dynamic_load,tyre_load.kt.max_dynamic_load,iso2631.a_w,max_force",
                "--road",
                "bump",
                "--duration",
                "1",
                "--dt",
                "1e-3",
                "--integrator",
                integrator,
            ];
            args.extend_from_slice(law);
            let what = format!("road damper, {integrator} {law:?}");
            let (batched, scalar) = on_both_kernels(&args);
            assert_close(&batched, &scalar, &what);
        }
    }
}

#[test]
fn a_sweep_varying_the_gains_agrees_too() {
    // The lanes differ in their controller gains, not only in their matrices. With ten gains per
    // stiffness, each stiffness's runs fill a batch of eight lanes that share their matrices, and the
    // two left over go into a batch of mixed stiffnesses.
    for (law, gains, other) in [
        ("skyhook", "csky=1000:8000:3", "ksp=15000:30000:3"),
        ("hybrid", "csky=1000:8000:3", "alpha=0:1:3"),
        ("skyhook", "csky=1000:8000:10", "ksp=15000:30000:2"),
    ] {
        let (a, b) = on_both_kernels(&[
            "sweep",
            "quarter-7dof",
            "--controller",
            law,
            "--vary",
            gains,
            "--vary",
            other,
            "--metric",
            METRICS,
            "--duration",
            "1",
            "--dt",
            "1e-3",
        ]);
        assert_close(&a, &b, law);
    }
}

#[test]
fn a_sweep_varying_the_geometry_agrees_too() {
    // The half car's controller measures the body at its axles (heave and pitch, a lever arm `a`) and
    // its rear road is the front's delayed by (a + b) / speed: varying `a` and `speed` changes each
    // run's measurements and road, which the batched sweep makes once per parameter set for the runs
    // that differ only in their gain (ten per set here, in a batch of eight and a mixed one).
    let (a, b) = on_both_kernels(&[
        "sweep",
        "half-car",
        "--controller",
        "skyhook",
        "--vary",
        "speed=10:30:3",
        "--vary",
        "a=0.8:1.0:3",
        "--vary",
        "csky=1000:8000:10",
        "--duration",
        "1",
        "--dt",
        "1e-3",
    ]);
    assert!(a.contains("# kernel: batched"), "{a}");
    assert_close(&a, &b, "half-car geometry");
    // The geometry matters: runs 0 and 10 differ only in `a` (0.8 and 0.9 m), and in their metrics.
    let (h, rows) = table(&a);
    assert_eq!(h[..4], ["run", "speed", "a", "csky"]);
    let (r0, r10) = (&rows[0], &rows[10]);
    assert!(r0[1] == r10[1] && r0[2] != r10[2] && r0[3] == r10[3], "{a}");
    assert_ne!(r0[4], r10[4], "{a}");
}

/// Runs `base` as `n` shards into `{prefix}-K.csv`; gives the files and the commands' summaries.
fn shards(base: &[&str], n: usize, prefix: &str) -> (Vec<String>, Vec<String>) {
    (1..=n)
        .map(|k| {
            let file = format!("{prefix}-{k}.csv");
            let shard = format!("{k}/{n}");
            let mut args = base.to_vec();
            args.extend(["--shard", &shard, "--out", &file]);
            let summary = ok(&args);
            (file, summary)
        })
        .unzip()
}

#[test]
fn batched_shards_merge_into_the_whole_study_byte_for_byte() {
    // Shards group the runs into other batches of eight; a run's lanes never mix with its neighbours'.
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    // The second study's shards also split the groups of runs that share their matrices.
    let gains: Vec<&str> = vec![
        "sweep",
        "quarter-7dof",
        "--controller",
        "skyhook",
        "--vary",
        "csky=1000:8000:10",
        "--vary",
        "ksp=15000:30000:2",
        "--duration",
        "0.8",
        "--dt",
        "1e-3",
        "--kernel",
        "batched",
    ];
    for (name, base) in [
        ("grid", study("batched", &["--controller", "skyhook"])),
        ("gains", gains),
    ] {
        let whole = ok(&base);
        let (files, _) = shards(&base, 3, &path(name));
        let mut args = vec!["sweep", "--merge"];
        args.extend(files.iter().map(String::as_str));
        assert_eq!(ok(&args), whole, "{name}");
    }
}

#[test]
fn timing_prints_one_json_line_to_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.csv").display().to_string();
    for kernel in ["batched", "scalar"] {
        let o = qov(&study(kernel, &["--timing", "--out", &out]));
        assert!(o.status.success());
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        let t: serde_json::Value = serde_json::from_str(&err).unwrap();
        assert_eq!(t["runs"], 9);
        assert_eq!(t["steps_per_run"], 1500);
        assert_eq!(t["run_steps"], 9 * 1500);
        assert_eq!(t["kernel"], kernel);
        assert!(t["threads"].as_u64().unwrap() >= 1);
        let (s, rate) = (
            t["seconds"].as_f64().unwrap(),
            t["run_steps_per_second"].as_f64().unwrap(),
        );
        assert!(
            s > 0.0 && (rate * s - 13500.0).abs() <= 1e-6 * 13500.0,
            "{t}"
        );
        let summary = String::from_utf8(o.stdout).unwrap();
        assert!(summary.contains(&format!("{kernel} kernel")), "{summary}");
    }
}

#[test]
fn a_metric_without_a_batched_form_is_refused_by_batched_and_auto_falls_back() {
    for metric in ["zsp.settling_time", "zsp.overshoot", "iso2631.mtvv"] {
        let list = format!("zsp.peak,{metric}");
        let args = |kernel: &'static str| -> Vec<String> {
            [
                "sweep",
                "quarter-7dof",
                "--controller",
                "skyhook",
                "--vary",
                "csky=1000:8000:2",
                "--metric",
                &list,
                "--duration",
                "1",
                "--dt",
                "1e-3",
                "--kernel",
                kernel,
            ]
            .map(String::from)
            .to_vec()
        };
        let a = args("batched");
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let e = fails_with(1, &a);
        assert!(
            e.contains("--kernel batched")
                && e.contains(&format!("`{metric}` has no batched form"))
                && e.contains("scalar kernel"),
            "{e}"
        );
        let a = args("auto");
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let auto = ok(&a);
        assert!(auto.contains("# kernel: scalar"), "{auto}");
        let s = args("scalar");
        let s: Vec<&str> = s.iter().map(String::as_str).collect();
        assert_eq!(auto, ok(&s));
    }
}

#[test]
fn f32_lanes_give_the_f64_metrics_to_their_tolerance() {
    // Every law, both integrators: each metric within 1e-4 of its column's largest magnitude of the
    // scalar kernel's (f32's rounding; `qov-core/tests/batch.rs` measures it), a time within one step.
    for integrator in ["rk4", "zoh"] {
        for law in [
            &["--controller", "passive"][..],
            &["--controller", "skyhook", "--csky", "4000", "--semi-active"],
            &["--controller", "hybrid", "--max-force", "200"],
        ] {
            let mut extra = vec!["--integrator", integrator];
            extra.extend_from_slice(law);
            let what = format!("{integrator} {law:?}");
            let scalar = ok(&study("scalar", &extra));
            extra.extend(["--precision", "f32"]);
            let f32 = ok(&study("batched", &extra));
            assert!(
                f32.contains("# kernel: batched, f32 (16 runs per step)"),
                "{what}:\n{f32}"
            );
            // `auto` picks the batched kernel, in f32.
            assert_eq!(ok(&study("auto", &extra)), f32, "{what}");
            let worst = compare(&f32, &scalar, &what, |column, _, _, scale| {
                if column.ends_with("_time") {
                    1e-3 * (1.0 + 1e-9)
                } else {
                    1e-4 * scale + 1e-12
                }
            });
            // The columns really come from f32 arithmetic.
            assert!(worst > 1e-9, "{what}: {worst}");
        }
    }
}

#[test]
fn f32_shards_merge_into_the_whole_study_and_say_their_precision() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let base = study(
        "batched",
        &["--controller", "skyhook", "--precision", "f32"],
    );
    let whole = ok(&base);
    let (files, summaries) = shards(&base, 2, &path("f32"));
    for summary in summaries {
        assert!(summary.contains("batched kernel in f32"), "{summary}");
    }
    let mut args = vec!["sweep", "--merge"];
    args.extend(files.iter().map(String::as_str));
    assert_eq!(ok(&args), whole);
    // An f64 shard is another study: its header differs, and the merge refuses it.
    let f64_shard = path("f64-2.csv");
    let mut args = study("batched", &["--controller", "skyhook"]);
    args.extend(["--shard", "2/2", "--out", &f64_shard]);
    ok(&args);
    let e = fails_with(1, &["sweep", "--merge", &files[0], &f64_shard]);
    assert!(e.contains("header"), "{e}");
    // The timing line says the precision.
    let out = path("t.csv");
    let mut args = base.clone();
    args.extend(["--timing", "--out", &out]);
    let o = qov(&args);
    assert!(o.status.success());
    let t: serde_json::Value = serde_json::from_slice(&o.stderr).unwrap();
    assert_eq!(t["precision"], "f32");
    assert_eq!(t["kernel"], "batched");
}

#[test]
fn f32_runs_whose_statistics_overflow_f32_get_the_scalar_kernels_numbers() {
    // A 1e17 m bump: the accelerations' squares overflow f32 (not f64), so every run is handed back to
    // the scalar kernel, whose numbers the CSV then has, bit for bit.
    let extra = ["--controller", "skyhook", "--road", "bump:height=1e17"];
    let scalar = ok(&study("scalar", &extra));
    let mut f32 = extra.to_vec();
    f32.extend(["--precision", "f32"]);
    let f32 = ok(&study("batched", &f32));
    assert!(f32.contains("# kernel: batched, f32"), "{f32}");
    let (h1, r1) = table(&f32);
    let (h2, r2) = table(&scalar);
    assert_eq!((h1, r1), (h2, r2));
    // The numbers are finite and large (no inf from f32).
    assert!(!scalar.contains("inf") && scalar.contains("e2"), "{scalar}");
}

#[test]
fn f32_without_the_batched_kernel_is_a_clear_error() {
    let e = fails_with(1, &study("scalar", &["--precision", "f32"]));
    assert!(
        e.contains("--precision f32") && e.contains("scalar kernel runs in f64"),
        "{e}"
    );
    // `auto` with a metric that has no batched form: the precision cannot be had, so it is refused.
    let e = fails_with(
        1,
        &[
            "sweep",
            "quarter-7dof",
            "--vary",
            "ksp=15000:30000:2",
            "--metric",
            "zsp.overshoot",
            "--precision",
            "f32",
        ],
    );
    assert!(
        e.contains("--precision f32") && e.contains("`zsp.overshoot` has no batched form"),
        "{e}"
    );
    let e = fails_with(2, &study("batched", &["--precision", "f16"]));
    assert!(
        e.contains("invalid value 'f16'") && e.contains("f32"),
        "{e}"
    );
    let e = fails_with(2, &["sweep", "--merge", "a.csv", "--precision", "f32"]);
    assert!(e.contains("cannot be used with"), "{e}");
}

#[test]
fn bad_kernel_values_are_clear_errors() {
    let e = fails_with(2, &study("fast", &[]));
    assert!(
        e.contains("invalid value 'fast'") && e.contains("auto") && e.contains("batched"),
        "{e}"
    );
    let e = fails_with(2, &["sweep", "--merge", "a.csv", "--kernel", "scalar"]);
    assert!(e.contains("cannot be used with"), "{e}");
}

#[test]
fn runs_whose_setup_was_cached_before_the_cache_started_over_stay_batched() {
    // 8 200 stiffnesses under each of two gains: the third window of 4 096 runs brings the cache past its
    // 8 192 setups while its runs of the second gain have setups the first window made. They must keep
    // them (before, they went to the scalar kernel): the second half of the study equals its own shard,
    // whose cache starts empty, byte for byte.
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let (whole, half) = (path("whole.csv"), path("half.csv"));
    let base = [
        "sweep",
        "quarter-7dof",
        "--controller",
        "skyhook",
        "--vary",
        "csky=1000:2000:2",
        "--vary",
        "ksp=15000:30000:8200",
        "--duration",
        "0.01",
        "--dt",
        "1e-3",
        "--road",
        "sine:amplitude=0.01,frequency=5",
        "--metric",
        "zsp.rms_acceleration",
    ];
    ok(&[&base[..], &["--out", &whole]].concat());
    ok(&[&base[..], &["--shard", "2/2", "--out", &half]].concat());
    let rows = |file: &str| -> Vec<String> {
        let text = std::fs::read_to_string(file).unwrap();
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(str::to_string)
            .collect()
    };
    let (whole, half) = (rows(&whole), rows(&half));
    assert_eq!(whole.len(), 16_400);
    assert_eq!(half.len(), 8_200);
    assert_eq!(whole[8_200..], half[..]);
}
