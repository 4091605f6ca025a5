#!/usr/bin/env bash
# Measures the identification's speed (benches/identify.rs, criterion) and its round trips
# through the simulator (the example `identify`, noisy and with ideal inertial sensors), and
# writes the figures into docs/results.md, section `identification` (benches/results.py).
#
#     bash benches/identify.sh
set -euo pipefail
cd "$(dirname "$0")/.."
target=${CARGO_TARGET_DIR:-target}
command="bash benches/identify.sh"
load_before=$(cut -d' ' -f1 /proc/loadavg)
cargo bench --locked -p quad-sim --bench identify
load_after=$(cut -d' ' -f1 /proc/loadavg)
noisy=$(mktemp)
ideal=$(mktemp)
seeds=$(mktemp)
trap 'rm -f "$noisy" "$ideal" "$seeds"' EXIT
cargo run --locked --release --example identify > "$noisy"
cargo run --locked --release --example identify -- --ideal > "$ideal"
cargo run --locked --release --example identify -- --seeds 16 > "$seeds"
python3 - "$target/criterion" "$load_before" "$load_after" "$noisy" "$ideal" "$seeds" <<'PY' | python3 benches/results.py identification "$command"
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
print()
print("Round trip: the 60 s excitation flown in the realistic simulator (drag `AirResistance::ar_drone_estimate`, motor lag 30 ms),")
print("its driver navlog written and read back, identified (`cargo run --release --example identify [-- --ideal]`). Issue 16: within 5 %, 0.5 % without sensor noise.")
print()
print("| parameter | noisy sensors: estimate +/- standard error, error | ideal inertial sensors: error |")
print("|---|---|---|")


def rows(path):
    out = {}
    for line in open(path):
        parts = line.split()
        if parts and parts[0] in ("k_T", "tau", "mu_x", "mu_y", "k_m"):
            out[parts[0]] = (" ".join(parts[1:4]), parts[-2].rstrip(","), line.strip().split("error ")[-1])
    return out


noisy, ideal = rows(sys.argv[4]), rows(sys.argv[5])
for name in ("k_T", "tau", "mu_x", "mu_y", "k_m"):
    print(f"| `{name}` | {noisy[name][0]}, {noisy[name][2]} | {ideal[name][2]} |")
print()
print("Over 16 noisy flights (seeds 1 to 16, `--seeds 16`): the spread of the estimates beside the standard error the")
print("identification reports. Honest standard errors agree with the spread up to the sampling error of a spread from")
print("16 flights (about 18 %); a spread above the standard error by more than that says the standard error is optimistic.")
print()
print("| parameter | mean error | spread (sample standard deviation) | mean standard error |")
print("|---|---|---|---|")
for line in open(sys.argv[6]):
    parts = line.replace(",", "").split()
    if parts and parts[0] in ("k_T", "tau", "mu_x", "mu_y", "k_m"):
        print(f"| `{parts[0]}` | {parts[3]} % | {parts[6]} % | {parts[11]} % |")
PY
