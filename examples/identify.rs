//! Identifies the thrust coefficient `k_T`, the motor time constant `tau`, the rotor drag
//! coefficients `mu_x`, `mu_y` and the flapping moment coefficient `k_m` from a flight log,
//! each with its standard error (method: `quad_sim::ident`).
//!
//! ```text
//! cargo run --release --example identify                  # a simulated flight, as the driver logs it
//! cargo run --release --example identify -- LOG.csv       # a driver navlog.csv, or a simulator run CSV
//! cargo run --release --example identify -- --ideal       # the simulated flight with ideal sensors
//! ```
//!
//! Without a file it flies the documented excitation (`quad_sim::ident::excitation_scenario`:
//! 60 s of +-6 degree roll and pitch PRBS and +-0.3 m height steps) in the realistic simulator
//! with air resistance, a 30 ms motor lag (the thesis identifies none; this one is chosen to
//! be identified) and the thesis' sensor noise, writes the driver's `navlog.csv` of that flight
//! into `identify/` in Cargo's target directory, reads it back as a driver log is read, and
//! identifies from it, printing the simulator's true values beside the estimates. On a
//! navlog it also runs our attitude filters on the logged sensors beside the driver's own
//! estimates (RMS difference per channel).

use std::path::PathBuf;
use std::time::Instant;

use quad_sim::ident::{
    IdentConfig, Identified, ParameterEstimate, compare_estimators, excitation_scenario, identify,
    read_ident_csv_file,
};
use quad_sim::replay::read_navlog_file;
use quad_sim::sim::{BankConfig, CsvFormat, Models, SimConfig, example_target_dir, simulate_with};

/// The motor time constant the simulated flight flies with, s.
const SIM_MOTOR_TAU_S: f64 = 0.03;

fn main() -> Result<(), Box<dyn core::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ideal = args.iter().any(|a| a == "--ideal");
    let file = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from);
    let config = IdentConfig::default();
    let (path, truth) = match file {
        Some(p) => (p, None),
        None => {
            let mut models = Models::experiments();
            models.vehicle.motor_time_constant_s = Some(SIM_MOTOR_TAU_S);
            if ideal {
                models.ideal_sensors();
            }
            let scenario = excitation_scenario(SimConfig::realistic(1), 60.0, 1);
            let run = simulate_with(&scenario, &models)?;
            if !run.completed() {
                return Err(
                    format!("the excitation flight did not complete: {:?}", run.outcome).into(),
                );
            }
            let dir = example_target_dir().join("identify");
            std::fs::create_dir_all(&dir)?;
            let path = dir.join("excitation_navlog.csv");
            let mut out = std::io::BufWriter::new(std::fs::File::create(&path)?);
            run.write_csv_format(&mut out, CsvFormat::DriverNavlog)?;
            drop(out);
            println!(
                "flew {} s of the excitation ({} sensors), its navlog: {}",
                scenario.duration_s,
                if ideal { "ideal" } else { "noisy" },
                path.display()
            );
            let air = models.air_resistance;
            let truth = [
                models.vehicle.motor_thrust_coefficient(),
                SIM_MOTOR_TAU_S,
                air.rotor_drag_x_n_s2_per_m_rad,
                air.rotor_drag_y_n_s2_per_m_rad,
                air.flapping_moment_n_m_s2_per_m_rad,
            ];
            (path, Some(truth))
        }
    };
    let samples = read_ident_csv_file(&path)?;
    let start = Instant::now();
    let fit = identify(&samples, &config)?;
    let wall_s = start.elapsed().as_secs_f64();
    print_fit(&fit, truth);
    println!(
        "{} samples in {} windows of {} s, identified in {:.3} s of wall time",
        fit.samples, fit.windows, config.window_s, wall_s
    );
    match read_navlog_file(&path) {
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

fn print_fit(fit: &Identified, truth: Option<[f64; 5]>) {
    let rows: [(&str, &str, ParameterEstimate); 5] = [
        ("k_T", "N s^2/rad^2", fit.thrust_coefficient_n_s2),
        ("tau", "s", fit.motor_time_constant_s),
        ("mu_x", "N s^2/(m rad)", fit.rotor_drag_x_n_s2_per_m_rad),
        ("mu_y", "N s^2/(m rad)", fit.rotor_drag_y_n_s2_per_m_rad),
        (
            "k_m",
            "N m s^2/(m rad)",
            fit.flapping_moment_n_m_s2_per_m_rad,
        ),
    ];
    for (i, (name, unit, p)) in rows.iter().enumerate() {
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
