//! Every experiment of the thesis' chapter 5, in one command:
//!
//! ```text
//! cargo run --release --example thesis [-- --out DIR] [--seed N] [--monte-carlo N]
//! cargo run --release --example thesis -- --scenario my_flight.json [--out DIR]
//! ```
//!
//! Writes a CSV per run, an SVG per thesis figure, 3D replays (HTML, GIF) and `summary.json`
//! into `thesis/` in Cargo's target directory (`target/thesis/`, or `$CARGO_TARGET_DIR/thesis/`
//! when that is set; the folder is printed at the start) or into `DIR`, and prints the summary
//! table. Each row has a status: `passed` or `FAILED` for a row checked against a claim of the
//! thesis, `observation` for a figure the thesis does not bound (such as the realistic roll
//! step's overshoot). The exit status is 0 unless a run could not be set up or a file could not
//! be written. `--monte-carlo N` sets the seeds of the Monte Carlo batches (default 1000).
//!
//! With `--scenario FILE` it flies one scenario file instead (JSON, the format of
//! `quad_sim::sim::Scenario::to_json`; a missing or non-physical value is refused with the field's
//! name) and writes its CSV.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use quad_sim::sim::{
    Outcome, Reference, Scenario, ThesisOptions, circle_metrics, run_all, simulate,
};
use quad_sim::sim::{local_step_metrics, mode_name, tracking_error};

fn main() -> ExitCode {
    let mut options = ThesisOptions {
        out_dir: quad_sim::sim::example_target_dir().join("thesis"),
        ..ThesisOptions::default()
    };
    let mut scenario_file: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| {
            args.next().unwrap_or_else(|| {
                eprintln!("{name} needs a value");
                std::process::exit(2)
            })
        };
        let parse = |name: &str, v: String| -> u64 {
            v.parse().unwrap_or_else(|_| {
                eprintln!("{name}: not a number: {v}");
                std::process::exit(2)
            })
        };
        match a.as_str() {
            "--out" => options.out_dir = PathBuf::from(value("--out")),
            "--scenario" => scenario_file = Some(PathBuf::from(value("--scenario"))),
            "--seed" => options.seed = parse("--seed", value("--seed")),
            "--monte-carlo" => {
                options.monte_carlo_seeds = parse("--monte-carlo", value("--monte-carlo"));
            }
            "-h" | "--help" => {
                println!("usage: thesis [--out DIR] [--seed N] [--monte-carlo SEEDS]");
                println!("       thesis --scenario FILE.json [--out DIR]");
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("unknown argument `{other}` (try --help)");
                return ExitCode::from(2);
            }
        }
    }
    if let Some(file) = scenario_file {
        return fly_file(&file, &options.out_dir);
    }
    println!("writing into {}", options.out_dir.display());
    let start = Instant::now();
    let summary = match run_all(&options, |stage| {
        println!("[{:6.1} s] {stage}", start.elapsed().as_secs_f64());
    }) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!();
    print!("{}", summary.to_table());
    println!();
    println!(
        "{} rows, {} claims failed; CSVs, SVGs, replays and summary.json in {} ({:.1} s)",
        summary.rows.len(),
        summary.failures(),
        options.out_dir.display(),
        start.elapsed().as_secs_f64()
    );
    ExitCode::SUCCESS
}

/// Fly one scenario file, write its CSV, print how it went.
fn fly_file(file: &std::path::Path, out_dir: &std::path::Path) -> ExitCode {
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let scenario = match Scenario::from_json(&text) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let start = Instant::now();
    let run = match simulate(&scenario) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let path = out_dir.join(format!(
        "{}_{}.csv",
        scenario.name,
        mode_name(scenario.config.mode)
    ));
    if let Err(e) = run.write_csv_file(&path) {
        eprintln!("{}: {e}", path.display());
        return ExitCode::FAILURE;
    }
    match &run.outcome {
        Outcome::Completed => println!(
            "{}: completed {:.1} s in {wall:.2} s; {} samples in {}",
            scenario.name,
            run.end_time_s,
            run.samples.len(),
            path.display()
        ),
        Outcome::Diverged(d) => println!(
            "{}: {d}; samples up to then in {}",
            scenario.name,
            path.display()
        ),
    }
    match &scenario.reference {
        Reference::Circle { .. } => {
            if let Ok((radial, rms)) = circle_metrics(&run) {
                println!(
                    "  RMS radial error {radial:.2} % of the radius, RMS tracking error {rms:.3} m"
                );
            }
        }
        Reference::Waypoints { .. } | Reference::Square { .. } | Reference::FigureEight { .. } => {
            if let Ok(e) = tracking_error(&run) {
                println!("  RMS tracking error {e:.3} m");
            }
        }
        Reference::Local { .. } => {
            for (at, target, m) in local_step_metrics(&run, 3, 0.02) {
                if let Ok(m) = m {
                    println!(
                        "  height step at {at} s to {target} m: rise {:?} s, overshoot {:.1} %, settling (2 cm) {:?} s",
                        m.rise_time_s, m.overshoot_pct, m.settling_time_s
                    );
                }
            }
        }
        Reference::AtRest => {}
    }
    ExitCode::SUCCESS
}
