//! A scenario of your own: build a [`Scenario`] in code, change the models, fly it with
//! [`simulate_with`] and write its CSV.
//!
//! ```text
//! cargo run --example custom_scenario [-- --out DIR]
//! ```
//!
//! The flight: the realistic loop (identified sensor models, the FlightController flying on its
//! own estimates) takes a drone 20 % heavier than the thesis' AR.Drone, with a 50 ms camera
//! latency, around a 0.8 m square at 1 m height, one corner every 5 s. The CSV (one row per
//! recorded sample, the columns of `quad_sim::sim::csv_columns`) goes to
//! `square_heavy_realistic.csv` in `DIR`, by default `custom_scenario/` in Cargo's target
//! directory (`target/`, or `$CARGO_TARGET_DIR`). The same scenario as JSON, for
//! `cargo run --release --example thesis -- --scenario FILE`, is written beside it.
//!
//! CI runs this example (`.ci/run`); the exit status is 1 if the flight diverges or misses a
//! corner by more than 10 cm.

use std::path::PathBuf;
use std::process::ExitCode;

use quad_sim::sim::{
    CAMERA_CENTER_M, GlobalFilter, LocalFilter, MetricsWindow, Models, Reference, Scenario,
    SimConfig, Waypoint, mode_name, simulate_with, tracking_error,
};

fn main() -> ExitCode {
    let mut out = quad_sim::sim::example_target_dir().join("custom_scenario");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match (a.as_str(), args.next()) {
            ("--out", Some(dir)) => out = PathBuf::from(dir),
            _ => {
                eprintln!("usage: custom_scenario [--out DIR]");
                return ExitCode::from(2);
            }
        }
    }

    // The loop: realistic mode, seed 7, a camera that delivers each fix 50 ms late.
    let mut config = SimConfig::realistic(7);
    config.camera_latency_s = 0.05;

    // A 0.8 m square around the centre of the camera's field, a corner every 5 s.
    let [cx, cy] = CAMERA_CENTER_M;
    let half = 0.4;
    let corners = [
        (-half, -half),
        (half, -half),
        (half, half),
        (-half, half),
        (-half, -half),
    ];
    let points = corners
        .iter()
        .enumerate()
        .map(|(i, &(dx, dy))| Waypoint {
            at_s: 5.0 * i as f64,
            x_m: cx + dx,
            y_m: cy + dy,
        })
        .collect();
    let scenario = Scenario {
        name: "square_heavy".to_owned(),
        duration_s: 25.0,
        initial_position_m: [cx - half, cy - half, 1.0],
        initial_yaw_rad: 0.0,
        reference: Reference::Waypoints {
            height_m: 1.0,
            yaw_rad: 0.0,
            points,
        },
        local_filter: LocalFilter::HighPass,
        global_filter: GlobalFilter::Kalman,
        // Judge the tracking once the first leg has started.
        metrics: MetricsWindow { from_s: 1.0 },
        config,
    };

    // The models: the thesis' experiments, on a drone carrying 20 % more mass than it was
    // identified with (the controller is not told).
    let mut models = Models::experiments();
    models.vehicle.mass_kg *= 1.2;

    let run = match simulate_with(&scenario, &models) {
        Ok(run) => run,
        Err(e) => {
            eprintln!("the scenario could not be set up: {e}");
            return ExitCode::FAILURE;
        }
    };
    let stem = format!("{}_{}", scenario.name, mode_name(scenario.config.mode));
    let csv = out.join(format!("{stem}.csv"));
    if let Err(e) = run.write_csv_file(&csv) {
        eprintln!("{}: {e}", csv.display());
        return ExitCode::FAILURE;
    }
    let json = out.join(format!("{stem}.json"));
    if let Err(e) = std::fs::write(&json, scenario.to_json()) {
        eprintln!("{}: {e}", json.display());
        return ExitCode::FAILURE;
    }
    println!(
        "{} samples of {:.1} s in {} (scenario in {})",
        run.samples.len(),
        run.end_time_s,
        csv.display(),
        json.display()
    );
    if !run.completed() {
        eprintln!("the flight diverged: {:?}", run.outcome);
        return ExitCode::FAILURE;
    }
    match tracking_error(&run) {
        Ok(rms_m) => {
            println!("RMS tracking error {rms_m:.3} m (the reference steps at each corner)")
        }
        Err(e) => {
            eprintln!("no tracking error: {e}");
            return ExitCode::FAILURE;
        }
    }
    // Each corner reached: the last sample before the reference moves on lies within 10 cm
    // of the corner (four times the camera's noise; a drone that lost the square is metres off).
    let Reference::Waypoints { points, .. } = &scenario.reference else {
        unreachable!("built as waypoints above");
    };
    for (i, corner) in points.iter().enumerate() {
        let leg_end_s = points
            .get(i + 1)
            .map_or(scenario.duration_s, |next| next.at_s);
        let Some(last) = run.samples.iter().take_while(|s| s.t_s < leg_end_s).last() else {
            continue;
        };
        let miss_m = (last.position_m[0] - corner.x_m).hypot(last.position_m[1] - corner.y_m);
        println!("corner {i} at {:4.1} s: {miss_m:.3} m off", last.t_s);
        if miss_m > 0.1 {
            eprintln!("corner {i} missed by {miss_m:.3} m");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}
