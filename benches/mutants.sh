#!/usr/bin/env bash
# Mutation testing of the core (issue 11): cargo-mutants file by file, one
# job at a time (the machine is shared), with the core's tests under nextest.
#
#   bash benches/mutants.sh                      # dob lowpass pid friction controller rtob fixed scalar blocks lanes
#   FILES="lowpass pid" bash benches/mutants.sh  # some of them
#   FAST=1 bash benches/mutants.sh               # the first pass only: a lower bound of the score
#   RECHECK=1 FILES=fixed bash benches/mutants.sh # after edits: only what has no outcome yet
#
# Two passes per file. The first builds every mutant unoptimised (profile
# `mutants`, about 3.5 s a rebuild) and runs the whole suite but its slow
# parts (the input sweep, 12 s unoptimised, and the LuGre plant's, 7 s). The survivors of the first pass then meet the whole
# suite built at opt-level 1 (profile `mutants-full`), where that sweep takes
# under 3 s. A mutant counts as caught if either pass fails a test, which is
# what the whole suite would do to it.
#
# RECHECK=1 keeps the recorded outcomes of each mutant whose mutation and
# neighbourhood are unchanged (benches/mutants_summary.py matches them) and
# runs the two passes on the rest: the survivors, and the mutants of lines
# edited since.
#
# Results in target/mutants/<file>/{quick,full,recheck}/mutants.out; the summary counts
# caught, missed, timeouts and unviable mutants per file, and the score
# caught / (caught + missed + timeouts - equivalent), where the equivalent
# mutants are those listed, with a reason each, in benches/mutants_equivalent.txt.
set -euo pipefail
cd "$(dirname "$0")/.."

files="${FILES:-dob lowpass pid friction controller rtob fixed scalar blocks lanes}"
command -v cargo-mutants >/dev/null || cargo install cargo-mutants --locked \
    || { echo "FATAL: cannot install cargo-mutants" >&2; exit 1; }
command -v cargo-nextest >/dev/null || cargo install cargo-nextest --locked \
    || { echo "FATAL: cannot install cargo-nextest" >&2; exit 1; }

# One build directory for every mutant (jobs run one at a time), so each
# mutant recompiles the core incrementally instead of copying target/.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target/mutants-build}"
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}"
common=(-p stribeck-core -j 1 --no-shuffle --copy-target=false --baseline=skip
    --timeout "${MUTANT_TIMEOUT:-120}")
slow='test(float_controllers_stay_finite_for_every_finite_or_infinite_input) | binary(lugre)'
for f in $files; do
    out="target/mutants/$f"
    if [[ -n "${RECHECK:-}" ]]; then
        rm -rf "$out/recheck-quick" "$out/recheck"
        python3 benches/mutants_summary.py --seed "$out/recheck-quick" "$f"
        printf '\n== cargo mutants, recheck: crates/stribeck-core/src/%s.rs\n' "$f"
        cargo mutants "${common[@]}" --file "crates/stribeck-core/src/$f.rs" --profile mutants \
            --iterate -o "$out/recheck-quick" -- -E "not ($slow)" || true
        mkdir -p "$out/recheck" && cp -r "$out/recheck-quick/mutants.out" "$out/recheck/"
        python3 benches/mutants_summary.py --seed "$out/recheck" "$f"
        cargo mutants "${common[@]}" --file "crates/stribeck-core/src/$f.rs" --profile mutants-full \
            --iterate -o "$out/recheck" || true
        continue
    fi
    rm -rf "$out" && mkdir -p "$out/quick" "$out/full"
    printf '\n== cargo mutants: crates/stribeck-core/src/%s.rs\n' "$f"
    cargo mutants "${common[@]}" --file "crates/stribeck-core/src/$f.rs" --profile mutants \
        -o "$out/quick" -- -E "not ($slow)" || true
    [[ -n "${FAST:-}" ]] && continue
    # --iterate skips what the first pass caught or found unviable.
    cp -r "$out/quick/mutants.out" "$out/full/"
    cargo mutants "${common[@]}" --file "crates/stribeck-core/src/$f.rs" --profile mutants-full \
        --iterate -o "$out/full" || true
done
python3 benches/mutants_summary.py $files
