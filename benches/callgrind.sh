#!/usr/bin/env bash
# Instructions per step, counted by valgrind's callgrind.
#
# Each workload of examples/step_cost.rs runs once with 1 step and once with
# 100001 steps; everything else (start-up, building the configs, the input
# tables) is the same in both runs, so the difference of the two totals over
# 100000 is the cost of one step. Prints a markdown table.
#
# Usage: benches/callgrind.sh            (from anywhere in the workspace)
#        STEPS=1000000 benches/callgrind.sh
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

steps="${STEPS:-100000}"
command -v valgrind >/dev/null || { echo "valgrind is not installed" >&2; exit 1; }

cargo build --quiet --release -p stribeck-benches --example step_cost
bin="$root/target/release/examples/step_cost"

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

# Total instructions (Ir) of `step_cost $1 $2`.
total() {
    local file="$out/callgrind.$1.$2"
    valgrind --tool=callgrind --callgrind-out-file="$file" "$bin" "$1" "$2" \
        >/dev/null 2>"$file.log" || { cat "$file.log" >&2; exit 1; }
    awk '/^(summary|totals):/ { print $2; exit }' "$file"
}

# Instructions per step of workload $1, one decimal.
per_step() {
    local small large
    small="$(total "$1" 1)"
    large="$(total "$1" "$((steps + 1))")"
    awk -v a="$small" -v b="$large" -v n="$steps" 'BEGIN { printf "%.1f", (b - a) / n }'
}

echo "| step | instructions per step |"
echo "|---|---:|"
echo "| controller step, f32 (velocity, dob_rtob) | $(per_step f32) |"
echo "| controller step, f64 (velocity, dob_rtob) | $(per_step f64) |"
echo "| closed-loop control step, 10 substeps, f64 controller (free inertia) | $(per_step loop) |"
echo "| closed-loop control step, 10 substeps, f32 controller (free inertia) | $(per_step loop32) |"
echo
echo "(valgrind $(valgrind --version | sed 's/^valgrind-//'), $(rustc --version | cut -d' ' -f1-2), release profile; difference of totals at 1 and $((steps + 1)) steps over $steps)"
