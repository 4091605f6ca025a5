//! Linear-regression derivative (4.5, 4.6): exact on ramps for any N and dt, units per second.

use approx::assert_relative_eq;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use quad_estimators::{RegressionDerivative, TimedRegressionDerivative};

fn cfg() -> Config {
    Config {
        cases: 96,
        rng_seed: RngSeed::Fixed(0x4e5f),
        failure_persistence: None,
        ..Config::default()
    }
}

/// f32 rounding bound for the slope of a window of values up to `ymax`: the centred sum
/// `Σxy - Σx Σy / n` carries an absolute error of a few `eps * n² * ymax`, divided by
/// `Σ(x - x̄)² = n (n² - 1)/12` and by `T`. The constant: these cases need between 2 and 4
/// (measured: 2 fails one case, 4 passes all); 16 leaves a factor 4 of margin while a wrong
/// slope formula (or a `* T` for `/ T`) misses by orders of magnitude more. The comparison is
/// also allowed 1e-5 relative to the slope itself.
fn tol(ymax: f32, n: usize, t: f32) -> f32 {
    16.0 * f32::EPSILON * ymax * 12.0 / n as f32 / t
}

macro_rules! ramp_exact_for {
    ($name:ident, $n:literal) => {
        proptest! {
            #![proptest_config(cfg())]
            #[test]
            fn $name(slope in -10.0_f32..10.0, y0 in -10.0_f32..10.0, t in 0.001_f32..0.5, len in 1_usize..60) {
                let mut d = RegressionDerivative::<$n>::new(t).unwrap();
                let mut ymax = 0.0_f32;
                for k in 0..len {
                    let y = y0 + slope * t * k as f32;
                    ymax = ymax.max(y.abs());
                    let v = d.update(y).unwrap();
                    if k == 0 {
                        prop_assert!(v.is_none());
                    } else {
                        // Exact least-squares slope of points on a line, for any partial or full window.
                        let v = v.unwrap();
                        let n = (k + 1).min($n);
                        prop_assert!((v - slope).abs() <= tol(ymax, n, t) + 1e-5 * slope.abs(),
                            "N = {}, k = {k}: {v} vs {slope}", $n);
                    }
                }
            }
        }
    };
}

ramp_exact_for!(ramp_exact_n2, 2);
ramp_exact_for!(ramp_exact_n3, 3);
ramp_exact_for!(ramp_exact_n4, 4);
ramp_exact_for!(ramp_exact_n7, 7);
ramp_exact_for!(ramp_exact_n16, 16);

proptest! {
    #![proptest_config(cfg())]

    /// Timestamp regression: exact on ramps whatever the jitter.
    #[test]
    fn timed_ramp_exact_under_jitter(slope in -5.0_f32..5.0, y0 in -5.0_f32..5.0,
                                     dts in proptest::collection::vec(0.002_f32..0.2, 2..80)) {
        let mut d = TimedRegressionDerivative::<5>::new();
        let (mut t, mut ymax) = (0.0_f32, 0.0_f32);
        let mut tmax_window = 0.0_f32;
        for (k, &dt) in dts.iter().enumerate() {
            if k > 0 { t += dt; }
            let y = y0 + slope * t;
            ymax = ymax.max(y.abs());
            tmax_window = tmax_window.max(dt);
            let v = d.update(y, dt).unwrap();
            if k > 0 {
                let v = v.unwrap();
                // Sample times are rounded in f32 relative to a base at most 2N samples back,
                // and the dt's themselves are exact; the bound is as for the uniform case with
                // the smallest spacing.
                let dtmin = dts[..=k].iter().copied().fold(f32::INFINITY, f32::min);
                prop_assert!((v - slope).abs() <= 4.0 * tol(ymax, 2, dtmin) + 1e-4 * slope.abs(),
                    "k = {k}: {v} vs {slope}");
            }
        }
    }

    /// With constant dt the timed variant equals the uniform one.
    #[test]
    fn timed_equals_uniform_at_constant_dt(ys in proptest::collection::vec(-3.0_f32..3.0, 3..50), t in 0.01_f32..0.1) {
        let mut u = RegressionDerivative::<4>::new(t).unwrap();
        let mut w = TimedRegressionDerivative::<4>::new();
        for &y in &ys {
            let a = u.update(y).unwrap();
            let b = w.update(y, t).unwrap();
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => prop_assert!((a - b).abs() <= tol(3.0, 2, t) * 4.0, "{a} vs {b}"),
                _ => prop_assert!(false, "readiness differs"),
            }
        }
    }
}

/// An independent O(N) least-squares fit, 4.6 literally, in f64.
fn ls_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (sx, sy) = (x.iter().sum::<f64>(), y.iter().sum::<f64>());
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
    let sxx: f64 = x.iter().map(|a| a * a).sum();
    (n * sxy - sx * sy) / (n * sxx - sx * sx)
}

/// The driver's vertical speed: slope per sample over the last 3 heights (x = 0, 1, 2) times
/// 25 Hz. Ours, with T = 0.04 s, must give the same number (per second, i.e. the pseudo-code's
/// `* T` is a slip: it would give 0.0016 times this).
#[test]
fn matches_driver_three_sample_slope_times_25_hz() {
    let heights = [0.80_f32, 0.83, 0.85, 0.91, 0.90, 0.97, 1.02, 0.99, 1.05];
    let mut d = RegressionDerivative::<3>::new(0.04).unwrap();
    for k in 0..heights.len() {
        let v = d.update(heights[k]).unwrap();
        if k >= 2 {
            let y: Vec<f64> = heights[k - 2..=k].iter().map(|&h| h as f64).collect();
            let driver = ls_slope(&[0.0, 1.0, 2.0], &y) * 25.0;
            assert_relative_eq!(v.unwrap() as f64, driver, epsilon = 1e-5);
        }
    }
}

/// Against the independent fit on random data, full and partial windows, long run: the
/// running sums do not drift (they are replaced by exact sums every N samples).
#[test]
fn no_drift_over_a_long_run() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut d = RegressionDerivative::<5>::new(0.04).unwrap();
    let mut w = TimedRegressionDerivative::<5>::new();
    let mut hist: Vec<f32> = Vec::new();
    for k in 0..200_000 {
        // Large values with small variations: the worst case for cancellation and drift.
        let y = 100.0 + rng.random_range(-1.0_f32..1.0);
        hist.push(y);
        let v = d.update(y).unwrap();
        let vt = w.update(y, 0.04).unwrap();
        if k % 997 == 0 && k >= 4 {
            let ys: Vec<f64> = hist[hist.len() - 5..].iter().map(|&h| h as f64).collect();
            let want = ls_slope(&[0.0, 1.0, 2.0, 3.0, 4.0], &ys) / 0.04;
            // tol(): values up to 101, N = 5, T = 0.04 (about 0.12 units/s) -- the
            // slopes themselves are up to ~25 units/s.
            assert!(
                (v.unwrap() as f64 - want).abs() <= tol(101.0, 5, 0.04) as f64,
                "k = {k}: {v:?} vs {want}"
            );
            assert!(
                (vt.unwrap() as f64 - want).abs() <= 4.0 * tol(101.0, 5, 0.04) as f64,
                "k = {k}: {vt:?} vs {want}"
            );
        }
    }
    // Finally a constant: the slope is zero to rounding.
    for _ in 0..10 {
        d.update(100.0).unwrap();
    }
    assert!(
        d.derivative().unwrap().abs() <= 1e-3,
        "{:?}",
        d.derivative()
    );
}

#[test]
fn reset_to_continues_a_line() {
    let mut d = RegressionDerivative::<4>::new(0.04).unwrap();
    d.reset_to(1.0, -0.5).unwrap();
    assert_relative_eq!(d.derivative().unwrap(), -0.5, max_relative = 1e-5);
    let v = d.update(1.0 - 0.5 * 0.04).unwrap().unwrap();
    assert_relative_eq!(v, -0.5, max_relative = 1e-4);
}

#[test]
fn large_dt_gives_mean_slope_across_gap() {
    let mut w = TimedRegressionDerivative::<2>::new();
    w.update(0.0, 0.04).unwrap();
    let v = w.update(5.0, 1000.0).unwrap().unwrap();
    assert_relative_eq!(v, 0.005, max_relative = 1e-6);
}

#[test]
fn timed_reset_to_continues_a_line_and_refuses_bad_input() {
    use quad_estimators::EstimatorError;
    let mut d = TimedRegressionDerivative::<4>::new();
    d.reset_to(2.0, -0.3, 0.05).unwrap();
    assert_eq!(d.len(), 4);
    assert_relative_eq!(d.derivative().unwrap(), -0.3, max_relative = 1e-4);
    let v = d.update(2.0 - 0.3 * 0.03, 0.03).unwrap().unwrap();
    assert_relative_eq!(v, -0.3, max_relative = 1e-3);
    let before = d;
    assert_eq!(
        d.reset_to(f32::NAN, 0.0, 0.05),
        Err(EstimatorError::NonFiniteMeasurement)
    );
    assert_eq!(
        d.reset_to(1.0, 0.0, 0.0),
        Err(EstimatorError::InvalidTimeStep)
    );
    assert_eq!(
        d.reset_to(1.0, f32::MAX, 1e30),
        Err(EstimatorError::NonFiniteMeasurement)
    );
    assert_eq!(d, before);
}

/// After a long gap (a large `dt`), the timed fit spans the gap, then forgets it and is exact
/// again on the new samples, for gaps far longer than the window (whose times would otherwise
/// sit far from the running base and cancel catastrophically: before the fix every later
/// update was refused with `NonFiniteResult`).
#[test]
fn timed_regression_recovers_after_a_long_gap() {
    fn run<const N: usize>(gap: f32) {
        let mut d = TimedRegressionDerivative::<N>::new();
        let dt = 0.04_f32;
        for k in 0..7 {
            d.update(1.0 + 0.1 * dt * k as f32, dt).unwrap();
        }
        // The first sample after the gap, then a ramp of -0.3 units/s from it.
        for k in 0..20 {
            let y = 5.0 - 0.3 * dt * k as f32;
            let v = d
                .update(y, if k == 0 { gap } else { dt })
                .unwrap_or_else(|e| panic!("N = {N}, gap {gap} s, sample {k}: {e}"))
                .unwrap();
            if k + 1 >= N {
                // Only post-gap samples in the window: exact to f32 rounding of values ~5 over
                // spacings of 0.04 s (1e-3 relative of the slope is ~200 times that).
                assert!(
                    (v + 0.3).abs() <= 3e-4,
                    "N = {N}, gap {gap} s, sample {k}: {v}"
                );
            }
        }
    }
    for gap in [10.0, 1e3, 1e6, 1e8, 1e15] {
        run::<2>(gap);
        run::<3>(gap);
        run::<5>(gap);
    }
}

proptest! {
    #![proptest_config(cfg())]
    /// An update the regression refuses (a sample beyond the plausible range) leaves the window
    /// exactly as it was, whether the window is filling or full; an accepted one changes it,
    /// and within the range nothing is refused (the sums cannot overflow).
    #[test]
    fn a_refused_update_leaves_the_window_as_it_was(
        ys in prop::collection::vec(prop_oneof![
            -1e3f32..1e3,
            Just(f32::MAX),
            Just(-f32::MAX),
            Just(1.0e6),
            Just(1.000_001e6),
        ], 1..12),
    ) {
        let mut d = RegressionDerivative::<3>::new(0.04).unwrap();
        for y in ys {
            let before = d;
            match d.update(y) {
                // (The write position always moves on.)
                Ok(_) => prop_assert_ne!(d, before, "accepted {} but nothing changed", y),
                Err(e) => {
                    prop_assert_eq!(e, quad_estimators::EstimatorError::MeasurementOutOfRange);
                    prop_assert!(y.abs() > quad_estimators::REGRESSION_MAX_ABS_SAMPLE);
                    prop_assert_eq!(d, before);
                }
            }
        }
    }
}

/// The exact least-squares slope (f64) of the f32 samples `ys` at the f32-accumulated times
/// `ts` (as the estimator sees them), per second.
fn ls_slope_f32(ts: &[f32], ys: &[f32]) -> f64 {
    let x: Vec<f64> = ts.iter().map(|&t| f64::from(t)).collect();
    let y: Vec<f64> = ys.iter().map(|&v| f64::from(v)).collect();
    ls_slope(&x, &y)
}

/// Defect 5 of issue 13: on a sonar ramp of 0.8 m + 0.5 m/s at 25 Hz the uncentred running
/// sums gave the slope 3.6e-4 off (relative) against the exact fit of the same f32 samples.
/// Centred on the newest sample, it is within 1e-6 over a minute of climb (1500 samples).
#[test]
fn sonar_ramp_slope_within_1e_6_uniform() {
    fn run<const N: usize>() -> f64 {
        let t = 0.04_f32;
        let mut d = RegressionDerivative::<N>::new(t).unwrap();
        let mut hist = Vec::new();
        let mut worst = 0.0_f64;
        for k in 0..1500 {
            let y = 0.8 + 0.5 * (k as f32 * t);
            hist.push(y);
            let v = d.update(y).unwrap();
            if k + 1 >= N {
                let idx: Vec<f32> = (0..N).map(|i| i as f32 * t).collect();
                let want = ls_slope_f32(&idx, &hist[hist.len() - N..]);
                worst = worst.max((f64::from(v.unwrap()) - want).abs() / want.abs());
            }
        }
        worst
    }
    for (n, worst) in [(3, run::<3>()), (2, run::<2>()), (5, run::<5>())] {
        eprintln!("N = {n}: relative error {worst:e}");
        assert!(worst <= 1e-6, "N = {n}: relative error {worst:e}");
    }
}

/// The same ramp with jittered timing (seeded, 0.03..0.05 s) through the timed variant
/// (3.8e-4 relative before the centring), against the exact fit at the times it accumulated.
#[test]
fn sonar_ramp_slope_within_1e_6_jittered() {
    use rand::{RngExt, SeedableRng};
    fn run<const N: usize>(seed: u64) -> f64 {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let mut d = TimedRegressionDerivative::<N>::new();
        let (mut t, mut ts, mut ys) = (0.0_f64, Vec::new(), Vec::new());
        let mut worst = 0.0_f64;
        for k in 0..1500 {
            let dt: f32 = rng.random_range(0.03_f32..0.05);
            if k > 0 {
                t += f64::from(dt);
            }
            let y = (0.8 + 0.5 * t) as f32;
            ys.push(y);
            ts.push(t);
            let v = d.update(y, dt).unwrap();
            if k + 1 >= N {
                let x: Vec<f64> = ts[ts.len() - N..].to_vec();
                let yy: Vec<f64> = ys[ys.len() - N..].iter().map(|&v| f64::from(v)).collect();
                let want = ls_slope(&x, &yy);
                worst = worst.max((f64::from(v.unwrap()) - want).abs() / want.abs());
            }
        }
        worst
    }
    for (n, worst) in [(4, run::<4>(12)), (5, run::<5>(13)), (3, run::<3>(11))] {
        eprintln!("N = {n}: relative error {worst:e}");
        assert!(worst <= 1e-6, "N = {n}: relative error {worst:e}");
    }
}

/// A sample beyond the plausible range is refused and touches nothing; one inside it, however
/// extreme, is forgotten once it has left the window: the slope of the next `N` samples is
/// exact again (the window does not wedge, as the uncentred sums did on an extreme sample).
#[test]
fn an_extreme_sample_is_forgotten_once_it_leaves_the_window() {
    use quad_estimators::{EstimatorError, REGRESSION_MAX_ABS_SAMPLE};
    let mut d = RegressionDerivative::<3>::new(0.04).unwrap();
    let mut w = TimedRegressionDerivative::<3>::new();
    let before = (d, w);
    assert_eq!(d.update(3e38), Err(EstimatorError::MeasurementOutOfRange));
    assert_eq!(
        w.update(-3e38, 0.04),
        Err(EstimatorError::MeasurementOutOfRange)
    );
    assert_eq!((d, w), before);
    // The largest plausible sample, then an ordinary ramp.
    assert_eq!(d.update(REGRESSION_MAX_ABS_SAMPLE), Ok(None));
    assert_eq!(w.update(REGRESSION_MAX_ABS_SAMPLE, 0.04), Ok(None));
    for k in 0..10 {
        let y = 1.0 + 0.5 * 0.04 * k as f32;
        let a = d.update(y).unwrap().unwrap();
        let b = w.update(y, 0.04).unwrap().unwrap();
        assert!(a.is_finite() && b.is_finite());
        if k >= 2 {
            // Only ramp samples in the window.
            assert_relative_eq!(a, 0.5, max_relative = 1e-5);
            assert_relative_eq!(b, 0.5, max_relative = 1e-5);
        }
    }
}
