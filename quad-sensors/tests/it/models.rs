//! The sensor models give the scale, offset, threshold, noise and rate they were configured with.

use quad_sensors::{
    Accelerometer, AccelerometerConfig, Altimeter, AltimeterConfig, BiasWalk, Gyro, GyroAxis,
    GyroConfig, Kinect, KinectConfig, ONE_G_M_S2, Reading, SensorError, noise_stats,
};

const N: usize = 20_000;

/// Checks mean and standard deviation of `v` against `mean` and `sigma` with tolerances from
/// the sample count: the sample mean has standard error sigma / sqrt(n), the sample standard
/// deviation about sigma / sqrt(2 n); 5 standard errors (a 1-in-2-million miss for a correct
/// model) plus f32 rounding of the readings.
fn check_stats(v: &[f64], mean: f64, sigma: f64) {
    let s = noise_stats(v).unwrap();
    let n = v.len() as f64;
    let round = 1e-6 * (1.0 + mean.abs());
    assert!(
        (s.mean - mean).abs() < 5.0 * sigma / n.sqrt() + round,
        "mean {} vs {mean}",
        s.mean
    );
    assert!(
        (s.std_dev - sigma).abs() < 5.0 * sigma / (2.0 * n).sqrt() + round,
        "std {} vs {sigma}",
        s.std_dev
    );
}

#[test]
fn altimeter_linear_branch_has_its_scale_offset_and_noise() {
    let c = AltimeterConfig::thesis();
    let mut alt = Altimeter::new(c, 21).unwrap();
    for h in [0.5f32, 2.0] {
        let v: Vec<f64> = (0..N)
            .map(|k| {
                f64::from(
                    alt.sample(f64::from(h) * 1e6 + k as f64 / 25.0, h)
                        .unwrap()
                        .value()
                        .unwrap()
                        .height_m,
                )
            })
            .collect();
        check_stats(
            &v,
            f64::from(c.scale * h + c.offset_m),
            f64::from(c.noise_std_m),
        );
    }
}

#[test]
fn altimeter_below_threshold_reads_the_floor() {
    let c = AltimeterConfig::thesis();
    let mut alt = Altimeter::new(c, 22).unwrap();
    let v: Vec<f64> = (0..N)
        .map(|k| {
            f64::from(
                alt.sample(k as f64 / 25.0, 0.1)
                    .unwrap()
                    .value()
                    .unwrap()
                    .height_m,
            )
        })
        .collect();
    check_stats(
        &v,
        f64::from(c.floor_output_m),
        f64::from(c.floor_noise_std_m),
    );
}

#[test]
fn altimeter_threshold_is_the_configured_one() {
    // Move the threshold to 1 m: 0.95 m must read the floor, 1.05 m the linear branch, each
    // with its own noise (the thesis preset alone cannot tell a configured threshold from a
    // hard-coded 0.26 m).
    let c = AltimeterConfig {
        threshold_m: 1.0,
        ..AltimeterConfig::thesis()
    };
    let mut alt = Altimeter::new(c, 24).unwrap();
    for (h, mean, sigma) in [
        (0.95f32, c.floor_output_m, c.floor_noise_std_m),
        (1.05, c.scale * 1.05 + c.offset_m, c.noise_std_m),
    ] {
        let v: Vec<f64> = (0..N)
            .map(|k| {
                let t = f64::from(h) * 1e5 + k as f64 / 25.0;
                f64::from(alt.sample(t, h).unwrap().value().unwrap().height_m)
            })
            .collect();
        check_stats(&v, f64::from(mean), f64::from(sigma));
    }
    // The thesis preset: the branch changes at 0.26 m (0.27 m floor, 1.2256 h - 0.0441 from
    // 0.26 m on).
    let t = AltimeterConfig::thesis();
    assert_eq!(t.nominal_output_m(0.2599), Some(0.27));
    approx::assert_abs_diff_eq!(
        t.nominal_output_m(0.26).unwrap(),
        1.2256 * 0.26 - 0.0441,
        epsilon = 1e-6
    );
    assert_eq!(t.nominal_output_m(6.0001), None);
}

#[test]
fn kinect_valid_area_is_the_fitted_range() {
    // Equation 3.10: 1.641 < x < 3.936 and 2.009 < y < 3.837 (true positions, m).
    let mut k = Kinect::new(KinectConfig::thesis(), 32).unwrap();
    let mut t = 0.0;
    let mut at = |p: [f32; 2]| {
        t += 1.0;
        k.sample(t, p).unwrap()
    };
    assert!(matches!(at([1.65, 2.9]), Reading::Value(_)));
    assert!(matches!(at([3.93, 3.83]), Reading::Value(_)));
    assert!(matches!(at([2.8, 2.01]), Reading::Value(_)));
    assert_eq!(at([1.63, 2.9]), Reading::OutOfRange);
    assert_eq!(at([3.94, 2.9]), Reading::OutOfRange);
    assert_eq!(at([2.8, 2.0]), Reading::OutOfRange);
    assert_eq!(at([2.8, 3.84]), Reading::OutOfRange);
}

#[test]
fn altimeter_range_rate_and_units() {
    let mut alt = Altimeter::new(AltimeterConfig::thesis(), 23).unwrap();
    assert_eq!(alt.sample(0.0, 6.5).unwrap(), Reading::OutOfRange);
    // 200 Hz asks for one second: 25 readings.
    let due = (1..=200)
        .filter(|k| alt.sample(f64::from(*k) / 200.0, 1.0).unwrap().was_due())
        .count();
    assert_eq!(due, 25);
    let r = alt.sample(2.0, 1.0).unwrap().value().unwrap();
    approx::assert_relative_eq!(r.height_cm(), 100.0 * r.height_m);
}

#[test]
fn kinect_has_its_scale_offset_noise_and_rate() {
    let c = KinectConfig::thesis();
    let mut k = Kinect::new(c, 31).unwrap();
    let p = [2.5f32, 3.0];
    let fixes: Vec<[f32; 2]> = (0..N)
        .map(|i| k.sample(i as f64 / 30.0, p).unwrap().value().unwrap())
        .collect();
    let xs: Vec<f64> = fixes.iter().map(|f| f64::from(f[0])).collect();
    let ys: Vec<f64> = fixes.iter().map(|f| f64::from(f[1])).collect();
    check_stats(
        &xs,
        f64::from(c.x.scale * p[0] + c.x.offset_m),
        f64::from(c.x.noise_std_m),
    );
    check_stats(
        &ys,
        f64::from(c.y.scale * p[1] + c.y.offset_m),
        f64::from(c.y.noise_std_m),
    );
    // Outside the identified area: no fix; 30 Hz.
    assert_eq!(k.sample(1e4, [1.0, 3.0]).unwrap(), Reading::OutOfRange);
    let due = (1..=300)
        .filter(|i| k.sample(1e4 + f64::from(*i) / 300.0, p).unwrap().was_due())
        .count();
    assert_eq!(due, 30);
}

#[test]
fn gyro_white_noise_and_walk_steps_have_their_sigmas() {
    let c = GyroConfig::thesis();
    let mut g = Gyro::new(c, 41).unwrap();
    let ps = g.per_sample();
    let mut white = Vec::new();
    let mut steps = Vec::new();
    let mut last = g.walking_bias_rad_s();
    for k in 0..N {
        let t = k as f64 / 200.0;
        let walk = g.walking_bias_rad_s();
        let r = g.sample(t, [0.0; 3]).unwrap().value().unwrap();
        // Roll: output minus constant bias minus walking bias is the white noise.
        white.push(f64::from(r[0] - c.axes[0].constant_bias_rad_s - walk[0]));
        let now = g.walking_bias_rad_s();
        steps.push(f64::from(now[0]) - f64::from(last[0]));
        last = now;
    }
    check_stats(&white, 0.0, f64::from(ps[0].white_std_rad_s));
    // The walk accumulates one step per sample with sigma_b = BS sqrt(dt / tau).
    approx::assert_relative_eq!(
        ps[0].walk_step_std_rad_s,
        0.00012 * (0.005f32 / 30.0).sqrt(),
        max_relative = 1e-5
    );
    check_stats(&steps, 0.0, f64::from(ps[0].walk_step_std_rad_s));
}

#[test]
fn gyro_walk_grows_with_time_when_asked_slower_than_its_rate() {
    // A 200 Hz gyro read at 20 Hz (nine due times skipped between readings): the walking bias
    // must still take one sigma_b step per 5 ms period, so consecutive readings differ by
    // K sqrt(0.05 s), not K sqrt(0.005 s) (sqrt(10) = 3.2 times less, which a walk stepped
    // only per returned reading would give).
    let k = 1.0e-3f32; // rad/s/sqrt(s)
    let axis = GyroAxis {
        constant_bias_rad_s: 0.0,
        bias_drift_rad_s2: 0.0,
        angle_random_walk_rad_sqrt_s: 0.0,
        bias_walk: BiasWalk::RateRandomWalk {
            rad_s_per_sqrt_s: k,
        },
    };
    let mut g = Gyro::new(
        GyroConfig {
            rate_hz: 200.0,
            axes: [axis; 3],
        },
        12,
    )
    .unwrap();
    let readings: Vec<f64> = (0..N)
        .map(|i| {
            f64::from(
                g.sample(i as f64 / 20.0, [0.0; 3])
                    .unwrap()
                    .value()
                    .unwrap()[0],
            )
        })
        .collect();
    let steps: Vec<f64> = readings.windows(2).map(|w| w[1] - w[0]).collect();
    // f32 readings of a walk up to ~5 sigma_walk(1000 s) = 0.16 rad/s: rounding 1e-8, far
    // below the 2.2e-4 steps; check_stats adds it.
    check_stats(&steps, 0.0, f64::from(k) * 0.05f64.sqrt());
}

#[test]
fn gyro_pitch_bias_drifts_linearly() {
    let mut c = GyroConfig::thesis();
    for a in &mut c.axes {
        a.angle_random_walk_rad_sqrt_s = 0.0;
        a.bias_walk = quad_sensors::BiasWalk::None;
    }
    let mut g = Gyro::new(c, 1).unwrap();
    let r0 = g.sample(10.0, [0.0; 3]).unwrap().value().unwrap();
    let r1 = g.sample(110.0, [0.0; 3]).unwrap().value().unwrap();
    approx::assert_relative_eq!(r0[1], -4.97e-5, max_relative = 1e-5);
    // Time counts from the first sample: 100 s later the bias moved by -6.22e-3 rad/s.
    approx::assert_relative_eq!(r1[1] - r0[1], -6.22e-3, max_relative = 1e-3);
}

#[test]
fn accelerometer_measures_specific_force_with_range_and_quantisation() {
    let mut a = Accelerometer::new(
        AccelerometerConfig {
            noise_std_g: [0.0; 3],
            ..AccelerometerConfig::ardrone()
        },
        2,
    )
    .unwrap();
    let lsb = 4.0 / 1024.0;
    // Level at rest: +1 G on z, exactly one code.
    let r = a
        .sample(0.0, [0.0, 0.0, ONE_G_M_S2])
        .unwrap()
        .value()
        .unwrap();
    assert_eq!(r.specific_force_g, [0.0, 0.0, 1.0]);
    approx::assert_relative_eq!(r.specific_force_m_s2()[2], ONE_G_M_S2);
    // Free fall: zero.
    let r = a.sample(1.0, [0.0; 3]).unwrap().value().unwrap();
    assert_eq!(r.specific_force_g, [0.0; 3]);
    // Saturation at the 10-bit top code, 2 G - 1 lsb, and -2 G.
    let r = a
        .sample(
            2.0,
            [5.0 * ONE_G_M_S2, -5.0 * ONE_G_M_S2, 0.3 * lsb * ONE_G_M_S2],
        )
        .unwrap()
        .value()
        .unwrap();
    approx::assert_relative_eq!(r.specific_force_g[0], 2.0 - lsb);
    approx::assert_relative_eq!(r.specific_force_g[1], -2.0);
    assert_eq!(r.specific_force_g[2], 0.0);
}

#[test]
fn accelerometer_noise_has_its_sigma() {
    let c = AccelerometerConfig {
        lsb_g: None,
        range_g: None,
        bias_g: [0.01, 0.0, 0.0],
        ..AccelerometerConfig::ardrone()
    };
    let mut a = Accelerometer::new(c, 3).unwrap();
    let v: Vec<f64> = (0..N)
        .map(|k| {
            f64::from(
                a.sample(k as f64 / 200.0, [0.0, 0.0, ONE_G_M_S2])
                    .unwrap()
                    .value()
                    .unwrap()
                    .specific_force_g[0],
            )
        })
        .collect();
    check_stats(&v, 0.01, f64::from(c.noise_std_g[0]));
}

#[test]
fn specific_force_helper_feeds_the_accelerometer() {
    let f = quad_sensors::specific_force_body(
        [1.0, 0.0, 0.0],
        &quad_dynamics::EulerAngles::new(0.0, 0.0, 0.0),
    );
    approx::assert_abs_diff_eq!(f[0], 1.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(f[2], quad_dynamics::GRAVITY_M_S2, epsilon = 1e-12);
}

#[test]
fn same_seed_is_bit_identical_and_sensors_do_not_disturb_each_other() {
    let run = |with_others: bool| {
        let mut g = Gyro::new(GyroConfig::thesis(), 7).unwrap();
        let mut alt = Altimeter::new(AltimeterConfig::thesis(), 7).unwrap();
        let mut out = Vec::new();
        for k in 0..2000 {
            let t = k as f64 / 200.0;
            if with_others {
                let _ = alt.sample(t, 1.0).unwrap();
            }
            out.extend(
                g.sample(t, [0.1, 0.2, 0.3])
                    .unwrap()
                    .value()
                    .unwrap()
                    .map(f32::to_bits),
            );
        }
        out
    };
    let a = run(false);
    assert_eq!(a, run(false));
    assert_eq!(a, run(true));
    // Golden values: the first roll reading of seed 7, pinned so a change of generator,
    // stream or draw order shows up (same build: the same bits on every run).
    let mut g = Gyro::new(GyroConfig::thesis(), 7).unwrap();
    let first = g.sample(0.0, [0.0; 3]).unwrap().value().unwrap();
    assert_eq!(
        first[0].to_bits(),
        GOLDEN_FIRST_ROLL_BITS,
        "got {:#x} ({})",
        first[0].to_bits(),
        first[0]
    );
    // Another seed gives other readings.
    let mut h = Gyro::new(GyroConfig::thesis(), 8).unwrap();
    assert_ne!(
        h.sample(0.0, [0.0; 3]).unwrap().value().unwrap()[0].to_bits(),
        first[0].to_bits()
    );
}

const GOLDEN_FIRST_ROLL_BITS: u32 = 0x3b83_6332;

#[test]
fn errors_leave_state_unchanged() {
    let mut g = Gyro::new(GyroConfig::thesis(), 9).unwrap();
    let mut h = g.clone();
    g.sample(0.0, [0.0; 3]).unwrap();
    assert_eq!(
        g.sample(-1.0, [0.0; 3]),
        Err(SensorError::TimeWentBackwards)
    );
    assert_eq!(
        g.sample(f64::NAN, [0.0; 3]),
        Err(SensorError::NonFiniteInput)
    );
    assert_eq!(
        g.sample(0.005, [f32::INFINITY, 0.0, 0.0]),
        Err(SensorError::NonFiniteInput)
    );
    h.sample(0.0, [0.0; 3]).unwrap();
    assert_eq!(
        g.sample(0.005, [0.0; 3]).unwrap(),
        h.sample(0.005, [0.0; 3]).unwrap()
    );
}
