#!/usr/bin/env bash
# The cargo-fuzz targets of issue 11, each for a longer while (default 10
# minutes; FUZZ_SECONDS=60 for a shorter run, FUZZ_TARGETS="a b" for some).
# libFuzzer's corpus grows in fuzz/corpus/<target> (only the seed-* files are
# committed); a crash is saved in fuzz/artifacts/<target> and fails the run.
# The last line per target gives its executions; a summary follows.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${FUZZ_SECONDS:-600}"
targets="${FUZZ_TARGETS:-config_builders controller_step closed_loop_step batch_params}"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked \
    || { echo "FATAL: cannot install cargo-fuzz" >&2; exit 1; }

summary=()
status=0
for t in $targets; do
    log="fuzz/artifacts/$t.log"
    mkdir -p fuzz/artifacts "fuzz/corpus/$t"
    # Safe Rust only: no sanitizer (about twice as many executions); overflow
    # checks and debug assertions stay on (cargo-fuzz's default).
    rc=0
    cargo +nightly fuzz run -s none "$t" -- -max_total_time="$seconds" \
        -rss_limit_mb=2048 -print_final_stats=1 >"$log" 2>&1 || rc=$?
    execs="$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -Eo '[0-9]+$' || echo '?')"
    if [[ "$rc" != 0 ]]; then
        tail -n 40 "$log"
        summary+=("$t: CRASH (exit $rc) after $execs executions (see $log and fuzz/artifacts/$t)")
        status=1
    else
        summary+=("$t: $execs executions in $seconds s, no crash")
    fi
done
# The Python side: load_log and the CLI over mutated real logs (needs ../shared/data).
if python3 benches/fuzz_io.py --examples "${FUZZ_IO_EXAMPLES:-2000}"; then
    summary+=("fuzz_io: ${FUZZ_IO_EXAMPLES:-2000} examples per property, no failure")
else
    summary+=("fuzz_io: FAILED (see its output above)")
    status=1
fi
printf '%s\n' "${summary[@]}"
exit "$status"
