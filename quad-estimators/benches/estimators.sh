#!/usr/bin/env bash
# Wall time of one step of each estimator (the criterion bench benches/estimators.rs), the
# model-based ones of chapter 7 included, written to docs/results.md, section estimator-steps
# (benches/results.py). Run from anywhere: bash quad-estimators/benches/estimators.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
T=${CARGO_TARGET_DIR:-$PWD/target}
load_before=$(cut -d' ' -f1 /proc/loadavg)
cargo bench --locked -p quad-estimators --bench estimators
names=$(sed -n 's/.*bench_function("\([a-z0-9_]*\)".*/\1/p' quad-estimators/benches/estimators.rs)
{
    echo "Mean wall time of one step (criterion's estimate, its 95 % interval), host build, one"
    echo "thread; load average $load_before when the run started."
    echo
    echo "| step | mean, ns | 95 % interval, ns |"
    echo "|---|---|---|"
    for name in $names; do
        python3 - "$T/criterion/$name/new/estimates.json" "$name" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["mean"]
ci = m["confidence_interval"]
print(f"| `{sys.argv[2]}` | {m['point_estimate']:.1f} | {ci['lower_bound']:.1f} .. {ci['upper_bound']:.1f} |")
PY
    done
} | python3 benches/results.py estimator-steps "bash quad-estimators/benches/estimators.sh"
