#!/usr/bin/env bash
# Instructions the batched sweep kernel retires per 8-lane step (callgrind, one pass of
# examples/sweep_kernel.rs): a count that does not move with this machine's noisy neighbours, unlike its
# time. Needs valgrind (`apt-get install valgrind`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release --example sweep_kernel >&2
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
printed="$(PASSES=1 valgrind --tool=callgrind --callgrind-out-file="$out" target/release/examples/sweep_kernel)"
echo "$printed" >&2
# The example says how many 8-lane steps one pass takes.
steps="$(sed -n 's/^batch-steps per pass: //p' <<<"$printed")"
callgrind_annotate --inclusive=yes "$out" 2>/dev/null | grep -m1 'batch::Plan::simulate' | awk -v steps="$steps" '{
    gsub(",", "", $1);
    printf "Plan::simulate: %d instructions = %.0f per 8-lane step (%.0f per run-step)\n", $1, $1 / steps, $1 / (8 * steps)
}'
