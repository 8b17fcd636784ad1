#!/usr/bin/env bash
# Instructions per step, counted by valgrind's callgrind (repeatable on noisy
# machines, unlike wall time), for the README table.
#
# Each workload of examples/step_cost.rs makes CALLS measured calls through an
# #[inline(never)] wrapper; the cost of a step is the INCLUSIVE cost
# (callgrind_annotate --inclusive=yes) of the function doing the work, over the
# number of steps it made, so the harness around it (input selection, the
# loop, black_box, start-up, building configs) is not counted:
#
#   controller step     stribeck_core::...::ControllerConfig<T>::step, velocity
#                       loop a PI (Kd = 0, as the benches' controller has it)
#   ... full PID        the same with a filtered derivative (Kd > 0)
#   block of 1024       the block wrapper (ControllerConfig::block inlined into
#                       it: the loop over the block and the output stores count)
#   closed-loop step    the ClosedLoopConfig::step wrapper (plant with 10
#                       substeps, sensor, SI <-> controller-unit conversions,
#                       controller in torque mode)
#
# When the optimiser inlines ControllerConfig<T>::step into its wrapper, the
# wrapper is measured instead (marked *): it then holds the step and nothing else
# but the call's prologue and epilogue.
#
# (The x86-64 counts used to be turned into a Cortex-M4F cycle estimate here;
# benches/cortex-m.sh now counts the Thumb-2 instructions exactly.)
#
# Usage: benches/callgrind.sh            (from anywhere in the workspace)
#        CALLS=1024000 benches/callgrind.sh
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

calls="${CALLS:-102400}"
if (( calls <= 0 || calls % 1024 != 0 )); then
    echo "CALLS=$calls must be a positive multiple of 1024" >&2
    exit 1
fi
for tool in valgrind callgrind_annotate; do
    command -v "$tool" >/dev/null || { echo "$tool is not installed" >&2; exit 1; }
done

cargo build --quiet --release -p stribeck-benches --example step_cost
bin="$root/target/release/examples/step_cost"

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

# Profile of `step_cost $1 $2 $calls`, annotated with inclusive costs.
profile() {
    local file="$out/callgrind.$1.$2"
    if [[ ! -f "$file.txt" ]]; then
        valgrind --tool=callgrind --callgrind-out-file="$file" "$bin" "$1" "$2" "$calls" \
            >/dev/null 2>"$file.log" || { cat "$file.log" >&2; exit 1; }
        callgrind_annotate --inclusive=yes --threshold=100 "$file" >"$file.txt"
    fi
    echo "$file.txt"
}

# Inclusive instructions of function $3 in workload $1 $2 (empty if not listed).
inclusive() {
    awk -v f=":$3 [" 'index($0, f) { gsub(",", "", $1); print $1; exit }' "$(profile "$1" "$2")"
}

# Instructions per step: inclusive cost of function $3 in workload $1 $2 over
# the calls; with a 4th argument, that wrapper (marked *) if $3 was inlined.
per_step() {
    local ir mark=""
    ir="$(inclusive "$1" "$2" "$3")"
    if [[ -z "$ir" && $# -eq 4 ]]; then
        ir="$(inclusive "$1" "$2" "$4")"
        mark="*"
    fi
    [[ -n "$ir" ]] || { echo "${4:-$3} is not in the $1 $2 profile" >&2; exit 1; }
    awk -v ir="$ir" -v n="$calls" -v m="$mark" 'BEGIN { printf "%.1f%s", ir / n, m }'
}

step_fn='stribeck_core::controller::ControllerConfig<T>::step'
declare -A step pid block loop loop_ctl demand lugre adapt
for t in f32 f64 q24; do
    demand[$t]="$(per_step demand "$t" "$step_fn" "step_cost::step_$t")"
    lugre[$t]="$(per_step lugre "$t" "$step_fn" "step_cost::step_$t")"
    adapt[$t]="$(per_step adapt "$t" "$step_fn" "step_cost::step_$t")"
    step[$t]="$(per_step step "$t" "$step_fn" "step_cost::step_$t")"
    pid[$t]="$(per_step pid "$t" "$step_fn" "step_cost::step_$t")"
    block[$t]="$(per_step block "$t" "step_cost::block_$t")"
    loop[$t]="$(per_step loop "$t" "step_cost::loop_step_$t")"
    loop_ctl[$t]="$(per_step loop "$t" "$step_fn" "step_cost::loop_step_$t")"
done

echo "Instructions per step on x86-64 (callgrind, inclusive cost of the step; fewer is better):"
echo
echo "| workload | f32 | f64 | Q7.24 |"
echo "|---|---:|---:|---:|"
echo "| controller step: DOB + RTOB + PI + compensation (velocity, dob_rtob) | ${step[f32]} | ${step[f64]} | ${step[q24]} |"
echo "| the same with a filtered derivative (a full PID) | ${pid[f32]} | ${pid[f64]} | ${pid[q24]} |"
echo "| the same, per step of a block of 1024 (\`ControllerConfig::block\`) | ${block[f32]} | ${block[f64]} | ${block[q24]} |"
echo "| closed-loop control step: plant (10 substeps), sensor, controller (torque mode, dob_rtob) | ${loop[f32]} | ${loop[f64]} | ${loop[q24]} |"
echo "| of which \`ControllerConfig::step\` | ${loop_ctl[f32]} | ${loop_ctl[f64]} | ${loop_ctl[q24]} |"
echo "| low speed: model compensation, Stribeck model, \"demand\" rule (velocity PI) | ${demand[f32]} | ${demand[f64]} | ${demand[q24]} |"
echo "| low speed: LuGre observer compensation, \"demand\" rule | ${lugre[f32]} | ${lugre[f64]} | ${lugre[q24]} |"
echo "| low speed: \"demand\" with online adaptation of Tc and B | ${adapt[f32]} | ${adapt[f64]} | ${adapt[q24]} |"
echo
echo "(valgrind $(valgrind --version | sed 's/^valgrind-//'), $(rustc --version | cut -d' ' -f1-2), release profile, $calls calls each;"
echo "* = the wrapper that holds the inlined function; targets: f32 <= 150, Q7.24 <= 200)"
echo
echo "On Cortex-M the counts are exact, on each instruction set: bash benches/cortex-m.sh"
