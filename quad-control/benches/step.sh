#!/usr/bin/env bash
# Wall time of one FlightController::step in flight (the criterion bench benches/step.rs), per
# attitude estimator, written to docs/results.md, section quad-control-step-time
# (benches/results.py). Run from anywhere: bash quad-control/benches/step.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
T=${CARGO_TARGET_DIR:-$PWD/target}
cargo bench --locked -p quad-control --bench step
{
    echo "Mean wall time of one step in flight (criterion's estimate, its 95 % interval)."
    echo
    echo "| attitude estimator | mean, ns | 95 % interval, ns |"
    echo "|---|---|---|"
    for d in "$T"/criterion/flight_controller_step/*/new; do
        name=$(basename "$(dirname "$d")")
        python3 - "$d/estimates.json" "$name" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["mean"]
ci = m["confidence_interval"]
print(f"| {sys.argv[2]} | {m['point_estimate']:.1f} | {ci['lower_bound']:.1f} .. {ci['upper_bound']:.1f} |")
PY
    done
} | python3 benches/results.py quad-control-step-time "bash quad-control/benches/step.sh"
