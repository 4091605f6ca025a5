//! Angle/bias Kalman filters: covariance properties, bias convergence, steady-state gain
//! against the discrete Riccati equation, and the driver variant against a separately written
//! implementation of the published recurrences.

#![allow(
    clippy::needless_range_loop,
    reason = "2x2 matrix indices read as the math"
)]

use approx::assert_relative_eq;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use quad_estimators::*;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

fn cfg(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x6a1a),
        failure_persistence: None,
        ..Config::default()
    }
}

type M2 = [[f64; 2]; 2];

fn mul(a: M2, b: M2) -> M2 {
    let mut c = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    c
}
fn tr(a: M2) -> M2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}
fn add(a: M2, b: M2) -> M2 {
    [
        [a[0][0] + b[0][0], a[0][1] + b[0][1]],
        [a[1][0] + b[1][0], a[1][1] + b[1][1]],
    ]
}

/// Full-matrix f64 Kalman filter for `x = (theta, b)`, written from the textbook equations
/// with no symmetry assumption: the reference for the f32 filter.
struct RefKf {
    x: [f64; 2],
    p: M2,
    arw2: f64,
    brw2: f64,
    r: f64,
    joseph: bool,
}

impl RefKf {
    fn predict(&mut self, g: f64, dt: f64) {
        let f = [[1.0, -dt], [0.0, 1.0]];
        self.x = [self.x[0] + dt * (g - self.x[1]), self.x[1]];
        self.p = add(
            mul(mul(f, self.p), tr(f)),
            [[self.arw2 * dt, 0.0], [0.0, self.brw2 * dt]],
        );
    }
    fn correct(&mut self, z: f64) {
        let s = self.p[0][0] + self.r;
        let k = [self.p[0][0] / s, self.p[1][0] / s];
        let y = z - self.x[0];
        self.x = [self.x[0] + k[0] * y, self.x[1] + k[1] * y];
        let a = [[1.0 - k[0], 0.0], [-k[1], 1.0]];
        self.p = if self.joseph {
            add(
                mul(mul(a, self.p), tr(a)),
                [
                    [k[0] * k[0] * self.r, k[0] * k[1] * self.r],
                    [k[1] * k[0] * self.r, k[1] * k[1] * self.r],
                ],
            )
        } else {
            mul(a, self.p)
        };
    }
}

proptest! {
    #![proptest_config(cfg(48))]

    /// Over long random sequences (gyro rates, accelerometer angles, jittery and occasionally
    /// huge dt, missing measurements) the covariance stays symmetric (stored as three entries;
    /// the full-matrix reference confirms the off-diagonal formula) and positive
    /// semi-definite, and the f32 filter tracks the f64 reference.
    #[test]
    fn covariance_symmetric_psd_and_tracks_reference(seed in any::<u64>(), joseph in any::<bool>(),
            arw in 1e-4_f32..0.1, brw in 1e-5_f32..0.1, sz in 0.01_f32..1.0) {
        let config = AngleBiasKalmanConfig {
            angle_random_walk_rad_sqrt_s: arw,
            bias_random_walk_rad_s_sqrt_s: brw,
            measurement_std_rad: sz,
            initial_angle_std_rad: 0.5,
            initial_bias_std_rad_s: 0.1,
            covariance_update: if joseph { CovarianceUpdate::Joseph } else { CovarianceUpdate::Textbook },
        };
        let mut kf = AngleBiasKalman::new(config).unwrap();
        let mut rf = RefKf { x: [0.0; 2], p: [[0.25, 0.0], [0.0, 0.01]], arw2: (arw as f64).powi(2), brw2: (brw as f64).powi(2), r: (sz as f64).powi(2), joseph };
        let mut rng = Pcg64::seed_from_u64(seed);
        for _ in 0..1500 {
            let g = rng.random_range(-3.0_f32..3.0);
            let dt = if rng.random_bool(0.01) { rng.random_range(1.0_f32..10.0) } else { rng.random_range(0.001_f32..0.05) };
            kf.predict(g, dt).unwrap();
            rf.predict(g as f64, dt as f64);
            if rng.random_bool(0.8) {
                let z = rng.random_range(-1.0_f32..1.0);
                kf.correct(z).unwrap();
                rf.correct(z as f64);
            }
            let p = kf.covariance();
            prop_assert_eq!(p[0][1], p[1][0]);
            // PSD: diagonal >= 0 and determinant >= 0 up to f32 rounding of its two products.
            prop_assert!(p[0][0] >= 0.0 && p[1][1] >= 0.0, "{p:?}");
            let det = p[0][0] as f64 * p[1][1] as f64 - (p[0][1] as f64).powi(2);
            prop_assert!(det >= -1e-5 * p[0][0] as f64 * p[1][1] as f64, "det {det} of {p:?}");
            // The reference is symmetric to f64 rounding: the off-diagonal formula agrees.
            let sc = rf.p[0][0].abs().max(rf.p[1][1].abs());
            prop_assert!((rf.p[0][1] - rf.p[1][0]).abs() <= 1e-9 * sc);
            // f32 vs f64: the filter is stable, so rounding does not accumulate; 1e-3 of each
            // entry's own scale sqrt(P_ii P_jj) (which bounds |P_ij|) is ample yet catches any
            // wrong term.
            for i in 0..2 { for j in 0..2 {
                let scale = (rf.p[i][i] * rf.p[j][j]).sqrt();
                prop_assert!((p[i][j] as f64 - rf.p[i][j]).abs() <= 1e-3 * scale + 1e-15, "P[{i}][{j}] {} vs {}", p[i][j], rf.p[i][j]);
            }}
        }
        prop_assert!((kf.angle_rad() as f64 - rf.x[0]).abs() <= 1e-2 * (1.0 + rf.x[0].abs()));
        prop_assert!((kf.bias_rad_s() as f64 - rf.x[1]).abs() <= 1e-2 * (1.0 + rf.x[1].abs()));
    }
}

/// A constant gyro bias is found: simulated flight at 200 Hz, true roll a 0.2 rad 0.5 Hz
/// sinusoid, gyro = rate + 0.02 rad/s bias + white noise (the thesis' pitch-gyro ARW),
/// accelerometer angle = truth + 0.05 rad noise.
#[test]
fn bias_estimate_converges_to_constant_gyro_bias() {
    let (dt, bias, arw, sz) = (0.005_f32, 0.02_f32, 0.0003_f32, 0.05_f32);
    let config = AngleBiasKalmanConfig {
        angle_random_walk_rad_sqrt_s: arw,
        bias_random_walk_rad_s_sqrt_s: 1e-3,
        measurement_std_rad: sz,
        ..AngleBiasKalmanConfig::default()
    };
    let mut kf = AngleBiasKalman::with_sample_period(config, dt).unwrap();
    let mut rng = Pcg64::seed_from_u64(42);
    let gyro_noise = Normal::new(0.0, (arw / dt.sqrt()) as f64).unwrap();
    let meas_noise = Normal::new(0.0, sz as f64).unwrap();
    let w = 2.0 * core::f64::consts::PI * 0.5;
    for k in 0..(120.0 / dt) as usize {
        let t = k as f64 * dt as f64;
        let rate = 0.2 * w * (w * t).cos();
        let angle = 0.2 * (w * t).sin();
        let g = (rate + bias as f64 + gyro_noise.sample(&mut rng)) as f32;
        let z = (angle + meas_noise.sample(&mut rng)) as f32;
        kf.step(g, z).unwrap();
    }
    let sd = (kf.covariance()[1][1]).sqrt();
    let err = (kf.bias_rad_s() - bias).abs();
    // Within 4 standard deviations of the filter's own uncertainty, and within 10 %.
    assert!(
        err <= 4.0 * sd,
        "bias {} vs {bias}, sd {sd}",
        kf.bias_rad_s()
    );
    assert!(err <= 0.1 * bias, "bias {} vs {bias}", kf.bias_rad_s());
}

/// Steady-state gain = solution of the discrete algebraic Riccati equation
/// `P = F (P - P H^T (H P H^T + R)^-1 H P) F^T + Q` (a-priori form) for the same F, H, Q, R,
/// solved in f64 (by fixed-point iteration, then checked by its residual).
#[test]
fn steady_state_gain_equals_dare_solution() {
    for (dt, config) in [
        (0.005_f32, AngleBiasKalmanConfig::default()),
        (
            0.04,
            AngleBiasKalmanConfig::from_per_sample(0.0015, 2.66e-5, 0.04, 0.05).unwrap(),
        ),
        (
            0.04,
            AngleBiasKalmanConfig {
                angle_random_walk_rad_sqrt_s: 0.01,
                bias_random_walk_rad_s_sqrt_s: 0.1,
                measurement_std_rad: 0.02,
                ..Default::default()
            },
        ),
    ] {
        // Q from 4.23 in density form, written out here (not taken from the crate).
        let q0 = (config.angle_random_walk_rad_sqrt_s as f64).powi(2) * dt as f64;
        let q1 = (config.bias_random_walk_rad_s_sqrt_s as f64).powi(2) * dt as f64;
        let r = (config.measurement_std_rad as f64).powi(2);
        let dtd = dt as f64;
        let f = [[1.0, -dtd], [0.0, 1.0]];
        let step = |p: M2| -> M2 {
            let s = p[0][0] + r;
            let post = [
                [
                    p[0][0] - p[0][0] * p[0][0] / s,
                    p[0][1] - p[0][0] * p[0][1] / s,
                ],
                [
                    p[1][0] - p[1][0] * p[0][0] / s,
                    p[1][1] - p[1][0] * p[0][1] / s,
                ],
            ];
            add(mul(mul(f, post), tr(f)), [[q0, 0.0], [0.0, q1]])
        };
        let mut p: M2 = [[1.0, 0.0], [0.0, 1.0]];
        for _ in 0..2_000_000 {
            let n = step(p);
            let d =
                (n[0][0] - p[0][0]).abs() + (n[0][1] - p[0][1]).abs() + (n[1][1] - p[1][1]).abs();
            p = n;
            if d < 1e-22 {
                break;
            }
        }
        let res = step(p);
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (res[i][j] - p[i][j]).abs() <= 1e-12 * p[0][0].abs().max(p[1][1].abs()),
                    "not a DARE solution"
                );
            }
        }
        let k_dare = [p[0][0] / (p[0][0] + r), p[1][0] / (p[0][0] + r)];

        let mut kf = AngleBiasKalman::with_sample_period(config, dt).unwrap();
        for _ in 0..200_000 {
            kf.step(0.0, 0.0).unwrap();
        }
        kf.predict(0.0, dt).unwrap();
        let k = kf.gain();
        // f32 Riccati recursion at steady state: relative accuracy about 1e-4 (P's entries
        // differ by orders of magnitude; rounding of Q ~ 1e-7 P added each step); 2e-3 is
        // far tighter than any error in F, Q or the update would leave.
        assert_relative_eq!(k[0] as f64, k_dare[0], max_relative = 2e-3);
        assert_relative_eq!(k[1] as f64, k_dare[1], max_relative = 2e-3);
    }
}

/// Q as 4.23 writes it: `diag(sigma_n² dt², sigma_b²)` at the identification's period.
#[test]
fn process_noise_is_4_23_at_the_identification_period() {
    let (sn, sb, dt) = (0.0015_f32, 2.66e-5_f32, 0.04_f32);
    let c = AngleBiasKalmanConfig::from_per_sample(sn, sb, dt, 0.05).unwrap();
    let [q0, q1] = c.process_noise(dt);
    assert_relative_eq!(q0, sn * sn * dt * dt, max_relative = 1e-5);
    assert_relative_eq!(q1, sb * sb, max_relative = 1e-5);
}

/// The driver's recurrences, written out a second time from
/// `shared/reference/ardrone-driver-interface.md`, as plain C-style code.
#[derive(Clone, Copy)]
struct DriverKalman {
    angle: f32,
    bias: f32,
    p00: f32,
    p01: f32,
    p10: f32,
    p11: f32,
}

const Q_ANGLE: f32 = 0.001;
const Q_GYRO: f32 = 0.003;
const R_ANGLE: f32 = 0.69;

impl DriverKalman {
    fn predict(&mut self, gyro: f32, dt: f32) {
        self.angle += dt * (gyro - self.bias);
        self.p00 += -dt * (self.p10 + self.p01) + Q_ANGLE * dt;
        self.p01 += -dt * self.p11;
        self.p10 += -dt * self.p11;
        self.p11 += Q_GYRO * dt;
    }
    fn update(&mut self, angle_m: f32) {
        let y = angle_m - self.angle;
        let s = self.p00 + R_ANGLE;
        let k0 = self.p00 / s;
        let k1 = self.p10 / s;
        self.angle += k0 * y;
        self.bias += k1 * y;
        self.p00 -= k0 * self.p00;
        self.p01 -= k0 * self.p01;
        self.p10 -= k1 * self.p00;
        self.p11 -= k1 * self.p01;
    }
}

proptest! {
    #![proptest_config(cfg(64))]

    /// Bit for bit the same numbers as the driver's recurrences, with its defaults, over
    /// random sequences of rates, accelerometer angles (from random accelerations through the
    /// driver's atan2 signs) and jittery dt.
    #[test]
    fn driver_variant_matches_reference_bit_for_bit(seed in any::<u64>(), roll in any::<bool>()) {
        let mut ours = ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap();
        let mut theirs = DriverKalman { angle: 0.0, bias: 0.0, p00: 0.0, p01: 0.0, p10: 0.0, p11: 0.0 };
        let mut rng = Pcg64::seed_from_u64(seed);
        for _ in 0..2000 {
            let g = rng.random_range(-4.0_f32..4.0);
            let dt = rng.random_range(0.003_f32..0.008);
            let (ax, ay, az) = (rng.random_range(-0.5_f32..0.5), rng.random_range(-0.5_f32..0.5), rng.random_range(0.5_f32..1.5));
            let t = AccelTilt::from_accel(ax, ay, az).unwrap();
            let z = if roll { t.roll_rad } else { t.pitch_rad };
            // The driver's own accelerometer angle formulas.
            let z_driver = if roll { ay.atan2(az) } else { -ax.atan2(az) };
            prop_assert_eq!(z.to_bits(), z_driver.to_bits());
            let a = ours.update(g, z, dt).unwrap();
            theirs.predict(g, dt);
            theirs.update(z_driver);
            prop_assert_eq!(a.to_bits(), theirs.angle.to_bits());
            prop_assert_eq!(ours.bias_rad_s().to_bits(), theirs.bias.to_bits());
            let p = ours.covariance();
            prop_assert_eq!([p[0][0], p[0][1], p[1][0], p[1][1]].map(f32::to_bits),
                            [theirs.p00, theirs.p01, theirs.p10, theirs.p11].map(f32::to_bits));
        }
    }
}

/// Where the driver differs from the textbook: its covariance loses symmetry after the first
/// update with a nonzero `P10`, and its `P00` differs from `F P F^T + Q` by the missing
/// `dt² P11` term.
#[test]
fn driver_covariance_differs_from_textbook() {
    let mut d = ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap();
    for _ in 0..100 {
        d.update(0.1, 0.05, 0.005).unwrap();
    }
    let p = d.covariance();
    assert!(p[0][1] != p[1][0], "driver P01 = P10 = {}", p[0][1]);
    // Textbook update of the same prior would keep P10 = P01 (exactly, here, to rounding).
    let mut t = d;
    let before = t.covariance();
    t.predict(0.0, 0.005).unwrap();
    let after = t.covariance();
    let dt = 0.005_f32;
    let textbook_p00 =
        before[0][0] - dt * (before[0][1] + before[1][0]) + dt * dt * before[1][1] + 0.001 * dt;
    assert!((after[0][0] - textbook_p00).abs() > 0.0);
    assert_relative_eq!(
        textbook_p00 - after[0][0],
        dt * dt * before[1][1],
        max_relative = 1e-2
    );
}

/// The driver's documented start and the `dt = 0` first sample: `correct` alone.
#[test]
fn driver_first_sample_with_zero_dt() {
    let mut d = ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap();
    assert_eq!(
        d.update(0.1, 0.2, 0.0),
        Err(EstimatorError::InvalidTimeStep)
    );
    // With P = 0 the correction does nothing, exactly as the driver's.
    d.correct(0.2).unwrap();
    assert_eq!(d.angle_rad(), 0.0);
    assert_eq!(d.covariance(), [[0.0; 2]; 2]);
}

/// Table 3.3's bias-walk column against its own equation 3.12, `sigma_b = BS sqrt(dt / tau)`
/// at 25 Hz: the pitch and yaw rows follow; the roll row (BS 0.00012 rad/s at 30 s) gives
/// 4.38e-6 rad/s, not the 9.13e-6 printed (that would need tau of about 6.9 s).
#[test]
fn table_3_3_roll_bias_walk_does_not_follow_3_12() {
    let sigma_b = |bs: f64, tau: f64| bs * (0.04 / tau).sqrt();
    assert_relative_eq!(sigma_b(0.00023, 3.0), 2.66e-5, max_relative = 5e-3);
    assert_relative_eq!(sigma_b(0.00013, 3.0), 1.50e-5, max_relative = 5e-3);
    let roll = sigma_b(0.00012, 30.0);
    assert_relative_eq!(roll, 4.38e-6, max_relative = 5e-3);
    assert!(9.13e-6 / roll > 2.0);
}
