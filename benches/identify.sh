#!/usr/bin/env bash
# Measures the identification's speed (benches/identify.rs, criterion) and writes the figures
# into docs/results.md, section `identification` (benches/results.py).
#
#     bash benches/identify.sh
set -euo pipefail
cd "$(dirname "$0")/.."
target=${CARGO_TARGET_DIR:-target}
command="bash benches/identify.sh"
load_before=$(cut -d' ' -f1 /proc/loadavg)
cargo bench --locked -p quad-sim --bench identify
load_after=$(cut -d' ' -f1 /proc/loadavg)
python3 - "$target/criterion" "$load_before" "$load_after" <<'PY' | python3 benches/results.py identification "$command"
import json, pathlib, sys

root = pathlib.Path(sys.argv[1])


def mean_ns(group, bench):
    est = json.loads((root / group / bench / "new" / "estimates.json").read_text())
    return est["mean"]["point_estimate"]


print("| what | figure |")
print("|---|---|")
print(f"| `identify` on the 60 s excitation flight (12,000 samples at 200 Hz; k_T, tau, mu_x, mu_y, k_m with standard errors), one thread (issue 16: under 2 s) | {mean_ns('identify', 'excitation_60s') / 1e6:.1f} ms |")
print(f"| reading its driver navlog (`read_ident_csv`) | {mean_ns('identify', 'read_navlog_60s') / 1e6:.1f} ms |")
print(f"| load average before, after (other work on the machine slows every figure) | {sys.argv[2]}, {sys.argv[3]} |")
PY
