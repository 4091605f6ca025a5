//! The identification's round trip through the simulator: the documented excitation flown in
//! the realistic loop with air resistance and a motor lag, logged as the driver logs it, read
//! back and identified.

use quad_sim::ident::{IdentConfig, Identified, excitation_scenario, identify, read_ident_csv};
use quad_sim::sim::{CsvFormat, Models, SimConfig, simulate_with};

/// The motor time constant the round trip flies with, s (the thesis identifies none).
const TAU_S: f64 = 0.03;

fn models(noisy: bool) -> Models {
    let mut m = Models::experiments();
    m.vehicle.motor_time_constant_s = Some(TAU_S);
    if !noisy {
        m.ideal_sensors();
    }
    m
}

/// Flies 60 s of the excitation, writes its navlog, reads it back and identifies.
fn round_trip(noisy: bool, seed: u64) -> (Identified, Models) {
    round_trip_in_wind(noisy, seed, [0.0; 3])
}

/// As [`round_trip`], in a constant wind (earth frame, m/s).
fn round_trip_in_wind(noisy: bool, seed: u64, wind_m_s: [f64; 3]) -> (Identified, Models) {
    let models = models(noisy);
    let mut scenario = excitation_scenario(SimConfig::realistic(seed), 60.0, seed);
    scenario.config.wind.constant_m_s = wind_m_s;
    let run = simulate_with(&scenario, &models).unwrap();
    assert!(run.completed(), "{:?}", run.outcome);
    let mut text = Vec::new();
    run.write_csv_format(&mut text, CsvFormat::DriverNavlog)
        .unwrap();
    let samples = read_ident_csv(&text[..]).unwrap();
    (identify(&samples, &IdentConfig::default()).unwrap(), models)
}

fn errors(fit: &Identified, m: &Models) -> [(&'static str, f64, f64); 5] {
    let air = m.air_resistance;
    let row = |name, p: quad_sim::ident::ParameterEstimate, truth: f64| {
        (name, (p.value - truth) / truth, p.std_error / truth)
    };
    [
        row(
            "k_T",
            fit.thrust_coefficient_n_s2,
            m.vehicle.motor_thrust_coefficient(),
        ),
        row("tau", fit.motor_time_constant_s, TAU_S),
        row(
            "mu_x",
            fit.rotor_drag_x_n_s2_per_m_rad,
            air.rotor_drag_x_n_s2_per_m_rad,
        ),
        row(
            "mu_y",
            fit.rotor_drag_y_n_s2_per_m_rad,
            air.rotor_drag_y_n_s2_per_m_rad,
        ),
        row(
            "k_m",
            fit.flapping_moment_n_m_s2_per_m_rad,
            air.flapping_moment_n_m_s2_per_m_rad,
        ),
    ]
}

/// Prints each parameter's error and standard error and checks the error against `bound`
/// (relative), and, when `honest`, against 4 standard errors (with unbiased estimates and
/// right standard errors a miss beyond 4 of them has a chance below 1e-4).
fn check(fit: &Identified, m: &Models, bound: f64, honest: bool) {
    for (name, err, se) in errors(fit, m) {
        println!(
            "{name}: error {:+.4} %, standard error {:.4} %",
            100.0 * err,
            100.0 * se
        );
        assert!(err.abs() < bound, "{name}: {err}");
        assert!(
            !honest || err.abs() < 4.0 * se,
            "{name}: error {err} against standard error {se}"
        );
    }
}

#[test]
fn noisy_flight_within_five_percent() {
    let (fit, m) = round_trip(true, 11);
    check(&fit, &m, 0.05, true);
}

#[test]
fn flight_without_sensor_noise_within_half_a_percent() {
    // Without noise the standard errors are near zero and the error is the model's rounding
    // and the simulator's integration: only the bound is checked.
    let (fit, m) = round_trip(false, 12);
    check(&fit, &m, 0.005, false);
}

#[test]
fn constant_wind_is_absorbed() {
    // A constant wind shifts the air-relative velocity by a constant in the earth frame, which
    // the start velocity of each kinematic window absorbs: the drag still comes out within the
    // noisy bound and its standard errors.
    let (fit, m) = round_trip_in_wind(true, 13, [2.0, -1.0, 0.0]);
    check(&fit, &m, 0.05, true);
}
