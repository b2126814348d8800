#!/usr/bin/env bash
# Instructions the batched sweep kernel retires per 8-lane step (callgrind, one pass of
# examples/sweep_kernel.rs): a count that does not move with this machine's noisy neighbours, unlike its
# time. `PRECISION=f32` counts the f32 kernel's 16-lane steps instead. Needs valgrind
# (`apt-get install valgrind`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release --example sweep_kernel >&2
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
printed="$(PASSES=1 valgrind --tool=callgrind --callgrind-out-file="$out" target/release/examples/sweep_kernel)"
echo "$printed" >&2
# The example says how many batch steps one pass takes, and of how many lanes.
steps="$(sed -n 's/^batch-steps per pass: //p' <<<"$printed")"
lanes="$(sed -n 's/.*batches of \([0-9]*\)).*/\1/p' <<<"$printed")"
callgrind_annotate --inclusive=yes "$out" 2>/dev/null | grep -m1 'batch::Plan::simulate' | awk -v steps="$steps" -v lanes="$lanes" '{
    gsub(",", "", $1);
    printf "Plan::simulate: %d instructions = %.0f per %d-lane step (%.0f per run-step)\n", $1, $1 / steps, lanes, $1 / (lanes * steps)
}'
