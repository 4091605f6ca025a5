//! Property tests of the line fit.

use proptest::prelude::*;
use quad_sensors::fit_line;

proptest! {
    // Fixed seed (reproducible CI), no regression files written into the tree.
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_2012),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Exact on noiseless lines: bounded slopes, intercepts and distinct x.
    #[test]
    fn exact_on_noiseless_lines(
        slope in -100.0f64..100.0,
        intercept in -100.0f64..100.0,
        x0 in -50.0f64..50.0,
        steps in proptest::collection::vec(0.01f64..5.0, 2..40),
    ) {
        let mut x = vec![x0];
        for s in &steps { let last = *x.last().unwrap(); x.push(last + s); }
        let y: Vec<f64> = x.iter().map(|v| slope * v + intercept).collect();
        let f = fit_line(&x, &y).unwrap();
        // Rounding of y (|y| <= ~2e4, eps 2.2e-16) amplified by 1/spread of x (>= 0.02):
        // 1e-9 absolute is generous yet far below any real error.
        prop_assert!((f.slope - slope).abs() < 1e-9 * (1.0 + slope.abs()));
        prop_assert!((f.intercept - intercept).abs() < 1e-8 * (1.0 + intercept.abs() + slope.abs()));
        prop_assert!(f.slope_std_error < 1e-8 * (1.0 + slope.abs()));
        prop_assert!(f.r_squared > 1.0 - 1e-9);
    }

    /// The fit does not depend on the order of the points.
    #[test]
    fn invariant_to_point_order(
        pts in proptest::collection::vec((-10.0f64..10.0, -10.0f64..10.0), 3..30),
        seed in any::<u64>(),
    ) {
        let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let Ok(a) = fit_line(&x, &y) else { return Ok(()); };
        // Deterministic shuffle (Fisher-Yates with an LCG).
        let mut idx: Vec<usize> = (0..x.len()).collect();
        let mut s = seed;
        for i in (1..idx.len()).rev() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            idx.swap(i, (s >> 33) as usize % (i + 1));
        }
        let xs: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
        let ys: Vec<f64> = idx.iter().map(|&i| y[i]).collect();
        let b = fit_line(&xs, &ys).unwrap();
        // Only summation order changes: agreement to ~1e-9 relative (well above the rounding
        // of 30 terms, and the x spread is bounded below by the Ok above).
        let close = |p: f64, q: f64| (p - q).abs() <= 1e-9 * (1.0 + p.abs().max(q.abs()));
        prop_assert!(close(a.slope, b.slope));
        prop_assert!(close(a.intercept, b.intercept));
        prop_assert!(close(a.r_squared, b.r_squared));
        prop_assert!(close(a.slope_std_error, b.slope_std_error));
    }
}
