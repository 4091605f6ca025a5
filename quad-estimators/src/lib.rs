#![doc = include_str!("../README.md")]
//!
//! # Features
//!
//! - `std` (default): use the standard library for floating-point math.
//! - `libm`: floating-point math from `libm`, for `no_std` targets. Build with
//!   `default-features = false, features = ["libm"]`.
#![no_std]
#![forbid(unsafe_code)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!(
    "quad-estimators needs its `std` feature (default) or its `libm` feature for floating-point math"
);

#[cfg(feature = "std")]
extern crate std;

mod angle_estimator;
mod ardrone;
mod complementary;
mod drag_velocity;
mod error;
mod first_order;
mod highpass;
mod kalman;
mod kalman_angle;
mod lowpass;
mod pairs;
mod position_complementary;
mod position_kalman;
mod regression;
mod tilt;
mod torque_attitude;

pub use angle_estimator::{AngleEstimator, AngleFilter};
pub use ardrone::{ArDroneKalman, ArDroneKalmanConfig};
pub use complementary::{AlphaComplementaryFilter, ComplementaryFilter};
pub use drag_velocity::{
    DragSample, DragVelocityConfig, DragVelocityFilter, WindPositionConfig, WindPositionFilter,
};
pub use error::{EstimatorError, MAX_ACCELERATION_M_S2, MAX_POSITION_FIX_M};
pub use highpass::HighPassGyroIntegrator;
pub use kalman_angle::{AngleBiasKalman, AngleBiasKalmanConfig, CovarianceUpdate};
pub use lowpass::{LowPass, LowPassDerivative, LowPassPositionFilter};
pub use pairs::{AttitudePair, PositionPair};
pub use position_complementary::{
    GRAVITY_M_S2, PositionComplementaryConfig, PositionComplementaryFilter, horizontal_acceleration,
};
pub use position_kalman::{CameraAxis, PositionKalman, PositionKalmanConfig};
pub use regression::{REGRESSION_MAX_ABS_SAMPLE, RegressionDerivative, TimedRegressionDerivative};
pub use tilt::AccelTilt;
pub use torque_attitude::{
    DragReading, TorqueAttitudeComplementary, TorqueAttitudeConfig, TorqueAttitudeKalman,
    TorqueAttitudeSample,
};

/// Position and velocity on one earth axis: the output of the global filters.
///
/// # Example
/// ```
/// let e = quad_estimators::PositionVelocity { position_m: 1.0, velocity_m_s: -0.5 };
/// approx::assert_relative_eq!(e.position_m + e.velocity_m_s, 0.5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PositionVelocity {
    /// Position, m (earth frame axis).
    pub position_m: f32,
    /// Velocity, m/s (same axis).
    pub velocity_m_s: f32,
}
