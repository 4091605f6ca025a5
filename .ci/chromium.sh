#!/usr/bin/env bash
# Installs headless Chromium (Debian's `chromium` package) for the replay browser tests
# (tests/it/replay_browser.rs). Idempotent: does nothing when a chromium binary is already there.
# Called by .ci/run before the tests; runs as root on a Debian machine.
set -euo pipefail

if command -v chromium >/dev/null 2>&1; then
    echo "chromium already installed: $(chromium --version 2>/dev/null | tail -n 1)"
    exit 0
fi

export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y chromium
# Fail here, not in the tests, if the install did not give a working browser.
chromium --version 2>/dev/null | tail -n 1
