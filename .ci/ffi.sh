#!/usr/bin/env bash
# The C ABI gate (issues 6, 13, 14): libquad_ffi.a + quad-ffi/include/quad.h on the host and on
# the drones. Runs as root on a fresh Debian bookworm machine with rustup (stable + nightly) and
# gcc; installs everything else itself, idempotently. Called by .ci/run after the workspace tests.
#
#   1. packages: armhf architecture, Debian's rustc-web with the armhf standard library, the
#      armel (soft-float) and armhf cross compilers, qemu-user; nightly's rust-src
#   2. the header is what the pinned cbindgen generates (drift check), its version macros match,
#      and it compiles as C89, C99, C11, C++98 and C++11 under -Wpedantic
#   3. host: release staticlib (std build), C examples as C99 and as C++, run; the driver loop's
#      commands equal the Rust FlightController's for the same log
#   4. host: both examples under AddressSanitizer + UndefinedBehaviorSanitizer
#   5. host: the seeded stress run of the C ABI (FFI_STRESS_CALLS, default 10^7 random-bit calls)
#   6. drones: the no_std firmware library of quad-ffi/firmware.sh for ardrone1, ardrone2 and
#      armhf: its undefined symbols (mem*, malloc/free, compiler helpers only, no glibc version),
#      the C examples built as each driver is built, run under qemu-arm (-cpu arm926, cortex-a8)
#      and compared with the host run bit for bit, the struct layouts, the text the library
#      adds (< 48 KiB each), and instructions per step on the ARM926 (qemu, one instruction per
#      translation block, executed blocks logged)
#   7. fuzz: the exported step under libFuzzer for FUZZ_SECONDS (default 60), executions printed
#
# Environment: FUZZ_SECONDS (default 60; 0 skips the fuzz run), FFI_SKIP_APT=1 (skip step 1),
# FFI_STRESS_CALLS (default 10000000), FFI_TEXT_LIMIT_BYTES (default 49152 = 48 KiB, every drone),
# FFI_WRITE_RESULTS=1 (also write the drone figures to docs/results.md), CARGO_TARGET_DIR
# (default target/; the firmware, fuzz and C builds go to its firmware-*/, ffi-fuzz/ and ffi-c/).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export CARGO_TERM_COLOR=never
start=$(date +%s)
step() { printf '\n== ffi: %s (t=%ss)\n' "$*" "$(($(date +%s) - start))"; }
die() { printf 'ffi: FAIL: %s\n' "$*" >&2; exit 1; }

HOST_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
FUZZ_TARGET_DIR=$HOST_TARGET_DIR/ffi-fuzz
BUILD=$HOST_TARGET_DIR/ffi-c
FUZZ_SECONDS=${FUZZ_SECONDS:-60}
STRESS_CALLS=${FFI_STRESS_CALLS:-10000000}
# Largest text the library may add to each drone's program (issues 6, 14).
TEXT_LIMIT=${FFI_TEXT_LIMIT_BYTES:-$((48 * 1024))}

step "packages (armhf, rustc-web, armel and armhf cross gcc, qemu-user, nightly rust-src)"
PKGS=(rustc-web libstd-rust-web-dev:armhf gcc-arm-linux-gnueabihf g++-arm-linux-gnueabihf
      libc6-dev-armhf-cross gcc-arm-linux-gnueabi g++-arm-linux-gnueabi libc6-dev-armel-cross
      qemu-user)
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
# -Zbuild-std=core (the armel targets) needs the standard library's source, for the nightly that
# quad-ffi/nightly-toolchain pins (firmware.sh and the fuzz run use it; rustup only checks when it
# is installed already).
NIGHTLY=$(cat quad-ffi/nightly-toolchain)
rustup toolchain install "$NIGHTLY" --profile minimal --component rust-src
/usr/bin/rustc --version
rustc "+$NIGHTLY" --version
arm-linux-gnueabi-gcc --version | head -n 1
arm-linux-gnueabihf-gcc --version | head -n 1
qemu-arm --version | head -n 1
ls /usr/lib/rustlib/armv7-unknown-linux-gnueabihf/lib/libcore-*.rlib >/dev/null \
    || die "no armv7-unknown-linux-gnueabihf core from libstd-rust-web-dev:armhf"

step "header: quad-ffi/include/quad.h equals the pinned cbindgen's output; C89/C99/C11/C++98/C++11"
cargo test --locked -p quad-ffi --test header --test c_layout

step "link line: README's equals rustc's native-static-libs for quad-ffi"
native=$(cargo rustc --locked --release -p quad-ffi --lib --crate-type staticlib -- \
    --print native-static-libs 2>&1 | sed -n 's/.*native-static-libs: //p' | tail -n 1)
readme=$(grep -m1 'libquad_ffi.a -l' quad-ffi/README.md | grep -o -- '-l[a-z_0-9]*' | tr '\n' ' ')
echo "rustc:  $native"
echo "README: $readme"
[[ "$native" == "${readme% }" ]] || die "the README's link line is not rustc's"

step "package: quad-ffi's package holds its header, and its header test passes unpacked"
# --exclude-lockfile and --no-verify: a package's lockfile and its verification build resolve
# quad-control from crates.io, where it is not published yet; the unpacked package is tested
# below with the workspace's lockfile and the family crates patched in from this checkout.
cargo package --locked -p quad-ffi --list --allow-dirty --exclude-lockfile | grep -qx 'include/quad.h' \
    || die "quad-ffi's package does not list include/quad.h"
cargo package --locked -p quad-ffi --no-verify --allow-dirty --exclude-lockfile >/dev/null
pkg=$HOST_TARGET_DIR/package/quad-ffi-$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -n 1)
rm -rf "$pkg" && tar -xzf "$pkg.crate" -C "$HOST_TARGET_DIR/package"
cp Cargo.lock "$pkg/Cargo.lock"
patches=()
for c in quad-dynamics quad-estimators quad-control; do
    patches+=(--config "patch.crates-io.$c.path=\"$ROOT/$c\"")
done
(cd "$pkg" && cargo test -q "${patches[@]}" --test header --test c_layout)

step "host: release staticlib and the C examples (C99 and C++)"
# The library and the Rust replay of the log in one invocation: the same float functions.
cargo build --locked --release -p quad-ffi --lib --example replay_navlog
HOST_LIB=$HOST_TARGET_DIR/release/libquad_ffi.a
make -s -C examples/c all cxx BUILD="$BUILD/host" QUAD_LIB="$HOST_LIB"
"$BUILD/host/step_count" 10 >/dev/null
cc -std=c11 -Wall -Wextra -Wpedantic -Werror -Iquad-ffi/include quad-ffi/tests/c/layout.c -o "$BUILD/host/layout"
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

step "host: seeded stress run of the C ABI ($STRESS_CALLS calls, release)"
stress_out=$(cargo run --locked --release -q -p quad-ffi --example stress -- "$STRESS_CALLS" 1) \
    || { echo "$stress_out"; die "the stress run failed"; }
echo "$stress_out"
stress_line=$(sed -n 's/^stress: [0-9]* C-ABI calls, //p' <<<"$stress_out")

# The drones: the target, the qemu CPU and sysroot, and the compiler flags the driver is built
# with (quad-ffi/README.md, "The drones").
A2_FLAGS="-O2 -march=armv7-a -mtune=cortex-a8 -mfpu=neon -ftree-vectorize -mthumb -mfloat-abi=softfp -ffunction-sections -fdata-sections"
declare -A PREFIX=([ardrone1]=arm-linux-gnueabi [ardrone2]=arm-linux-gnueabi [armhf]=arm-linux-gnueabihf)
declare -A TARGET=([ardrone1]=armv5te-unknown-linux-gnueabi [ardrone2]=armv7-unknown-linux-gnueabi [armhf]=armv7-unknown-linux-gnueabihf)
declare -A CPU=([ardrone1]=arm926 [ardrone2]=cortex-a8 [armhf]=cortex-a8)
declare -A CFL=([ardrone1]="-O2 -march=armv5te" [ardrone2]="$A2_FLAGS" [armhf]="-O2 -mthumb")
# The AR.Drone 1 driver compiles every file as C++; the AR.Drone 2 one as C99.
declare -A FORM=([ardrone1]=cxx [ardrone2]=all [armhf]=all)
declare -A LANG=([ardrone1]=C++ [ardrone2]=C99 [armhf]=C99)
declare -A SUFFIX=([ardrone1]=_cxx [ardrone2]= [armhf]=)
results=$BUILD/drone-results.md
printf '| drone | target | built as | text the library adds | instructions per step |\n|---|---|---|---|---|\n' >"$results"
for drone in ardrone1 ardrone2 armhf; do
    pre=${PREFIX[$drone]}
    sysroot=/usr/$pre
    qemu=(qemu-arm -cpu "${CPU[$drone]}" -L "$sysroot")
    out=$BUILD/$drone
    step "$drone: the no_std firmware library (quad-ffi/firmware.sh)"
    lib=$(bash quad-ffi/firmware.sh "$drone" "$out/lib" | tail -n 1)
    echo "$lib"

    step "$drone: undefined symbols of the library (mem*, malloc/free, compiler helpers only)"
    # What the library's own object needs from outside (the compiler_builtins members are the
    # compiler's helpers themselves, linked only where needed).
    undefined=$("$pre-nm" -A "$lib" 2>/dev/null | awk '$1 ~ /:quad_ffi-/ && $(NF-1) == "U" { print $NF }' | sort -u)
    echo "$undefined" | tr '\n' ' '; echo
    bad=$(grep -v -E '^(memcpy|memmove|memset|memcmp|malloc|free|__aeabi_[a-z0-9_]+|__(u?div|u?mod)[sd]i3|__(clz|ctz|popcount)[sd]i2|__[a-z]+[sd]f[23]|__gnu_[a-z0-9_]+)$' <<<"$undefined" || true)
    [[ -z $bad ]] || die "$drone: the library needs symbols beyond mem*, malloc/free and compiler helpers: $bad"
    if "$pre-nm" "$lib" 2>/dev/null | grep -q '@GLIBC'; then die "$drone: glibc-versioned symbol"; fi
    if grep -q quad_ffi_panic_is_reachable <<<"$undefined"; then die "$drone: a panic is reachable"; fi

    step "$drone: the C examples built as the driver is built, run under qemu-arm -cpu ${CPU[$drone]}"
    make -s -C examples/c "${FORM[$drone]}" "$out/minimal" "$out/empty" BUILD="$out" QUAD_LIB="$lib" QUAD_LDLIBS= \
        CC="$pre-gcc" CXX="$pre-g++" CFLAGS="${CFL[$drone]}" CXXFLAGS="${CFL[$drone]}"
    sfx=${SUFFIX[$drone]}
    file "$out/driver_loop$sfx" | grep -q 'ELF 32-bit LSB.*ARM' || die "not a 32-bit ARM binary"
    "${qemu[@]}" "$out/minimal$sfx"
    "${qemu[@]}" "$out/driver_loop$sfx" examples/c/navlog.csv >"$out/driver_loop.out"
    cmp "$BUILD/host/driver_loop.out" "$out/driver_loop.out" \
        || die "$drone: the driver loop prints something else than on the host"
    echo "$drone output identical to the host's ($(wc -l <"$out/driver_loop.out") lines, bit for bit)"

    step "$drone: C struct layouts equal the host's"
    "$pre-gcc" -std=c11 -Wall -Wextra -Wpedantic -Werror ${CFL[$drone]} -Iquad-ffi/include \
        quad-ffi/tests/c/layout.c -o "$out/layout"
    diff <("$BUILD/host/layout") <("${qemu[@]}" "$out/layout") || die "$drone: struct layouts differ"

    step "$drone: text the library adds (-Wl,--gc-sections), instructions per step"
    size_of() { "$pre-size" -B "$1" | awk 'NR == 2 { print $1 }'; }
    # Of the C build of minimal.c for every drone, against the empty C program: gcc links the
    # helpers the library calls from the static libgcc.a, so the figure counts them, while a
    # C++ link (g++) would take the AR.Drone 1's soft-float helpers from the shared
    # libgcc_s.so.1 and leave them out of the figure (quad-ffi/firmware.sh).
    added=$(($(size_of "$out/minimal") - $(size_of "$out/empty")))
    # Instructions per step: qemu with one instruction per translation block (-singlestep)
    # logs one line per executed instruction (-d exec,nochain); (run of 2N - run of N) / N.
    count() { "${qemu[@]}" -singlestep -d exec,nochain -D /dev/stderr "$out/step_count$sfx" "$1" 2>&1 >/dev/null | wc -l; }
    n=200
    per_step=$(( ($(count $((2 * n))) - $(count $n)) / n ))
    limit=$TEXT_LIMIT
    printf 'FFI_TEXT_BYTES %s=%d (%.1f KiB, limit %d KiB) FFI_INSTRUCTIONS_PER_STEP %s=%d\n' \
        "$drone" "$added" "$(awk -v a="$added" 'BEGIN { print a / 1024 }')" $((limit / 1024)) "$drone" "$per_step"
    printf '| %s | %s | %s | %d bytes | %d |\n' "$drone" \
        "${TARGET[$drone]}" \
        "${LANG[$drone]} ${CFL[$drone]}" "$added" "$per_step" >>"$results"
    ((added < limit)) || die "$drone: the library adds $added bytes of text (limit $limit)"
done
cat "$results"
if [[ ${FFI_WRITE_RESULTS:-0} == 1 ]]; then
    {
        cat "$results"
        echo
        echo "Text: of \`examples/c/minimal.c\` linked with the firmware library, minus an empty C program"
        echo "(\`-Wl,--gc-sections\`), both built as C with the drone's flags, so that the AR.Drone 1's figure"
        echo "includes the soft-float and division helpers the library takes from the C toolchain's static libgcc"
        echo "(quad-ffi/firmware.sh), which the empty program does not use. Instructions: \`examples/c/step_count.c\` in a steady hover"
        echo "(high-pass attitude filter, low-pass position filter, no fix), counted under qemu-arm"
        echo "with \`-singlestep -d exec,nochain\` as (run of 400 steps - run of 200) / 200."
        echo
        # The AR.Drone 1's share of its 5 ms sample period at 468 MHz. Cycles per instruction
        # assumed 2: the ARM926EJ-S issues one instruction per cycle at best, but a taken
        # branch costs 3 cycles (no branch prediction), a load used by the next instruction
        # 1 more, and the soft-float helpers that most of the step's instructions belong to are
        # short, branchy routines; the caches are small and the driver's other work evicts the
        # step between samples, so each step also pays misses to SDRAM. Bounds: CPI 1.5 to 3.
        n1=$(awk -F'|' '$2 ~ /ardrone1/ { gsub(/ /, "", $6); print $6 }' "$results")
        awk -v n="$n1" 'BEGIN {
            f = 468e6; p = 5e-3
            printf "AR.Drone 1 (ARM926EJ-S, 468 MHz): %d instructions per step at an assumed 2 cycles per instruction (1.5 to 3) take %.0f us, %.1f %% of the 5 ms sample period (%.1f to %.1f %%).\n",
                n, n * 2 / f * 1e6, 100 * n * 2 / f / p, 100 * n * 1.5 / f / p, 100 * n * 3 / f / p }'
        echo
        echo "Stress run of the C ABI (host, release): $STRESS_CALLS random-bit calls, $stress_line."
    } | python3 benches/results.py ffi-drones "FFI_WRITE_RESULTS=1 bash .ci/ffi.sh"
fi

step "fuzz: the exported step under libFuzzer for ${FUZZ_SECONDS} s"
if ((FUZZ_SECONDS > 0)); then
    if ! cargo "+$NIGHTLY" fuzz --version >/dev/null 2>&1; then
        cargo +stable install --locked cargo-fuzz
    fi
    cargo "+$NIGHTLY" fuzz --version
    (
        cd quad-ffi
        CARGO_TARGET_DIR=$FUZZ_TARGET_DIR cargo "+$NIGHTLY" fuzz build step
        mkdir -p "$FUZZ_TARGET_DIR/corpus/step"
        CARGO_TARGET_DIR=$FUZZ_TARGET_DIR cargo "+$NIGHTLY" fuzz run step \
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
