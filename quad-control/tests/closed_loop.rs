//! Closed loop with the quad-dynamics plant (f64, RK4 inside `Model::step`) and true-state
//! feedback: the local controller alone, at 200 Hz.

use approx::assert_relative_eq;
use quad_control::{Estimate, LocalConfig, LocalController, LocalDesign, LocalSetpoint};
use quad_dynamics::{ArDrone, Input, Model, State};

const DT: f64 = 0.005;

fn truth(s: &State) -> Estimate {
    let e = s.euler();
    let w = s.angular_velocity_body_rad_s;
    Estimate {
        roll_rad: e.roll as f32,
        pitch_rad: e.pitch as f32,
        yaw_rad: e.yaw as f32,
        body_rate_rad_s: [w.x as f32, w.y as f32, w.z as f32],
        height_m: s.position_m.z as f32,
        vertical_speed_m_s: s.velocity_earth_m_s().z as f32,
        ..Estimate::default()
    }
}

/// Flies `seconds` from hover at 1 m with the set point; returns the trace of (t, state).
fn fly(setpoint: LocalSetpoint, seconds: f64) -> Vec<(f64, State)> {
    fly_plant(ArDrone::thesis(), setpoint, seconds)
}

/// As [`fly`], with a plant that may differ from the vehicle the gains were designed for.
fn fly_plant(plant: ArDrone, setpoint: LocalSetpoint, seconds: f64) -> Vec<(f64, State)> {
    fly_with(plant, LocalConfig::ardrone(), setpoint, seconds)
}

fn fly_with(
    plant: ArDrone,
    config: LocalConfig,
    setpoint: LocalSetpoint,
    seconds: f64,
) -> Vec<(f64, State)> {
    let model = Model::new(plant).unwrap();
    let mut state = model.hover_state();
    state.position_m.z = 1.0;
    let mut c = LocalController::new(config).unwrap();
    let mut trace = Vec::new();
    let steps = (seconds / DT).round() as usize;
    for k in 0..steps {
        let out = c.update(&setpoint, &truth(&state), DT as f32).unwrap();
        let w = out.motors.map(f64::from);
        state = model.step(&state, &Input::MotorSpeedRadS(w), DT).unwrap();
        trace.push(((k + 1) as f64 * DT, state));
    }
    trace
}

/// Last time the signal was outside `band` around `target`, and the largest excursion beyond
/// the target in the direction of the step (overshoot, as a fraction of the step).
fn settle(trace: &[(f64, f64)], start: f64, target: f64, band: f64) -> (f64, f64) {
    let step = target - start;
    let mut settle_t = 0.0;
    let mut over: f64 = 0.0;
    for &(t, y) in trace {
        if (y - target).abs() > band {
            settle_t = t;
        }
        over = over.max((y - target) / step);
    }
    (settle_t, over)
}

#[test]
fn hover_holds_height_within_1_cm() {
    let sp = LocalSetpoint {
        height_m: 1.0,
        ..LocalSetpoint::default()
    };
    let trace = fly(sp, 10.0);
    let worst = trace
        .iter()
        .map(|(_, s)| (s.position_m.z - 1.0).abs())
        .fold(0.0, f64::max);
    println!("hover: worst height error {worst:.2e} m");
    assert!(worst < 0.01, "height error {worst} m");
    let (_, last) = trace.last().unwrap();
    assert_relative_eq!(last.euler().roll, 0.0, epsilon = 1e-4);
}

/// Worst height error over the whole flight and over its last 10 s (signed mean too), flying
/// drone 2 (436.5 g, 1.4 % heavier) with gains designed for drone 1 (430.5 g): the
/// feed-forward is short by 1.4 % of the weight.
fn heavier_drone(config: LocalConfig) -> (f64, f64, f64) {
    let sp = LocalSetpoint {
        height_m: 1.0,
        ..LocalSetpoint::default()
    };
    let trace = fly_with(ArDrone::thesis_drone_2(), config, sp, 20.0);
    let worst = trace
        .iter()
        .map(|(_, s)| (s.position_m.z - 1.0).abs())
        .fold(0.0, f64::max);
    let late: Vec<f64> = trace
        .iter()
        .filter(|(t, _)| *t > 10.0)
        .map(|(_, s)| s.position_m.z - 1.0)
        .collect();
    let late_worst = late.iter().map(|e| e.abs()).fold(0.0, f64::max);
    let late_mean = late.iter().sum::<f64>() / late.len() as f64;
    (worst, late_worst, late_mean)
}

/// Without a height integrator (`ki = 0`, as thesis 4.1 suggests) the sag on the heavier drone
/// settles where the proportional term makes up the missing thrust,
/// `dm/m g / wn^2 = 0.0137 * 9.81 / 9 = 15 mm` below the set point (linearised; within 5 %).
#[test]
fn hover_with_a_heavier_drone_and_no_integrator_sags_by_the_proportional_offset() {
    let mut config = LocalConfig::ardrone();
    config.height.ki = 0.0;
    let (worst, late, mean) = heavier_drone(config);
    let (m1, m2) = (ArDrone::thesis().mass_kg, ArDrone::thesis_drone_2().mass_kg);
    let predicted = (m2 - m1) / m2 * 9.81 / 9.0;
    println!(
        "heavier drone, no integrator: worst sag {worst:.4} m, after 10 s {late:.4} m \
         (mean {mean:.4} m; predicted -{predicted:.4} m)"
    );
    assert!(mean < 0.0, "sags: {mean} m");
    assert!((-mean - predicted).abs() < 0.05 * predicted, "{mean} m");
    // Settled: no drift or oscillation about the offset after 10 s.
    assert!(late - -mean < 1e-3, "{late} m vs mean {mean} m");
}

/// With the height integrator of `LocalConfig::ardrone` (the design's, active within 5 cm) the
/// same flight is back within 1 mm after 10 s: the integrator takes the missing weight over.
#[test]
fn hover_with_a_heavier_drone_recovers_to_1_mm() {
    let config = LocalConfig::ardrone();
    assert!(config.height.ki > 0.0);
    assert_eq!(
        config,
        LocalConfig::design(&ArDrone::thesis(), &LocalDesign::default()).unwrap()
    );
    let (worst, late, _) = heavier_drone(config);
    println!("heavier drone: worst sag {worst:.4} m, after 10 s within {late:.2e} m");
    // Without the integrator the sag would settle at 15 mm (test above).
    assert!(worst < 0.015, "sag {worst} m");
    assert!(late < 0.001, "late error {late} m");
}

#[test]
fn roll_step_of_15_degrees_settles() {
    let target = 15f64.to_radians();
    let sp = LocalSetpoint {
        height_m: 1.0,
        roll_rad: target as f32,
        ..LocalSetpoint::default()
    };
    let trace = fly(sp, 2.0);
    let roll: Vec<(f64, f64)> = trace.iter().map(|(t, s)| (*t, s.euler().roll)).collect();
    // 2 % band.
    let (t_settle, overshoot) = settle(&roll, 0.0, target, 0.02 * target);
    println!(
        "roll step: 2 % settling {t_settle:.3} s, overshoot {:.1} %",
        overshoot * 100.0
    );
    assert!(t_settle < 0.8, "roll settles in {t_settle} s");
    assert!(overshoot < 0.10, "roll overshoot {overshoot}");
    // The tilt compensation holds the height while tilted (the drone accelerates sideways).
    let worst_h = trace
        .iter()
        .map(|(_, s)| (s.position_m.z - 1.0).abs())
        .fold(0.0, f64::max);
    println!("roll step: worst height error {worst_h:.3} m");
    assert!(
        worst_h < 0.05,
        "height error during the roll step {worst_h} m"
    );
}

#[test]
fn height_step_of_half_a_metre_settles() {
    let sp = LocalSetpoint {
        height_m: 1.5,
        ..LocalSetpoint::default()
    };
    let trace = fly(sp, 6.0);
    let h: Vec<(f64, f64)> = trace.iter().map(|(t, s)| (*t, s.position_m.z)).collect();
    // 2 % of the step (1 cm).
    let (t_settle, overshoot) = settle(&h, 1.0, 1.5, 0.01);
    println!(
        "height step: 2 % settling {t_settle:.3} s, overshoot {:.1} %",
        overshoot * 100.0
    );
    assert!(t_settle < 3.0, "height settles in {t_settle} s");
    assert!(overshoot < 0.10, "height overshoot {overshoot}");
}

/// The physical allocation (thrust in N, torques in N m through the allocation matrix) flies the
/// same steps as the thesis' rotor-speed mixing.
#[test]
fn physical_allocation_flies_the_same_steps() {
    let config = LocalConfig::design_physical(&ArDrone::thesis(), &LocalDesign::default()).unwrap();
    let target = 15f64.to_radians();
    let sp = LocalSetpoint {
        height_m: 1.5,
        roll_rad: target as f32,
        ..LocalSetpoint::default()
    };
    let trace = fly_with(ArDrone::thesis(), config, sp, 4.0);
    let roll: Vec<(f64, f64)> = trace.iter().map(|(t, s)| (*t, s.euler().roll)).collect();
    let (t_roll, over_roll) = settle(&roll, 0.0, target, 0.02 * target);
    let h: Vec<(f64, f64)> = trace.iter().map(|(t, s)| (*t, s.position_m.z)).collect();
    let (t_h, over_h) = settle(&h, 1.0, 1.5, 0.01);
    println!(
        "physical: roll 2 % in {t_roll:.3} s ({:.1} %), height 1 cm in {t_h:.3} s ({:.1} %)",
        over_roll * 100.0,
        over_h * 100.0
    );
    assert!(t_roll < 0.8 && over_roll < 0.10);
    assert!(t_h < 3.0 && over_h < 0.10);
}
