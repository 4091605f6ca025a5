//! Identification of k_T, tau, mu_x, mu_y and k_m from flight logs: on synthetic flights made
//! directly from the model's equations (quad-dynamics' plant with air resistance and a motor
//! lag, a small PD loop), with and without sensor noise.

use nalgebra::Vector3;
use quad_sim::dynamics::{AirResistance, ArDrone, Input, Model, State, Wrench};
use quad_sim::ident::{IdentConfig, IdentSample, Identified, identify};
use quad_sim::sensors::{Accelerometer, AccelerometerConfig, Gyro, GyroConfig, Reading};

/// The parameters the synthetic flights fly with: the thesis' AR.Drone with a 30 ms motor
/// lag and the dynamics crate's drag estimate, with unequal x and y rotor drag (so that a
/// swapped axis shows).
fn truth() -> (ArDrone, AirResistance) {
    let vehicle = ArDrone {
        motor_time_constant_s: Some(0.03),
        ..ArDrone::thesis()
    };
    let mut air = AirResistance::ar_drone_estimate();
    air.rotor_drag_y_n_s2_per_m_rad *= 1.3;
    (vehicle, air)
}

/// A 64-bit linear congruential generator for the excitation (the sensors have their own).
struct Lcg(u64);
impl Lcg {
    fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A synthetic flight of `duration_s` at 200 Hz: roll and pitch set points switching between
/// +-6 degrees at random times (PRBS, hold 0.5..2.5 s), a height set point stepping by +-0.3 m
/// every 4 s and a +-2 % thrust dither held 5 ms (for the motor lag), flown by a PD loop on
/// the true state; the plant is quad-dynamics' model at 1 kHz. Logged at each control step:
/// the gyro and accelerometer (exact, or quad-sensors' thesis gyro and AR.Drone accelerometer
/// when `noisy`), the true attitude with a constant 0.5 degree error (an estimate's offset,
/// which the identification must absorb), and the command that is held until the next step.
pub(crate) fn synthetic_flight(duration_s: f64, noisy: bool, seed: u64) -> Vec<IdentSample> {
    let (vehicle, air) = truth();
    let model = Model::new(vehicle)
        .unwrap()
        .with_air_resistance(air)
        .unwrap();
    let alloc = *model.allocation();
    let mut state = State {
        position_m: Vector3::new(0.0, 0.0, 1.0),
        ..model.hover_state()
    };
    let mut rng = Lcg(seed);
    let mut gyro = Gyro::new(GyroConfig::thesis(), seed).unwrap();
    let mut accel = Accelerometer::new(AccelerometerConfig::ardrone(), seed).unwrap();
    let i = vehicle.inertia_kg_m2;
    let (m, g) = (vehicle.mass_kg, vehicle.gravity_m_s2);
    let (mut ref_roll, mut ref_pitch, mut ref_h) = (0.0, 0.0, 1.0);
    let (mut next_roll, mut next_pitch) = (0.5, 1.0);
    let mut out = Vec::new();
    let steps = (duration_s * 200.0).round() as usize;
    for k in 0..steps {
        let t = k as f64 / 200.0;
        if t >= next_roll {
            ref_roll = if rng.next_f64() < 0.5 { -6f64 } else { 6.0 }.to_radians();
            next_roll += 0.5 + 2.0 * rng.next_f64();
        }
        if t >= next_pitch {
            ref_pitch = if rng.next_f64() < 0.5 { -6f64 } else { 6.0 }.to_radians();
            next_pitch += 0.5 + 2.0 * rng.next_f64();
        }
        if k % 800 == 0 {
            ref_h = 1.0 + if (k / 800) % 2 == 0 { 0.3 } else { -0.3 };
        }
        // Sensors at t, on the state at t (the accelerometer before the new command acts).
        let w = state.angular_velocity_body_rad_s;
        let f = model.specific_force_body(&state, &Input::MotorSpeedRadS(state.motor_speed_rad_s));
        let (gyro_rad_s, accel_m_s2) = if noisy {
            let Reading::Value(gr) = gyro
                .sample(t, [w.x as f32, w.y as f32, w.z as f32])
                .unwrap()
            else {
                panic!("the gyro runs at 200 Hz")
            };
            let Reading::Value(a) = accel
                .sample(t, [f.x as f32, f.y as f32, f.z as f32])
                .unwrap()
            else {
                panic!("the accelerometer runs at 200 Hz")
            };
            (gr.map(f64::from), a.specific_force_m_s2().map(f64::from))
        } else {
            ([w.x, w.y, w.z], [f.x, f.y, f.z])
        };
        // The PD loop on the true state.
        let e = state.euler();
        let v = state.velocity_earth_m_s();
        let thrust = m * (g + 4.0 * (ref_h - state.position_m.z) - 3.0 * v.z)
            / (e.roll.cos() * e.pitch.cos())
            * (1.0 + 0.02 * (2.0 * rng.next_f64() - 1.0));
        let torque = |inertia: f64, err: f64, rate: f64| inertia * (60.0 * err - 12.0 * rate);
        let wrench = Wrench::new(
            thrust,
            torque(i.x, ref_roll - e.roll, w.x),
            torque(i.y, ref_pitch - e.pitch, w.y),
            torque(i.z, -e.yaw, w.z),
        );
        let (cmd, _) = alloc.speed_from_wrench(&wrench);
        let offset = 0.5f64.to_radians();
        out.push(IdentSample {
            time_s: t,
            accel_m_s2,
            gyro_rad_s,
            attitude_rad: [e.roll + offset, e.pitch - offset, e.yaw],
            motor_command_rad_s: cmd,
        });
        for _ in 0..5 {
            state = model
                .step(&state, &Input::MotorSpeedRadS(cmd), 1.0e-3)
                .unwrap();
        }
    }
    out
}

/// Relative errors of every identified parameter against the truth, in the order
/// `k_T, tau, mu_x, mu_y, k_m`.
fn relative_errors(fit: &Identified) -> [f64; 5] {
    let (vehicle, air) = truth();
    let rel = |est: f64, truth: f64| (est - truth).abs() / truth;
    [
        rel(
            fit.thrust_coefficient_n_s2.value,
            vehicle.motor_thrust_coefficient(),
        ),
        rel(
            fit.motor_time_constant_s.value,
            vehicle.motor_time_constant_s.unwrap(),
        ),
        rel(
            fit.rotor_drag_x_n_s2_per_m_rad.value,
            air.rotor_drag_x_n_s2_per_m_rad,
        ),
        rel(
            fit.rotor_drag_y_n_s2_per_m_rad.value,
            air.rotor_drag_y_n_s2_per_m_rad,
        ),
        rel(
            fit.flapping_moment_n_m_s2_per_m_rad.value,
            air.flapping_moment_n_m_s2_per_m_rad,
        ),
    ]
}

#[test]
fn synthetic_flight_without_noise_within_half_a_percent() {
    let samples = synthetic_flight(60.0, false, 1);
    let fit = identify(&samples, &IdentConfig::default()).unwrap();
    let err = relative_errors(&fit);
    println!("{fit:#?}\nrelative errors {err:?}");
    // The noise-free bound: 0.5 % on every parameter.
    for (name, e) in ["k_T", "tau", "mu_x", "mu_y", "k_m"].iter().zip(err) {
        assert!(e < 0.005, "{name}: relative error {e}");
    }
}

#[test]
fn synthetic_flight_with_noise_within_five_percent() {
    let samples = synthetic_flight(60.0, true, 2);
    let fit = identify(&samples, &IdentConfig::default()).unwrap();
    let err = relative_errors(&fit);
    println!("{fit:#?}\nrelative errors {err:?}");
    let se = [
        fit.thrust_coefficient_n_s2,
        fit.motor_time_constant_s,
        fit.rotor_drag_x_n_s2_per_m_rad,
        fit.rotor_drag_y_n_s2_per_m_rad,
        fit.flapping_moment_n_m_s2_per_m_rad,
    ]
    .map(|p| p.relative_std_error());
    for ((name, e), s) in ["k_T", "tau", "mu_x", "mu_y", "k_m"]
        .iter()
        .zip(err)
        .zip(se)
    {
        assert!(e < 0.05, "{name}: relative error {e}");
        // The standard errors are honest: with unbiased estimates and right standard errors a
        // miss beyond 4 of them has a chance below 1e-4 (one seeded flight).
        assert!(e < 4.0 * s, "{name}: error {e} against standard error {s}");
    }
}
