#!/usr/bin/env bash
# The C ABI gate (issue 6): libquad_ffi.a + include/quad.h on the host and on the AR.Drone's
# 32-bit ARM. Runs as root on a fresh Debian bookworm machine with rustup (stable + nightly) and
# gcc; installs everything else itself, idempotently. Called by .ci/run after the workspace tests.
#
#   1. packages: armhf architecture, Debian's rustc-web with the armhf standard library, the ARM
#      cross compilers, qemu-user
#   2. the header is what the pinned cbindgen generates (drift check) and its version macros match
#   3. host: release staticlib, C examples as C99 and as C++, run; the driver loop's commands equal
#      the Rust FlightController's for the same log (quad-ffi/examples/replay_navlog.rs)
#   4. host: both examples under AddressSanitizer + UndefinedBehaviorSanitizer
#   5. ARM: staticlib for armv7-unknown-linux-gnueabihf with /usr/bin/rustc, both examples (C and
#      C++) linked with the cross gcc and run under qemu-arm; output equal to the host run
#   6. ARM: text bytes the library adds to the minimal example vs an empty C program (< 48 KiB;
#      the driver loop's figure is printed too), and the C struct layouts equal the host's
#   7. fuzz: the exported step under libFuzzer for FUZZ_SECONDS (default 60), executions printed
#
# Environment: FUZZ_SECONDS (default 60; 0 skips the fuzz run), FFI_SKIP_APT=1 (skip step 1),
# FFI_TEXT_LIMIT_BYTES (default 49152 = 48 KiB), CARGO_TARGET_DIR (default target/; the ARM,
# fuzz and C builds go to its ffi-armv7/, ffi-fuzz/ and ffi-c/ folders).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export CARGO_TERM_COLOR=never
start=$(date +%s)
step() { printf '\n== ffi: %s (t=%ss)\n' "$*" "$(($(date +%s) - start))"; }
die() { printf 'ffi: FAIL: %s\n' "$*" >&2; exit 1; }

ARM_TARGET=armv7-unknown-linux-gnueabihf
HOST_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
ARM_TARGET_DIR=$HOST_TARGET_DIR/ffi-armv7
FUZZ_TARGET_DIR=$HOST_TARGET_DIR/ffi-fuzz
BUILD=$HOST_TARGET_DIR/ffi-c
FUZZ_SECONDS=${FUZZ_SECONDS:-60}
# Largest text the library may add to an ARM program (issue 6).
TEXT_LIMIT=${FFI_TEXT_LIMIT_BYTES:-$((48 * 1024))}
# Host (x86_64) and ARM runs are compared field by field: integers (index, status, PWM) must be
# equal, floats within FLOAT_TOL absolute. Both builds use quad-control's libm math (pure Rust,
# IEEE single precision, no FMA contraction), so the expected difference is zero; the tolerance
# (1e-6 of a 0..1 command, under 1/1000 of one PWM count) only admits last-bit differences
# of a different float code path, and the script says whether the runs were identical.
FLOAT_TOL=1e-6

step "packages (armhf, rustc-web, cross gcc, qemu-user)"
PKGS=(rustc-web libstd-rust-web-dev:armhf gcc-arm-linux-gnueabihf g++-arm-linux-gnueabihf
      libc6-dev-armhf-cross qemu-user)
if [[ ${FFI_SKIP_APT:-0} == 1 ]]; then
    echo "FFI_SKIP_APT=1: not installing"
else
    foreign=$(dpkg --print-foreign-architectures)
    [[ $'\n'$foreign$'\n' == *$'\n'armhf$'\n'* ]] || dpkg --add-architecture armhf
    missing=()
    for p in "${PKGS[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$' \
            || missing+=("$p")
    done
    if ((${#missing[@]})); then
        echo "installing: ${missing[*]}"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            "${missing[@]}" >/dev/null
    else
        echo "all installed"
    fi
fi
/usr/bin/rustc --version
arm-linux-gnueabihf-gcc --version | head -n 1
qemu-arm --version | head -n 1
ls /usr/lib/rustlib/$ARM_TARGET/lib/libstd-*.rlib >/dev/null \
    || die "no $ARM_TARGET standard library from libstd-rust-web-dev:armhf"

step "header: include/quad.h equals the pinned cbindgen's output, version macros match"
cargo test --locked -p quad-ffi --test header

step "link line: README's equals rustc's native-static-libs for quad-ffi"
native=$(cargo rustc --locked --release -p quad-ffi --lib --crate-type staticlib -- \
    --print native-static-libs 2>&1 | sed -n 's/.*native-static-libs: //p' | tail -n 1)
readme=$(grep -m1 'libquad_ffi.a -l' quad-ffi/README.md | grep -o -- '-l[a-z_0-9]*' | tr '\n' ' ')
echo "rustc:  $native"
echo "README: $readme"
[[ "$native" == "${readme% }" ]] || die "the README's link line is not rustc's"

step "host: release staticlib and the C examples (C99 and C++)"
# The library and the Rust replay of the log in one invocation: the same float functions.
cargo build --locked --release -p quad-ffi --lib --example replay_navlog
HOST_LIB=$HOST_TARGET_DIR/release/libquad_ffi.a
make -s -C examples/c all cxx BUILD="$BUILD/host" QUAD_LIB="$HOST_LIB"
"$BUILD/host/minimal"
"$BUILD/host/minimal_cxx" >/dev/null
"$BUILD/host/driver_loop" examples/c/navlog.csv >"$BUILD/host/driver_loop.out"
"$BUILD/host/driver_loop_cxx" examples/c/navlog.csv >"$BUILD/host/driver_loop_cxx.out"
cmp "$BUILD/host/driver_loop.out" "$BUILD/host/driver_loop_cxx.out" \
    || die "the C++ build of the driver loop prints something else than the C build"
tail -n 3 "$BUILD/host/driver_loop.out"

step "host: driver loop commands equal the Rust FlightController's (same log)"
"$HOST_TARGET_DIR/release/examples/replay_navlog" examples/c/navlog.csv "$BUILD/host/driver_loop.out"

step "host: AddressSanitizer + UndefinedBehaviorSanitizer"
make -s -C examples/c sanitize BUILD="$BUILD/host-san" QUAD_LIB="$HOST_LIB"
cmp "$BUILD/host-san/driver_loop_san.out" "$BUILD/host/driver_loop.out" \
    || die "the sanitizer build prints something else"

step "ARM: staticlib for $ARM_TARGET with Debian's rustc (Thumb-2, profile firmware)"
# The firmware build of quad-ffi/README.md: the root Cargo.toml's `firmware` profile (opt-level
# z, quad-control and quad-ffi at 2, fat LTO, one codegen unit, panics still unwind to the C
# boundary), the staticlib alone
# (built together with the cdylib and rlib, the step is not proven unwind-free and std's panic
# machinery stays linked). rustc warns that thumb-mode is an unstable target feature; the
# result is ordinary ARMv7 Thumb-2 code interworking with the ARM-mode std.
RUSTC=/usr/bin/rustc CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_LINKER=arm-linux-gnueabihf-gcc \
    CARGO_TARGET_ARMV7_UNKNOWN_LINUX_GNUEABIHF_RUSTFLAGS="-C target-feature=+thumb-mode" \
    CARGO_TARGET_DIR=$ARM_TARGET_DIR \
    cargo rustc --locked --profile firmware -p quad-ffi --lib --crate-type staticlib \
    --target $ARM_TARGET
ARM_LIB=$ARM_TARGET_DIR/$ARM_TARGET/firmware/libquad_ffi.a
make -s -C examples/c all cxx "$BUILD/arm/empty" BUILD="$BUILD/arm" QUAD_LIB="$ARM_LIB" \
    CC=arm-linux-gnueabihf-gcc CXX=arm-linux-gnueabihf-g++
file "$BUILD/arm/driver_loop" | grep -q 'ELF 32-bit LSB.*ARM' || die "not a 32-bit ARM binary"

step "ARM: run under qemu-arm and compare with the host"
QEMU=(qemu-arm -L /usr/arm-linux-gnueabihf)
"${QEMU[@]}" "$BUILD/arm/minimal"
"${QEMU[@]}" "$BUILD/arm/minimal_cxx" >/dev/null
"${QEMU[@]}" "$BUILD/arm/driver_loop" examples/c/navlog.csv >"$BUILD/arm/driver_loop.out"
"${QEMU[@]}" "$BUILD/arm/driver_loop_cxx" examples/c/navlog.csv >"$BUILD/arm/driver_loop_cxx.out"
cmp "$BUILD/arm/driver_loop.out" "$BUILD/arm/driver_loop_cxx.out" \
    || die "ARM: the C++ build prints something else than the C build"
if cmp -s "$BUILD/host/driver_loop.out" "$BUILD/arm/driver_loop.out"; then
    echo "ARM output identical to the host's ($(wc -l <"$BUILD/arm/driver_loop.out") lines)"
else
    awk -v tol="$FLOAT_TOL" '
        FNR == NR { host[FNR] = $0; n = FNR; next }
        {
            if (!(FNR in host)) { print "extra ARM line " FNR; bad = 1; next }
            split(host[FNR], h, " "); m = split($0, a, " ")
            if (m != length(h)) { print "line " FNR ": field count"; bad = 1; next }
            for (i = 1; i <= m; i++) {
                if (h[i] == a[i]) continue
                if (h[i] ~ /^-?[0-9]+$/ || h[i] ~ /^#/ || i <= 7) {
                    print "line " FNR " field " i ": " h[i] " vs " a[i]; bad = 1; continue
                }
                d = h[i] - a[i]; if (d < 0) d = -d
                if (d > maxd) maxd = d
                if (d > tol) { print "line " FNR " field " i ": " h[i] " vs " a[i]; bad = 1 }
            }
        }
        END {
            if (FNR != n) { print "line count differs"; bad = 1 }
            printf "ARM vs host: not identical, largest float difference %g (tolerance %g)\n", maxd, tol
            exit bad
        }' "$BUILD/host/driver_loop.out" "$BUILD/arm/driver_loop.out" \
        || die "ARM output differs from the host's beyond the tolerance"
fi
tail -n 3 "$BUILD/arm/driver_loop.out"

step "ARM: C struct layouts equal the host's"
cc -std=c11 -Wall -Wextra -Wpedantic -Werror -Iinclude quad-ffi/tests/c/layout.c -o "$BUILD/host/layout"
arm-linux-gnueabihf-gcc -std=c11 -Wall -Wextra -Wpedantic -Werror -Iinclude \
    quad-ffi/tests/c/layout.c -o "$BUILD/arm/layout"
diff <("$BUILD/host/layout") <("${QEMU[@]}" "$BUILD/arm/layout") \
    || die "struct layouts differ between x86_64 and ARM"
echo "$(wc -l <<<"$("$BUILD/host/layout")") sizes and offsets equal"

step "ARM: code the library adds (-Wl,--gc-sections)"
size_line() { arm-linux-gnueabihf-size -B "$1" | awk 'NR == 2 { print $1 }'; }
for prog in minimal driver_loop; do
    t=$(size_line "$BUILD/arm/$prog")
    e=$(size_line "$BUILD/arm/empty")
    awk -v p="$prog" -v t="$t" -v e="$e" -v l="$TEXT_LIMIT" 'BEGIN {
        printf "ARM text: %s %d bytes, empty C program %d bytes: the library adds %d bytes (%.1f KiB; limit %d KiB)\n",
            p, t, e, t - e, (t - e) / 1024, l / 1024 }'
done
added=$(($(size_line "$BUILD/arm/minimal") - $(size_line "$BUILD/arm/empty")))
symbols=$(arm-linux-gnueabihf-nm "$BUILD/arm/minimal")
if [[ $symbols == *rust_begin_unwind* ]]; then
    echo "std's panic machinery (formatting, backtraces: about 290 KB) is linked. Either a"
    echo "function can reach a panic (f32::clamp's assert, an array index, an unwrap, a call the"
    echo "optimiser cannot prove unwind-free inside catch_unwind), listed here if it is quad's,"
    echo "or a linked function's unwind table names Rust's personality routine (a float % calls"
    echo "compiler-builtins' fmodf, which does):"
    arm-linux-gnueabihf-objdump -d -C "$BUILD/arm/minimal" | awk '
        /^[0-9a-f]+ <.*>:$/ { fn = $0; sub(/^[0-9a-f]+ </, "", fn); sub(/>:$/, "", fn) }
        /[ \t]blx?[ \t].*<(core::panicking::panic|core::panicking::panic_fmt|core::panicking::panic_bounds_check|core::option::unwrap_failed|core::option::expect_failed|core::result::unwrap_failed|core::slice::index::)/ {
            if (fn ~ /^quad_|^<quad_/) print "  " fn }' | sort -u
fi
((added < TEXT_LIMIT)) || die "the library adds $added bytes of text on ARM (limit $TEXT_LIMIT)"
echo "FFI_ARM_TEXT_BYTES=$added (minimal example, limit $TEXT_LIMIT)"

step "fuzz: the exported step under libFuzzer for ${FUZZ_SECONDS} s"
if ((FUZZ_SECONDS > 0)); then
    if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
        cargo +stable install --locked cargo-fuzz
    fi
    cargo +nightly fuzz --version
    (
        cd quad-ffi
        CARGO_TARGET_DIR=$FUZZ_TARGET_DIR cargo +nightly fuzz build step
        mkdir -p "$FUZZ_TARGET_DIR/corpus/step"
        CARGO_TARGET_DIR=$FUZZ_TARGET_DIR cargo +nightly fuzz run step \
            "$FUZZ_TARGET_DIR/corpus/step" -- -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 \
            2>"$FUZZ_TARGET_DIR/fuzz.log" || { tail -n 40 "$FUZZ_TARGET_DIR/fuzz.log"; exit 1; }
    ) || die "the fuzz target failed"
    runs=$(sed -n 's/^Done \([0-9]*\) runs in .*/\1/p' "$FUZZ_TARGET_DIR/fuzz.log" | tail -n 1)
    grep -E '^(Done|stat::number_of_executed_units)' "$FUZZ_TARGET_DIR/fuzz.log" || true
    [[ -n $runs ]] || die "no execution count in the fuzz log"
    echo "FFI_FUZZ_EXECUTIONS=$runs in ${FUZZ_SECONDS} s"
else
    echo "FUZZ_SECONDS=0: skipped"
fi

step "ffi done in $(($(date +%s) - start)) s"
