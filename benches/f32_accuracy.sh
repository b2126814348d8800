#!/usr/bin/env bash
# How far `qov sweep --precision f32` is from f64: the same studies in both, and per metric the largest
# difference relative to the metric's largest magnitude over the runs (the tests' measure) and relative
# to the value itself. Studies: quarter-7dof skyhook, 100 x 100 csky x ksp, 1 s at dt 1e-4 over the bump
# (10 000 steps a run); and 4 x 4 over 100 s at dt 1e-4 (1e6 steps a run) on the bump and on an ISO 8608
# road. Needs python3 (standard library only).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release --quiet --bin qov </dev/null
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
metrics="zsp.peak_acceleration,zsp.rms_acceleration,suspension.min,suspension.max,tyre_load.kt.rms_dynamic_load,iso2631.a_w,iso2631.vdv,max_force,zsp.rms"
study() {
    local name="$1"
    shift
    target/release/qov sweep quarter-7dof --controller skyhook --metric "$metrics" "$@" --out "$dir/$name-f64.csv" >/dev/null
    target/release/qov sweep quarter-7dof --controller skyhook --metric "$metrics" "$@" --precision f32 --out "$dir/$name-f32.csv" >/dev/null
    python3 - "$dir/$name-f64.csv" "$dir/$name-f32.csv" "$name" <<'PY'
import csv, sys
def read(path):
    rows = list(csv.reader(l for l in open(path) if not l.startswith("#")))
    return rows[0], rows[1:]
head, f64 = read(sys.argv[1])
_, f32 = read(sys.argv[2])
first = head.index("csky") + 1 if "csky" in head else 1
first = max(first, head.index("ksp") + 1 if "ksp" in head else 1)
print(f"{sys.argv[3]} ({len(f64)} runs): largest |f32 - f64| relative to the metric's scale (to the value)")
for c in range(first, len(head)):
    pairs = [(float(a[c]), float(b[c])) for a, b in zip(f64, f32) if a[c] and b[c]]
    scale = max(abs(x) for x, _ in pairs)
    to_scale = max(abs(x - y) for x, y in pairs) / scale if scale else 0.0
    to_value = max(abs(x - y) / abs(x) for x, y in pairs if x)
    print(f"  {head[c]:32s} {to_scale:.2e} ({to_value:.2e})")
PY
}
study "1 s at dt 1e-4, bump, 100 x 100" --vary csky=1000:8000:100 --vary ksp=15000:30000:100 --duration 1 --dt 1e-4
study "100 s at dt 1e-4, bump, 4 x 4" --vary csky=1000:8000:4 --vary ksp=15000:30000:4 --duration 100 --dt 1e-4
study "100 s at dt 1e-4, ISO 8608 road, 4 x 4" --vary csky=1000:8000:4 --vary ksp=15000:30000:4 --duration 100 --dt 1e-4 --road iso8608
