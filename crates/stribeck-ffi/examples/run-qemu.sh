#!/usr/bin/env bash
# The C example (examples/golden.c) on a Cortex-M4F: cross-compiled with
# arm-none-eabi-gcc against the thumbv7em-none-eabihf staticlib of this crate
# and run under QEMU (mps2-an386, semihosting: the golden files are read from
# the host, the report goes to stdout), over every golden folder.
#
# Usage: crates/stribeck-ffi/examples/run-qemu.sh [golden folder...]
#        (default: the three folders of crates/stribeck-core/tests/golden)
# Needs the rustup target thumbv7em-none-eabihf, arm-none-eabi-gcc with
# newlib's semihosting library (Debian: gcc-arm-none-eabi
# libnewlib-arm-none-eabi) and qemu-system-arm; .ci/run installs them.
#
# The verdict is the report, not only the exit status: every folder must
# print its "bit-exact" line and nothing may print FAILED or a mismatch, so a
# firmware that stops early or faults fails too.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
cd "$root"

for tool in arm-none-eabi-gcc qemu-system-arm; do
    command -v "$tool" >/dev/null || { echo "FATAL: $tool is not installed" >&2; exit 1; }
done
lib=/usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard/librdimon.a
[[ -e "$lib" ]] || { echo "FATAL: $lib is missing (apt-get install libnewlib-arm-none-eabi)" >&2; exit 1; }

golden=crates/stribeck-core/tests/golden
if (($# == 0)); then
    set -- "$golden" "$golden/low_speed_demand" "$golden/low_speed_lugre"
fi

target=thumbv7em-none-eabihf
cargo build --quiet -p stribeck-ffi --profile nostd --target "$target"
out="target/c-abi-$target"
mkdir -p "$out"
ffi=crates/stribeck-ffi
# -ffp-contract=off: no fused multiply-add in C either (the golden inputs are
# converted to f32 and Q7.24 in C, as the host build does).
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
    -O2 -std=c11 -Wall -Wextra -Werror -ffp-contract=off --specs=rdimon.specs \
    -I "$ffi/include" "$ffi/examples/golden.c" "$ffi/examples/qemu/vectors.c" \
    "target/$target/nostd/libstribeck_ffi.a" -lm \
    -Wl,--gc-sections,-u,vectors,--section-start=.vectors=0,-z,noexecstack \
    -o "$out/golden.elf"

args="arg=golden"
for dir in "$@"; do
    [[ "$dir" != *,* ]] || { echo "FATAL: a folder name with a comma cannot pass to QEMU: $dir" >&2; exit 1; }
    args+=",arg=$dir"
done
status=0
report="$(timeout 600 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
    -serial none -semihosting-config "enable=on,target=native,$args" -kernel "$out/golden.elf")" \
    || status=$?
printf '%s\n' "$report"
passed="$(grep -c 'bit-exact' <<<"$report" || true)"
if ((status != 0)) || ((passed != $#)) || grep -qE 'FAILED|got [0-9a-f]+, golden|refused|cannot' <<<"$report"; then
    echo "FATAL: the C example on the Cortex-M4F (QEMU mps2-an386) failed: exit $status, $passed of $# folders bit-exact" >&2
    exit 1
fi
echo "C ABI on the Cortex-M4F (QEMU mps2-an386): $passed golden folders bit-exact"
