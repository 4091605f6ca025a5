//! The AR.Drone driver's angle/bias Kalman filter, reproduced exactly.

use crate::error::{
    EstimatorError, check_dt, check_input, check_meas, check_non_negative, check_positive,
    check_result,
};

/// Tuning of [`ArDroneKalman`], in the driver's own terms (per axis).
///
/// `q_angle` and `q_gyro` are multiplied by `dt` in the prediction, so they are densities:
/// `q_angle` in rad²/s (angle random walk squared), `q_gyro` in rad²/s³ (bias random walk
/// squared); `r_angle` is the accelerometer-angle variance in rad².
///
/// # Example
/// ```
/// use quad_estimators::ArDroneKalmanConfig;
/// let c = ArDroneKalmanConfig::default();
/// approx::assert_relative_eq!(c.r_angle, 0.69);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArDroneKalmanConfig {
    /// Angle process noise density, rad²/s, >= 0. Driver: 0.001.
    pub q_angle: f32,
    /// Bias process noise density, rad²/s³, >= 0. Driver: 0.003.
    pub q_gyro: f32,
    /// Measurement variance, rad², > 0. Driver: 0.69.
    pub r_angle: f32,
}

impl Default for ArDroneKalmanConfig {
    /// The driver's values, same for roll and pitch.
    fn default() -> Self {
        Self {
            q_angle: 0.001,
            q_gyro: 0.003,
            r_angle: 0.69,
        }
    }
}

impl ArDroneKalmanConfig {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the bad field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        check_non_negative(self.q_angle, "q_angle")?;
        check_non_negative(self.q_gyro, "q_gyro")?;
        check_positive(self.r_angle, "r_angle")?;
        Ok(())
    }
}

/// The AR.Drone driver's per-axis Kalman filter (Tom Pycke's "1D gyro Kalman"), reproducing
/// its published recurrences in `f32`, in the same order, so a driver user gets the same
/// numbers:
///
/// predict (`dt` in s, gyro in rad/s):
/// `angle += dt*(gyro - bias)`; `P00 += -dt*(P10 + P01) + Q_angle*dt`; `P01 += -dt*P11`;
/// `P10 += -dt*P11`; `P11 += Q_gyro*dt`.
///
/// update (`angle_m` the accelerometer angle, rad):
/// `y = angle_m - angle`; `S = P00 + R_angle`; `K0 = P00/S`; `K1 = P10/S`; `angle += K0*y`;
/// `bias += K1*y`; `P00 -= K0*P00`; `P01 -= K0*P01`; `P10 -= K1*P00`; `P11 -= K1*P01`.
///
/// Where this differs from [`AngleBiasKalman`](crate::AngleBiasKalman): the prediction has no `dt² P11` term, and
/// the last two covariance lines use the already-updated `P00`, `P01`, so `P10 != P01` in
/// general (the covariance is not kept symmetric) and it is not `(I - K H) P`.
///
/// - Start: angle, bias and `P` all zero (the driver's), or [`reset`](Self::reset).
/// - Frame: one body axis, angle and rate with the same sign; the driver's accelerometer
///   angles are [`AccelTilt`](crate::AccelTilt).
/// - Bad input is refused (the driver does not check): the state is then unchanged. `dt = 0`
///   is refused by [`update`](Self::update); to reproduce the driver's first sample with
///   `dt = 0`, call only [`correct`](Self::correct) (its prediction is the identity at
///   `dt = 0`).
/// - Large `dt`: used as given, like the driver.
///
/// # Example
/// ```
/// use quad_estimators::{ArDroneKalman, ArDroneKalmanConfig};
/// let mut kf = ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap();
/// let a = kf.update(0.1, 0.0, 0.005).unwrap();
/// // First step from P = 0: P00 = Q_angle dt, K0 = P00 / (P00 + R).
/// let p00 = 0.001_f32 * 0.005;
/// approx::assert_relative_eq!(a, 0.1 * 0.005 * (1.0 - p00 / (p00 + 0.69)), max_relative = 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArDroneKalman {
    config: ArDroneKalmanConfig,
    period_s: f32,
    angle: f32,
    bias: f32,
    p: [[f32; 2]; 2],
}

impl ArDroneKalman {
    /// A filter with angle, bias and `P` zero, as the driver starts.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] from [`ArDroneKalmanConfig::validate`].
    pub fn new(config: ArDroneKalmanConfig) -> Result<Self, EstimatorError> {
        config.validate()?;
        Ok(Self {
            config,
            period_s: 0.0,
            angle: 0.0,
            bias: 0.0,
            p: [[0.0; 2]; 2],
        })
    }

    /// As [`new`](Self::new), for [`step`](Self::step) at the fixed `sample_period_s` (the driver
    /// computes `Q * dt` on every call, so nothing is precomputed that would change a bit).
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`].
    pub fn with_sample_period(
        config: ArDroneKalmanConfig,
        sample_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        let mut f = Self::new(config)?;
        check_positive(sample_period_s, "sample_period_s")?;
        f.period_s = sample_period_s;
        Ok(f)
    }

    /// The configuration.
    pub fn config(&self) -> &ArDroneKalmanConfig {
        &self.config
    }

    /// Angle estimate, rad.
    pub fn angle_rad(&self) -> f32 {
        self.angle
    }

    /// Bias estimate, rad/s.
    pub fn bias_rad_s(&self) -> f32 {
        self.bias
    }

    /// The covariance `[[P00, P01], [P10, P11]]` as the driver holds it (not symmetric in
    /// general).
    pub fn covariance(&self) -> [[f32; 2]; 2] {
        self.p
    }

    /// Sets angle and bias and zeroes `P` (the driver's start). Non-finite values are refused.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`]; nothing changes on error.
    pub fn reset(&mut self, angle_rad: f32, bias_rad_s: f32) -> Result<(), EstimatorError> {
        check_meas(angle_rad)?;
        check_meas(bias_rad_s)?;
        self.angle = angle_rad;
        self.bias = bias_rad_s;
        self.p = [[0.0; 2]; 2];
        Ok(())
    }

    /// Sets the angle only (bias and covariance kept): [`AngleEstimator::reset_angle`](crate::AngleEstimator::reset_angle).
    pub(crate) fn set_angle(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
        check_meas(angle_rad)?;
        self.angle = angle_rad;
        Ok(())
    }

    /// The driver's predict step.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`]; nothing changes on error.
    pub fn predict(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        check_input(rate_rad_s)?;
        check_dt(dt_s)?;
        let c = self.config;
        let mut p = self.p;
        let angle = self.angle + dt_s * (rate_rad_s - self.bias);
        p[0][0] += -dt_s * (p[1][0] + p[0][1]) + c.q_angle * dt_s;
        p[0][1] += -dt_s * p[1][1];
        p[1][0] += -dt_s * p[1][1];
        p[1][1] += c.q_gyro * dt_s;
        check_result(&[angle, p[0][0], p[0][1], p[1][0], p[1][1]])?;
        self.angle = angle;
        self.p = p;
        Ok(angle)
    }

    /// The driver's update step with accelerometer angle `accel_angle_rad`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::NonFiniteResult`];
    /// nothing changes on error.
    pub fn correct(&mut self, accel_angle_rad: f32) -> Result<f32, EstimatorError> {
        check_meas(accel_angle_rad)?;
        let mut p = self.p;
        let y = accel_angle_rad - self.angle;
        let s = p[0][0] + self.config.r_angle;
        let k0 = p[0][0] / s;
        let k1 = p[1][0] / s;
        let angle = self.angle + k0 * y;
        let bias = self.bias + k1 * y;
        p[0][0] -= k0 * p[0][0];
        p[0][1] -= k0 * p[0][1];
        p[1][0] -= k1 * p[0][0];
        p[1][1] -= k1 * p[0][1];
        check_result(&[angle, bias, p[0][0], p[0][1], p[1][0], p[1][1]])?;
        self.angle = angle;
        self.bias = bias;
        self.p = p;
        Ok(angle)
    }

    /// Predict then correct, as the driver runs per 200 Hz sample. All or nothing.
    ///
    /// # Errors
    /// As [`predict`](Self::predict) and [`correct`](Self::correct).
    pub fn update(
        &mut self,
        rate_rad_s: f32,
        accel_angle_rad: f32,
        dt_s: f32,
    ) -> Result<f32, EstimatorError> {
        check_meas(accel_angle_rad)?;
        let mut next = *self;
        next.predict(rate_rad_s, dt_s)?;
        let a = next.correct(accel_angle_rad)?;
        *self = next;
        Ok(a)
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] without a fixed period.
    pub fn step(&mut self, rate_rad_s: f32, accel_angle_rad: f32) -> Result<f32, EstimatorError> {
        self.update(rate_rad_s, accel_angle_rad, self.period_s)
    }
}
