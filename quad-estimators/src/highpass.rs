//! Gyro integration through a first-order high-pass (thesis 4.7 to 4.9; section 4.2.2).

use crate::error::{EstimatorError, check_dt, check_input, check_meas};
use crate::first_order::{FirstOrder, FirstOrderCore, first_order_constructors};

/// Angle from the gyro rate through a high-pass and an integrator (figure 4.2):
/// `Theta(s) = tau s/(tau s + 1) * G(s)/s = tau / (tau s + 1) * G(s)` (4.7), discretised
/// exactly by the bilinear transform (4.8):
///
/// `Theta_k = a Theta_{k-1} + tau b (g_k + g_{k-1})`, `a = (2 tau - T) / (2 tau + T)`,
/// `b = T / (2 tau + T)`.
///
/// The thesis' 4.9 writes `2 tau b g_k` in place of `tau b (g_k + g_{k-1})`: the same DC gain
/// but not the bilinear transform (see the errata).
///
/// - Frame and sign: whatever axis the rate is about (body roll, pitch or yaw, right-handed,
///   rad/s); the angle in rad, same sign.
/// - Bias: a constant gyro bias `b_g` leaves the bounded steady-state error `tau * b_g` (DC
///   gain `tau`), approached monotonically and never exceeded when starting from zero, while
///   plain integration drifts as `b_g t`.
/// - Valid range: `tau > 0`; rates any finite value.
/// - Large `dt`: steps longer than `2 tau` use `T = 2 tau` (`a = 0`), so after a dropped run of
///   samples the angle settles to `tau` times the mean of the last two rates (what the
///   continuous filter approaches after a long time) instead of ringing.
/// - The first update after [`new`](Self::new) uses `g_{k-1} = g_k` (no previous rate).
///
/// # Example
/// ```
/// use quad_estimators::HighPassGyroIntegrator;
/// let mut f = HighPassGyroIntegrator::with_sample_period(2.0, 0.005).unwrap();
/// // A 0.01 rad/s bias alone: the angle error stays below tau * bias = 0.02 rad.
/// let mut angle = 0.0;
/// for _ in 0..20_000 {
///     angle = f.step(0.01).unwrap();
/// }
/// approx::assert_relative_eq!(angle, 0.02, max_relative = 1e-4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HighPassGyroIntegrator {
    core: FirstOrderCore,
    angle: f32,
    rate_prev: Option<f32>,
}

first_order_constructors!(HighPassGyroIntegrator);

impl HighPassGyroIntegrator {
    fn with_core(core: FirstOrderCore) -> Self {
        Self {
            core,
            angle: 0.0,
            rate_prev: None,
        }
    }

    /// The current angle estimate in rad.
    pub fn angle_rad(&self) -> f32 {
        self.angle
    }

    /// Sets the angle (rad) and forgets the previous rate.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite value; nothing changes.
    pub fn reset(&mut self, angle_rad: f32) -> Result<(), EstimatorError> {
        check_meas(angle_rad)?;
        self.angle = angle_rad;
        self.rate_prev = None;
        Ok(())
    }

    /// Integrates gyro rate `rate_rad_s` over `dt_s` seconds; returns the angle in rad.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`]; the state is then unchanged.
    #[inline]
    pub fn update(&mut self, rate_rad_s: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        // The common case needs only the period compare, with the documented errors unchanged:
        // a `dt_s` equal to the fixed period (> 0, finite) needs no other check, and a
        // non-finite rate makes the angle non-finite (`tau b > 0` multiplies it; the state is
        // finite), so one finiteness check of the result covers the rate as well, the cold
        // path then telling which error it was (the rate's first, as the checks' order was).
        let c = if dt_s == self.core.cached.period_s && dt_s > 0.0 {
            self.core.cached.coeffs
        } else {
            if let Err(e) = check_dt(dt_s) {
                return Err(input_error(rate_rad_s).unwrap_or(e));
            }
            FirstOrder::new(self.core.tau, dt_s)
        };
        let gp = self.rate_prev.unwrap_or(rate_rad_s);
        let angle = c.a * self.angle + self.core.tau * c.b * (rate_rad_s + gp);
        if !angle.is_finite() {
            return Err(input_error(rate_rad_s).unwrap_or(EstimatorError::NonFiniteResult));
        }
        self.angle = angle;
        self.rate_prev = Some(rate_rad_s);
        Ok(angle)
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] without a fixed period.
    #[inline]
    pub fn step(&mut self, rate_rad_s: f32) -> Result<f32, EstimatorError> {
        self.update(rate_rad_s, self.core.cached.period_s)
    }
}

/// The input error for a non-finite rate (out of line: only the rare error path needs it).
#[cold]
#[inline(never)]
fn input_error(rate_rad_s: f32) -> Option<EstimatorError> {
    check_input(rate_rad_s).err()
}
