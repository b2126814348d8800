//! Wall time of the whole `qov report` (the paper's study on quarter-7dof), the release binary run as a user
//! runs it. Target: under 2 s on the 2-core machine.

use criterion::{Criterion, criterion_group, criterion_main};
use std::process::Command;

fn report(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("report");
    let mut group = c.benchmark_group("report");
    group.sample_size(10);
    group.bench_function("quarter-7dof", |b| {
        b.iter(|| {
            let status = Command::new(env!("CARGO_BIN_EXE_qov"))
                .args(["report", "--out"])
                .arg(&out)
                .output()
                .expect("qov runs");
            assert!(
                status.status.success(),
                "{}",
                String::from_utf8_lossy(&status.stderr)
            );
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion draws them with plotters, whose text needs a font registered with it (qov registers
    // its own only for the report), so plotting would fail here.
    config = Criterion::default().without_plots();
    targets = report
}
criterion_main!(benches);
