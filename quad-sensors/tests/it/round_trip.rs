//! Generate gyro data with known noise, identify it back.

use quad_sensors::{
    AllanDeviation, BiasWalk, Gyro, GyroAxis, GyroConfig, NoiseEstimate, TauGrid,
    identify_gyro_noise,
};

const RATE_HZ: f64 = 200.0;
const ARW: f32 = 0.0003; // rad/sqrt(s), Table 3.3's pitch gyro
const RRW: f32 = 1.0e-4; // rad/s/sqrt(s)

/// One hour of 200 Hz samples of axis x, white noise + random walk (+ constant bias, which the
/// Allan deviation ignores).
fn one_hour(seed: u64) -> Vec<f64> {
    let axis = GyroAxis {
        constant_bias_rad_s: 8.83e-4,
        bias_drift_rad_s2: 0.0,
        angle_random_walk_rad_sqrt_s: ARW,
        bias_walk: BiasWalk::RateRandomWalk {
            rad_s_per_sqrt_s: RRW,
        },
    };
    let mut gyro = Gyro::new(
        GyroConfig {
            rate_hz: RATE_HZ as f32,
            axes: [axis; 3],
        },
        seed,
    )
    .unwrap();
    (0..720_000)
        .map(|k| {
            f64::from(
                gyro.sample(k as f64 / RATE_HZ, [0.0; 3])
                    .unwrap()
                    .value()
                    .unwrap()[0],
            )
        })
        .collect()
}

#[test]
fn round_trip_recovers_arw_within_2_percent_and_rrw_within_10_percent() {
    // Two seeds, so that a lucky draw cannot carry the test.
    for seed in [1u64, 2] {
        let y = one_hour(seed);
        let adev = AllanDeviation::compute_alloc(&y, RATE_HZ, TauGrid::Octave).unwrap();
        let noise = identify_gyro_noise(&adev).unwrap();
        let arw = noise
            .angle_random_walk
            .term()
            .expect("white noise is identifiable");
        let rrw = noise
            .rate_random_walk
            .term()
            .expect("random walk is identifiable");
        let arw_err = (arw.value / f64::from(ARW) - 1.0).abs();
        let rrw_err = (rrw.value / f64::from(RRW) - 1.0).abs();
        println!(
            "seed {seed}: ARW error {:.2} %, RRW error {:.2} %",
            100.0 * arw_err,
            100.0 * rrw_err
        );
        assert!(
            arw_err < 0.02,
            "seed {seed}: ARW {} off by {:.2} %",
            arw.value,
            100.0 * arw_err
        );
        assert!(
            rrw_err < 0.10,
            "seed {seed}: RRW {} off by {:.2} %",
            rrw.value,
            100.0 * rrw_err
        );
        // White noise dominates the short taus, the random walk the long ones.
        assert!(arw.tau_max_s < rrw.tau_min_s);
        assert_eq!(
            noise.bias_instability,
            NoiseEstimate::NotIdentifiable,
            "seed {seed}"
        );
    }
}

#[test]
fn white_noise_alone_gives_only_arw() {
    let axis = GyroAxis {
        constant_bias_rad_s: 0.0,
        bias_drift_rad_s2: 0.0,
        angle_random_walk_rad_sqrt_s: 0.001,
        bias_walk: BiasWalk::None,
    };
    let mut gyro = Gyro::new(
        GyroConfig {
            rate_hz: 100.0,
            axes: [axis; 3],
        },
        5,
    )
    .unwrap();
    let y: Vec<f64> = (0..100_000)
        .map(|k| {
            f64::from(
                gyro.sample(k as f64 / 100.0, [0.0; 3])
                    .unwrap()
                    .value()
                    .unwrap()[2],
            )
        })
        .collect();
    let adev = AllanDeviation::compute_alloc(
        &y,
        100.0,
        TauGrid::Decade {
            points_per_decade: 5,
        },
    )
    .unwrap();
    let noise = identify_gyro_noise(&adev).unwrap();
    approx::assert_relative_eq!(
        noise.angle_random_walk.value().unwrap(),
        0.001,
        max_relative = 0.02
    );
    assert_eq!(noise.rate_random_walk, NoiseEstimate::NotIdentifiable);
    assert_eq!(noise.bias_instability, NoiseEstimate::NotIdentifiable);
}

#[test]
fn linear_drift_shows_as_rate_ramp() {
    // Table 3.3's pitch gyro: -6.22e-5 rad/s per s over an hour dominates the long taus.
    let axis = GyroAxis {
        constant_bias_rad_s: 0.0,
        bias_drift_rad_s2: -6.22e-5,
        angle_random_walk_rad_sqrt_s: 0.0003,
        bias_walk: BiasWalk::None,
    };
    let mut gyro = Gyro::new(
        GyroConfig {
            rate_hz: 50.0,
            axes: [axis; 3],
        },
        8,
    )
    .unwrap();
    let y: Vec<f64> = (0..180_000)
        .map(|k| {
            f64::from(
                gyro.sample(k as f64 / 50.0, [0.0; 3])
                    .unwrap()
                    .value()
                    .unwrap()[1],
            )
        })
        .collect();
    let adev = AllanDeviation::compute_alloc(&y, 50.0, TauGrid::Octave).unwrap();
    let noise = identify_gyro_noise(&adev).unwrap();
    // A pure ramp R gives sigma = R tau / sqrt(2) exactly; the white noise hardly touches the
    // long taus, so 5 % is ample.
    approx::assert_relative_eq!(
        noise.rate_ramp.value().unwrap(),
        6.22e-5,
        max_relative = 0.05
    );
    approx::assert_relative_eq!(
        noise.angle_random_walk.value().unwrap(),
        0.0003,
        max_relative = 0.02
    );
}

#[test]
fn thesis_bias_instability_walk_has_allan_deviation_bs_over_sqrt3_at_tau() {
    // Equation 3.6 with the yaw gyro's BS = 0.00013 rad/s at tau = 3 s, no white noise: the
    // walk's rate random walk is K = BS / sqrt(tau), and its Allan deviation at tau is
    // K sqrt(tau / 3) = BS / sqrt(3), not BS.
    let (bs, tau) = (0.00013f32, 3.0f32);
    let axis = GyroAxis {
        constant_bias_rad_s: 0.0,
        bias_drift_rad_s2: 0.0,
        angle_random_walk_rad_sqrt_s: 0.0,
        bias_walk: BiasWalk::BiasInstability {
            bias_instability_rad_s: bs,
            averaging_time_s: tau,
        },
    };
    let mut gyro = Gyro::new(
        GyroConfig {
            rate_hz: 200.0,
            axes: [axis; 3],
        },
        3,
    )
    .unwrap();
    let y: Vec<f64> = (0..720_000)
        .map(|k| {
            f64::from(
                gyro.sample(k as f64 / 200.0, [0.0; 3])
                    .unwrap()
                    .value()
                    .unwrap()[0],
            )
        })
        .collect();
    let adev = AllanDeviation::compute_alloc(&y, 200.0, TauGrid::Custom(&[600])).unwrap();
    let at_tau = adev.points()[0];
    approx::assert_relative_eq!(at_tau.tau_s, 3.0);
    // 1200 s of independent clusters of 3 s: the estimate's relative scatter is below 3 %;
    // BS / sqrt(3) and BS differ by 42 %.
    let expected = f64::from(bs) / 3f64.sqrt();
    approx::assert_relative_eq!(at_tau.deviation, expected, max_relative = 0.06);
}

#[test]
fn flat_region_gives_bias_instability() {
    // A flat stretch from a sum of first-order Gauss-Markov processes (correlation times 3 s to
    // 300 s, two per decade, equal variances) over white noise: the curve falls as white
    // noise, flattens around 0.3..10 s, then rises. The flat stretch must come out as a bias
    // instability whose value is that stretch's level / 0.664.
    let rate = 50.0f64;
    let dt = 1.0 / rate;
    let taus: Vec<f64> = (0..5)
        .map(|k| 3.0 * 10f64.powf(f64::from(k) / 2.0))
        .collect();
    let sigma_gm = 1.0e-3; // stationary standard deviation of each process (rad/s)
    let mut rng = quad_sensors::NoiseRng::new(77, 1);
    let mut state = vec![0.0f64; taus.len()];
    let white = 0.002; // rad/s per sample at 50 Hz: ARW = 0.002 * sqrt(0.02) = 2.8e-4
    let y: Vec<f64> = (0..200_000)
        .map(|_| {
            let mut v = white * rng.standard_normal_f64();
            for (s, tc) in state.iter_mut().zip(&taus) {
                let a = (-dt / tc).exp();
                *s = a * *s + sigma_gm * (1.0 - a * a).sqrt() * rng.standard_normal_f64();
                v += *s;
            }
            v
        })
        .collect();
    let adev = AllanDeviation::compute_alloc(
        &y,
        rate,
        TauGrid::Decade {
            points_per_decade: 8,
        },
    )
    .unwrap();
    let noise = identify_gyro_noise(&adev).unwrap();
    let b = noise
        .bias_instability
        .term()
        .expect("a flat region gives a bias instability");
    assert!(b.tau_min_s < 1.0 && b.tau_max_s > 5.0, "{b:?}");
    // The fitted floor 0.664 B is one of the terms that add up to the curve, so at the
    // curve's minimum it cannot exceed the minimum (2 % slack for the fit); and where it
    // dominates (the minimum lies in B's range) it is the largest of at most four terms, so
    // at least half the minimum's deviation. A curve-minimum reading without the 0.664, or a
    // floor invented from a random walk, breaks one of the two.
    let m = noise.minimum;
    assert!(m.tau_s >= b.tau_min_s && m.tau_s <= b.tau_max_s);
    let floor = b.value * quad_sensors::FLICKER_FLOOR_FACTOR;
    assert!(
        floor <= 1.02 * m.deviation && floor >= 0.5 * m.deviation,
        "floor {floor}, minimum {}",
        m.deviation
    );
    // The white noise still dominates the short taus; the Gauss-Markov processes' rising
    // parts leak into them, so 10 % (on a 2 % estimator when white noise is alone).
    let arw = noise.angle_random_walk.term().unwrap();
    assert!(arw.tau_max_s < b.tau_min_s);
    approx::assert_relative_eq!(arw.value, white * dt.sqrt(), max_relative = 0.10);
}
