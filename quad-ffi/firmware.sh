#!/usr/bin/env bash
# The drones' static library: `bash quad-ffi/firmware.sh DRONE OUT_DIR` writes
# OUT_DIR/libquad_ffi.a and prints its path as the last line. quad-ffi without its `std`
# feature (#![no_std], no unwinding: .cargo/config.toml's `firmware` profile, `firmware-armv5`
# for the AR.Drone 1), the staticlib alone, math from libm. Why these targets:
# quad-ffi/README.md, "The drones".
#
#   ardrone1  AR.Drone 1 (ARM926EJ-S, ARMv5TE, no FPU): armv5te-unknown-linux-gnueabi, Thumb
#             code (denser than ARM code; it interworks with the driver's ARM code), soft
#             float, everything at opt-level z (profile firmware-armv5); core built from
#             source by nightly cargo (-Zbuild-std=core, rust-src), since rustup has no
#             standard library for this target here. Links into the driver's
#             `arm-linux-gnueabi-g++ -march=armv5te` build. The library leaves out Rust's
#             compiler_builtins: its soft-float, division and shift helpers (__aeabi_fadd,
#             __aeabi_uidiv, ...) come from the C toolchain's libgcc, which gcc links into
#             every program and which the driver's own float code uses too. With Rust's copy
#             in the library, a g++ link kept all of its helpers, used or not, and
#             its mem* in place of the C library's. ffi.sh's text figure is of a C link,
#             which takes the helpers from the static libgcc.a and so counts them (g++ takes
#             them from the shared libgcc_s.so.1).
#   ardrone2  AR.Drone 2 driver (Cortex-A8): armv7-unknown-linux-gnueabi with the VFPv3 unit
#             used inside functions and floats passed in integer registers (the softfp ABI of
#             `-mfloat-abi=softfp`), Thumb-2 as the driver's `-mthumb`; no NEON (its vector
#             unit flushes subnormals to zero, which would break bit-identity with the host);
#             nightly cargo with -Zbuild-std=core.
#   armhf     armv7-unknown-linux-gnueabihf (hard-float ABI, Thumb-2), with Debian's rustc-web
#             and libstd-rust-web-dev:armhf (its `core`), as before.
#   host      this machine's target, stable toolchain: the same no_std library for tests.
#
# No unwind tables (-C force-unwind-tables=no): nothing unwinds, and the tables would name
# libgcc's unwinder personality routines (__aeabi_unwind_cpp_pr*).
#
# The nightly toolchain of the armel builds is pinned in quad-ffi/nightly-toolchain (install it
# with `rustup toolchain install $(cat quad-ffi/nightly-toolchain) --profile minimal --component
# rust-src`): a later nightly's compiler_builtins no longer assembles in Thumb mode for ARMv5TE.
#
# Environment: CARGO_TARGET_DIR (default target/; the build goes to its firmware-DRONE/),
# QUAD_FFI_EXTRA_RUSTFLAGS (appended to the target's rustflags), and QUAD_NIGHTLY (another
# nightly toolchain than the pinned one, at your own risk).
set -euo pipefail
[[ $# == 2 ]] || { echo "usage: bash quad-ffi/firmware.sh ardrone1|ardrone2|armhf|host OUT_DIR" >&2; exit 2; }
drone=$1
out_dir=$2
cd "$(dirname "$0")/.."
root=$PWD
nightly=${QUAD_NIGHTLY:-$(cat quad-ffi/nightly-toolchain)}
build_dir=${CARGO_TARGET_DIR:-$root/target}/firmware-$drone
extra=${QUAD_FFI_EXTRA_RUSTFLAGS:-}
cargo=(cargo)
build_std=()
profile=firmware
libgcc_helpers=0
case $drone in
ardrone1)
    target=armv5te-unknown-linux-gnueabi
    cargo=(cargo "+$nightly")
    build_std=(-Zbuild-std=core)
    flags="-C target-feature=+thumb-mode -C force-unwind-tables=no"
    profile=firmware-armv5
    libgcc_helpers=1
    ;;
ardrone2)
    target=armv7-unknown-linux-gnueabi
    cargo=(cargo "+$nightly")
    build_std=(-Zbuild-std=core)
    flags="-C target-feature=-soft-float,+vfp3,+thumb-mode -C force-unwind-tables=no"
    ;;
armhf)
    target=armv7-unknown-linux-gnueabihf
    export RUSTC=/usr/bin/rustc
    flags="-C target-feature=+thumb-mode -C force-unwind-tables=no"
    ;;
host)
    target=$(rustc -vV | sed -n 's/^host: //p')
    flags=""
    ;;
*)
    echo "firmware.sh: unknown drone '$drone' (ardrone1, ardrone2, armhf or host)" >&2
    exit 2
    ;;
esac
var=CARGO_TARGET_$(tr 'a-z-' 'A-Z_' <<<"$target")_RUSTFLAGS
export "$var=$flags $extra"
# rustc warns that the target features above are unstable (they are ABI-neutral here: the
# float ABI stays the target's); keep the rest of its output.
CARGO_TARGET_DIR=$build_dir "${cargo[@]}" rustc --locked --quiet "${build_std[@]}" \
    --profile "$profile" -p quad-ffi --lib --crate-type staticlib --no-default-features \
    --target "$target" 2>&1 | { grep -v -E "unstable feature specified|not stably supported|^ *\\|$|^ *= note|^$" || true; } >&2
lib=$build_dir/$target/$profile/libquad_ffi.a
[[ -f $lib ]] || { echo "firmware.sh: no $lib" >&2; exit 1; }
mkdir -p "$out_dir"
cp "$lib" "$out_dir/libquad_ffi.a"
if ((libgcc_helpers)); then
    ar=arm-linux-gnueabi-ar
    command -v "$ar" >/dev/null || { echo "firmware.sh: no $ar (gcc-arm-linux-gnueabi)" >&2; exit 1; }
    builtins=$("$ar" t "$out_dir/libquad_ffi.a" | grep '^compiler_builtins-' || true)
    [[ -n $builtins ]] || { echo "firmware.sh: no compiler_builtins member in $lib" >&2; exit 1; }
    "$ar" d "$out_dir/libquad_ffi.a" $builtins
fi
echo "$(cd "$out_dir" && pwd)/libquad_ffi.a"
