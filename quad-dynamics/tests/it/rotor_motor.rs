//! Allocation (2.16 to 2.18), motor numbering, the motor command map and gear of 3.2.3.

use approx::assert_relative_eq;
use core::f64::consts::FRAC_1_SQRT_2;
use nalgebra::{Matrix4, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quad_dynamics::{
    Allocation, AllocationError, ArDrone, GearRatio, Motor, MotorMap, MotorMapError, Spin, Wrench,
    rad_s_from_rpm, rpm_from_rad_s,
};

/// Fixed seed (reproducible CI), no regression files written into the tree.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_2012),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn thesis_allocation() -> Allocation<f64> {
    ArDrone::thesis().allocation().unwrap()
}

/// Motor speeds between 0 and the map's maximum (40690 RPM = 4261 rad/s).
fn speeds() -> impl Strategy<Value = [f64; 4]> {
    [
        0.0..4261.0f64,
        0.0..4261.0f64,
        0.0..4261.0f64,
        0.0..4261.0f64,
    ]
}

proptest! {
    #![proptest_config(config(256))]

    // Speeds squared up to 1.8e7; round trip through M and M^-1 loses a few ulp of the largest.
    #[test]
    fn allocation_then_inverse_is_identity(w in speeds()) {
        let a = thesis_allocation();
        let sq = w.map(|x| x * x);
        let back = a.speed_squared_from_wrench(&a.wrench_from_speed_squared(&sq));
        for i in 0..4 {
            assert_relative_eq!(back[i], sq[i], epsilon = 1e-8 * 1.8e7);
        }
        let (speed, clipped) = a.speed_from_wrench(&a.wrench_from_speed(&w));
        // sqrt near zero amplifies the absolute error of the square: compare squares.
        prop_assert!(!clipped || w.iter().any(|&x| x < 1.0));
        for i in 0..4 {
            assert_relative_eq!(speed[i] * speed[i], sq[i], epsilon = 1e-8 * 1.8e7);
        }
    }

    #[test]
    fn inverse_of_wrench_is_exact(
        f in 0.0..8.0f64, tr in -0.2..0.2f64, tp in -0.2..0.2f64, ty in -0.02..0.02f64,
    ) {
        let a = thesis_allocation();
        let w = Wrench::new(f, tr, tp, ty);
        let back = a.wrench_from_speed_squared(&a.speed_squared_from_wrench(&w));
        assert_relative_eq!(back.thrust_n, f, epsilon = 1e-12);
        assert_relative_eq!(back.torque_n_m, w.torque_n_m, epsilon = 1e-12);
    }

    /// f32, as the firmware uses it: relative error a few f32 ulp.
    #[test]
    fn allocation_round_trip_in_f32(w in [0.0..4261.0f32, 0.0..4261.0f32, 0.0..4261.0f32, 0.0..4261.0f32]) {
        let a = ArDrone::thesis().allocation::<f32>().unwrap();
        let sq = w.map(|x| x * x);
        let back = a.speed_squared_from_wrench(&a.wrench_from_speed_squared(&sq));
        for i in 0..4 {
            assert_relative_eq!(back[i], sq[i], epsilon = 1e-5 * 1.8e7);
        }
    }

    /// Equation 2.18 written out, thesis motors 1..4 = our 0..3.
    #[test]
    fn allocation_matches_equation_2_18(w in speeds()) {
        let p = ArDrone::thesis();
        let (b, d, l) = (p.motor_thrust_coefficient(), p.motor_drag_coefficient(), p.arm_length_m);
        let f: Vec<f64> = w.iter().map(|x| b * x * x).collect();
        let tau: Vec<f64> = w.iter().map(|x| d * x * x).collect();
        let wr = thesis_allocation().wrench_from_speed(&w);
        let scale = b * 4261.0f64.powi(2);
        assert_relative_eq!(wr.thrust_n, f[0] + f[1] + f[2] + f[3], epsilon = 1e-12 * scale);
        assert_relative_eq!(wr.torque_n_m.x, FRAC_1_SQRT_2 * l * (f[0] + f[3] - f[1] - f[2]), epsilon = 1e-12 * scale);
        assert_relative_eq!(wr.torque_n_m.y, FRAC_1_SQRT_2 * l * (f[2] + f[3] - f[0] - f[1]), epsilon = 1e-12 * scale);
        assert_relative_eq!(wr.torque_n_m.z, tau[0] + tau[2] - tau[1] - tau[3], epsilon = 1e-12 * scale);
    }

    /// First principles: torque = sum of r_i x (0, 0, F_i) plus each rotor's reaction torque,
    /// rotors at 45 degrees from body x: FL (+,+), FR (+,-), RR (-,-), RL (-,+).
    #[test]
    fn allocation_matches_cross_products(w in speeds()) {
        let p = ArDrone::thesis();
        let (b, d, l) = (p.motor_thrust_coefficient(), p.motor_drag_coefficient(), p.arm_length_m);
        let angle_deg: [f64; 4] = [45.0, -45.0, -135.0, 135.0];
        // Clockwise seen from above: rotor spin vector -z, reaction on the body +z.
        let reaction: [f64; 4] = [1.0, -1.0, 1.0, -1.0];
        let mut torque = Vector3::zeros();
        for i in 0..4 {
            let a = angle_deg[i].to_radians();
            let r = Vector3::new(l * a.cos(), l * a.sin(), 0.0);
            let f = Vector3::new(0.0, 0.0, b * w[i] * w[i]);
            torque += r.cross(&f) + Vector3::new(0.0, 0.0, reaction[i] * d * w[i] * w[i]);
        }
        let wr = thesis_allocation().wrench_from_speed(&w);
        assert_relative_eq!(wr.torque_n_m, torque, epsilon = 1e-12 * b * 4261.0f64.powi(2));
    }

    #[test]
    fn command_map_round_trips(c in 56.0..511.0f64) {
        let m = MotorMap::<f64>::thesis();
        let w = m.motor_speed_rad_s_from_command(c).unwrap();
        assert_relative_eq!(m.command_from_motor_speed_rad_s(w).unwrap(), c, epsilon = 1e-10);
        let (c2, clamped) = m.saturating_command_from_motor_speed_rad_s(w).unwrap();
        prop_assert!(!clamped);
        assert_relative_eq!(c2, c, epsilon = 1e-10);
    }

    #[test]
    fn rpm_and_gear_conversions_round_trip(x in 0.0..1e5f64) {
        assert_relative_eq!(rpm_from_rad_s(rad_s_from_rpm(x)), x, max_relative = 1e-15);
        let g = GearRatio::<f64>::thesis();
        assert_relative_eq!(g.motor_speed_from_propeller(g.propeller_speed_from_motor(x)), x, max_relative = 1e-15);
    }
}

#[test]
fn matrix_times_inverse_is_identity() {
    let a = thesis_allocation();
    // Scale each row so the product is O(1): M entries span 1e-7 (b) to 3e-9 (d).
    assert_relative_eq!(
        a.matrix() * a.inverse_matrix(),
        Matrix4::identity(),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        a.inverse_matrix() * a.matrix(),
        Matrix4::identity(),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        a.inverse_matrix(),
        a.matrix().try_inverse().unwrap(),
        max_relative = 1e-9
    );
}

/// The basic movements of thesis 2.4 with the motor numbering of the architecture note.
#[test]
fn torque_signs_match_motor_numbering() {
    let a = thesis_allocation();
    let base = 3000.0;
    let more = |idx: &[usize]| {
        let mut w = [base; 4];
        for &i in idx {
            w[i] += 100.0;
        }
        a.wrench_from_speed(&w)
    };
    // Left motors (front-left 0, rear-left 3) faster: positive roll torque (right side down).
    let w = more(&[0, 3]);
    assert!(w.torque_n_m.x > 0.0 && w.torque_n_m.y.abs() < 1e-12 && w.torque_n_m.z.abs() < 1e-12);
    // Rear motors (2, 3) faster: positive pitch torque (nose down).
    let w = more(&[2, 3]);
    assert!(w.torque_n_m.y > 0.0 && w.torque_n_m.x.abs() < 1e-12 && w.torque_n_m.z.abs() < 1e-12);
    // Clockwise motors (0, 2) faster: positive yaw torque (nose left).
    let w = more(&[0, 2]);
    assert!(w.torque_n_m.z > 0.0 && w.torque_n_m.x.abs() < 1e-12 && w.torque_n_m.y.abs() < 1e-12);
    assert_eq!(Motor::FrontLeft.spin(), Spin::Clockwise);
    assert_eq!(Motor::RearRight.spin(), Spin::Clockwise);
    assert_eq!(Motor::FrontRight.spin(), Spin::CounterClockwise);
    assert_eq!(Motor::RearLeft.spin(), Spin::CounterClockwise);
    for (i, m) in Motor::ALL.iter().enumerate() {
        assert_eq!(m.index(), i);
    }
}

#[test]
fn speed_from_wrench_clips_unreachable_wrench() {
    let a = thesis_allocation();
    // A yaw torque with no thrust needs negative squares on two motors.
    let (w, clipped) = a.speed_from_wrench(&Wrench::new(0.0, 0.0, 0.0, 0.01));
    assert!(clipped);
    assert_eq!(w[1], 0.0);
    assert_eq!(w[3], 0.0);
    assert!(w[0] > 0.0 && w[2] > 0.0);
}

#[test]
fn allocation_rejects_bad_coefficients() {
    assert_eq!(
        Allocation::new(0.0, 1.0, 1.0),
        Err(AllocationError::ThrustCoefficient)
    );
    assert_eq!(
        Allocation::new(1.0, f64::NAN, 1.0),
        Err(AllocationError::DragCoefficient)
    );
    assert_eq!(
        Allocation::new(1.0, 1.0, f64::INFINITY),
        Err(AllocationError::ArmLength)
    );
}

#[test]
fn command_map_endpoints_and_slope() {
    let m = MotorMap::<f64>::thesis();
    assert_relative_eq!(m.motor_rpm_from_command(56.0).unwrap(), 13527.0);
    assert_relative_eq!(m.motor_rpm_from_command(511.0).unwrap(), 40690.0);
    assert_relative_eq!(m.rpm_per_count(), 27163.0 / 455.0);
    assert_eq!(
        m.motor_rpm_from_command(55.9),
        Err(MotorMapError::CommandOutOfRange)
    );
    assert_eq!(
        m.motor_rpm_from_command(f64::NAN),
        Err(MotorMapError::NonFinite)
    );
    assert_eq!(
        m.command_from_motor_rpm(41000.0),
        Err(MotorMapError::SpeedOutOfRange)
    );
    let (w, clamped) = m.saturating_motor_speed_rad_s_from_command(0.0).unwrap();
    assert!(clamped);
    assert_relative_eq!(w, rad_s_from_rpm(13527.0));
    let bad = MotorMap {
        command_max: 10.0,
        ..m
    };
    assert_eq!(bad.validate(), Err(MotorMapError::InvalidMap));
    assert_eq!(
        bad.motor_rpm_from_command(5.0),
        Err(MotorMapError::InvalidMap)
    );
}

/// Thesis 3.2.3: the line through (56, 13527) and (511, 40690) meets command 0 at 10184 RPM,
/// not the 10340 RPM the text reads off the fit (1.5 % apart, beyond rounding of the
/// endpoints).
#[test]
fn motor_map_intercept_is_10184_rpm_not_10340() {
    let m = MotorMap::<f64>::thesis();
    assert_relative_eq!(m.motor_rpm_at_zero_command(), 10183.86, epsilon = 0.01);
    assert!((m.motor_rpm_at_zero_command() - 10340.0).abs() > 150.0);
}

/// Thesis 3.2.3 converts propeller coefficients to the motor by (8/68)^2: 9.14e-6 -> 1.27e-7
/// g/RPM^2 and 2.38e-9 -> 3.29e-11 N m/RPM^2. Both agree to the 3 printed digits.
#[test]
fn gear_converts_thesis_coefficients_to_motor() {
    let g = GearRatio::<f64>::thesis();
    assert_relative_eq!(
        g.coefficient_to_motor(9.14e-6),
        1.265e-7,
        max_relative = 1e-3
    );
    assert_relative_eq!(
        g.coefficient_to_motor(2.38e-9),
        3.294e-11,
        max_relative = 1e-3
    );
    // Motor 13527..40690 RPM is propeller 1591..4787 RPM.
    assert_relative_eq!(
        g.propeller_speed_from_motor(13527.0),
        1591.41,
        epsilon = 0.01
    );
}

/// Section 2.4 (pitch): "speed of propeller 3 and 4 shall be increased the same amount as
/// that of propeller 1 and 4 being decreased". It is 1 and 2 (front) that slow down: slowing 1
/// and 4 as printed cancels motor 4, halves the pitch torque and adds a roll torque as large.
#[test]
fn pitch_movement_slows_motors_1_and_2_not_1_and_4() {
    let a = thesis_allocation();
    let (w, dw) = (3000.0, 50.0);
    // Thesis motors 1..4 are our 0..3. Changes in speed squared, so the thrust is kept exactly.
    let with = |up: [usize; 2], down: [usize; 2]| {
        let mut sq = [w * w; 4];
        for i in up {
            sq[i] += dw * w;
        }
        for i in down {
            sq[i] -= dw * w;
        }
        a.wrench_from_speed_squared(&sq)
    };
    let right = with([2, 3], [0, 1]);
    assert!(right.torque_n_m.y > 0.0);
    assert!(right.torque_n_m.x.abs() < 1e-12 && right.torque_n_m.z.abs() < 1e-12);
    let printed = with([2, 3], [0, 3]);
    assert_relative_eq!(
        printed.torque_n_m.y,
        0.5 * right.torque_n_m.y,
        max_relative = 1e-9
    );
    assert_relative_eq!(
        printed.torque_n_m.x,
        -printed.torque_n_m.y,
        max_relative = 1e-9
    );
}

/// The closed-form inverse never forms b^2 or d^2: with f32 coefficients of 1e-20 and 1e-21
/// (squares 1e-40 and 1e-42, below f32's normal range; 1 / (4 d^2) would overflow to inf) it
/// stays finite and exact.
#[test]
fn inverse_is_finite_for_tiny_f32_coefficients() {
    let a = Allocation::new(1e-20_f32, 1e-21, 0.2).unwrap();
    let inv = a.inverse_matrix();
    assert!(inv.iter().all(|x| x.is_finite()));
    assert_relative_eq!(inv[(0, 0)], 0.25e20, max_relative = 1e-6);
    assert_relative_eq!(inv[(0, 3)], 0.25e21, max_relative = 1e-6);
    let sq = a.speed_squared_from_wrench(&Wrench::new(4e-14, 0.0, 0.0, 0.0));
    for s in sq {
        assert_relative_eq!(s, 1e6, max_relative = 1e-5);
    }
    assert_relative_eq!(a.matrix() * inv, Matrix4::identity(), epsilon = 1e-5);
}
