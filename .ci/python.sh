#!/usr/bin/env bash
# The Python bindings gate (issue 19): python/ (PyPI package quad-sim, import quad_sim) is its own
# Cargo workspace outside the root one, so this script also checks its formatting and clippy.
# Runs as root on a fresh Debian machine; installs what it needs, idempotently. Called by .ci/run
# before the C ABI step.
#
#   1. packages: python3-venv and python3-dev from Debian when missing (apt-get update first)
#   2. a venv, `pip install ./python pytest numpy` (the README's command: maturin builds the
#      extension module from the registries' PyO3 and numpy crates)
#   3. `python -m pytest python/tests` (the README's command), which also builds and runs
#      python/reference, the Rust program whose results the tests compare with
#   4. python/examples/thesis_circle.py (without matplotlib: the summary and the replay)
#   5. cargo fmt --check and clippy -D warnings of python/ (the bindings and the reference program)
#
# Environment: CARGO_TARGET_DIR (default target/; this script builds in its python/ folder and
# removes it at the end, unless PYTHON_KEEP_BUILD=1), PYTHON (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export CARGO_TERM_COLOR=never
export PIP_DISABLE_PIP_VERSION_CHECK=1
start=$(date +%s)
step() { printf '\n== python: %s (t=%ss)\n' "$*" "$(($(date +%s) - start))"; }

BUILD=${CARGO_TARGET_DIR:-$ROOT/target}/python
PYTHON=${PYTHON:-python3}

step "packages (python3-venv, python3-dev)"
missing=()
for p in python3-venv python3-dev; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$' || missing+=("$p")
done
if ((${#missing[@]})); then
    echo "installing: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
    echo "already installed"
fi
"$PYTHON" --version

step "a venv with the bindings: pip install ./python pytest numpy"
"$PYTHON" -m venv "$BUILD/venv"
VENV_PY=$BUILD/venv/bin/python
# maturin (from PyPI, in pip's isolated build environment) runs cargo with this target dir.
CARGO_TARGET_DIR=$BUILD/cargo "$VENV_PY" -m pip install -q ./python pytest numpy
"$VENV_PY" -c 'import quad_sim; print("quad_sim", quad_sim.__version__, "from", quad_sim.__file__)'

step "python -m pytest python/tests"
CARGO_TARGET_DIR=$BUILD/cargo "$VENV_PY" -m pytest python/tests

step "the example: the thesis circle from Python (its summary and replay; no matplotlib here)"
"$VENV_PY" python/examples/thesis_circle.py "$BUILD/examples"
test -s "$BUILD/examples/thesis_circle.html"

step "formatting and clippy of python/ (outside the root workspace)"
cargo fmt --manifest-path python/Cargo.toml --all -- --check
# PyO3's build script asks this interpreter for its version and ABI.
PYO3_PYTHON=$VENV_PY CARGO_TARGET_DIR=$BUILD/cargo \
    cargo clippy --manifest-path python/Cargo.toml --workspace --all-targets --locked -- -D warnings

if [[ ${PYTHON_KEEP_BUILD:-0} != 1 ]]; then
    rm -rf "$BUILD"
fi
step "done"
