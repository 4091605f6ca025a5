//! Bad input gives a clear error, never a panic or a quiet NaN.

use quad_sensors::{
    AllanDeviation, AllanError, Altimeter, AltimeterConfig, BiasWalk, FitError, Gyro, GyroAxis,
    GyroConfig, Kinect, KinectConfig, SensorError, TauGrid, fit_line, noise_stats, pooled_std_dev,
};

#[test]
fn allan_rejects_bad_series_rates_and_grids() {
    let y = vec![0.0, 1.0, 0.5, 0.25, 2.0, 1.0];
    let mut s = vec![0.0; 7];
    assert_eq!(
        AllanDeviation::compute(&[], 1.0, TauGrid::Octave, &mut s),
        Err(AllanError::TooFewSamples { len: 0 })
    );
    assert_eq!(
        AllanDeviation::compute(&[1.0], 1.0, TauGrid::Octave, &mut s),
        Err(AllanError::TooFewSamples { len: 1 })
    );
    let mut bad = y.clone();
    bad[3] = f64::NAN;
    assert_eq!(
        AllanDeviation::compute(&bad, 1.0, TauGrid::Octave, &mut s),
        Err(AllanError::NonFiniteSample { index: 3 })
    );
    bad[3] = f64::INFINITY;
    assert_eq!(
        AllanDeviation::compute(&bad, 1.0, TauGrid::Octave, &mut s),
        Err(AllanError::NonFiniteSample { index: 3 })
    );
    assert_eq!(
        AllanDeviation::compute(&[1e308, 1e308, 1e308], 1.0, TauGrid::Octave, &mut s),
        Err(AllanError::Overflow)
    );
    for rate in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            AllanDeviation::compute(&y, rate, TauGrid::Octave, &mut s),
            Err(AllanError::InvalidRate)
        );
    }
    assert_eq!(
        AllanDeviation::compute(&y, 1.0, TauGrid::Octave, &mut [0.0; 6]),
        Err(AllanError::ScratchTooSmall { needed: 7 })
    );
    assert_eq!(
        AllanDeviation::compute(&y, 1.0, TauGrid::Custom(&[1, 4]), &mut s),
        Err(AllanError::TauBeyondHalfRecord {
            averaging_factor: 4,
            max: 3
        })
    );
    for g in [&[][..], &[0, 1], &[2, 2], &[3, 1]] {
        assert_eq!(
            AllanDeviation::compute(&y, 1.0, TauGrid::Custom(g), &mut s),
            Err(AllanError::InvalidGrid)
        );
    }
    assert_eq!(
        AllanDeviation::compute(
            &y,
            1.0,
            TauGrid::Decade {
                points_per_decade: 0
            },
            &mut s
        ),
        Err(AllanError::InvalidGrid)
    );
    // Half the record is the limit and it works: m = 3 has one cluster.
    let a = AllanDeviation::compute(&y, 1.0, TauGrid::Custom(&[1, 3]), &mut s).unwrap();
    assert_eq!(a.points()[1].clusters, 1);
    assert!(a.points().iter().all(|p| p.deviation.is_finite()));
}

#[test]
fn allan_grids_and_cluster_counts() {
    let y: Vec<f64> = (0..1000).map(|i| f64::from(i % 7)).collect();
    let a = AllanDeviation::compute_alloc(&y, 100.0, TauGrid::Octave).unwrap();
    let m: Vec<usize> = a.points().iter().map(|p| p.averaging_factor).collect();
    assert_eq!(m, [1, 2, 4, 8, 16, 32, 64, 128, 256]);
    assert!(
        a.points()
            .iter()
            .all(|p| p.clusters == 1000 - 2 * p.averaging_factor + 1)
    );
    approx::assert_relative_eq!(a.points()[3].tau_s, 0.08);
    let d = AllanDeviation::compute_alloc(
        &y,
        100.0,
        TauGrid::Decade {
            points_per_decade: 4,
        },
    )
    .unwrap();
    let m: Vec<usize> = d.points().iter().map(|p| p.averaging_factor).collect();
    assert_eq!(m, [1, 2, 3, 6, 10, 18, 32, 56, 100, 178, 316]);
}

#[test]
fn allan_matches_the_direct_definition() {
    // Direct O(N m) overlapping estimator from averages of y, against the cumulative-sum one.
    let y: Vec<f64> = (0..500)
        .map(|i| ((i * 37 % 101) as f64).sin() + 0.01 * i as f64)
        .collect();
    let rate = 4.0;
    let a = AllanDeviation::compute_alloc(
        &y,
        rate,
        TauGrid::Decade {
            points_per_decade: 10,
        },
    )
    .unwrap();
    for p in a.points() {
        let m = p.averaging_factor;
        let avg = |j: usize| y[j..j + m].iter().sum::<f64>() / m as f64;
        let terms = y.len() - 2 * m + 1;
        let s: f64 = (0..terms).map(|j| (avg(j + m) - avg(j)).powi(2)).sum();
        let direct = (s / (2.0 * terms as f64)).sqrt();
        approx::assert_relative_eq!(p.deviation, direct, max_relative = 1e-9);
    }
}

#[test]
fn fits_reject_bad_input() {
    assert_eq!(fit_line(&[1.0, 2.0], &[1.0]), Err(FitError::LengthMismatch));
    assert_eq!(
        fit_line(&[1.0, 2.0], &[1.0, 2.0]),
        Err(FitError::TooFewPoints { needed: 3, got: 2 })
    );
    assert_eq!(
        fit_line(&[1.0, 2.0, f64::NAN], &[1.0, 2.0, 3.0]),
        Err(FitError::NonFinite { index: 2 })
    );
    assert_eq!(
        fit_line(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]),
        Err(FitError::DegenerateX)
    );
    assert_eq!(
        noise_stats(&[1.0]),
        Err(FitError::TooFewPoints { needed: 2, got: 1 })
    );
    assert_eq!(
        noise_stats(&[1.0, f64::INFINITY]),
        Err(FitError::NonFinite { index: 1 })
    );
    assert_eq!(
        pooled_std_dev(&[]),
        Err(FitError::TooFewPoints { needed: 1, got: 0 })
    );
    assert_eq!(
        pooled_std_dev(&[0.1, -0.1]),
        Err(FitError::NegativeStdDev { index: 1 })
    );
}

#[test]
fn sensors_reject_bad_configurations() {
    let mut c = GyroConfig::thesis();
    c.rate_hz = 0.0;
    assert_eq!(Gyro::new(c, 0).err(), Some(SensorError::InvalidRate));
    let mut c = GyroConfig::thesis();
    c.axes[1].bias_walk = BiasWalk::BiasInstability {
        bias_instability_rad_s: 1e-4,
        averaging_time_s: 0.0,
    };
    assert_eq!(
        Gyro::new(c, 0).err(),
        Some(SensorError::InvalidAveragingTime)
    );
    let axis = GyroAxis {
        angle_random_walk_rad_sqrt_s: -1.0,
        ..GyroConfig::thesis().axes[0]
    };
    assert!(matches!(
        axis.validate(),
        Err(SensorError::InvalidParameter { .. })
    ));
    assert_eq!(axis.per_sample(-0.1), Err(SensorError::InvalidRate));
    let a = AltimeterConfig {
        noise_std_m: f32::NAN,
        ..AltimeterConfig::thesis()
    };
    assert!(matches!(
        Altimeter::new(a, 0).err(),
        Some(SensorError::InvalidParameter {
            name: "noise_std_m"
        })
    ));
    let mut k = KinectConfig::thesis();
    k.x.max_m = k.x.min_m;
    assert!(matches!(
        Kinect::new(k, 0).err(),
        Some(SensorError::InvalidParameter { name: "max_m" })
    ));
    // Every error displays a message.
    assert!(!SensorError::InvalidRate.to_string().is_empty());
    assert!(!AllanError::Overflow.to_string().is_empty());
}

#[test]
fn finite_but_huge_or_rounding_level_input_is_an_error_not_a_nan() {
    // Equal x whose mean rounds (0.1 * 3 / 3 != 0.1): the centred sum of squares is ~1e-34,
    // not zero; the slope would be a finite ~1e16 of nonsense.
    assert_eq!(
        fit_line(&[0.1, 0.1, 0.1], &[1.0, 2.0, 3.0]),
        Err(FitError::DegenerateX)
    );
    // x spread at the rounding level of x itself carries no slope either.
    let x0 = 1.0e6;
    let ulp = x0 * f64::EPSILON;
    assert_eq!(
        fit_line(&[x0, x0 + ulp, x0 + 2.0 * ulp], &[1.0, 2.0, 3.0]),
        Err(FitError::DegenerateX)
    );
    // ... but a tiny, well-resolved spread is a normal fit (an absolute floor of 1e-300 on
    // Sxx, as before, would call this one degenerate: Sxx = 2e-304).
    let f = fit_line(&[1e-152, 2e-152, 3e-152], &[1.0, 2.0, 3.0]).unwrap();
    approx::assert_relative_eq!(f.slope, 1e152, max_relative = 1e-12);
    // Finite values whose sums overflow.
    assert_eq!(
        fit_line(&[-1e308, 1e308, 1e308], &[1.0, 2.0, 3.0]),
        Err(FitError::Overflow)
    );
    assert_eq!(
        fit_line(&[1.0, 2.0, 3.0], &[-1e308, 1e308, -1e308]),
        Err(FitError::Overflow)
    );
    assert_eq!(noise_stats(&[1e308, -1e308]), Err(FitError::Overflow));
    assert_eq!(pooled_std_dev(&[1e200, 1.0]), Err(FitError::Overflow));
    assert!(!FitError::Overflow.to_string().is_empty());
    // Allan: the mean of +-1e308 alternating is finite, its second differences are not.
    let y: Vec<f64> = (0..8)
        .map(|i| if i % 2 == 0 { 1e308 } else { -1e308 })
        .collect();
    let mut s = vec![0.0; 9];
    assert_eq!(
        AllanDeviation::compute(&y, 1.0, TauGrid::Octave, &mut s),
        Err(AllanError::Overflow)
    );
}

#[test]
fn absurd_but_finite_times_neither_panic_nor_give_nan() {
    // Sample times far beyond u64 sample indices and beyond f32's range of elapsed seconds:
    // the clock saturates instead of overflowing (a debug-build panic before), and the axes
    // without drift stay finite (f32 elapsed time was inf, and 0 * inf = NaN).
    let mut g = Gyro::new(GyroConfig::thesis(), 4).unwrap();
    for t in [0.0, 1e300, 1e301, 1e302, 1e302] {
        if let Some(r) = g.sample(t, [0.0; 3]).unwrap().value() {
            assert!(r[0].is_finite() && r[2].is_finite(), "t = {t}: {r:?}");
            assert!(!r[1].is_nan(), "t = {t}: {r:?}");
        }
    }
    let mut alt = Altimeter::new(AltimeterConfig::thesis(), 4).unwrap();
    for t in [-1e308, 1e308, 1e308] {
        let _ = alt.sample(t, 1.0).unwrap();
    }
}
