//! The sizes the docs state (64-bit targets; all state is `f32` and `Option<f32>` except the
//! regression windows' `usize` indices, so 32-bit targets differ only there).

use core::mem::size_of;
use quad_estimators::*;

#[cfg(target_pointer_width = "64")]
#[test]
fn sizes_match_the_docs() {
    assert_eq!(size_of::<LowPass>(), 32);
    assert_eq!(size_of::<LowPassDerivative>(), 28);
    assert_eq!(size_of::<LowPassPositionFilter>(), 60);
    assert_eq!(size_of::<HighPassGyroIntegrator>(), 28);
    assert_eq!(size_of::<ComplementaryFilter>(), 44);
    assert_eq!(size_of::<AlphaComplementaryFilter>(), 32);
    assert_eq!(size_of::<AngleBiasKalman>(), 60);
    assert_eq!(size_of::<ArDroneKalman>(), 40);
    assert_eq!(size_of::<AngleFilter>(), 60);
    assert_eq!(size_of::<PositionKalman>(), 64);
    assert_eq!(size_of::<PositionComplementaryFilter>(), 72);
    assert_eq!(size_of::<AccelTilt>(), 8);
    assert_eq!(size_of::<RegressionDerivative<3>>(), 4 * 3 + 44);
    assert_eq!(size_of::<RegressionDerivative<5>>(), 4 * 5 + 44);
    assert_eq!(
        size_of::<RegressionDerivative<8>>(),
        (4 * 8 + 44_usize).next_multiple_of(8)
    );
    assert_eq!(size_of::<TimedRegressionDerivative<3>>(), 8 * 3 + 64);
    assert_eq!(size_of::<TimedRegressionDerivative<8>>(), 8 * 8 + 64);
}

/// Every estimator is a plain `Copy` value (no heap, no handles).
#[test]
fn estimators_are_copy() {
    fn is_copy<T: Copy + Clone + core::fmt::Debug + PartialEq>() {}
    is_copy::<LowPass>();
    is_copy::<LowPassDerivative>();
    is_copy::<LowPassPositionFilter>();
    is_copy::<HighPassGyroIntegrator>();
    is_copy::<ComplementaryFilter>();
    is_copy::<AlphaComplementaryFilter>();
    is_copy::<AngleBiasKalman>();
    is_copy::<ArDroneKalman>();
    is_copy::<AngleFilter>();
    is_copy::<PositionKalman>();
    is_copy::<PositionComplementaryFilter>();
    is_copy::<RegressionDerivative<3>>();
    is_copy::<TimedRegressionDerivative<3>>();
    // A fresh filter equals itself (no NaN sentinels inside that would break `PartialEq`).
    let f = LowPass::new(1.0).unwrap();
    assert_eq!(f, f);
    let k = AngleBiasKalman::new(AngleBiasKalmanConfig::default()).unwrap();
    assert_eq!(k, k);
}
