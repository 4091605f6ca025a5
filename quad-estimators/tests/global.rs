//! Global (camera) filters: the Kalman filter with the camera's scale and offset, the
//! complementary position filter with an acceleration input, the low-pass pair.

use approx::assert_relative_eq;
use quad_estimators::*;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

/// Simulated flight along X at the Kinect's 30 Hz: true position a 1 m, 0.1 Hz sinusoid about
/// 2.8 m (inside the 3.10 fit's range), acceleration input = true acceleration + 0.3 m/s²
/// noise, camera reading = 3.10's model (scale 0.8847, offset 0.297 m) + 0.025 m noise.
/// The filter that knows the camera model recovers the true position; the same filter with an
/// identity camera converges to the camera's biased reading instead (up to 0.3 m off).
#[test]
fn position_kalman_recovers_true_position_despite_scale_and_offset() {
    let dt = 1.0_f32 / 30.0;
    let cam = CameraAxis::KINECT_X;
    let base = PositionKalmanConfig {
        accel_noise_std_m_s2: 0.3,
        measurement_std_m: 0.025,
        ..Default::default()
    };
    let mut good = PositionKalman::with_sample_period(
        PositionKalmanConfig {
            camera: cam,
            ..base
        },
        dt,
    )
    .unwrap();
    let mut naive = PositionKalman::with_sample_period(base, dt).unwrap();
    let mut rng = Pcg64::seed_from_u64(3);
    let an = Normal::new(0.0, 0.3).unwrap();
    let zn = Normal::new(0.0, 0.025).unwrap();
    let w = 2.0 * core::f64::consts::PI * 0.1;
    let (mut se_good, mut se_naive, mut se_raw, mut n) = (0.0, 0.0, 0.0, 0);
    for k in 0..(60.0 / dt) as usize {
        let t = k as f64 * dt as f64;
        let p = 2.8 + 1.0 * (w * t).sin();
        let a = -w * w * (w * t).sin();
        let z = cam.reading(p as f32) as f64 + zn.sample(&mut rng);
        let u = (a + an.sample(&mut rng)) as f32;
        let eg = good.step(z as f32, u).unwrap();
        let en = naive.step(z as f32, u).unwrap();
        if t > 10.0 {
            se_good += (eg.position_m as f64 - p).powi(2);
            se_naive += (en.position_m as f64 - p).powi(2);
            se_raw += (cam.true_position(z as f32) as f64 - p).powi(2);
            n += 1;
        }
    }
    let (rg, rn, rr) = (
        (se_good / n as f64).sqrt(),
        (se_naive / n as f64).sqrt(),
        (se_raw / n as f64).sqrt(),
    );
    // Kalman with the model: below the raw (corrected) camera noise 0.025/0.8847 = 0.028 m.
    assert!(rg < 0.02, "rms error {rg} m");
    assert!(rg < rr, "no better than the corrected camera: {rg} vs {rr}");
    // Without the model: the camera's bias, 0.297 - 0.1153 p, i.e. 0.07 to 0.18 m.
    assert!(rn > 0.05, "naive filter unexpectedly accurate: {rn}");
}

/// The position Kalman's steady-state gain solves the DARE for F, H = [scale, 0], Q (4.37), R.
#[test]
fn position_kalman_steady_state_gain_equals_dare_solution() {
    let dt = 1.0_f32 / 30.0;
    let cfg = PositionKalmanConfig {
        camera: CameraAxis::KINECT_Y,
        ..Default::default()
    };
    // Q of 4.37 written out here (not taken from the crate): sigma_a² G G^T, G = [dt²/2, dt].
    let (sa2, dd) = ((cfg.accel_noise_std_m_s2 as f64).powi(2), dt as f64);
    let (q0, q1, q2) = (
        sa2 * dd.powi(4) / 4.0,
        sa2 * dd.powi(3) / 2.0,
        sa2 * dd * dd,
    );
    let (h, r, d) = (
        cfg.camera.scale as f64,
        (cfg.measurement_std_m as f64).powi(2),
        dt as f64,
    );
    let mut p = [[1.0_f64, 0.0], [0.0, 1.0]];
    for _ in 0..1_000_000 {
        let s = h * h * p[0][0] + r;
        let k = [h * p[0][0] / s, h * p[1][0] / s];
        // Posterior (I - K H) P, then F P F^T + Q.
        let post = [
            [p[0][0] - k[0] * h * p[0][0], p[0][1] - k[0] * h * p[0][1]],
            [p[1][0] - k[1] * h * p[0][0], p[1][1] - k[1] * h * p[0][1]],
        ];
        let n = [
            [
                post[0][0] + d * (post[1][0] + post[0][1]) + d * d * post[1][1] + q0,
                post[0][1] + d * post[1][1] + q1,
            ],
            [post[1][0] + d * post[1][1] + q1, post[1][1] + q2],
        ];
        let delta =
            (n[0][0] - p[0][0]).abs() + (n[0][1] - p[0][1]).abs() + (n[1][1] - p[1][1]).abs();
        p = n;
        if delta < 1e-24 {
            break;
        }
    }
    let s = h * h * p[0][0] + r;
    let k_dare = [h * p[0][0] / s, h * p[1][0] / s];
    let mut kf = PositionKalman::with_sample_period(cfg, dt).unwrap();
    for _ in 0..20_000 {
        kf.step(0.0, 0.0).unwrap();
    }
    kf.predict(0.0, dt).unwrap();
    let k = kf.gain();
    assert_relative_eq!(k[0] as f64, k_dare[0], max_relative = 1e-3);
    assert_relative_eq!(k[1] as f64, k_dare[1], max_relative = 1e-3);
}

/// Missing camera fixes: predict-only integrates the acceleration, and the covariance grows.
#[test]
fn position_kalman_predict_only() {
    let mut kf = PositionKalman::new(PositionKalmanConfig::default()).unwrap();
    kf.reset(
        PositionVelocity {
            position_m: 1.0,
            velocity_m_s: 0.5,
        },
        0.01,
        0.01,
    )
    .unwrap();
    let p0 = kf.covariance()[0][0];
    let e = kf.predict(2.0, 0.1).unwrap();
    assert_relative_eq!(
        e.position_m,
        1.0 + 0.05 + 0.5 * 2.0 * 0.01,
        max_relative = 1e-6
    );
    assert_relative_eq!(e.velocity_m_s, 0.7, max_relative = 1e-6);
    assert!(kf.covariance()[0][0] > p0);
}

/// The complementary filter follows a trajectory from a noisy camera and a consistent
/// acceleration with less error than the camera, and the velocity without a derivative's
/// noise.
#[test]
fn position_complementary_tracks_with_acceleration() {
    let dt = 1.0_f32 / 30.0;
    let mut f = PositionComplementaryFilter::with_sample_period(
        PositionComplementaryConfig {
            time_constant_s: 1.0,
            damping_ratio: 1.0,
        },
        dt,
    )
    .unwrap();
    let mut rng = Pcg64::seed_from_u64(5);
    let zn = Normal::new(0.0, 0.05).unwrap();
    let w = 2.0 * core::f64::consts::PI * 0.2;
    let (mut se_p, mut se_v, mut se_z, mut n) = (0.0, 0.0, 0.0, 0);
    for k in 0..(60.0 / dt) as usize {
        let t = k as f64 * dt as f64;
        let (p, v, a) = ((w * t).sin(), w * (w * t).cos(), -w * w * (w * t).sin());
        let z = p + zn.sample(&mut rng);
        let e = f.step(z as f32, a as f32).unwrap();
        if t > 10.0 {
            se_p += (e.position_m as f64 - p).powi(2);
            se_v += (e.velocity_m_s as f64 - v).powi(2);
            se_z += (z - p).powi(2);
            n += 1;
        }
    }
    let (rp, rv, rz) = (
        (se_p / n as f64).sqrt(),
        (se_v / n as f64).sqrt(),
        (se_z / n as f64).sqrt(),
    );
    assert!(rp < 0.5 * rz, "position rms {rp} vs camera {rz}");
    assert!(rv < 0.1, "velocity rms {rv}");
}

#[test]
fn horizontal_acceleration_signs() {
    // Nose down accelerates toward +x; right side down toward -y.
    let [ax, ay] = horizontal_acceleration(0.1, 0.1, 0.0, 0.0);
    assert!(ax > 0.0 && ay < 0.0);
    assert_relative_eq!(ax, 0.981, max_relative = 1e-6);
}

#[test]
fn low_pass_pair_predict_holds_velocity() {
    let mut f = LowPassPositionFilter::new(0.1, 0.2).unwrap();
    f.reset(PositionVelocity {
        position_m: 1.0,
        velocity_m_s: 0.3,
    })
    .unwrap();
    let e = f.predict(0.1).unwrap();
    assert_relative_eq!(e.velocity_m_s, 0.3);
    // The next fix on the line p = 1 + 0.3 t: velocity unchanged.
    let e = f.update(1.0 + 0.3 * 0.2, 0.1).unwrap();
    assert_relative_eq!(e.velocity_m_s, 0.3, max_relative = 1e-5);
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 48, rng_seed: proptest::test_runner::RngSeed::Fixed(0x9105), failure_persistence: None, ..Default::default() })]

    /// The position Kalman's covariance stays symmetric (three stored entries) and positive
    /// semi-definite over long random sequences of jittery dt, dropped fixes and camera models.
    #[test]
    fn position_kalman_covariance_stays_psd(seed in proptest::prelude::any::<u64>(), sa in 0.01_f32..5.0, sz in 0.005_f32..0.5, scale in 0.5_f32..1.5) {
        use rand::RngExt;
        let cfg = PositionKalmanConfig { accel_noise_std_m_s2: sa, measurement_std_m: sz, camera: CameraAxis { scale, offset_m: 0.3 }, ..Default::default() };
        let mut kf = PositionKalman::new(cfg).unwrap();
        let mut rng = Pcg64::seed_from_u64(seed);
        for _ in 0..1500 {
            let dt = if rng.random_bool(0.01) { rng.random_range(0.5_f32..5.0) } else { rng.random_range(0.01_f32..0.05) };
            kf.predict(rng.random_range(-3.0_f32..3.0), dt).unwrap();
            if rng.random_bool(0.7) {
                kf.correct(rng.random_range(0.0_f32..5.0)).unwrap();
            }
            let p = kf.covariance();
            proptest::prop_assert_eq!(p[0][1], p[1][0]);
            proptest::prop_assert!(p[0][0] >= 0.0 && p[1][1] >= 0.0, "{p:?}");
            let det = p[0][0] as f64 * p[1][1] as f64 - (p[0][1] as f64).powi(2);
            // Joseph form: PSD up to f32 rounding of the two products.
            proptest::prop_assert!(det >= -1e-5 * p[0][0] as f64 * p[1][1] as f64, "det {det} of {p:?}");
        }
    }
}
