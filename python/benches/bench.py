"""Speed of the bindings from Python, written to docs/results.md (section `python-bindings`).

    python python/benches/bench.py [--no-write]

Measures one FlightController.step called from Python (the issue's bound: 5 us) and each
estimator's array run over 10^6 samples (bound: 20 ms), best of several repeats; beside each run,
the same estimator's own Rust loop over the same samples (python/reference --bench), which
separates the bindings' cost from the filter's. Pipes the table into benches/results.py (the
one writer of docs/results.md). Needs the package installed (`pip install ./python`) and cargo;
`--no-write` only prints.
"""

import itertools
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import timeit

import numpy as np

import quad_sim as q

ROOT = pathlib.Path(__file__).resolve().parents[2]
N = 1_000_000
DT = 0.005


def best_s(fn, number, repeat=7):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def step_us():
    fc = q.FlightController(q.FlightConfig.ardrone())
    sp = q.SetPoints(height_m=1.0)
    # Take off first, so the timed steps run the closed loop (mode "flying").
    for k in range(2000):
        fc.step((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), DT, 0.27 + min(k, 400) * 0.0018 if k % 8 == 0 else None, sp)
    gyro, accel = (0.001, -0.002, 0.0), (0.01, 0.0, 1.0)
    # A height every 8th step as in the take-off: without heights the controller lands and
    # stops the motors, and the steps timed would be those of the motors-off mode.
    heights = itertools.cycle([1.0] + [None] * 7)
    t = best_s(lambda: fc.step(gyro, accel, DT, next(heights), sp), number=100_000)
    return t * 1e6, fc.mode


def rust_loops_ms(samples):
    """The estimators' own Rust loops over the same samples (python/reference --bench), ms."""
    with tempfile.TemporaryDirectory() as d:
        for name, values in samples.items():
            values.astype("<f8").tofile(os.path.join(d, name + ".f64"))
        out = subprocess.run(
            [
                os.environ.get("CARGO", "cargo"), "run", "--release", "--locked", "--quiet",
                "--manifest-path", str(ROOT / "python" / "Cargo.toml"),
                "-p", "quad-sim-python-reference", "--", "--bench", d,
            ],
            check=True, capture_output=True, text=True,
        ).stdout
    return json.loads(out)


def runs_ms():
    rng = np.random.default_rng(1)
    rate = 0.01 * rng.standard_normal(N)
    accel = 0.05 * rng.standard_normal(N)
    fix = rng.standard_normal(N)
    # The timed regression's steps: 25 Hz with 10 % jitter.
    jittered_dt = 0.04 + 0.004 * rng.uniform(-1.0, 1.0, N)
    cases = [
        ("AngleBiasKalman", "run(rate, accel)", lambda: q.AngleBiasKalman(sample_period_s=DT).run(rate, accel)),
        ("ArDroneKalman", "run(rate, accel)", lambda: q.ArDroneKalman(sample_period_s=DT).run(rate, accel)),
        ("ComplementaryFilter", "run(rate, accel)", lambda: q.ComplementaryFilter(0.5, DT).run(rate, accel)),
        ("AlphaComplementaryFilter", "run(rate, accel)", lambda: q.AlphaComplementaryFilter(0.5, DT).run(rate, accel)),
        ("HighPassGyroIntegrator", "run(rate)", lambda: q.HighPassGyroIntegrator(2.0, DT).run(rate)),
        ("PositionKalman", "run(fix, accel)", lambda: q.PositionKalman(sample_period_s=DT).run(fix, accel)),
        (
            "PositionComplementaryFilter",
            "run(fix, accel)",
            lambda: q.PositionComplementaryFilter(sample_period_s=DT).run(fix, accel),
        ),
        ("LowPass", "run(u)", lambda: q.LowPass(0.1, DT).run(fix)),
        ("LowPassDerivative", "run(u)", lambda: q.LowPassDerivative(0.1, DT).run(fix)),
        ("LowPassPositionFilter", "run(fix)", lambda: q.LowPassPositionFilter(0.05, 0.1, DT).run(fix)),
        ("RegressionDerivative", "run(y)", lambda: q.RegressionDerivative(0.04).run(fix)),
        ("TimedRegressionDerivative", "run(y, dt)", lambda: q.TimedRegressionDerivative().run(fix, jittered_dt)),
    ]
    # The model-based estimators of issue 17, on columns built from the same samples.
    total = 4.0 * 3054.4
    accel3 = np.column_stack([accel, -accel, 9.81 + accel])
    angles = 0.05 * np.column_stack([rate, -rate])
    rates3 = np.column_stack([rate, -rate, rate])
    fixes = np.column_stack([fix, -fix])
    fixes[1::6] = np.nan
    model_cases = [
        (
            "DragVelocityFilter",
            "run(accel, angles, rates, vz, rotor sum, dt)",
            lambda: q.DragVelocityFilter().run(accel3, angles, rates3, np.zeros(N), np.full(N, total), DT),
        ),
        ("WindPositionFilter", "run(air velocity, fix, dt)", lambda: q.WindPositionFilter().run(angles, fixes, DT)),
        (
            "TorqueAttitudeKalman",
            "run(angular acceleration, gyro, accel angle, dt)",
            lambda: q.TorqueAttitudeKalman().run(angles, angles, angles, DT),
        ),
        (
            "TorqueAttitudeComplementary",
            "run(angular acceleration, gyro, accel angle, dt)",
            lambda: q.TorqueAttitudeComplementary(0.02, 1.0, 4.0).run(angles, angles, angles, DT),
        ),
    ]
    rust = rust_loops_ms({"rate": rate, "accel": accel, "fix": fix, "dt": jittered_dt})
    rows = [(f"{cls}.{call}", best_s(fn, number=1, repeat=5) * 1e3, rust[cls]) for cls, call, fn in cases]
    rows += [(f"{cls}.{call}", best_s(fn, number=1, repeat=5) * 1e3, rust[cls]) for cls, call, fn in model_cases]
    return rows


def main():
    us, mode = step_us()
    rows = runs_ms()
    lines = [
        f"Python {platform.python_version()}, numpy {np.__version__}, quad_sim {q.__version__} (release build, "
        "`pip install ./python`). Best of 7 x 100000 steps and of 5 runs; load average "
        f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores when the runs started (a shared machine "
        "inflates every figure, the Rust loops' too).",
        "",
        "| what | from Python | the Rust loop alone | bound (issue 19) |",
        "|---|---|---|---|",
        f"| one `FlightController.step` (mode {mode}) | {us:.2f} us | | 5 us |",
    ]
    lines += [
        f"| `{name}`, 10^6 samples | {ms:.1f} ms | {'' if rust is None else f'{rust:.1f} ms'} | 20 ms |"
        for name, ms, rust in rows
    ]
    table = "\n".join(lines) + "\n"
    print(table)
    if "--no-write" not in sys.argv:
        subprocess.run(
            [sys.executable, str(ROOT / "benches" / "results.py"), "python-bindings", "python python/benches/bench.py"],
            input=table,
            text=True,
            check=True,
        )


if __name__ == "__main__":
    main()
