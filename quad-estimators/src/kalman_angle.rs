//! Two-state Kalman filter on angle and gyro bias (thesis 4.16 to 4.24; section 4.2.4).

use crate::error::{
    EstimatorError, check_dt, check_input, check_meas, check_non_negative, check_positive,
    check_result,
};
use num_traits::Float;

/// How the measurement update writes the covariance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum CovarianceUpdate {
    /// `P = (I - K H) P` (the thesis' pseudo-code), stored symmetric.
    Textbook,
    /// `P = (I - K H) P (I - K H)^T + K R K^T`: symmetric and positive semi-definite by
    /// construction, also for a suboptimal gain and under rounding (the default).
    #[default]
    Joseph,
}

/// Noise model of [`AngleBiasKalman`], in physical units.
///
/// The process noise follows 4.23: `Q = diag(sigma_n² dt², sigma_b²)`, with the per-sample
/// standard deviations written through the gyro's densities (3.8, 3.11, 3.12):
/// `sigma_n = ARW / sqrt(dt)` and `sigma_b = BRW sqrt(dt)`, so
/// `Q = diag(ARW² dt, BRW² dt)`, valid for any `dt`.
///
/// # Example
/// ```
/// use quad_estimators::AngleBiasKalmanConfig;
/// // Thesis table 3.3, pitch gyro at 25 Hz: sigma_n = 0.0015 rad/s, sigma_b = 2.66e-5 rad/s.
/// let c = AngleBiasKalmanConfig::from_per_sample(0.0015, 2.66e-5, 0.04, 0.05).unwrap();
/// approx::assert_relative_eq!(c.angle_random_walk_rad_sqrt_s, 0.0003, max_relative = 1e-5);
/// assert!(c.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleBiasKalmanConfig {
    /// Gyro angle random walk (white-noise density) `ARW`, rad/sqrt(s), >= 0.
    pub angle_random_walk_rad_sqrt_s: f32,
    /// Gyro bias random-walk density `BRW`, rad/s/sqrt(s), >= 0.
    pub bias_random_walk_rad_s_sqrt_s: f32,
    /// Standard deviation of the accelerometer angle `sigma_z`, rad, > 0 (`R = sigma_z²`).
    pub measurement_std_rad: f32,
    /// Initial angle standard deviation, rad, >= 0.
    pub initial_angle_std_rad: f32,
    /// Initial bias standard deviation, rad/s, >= 0.
    pub initial_bias_std_rad_s: f32,
    /// Covariance update form.
    pub covariance_update: CovarianceUpdate,
}

impl Default for AngleBiasKalmanConfig {
    /// The AR.Drone driver's tuning in density form: `ARW² = Q_angle = 0.001 rad²/s`,
    /// `BRW² = Q_gyro = 0.003 rad²/s³`, `sigma_z² = R_angle = 0.69 rad²`; initial angle
    /// std 0.5 rad, bias std 0.1 rad/s; Joseph update.
    fn default() -> Self {
        Self {
            angle_random_walk_rad_sqrt_s: Float::sqrt(0.001_f32),
            bias_random_walk_rad_s_sqrt_s: Float::sqrt(0.003_f32),
            measurement_std_rad: Float::sqrt(0.69_f32),
            initial_angle_std_rad: 0.5,
            initial_bias_std_rad_s: 0.1,
            covariance_update: CovarianceUpdate::Joseph,
        }
    }
}

impl AngleBiasKalmanConfig {
    /// From the per-sample standard deviations of an identification at sample period
    /// `sample_period_s` (thesis table 3.3): `ARW = sigma_n sqrt(dt)`, `BRW = sigma_b / sqrt(dt)`;
    /// initial stds as [`Default`].
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the bad argument.
    pub fn from_per_sample(
        gyro_noise_std_rad_s: f32,
        bias_walk_std_rad_s: f32,
        sample_period_s: f32,
        measurement_std_rad: f32,
    ) -> Result<Self, EstimatorError> {
        check_non_negative(gyro_noise_std_rad_s, "gyro_noise_std_rad_s")?;
        check_non_negative(bias_walk_std_rad_s, "bias_walk_std_rad_s")?;
        check_positive(sample_period_s, "sample_period_s")?;
        let root = Float::sqrt(sample_period_s);
        let c = Self {
            angle_random_walk_rad_sqrt_s: gyro_noise_std_rad_s * root,
            bias_random_walk_rad_s_sqrt_s: bias_walk_std_rad_s / root,
            measurement_std_rad,
            ..Self::default()
        };
        c.validate()?;
        Ok(c)
    }

    /// Checks every field's range.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        check_non_negative(
            self.angle_random_walk_rad_sqrt_s,
            "angle_random_walk_rad_sqrt_s",
        )?;
        check_non_negative(
            self.bias_random_walk_rad_s_sqrt_s,
            "bias_random_walk_rad_s_sqrt_s",
        )?;
        check_positive(self.measurement_std_rad, "measurement_std_rad")?;
        check_non_negative(self.initial_angle_std_rad, "initial_angle_std_rad")?;
        check_non_negative(self.initial_bias_std_rad_s, "initial_bias_std_rad_s")?;
        Ok(())
    }

    /// `Q = diag(ARW² dt, BRW² dt)` (4.23), rad² and rad²/s², for step `dt_s` in s.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::AngleBiasKalmanConfig;
    /// let q = AngleBiasKalmanConfig::default().process_noise(0.005);
    /// approx::assert_relative_eq!(q[0], 0.001 * 0.005, max_relative = 1e-5); // driver Q_angle dt
    /// approx::assert_relative_eq!(q[1], 0.003 * 0.005, max_relative = 1e-5); // driver Q_gyro dt
    /// ```
    pub fn process_noise(&self, dt_s: f32) -> [f32; 2] {
        [
            self.angle_random_walk_rad_sqrt_s * self.angle_random_walk_rad_sqrt_s * dt_s,
            self.bias_random_walk_rad_s_sqrt_s * self.bias_random_walk_rad_s_sqrt_s * dt_s,
        ]
    }
}

/// Textbook discrete Kalman filter with state `x = (theta, b)`: angle (rad) and gyro bias
/// (rad/s), input the gyro rate `g`, measurement the accelerometer angle (4.16, 4.17, 4.24):
///
/// - predict: `x = F x + B g`, `F = [[1, -dt], [0, 1]]`, `B = [dt, 0]^T`;
///   `P = F P F^T + Q`, `Q` from [`AngleBiasKalmanConfig::process_noise`] (4.23);
/// - update: `y = z - H x`, `H = [1, 0]`, `S = H P H^T + R`, `K = P H^T / S`, `x = x + K y`,
///   `P` by [`CovarianceUpdate`].
///
/// The covariance is stored as its three distinct entries, so it is symmetric exactly.
///
/// - Frame: any one body axis; angle and rate with the same sign (see
///   [`AccelTilt`](crate::AccelTilt) for the accelerometer angle).
/// - Large `dt`: the prediction is the model's, for any `dt`: the angle variance grows as
///   `dt² P_bb + ARW² dt`, so after a dropped run of samples the next accelerometer angle
///   dominates. If a step would overflow `f32` it is refused
///   ([`EstimatorError::NonFiniteResult`]) and nothing changes.
///
/// # Example
/// ```
/// use quad_estimators::{AngleBiasKalman, AngleBiasKalmanConfig};
/// let mut kf = AngleBiasKalman::with_sample_period(AngleBiasKalmanConfig::default(), 0.005).unwrap();
/// for _ in 0..20_000 {
///     kf.step(0.02, 0.1).unwrap(); // gyro reads a 0.02 rad/s bias, level at 0.1 rad
/// }
/// approx::assert_relative_eq!(kf.bias_rad_s(), 0.02, max_relative = 1e-2);
/// approx::assert_relative_eq!(kf.angle_rad(), 0.1, max_relative = 1e-2);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleBiasKalman {
    config: AngleBiasKalmanConfig,
    r: f32,
    period_s: f32,
    q_fixed: [f32; 2],
    angle: f32,
    bias: f32,
    p00: f32,
    p01: f32,
    p11: f32,
}

impl AngleBiasKalman {
    /// A filter at angle 0, bias 0 and the configuration's initial covariance, for per-call dt.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] from [`AngleBiasKalmanConfig::validate`].
    pub fn new(config: AngleBiasKalmanConfig) -> Result<Self, EstimatorError> {
        config.validate()?;
        let sa = config.initial_angle_std_rad;
        let sb = config.initial_bias_std_rad_s;
        Ok(Self {
            config,
            r: config.measurement_std_rad * config.measurement_std_rad,
            period_s: 0.0,
            q_fixed: [0.0; 2],
            angle: 0.0,
            bias: 0.0,
            p00: sa * sa,
            p01: 0.0,
            p11: sb * sb,
        })
    }

    /// As [`new`](Self::new), with `Q` precomputed for `sample_period_s`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`].
    pub fn with_sample_period(
        config: AngleBiasKalmanConfig,
        sample_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        let mut f = Self::new(config)?;
        check_positive(sample_period_s, "sample_period_s")?;
        f.period_s = sample_period_s;
        f.q_fixed = config.process_noise(sample_period_s);
        Ok(f)
    }

    /// The configuration.
    pub fn config(&self) -> &AngleBiasKalmanConfig {
        &self.config
    }

    /// Angle estimate, rad.
    pub fn angle_rad(&self) -> f32 {
        self.angle
    }

    /// Gyro bias estimate, rad/s (the gyro reads `rate + bias`).
    pub fn bias_rad_s(&self) -> f32 {
        self.bias
    }

    /// Covariance `[[P_tt, P_tb], [P_bt, P_bb]]` (rad², rad²/s, rad²/s²); symmetric.
    pub fn covariance(&self) -> [[f32; 2]; 2] {
        [[self.p00, self.p01], [self.p01, self.p11]]
    }

    /// Sets angle, bias and covariance diagonal (stds); the correlation is set to zero.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for non-finite angle or bias,
    /// [`EstimatorError::InvalidParameter`] for a negative or non-finite std. Nothing changes
    /// on error.
    pub fn reset(
        &mut self,
        angle_rad: f32,
        bias_rad_s: f32,
        angle_std_rad: f32,
        bias_std_rad_s: f32,
    ) -> Result<(), EstimatorError> {
        check_meas(angle_rad)?;
        check_meas(bias_rad_s)?;
        check_non_negative(angle_std_rad, "angle_std_rad")?;
        check_non_negative(bias_std_rad_s, "bias_std_rad_s")?;
        self.angle = angle_rad;
        self.bias = bias_rad_s;
        self.p00 = angle_std_rad * angle_std_rad;
        self.p01 = 0.0;
        self.p11 = bias_std_rad_s * bias_std_rad_s;
        Ok(())
    }

    /// Sets the angle only (bias and covariance kept): [`AngleEstimator::reset_angle`](crate::AngleEstimator::reset_angle).
    pub(crate) fn set_angle(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
        check_meas(angle_rad)?;
        self.angle = angle_rad;
        Ok(())
    }

    /// Predict only (no accelerometer angle this sample) with gyro rate `rate_rad_s` over `dt_s`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`]; the state is then unchanged.
    pub fn predict(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        check_input(rate_rad_s)?;
        check_dt(dt_s)?;
        let [q0, q1] = if dt_s == self.period_s {
            self.q_fixed
        } else {
            self.config.process_noise(dt_s)
        };
        let angle = self.angle + dt_s * (rate_rad_s - self.bias);
        let p00 = self.p00 - 2.0 * dt_s * self.p01 + dt_s * dt_s * self.p11 + q0;
        let p01 = self.p01 - dt_s * self.p11;
        let p11 = self.p11 + q1;
        check_result(&[angle, p00, p01, p11])?;
        self.angle = angle;
        self.p00 = p00;
        self.p01 = p01;
        self.p11 = p11;
        Ok(angle)
    }

    /// Measurement update with accelerometer angle `accel_angle_rad`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::NonFiniteResult`]; the
    /// state is then unchanged.
    pub fn correct(&mut self, accel_angle_rad: f32) -> Result<f32, EstimatorError> {
        check_meas(accel_angle_rad)?;
        let y = accel_angle_rad - self.angle;
        let s = self.p00 + self.r;
        let k0 = self.p00 / s;
        let k1 = self.p01 / s;
        let angle = self.angle + k0 * y;
        let bias = self.bias + k1 * y;
        let (p00, p01, p11) = match self.config.covariance_update {
            CovarianceUpdate::Textbook => (
                (1.0 - k0) * self.p00,
                (1.0 - k0) * self.p01,
                self.p11 - k1 * self.p01,
            ),
            CovarianceUpdate::Joseph => {
                let m = 1.0 - k0;
                (
                    m * m * self.p00 + k0 * k0 * self.r,
                    m * (self.p01 - k1 * self.p00) + k0 * k1 * self.r,
                    k1 * k1 * self.p00 - 2.0 * k1 * self.p01 + self.p11 + k1 * k1 * self.r,
                )
            }
        };
        check_result(&[angle, bias, p00, p01, p11])?;
        self.angle = angle;
        self.bias = bias;
        self.p00 = p00;
        self.p01 = p01;
        self.p11 = p11;
        Ok(angle)
    }

    /// Predict with `rate_rad_s` over `dt_s`, then correct with `accel_angle_rad`; returns
    /// the angle in rad. All or nothing: on error nothing changes.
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

    /// Kalman gain `[K_theta, K_b] = P H^T / (H P H^T + R)` from the current `P`: after
    /// [`predict`](Self::predict) it is the gain the next [`correct`](Self::correct) uses.
    pub fn gain(&self) -> [f32; 2] {
        let s = self.p00 + self.r;
        [self.p00 / s, self.p01 / s]
    }
}
