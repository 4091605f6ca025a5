#!/usr/bin/env bash
# Measures the closed loop's speed (benches/closed_loop.rs, criterion) and writes the figures
# into docs/results.md, section `closed-loop` (benches/results.py). Takes a few minutes.
#
#     bash benches/closed_loop.sh
set -euo pipefail
cd "$(dirname "$0")/.."
target=${CARGO_TARGET_DIR:-target}
command="bash benches/closed_loop.sh"
load_before=$(cut -d' ' -f1 /proc/loadavg)
cargo bench --locked -p quad-sim --bench closed_loop
load_after=$(cut -d' ' -f1 /proc/loadavg)
# Criterion's estimates (ns per iteration) -> the table; one element of the closed-loop group
# is one second of the scenario's own time (the take-off pre-roll is run but not counted), so
# scenario seconds per wall second = elements / time.
python3 - "$target/criterion" "$load_before" "$load_after" <<'EOF' | python3 benches/results.py closed-loop "$command"
import json, pathlib, sys

root = pathlib.Path(sys.argv[1])


def mean_ns(group, bench):
    est = json.loads((root / group / bench / "new" / "estimates.json").read_text())
    return est["mean"]["point_estimate"]


def elements(group, bench):
    b = json.loads((root / group / bench / "new" / "benchmark.json").read_text())
    return b["throughput"]["Elements"]


print("| what | figure |")
print("|---|---|")
for bench, what in [
    ("realistic_hover_10s", "closed loop, realistic hover, drag, 1 kHz plant, one thread"),
    ("realistic_circle_20s", "closed loop, realistic circle lap, drag, 1 kHz plant, one thread"),
    ("realistic_circle_20s_drag_wind", "closed loop, realistic circle lap, drag, wind and Dryden turbulence, one thread"),
]:
    ns = mean_ns("closed_loop", bench)
    sim_s = elements("closed_loop", bench)
    print(f"| {what} | {sim_s / (ns * 1e-9):.0f} scenario s per wall s ({sim_s} s, pre-roll not counted, in {ns / 1e6:.2f} ms) |")
threads = len(__import__("os").sched_getaffinity(0))
mc = {}
for bench in ["thesis_batches_all_cores", "thesis_batches_one_thread"]:
    mc[bench] = (mean_ns("monte_carlo", bench), elements("monte_carlo", bench))
for bench, what in [
    ("thesis_batches_all_cores", f"Monte Carlo, the thesis' batches (per seed a 10 s hover and a circle lap, drag, recording at 20 Hz), 16 seeds, all {threads} cores"),
    ("thesis_batches_one_thread", "Monte Carlo, the same batches on one thread"),
]:
    ns, sim_s = mc[bench]
    print(f"| {what} | {sim_s / (ns * 1e-9):.0f} scenario s per wall s ({sim_s} s, pre-roll not counted, in {ns / 1e6:.1f} ms) |")
one, all_ = mc["thesis_batches_one_thread"][0], mc["thesis_batches_all_cores"][0]
print(f"| Monte Carlo on all cores: speed-up over one thread, and per core of the ideal | {one / all_:.2f}, {one / all_ / threads * 100:.0f} % |")
for bench, what in [
    ("step", "`FlightController::step` in the simulator's configuration"),
    ("step_with_fix", "`FlightController::step` when a camera fix arrives (global loop)"),
]:
    print(f"| {what} | {mean_ns('flight_controller', bench):.0f} ns |")
print(f"| load average before, after (other work on the machine slows every figure) | {sys.argv[2]}, {sys.argv[3]} |")
EOF
