"""Fly the thesis' circle (figure 5.16) from Python and plot it.

    python python/examples/thesis_circle.py [OUT_DIR]

Runs the circle experiment of thesis chapter 5 through the bindings (the same Rust simulator as
`cargo run --release --example thesis`), prints its summary rows, writes the 3D replay of the
perfect and the realistic low-pass runs (HTML), and, when matplotlib is installed
(`pip install "./python[plot]"`), the x-y plot of both against the reference (PNG). OUT_DIR
defaults to target/python-examples.
"""

import os
import pathlib
import sys

import quad_sim as q


def main() -> int:
    default = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", "target")) / "python-examples"
    out_dir = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else default
    out_dir.mkdir(parents=True, exist_ok=True)

    result = q.thesis_experiment("circle", seed=1)
    for row in result["summary"]["rows"]:
        claim = row["claim"]
        bound = "" if claim is None else ("<= " if claim["at_most"] else ">= ") + f"{claim['bound']:g}"
        value = "n/a" if row["value"] is None else f"{row['value']:.3f}"
        print(f"{row['experiment']:<32} {row['mode']:<10} {row['metric']:<20} {value:>8} {row['unit']:<12} {bound:<8} {row['status']}")

    runs = {run.name + "/" + run.scenario["config"]["mode"]: run for run in result["runs"]}
    perfect = runs["circle_yaw0_low_pass/perfect"]
    realistic = runs["circle_yaw0_low_pass/realistic"]
    html = out_dir / "thesis_circle.html"
    q.write_replay_html(
        html,
        [perfect.to_flight_log("perfect"), realistic.to_flight_log("realistic, low-pass")],
        title="Thesis circle (figure 5.16), yaw 0",
    )
    print(f"replay: {html}")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print('matplotlib is not installed (pip install "./python[plot]"): no plot')
        return 0
    fig, ax = plt.subplots(figsize=(6, 6))
    ref = perfect.log
    ax.plot(ref["ref_x_m"], ref["ref_y_m"], "k--", label="reference")
    for label, run in (("perfect", perfect), ("realistic, low-pass", realistic)):
        log = run.log
        ax.plot(log["x_m"], log["y_m"], label=label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_title("Thesis figure 5.16: circle, radius 0.6 m, 20 s per lap")
    ax.legend()
    png = out_dir / "thesis_circle.png"
    fig.savefig(png, dpi=100)
    print(f"plot: {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
