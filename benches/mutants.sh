#!/usr/bin/env bash
# Mutation testing of the core (issue 11): cargo-mutants file by file, one
# job at a time (the machine is shared), with the core's tests under nextest.
#
#   bash benches/mutants.sh                      # dob lowpass pid friction compensator rtob fixed scalar
#   FILES="lowpass pid" bash benches/mutants.sh  # some of them
#   FAST=1 bash benches/mutants.sh               # the quicker tests only (a lower bound of the score):
#       unit tests, the oracle tests (mutants_*), golden, free_inertia and fidelity
#       without its 50-second robustness sweep; about half the time per mutant
#
# Results in target/mutants/<file>/mutants.out; the summary counts caught,
# missed, timeouts and unviable mutants per file, and the score
# caught / (caught + missed + timeouts - equivalent), where the equivalent
# mutants are those listed, with a reason each, in benches/mutants_equivalent.txt.
set -euo pipefail
cd "$(dirname "$0")/.."

files="${FILES:-dob lowpass pid friction compensator rtob fixed scalar}"
command -v cargo-mutants >/dev/null || cargo install cargo-mutants --locked \
    || { echo "FATAL: cannot install cargo-mutants" >&2; exit 1; }
command -v cargo-nextest >/dev/null || cargo install cargo-nextest --locked \
    || { echo "FATAL: cannot install cargo-nextest" >&2; exit 1; }

filter=()
if [[ -n "${FAST:-}" ]]; then
    filter=(--lib --test mutants_parts --test mutants_controller --test golden --test free_inertia
        --test fidelity -E 'not test(float_controllers_stay_finite_for_every_finite_or_infinite_input)')
fi
# Built once, then copied into each scratch tree: a mutant rebuilds the core only.
CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}" cargo nextest run -p stribeck-core --no-run >/dev/null
for f in $files; do
    out="target/mutants/$f"
    mkdir -p "$out"
    printf '\n== cargo mutants: crates/stribeck-core/src/%s.rs\n' "$f"
    CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}" cargo mutants -p stribeck-core \
        --file "crates/stribeck-core/src/$f.rs" -j 1 --no-shuffle --copy-target=true \
        --baseline=skip --timeout "${MUTANT_TIMEOUT:-240}" -o "$out" -- "${filter[@]}" || true
done
python3 benches/mutants_summary.py $files
