//! The RK4 step and the derivative on plain numbers ([`crate::kernel`]) against the vector
//! form they replaced, kept here as the reference: the same bits for every state, input and
//! wind, signed zeros and non-finite values included.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

use super::*;
use crate::rotation::EulerAngles;

/// The derivative as the vector form computed it.
fn reference_derivative(
    m: &Model,
    state: &State,
    drive: &Drive,
    wind_earth_m_s: &Vector3<f64>,
) -> StateDerivative {
    let p = &m.params;
    let mut torque = drive.wrench.torque_n_m;
    let v = &state.velocity_body_m_s;
    let omega = &state.angular_velocity_body_rad_s;
    let gravity_body = state.attitude.inverse() * Vector3::new(0.0, 0.0, -p.gravity_m_s2);
    let v_air = if *wind_earth_m_s == Vector3::zeros() {
        state.velocity_body_m_s
    } else {
        state.velocity_body_m_s - state.attitude.inverse() * wind_earth_m_s
    };
    let mut force_body = Vector3::new(0.0, 0.0, drive.wrench.thrust_n);
    if let Some(c) = p.linear_drag_n_s_m {
        force_body += -c.component_mul(&v_air);
    }
    if m.air_active {
        let aero = reference_aero(&m.air, &v_air, drive.rotor_speed_sum_rad_s);
        force_body += aero.force_n;
        torque += aero.moment_n_m;
    }
    let acceleration_body_m_s2 = force_body / p.mass_kg + gravity_body - omega.cross(v);
    let q = state.attitude.into_inner();
    let attitude_rate = q * Quaternion::from_imag(*omega) * 0.5;
    let i = &p.inertia_kg_m2;
    let h = i.component_mul(omega);
    StateDerivative {
        velocity_earth_m_s: state.attitude * v,
        acceleration_body_m_s2,
        attitude_rate,
        angular_acceleration_body_rad_s2: (torque - omega.cross(&h)).component_div(i),
        motor_acceleration_rad_s2: drive.motor_acceleration_rad_s2,
    }
}

/// `AirResistance::wrench_body` as the vector form computed it.
fn reference_aero(air: &AirResistance, v: &Vector3<f64>, s: f64) -> crate::air::AeroWrench {
    let mut force_n = Vector3::new(
        -air.rotor_drag_x_n_s2_per_m_rad * s * v.x,
        -air.rotor_drag_y_n_s2_per_m_rad * s * v.y,
        0.0,
    );
    if air.body_drag_area_m2 != 0.0 {
        force_n -= v * (0.5 * air.air_density_kg_m3 * air.body_drag_area_m2 * v.norm());
    }
    let k = air.flapping_moment_n_m_s2_per_m_rad * s;
    crate::air::AeroWrench {
        force_n,
        moment_n_m: Vector3::new(k * v.y, -k * v.x, 0.0),
    }
}

fn reference_advanced(s: &State, d: &StateDerivative, h: f64) -> State {
    let mut motor = s.motor_speed_rad_s;
    for (m, dm) in motor.iter_mut().zip(d.motor_acceleration_rad_s2.iter()) {
        *m += h * dm;
    }
    State {
        position_m: s.position_m + d.velocity_earth_m_s * h,
        velocity_body_m_s: s.velocity_body_m_s + d.acceleration_body_m_s2 * h,
        attitude: UnitQuaternion::new_normalize(s.attitude.into_inner() + d.attitude_rate * h),
        angular_velocity_body_rad_s: s.angular_velocity_body_rad_s
            + d.angular_acceleration_body_rad_s2 * h,
        motor_speed_rad_s: motor,
    }
}

fn reference_weighted(
    k1: &StateDerivative,
    k2: &StateDerivative,
    k3: &StateDerivative,
    k4: &StateDerivative,
) -> StateDerivative {
    let w = |a: f64, b: f64, c: f64, d: f64| (a + 2.0 * b + 2.0 * c + d) / 6.0;
    let mut motor = [0.0; 4];
    for (i, m) in motor.iter_mut().enumerate() {
        *m = w(
            k1.motor_acceleration_rad_s2[i],
            k2.motor_acceleration_rad_s2[i],
            k3.motor_acceleration_rad_s2[i],
            k4.motor_acceleration_rad_s2[i],
        );
    }
    StateDerivative {
        velocity_earth_m_s: (k1.velocity_earth_m_s
            + (k2.velocity_earth_m_s + k3.velocity_earth_m_s) * 2.0
            + k4.velocity_earth_m_s)
            / 6.0,
        acceleration_body_m_s2: (k1.acceleration_body_m_s2
            + (k2.acceleration_body_m_s2 + k3.acceleration_body_m_s2) * 2.0
            + k4.acceleration_body_m_s2)
            / 6.0,
        attitude_rate: (k1.attitude_rate
            + (k2.attitude_rate + k3.attitude_rate) * 2.0
            + k4.attitude_rate)
            / 6.0,
        angular_acceleration_body_rad_s2: (k1.angular_acceleration_body_rad_s2
            + (k2.angular_acceleration_body_rad_s2 + k3.angular_acceleration_body_rad_s2) * 2.0
            + k4.angular_acceleration_body_rad_s2)
            / 6.0,
        motor_acceleration_rad_s2: motor,
    }
}

/// The RK4 step as the vector form computed it (the checks before it are unchanged).
fn reference_step(m: &Model, state: &State, input: &Input, wind: &Vector3<f64>, dt: f64) -> State {
    let lagged =
        matches!(input, Input::MotorSpeedRadS(_)) && m.params.motor_time_constant_s.is_some();
    let fixed = m.drive(state, input);
    let stage = |s: &State| {
        let drive = if lagged { m.drive(s, input) } else { fixed };
        reference_derivative(m, s, &drive, wind)
    };
    let k1 = reference_derivative(m, state, &fixed, wind);
    let s2 = reference_advanced(state, &k1, 0.5 * dt);
    let k2 = stage(&s2);
    let s3 = reference_advanced(state, &k2, 0.5 * dt);
    let k3 = stage(&s3);
    let s4 = reference_advanced(state, &k3, dt);
    let k4 = stage(&s4);
    let k = reference_weighted(&k1, &k2, &k3, &k4);
    let mut next = reference_advanced(state, &k, dt);
    if m.params.motor_time_constant_s.is_none()
        && let Input::MotorSpeedRadS(w) = input
    {
        next.motor_speed_rad_s = *w;
    }
    next
}

fn state_bits(s: &State) -> [u64; 17] {
    let mut out = [0; 17];
    let all = s
        .position_m
        .iter()
        .chain(s.velocity_body_m_s.iter())
        .chain(s.attitude.coords.iter())
        .chain(s.angular_velocity_body_rad_s.iter())
        .chain(s.motor_speed_rad_s.iter());
    for (o, x) in out.iter_mut().zip(all) {
        *o = x.to_bits();
    }
    out
}

fn derivative_bits(d: &StateDerivative) -> [u64; 17] {
    let mut out = [0; 17];
    let all = d
        .velocity_earth_m_s
        .iter()
        .chain(d.acceleration_body_m_s2.iter())
        .chain(d.attitude_rate.coords.iter())
        .chain(d.angular_acceleration_body_rad_s2.iter())
        .chain(d.motor_acceleration_rad_s2.iter());
    for (o, x) in out.iter_mut().zip(all) {
        *o = x.to_bits();
    }
    out
}

/// A number for a test case: mostly Gaussian at the given scale, sometimes exactly +0 or -0
/// (the hover and the floor have exact zeros, whose signs the vector form fixes).
fn number(rng: &mut Pcg64, scale: f64) -> f64 {
    let pick: f64 = StandardNormal.sample(rng);
    let x: f64 = StandardNormal.sample(rng);
    if pick > 1.2 {
        0.0
    } else if pick < -1.2 {
        -0.0
    } else {
        x * scale
    }
}

/// Every branch of the step: air resistance on and off, body and linear drag, motor lag with
/// and without air resistance.
fn models() -> [Model; 6] {
    let base = ArDrone::thesis();
    let plain = Model::new(base).unwrap();
    let air = AirResistance::ar_drone_estimate();
    let drag = plain.with_air_resistance(air).unwrap();
    let body = plain
        .with_air_resistance(AirResistance {
            body_drag_area_m2: 0.025,
            ..air
        })
        .unwrap();
    let linear = Model::new(ArDrone {
        linear_drag_n_s_m: Some(Vector3::new(0.2, 0.25, 0.1)),
        ..base
    })
    .unwrap()
    .with_air_resistance(air)
    .unwrap();
    let lagged_plain = Model::new(ArDrone {
        motor_time_constant_s: Some(0.02),
        ..base
    })
    .unwrap();
    let lagged = lagged_plain.with_air_resistance(air).unwrap();
    [plain, drag, body, linear, lagged_plain, lagged]
}

fn case(rng: &mut Pcg64, m: &Model) -> (State, Input, Vector3<f64>) {
    let hover = m.hover_state().motor_speed_rad_s[0];
    let mut n = |scale: f64| number(rng, scale);
    let attitude = EulerAngles::new(n(0.5), n(0.5), n(2.0)).to_quaternion();
    let state = State {
        position_m: Vector3::new(n(3.0), n(3.0), n(1.0)),
        velocity_body_m_s: Vector3::new(n(2.0), n(2.0), n(0.5)),
        attitude,
        angular_velocity_body_rad_s: Vector3::new(n(1.0), n(1.0), n(0.5)),
        motor_speed_rad_s: [0; 4].map(|_| hover + n(200.0)),
    };
    let input = if n(1.0) > 1.5 {
        Input::Wrench(Wrench::new(4.2 + n(0.5), n(0.05), n(0.05), n(0.01)))
    } else {
        Input::MotorSpeedRadS([0; 4].map(|_| (hover + n(300.0)).max(0.0)))
    };
    let wind = if n(1.0) > 0.0 {
        Vector3::zeros()
    } else {
        Vector3::new(n(2.0), n(2.0), n(0.5))
    };
    (state, input, wind)
}

#[test]
fn step_is_the_vector_form_bit_for_bit() {
    let mut rng = Pcg64::new(0x5eed, 0x0a02_bdbf_7bb3_c0a7);
    for m in &models() {
        for k in 0..4000 {
            let (state, input, wind) = case(&mut rng, m);
            let expected = reference_step(m, &state, &input, &wind, 1e-3);
            let got = m.step_in_wind(&state, &input, &wind, 1e-3).unwrap();
            let mut in_place = state;
            m.advance_in_wind(&mut in_place, &input, &wind, 1e-3)
                .unwrap();
            assert_eq!(state_bits(&in_place), state_bits(&got), "case {k}");
            assert_eq!(
                state_bits(&got),
                state_bits(&expected),
                "case {k}: {state:?}"
            );
            // And a trajectory: each step from the last, as a simulator feeds them back.
            let mut a = state;
            let mut b = state;
            for _ in 0..20 {
                a = m.step_in_wind(&a, &input, &wind, 1e-3).unwrap();
                b = reference_step(m, &b, &input, &wind, 1e-3);
            }
            assert_eq!(state_bits(&a), state_bits(&b), "trajectory {k}");
        }
    }
}

#[test]
fn derivative_and_advance_are_the_vector_form_bit_for_bit() {
    let mut rng = Pcg64::new(0xd0d0, 0x0a02_bdbf_7bb3_c0a7);
    for m in &models() {
        for k in 0..4000 {
            let (state, input, wind) = case(&mut rng, m);
            let drive = m.drive(&state, &input);
            let expected = reference_derivative(m, &state, &drive, &wind);
            let got = m.derivative_in_wind(&state, &input, &wind);
            assert_eq!(
                derivative_bits(&got),
                derivative_bits(&expected),
                "case {k}"
            );
            let h = 1e-3 * (1.0 + number(&mut rng, 1.0).abs());
            assert_eq!(
                state_bits(&state.advanced(&got, h)),
                state_bits(&reference_advanced(&state, &expected, h)),
                "case {k}"
            );
            let v = Vector3::new(
                number(&mut rng, 2.0),
                number(&mut rng, 2.0),
                number(&mut rng, 1.0),
            );
            let s = 12000.0 + number(&mut rng, 500.0);
            let air = AirResistance {
                body_drag_area_m2: 0.025,
                ..AirResistance::ar_drone_estimate()
            };
            for a in [air, AirResistance::ar_drone_estimate()] {
                let (w, r) = (a.wrench_body(&v, s), reference_aero(&a, &v, s));
                for i in 0..3 {
                    assert_eq!(w.force_n[i].to_bits(), r.force_n[i].to_bits(), "case {k}");
                    assert_eq!(w.moment_n_m[i].to_bits(), r.moment_n_m[i].to_bits());
                }
            }
        }
    }
}

/// Non-finite states and winds: the same verdict as before (the error, or the same bits).
#[test]
fn non_finite_cases_fail_as_before() {
    let m = &models()[1];
    let s = m.hover_state();
    let u = Input::MotorSpeedRadS(s.motor_speed_rad_s);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut t = s;
        t.velocity_body_m_s.y = bad;
        assert_eq!(
            m.step_in_wind(&t, &u, &Vector3::zeros(), 1e-3),
            Err(StepError::NonFiniteState)
        );
        let mut t = s;
        t.attitude = UnitQuaternion::new_unchecked(Quaternion::new(bad, 0.0, 0.0, 0.0));
        assert_eq!(m.step(&t, &u, 1e-3), Err(StepError::NonFiniteState));
        assert!(!reference_step(m, &t, &u, &Vector3::zeros(), 1e-3).is_finite());
        assert_eq!(
            m.step_in_wind(&s, &u, &Vector3::new(bad, 0.0, 0.0), 1e-3),
            Err(StepError::NonFiniteInput)
        );
    }
    // Overflow from finite numbers: diverged.
    let mut t = s;
    t.angular_velocity_body_rad_s.x = 1e300;
    assert_eq!(m.step(&t, &u, 1e-3), Err(StepError::Diverged));
    // In place: the state is left as it was on every error.
    let before = t;
    assert_eq!(
        m.advance_in_wind(&mut t, &u, &Vector3::zeros(), 1e-3),
        Err(StepError::Diverged)
    );
    assert_eq!(state_bits(&t), state_bits(&before));
    let mut n = s;
    n.position_m.z = f64::NAN;
    assert_eq!(
        m.advance_in_wind(&mut n, &u, &Vector3::zeros(), 1e-3),
        Err(StepError::NonFiniteState)
    );
    assert!(n.position_m.z.is_nan() && n.position_m.x == s.position_m.x);
}

#[test]
fn is_finite_finds_every_component() {
    let s = State::default();
    assert!(s.is_finite());
    for i in 0..17 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut t = s;
            match i {
                0..=2 => t.position_m[i] = bad,
                3..=5 => t.velocity_body_m_s[i - 3] = bad,
                6..=9 => {
                    let mut q = *t.attitude.quaternion();
                    q.coords[i - 6] = bad;
                    t.attitude = UnitQuaternion::new_unchecked(q);
                }
                10..=12 => t.angular_velocity_body_rad_s[i - 10] = bad,
                _ => t.motor_speed_rad_s[i - 13] = bad,
            }
            assert!(!t.is_finite(), "component {i}, {bad}");
        }
    }
    let mut t = s;
    t.position_m.x = f64::MAX;
    t.velocity_body_m_s.y = -f64::MIN_POSITIVE / 2.0;
    assert!(t.is_finite());
}
