#!/usr/bin/env bash
# Instructions per FlightController::step, Rust against the hand-written C reference
# (benches/reference_step.c). The figures go to docs/results.md, section
# quad-control-step-instructions (benches/results.py), and are printed as they come:
#
#   x86-64: callgrind on the release build (opt-level 3) and on the C at gcc -O2 and -O3;
#   ARMv7 Thumb-2 (the C ABI's ARM target, .ci/ffi.sh): the release and `firmware` (the
#   drone's: quad-control at opt-level 2, the estimators at z, fat LTO) builds and the C at
#   -O2, -O3 and -Os, run under qemu-arm with one instruction per translation block and the
#   executed blocks logged (`-singlestep -d exec,nochain`): one log line per instruction.
#
# Each count is (run of 2N steps - run of N steps) / N, so start-up and the take-off before the
# counted steps cancel. Needs valgrind, gcc, and for ARM the packages .ci/ffi.sh installs
# (Debian's rustc with the armv7 std, gcc-arm-linux-gnueabihf, qemu-user); ARM=0 skips them.
# Run from anywhere: bash quad-control/benches/count_instructions.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
T=${CARGO_TARGET_DIR:-$PWD/target}
W=$T/count-instructions
mkdir -p "$W"
ESTIMATORS=(high_pass complementary kalman driver_kalman)
ROWS=()
row() { # target, what, instructions per step
    echo "$1, $2: $3"
    ROWS+=("| $1 | $2 | $3 |")
}
write_results() {
    {
        echo "Instructions per step in flight (the difference of runs of 2N and N steps, over N)."
        echo
        echo "| target | build, attitude estimator | instructions per step |"
        echo "|---|---|---|"
        printf '%s\n' "${ROWS[@]}"
    } | python3 benches/results.py quad-control-step-instructions \
        "bash quad-control/benches/count_instructions.sh"
}

callgrind() { # prog args... -> instructions of one run
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null \
        | sed -n 's/.*Collected : //p'
}
per_step() { # N, count(N), count(2N)
    awk -v n="$1" -v a="$2" -v b="$3" 'BEGIN { printf "%.0f", (b - a) / n }'
}
x86() { # prog args... (the step count is appended)
    per_step 10000 "$(callgrind "$@" 10000)" "$(callgrind "$@" 20000)"
}
QEMU=(qemu-arm -L /usr/arm-linux-gnueabihf -singlestep -d exec,nochain)
arm_run() { "${QEMU[@]}" -D "$W/qemu.log" "$@" >/dev/null 2>&1; wc -l <"$W/qemu.log"; }
arm() { per_step 1000 "$(arm_run "$@" 1000)" "$(arm_run "$@" 2000)"; }

echo "== x86-64 (callgrind)"
cargo build --quiet --release --locked -p quad-control --example step_count
for e in "${ESTIMATORS[@]}"; do
    row x86-64 "Rust release, $e" "$(x86 "$T/release/examples/step_count" "$e")"
done
# The C reference in both forms of its output record (see its header): the one-loop default
# and -DSPLIT_OUTPUT; the README compares the Rust step with the cheaper one.
C_FORMS=("" -DSPLIT_OUTPUT)
for o in -O2 -O3; do
    for f in "${C_FORMS[@]}"; do
        cc "$o" $f -std=c99 -Wall -Wextra -Wpedantic -Werror -o "$W/c$o$f" \
            quad-control/benches/reference_step.c -lm
        row x86-64 "C gcc $o${f:+ $f}, high_pass" "$(x86 "$W/c$o$f")"
    done
done

[[ ${ARM:-1} == 1 ]] || { write_results; exit 0; }
echo "== ARMv7 Thumb-2 (qemu-arm)"
for p in release firmware; do
    RUSTC=/usr/bin/rustc CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_LINKER=arm-linux-gnueabihf-gcc \
        CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_RUSTFLAGS="-C target-feature=+thumb-mode" \
        CARGO_TARGET_DIR=$T/ffi-armv7 \
        cargo build --quiet --profile "$p" --locked --target armv7-unknown-linux-gnueabihf \
        -p quad-control --example step_count 2>&1 | grep -v "thumb-mode\|^ *|\|^ *=\|^$" || true
    B=$T/ffi-armv7/armv7-unknown-linux-gnueabihf/$p/examples/step_count
    for e in "${ESTIMATORS[@]}"; do
        row "ARMv7 Thumb-2" "Rust $p, $e" "$(arm "$B" "$e")"
    done
done
for o in -O2 -O3 -Os; do
    for f in "${C_FORMS[@]}"; do
        arm-linux-gnueabihf-gcc "$o" $f -mthumb -std=c99 -Wall -Wextra -Wpedantic -Werror \
            -o "$W/arm$o$f" quad-control/benches/reference_step.c -lm
        row "ARMv7 Thumb-2" "C gcc $o${f:+ $f}, high_pass" "$(arm "$W/arm$o$f")"
    done
done
write_results
