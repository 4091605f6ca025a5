//! Air resistance (rotor drag, flapping moment, body drag) and wind against first principles.

use approx::assert_relative_eq;
use core::f64::consts::PI;
use nalgebra::Vector3;
use proptest::prelude::*;
use quad_dynamics::{
    AirResistance, AirResistanceError, ArDrone, EulerAngles, Input, Model, ROTOR_HEIGHT_ABOVE_CG_M,
    State, StepError, Wrench,
};

/// Every term on, with distinct x and y coefficients so that a swapped axis shows.
use crate::strategies::{any_state, config, motor_input, vec3};

fn full_air() -> AirResistance {
    let e = AirResistance::ar_drone_estimate();
    AirResistance {
        rotor_drag_y_n_s2_per_m_rad: 1.5 * e.rotor_drag_x_n_s2_per_m_rad,
        body_drag_area_m2: 0.025,
        ..e
    }
}

fn model(air: AirResistance, linear_drag: bool) -> Model {
    Model::new(ArDrone {
        linear_drag_n_s_m: linear_drag.then(|| Vector3::new(0.1, 0.2, 0.3)),
        ..ArDrone::thesis()
    })
    .unwrap()
    .with_air_resistance(air)
    .unwrap()
}

proptest! {
    #![proptest_config(config(256))]

    /// Drag only takes energy out of the air-relative motion: `F . v_air <= 0` for any
    /// velocity and rotor speed (each term is `-c v_i^2` with `c >= 0`).
    #[test]
    fn drag_force_never_feeds_the_air_relative_motion(v in vec3(20.0), s in 0.0..20000.0f64) {
        let w = full_air().wrench_body(&v, s);
        prop_assert!(w.force_n.dot(&v) <= 0.0);
    }

    /// The flapping moment of the default is the moment of the rotor drag acting at the rotor
    /// plane, `(0, 0, h) x F`, for horizontal air speed (the derivation of `k_m = h mu`).
    #[test]
    fn flapping_moment_is_the_drag_force_at_the_rotor_plane(vx in -10.0..10.0f64, vy in -10.0..10.0f64, s in 0.0..20000.0f64) {
        let air = AirResistance::ar_drone_estimate();
        let w = air.wrench_body(&Vector3::new(vx, vy, 0.0), s);
        let arm = Vector3::new(0.0, 0.0, ROTOR_HEIGHT_ABOVE_CG_M);
        assert_relative_eq!(w.moment_n_m, arm.cross(&w.force_n), epsilon = 1e-15, max_relative = 1e-12);
    }

    /// Valid at any yaw: level, with `mu_x = mu_y` and no body drag, the earth-frame drag is
    /// `-mu S (v_earth - wind)` whatever the heading (the body axes only rotate about z).
    #[test]
    fn level_rotor_drag_is_isotropic_in_the_earth_frame(yaw in -PI..PI, v in vec3(5.0), wind in vec3(5.0), w in 2000.0..4000.0f64) {
        let air = AirResistance::ar_drone_estimate();
        let m = model(air, false);
        let mut s = State::from_euler(EulerAngles::new(0.0, 0.0, yaw));
        s.velocity_body_m_s = s.attitude.inverse() * v;
        let u = Input::MotorSpeedRadS([w; 4]);
        let f_earth = s.attitude * m.aero_wrench(&s, &u, &wind).force_n;
        let rel = v - wind;
        let expect = -air.rotor_drag_x_n_s2_per_m_rad * 4.0 * w * Vector3::new(rel.x, rel.y, 0.0);
        assert_relative_eq!(f_earth, expect, epsilon = 1e-13, max_relative = 1e-10);
    }

    /// Galilean invariance: moving with the wind is hovering in still air (same accelerations
    /// and angular accelerations), for any attitude and rates.
    #[test]
    fn moving_with_the_wind_is_still_air(s in any_state(), u in motor_input(), wind in vec3(10.0)) {
        let m = model(full_air(), true);
        let mut at_rest = s;
        at_rest.velocity_body_m_s = Vector3::zeros();
        let mut drifting = s;
        drifting.velocity_body_m_s = s.attitude.inverse() * wind;
        let a = m.derivative_in_wind(&drifting, &u, &wind);
        let b = m.derivative(&at_rest, &u);
        assert_relative_eq!(a.acceleration_earth_m_s2(&drifting), b.acceleration_earth_m_s2(&at_rest), epsilon = 1e-10);
        assert_relative_eq!(a.angular_acceleration_body_rad_s2, b.angular_acceleration_body_rad_s2, epsilon = 1e-9);
    }

    /// The accelerometer's specific force is the equations' acceleration minus gravity in the
    /// body frame, drag and wind included: `R^T (a + g e_z) == (thrust + drag) / m`.
    #[test]
    fn specific_force_carries_the_drag(s in any_state(), u in motor_input(), wind in vec3(10.0)) {
        let m = model(full_air(), true);
        let d = m.derivative_in_wind(&s, &u, &wind);
        let a = d.acceleration_earth_m_s2(&s) + Vector3::new(0.0, 0.0, m.params().gravity_m_s2);
        let f = m.specific_force_body_in_wind(&s, &u, &wind);
        assert_relative_eq!(s.attitude.inverse() * a, f, epsilon = 1e-10);
    }

    /// Body-frame and earth-frame forms agree with every drag term on (in still air).
    #[test]
    fn body_and_earth_frame_agree_with_air_resistance(s in any_state(), u in motor_input()) {
        let m = model(full_air(), true);
        let d = m.derivative(&s, &u);
        let e = m.earth_frame_derivative(&s.to_earth_frame(), &u).unwrap();
        assert_relative_eq!(d.acceleration_earth_m_s2(&s), e.acceleration_earth_m_s2, epsilon = 1e-11);
        assert_relative_eq!(d.angular_acceleration_body_rad_s2, e.angular_acceleration_body_rad_s2, epsilon = 1e-9);
    }

    /// No air resistance and still air: the `_in_wind` step is the plain step, bit for bit.
    #[test]
    fn none_in_still_air_is_the_drag_free_model_bit_for_bit(s in any_state(), u in motor_input()) {
        let plain = Model::new(ArDrone::thesis()).unwrap();
        let none = plain.with_air_resistance(AirResistance::none()).unwrap();
        let a = plain.step(&s, &u, 1e-3).unwrap();
        let b = none.step_in_wind(&s, &u, &Vector3::zeros(), 1e-3).unwrap();
        prop_assert_eq!(a, b);
    }
}

/// Signs, derived in the type's doc: forward air speed gives a backward force and a nose-up
/// moment (negative pitch moment; positive pitch is nose down); leftward air speed gives a
/// rightward force and a positive roll moment, raising the left side.
#[test]
fn drag_and_flapping_moment_resist_the_velocity() {
    let air = AirResistance::ar_drone_estimate();
    let s = 12000.0;
    let fwd = air.wrench_body(&Vector3::new(2.0, 0.0, 0.0), s);
    assert!(fwd.force_n.x < 0.0 && fwd.force_n.y == 0.0 && fwd.force_n.z == 0.0);
    assert!(fwd.moment_n_m.y < 0.0 && fwd.moment_n_m.x == 0.0);
    let left = air.wrench_body(&Vector3::new(0.0, 2.0, 0.0), s);
    assert!(left.force_n.y < 0.0 && left.moment_n_m.x > 0.0 && left.moment_n_m.y == 0.0);
    // The moment tilts the drone away from the tilt that makes the velocity: integrate a
    // hovering drone flying forward, and it pitches nose up.
    let m = model(air, false);
    let mut st = m.hover_state();
    st.velocity_body_m_s.x = 2.0;
    let u = Input::MotorSpeedRadS(st.motor_speed_rad_s);
    for _ in 0..100 {
        st = m.step(&st, &u, 1e-3).unwrap();
    }
    assert!(st.euler().pitch < 0.0, "pitch {}", st.euler().pitch);
}

/// Linear in air speed and in rotor speed: doubling either doubles the rotor drag and the
/// moment (no body drag here, which is quadratic).
#[test]
fn rotor_drag_is_linear_in_speed_and_rotor_speed() {
    let air = AirResistance::ar_drone_estimate();
    let v = Vector3::new(1.3, -0.7, 0.4);
    let a = air.wrench_body(&v, 10000.0);
    let b = air.wrench_body(&(v * 2.0), 10000.0);
    let c = air.wrench_body(&v, 20000.0);
    assert_relative_eq!(b.force_n, a.force_n * 2.0, max_relative = 1e-14);
    assert_relative_eq!(c.moment_n_m, a.moment_n_m * 2.0, max_relative = 1e-14);
    // z is not a rotor-drag direction.
    assert_eq!(a.force_n.z, 0.0);
}

/// The quadratic body drag is `-rho C_d A |v| v / 2` in every direction.
#[test]
fn body_drag_is_quadratic() {
    let air = AirResistance {
        body_drag_area_m2: 0.04,
        ..AirResistance::none()
    };
    let v = Vector3::new(3.0, 0.0, -4.0); // |v| = 5 m/s
    let w = air.wrench_body(&v, 12000.0);
    assert_relative_eq!(
        w.force_n,
        -0.5 * 1.225 * 0.04 * 5.0 * v,
        max_relative = 1e-14
    );
    assert_eq!(w.moment_n_m, Vector3::zeros());
}

/// Terminal speed along body x: a drone held at a fixed 10 degree pitch (no moment: rates stay
/// zero) with thrust `T = m g cos(theta)` balancing gravity along body z glides along its nose
/// until the rotor drag balances gravity's body-x part, `m g sin(theta) = mu S v_x`.
#[test]
fn fixed_tilt_settles_at_the_drag_balance_speed() {
    let air = AirResistance {
        flapping_moment_n_m_s2_per_m_rad: 0.0,
        ..AirResistance::ar_drone_estimate()
    };
    let m = model(air, false);
    let p = m.params();
    let theta = 10_f64.to_radians();
    let thrust = p.mass_kg * p.gravity_m_s2 * theta.cos();
    let mut s = State::from_euler(EulerAngles::new(0.0, theta, 0.0));
    let u = Input::Wrench(Wrench::new(thrust, 0.0, 0.0, 0.0));
    for _ in 0..40_000 {
        s = m.step(&s, &u, 1e-3).unwrap();
    }
    let sum = 4.0 * (thrust / (4.0 * m.allocation().thrust_coefficient())).sqrt();
    let expect = p.mass_kg * p.gravity_m_s2 * theta.sin() / (air.rotor_drag_x_n_s2_per_m_rad * sum);
    // Time constant m / (mu S) = 2.2 s: after 40 s the transient is e^-18 of the speed.
    assert_relative_eq!(s.velocity_body_m_s.x, expect, max_relative = 1e-6);
    assert_relative_eq!(s.velocity_body_m_s.z, 0.0, epsilon = 1e-9);
    assert_relative_eq!(s.euler().pitch, theta, epsilon = 1e-12);
}

#[test]
fn bad_coefficients_and_wind_are_refused() {
    let m = Model::new(ArDrone::thesis()).unwrap();
    let bad = |a: AirResistance| m.with_air_resistance(a).err();
    let e = AirResistance::ar_drone_estimate();
    assert_eq!(
        bad(AirResistance {
            rotor_drag_x_n_s2_per_m_rad: f64::NAN,
            ..e
        }),
        Some(AirResistanceError::RotorDrag)
    );
    assert_eq!(
        bad(AirResistance {
            flapping_moment_n_m_s2_per_m_rad: -1e-9,
            ..e
        }),
        Some(AirResistanceError::FlappingMoment)
    );
    assert_eq!(
        bad(AirResistance {
            body_drag_area_m2: f64::INFINITY,
            ..e
        }),
        Some(AirResistanceError::BodyDragArea)
    );
    assert_eq!(
        bad(AirResistance {
            air_density_kg_m3: -1.0,
            ..e
        }),
        Some(AirResistanceError::AirDensity)
    );
    let s = m.hover_state();
    let u = Input::MotorSpeedRadS(s.motor_speed_rad_s);
    assert_eq!(
        m.step_in_wind(&s, &u, &Vector3::new(f64::NAN, 0.0, 0.0), 1e-3),
        Err(StepError::NonFiniteInput)
    );
}

/// The step finds a non-finite state in any of its 17 numbers, with or without a motor lag
/// (it checks the motor speeds first and the rest through the result), and `is_finite` says
/// the same of each.
#[test]
fn a_non_finite_state_is_refused_in_every_component() {
    for lag in [None, Some(0.05)] {
        let m = Model::new(ArDrone {
            motor_time_constant_s: lag,
            ..ArDrone::thesis()
        })
        .unwrap();
        let good = m.hover_state();
        let u = Input::MotorSpeedRadS(good.motor_speed_rad_s);
        for bad_value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..17 {
                let mut s = good;
                match k {
                    0..=2 => s.position_m[k] = bad_value,
                    3..=5 => s.velocity_body_m_s[k - 3] = bad_value,
                    6..=9 => {
                        let mut q = s.attitude.into_inner();
                        q.coords[k - 6] = bad_value;
                        s.attitude = nalgebra::UnitQuaternion::new_unchecked(q);
                    }
                    10..=12 => s.angular_velocity_body_rad_s[k - 10] = bad_value,
                    _ => s.motor_speed_rad_s[k - 13] = bad_value,
                }
                assert!(!s.is_finite(), "component {k}");
                assert_eq!(
                    m.step(&s, &u, 1e-3),
                    Err(StepError::NonFiniteState),
                    "component {k} = {bad_value}, lag {lag:?}"
                );
            }
        }
        assert!(good.is_finite());
    }
}
