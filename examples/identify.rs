//! Identifies the thrust coefficient `k_T`, the motor time constant `tau`, the rotor drag
//! coefficients `mu_x`, `mu_y` and the flapping moment coefficient `k_m` from a flight log,
//! each with its standard error (method: `quad_sim::ident`).
//!
//! ```text
//! cargo run --release --example identify                  # a simulated flight, as the driver logs it
//! cargo run --release --example identify -- LOG.csv       # a driver navlog.csv, or a simulator run CSV
//! cargo run --release --example identify -- --ideal       # the simulated flight with ideal sensors
//! cargo run --release --example identify -- --seeds 16    # 16 noisy flights: bias, spread, standard errors
//! ```
//!
//! `--seeds N` flies the excitation with N seeds (noise and sequence) and prints, per parameter,
//! the mean error, the spread (sample standard deviation) of the estimates and the mean
//! standard error the identification reported: with honest standard errors the spread and the
//! mean standard error agree.
//!
//! Without a file it flies the documented excitation (`quad_sim::ident::excitation_scenario`:
//! 60 s of +-6 degree roll and pitch PRBS and +-0.3 m height steps) in the realistic simulator
//! with air resistance, a 30 ms motor lag (the thesis identifies none; this one is chosen to
//! be identified) and the thesis' sensor noise, writes the driver's `navlog.csv` of that flight
//! into `identify/` in Cargo's target directory, reads it back as a driver log is read, and
//! identifies from it, printing the simulator's true values beside the estimates. On a
//! navlog it also runs our attitude filters on the logged sensors beside the driver's own
//! estimates (RMS difference per channel).

use std::path::{Path, PathBuf};
use std::time::Instant;

use quad_sim::ident::{
    IdentConfig, Identified, ParameterEstimate, compare_estimators, excitation_scenario, identify,
    read_ident_csv_file, samples_from_run,
};
use quad_sim::replay::read_navlog_file;
use quad_sim::sim::{
    BankConfig, CsvFormat, Models, Run, SimConfig, example_target_dir, simulate_with,
};

/// The motor time constant the simulated flight flies with, s.
const SIM_MOTOR_TAU_S: f64 = 0.03;

/// The parameters, in the order of every array below.
const NAMES: [&str; 5] = ["k_T", "tau", "mu_x", "mu_y", "k_m"];

/// The simulator's models for the excitation flight: the experiments' models (air resistance
/// `AirResistance::ar_drone_estimate`) with the motor lag, and ideal sensors when asked.
fn flight_models(ideal: bool) -> Models {
    let mut models = Models::experiments();
    models.vehicle.motor_time_constant_s = Some(SIM_MOTOR_TAU_S);
    if ideal {
        models.ideal_sensors();
    }
    models
}

/// The parameters the simulator flies with.
fn true_values(models: &Models) -> [f64; 5] {
    let air = models.air_resistance;
    [
        models.vehicle.motor_thrust_coefficient(),
        SIM_MOTOR_TAU_S,
        air.rotor_drag_x_n_s2_per_m_rad,
        air.rotor_drag_y_n_s2_per_m_rad,
        air.flapping_moment_n_m_s2_per_m_rad,
    ]
}

fn estimates(fit: &Identified) -> [ParameterEstimate; 5] {
    [
        fit.thrust_coefficient_n_s2,
        fit.motor_time_constant_s,
        fit.rotor_drag_x_n_s2_per_m_rad,
        fit.rotor_drag_y_n_s2_per_m_rad,
        fit.flapping_moment_n_m_s2_per_m_rad,
    ]
}

/// The 60 s excitation flight with `seed`.
fn excitation_flight(models: &Models, seed: u64) -> Result<Run, Box<dyn core::error::Error>> {
    let scenario = excitation_scenario(SimConfig::realistic(seed), 60.0, seed);
    let run = simulate_with(&scenario, models)?;
    if !run.completed() {
        return Err(format!(
            "seed {seed}: the flight did not complete: {:?}",
            run.outcome
        )
        .into());
    }
    Ok(run)
}

/// `--seeds N`: bias, spread and mean standard error over N noisy flights.
fn seeds(n: u64) -> Result<(), Box<dyn core::error::Error>> {
    let models = flight_models(false);
    let truth = true_values(&models);
    let mut values: Vec<[ParameterEstimate; 5]> = Vec::new();
    for seed in 1..=n {
        let run = excitation_flight(&models, seed)?;
        let fit = identify(&samples_from_run(&run), &IdentConfig::default())?;
        values.push(estimates(&fit));
    }
    let count = values.len() as f64;
    println!("{n} noisy 60 s excitation flights (seeds 1..={n}), relative to the true values:");
    for (i, name) in NAMES.iter().enumerate() {
        let mean = values.iter().map(|v| v[i].value).sum::<f64>() / count;
        let var = values
            .iter()
            .map(|v| (v[i].value - mean).powi(2))
            .sum::<f64>()
            / (count - 1.0);
        let se = values.iter().map(|v| v[i].std_error).sum::<f64>() / count;
        let pct = |x: f64| 100.0 * x / truth[i];
        println!(
            "{name:<5} mean error {:+.4} %, spread {:.4} %, mean standard error {:.4} %",
            pct(mean - truth[i]),
            pct(var.sqrt()),
            pct(se)
        );
    }
    Ok(())
}

/// Flies the excitation and writes its navlog; returns the file and the true values.
fn simulated_navlog(ideal: bool) -> Result<(PathBuf, [f64; 5]), Box<dyn core::error::Error>> {
    let models = flight_models(ideal);
    let run = excitation_flight(&models, 1)?;
    let dir = example_target_dir().join("identify");
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("excitation_navlog.csv");
    let mut out = std::io::BufWriter::new(std::fs::File::create(&path)?);
    run.write_csv_format(&mut out, CsvFormat::DriverNavlog)?;
    drop(out);
    let sensors = if ideal { "ideal" } else { "noisy" };
    println!(
        "flew {} s of the excitation ({sensors} sensors), its navlog: {}",
        run.scenario.duration_s,
        path.display()
    );
    Ok((path, true_values(&models)))
}

fn identify_file(path: &Path, truth: Option<[f64; 5]>) -> Result<(), Box<dyn core::error::Error>> {
    let config = IdentConfig::default();
    let samples = read_ident_csv_file(path)?;
    let start = Instant::now();
    let fit = identify(&samples, &config)?;
    let wall_s = start.elapsed().as_secs_f64();
    print_fit(&fit, truth);
    println!(
        "{} samples in {} windows of {} s, identified in {:.3} s of wall time",
        fit.samples, fit.windows, config.window_s, wall_s
    );
    match read_navlog_file(path) {
        Ok(log) => {
            let cmp = compare_estimators(&log, &BankConfig::default(), 1.0)?;
            println!(
                "our filters on the logged sensors, RMS difference to the log's own estimates:"
            );
            println!("{cmp}");
        }
        Err(_) => println!("(not a navlog: no driver estimates to compare our filters with)"),
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn core::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--seeds") {
        let n = args
            .get(i + 1)
            .and_then(|v| v.parse().ok())
            .filter(|n| *n >= 2);
        return seeds(n.ok_or("--seeds takes a number of flights, at least 2")?);
    }
    match args.iter().find(|a| !a.starts_with("--")) {
        Some(file) => identify_file(Path::new(file), None),
        None => {
            let (path, truth) = simulated_navlog(args.iter().any(|a| a == "--ideal"))?;
            identify_file(&path, Some(truth))
        }
    }
}

fn print_fit(fit: &Identified, truth: Option<[f64; 5]>) {
    let units = [
        "N s^2/rad^2",
        "s",
        "N s^2/(m rad)",
        "N s^2/(m rad)",
        "N m s^2/(m rad)",
    ];
    for (i, p) in estimates(fit).iter().enumerate() {
        let (name, unit) = (NAMES[i], units[i]);
        let rel = 100.0 * p.relative_std_error();
        match truth {
            Some(t) => println!(
                "{name:<5} {p}  ({rel:.2} %)  {unit:<16} true {:.5e}, error {:+.4} %",
                t[i],
                100.0 * (p.value - t[i]) / t[i]
            ),
            None => println!("{name:<5} {p}  ({rel:.2} %)  {unit}"),
        }
    }
}
