//! Every estimator is a plain value: `Copy`, no heap, no handles.

use quad_estimators::*;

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
