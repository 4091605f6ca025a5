//! Local angle filters: high-pass integrator under bias, complementary filters, tilt signs.

use approx::assert_relative_eq;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use quad_estimators::*;

fn cfg() -> Config {
    Config {
        cases: 64,
        rng_seed: RngSeed::Fixed(0x10ca1),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Constant gyro bias `b`, no rotation: the high-passed integral stays within the stated bound
/// `tau |b|` at every step (monotone approach to its steady state `tau b`), while plain
/// integration passes the bound after `tau` seconds and grows without bound (`b t`).
#[test]
fn high_pass_error_is_bounded_under_constant_bias() {
    for (tau, t, b) in [
        (0.5_f32, 0.005_f32, 0.01_f32),
        (2.0, 0.005, -0.003),
        (5.0, 0.04, 8.83e-4),
    ] {
        let mut f = HighPassGyroIntegrator::with_sample_period(tau, t).unwrap();
        let bound = tau * b.abs();
        let mut plain = 0.0_f64;
        let steps = (60.0 * tau / t) as usize; // 60 time constants
        let mut angle = 0.0;
        for _ in 0..steps {
            angle = f.step(b).unwrap();
            plain += (b * t) as f64;
            // Bound with f32 slack of 1e-5 relative.
            assert!(
                angle.abs() <= bound * (1.0 + 1e-5),
                "tau {tau}: |{angle}| > {bound}"
            );
        }
        assert_relative_eq!(angle, tau * b, max_relative = 1e-4);
        assert!(
            plain.abs() > 50.0 * bound as f64,
            "plain integration {plain} vs bound {bound}"
        );
    }
}

proptest! {
    #![proptest_config(cfg())]
    /// The complementary filters return a constant accelerometer tilt exactly in steady state
    /// (with zero rate), from any start.
    #[test]
    fn complementary_steady_state_is_accel_tilt(tilt in -1.5_f32..1.5, start in -1.0_f32..1.0,
                                                tau in 0.05_f32..2.0, t in 0.002_f32..0.05) {
        let mut f = ComplementaryFilter::with_sample_period(tau, t).unwrap();
        let mut g = AlphaComplementaryFilter::with_sample_period(tau, t).unwrap();
        f.reset(start).unwrap();
        g.reset(start).unwrap();
        // Long enough for the start error to decay below the smallest subnormal.
        let steps = (120.0 * tau / t) as usize + 10;
        let (mut a, mut b) = (0.0, 0.0);
        for _ in 0..steps {
            a = f.step(0.0, tilt).unwrap();
            b = g.step(0.0, tilt).unwrap();
        }
        // Exact: the update is written relative to A, so the error decays geometrically until
        // it is absorbed by A (or, for A = 0, sits in the subnormal range, below 1.2e-38).
        prop_assert!((a - tilt).abs() <= f32::MIN_POSITIVE, "bilinear: {a} vs {tilt}");
        prop_assert!((b - tilt).abs() <= f32::MIN_POSITIVE, "alpha: {b} vs {tilt}");
    }
}

/// A fast rotation seen only by the gyro (the accelerometer stays at 0, as in the thesis'
/// figure 5.10 transient): the filter follows the gyro, losing only what the crossover
/// `tau` lets the accelerometer pull back. Continuous solution of `Theta' = g - Theta/tau`
/// with `g = w` for `t1` seconds: `Theta = w tau (1 - exp(-t1/tau))`.
#[test]
fn complementary_follows_gyro_step_at_high_frequency() {
    let (tau, t, w, t1) = (1.0_f32, 0.005_f32, 1.0_f32, 0.1_f32);
    let mut f = ComplementaryFilter::with_sample_period(tau, t).unwrap();
    let mut g = AlphaComplementaryFilter::with_sample_period(tau, t).unwrap();
    f.reset(0.0).unwrap();
    g.reset(0.0).unwrap();
    let n = (t1 / t).round() as usize;
    let (mut a, mut b) = (0.0, 0.0);
    for _ in 0..n {
        a = f.step(w, 0.0).unwrap();
        b = g.step(w, 0.0).unwrap();
    }
    let want = w * tau * (1.0 - (-t1 / tau).exp());
    // Bilinear: O((T/tau)²) against the continuous solution (+ the half-sample start of the
    // trapezoid, T w / 2 = 2.5e-3 rad... minus: the first step has g_{k-1} = 0 unknown -> g_k).
    assert_relative_eq!(a, want, max_relative = 1e-3);
    // Alpha form: first-order accurate, O(T/tau) = 0.5 %.
    assert_relative_eq!(b, want, max_relative = 1e-2);
    // The step is 95 % of the true 0.1 rad rotation: the gyro path dominates at high frequency.
    assert!(a > 0.95 * w * t1);
}

/// Alpha is the accelerometer's weight per sample: small for tau >> T (thesis says "close to
/// 1": erratum), and 4.15 equals the bilinear filter's accelerometer coefficient 2b.
#[test]
fn alpha_is_small_and_matches_bilinear_accel_weight() {
    let f = AlphaComplementaryFilter::new(1.0).unwrap();
    let alpha = f.alpha(0.005);
    assert_relative_eq!(alpha, 2.0 * 0.005 / (2.0 + 0.005), max_relative = 1e-6);
    assert!(alpha < 0.01);
    let r = AlphaComplementaryFilter::from_alpha(alpha, 0.005).unwrap();
    assert_relative_eq!(r.time_constant_s(), 1.0, max_relative = 1e-5);
}

proptest! {
    #![proptest_config(cfg())]
    /// Tilt from first principles: the specific force at rest is the earth's "up" expressed in
    /// the body frame, `R^T e_z`, with `R = Rz(psi) Ry(theta) Rx(phi)` (ZYX, body x fwd, y
    /// left, z up). Positive pitch must be nose down (body x gets a negative earth z component).
    #[test]
    fn tilt_recovers_roll_and_pitch(phi in prop_oneof![Just(0.0_f64), -1.4_f64..1.4], theta in -1.4_f64..1.4, g in 0.5_f64..12.0) {
        let (sf, cf, st, ct) = (phi.sin(), phi.cos(), theta.sin(), theta.cos());
        // Yaw does not change the up vector in the body frame, so it is left out.
        // Rows of R^T applied to e_z = third row of R, i.e. R[2][*] = (-st, ct sf, ct cf).
        let up = [-st * g, ct * sf * g, ct * cf * g];
        // Check the nose-down convention: body x in earth = R e_x = (ct cpsi, ct spsi, -st).
        if theta > 0.0 { prop_assert!(-st < 0.0); }
        let tilt = AccelTilt::from_accel(up[0] as f32, up[1] as f32, up[2] as f32).unwrap();
        prop_assert!((tilt.roll_rad as f64 - phi).abs() < 1e-5);
        // pitch = -atan2(a_x, a_z) = atan2(st, ct cf): exactly theta when phi = 0, else the
        // driver's approximation; compare with that closed form.
        let want = st.atan2(ct * cf);
        prop_assert!((tilt.pitch_rad as f64 - want).abs() < 1e-5);
        if phi == 0.0 {
            prop_assert!((tilt.pitch_rad as f64 - theta).abs() < 1e-5);
        }
    }
}

#[test]
fn tilt_signs_are_the_drivers() {
    // Nose down 0.3 rad: a_x = -sin(0.3) G.
    let t = AccelTilt::from_accel(-(0.3_f32.sin()), 0.0, 0.3_f32.cos()).unwrap();
    assert_relative_eq!(t.pitch_rad, 0.3, max_relative = 1e-6);
    // Right side down 0.2 rad: a_y = +sin(0.2) G (y left points up).
    let t = AccelTilt::from_accel(0.0, 0.2_f32.sin(), 0.2_f32.cos()).unwrap();
    assert_relative_eq!(t.roll_rad, 0.2, max_relative = 1e-6);
    // Units do not matter: m/s^2 gives the same angles.
    let a = AccelTilt::from_accel(-1.0, 2.0, 9.0).unwrap();
    let b = AccelTilt::from_accel(-9.81, 19.62, 88.29).unwrap();
    assert_relative_eq!(a.roll_rad, b.roll_rad, max_relative = 1e-6);
    assert_relative_eq!(a.pitch_rad, b.pitch_rad, max_relative = 1e-6);
    assert_eq!(
        AccelTilt::from_accel(0.0, 0.0, 0.0),
        Err(EstimatorError::DegenerateMeasurement)
    );
    assert_eq!(
        AccelTilt::from_accel(f32::NAN, 0.0, 1.0),
        Err(EstimatorError::NonFiniteMeasurement)
    );
}

/// Predict-only steps of the complementary filters integrate the gyro.
#[test]
fn complementary_predict_integrates_gyro() {
    let mut f = ComplementaryFilter::new(0.5).unwrap();
    f.reset(0.1).unwrap();
    for _ in 0..100 {
        f.predict(0.2, 0.01).unwrap();
    }
    assert_relative_eq!(f.angle_rad(), 0.1 + 0.2 * 1.0, max_relative = 1e-4);
    let mut g = AlphaComplementaryFilter::new(0.5).unwrap();
    g.reset(0.1).unwrap();
    for _ in 0..100 {
        g.predict(0.2, 0.01).unwrap();
    }
    assert_relative_eq!(g.angle_rad(), 0.3, max_relative = 1e-4);
}

/// The run-time choice behaves as the filter it wraps.
#[test]
fn angle_filter_dispatches() {
    let mut a =
        AngleFilter::Kalman(AngleBiasKalman::new(AngleBiasKalmanConfig::default()).unwrap());
    let mut b = AngleBiasKalman::new(AngleBiasKalmanConfig::default()).unwrap();
    for k in 0..50 {
        let x = a.update_angle(0.1, 0.01 * k as f32, 0.005).unwrap();
        let y = b.update(0.1, 0.01 * k as f32, 0.005).unwrap();
        assert_eq!(x.to_bits(), y.to_bits());
    }
    a.reset_angle(0.25).unwrap();
    assert_relative_eq!(a.angle_rad(), 0.25);
    assert_eq!(
        a.reset_angle(f32::INFINITY),
        Err(EstimatorError::NonFiniteMeasurement)
    );
    assert_relative_eq!(a.angle_rad(), 0.25);
}

/// The alpha form is 4.14 (with `Theta_{k-1}`) and 4.15 literally: `Theta_k = alpha A_k +
/// (1 - alpha) (Theta_{k-1} + T g_k)`, `alpha = 2T/(2 tau + T)`, written out here in f64 and
/// run on random rates, angles and jittery steps. A gyro term not scaled by `1 - alpha`, or
/// alpha taken as the gyro weight, misses by far more than the f32 rounding allowed (1e-5 rad
/// over angles of order 1 rad: a few f32 roundings per step, damped by the filter).
#[test]
fn alpha_form_is_4_14_literally() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(414);
    let tau = 0.4_f32;
    let mut f = AlphaComplementaryFilter::new(tau).unwrap();
    f.reset(0.2).unwrap();
    let mut theta = 0.2_f64;
    for _ in 0..5000 {
        let g = rng.random_range(-2.0_f32..2.0);
        let a = rng.random_range(-0.5_f32..0.5);
        let t = rng.random_range(0.002_f32..0.02);
        let alpha = 2.0 * t as f64 / (2.0 * tau as f64 + t as f64);
        theta = alpha * a as f64 + (1.0 - alpha) * (theta + t as f64 * g as f64);
        let got = f.update(g, a, t).unwrap();
        assert!((got as f64 - theta).abs() < 1e-5, "{got} vs 4.14's {theta}");
    }
}
