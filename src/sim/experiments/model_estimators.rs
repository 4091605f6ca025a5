//! The model-based estimators of issue 17 (the thesis' chapter 7) on simulated flights with
//! drag: velocity from the rotor drag without camera fixes (in still air and in wind), the wind
//! with fixes and the ground velocity through a camera outage, and attitude from the input
//! torque. The estimators run on the recorded sensors at the IMU rate, beside the flight (they
//! do not fly it: the FlightController does not offer them yet).

use nalgebra::Vector3;
use quad_dynamics::{AirResistance, ArDrone, EulerAngles};
use quad_estimators::{
    AccelTilt, DragReading, DragSample, DragVelocityConfig, DragVelocityFilter,
    TorqueAttitudeComplementary, TorqueAttitudeConfig, TorqueAttitudeKalman, TorqueAttitudeSample,
    WindPositionConfig, WindPositionFilter,
};

use super::{ExperimentOutput, Figure, fly, mode_name};
use crate::sim::engine::SimError;
use crate::sim::plot::{Panel, Series};
use crate::sim::record::{Run, Sample};
use crate::sim::scenario::{
    CAMERA_CENTER_M, GlobalFilter, HOVER_HEIGHT_M, LocalFilter, MetricsWindow, Reference, Scenario,
};
use crate::sim::summary::{Claim, SummaryRow};
use crate::sim::{SimConfig, WindConfig};

/// The IMU rate the runs record at, Hz: every sample the estimators would see.
const RATE_HZ: f64 = 200.0;

/// A realistic run recording every IMU sample.
fn realistic(name: &str, seed: u64, reference: Reference, duration_s: f64) -> Scenario {
    let [cx, cy] = CAMERA_CENTER_M;
    let mut config = SimConfig::realistic(seed);
    config.record_rate_hz = RATE_HZ;
    Scenario {
        name: name.to_owned(),
        duration_s,
        initial_position_m: [cx, cy, HOVER_HEIGHT_M],
        initial_yaw_rad: 0.0,
        reference,
        local_filter: LocalFilter::HighPass,
        global_filter: GlobalFilter::LowPass,
        metrics: MetricsWindow { from_s: 0.0 },
        config,
    }
}

/// Where the drag filter's roll and pitch come from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Attitude {
    /// The flight's own estimate (the thesis' high-pass filter): it loses a held tilt.
    Flown,
    /// The filter bank's Kalman filter (4.16-4.24), which the accelerometer keeps on a held
    /// tilt (in steady flight through wind the drag it reads balances the tilt's gravity share).
    BankKalman,
}

/// A hover over the camera's centre.
fn hover() -> Reference {
    let [cx, cy] = CAMERA_CENTER_M;
    Reference::Waypoints {
        height_m: HOVER_HEIGHT_M,
        yaw_rad: 0.0,
        points: vec![crate::sim::Waypoint {
            at_s: 0.0,
            x_m: cx,
            y_m: cy,
        }],
    }
}

/// The sensors of one sample as the drag filter takes them, with the flight's attitude and
/// `rotor_speed_sum_rad_s`, the sum of the command in force over the interval that ends at the
/// sample: the previous sample's (a sample records the command computed from its own sensors,
/// which the rotors only turn at afterwards).
fn drag_sample(s: &Sample, rotor_speed_sum_rad_s: f64, dt: f32) -> DragSample {
    drag_sample_with(s, rotor_speed_sum_rad_s, dt, Attitude::Flown)
}

fn drag_sample_with(
    s: &Sample,
    rotor_speed_sum_rad_s: f64,
    dt: f32,
    attitude: Attitude,
) -> DragSample {
    let roll_pitch_rad = match attitude {
        Attitude::Flown => [s.est_euler_rad[0] as f32, s.est_euler_rad[1] as f32],
        Attitude::BankKalman => [s.bank_roll_rad[3] as f32, s.bank_pitch_rad[3] as f32],
    };
    DragSample {
        accel_m_s2: s.accel_m_s2.map(|a| a as f32),
        roll_pitch_rad,
        body_rate_rad_s: s.gyro_rad_s.map(|w| w as f32),
        vertical_speed_m_s: s.est_velocity_m_s[2] as f32,
        rotor_speed_sum_rad_s: rotor_speed_sum_rad_s as f32,
        dt_s: dt,
    }
}

/// The true body-frame air-relative horizontal velocity (u, v) of a sample in `wind_m_s`.
fn true_air_velocity_body(s: &Sample, wind_m_s: [f64; 3]) -> [f64; 2] {
    let [r, p, y] = s.euler_rad;
    let rot = EulerAngles::new(r, p, y).rotation_matrix();
    let v = Vector3::from(s.velocity_m_s) - Vector3::from(wind_m_s);
    let b = rot.transpose() * v;
    [b.x, b.y]
}

/// RMS of the errors in `e` (pairs), over the samples whose time lies in `[from, to)`.
fn rms_between(t: &[f64], e: &[[f64; 2]], from: f64, to: f64) -> f64 {
    let (mut sq, mut n) = (0.0, 0usize);
    for (t, e) in t.iter().zip(e) {
        if *t >= from && *t < to {
            sq += e[0] * e[0] + e[1] * e[1];
            n += 1;
        }
    }
    (sq / n.max(1) as f64).sqrt()
}

/// Velocity without any fix on one run in the constant `wind_m_s`: the drag filter's error
/// against the true air-relative velocity (body frame), and the plain integral of the
/// accelerometer (rotated by the estimated attitude, gravity removed) against the true ground
/// velocity beside it.
fn velocity_errors(
    run: &Run,
    wind_m_s: [f64; 3],
    attitude: Attitude,
) -> (Vec<f64>, Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let dt = (1.0 / RATE_HZ) as f32;
    let mut f = DragVelocityFilter::new(DragVelocityConfig::default()).expect("default config");
    let mut integral = [0.0f64; 2];
    let (mut t, mut drag, mut plain) = (Vec::new(), Vec::new(), Vec::new());
    let mut previous_sum = None;
    for s in run.samples.iter().filter(|s| s.t_s >= 0.0) {
        let truth = true_air_velocity_body(s, wind_m_s);
        let sum = previous_sum.replace(s.motor_command_rad_s.iter().sum::<f64>());
        let Some(sum) = sum else { continue };
        let Ok(est) = f.update(&drag_sample_with(s, sum, dt, attitude)) else {
            continue;
        };
        let [r, p, y] = s.est_euler_rad;
        let rot = EulerAngles::new(r, p, y).rotation_matrix();
        let a = rot * Vector3::from(s.accel_m_s2);
        integral[0] += a.x * f64::from(dt);
        integral[1] += a.y * f64::from(dt);
        let v = s.velocity_m_s;
        t.push(s.t_s);
        drag.push([f64::from(est[0]) - truth[0], f64::from(est[1]) - truth[1]]);
        plain.push([integral[0] - v[0], integral[1] - v[1]]);
    }
    (t, drag, plain)
}

/// Issue 17's velocity claim: over `seeds` 60 s realistic flights with drag, flying a figure
/// eight at up to 1 m/s, the drag filter's horizontal (air-relative, body frame) velocity error
/// without any camera fix; in still air (`wind_m_s` zero, experiment `model_velocity_no_fix`,
/// on the flight's own attitude estimate) and in a constant wind
/// (`model_velocity_no_fix_wind`), where drag measures only the air-relative velocity and the
/// drone holds a tilt against it, which the flight's high-pass attitude loses: there the
/// filter takes the bank's Kalman attitude ([`Attitude::BankKalman`]). The first seed's errors
/// go to `figure`.
fn velocity_without_fixes(
    out: &mut ExperimentOutput,
    seeds: u64,
    wind_m_s: [f64; 3],
    figure: &mut Vec<Panel>,
) -> Result<(), SimError> {
    let still = wind_m_s == [0.0; 3];
    let exp = if still {
        "model_velocity_no_fix"
    } else {
        "model_velocity_no_fix_wind"
    };
    let [cx, cy] = CAMERA_CENTER_M;
    let eight = Reference::FigureEight {
        center_x_m: cx,
        center_y_m: cy,
        half_length_m: 0.6,
        half_width_m: 0.3,
        peak_speed_m_s: 1.0,
        height_m: HOVER_HEIGHT_M,
        yaw_rad: 0.0,
        start_s: 1.0,
    };
    let (mut worst, mut first_sq, mut last_sq, mut plain_sq) = (0.0f64, 0.0, 0.0, 0.0);
    let mut runs = 0;
    for seed in 1..=seeds {
        let mut scenario = realistic(exp, seed, eight.clone(), 60.0);
        scenario.config.wind = WindConfig {
            constant_m_s: wind_m_s,
            ..WindConfig::default()
        };
        let run = fly(out, &scenario)?;
        let attitude = if still {
            Attitude::Flown
        } else {
            Attitude::BankKalman
        };
        let (t, drag, plain) = velocity_errors(&run, wind_m_s, attitude);
        worst = worst.max(rms_between(&t, &drag, 0.0, 60.0));
        first_sq += rms_between(&t, &drag, 0.0, 10.0).powi(2);
        last_sq += rms_between(&t, &drag, 50.0, 60.0).powi(2);
        plain_sq += rms_between(&t, &plain, 50.0, 60.0).powi(2);
        runs += 1;
        if seed == 1 {
            let x = |e: &[[f64; 2]]| e.iter().map(|e| e[0]).collect::<Vec<_>>();
            figure.push(Panel {
                title: format!(
                    "{exp}: velocity error along body x without fixes (seed 1{})",
                    if still { ", still air" } else { ", 2 m/s wind" }
                ),
                x_label: "t [s]".to_owned(),
                y_label: "error [m/s]".to_owned(),
                series: vec![
                    Series::new("DragVelocityFilter (air-relative)", &t, &x(&drag)),
                    Series::new("accelerometer integral (ground)", &t, &x(&plain)),
                ],
                equal_axes: false,
            });
            out.runs.push(run);
        }
    }
    let mode = mode_name(crate::sim::Mode::Realistic);
    out.rows.push(
        SummaryRow::new(exp, mode, "worst_rms_velocity_error", worst, "m/s")
            .with_claim(Claim::at_most(0.15)),
    );
    out.rows.push(
        SummaryRow::new(
            exp,
            mode,
            "last_10s_over_first_10s",
            (last_sq / first_sq).sqrt(),
            "ratio",
        )
        .with_claim(Claim::at_most(1.2)),
    );
    out.rows.push(SummaryRow::new(
        exp,
        mode,
        "accelerometer_integral_rms_error_last_10s",
        (plain_sq / f64::from(runs)).sqrt(),
        "m/s",
    ));
    Ok(())
}

/// When the camera outage of [`wind_with_fixes`] starts and how long it lasts, s (within its
/// 25 s hover).
const OUTAGE_START_S: f64 = 20.0;
const OUTAGE_S: f64 = 3.0;

/// Issue 17's wind claim: hovering in a constant 2 m/s wind along x with camera fixes at
/// 30 Hz, the wind estimate after 20 s; then a 3 s camera outage (the filter is given no fix,
/// the flight keeps its own), through which the ground velocity is the drag filter's
/// air-relative velocity plus the held wind.
fn wind_with_fixes(out: &mut ExperimentOutput, seed: u64) -> Result<(), SimError> {
    let wind = [2.0, 0.0, 0.0];
    let mut scenario = realistic("model_wind", seed, hover(), 25.0);
    scenario.config.wind = WindConfig {
        constant_m_s: wind,
        ..WindConfig::default()
    };
    let run = fly(out, &scenario)?;
    let dt = (1.0 / RATE_HZ) as f32;
    let mut drag = DragVelocityFilter::new(DragVelocityConfig::default()).expect("default");
    let mut position = WindPositionFilter::new(WindPositionConfig::default()).expect("default");
    let mut fixes = 0;
    let mut started = false;
    let mut error_at_20 = f64::NAN;
    let (mut outage_sq, mut outage_n, mut outage_drift) = (0.0f64, 0usize, f64::NAN);
    let mut previous_sum = None;
    for s in run.samples.iter().filter(|s| s.t_s >= 0.0) {
        let sum = previous_sum.replace(s.motor_command_rad_s.iter().sum::<f64>());
        let Some(sum) = sum else { continue };
        if drag.update(&drag_sample(s, sum, dt)).is_err() {
            continue;
        }
        let air = drag.air_velocity_earth_m_s(
            [s.est_euler_rad[0] as f32, s.est_euler_rad[1] as f32],
            s.est_euler_rad[2] as f32,
            s.est_velocity_m_s[2] as f32,
        );
        let Ok(air) = air else { continue };
        if !started {
            // Start at the first fix's position, the wind unknown.
            if s.camera_fixes == 0 {
                continue;
            }
            started = true;
            fixes = s.camera_fixes;
        }
        let _ = position.predict(air, dt);
        // The outage starts right after the sample on which the wind is measured.
        let in_outage = !error_at_20.is_nan() && s.t_s < OUTAGE_START_S + OUTAGE_S;
        if s.camera_fixes != fixes {
            fixes = s.camera_fixes;
            if !in_outage {
                let _ = position.correct([s.camera_m[0] as f32, s.camera_m[1] as f32]);
            }
        }
        if error_at_20.is_nan() && s.t_s >= OUTAGE_START_S {
            let w = position.wind_m_s();
            error_at_20 = (f64::from(w[0]) - wind[0]).hypot(f64::from(w[1]) - wind[1]);
        }
        if in_outage {
            let g = position.ground_velocity_m_s(air);
            let v = s.velocity_m_s;
            outage_sq += (f64::from(g[0]) - v[0]).powi(2) + (f64::from(g[1]) - v[1]).powi(2);
            outage_n += 1;
            let p = position.position_m();
            outage_drift =
                (f64::from(p[0]) - s.position_m[0]).hypot(f64::from(p[1]) - s.position_m[1]);
        }
    }
    let mode = mode_name(crate::sim::Mode::Realistic);
    out.rows.push(
        SummaryRow::new(
            "model_wind",
            mode,
            "wind_error_after_20s",
            error_at_20,
            "m/s",
        )
        .with_claim(Claim::at_most(0.2)),
    );
    // The ground velocity through the outage, held to the velocity bound; the
    // position estimate's drift is an observation (the flight itself keeps its fixes).
    out.rows.push(
        SummaryRow::new(
            "model_wind_outage_3s",
            mode,
            "rms_ground_velocity_error",
            (outage_sq / outage_n.max(1) as f64).sqrt(),
            "m/s",
        )
        .with_claim(Claim::at_most(0.15)),
    );
    out.rows.push(SummaryRow::new(
        "model_wind_outage_3s",
        mode,
        "position_estimate_drift",
        outage_drift,
        "m",
    ));
    out.runs.push(run);
    Ok(())
}

/// Attitude from the torque model on one run, against the filter bank's gyro-and-accelerometer
/// filters: RMS roll and pitch errors (rad) of the torque-model Kalman filter, its
/// complementary form, and the better of the bank's complementary and Kalman filters; and per
/// sample the time and the roll (rad) of the truth, of the two torque-model filters and of the
/// bank's complementary and Kalman filters, for the figure.
fn attitude_errors(run: &Run) -> (f64, f64, f64, Vec<[f64; 6]>) {
    let params = ArDrone::thesis();
    let allocation = params.allocation::<f64>().expect("thesis parameters");
    let inertia = params.inertia_kg_m2;
    let air = AirResistance::ar_drone_estimate();
    let dt = (1.0 / RATE_HZ) as f32;
    let mut drag = DragVelocityFilter::new(DragVelocityConfig::default()).expect("default");
    let mut kalman = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default()).expect("default");
    let mut comp = TorqueAttitudeComplementary::new(0.02, 20.0, 80.0).expect("valid");
    let (mut sq, mut n) = ([0.0f64; 4], 0usize);
    let mut roll = Vec::new();
    // The command in force over the interval that ends at a sample is the previous sample's.
    let mut previous_command: Option<[f64; 4]> = None;
    for s in run.samples.iter().filter(|s| s.t_s >= 0.0) {
        let command = previous_command.replace(s.motor_command_rad_s);
        let Some(speeds) = command else { continue };
        let sum: f64 = speeds.iter().sum();
        let Ok(v_air) = drag.update(&drag_sample(s, sum, dt)) else {
            continue;
        };
        // The torque model on the commanded speeds: the rotors' torque, the flapping moment
        // on the estimated air speed, and the gyroscopic term, over the inertia.
        let rotors = allocation.wrench_from_speed(&speeds).torque_n_m;
        let v = Vector3::new(f64::from(v_air[0]), f64::from(v_air[1]), 0.0);
        let moment = air.wrench_body(&v, sum).moment_n_m;
        let w = Vector3::from(s.gyro_rad_s);
        let gyroscopic = w.cross(&inertia.component_mul(&w));
        let alpha = (rotors + moment - gyroscopic).component_div(&inertia);
        let tilt = AccelTilt::from_accel(
            s.accel_m_s2[0] as f32,
            s.accel_m_s2[1] as f32,
            s.accel_m_s2[2] as f32,
        )
        .ok()
        .map(|t| [t.roll_rad, t.pitch_rad]);
        let sample = TorqueAttitudeSample {
            angular_acceleration_rad_s2: [alpha.x as f32, alpha.y as f32],
            gyro_rad_s: [s.gyro_rad_s[0] as f32, s.gyro_rad_s[1] as f32],
            accel_angle_rad: tilt,
            drag: Some(DragReading {
                accel_xy_m_s2: [s.accel_m_s2[0] as f32, s.accel_m_s2[1] as f32],
                drag_rate_per_s: drag.config().drag_per_rotor_speed * sum as f32,
            }),
            dt_s: dt,
        };
        let (Ok(k), Ok(c)) = (kalman.update(&sample), comp.update(&sample)) else {
            continue;
        };
        let truth = [s.euler_rad[0], s.euler_rad[1]];
        let e2 = |est: [f64; 2]| (est[0] - truth[0]).powi(2) + (est[1] - truth[1]).powi(2);
        sq[0] += e2([f64::from(k[0]), f64::from(k[1])]);
        sq[1] += e2([f64::from(c[0]), f64::from(c[1])]);
        // The bank's gyro-and-accelerometer filters: complementary and Kalman (the order of
        // LocalFilter::ALL).
        for (slot, j) in sq[2..4].iter_mut().zip([2, 3]) {
            *slot += e2([s.bank_roll_rad[j], s.bank_pitch_rad[j]]);
        }
        n += 1;
        roll.push([
            s.t_s,
            truth[0],
            f64::from(k[0]),
            f64::from(c[0]),
            s.bank_roll_rad[2],
            s.bank_roll_rad[3],
        ]);
    }
    let rms = |x: f64| (x / n.max(1) as f64).sqrt();
    let best_bank = sq[2..]
        .iter()
        .map(|&x| rms(x))
        .filter(|x| x.is_finite())
        .fold(f64::INFINITY, f64::min);
    (rms(sq[0]), rms(sq[1]), best_bank, roll)
}

/// Issue 17's attitude claims: over the 15 degree roll step (with drag, realistic sensors) and
/// the realistic circle, the torque-model estimates against the best of the chapter 4 filters
/// (at least 30 % below); hovering at rest, no worse. The roll step's roll goes to `figure`.
fn torque_attitude(
    out: &mut ExperimentOutput,
    seed: u64,
    figure: &mut Vec<Panel>,
) -> Result<(), SimError> {
    let mut roll_step = Scenario::filters_roll_step(seed, true);
    roll_step.name = "model_attitude_roll_step".to_owned();
    let mut circle = Scenario::circle(SimConfig::realistic(seed), GlobalFilter::LowPass, 0.0, 1.0);
    circle.name = "model_attitude_circle".to_owned();
    circle.config.record_rate_hz = RATE_HZ;
    let at_rest = realistic("model_attitude_at_rest", seed, hover(), 30.0);
    for (scenario, bound) in [(roll_step, 0.7), (circle, 0.7), (at_rest, 1.0)] {
        let run = fly(out, &scenario)?;
        let (kalman, comp, best, roll) = attitude_errors(&run);
        let exp = &scenario.name;
        let mode = mode_name(scenario.config.mode);
        out.rows.push(SummaryRow::new(
            exp,
            mode,
            "best_gyro_accel_filter_rms_error",
            best.to_degrees(),
            "deg",
        ));
        for (name, value) in [("torque_kalman", kalman), ("torque_complementary", comp)] {
            out.rows.push(SummaryRow::new(
                exp,
                mode,
                &format!("{name}_rms_error"),
                value.to_degrees(),
                "deg",
            ));
            // Issue 17's 30 % (no worse at rest) for the Kalman form, which reads the
            // accelerometer as a drag sensor; the complementary form has only the
            // accelerometer's (wrong) tilt, weakly, and is an observation.
            let row = SummaryRow::new(
                exp,
                mode,
                &format!("{name}_over_best_gyro_accel"),
                value / best,
                "ratio",
            );
            out.rows.push(if name == "torque_kalman" {
                row.with_claim(Claim::at_most(bound))
            } else {
                row
            });
        }
        if exp == "model_attitude_roll_step" {
            let column = |k: usize| roll.iter().map(|r| r[k].to_degrees()).collect::<Vec<_>>();
            let t: Vec<f64> = roll.iter().map(|r| r[0]).collect();
            let names = [
                "truth",
                "TorqueAttitudeKalman",
                "TorqueAttitudeComplementary",
                "complementary (4.12)",
                "Kalman (4.16-4.24)",
            ];
            figure.push(Panel {
                title: "model_attitude_roll_step: roll, the torque-model filters beside the \
                        chapter 4 filters (seed 1)"
                    .to_owned(),
                x_label: "t [s]".to_owned(),
                y_label: "roll [deg]".to_owned(),
                series: names
                    .iter()
                    .enumerate()
                    .map(|(k, name)| Series::new(name, &t, &column(k + 1)))
                    .collect(),
                equal_axes: false,
            });
        }
        out.runs.push(run);
    }
    Ok(())
}

/// The model-based estimators of issue 17 beside simulated flights with drag (realistic
/// sensors): velocity without fixes over `seeds` flights in still air and as many in a 2 m/s
/// wind, the wind with fixes and the ground velocity through an outage, and the torque-model
/// attitude on the roll step, the circle and at rest. Rows `model_*`; figure
/// `model_estimators` (the velocity errors and the roll step beside the chapter 4 filters).
pub fn model_estimators(seeds: u64, seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let mut panels = Vec::new();
    velocity_without_fixes(&mut out, seeds, [0.0; 3], &mut panels)?;
    velocity_without_fixes(&mut out, seeds, [2.0, 0.0, 0.0], &mut panels)?;
    wind_with_fixes(&mut out, seed)?;
    torque_attitude(&mut out, seed, &mut panels)?;
    out.figures.push(Figure {
        file: "model_estimators".into(),
        title: "Model-based estimators (issue 17): velocity from drag without fixes, attitude \
                from the input torque"
            .into(),
        panels,
    });
    Ok(out)
}
