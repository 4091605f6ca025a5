//! Complementary filter of gyro rate and accelerometer angle (thesis 4.12 to 4.15).

use crate::error::{
    EstimatorError, check_dt, check_input, check_meas, check_positive, check_result,
};
use crate::first_order::{Cached, FirstOrderCore, first_order_constructors};

/// Complementary filter, bilinear form: high-passed integrated gyro plus low-passed
/// accelerometer angle (figure 4.4),
///
/// `Theta(s) = (tau G(s) + A(s)) / (tau s + 1)` (4.12 corrected: the thesis has an extra factor
/// `tau`), discretised exactly by the bilinear transform:
///
/// `Theta_k = a Theta_{k-1} + b (A_k + A_{k-1}) + tau b (g_k + g_{k-1})`,
/// `a = (2 tau - T) / (2 tau + T)`, `b = T / (2 tau + T)`.
///
/// Equivalently, trapezoidal integration of `Theta' = g + (A - Theta) / tau`. The thesis' 4.13
/// is this with `A_{k-1} = A_k`, `g_{k-1} = g_k`.
///
/// - `g`: gyro rate about the axis, rad/s; `A`: accelerometer angle of the same axis, rad (see
///   [`AccelTilt`](crate::AccelTilt)); output rad, same sign convention.
/// - `tau` (s) is the crossover time constant: the accelerometer is trusted below
///   `1 / (2 pi tau)` Hz and the gyro above. A constant `A` is returned exactly in steady state
///   (for any constant gyro bias `b_g` the steady state is `A + tau b_g`).
/// - The first update after [`new`](Self::new) starts at the accelerometer angle.
/// - Missing accelerometer: [`predict`](Self::predict) integrates the gyro with zero
///   innovation.
/// - Large `dt`: steps longer than `2 tau` use `T = 2 tau`, so after a dropped run of samples
///   the estimate moves to (close to) the accelerometer angle rather than ringing.
///
/// # Example
/// ```
/// use quad_estimators::ComplementaryFilter;
/// let mut f = ComplementaryFilter::with_sample_period(0.5, 0.005).unwrap();
/// let mut angle = 0.0;
/// for _ in 0..2000 {
///     angle = f.step(0.0, 0.1).unwrap();
/// }
/// approx::assert_relative_eq!(angle, 0.1, max_relative = 1e-5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComplementaryFilter {
    core: FirstOrderCore,
    angle: f32,
    started: bool,
    rate_prev: Option<f32>,
    accel_prev: Option<f32>,
    /// `angle - accel_prev`: kept relative to the accelerometer angle so that a constant
    /// angle is a fixed point exactly in `f32`.
    dev: f32,
}

first_order_constructors!(ComplementaryFilter);

impl ComplementaryFilter {
    fn with_core(core: FirstOrderCore) -> Self {
        Self {
            core,
            angle: 0.0,
            started: false,
            rate_prev: None,
            accel_prev: None,
            dev: 0.0,
        }
    }

    /// The current angle estimate in rad.
    pub fn angle_rad(&self) -> f32 {
        self.angle
    }

    /// Sets the angle (rad); the previous inputs are forgotten.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite value; nothing changes.
    pub fn reset(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
        check_meas(angle_rad)?;
        self.angle = angle_rad;
        self.started = true;
        self.rate_prev = None;
        self.accel_prev = None;
        self.dev = 0.0;
        Ok(())
    }

    /// Forgets the state, as [`new`](Self::new) left it (time constant and any fixed sample
    /// period kept): the next update starts at its accelerometer angle. [`reset`](Self::reset)
    /// instead holds a given angle, from which the next update continues.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::ComplementaryFilter;
    /// let fresh = ComplementaryFilter::with_sample_period(0.5, 0.005).unwrap();
    /// let mut f = fresh;
    /// f.step(0.1, 0.2).unwrap();
    /// f.clear();
    /// assert_eq!(f, fresh);
    /// ```
    pub fn clear(&mut self) {
        self.angle = 0.0;
        self.started = false;
        self.rate_prev = None;
        self.accel_prev = None;
        self.dev = 0.0;
    }

    /// Fuses gyro rate `rate_rad_s` and accelerometer angle `accel_angle_rad` over `dt_s`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`] (rate), [`EstimatorError::NonFiniteMeasurement`]
    /// (angle), [`EstimatorError::InvalidTimeStep`], [`EstimatorError::NonFiniteResult`];
    /// the state is then unchanged.
    pub fn update(
        &mut self,
        rate_rad_s: f32,
        accel_angle_rad: f32,
        dt_s: f32,
    ) -> Result<f32, EstimatorError> {
        check_input(rate_rad_s)?;
        check_meas(accel_angle_rad)?;
        check_dt(dt_s)?;
        let dev = if self.started {
            let c = self.core.coeffs(dt_s);
            let gp = self.rate_prev.unwrap_or(rate_rad_s);
            let (reference, d) = match self.accel_prev {
                Some(ap) => (ap, self.dev),
                None => (self.angle, 0.0),
            };
            // With a + 2 b = 1 and D = A_{k-1} - A_k:
            // Theta_k - A_k = a (Theta_{k-1} - A_{k-1} + D) + b D + tau b (g_k + g_{k-1}).
            let delta = reference - accel_angle_rad;
            c.a * (d + delta) + c.b * delta + self.core.tau * c.b * (rate_rad_s + gp)
        } else {
            0.0
        };
        let angle = accel_angle_rad + dev;
        check_result(&[angle, dev])?;
        self.angle = angle;
        self.dev = dev;
        self.started = true;
        self.rate_prev = Some(rate_rad_s);
        self.accel_prev = Some(accel_angle_rad);
        Ok(angle)
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] without a fixed period.
    pub fn step(&mut self, rate_rad_s: f32, accel_angle_rad: f32) -> Result<f32, EstimatorError> {
        self.update(rate_rad_s, accel_angle_rad, self.core.cached.period_s)
    }

    /// No accelerometer angle this sample: the bilinear step with the missing `A_k` taken
    /// equal to the new estimate (zero innovation), i.e.
    /// `Theta_k = ((2 tau - T) Theta_{k-1} + T A_{k-1} + tau T (g_k + g_{k-1})) / (2 tau)`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`].
    pub fn predict(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        check_input(rate_rad_s)?;
        check_dt(dt_s)?;
        let t = dt_s.min(2.0 * self.core.tau);
        let gp = self.rate_prev.unwrap_or(rate_rad_s);
        let ap = self.accel_prev.unwrap_or(self.angle);
        let angle = ((2.0 * self.core.tau - t) * self.angle
            + t * ap
            + self.core.tau * t * (rate_rad_s + gp))
            / (2.0 * self.core.tau);
        check_result(&[angle])?;
        self.angle = angle;
        self.started = true;
        self.rate_prev = Some(rate_rad_s);
        self.accel_prev = Some(angle);
        self.dev = 0.0;
        Ok(angle)
    }
}

/// Complementary filter, simplified alpha form (4.14 corrected):
///
/// `Theta_k = alpha A_k + (1 - alpha) (Theta_{k-1} + T g_k)`, `alpha = 2 T / (2 tau + T)` (4.15).
///
/// `alpha` is the weight of the accelerometer angle per sample; for `tau >> T` it is small
/// (about `T / tau`), and it is `1 - alpha` that is close to 1 (the thesis says alpha itself is
/// close to 1, and writes `Theta_{k+1}` for `Theta_{k-1}`; see the errata).
///
/// - Units and signs as [`ComplementaryFilter`]. Steady state for constant `A` and zero rate:
///   `A` exactly.
/// - Large `dt`: `T` is clamped to `2 tau` in `alpha` (so `alpha <= 1`): after a long gap the
///   estimate is the accelerometer angle.
/// - The first update after [`new`](Self::new) starts at the accelerometer angle.
///
/// # Example
/// ```
/// use quad_estimators::AlphaComplementaryFilter;
/// let f = AlphaComplementaryFilter::from_alpha(0.02, 0.005).unwrap();
/// approx::assert_relative_eq!(f.alpha(0.005), 0.02, max_relative = 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlphaComplementaryFilter {
    tau: f32,
    cached: Cached<f32>,
    angle: f32,
    started: bool,
    /// Last accelerometer angle and `angle - it` (exact fixed point, as in the bilinear form).
    accel_prev: Option<f32>,
    dev: f32,
}

impl AlphaComplementaryFilter {
    /// Crossover time constant `time_constant_s` (> 0, finite), per-call `dt`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] (`time_constant_s`).
    pub fn new(time_constant_s: f32) -> Result<Self, EstimatorError> {
        check_positive(time_constant_s, "time_constant_s")?;
        Ok(Self {
            tau: time_constant_s,
            cached: Cached {
                period_s: 0.0,
                coeffs: 0.0,
            },
            angle: 0.0,
            started: false,
            accel_prev: None,
            dev: 0.0,
        })
    }

    /// As [`new`](Self::new), with `alpha` precomputed for `sample_period_s`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] (`time_constant_s`, `sample_period_s`).
    pub fn with_sample_period(
        time_constant_s: f32,
        sample_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        let mut f = Self::new(time_constant_s)?;
        check_positive(sample_period_s, "sample_period_s")?;
        f.cached = Cached {
            period_s: sample_period_s,
            coeffs: f.alpha(sample_period_s),
        };
        Ok(f)
    }

    /// From the per-sample accelerometer weight `alpha` in `(0, 1]` at period `sample_period_s`:
    /// `tau = T (2 - alpha) / (2 alpha)`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] (`alpha`, `sample_period_s`).
    pub fn from_alpha(alpha: f32, sample_period_s: f32) -> Result<Self, EstimatorError> {
        if !(alpha.is_finite() && alpha > 0.0 && alpha <= 1.0) {
            return Err(EstimatorError::InvalidParameter { name: "alpha" });
        }
        check_positive(sample_period_s, "sample_period_s")?;
        Self::with_sample_period(
            sample_period_s * (2.0 - alpha) / (2.0 * alpha),
            sample_period_s,
        )
    }

    /// The crossover time constant in seconds.
    pub fn time_constant_s(&self) -> f32 {
        self.tau
    }

    /// `alpha = 2 T / (2 tau + T)` (4.15) for step `dt_s` in s (`T` clamped to `2 tau`, so
    /// `alpha` is in `(0, 1]`).
    ///
    /// # Example
    /// ```
    /// use quad_estimators::AlphaComplementaryFilter;
    /// let f = AlphaComplementaryFilter::new(1.0).unwrap();
    /// approx::assert_relative_eq!(f.alpha(0.005), 0.01 / 2.005, max_relative = 1e-6);
    /// approx::assert_relative_eq!(f.alpha(100.0), 1.0);
    /// ```
    pub fn alpha(&self, dt_s: f32) -> f32 {
        let t = dt_s.min(2.0 * self.tau);
        2.0 * t / (2.0 * self.tau + t)
    }

    /// The current angle estimate in rad.
    pub fn angle_rad(&self) -> f32 {
        self.angle
    }

    /// Sets the angle (rad).
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite value; nothing changes.
    pub fn reset(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
        check_meas(angle_rad)?;
        self.angle = angle_rad;
        self.started = true;
        self.accel_prev = None;
        self.dev = 0.0;
        Ok(())
    }

    /// Fuses gyro rate `rate_rad_s` and accelerometer angle `accel_angle_rad` over `dt_s`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`], [`EstimatorError::NonFiniteMeasurement`],
    /// [`EstimatorError::InvalidTimeStep`], [`EstimatorError::NonFiniteResult`]; the state
    /// is then unchanged.
    pub fn update(
        &mut self,
        rate_rad_s: f32,
        accel_angle_rad: f32,
        dt_s: f32,
    ) -> Result<f32, EstimatorError> {
        check_input(rate_rad_s)?;
        check_meas(accel_angle_rad)?;
        check_dt(dt_s)?;
        let dev = if self.started {
            let alpha = if dt_s == self.cached.period_s {
                self.cached.coeffs
            } else {
                self.alpha(dt_s)
            };
            let (reference, d) = match self.accel_prev {
                Some(ap) => (ap, self.dev),
                None => (self.angle, 0.0),
            };
            // Theta_k - A_k = (1 - alpha) (Theta_{k-1} - A_k + T g_k), kept relative to A so
            // that a constant A is a fixed point exactly in f32.
            (1.0 - alpha) * (d + (reference - accel_angle_rad) + dt_s * rate_rad_s)
        } else {
            0.0
        };
        let angle = accel_angle_rad + dev;
        check_result(&[angle, dev])?;
        self.angle = angle;
        self.dev = dev;
        self.accel_prev = Some(accel_angle_rad);
        self.started = true;
        Ok(angle)
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] without a fixed period.
    pub fn step(&mut self, rate_rad_s: f32, accel_angle_rad: f32) -> Result<f32, EstimatorError> {
        self.update(rate_rad_s, accel_angle_rad, self.cached.period_s)
    }

    /// No accelerometer angle this sample: `Theta_k = Theta_{k-1} + T g_k` (zero innovation).
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`].
    pub fn predict(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        check_input(rate_rad_s)?;
        check_dt(dt_s)?;
        let angle = self.angle + dt_s * rate_rad_s;
        let dev = self.dev + dt_s * rate_rad_s;
        check_result(&[angle, dev])?;
        self.angle = angle;
        self.dev = dev;
        self.started = true;
        Ok(angle)
    }
}
