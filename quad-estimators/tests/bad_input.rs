//! Bad input: a clear error, the state unchanged, never a panic; huge but finite input either
//! works with a finite state or is refused with the state unchanged.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use quad_estimators::*;

fn cfg() -> Config {
    Config {
        cases: 256,
        rng_seed: RngSeed::Fixed(0xbad),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Mostly ordinary values, often special ones (NaN, infinities, zero, negative, subnormal,
/// huge): what a broken sensor or a dropped sample can produce.
fn value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -2.0_f32..2.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0_f32),
        1 => Just(-1.0_f32),
        1 => prop_oneof![Just(f32::MAX), Just(-f32::MAX), Just(1e30_f32), Just(1e-40_f32)],
        1 => any::<f32>(),
    ]
}
fn dt() -> impl Strategy<Value = f32> {
    prop_oneof![6 => 0.001_f32..0.05, 1 => value(), 1 => Just(1e6_f32)]
}

/// Runs `op`; on error the filter must be bit-for-bit unchanged, on success every reported
/// number finite.
/// Runs `op` with `inputs`: a non-finite input must be refused; on error the filter must be
/// bit-for-bit unchanged, on success every reported number finite.
fn check<T: Copy + PartialEq + core::fmt::Debug, R: core::fmt::Debug>(
    f: &mut T,
    inputs: &[f32],
    op: impl FnOnce(&mut T) -> Result<R, EstimatorError>,
    finite: impl Fn(&R, &T) -> bool,
) -> Result<(), TestCaseError> {
    let before = *f;
    let res = op(f);
    if inputs.iter().any(|v| !v.is_finite()) {
        prop_assert!(
            res.is_err(),
            "non-finite input {inputs:?} accepted: {res:?}"
        );
    }
    match res {
        Ok(r) => prop_assert!(finite(&r, f), "non-finite success {r:?} / {f:?}"),
        Err(_) => prop_assert_eq!(*f, before),
    }
    Ok(())
}

fn pv_ok(e: &PositionVelocity) -> bool {
    e.position_m.is_finite() && e.velocity_m_s.is_finite()
}

proptest! {
    #![proptest_config(cfg())]

    #[test]
    fn angle_filters_never_panic_and_refuse_cleanly(ops in proptest::collection::vec((value(), value(), dt(), any::<bool>()), 1..60)) {
        let mut filters = [
            AngleFilter::HighPass(HighPassGyroIntegrator::new(0.5).unwrap()),
            AngleFilter::Complementary(ComplementaryFilter::with_sample_period(0.5, 0.005).unwrap()),
            AngleFilter::AlphaComplementary(AlphaComplementaryFilter::new(0.5).unwrap()),
            AngleFilter::Kalman(AngleBiasKalman::new(AngleBiasKalmanConfig::default()).unwrap()),
            AngleFilter::ArDrone(ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap()),
        ];
        for f in filters.iter_mut() {
            for &(g, z, dt, meas) in &ops {
                if meas {
                    check(f, &[g, z, dt], |f| f.update_angle(g, z, dt), |a, f| a.is_finite() && f.angle_rad().is_finite())?;
                } else {
                    check(f, &[g, dt], |f| f.predict_angle(g, dt), |a, f| a.is_finite() && f.angle_rad().is_finite())?;
                }
                let r = if z.abs() < 1.0 { f.angle_rad() } else { z };
                check(f, &[r], |f| f.reset_angle(r), |_, f| f.angle_rad().is_finite())?;
            }
        }
    }

    #[test]
    fn kalman_state_stays_finite(ops in proptest::collection::vec((value(), value(), dt(), any::<bool>()), 1..60)) {
        let mut k = AngleBiasKalman::new(AngleBiasKalmanConfig::default()).unwrap();
        let mut d = ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap();
        let mut p = PositionKalman::new(PositionKalmanConfig { camera: CameraAxis::KINECT_Y, ..Default::default() }).unwrap();
        let fin = |m: [[f32; 2]; 2]| m.iter().flatten().all(|v| v.is_finite());
        for &(u, z, dt, meas) in &ops {
            if meas {
                check(&mut k, &[u, z, dt], |k| k.update(u, z, dt), |_, k| fin(k.covariance()) && k.bias_rad_s().is_finite())?;
                check(&mut d, &[z], |d| d.correct(z), |_, d| fin(d.covariance()) && d.bias_rad_s().is_finite())?;
                check(&mut p, &[z, u, dt], |p| p.update(z, u, dt), |e, p| pv_ok(e) && fin(p.covariance()))?;
            } else {
                check(&mut k, &[u, dt], |k| k.predict(u, dt), |_, k| fin(k.covariance()))?;
                check(&mut d, &[u, dt], |d| d.predict(u, dt), |_, d| fin(d.covariance()))?;
                check(&mut p, &[u, dt], |p| p.predict(u, dt), |e, p| pv_ok(e) && fin(p.covariance()))?;
            }
        }
    }

    #[test]
    fn global_and_derivative_filters_never_panic(ops in proptest::collection::vec((value(), value(), dt(), any::<bool>()), 1..60)) {
        let mut lp = LowPassPositionFilter::new(0.1, 0.3).unwrap();
        let mut pc = PositionComplementaryFilter::new(PositionComplementaryConfig::default()).unwrap();
        let mut rd = RegressionDerivative::<3>::new(0.04).unwrap();
        let mut td = TimedRegressionDerivative::<4>::new();
        for &(z, a, dt, meas) in &ops {
            if meas {
                check(&mut lp, &[z, dt], |f| f.update(z, dt), |e, _| pv_ok(e))?;
                check(&mut pc, &[z, a, dt], |f| f.update(z, a, dt), |e, _| pv_ok(e))?;
            } else {
                check(&mut lp, &[dt], |f| f.predict(dt), |e, _| pv_ok(e))?;
                check(&mut pc, &[a, dt], |f| f.predict(a, dt), |e, _| pv_ok(e))?;
            }
            check(&mut rd, &[z], |f| f.update(z), |v, _| v.is_none_or(f32::is_finite))?;
            check(&mut td, &[z, dt], |f| f.update(z, dt), |v, _| v.is_none_or(f32::is_finite))?;
            let _ = AccelTilt::from_accel(z, a, dt);
        }
    }
}

/// The specific error for each kind of bad input, on every filter.
#[test]
fn errors_name_the_problem() {
    use EstimatorError::*;
    let mut hp = HighPassGyroIntegrator::new(0.5).unwrap();
    assert_eq!(hp.update(f32::NAN, 0.01), Err(NonFiniteInput));
    assert_eq!(
        LowPass::new(1.0).unwrap().update(f32::NAN, 0.01),
        Err(NonFiniteMeasurement)
    );
    assert_eq!(
        LowPassDerivative::new(1.0)
            .unwrap()
            .update(f32::INFINITY, 0.01),
        Err(NonFiniteMeasurement)
    );
    assert_eq!(
        PositionKalman::new(PositionKalmanConfig::default())
            .unwrap()
            .predict(f32::NAN, 0.01),
        Err(NonFiniteInput)
    );
    assert_eq!(
        ArDroneKalman::new(ArDroneKalmanConfig::default())
            .unwrap()
            .correct(f32::NAN),
        Err(NonFiniteMeasurement)
    );
    assert_eq!(
        RegressionDerivative::<3>::new(0.04)
            .unwrap()
            .update(f32::NAN),
        Err(NonFiniteMeasurement)
    );
    for bad_dt in [0.0, -0.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(hp.update(0.1, bad_dt), Err(InvalidTimeStep));
        assert_eq!(
            LowPass::new(1.0).unwrap().update(0.1, bad_dt),
            Err(InvalidTimeStep)
        );
        assert_eq!(
            AngleBiasKalman::new(AngleBiasKalmanConfig::default())
                .unwrap()
                .predict(0.0, bad_dt),
            Err(InvalidTimeStep)
        );
        assert_eq!(
            PositionKalman::new(PositionKalmanConfig::default())
                .unwrap()
                .predict(0.0, bad_dt),
            Err(InvalidTimeStep)
        );
        assert_eq!(
            TimedRegressionDerivative::<3>::new().update(0.0, bad_dt),
            Err(InvalidTimeStep)
        );
    }
    let mut c = ComplementaryFilter::new(0.5).unwrap();
    assert_eq!(c.update(f32::INFINITY, 0.0, 0.01), Err(NonFiniteInput));
    assert_eq!(c.update(0.0, f32::NAN, 0.01), Err(NonFiniteMeasurement));
    // `step` on a filter without a fixed period.
    assert_eq!(c.step(0.0, 0.0), Err(InvalidTimeStep));
    let mut k = AngleBiasKalman::new(AngleBiasKalmanConfig::default()).unwrap();
    assert_eq!(k.correct(f32::NAN), Err(NonFiniteMeasurement));
    // Huge dt that overflows the covariance: refused, unchanged.
    let before = k;
    assert_eq!(k.predict(0.0, 1e30), Err(NonFiniteResult));
    assert_eq!(k, before);
    // Constructors validate.
    assert_eq!(
        LowPass::new(0.0),
        Err(InvalidParameter {
            name: "time_constant_s"
        })
    );
    assert_eq!(
        LowPass::from_alpha(1.0, 0.01),
        Err(InvalidParameter { name: "alpha" })
    );
    assert_eq!(
        AngleBiasKalman::new(AngleBiasKalmanConfig {
            measurement_std_rad: 0.0,
            ..Default::default()
        }),
        Err(InvalidParameter {
            name: "measurement_std_rad"
        })
    );
    assert_eq!(
        PositionKalman::new(PositionKalmanConfig {
            camera: CameraAxis {
                scale: 0.0,
                offset_m: 0.0
            },
            ..Default::default()
        }),
        Err(InvalidParameter { name: "scale" })
    );
    assert_eq!(
        ArDroneKalman::new(ArDroneKalmanConfig {
            r_angle: -1.0,
            ..Default::default()
        }),
        Err(InvalidParameter { name: "r_angle" })
    );
    assert_eq!(
        RegressionDerivative::<3>::new(f32::NAN),
        Err(InvalidParameter {
            name: "sample_period_s"
        })
    );
    // Display says what went wrong.
    assert_eq!(
        InvalidParameter { name: "alpha" }.to_string(),
        "parameter `alpha` is out of range"
    );
    let _: &dyn core::error::Error = &InvalidTimeStep;
}

/// A large but valid dt (a dropped run of samples) is handled, as documented per filter.
#[test]
fn dropped_run_of_samples_is_handled() {
    let cfg = AngleBiasKalmanConfig {
        measurement_std_rad: 0.02,
        ..Default::default()
    };
    let mut k = AngleBiasKalman::new(cfg).unwrap();
    for _ in 0..1000 {
        k.update(0.0, 0.1, 0.005).unwrap();
    }
    // Two seconds without samples, then an accelerometer angle: the grown variance makes the
    // filter jump most of the way to the measurement.
    k.predict(0.0, 2.0).unwrap();
    let a = k.correct(0.5).unwrap();
    assert!(a > 0.45, "{a}");
    let mut p = PositionKalman::new(PositionKalmanConfig::default()).unwrap();
    p.update(1.0, 0.0, 0.033).unwrap();
    let e = p.update(3.0, 0.0, 5.0).unwrap();
    assert!((e.position_m - 3.0).abs() < 0.01, "{e:?}");
}

/// The high-pass integrator checks its rate only through the result on its hot path: the
/// errors must still be the documented ones, rate first, on the fixed period and off it, and
/// the state unchanged after each.
#[test]
fn high_pass_errors_keep_their_order() {
    use EstimatorError::*;
    let mut f = HighPassGyroIntegrator::with_sample_period(0.5, 0.005).unwrap();
    f.step(0.1).unwrap();
    let before = f;
    for rate in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(f.step(rate), Err(NonFiniteInput));
        assert_eq!(f.update(rate, 0.005), Err(NonFiniteInput));
        assert_eq!(f.update(rate, 0.01), Err(NonFiniteInput));
        // A bad rate is named before a bad dt, as the checks' order always was.
        assert_eq!(f.update(rate, -1.0), Err(NonFiniteInput));
        assert_eq!(f.update(rate, f32::NAN), Err(NonFiniteInput));
        assert_eq!(f, before);
    }
    for dt in [0.0, -0.005, f32::NAN, f32::INFINITY, -f32::INFINITY] {
        assert_eq!(f.update(0.1, dt), Err(InvalidTimeStep));
        assert_eq!(f, before);
    }
    // Overflow of finite inputs: `g_k + g_{k-1}` = 2 f32::MAX is infinite, a result error.
    let mut big = HighPassGyroIntegrator::with_sample_period(0.5, 0.005).unwrap();
    let before = big;
    assert_eq!(big.step(f32::MAX), Err(NonFiniteResult));
    assert_eq!(big.update(f32::MAX, 0.01), Err(NonFiniteResult));
    assert_eq!(big, before);
    // Without a fixed period `step` is refused.
    let mut none = HighPassGyroIntegrator::new(0.5).unwrap();
    assert_eq!(none.step(0.1), Err(InvalidTimeStep));
    assert_eq!(none.step(f32::NAN), Err(NonFiniteInput));
}
