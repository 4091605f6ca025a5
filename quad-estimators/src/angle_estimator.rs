//! One interface over the local angle filters, for code that picks a filter at run time.

use crate::error::EstimatorError;
use crate::{
    AlphaComplementaryFilter, AngleBiasKalman, ArDroneKalman, ComplementaryFilter,
    HighPassGyroIntegrator,
};

/// An estimator of one attitude angle from the gyro rate about the same axis (rad/s) and,
/// when available, the accelerometer angle (rad).
///
/// # Example
/// ```
/// use quad_estimators::{AngleEstimator, AngleFilter, ComplementaryFilter};
/// let mut f = AngleFilter::Complementary(ComplementaryFilter::new(0.5).unwrap());
/// let a = f.update_angle(0.0, 0.1, 0.005).unwrap();
/// approx::assert_relative_eq!(a, 0.1);
/// approx::assert_relative_eq!(f.predict_angle(1.0, 0.005).unwrap(), f.angle_rad());
/// ```
pub trait AngleEstimator {
    /// One sample with gyro rate and accelerometer angle, `dt_s` after the previous one;
    /// returns the angle (rad). Filters that do not use the accelerometer (the high-pass
    /// integrator) check it and otherwise ignore it.
    ///
    /// # Errors
    /// Non-finite inputs, invalid `dt_s`, overflow: the state is then unchanged.
    fn update_angle(
        &mut self,
        rate_rad_s: f32,
        accel_angle_rad: f32,
        dt_s: f32,
    ) -> Result<f32, EstimatorError>;

    /// One sample without an accelerometer angle.
    ///
    /// # Errors
    /// Non-finite rate, invalid `dt_s`, overflow: the state is then unchanged.
    fn predict_angle(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError>;

    /// The current angle estimate, rad.
    fn angle_rad(&self) -> f32;

    /// Sets the angle (rad), keeping the filter's other state (bias estimate) where it has any.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite angle; nothing changes.
    fn reset_angle(&mut self, angle_rad: f32) -> Result<(), EstimatorError>;
}

impl AngleEstimator for HighPassGyroIntegrator {
    #[inline]
    fn update_angle(
        &mut self,
        rate_rad_s: f32,
        accel_angle_rad: f32,
        dt_s: f32,
    ) -> Result<f32, EstimatorError> {
        crate::error::check_meas(accel_angle_rad)?;
        self.update(rate_rad_s, dt_s)
    }
    #[inline]
    fn predict_angle(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        self.update(rate_rad_s, dt_s)
    }
    #[inline]
    fn angle_rad(&self) -> f32 {
        HighPassGyroIntegrator::angle_rad(self)
    }
    fn reset_angle(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
        self.reset(angle_rad)
    }
}

/// `AngleEstimator` for a filter whose inherent `update`, `predict` and `angle_rad` have the
/// trait's meaning, and whose `$reset` sets the angle (keeping any bias estimate).
macro_rules! forward_angle_estimator {
    ($ty:ty, $reset:ident) => {
        impl AngleEstimator for $ty {
            #[inline]
            fn update_angle(
                &mut self,
                rate_rad_s: f32,
                accel_angle_rad: f32,
                dt_s: f32,
            ) -> Result<f32, EstimatorError> {
                self.update(rate_rad_s, accel_angle_rad, dt_s)
            }
            #[inline]
            fn predict_angle(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
                self.predict(rate_rad_s, dt_s)
            }
            #[inline]
            fn angle_rad(&self) -> f32 {
                <$ty>::angle_rad(self)
            }
            fn reset_angle(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
                self.$reset(angle_rad)
            }
        }
    };
}

forward_angle_estimator!(ComplementaryFilter, reset);
forward_angle_estimator!(AlphaComplementaryFilter, reset);
forward_angle_estimator!(AngleBiasKalman, set_angle);
forward_angle_estimator!(ArDroneKalman, set_angle);

/// Any of the local angle filters, chosen at run time (the thesis compares them in section
/// 5.3 and flies the high-pass integrator). `Copy`; its size is that of the largest variant
/// plus the tag.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AngleFilter {
    /// [`HighPassGyroIntegrator`] (4.7 to 4.9).
    HighPass(HighPassGyroIntegrator),
    /// [`ComplementaryFilter`], bilinear form (4.12, 4.13).
    Complementary(ComplementaryFilter),
    /// [`AlphaComplementaryFilter`], simplified form (4.14, 4.15).
    AlphaComplementary(AlphaComplementaryFilter),
    /// [`AngleBiasKalman`], textbook (4.16 to 4.24).
    Kalman(AngleBiasKalman),
    /// [`ArDroneKalman`], the driver's recurrences.
    ArDrone(ArDroneKalman),
}

macro_rules! dispatch {
    ($self:ident, $f:ident => $e:expr) => {
        match $self {
            AngleFilter::HighPass($f) => $e,
            AngleFilter::Complementary($f) => $e,
            AngleFilter::AlphaComplementary($f) => $e,
            AngleFilter::Kalman($f) => $e,
            AngleFilter::ArDrone($f) => $e,
        }
    };
}

impl AngleEstimator for AngleFilter {
    fn update_angle(
        &mut self,
        rate_rad_s: f32,
        accel_angle_rad: f32,
        dt_s: f32,
    ) -> Result<f32, EstimatorError> {
        dispatch!(self, f => f.update_angle(rate_rad_s, accel_angle_rad, dt_s))
    }
    fn predict_angle(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        dispatch!(self, f => f.predict_angle(rate_rad_s, dt_s))
    }
    fn angle_rad(&self) -> f32 {
        dispatch!(self, f => AngleEstimator::angle_rad(f))
    }
    fn reset_angle(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
        dispatch!(self, f => f.reset_angle(angle_rad))
    }
}
