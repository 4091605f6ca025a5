//! Rotations: R of 2.6, T of 2.8, T^-1 of A.5, wrapping, against first principles.

use approx::assert_relative_eq;
use core::f64::consts::{FRAC_PI_2, PI};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quad_dynamics::{EulerAngles, RotationError, elementary_rotations, wrap_angle};

/// Fixed seed (reproducible CI), no regression files written into the tree.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_2012),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Any angle triple, a few turns either way.
fn angles() -> impl Strategy<Value = EulerAngles<f64>> {
    (-7.0..7.0f64, -7.0..7.0f64, -7.0..7.0f64).prop_map(|(r, p, y)| EulerAngles::new(r, p, y))
}

/// Pitch kept at least 0.05 rad from +-pi/2, where T is well conditioned (|1/cos| < 20).
fn regular_angles() -> impl Strategy<Value = EulerAngles<f64>> {
    (-PI..PI, -(FRAC_PI_2 - 0.05)..(FRAC_PI_2 - 0.05), -PI..PI)
        .prop_map(|(r, p, y)| EulerAngles::new(r, p, y))
}

/// Elementary rotations written out by hand (right-handed, body to earth).
fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The vector of a skew-symmetric matrix.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

proptest! {
    #![proptest_config(config(256))]

    // Entries are sums of products of sines and cosines: a few ulp each.
    #[test]
    fn rotation_is_orthonormal_with_determinant_one(a in angles()) {
        let r = a.rotation_matrix();
        assert_relative_eq!(r.transpose() * r, Matrix3::identity(), epsilon = 1e-14);
        assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-14);
    }

    #[test]
    fn rotation_equals_rz_ry_rx(a in angles()) {
        let r = a.rotation_matrix();
        assert_relative_eq!(r, rz(a.yaw) * ry(a.pitch) * rx(a.roll), epsilon = 1e-14);
        let (z, y, x) = elementary_rotations(&a);
        assert_relative_eq!(r, z * y * x, epsilon = 1e-14);
        assert_relative_eq!(r, a.to_quaternion().to_rotation_matrix().into_inner(), epsilon = 1e-14);
    }

    /// Appendix A.4 writes R = R_2^B R_1^2 R_E^1 = Rx Ry Rz; the printed matrix is Rz Ry Rx.
    /// The two differ whenever two of the angles are non-zero.
    #[test]
    fn appendix_a4_product_order_is_rz_ry_rx_not_rx_ry_rz(
        r in 0.2..1.2f64, p in 0.2..1.2f64, y in 0.2..1.2f64,
    ) {
        let a = EulerAngles::new(r, p, y);
        let wrong = rx(r) * ry(p) * rz(y);
        prop_assert!((a.rotation_matrix() - wrong).abs().max() > 1e-3);
    }

    // T T^-1: entries up to 1/cos(theta) < 20, so errors up to ~20 * few ulp.
    #[test]
    fn euler_rate_map_times_its_inverse_is_identity(a in regular_angles()) {
        let t = a.euler_rate_matrix().unwrap();
        let t_inv = a.body_rate_matrix();
        assert_relative_eq!(t * t_inv, Matrix3::identity(), epsilon = 1e-12);
        assert_relative_eq!(t_inv * t, Matrix3::identity(), epsilon = 1e-12);
        assert_relative_eq!(t, t_inv.try_inverse().unwrap(), epsilon = 1e-10);
    }

    /// A.5 from first principles: the body rate is vee(R^T dR/dt). Central difference with
    /// h = 1e-5: truncation ~h^2 |rates|^3 ~ 1e-9, roundoff ~1e-16/h ~ 1e-11.
    #[test]
    fn body_rate_map_matches_the_derivative_of_r(
        a in angles(),
        rate in (-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64),
    ) {
        let rate = Vector3::new(rate.0, rate.1, rate.2);
        let h = 1e-5;
        let at = |s: f64| EulerAngles::new(a.roll + s * rate.x, a.pitch + s * rate.y, a.yaw + s * rate.z)
            .rotation_matrix();
        let r_dot = (at(h) - at(-h)) / (2.0 * h);
        let omega = vee(&(a.rotation_matrix().transpose() * r_dot));
        assert_relative_eq!(omega, a.body_rate_matrix() * rate, epsilon = 1e-7);
    }

    #[test]
    fn euler_angles_round_trip_through_r(a in regular_angles()) {
        let b = EulerAngles::from_rotation_matrix(&a.rotation_matrix());
        // asin near +-pi/2 loses digits: |d pitch| ~ eps / cos(pitch) < 1e-14 here.
        assert_relative_eq!(b.roll, a.roll, epsilon = 1e-12);
        assert_relative_eq!(b.pitch, a.pitch, epsilon = 1e-12);
        assert_relative_eq!(b.yaw, a.yaw, epsilon = 1e-12);
    }

    #[test]
    fn wrap_is_idempotent_and_lands_in_half_open_interval(x in -1e4..1e4f64) {
        let w = wrap_angle(x);
        prop_assert!(w > -PI && w <= PI);
        prop_assert_eq!(wrap_angle(w), w);
        // x - w is a whole number of turns (error grows with |x|: ~|x| eps).
        let turns = (x - w) / (2.0 * PI);
        assert_relative_eq!(turns, turns.round(), epsilon = 1e-10);
    }

    #[test]
    fn wrap_is_idempotent_in_f32(x in -1e3..1e3f32) {
        let w = wrap_angle(x);
        prop_assert!(w > -core::f32::consts::PI && w <= core::f32::consts::PI);
        prop_assert_eq!(wrap_angle(w), w);
    }
}

#[test]
fn wrap_edge_cases() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert_relative_eq!(wrap_angle(3.0 * PI), PI, epsilon = 1e-15);
    assert_relative_eq!(wrap_angle(-3.0 * PI), PI, epsilon = 1e-15);
    assert_eq!(wrap_angle(0.0), 0.0);
    assert!(wrap_angle(f64::NAN).is_nan());
    assert!(wrap_angle(f64::INFINITY).is_nan());
    let tiny = -1e-300;
    assert_eq!(wrap_angle(tiny), tiny);
}

#[test]
fn euler_rate_map_is_singular_at_ninety_degrees_pitch() {
    for pitch in [FRAC_PI_2, -FRAC_PI_2, 3.0 * FRAC_PI_2] {
        assert_eq!(
            EulerAngles::new(0.3, pitch, -1.0).euler_rate_matrix(),
            Err(RotationError::GimbalLock)
        );
    }
    // Just outside the threshold it still answers (1/cos ~ 1e6).
    assert!(
        EulerAngles::new(0.0, FRAC_PI_2 - 1e-6, 0.0)
            .euler_rate_matrix()
            .is_ok()
    );
    assert_eq!(
        EulerAngles::new(f64::NAN, 0.0, 0.0).euler_rate_matrix(),
        Err(RotationError::NonFinite)
    );
    // T^-1 exists there but has lost rank: roll rate and yaw rate give the same body rate.
    let a = EulerAngles::new(0.0, FRAC_PI_2, 0.0);
    assert_relative_eq!(a.body_rate_matrix().determinant(), 0.0, epsilon = 1e-15);
}

#[test]
fn sign_conventions_pitch_roll_yaw() {
    let d = 0.3_f64;
    // Positive pitch: nose (body x) down, thrust (body z) toward earth +x.
    let r = EulerAngles::new(0.0, d, 0.0).rotation_matrix();
    assert!((r * Vector3::x()).z < 0.0);
    assert!((r * Vector3::z()).x > 0.0);
    // Positive roll: right side (body -y) down, thrust toward earth -y.
    let r = EulerAngles::new(d, 0.0, 0.0).rotation_matrix();
    assert!((r * -Vector3::y()).z < 0.0);
    assert!((r * Vector3::z()).y < 0.0);
    // Positive yaw: nose to the left (earth +y).
    let r = EulerAngles::new(0.0, 0.0, d).rotation_matrix();
    assert!((r * Vector3::x()).y > 0.0);
}

/// Gravity in the body frame is R^T (0, 0, -g) = g (sin theta, -cos theta sin phi,
/// -cos theta cos phi). Equation 2.19 writes R instead of R^T and prints the y component as
/// -g cos(theta) cos(phi).
#[test]
fn gravity_in_body_frame_is_r_transpose_times_g() {
    let g = 9.81;
    let a = EulerAngles::new(0.4_f64, -0.3, 1.1);
    let r = a.rotation_matrix();
    let gb = r.transpose() * Vector3::new(0.0, 0.0, -g);
    let (sf, cf) = a.roll.sin_cos();
    let (st, ct) = a.pitch.sin_cos();
    let expected = Vector3::new(g * st, -g * ct * sf, -g * ct * cf);
    assert_relative_eq!(gb, expected, epsilon = 1e-14);
    // The printed y component (cos phi for sin phi) is wrong,
    assert!((gb.y - (-g * ct * cf)).abs() > 0.1);
    // and so is using R instead of R^T (for non-zero yaw).
    assert!((r * Vector3::new(0.0, 0.0, -g) - gb).norm() > 0.1);
}

/// Equation 2.7 calls the Euler-angle rates `Omega^E`, the angular velocity in the earth
/// frame. They are not: the earth-frame angular velocity is `R Omega^B`, and the Euler rates
/// `T Omega^B` are not the components of any vector in any frame.
#[test]
fn euler_rates_are_not_the_earth_frame_angular_velocity() {
    let a = EulerAngles::new(0.5_f64, 0.4, 0.3);
    let omega_b = Vector3::new(0.2, -0.7, 1.1);
    let euler_rates = a.euler_rates(&omega_b).unwrap();
    let omega_e = a.rotation_matrix() * omega_b;
    assert!((euler_rates - omega_e).norm() > 0.1);
    // Same magnitude is not even preserved (R is orthogonal, T is not).
    assert!((euler_rates.norm() - omega_b.norm()).abs() > 0.05);
}
