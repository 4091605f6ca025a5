//! Equations of motion and the RK4 integrator against first principles.

use approx::assert_relative_eq;
use core::f64::consts::{FRAC_PI_2, PI};
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use quad_dynamics::{ArDrone, EulerAngles, Input, Model, RotationError, State, StepError, Wrench};

use crate::strategies::{any_state, config, motor_input, vec3};

fn thesis_model() -> Model {
    Model::new(ArDrone::thesis()).unwrap()
}

fn hover_speed() -> f64 {
    ArDrone::thesis().hover().unwrap().motor_speed_rad_s
}

/// Angular momentum in the earth frame, R I Omega, and rotational energy, Omega.I Omega / 2.
fn momentum_and_energy(model: &Model, s: &State) -> (Vector3<f64>, f64) {
    let i = model.params().inertia_kg_m2;
    let h_body = i.component_mul(&s.angular_velocity_body_rad_s);
    (
        s.attitude * h_body,
        0.5 * s.angular_velocity_body_rad_s.dot(&h_body),
    )
}

fn with_options(lag: bool, drag: bool) -> Model {
    Model::new(ArDrone {
        motor_time_constant_s: lag.then_some(0.05),
        linear_drag_n_s_m: drag.then(|| Vector3::new(0.2, 0.3, 0.4)),
        ..ArDrone::thesis()
    })
    .unwrap()
}

proptest! {
    #![proptest_config(config(128))]

    /// The body-frame form (2.20 corrected) and the earth-frame form (3.1/3.2 corrected) give
    /// the same earth-frame acceleration, Euler rates and angular acceleration. Relative error:
    /// accelerations ~ 1e2 m/s^2 at most, computed along different roundings.
    #[test]
    fn body_and_earth_frame_equations_agree(s in any_state(), u in motor_input(), lag: bool, drag: bool) {
        let model = with_options(lag, drag);
        let d = model.derivative(&s, &u);
        let e = model.earth_frame_derivative(&s.to_earth_frame(), &u).unwrap();
        assert_relative_eq!(d.acceleration_earth_m_s2(&s), e.acceleration_earth_m_s2, epsilon = 1e-11);
        assert_relative_eq!(d.velocity_earth_m_s, e.velocity_earth_m_s, epsilon = 1e-12);
        assert_relative_eq!(d.angular_acceleration_body_rad_s2, e.angular_acceleration_body_rad_s2, epsilon = 1e-9);
        prop_assert_eq!(d.motor_acceleration_rad_s2, e.motor_acceleration_rad_s2);
        // The quaternion rate, read through the Euler angles, is T Omega (2.7): central
        // difference with h = 1e-6 (error ~ h^2 * rates^3 / cos^3 ~ 1e-7 at pitch 1.5).
        let h = 1e-6;
        let at = |t: f64| EulerAngles::from_quaternion(&UnitQuaternion::new_normalize(s.attitude.into_inner() + d.attitude_rate * t));
        let (a, b) = (at(h), at(-h));
        let rate = Vector3::new(
            quad_dynamics::wrap_angle(a.roll - b.roll),
            a.pitch - b.pitch,
            quad_dynamics::wrap_angle(a.yaw - b.yaw),
        ) / (2.0 * h);
        assert_relative_eq!(rate, e.euler_rates_rad_s, epsilon = 2e-4, max_relative = 1e-5);
    }

    /// With no force but gravity, the centre of mass falls on the parabola
    /// S(t) = S0 + V0 t - g t^2 / 2 e_z whatever the body does. The velocity state lives in
    /// the body frame, which spins at up to 17 rad/s, so RK4's global error is
    /// ~ (omega dt)^4 |V| t: 1e-4 m at dt = 10 ms (seen), ~1e-6 at the dt = 1 ms used here
    /// (largest seen over these cases: 5e-8 m, 1.1e-7 m/s).
    #[test]
    fn free_fall_matches_the_analytic_parabola(s0 in any_state()) {
        let model = thesis_model();
        let v0 = s0.velocity_earth_m_s();
        let input = Input::Wrench(Wrench::zero());
        let (dt, n) = (1e-3, 1000);
        let mut s = s0;
        for _ in 0..n {
            s = model.step(&s, &input, dt).unwrap();
        }
        let t = dt * n as f64;
        let expected = s0.position_m + v0 * t - Vector3::new(0.0, 0.0, 0.5 * 9.81 * t * t);
        assert_relative_eq!(s.position_m, expected, epsilon = 1e-6);
        assert_relative_eq!(s.velocity_earth_m_s(), v0 - Vector3::new(0.0, 0.0, 9.81 * t), epsilon = 1e-6);
    }

    /// Any finite state and input: the derivative never panics, and step either succeeds or
    /// reports an error.
    #[test]
    fn no_panic_on_any_finite_input(
        s in any_state(), w in [-1e6..1e6f64, -1e6..1e6f64, -1e6..1e6f64, -1e6..1e6f64],
        scale in -300i32..300, dt in -1.0..1.0f64,
    ) {
        let model = thesis_model();
        let mut big = s;
        big.angular_velocity_body_rad_s *= 10f64.powi(scale);
        let u = Input::MotorSpeedRadS(w);
        let _ = model.derivative(&big, &u);
        match model.step(&big, &u, dt) {
            Ok(next) => prop_assert!(next.is_finite()),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

proptest! {
    // Each case is 10^4 RK4 steps; 16 cases keep the debug test fast.
    #![proptest_config(config(16))]

    /// A torque-free body with unequal inertia (the thesis' I) tumbling from a random rate of
    /// up to 10 rad/s keeps its earth-frame angular momentum and its rotational energy to
    /// 1e-6 relative over 10 s with RK4 at dt = 1e-3. This is what the gyroscopic term
    /// Omega x (I Omega) of 2.15 must do; the printed I (Omega x Omega) = 0 would not.
    #[test]
    fn torque_free_tumble_conserves_momentum_and_energy(
        dir in vec3(1.0).prop_filter("non-zero", |v| v.norm() > 0.1),
        rate in 0.5..10.0f64,
        (r, p, y) in (-PI..PI, -1.5..1.5f64, -PI..PI),
    ) {
        let model = thesis_model();
        let mut s = State {
            angular_velocity_body_rad_s: dir.normalize() * rate,
            ..State::from_euler(EulerAngles::new(r, p, y))
        };
        let (l0, e0) = momentum_and_energy(&model, &s);
        let input = Input::Wrench(Wrench::zero());
        for _ in 0..10_000 {
            s = model.step(&s, &input, 1e-3).unwrap();
        }
        let (l1, e1) = momentum_and_energy(&model, &s);
        prop_assert!((l1 - l0).norm() / l0.norm() < 1e-6, "momentum drift {}", (l1 - l0).norm() / l0.norm());
        prop_assert!((e1 - e0).abs() / e0 < 1e-6, "energy drift {}", (e1 - e0).abs() / e0);
    }
}

/// The gyroscopic term: with no torque, dp/dt = (Iyy - Izz)/Ixx q r and cyclic (2.20, Euler's
/// equations). Equation 2.15 prints I (Omega x Omega), which is zero for every Omega.
#[test]
fn gyroscopic_term_is_omega_cross_i_omega() {
    let model = thesis_model();
    let i = model.params().inertia_kg_m2;
    let s = State {
        angular_velocity_body_rad_s: Vector3::new(1.0, -2.0, 3.0),
        ..State::default()
    };
    let d = model.derivative(&s, &Input::Wrench(Wrench::zero()));
    let (p, q, r) = (1.0, -2.0, 3.0);
    let expected = Vector3::new(
        (i.y - i.z) / i.x * q * r,
        (i.z - i.x) / i.y * p * r,
        (i.x - i.y) / i.z * p * q,
    );
    assert_relative_eq!(
        d.angular_acceleration_body_rad_s2,
        expected,
        epsilon = 1e-12
    );
    assert!(d.angular_acceleration_body_rad_s2.norm() > 1.0);
}

/// Equation 3.1/3.2 print z_ddot = -g + cos(theta) cos(psi) F/m; it is cos(theta) cos(phi)
/// (the third row of R times F/m). With roll 0.5 and yaw 0 the printed form is 12 % high.
#[test]
fn earth_z_acceleration_uses_cos_phi_not_cos_psi() {
    let model = thesis_model();
    let w = hover_speed();
    let s = State::from_euler(EulerAngles::new(0.5, 0.0, 0.0));
    let u = Input::MotorSpeedRadS([w; 4]);
    let a = model.derivative(&s, &u).acceleration_earth_m_s2(&s);
    let f_m = 9.81;
    assert_relative_eq!(a.z, -9.81 + 0.5f64.cos() * f_m, epsilon = 1e-12);
    let printed = -9.81 + 0.0f64.cos() * 0.0f64.cos() * f_m; // cos(theta) cos(psi)
    assert!((a.z - printed).abs() > 1.0);
}

/// 3.1 says the Coriolis term is neglected (R_dot V^B = 0). It is not negligible but cancels
/// exactly: R_dot V^B = R (Omega x V^B) makes up the -Omega x V^B of 2.20. A spinning body
/// moving sideways at hover thrust has zero earth acceleration, although dV^B/dt is not zero.
#[test]
fn coriolis_term_cancels_in_the_earth_frame() {
    let model = thesis_model();
    let s = State {
        velocity_body_m_s: Vector3::new(3.0, -2.0, 1.0),
        angular_velocity_body_rad_s: Vector3::new(0.0, 0.0, 2.0),
        motor_speed_rad_s: [hover_speed(); 4],
        ..State::default()
    };
    let u = Input::MotorSpeedRadS([hover_speed(); 4]);
    let d = model.derivative(&s, &u);
    assert!(d.acceleration_body_m_s2.norm() > 1.0);
    assert_relative_eq!(
        d.acceleration_earth_m_s2(&s),
        Vector3::zeros(),
        epsilon = 1e-12
    );
}

#[test]
fn hover_is_an_equilibrium() {
    for (lag, drag) in [(false, false), (true, false), (false, true), (true, true)] {
        let model = with_options(lag, drag);
        let s = model.hover_state();
        let u = Input::MotorSpeedRadS(s.motor_speed_rad_s);
        let d = model.derivative(&s, &u);
        // Thrust balances weight to rounding of b w^2 = m g / 4 (~1e-16 relative of 9.81).
        assert!(d.acceleration_body_m_s2.norm() < 1e-14, "{:?}", d);
        assert_eq!(d.velocity_earth_m_s, Vector3::zeros());
        assert_eq!(d.angular_acceleration_body_rad_s2.norm(), 0.0);
        assert_eq!(d.attitude_rate.norm(), 0.0);
        assert_eq!(d.motor_acceleration_rad_s2, [0.0; 4]);
        let mut x = s;
        for _ in 0..1000 {
            x = model.step(&x, &u, 0.01).unwrap();
        }
        assert!(x.position_m.norm() < 1e-10);
    }
}

/// RK4 is fourth order: on a smooth manoeuvre (constant but unequal motor speeds: rolling,
/// pitching and yawing up to a few rad/s over 1 s), halving dt divides the end-point error by
/// about 16. The reference uses dt/32, whose own error is ~1e6 times smaller. (From 40 ms to
/// 20 ms the ratio is 21: not yet asymptotic, so the test starts at 20 ms.)
#[test]
fn rk4_is_fourth_order() {
    let model = with_options(true, true);
    let w = hover_speed();
    let u = Input::MotorSpeedRadS([w * 1.03, w * 0.99, w * 1.01, w * 0.98]);
    let s0 = State {
        velocity_body_m_s: Vector3::new(1.0, 0.5, 0.0),
        ..model.hover_state()
    };
    let run = |dt: f64| {
        let n = (1.0 / dt).round() as usize;
        let mut s = s0;
        for _ in 0..n {
            s = model.step(&s, &u, dt).unwrap();
        }
        s
    };
    let error = |a: &State, b: &State| {
        (a.position_m - b.position_m).norm()
            + (a.velocity_body_m_s - b.velocity_body_m_s).norm()
            + a.attitude.angle_to(&b.attitude)
            + (a.angular_velocity_body_rad_s - b.angular_velocity_body_rad_s).norm()
    };
    let reference = run(0.02 / 32.0);
    let e1 = error(&run(0.02), &reference);
    let e2 = error(&run(0.01), &reference);
    let e3 = error(&run(0.005), &reference);
    assert!(e1 > 1e-6, "manoeuvre not demanding enough: {e1}");
    for ratio in [e1 / e2, e2 / e3] {
        assert!(
            (12.0..20.0).contains(&ratio),
            "ratio {ratio} (errors {e1}, {e2}, {e3})"
        );
    }
}

/// A motor lag of tau: after a step in the command, the motor speed covers 1 - 1/e of the gap
/// in tau (first-order response).
#[test]
fn motor_lag_is_first_order() {
    let tau = 0.05;
    let model = Model::new(ArDrone {
        motor_time_constant_s: Some(tau),
        ..ArDrone::thesis()
    })
    .unwrap();
    let s0 = model.hover_state();
    let w0 = s0.motor_speed_rad_s[0];
    let target = w0 + 500.0;
    let u = Input::MotorSpeedRadS([target; 4]);
    let mut s = s0;
    for _ in 0..50 {
        s = model.step(&s, &u, tau / 50.0).unwrap();
    }
    let expected = target - 500.0 * (-1.0f64).exp();
    assert_relative_eq!(s.motor_speed_rad_s[0], expected, epsilon = 1e-6);
    // Without a lag (the default) the speed is the command at once.
    let s = thesis_model().step(&s0, &u, 1e-3).unwrap();
    assert_eq!(s.motor_speed_rad_s, [target; 4]);
}

/// Linear drag, level at hover thrust: the body velocity decays as exp(-c t / m) per axis.
#[test]
fn linear_drag_decays_velocity_exponentially() {
    let model = with_options(false, true);
    let c = model.params().linear_drag_n_s_m.unwrap();
    let m = model.params().mass_kg;
    let s0 = State {
        velocity_body_m_s: Vector3::new(2.0, -1.0, 0.0),
        ..model.hover_state()
    };
    let u = Input::MotorSpeedRadS(s0.motor_speed_rad_s);
    let mut s = s0;
    for _ in 0..100 {
        s = model.step(&s, &u, 0.01).unwrap();
    }
    assert_relative_eq!(
        s.velocity_body_m_s.x,
        2.0 * (-c.x / m).exp(),
        max_relative = 1e-9
    );
    assert_relative_eq!(
        s.velocity_body_m_s.y,
        -(-c.y / m).exp(),
        max_relative = 1e-9
    );
    // Off by default: no decay.
    let s = thesis_model().step(&s0, &u, 0.01).unwrap();
    assert_eq!(s.velocity_body_m_s.x, 2.0);
}

/// Rear motors faster: positive pitch torque, pitch grows (nose down), the drone accelerates
/// toward earth +x (the convention of 3.2 and the architecture note).
#[test]
fn rear_motors_faster_pitch_nose_down_and_fly_forward() {
    let model = thesis_model();
    let w = hover_speed();
    let u = Input::MotorSpeedRadS([w, w, w * 1.01, w * 1.01]);
    let mut s = model.hover_state();
    for _ in 0..300 {
        s = model.step(&s, &u, 1e-3).unwrap();
    }
    assert!(s.euler().pitch > 0.05);
    assert!(s.velocity_earth_m_s().x > 0.0);
    assert!(s.position_m.x > 0.0);
}

/// The quaternion integrator passes through pitch = 90 degrees, where T (2.8) is singular: a
/// steady pitch rate of 1 rad/s for 2 s is a rotation of 2 rad about body y.
#[test]
fn integrator_passes_through_gimbal_lock() {
    let model = thesis_model();
    let mut s = State {
        angular_velocity_body_rad_s: Vector3::new(0.0, 1.0, 0.0),
        ..State::default()
    };
    let u = Input::Wrench(Wrench::zero());
    for _ in 0..2000 {
        s = model.step(&s, &u, 1e-3).unwrap();
    }
    let expected = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 2.0);
    assert!(s.attitude.angle_to(&expected) < 1e-12);
    // Through Euler angles: pitch came back to pi - 2, with roll and yaw flipped to pi.
    let e = s.euler();
    assert_relative_eq!(e.pitch, PI - 2.0, epsilon = 1e-12);
    assert_relative_eq!(e.roll.abs(), PI, epsilon = 1e-12);
    // The Euler-angle (earth-frame) form cannot be evaluated at the singularity itself.
    let at_lock = State::from_euler(EulerAngles::new(0.0, FRAC_PI_2, 0.0)).to_earth_frame();
    assert_eq!(
        model.earth_frame_derivative(&at_lock, &u).err(),
        Some(RotationError::GimbalLock)
    );
}

#[test]
fn step_rejects_bad_input_and_reports_non_finite_state() {
    let model = thesis_model();
    let s = model.hover_state();
    let u = Input::MotorSpeedRadS(s.motor_speed_rad_s);
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(model.step(&s, &u, dt), Err(StepError::TimeStep));
    }
    assert_eq!(
        model.step(&s, &Input::MotorSpeedRadS([f64::NAN, 0.0, 0.0, 0.0]), 1e-3),
        Err(StepError::NonFiniteInput)
    );
    assert_eq!(
        model.step(
            &s,
            &Input::Wrench(Wrench::new(f64::INFINITY, 0.0, 0.0, 0.0)),
            1e-3
        ),
        Err(StepError::NonFiniteInput)
    );
    assert_eq!(
        model.step(&s, &Input::MotorSpeedRadS([-1.0, 0.0, 0.0, 0.0]), 1e-3),
        Err(StepError::NegativeMotorSpeed)
    );
    let mut bad = s;
    bad.velocity_body_m_s.y = f64::NAN;
    assert_eq!(model.step(&bad, &u, 1e-3), Err(StepError::NonFiniteState));
    // A finite state whose step overflows is reported, not returned.
    let mut wild = s;
    wild.angular_velocity_body_rad_s = Vector3::new(1e200, 1e200, 1e200);
    wild.velocity_body_m_s = Vector3::new(1e200, -1e200, 1e200);
    assert_eq!(model.step(&wild, &u, 1.0), Err(StepError::Diverged));
}

#[test]
fn commands_drive_the_plant_through_the_motor_map() {
    let p = ArDrone::thesis();
    let model = Model::new(p).unwrap();
    let hover = p.hover().unwrap();
    let u = Input::from_commands(&p, [hover.command; 4]).unwrap();
    let s = model.step(&model.hover_state(), &u, 0.1).unwrap();
    assert!(s.position_m.norm() < 1e-9);
    assert_relative_eq!(
        model.specific_force_body(&s, &u),
        Vector3::new(0.0, 0.0, 9.81),
        epsilon = 1e-9
    );
}
