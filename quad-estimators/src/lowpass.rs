//! Global low-pass filters on camera positions (thesis 4.27 to 4.30; section 4.4.1).

use crate::PositionVelocity;
use crate::error::{
    EstimatorError, check_dt, check_meas, check_position_fix, check_positive, check_result,
};
use crate::first_order::{FirstOrderCore, first_order_constructors};

/// First-order low-pass `FP(s) = P(s) / (tau s + 1)` (figure 4.7), discretised exactly by the
/// bilinear transform (4.8):
///
/// `FP_k = a FP_{k-1} + b (P_k + P_{k-1})`, `a = (2 tau - T) / (2 tau + T)`, `b = T / (2 tau + T)`.
///
/// The thesis' 4.27 writes `2 b P_k` in place of `b (P_k + P_{k-1})` (same DC gain, not the
/// bilinear transform); its 4.28 names `a` as `alpha_1` (see [`LowPass::from_alpha`]).
///
/// - Units: any (camera position in m); `tau` in s, `T = dt` in s.
/// - Unit DC gain. The first update after [`new`](Self::new) starts the filter at that
///   measurement (no start-up transient from zero); [`reset`](Self::reset) sets a value.
/// - Large `dt`: steps longer than `2 tau` use `T = 2 tau` (`a = 0`): after a dropped run of
///   samples longer than twice the time constant the output is the mean of the last two
///   measurements, the old estimate is forgotten, and no ringing occurs.
///
/// # Example
/// ```
/// use quad_estimators::LowPass;
/// let mut lp = LowPass::with_sample_period(0.2, 1.0 / 30.0).unwrap();
/// lp.reset(0.0).unwrap();
/// let mut y = 0.0;
/// for _ in 0..300 {
///     y = lp.step(2.5).unwrap();
/// }
/// approx::assert_relative_eq!(y, 2.5, max_relative = 1e-5); // unit DC gain
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    core: FirstOrderCore,
    y: f32,
    /// Previous input; `None` until primed.
    u_prev: Option<f32>,
    /// `y - u_prev`: the state is kept relative to the input so that a constant input is a
    /// fixed point exactly in `f32`.
    dev: f32,
}

first_order_constructors!(LowPass, from_alpha);

impl LowPass {
    fn with_core(core: FirstOrderCore) -> Self {
        Self {
            core,
            y: 0.0,
            u_prev: None,
            dev: 0.0,
        }
    }

    /// The current output.
    pub fn output(&self) -> f32 {
        self.y
    }

    /// Sets the output to `value` and the previous input to `value` (steady state at `value`).
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite value; nothing changes.
    pub fn reset(&mut self, value: f32) -> Result<(), EstimatorError> {
        check_meas(value)?;
        self.y = value;
        self.u_prev = Some(value);
        self.dev = 0.0;
        Ok(())
    }

    /// Forgets the state: the next update starts at its measurement.
    pub fn clear(&mut self) {
        self.y = 0.0;
        self.u_prev = None;
        self.dev = 0.0;
    }

    /// Filters measurement `u` taken `dt_s` seconds after the previous one; returns the output.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`]; the state is then unchanged.
    pub fn update(&mut self, u: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        check_meas(u)?;
        check_dt(dt_s)?;
        let dev = match self.u_prev {
            None => 0.0,
            Some(up) => {
                let c = self.core.coeffs(dt_s);
                // With a + 2 b = 1: y_k - u_k = a (y_{k-1} - u_k) + b (u_{k-1} - u_k).
                let delta = up - u;
                c.a * (self.dev + delta) + c.b * delta
            }
        };
        let y = u + dev;
        check_result(&[y, dev])?;
        self.y = y;
        self.dev = dev;
        self.u_prev = Some(u);
        Ok(y)
    }

    /// [`update`](Self::update) at the fixed sample period of
    /// [`with_sample_period`](Self::with_sample_period).
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] if the filter has no fixed period.
    pub fn step(&mut self, u: f32) -> Result<f32, EstimatorError> {
        self.update(u, self.core.cached.period_s)
    }

    /// No measurement this sample: the output is held (zero innovation: the missing input is
    /// taken equal to the output). `dt_s` is checked for uniformity with the other filters.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidTimeStep`]; the state is then unchanged.
    pub fn predict(&mut self, dt_s: f32) -> Result<f32, EstimatorError> {
        check_dt(dt_s)?;
        if self.u_prev.is_some() {
            self.u_prev = Some(self.y);
            self.dev = 0.0;
        }
        Ok(self.y)
    }
}

/// Low-pass derivative `V(s) = s P(s) / (tau s + 1)` (figure 4.8), discretised by the bilinear
/// transform, which gives exactly the thesis' 4.29:
///
/// `V_k = a V_{k-1} + (1 - a) (P_k - P_{k-1}) / T`, `a = (2 tau - T) / (2 tau + T)` (4.30's
/// `alpha_2`).
///
/// - Units: position in m gives velocity in m/s; `tau`, `T` in s.
/// - Unit gain to a ramp's slope in steady state (exactly, for any `T`).
/// - The first update after [`new`](Self::new) only stores the position and returns the
///   initial velocity 0 (or the value given to [`reset`](Self::reset)).
/// - Large `dt`: `T` in the pole is clamped to `2 tau` (`a = 0`), so after a gap longer than
///   twice the time constant the velocity is the plain difference quotient across the gap.
///
/// # Example
/// ```
/// use quad_estimators::LowPassDerivative;
/// let mut d = LowPassDerivative::with_sample_period(0.3, 1.0 / 30.0).unwrap();
/// let mut v = 0.0;
/// for k in 0..200 {
///     v = d.step(1.0 + 0.7 * k as f32 / 30.0).unwrap();
/// }
/// approx::assert_relative_eq!(v, 0.7, max_relative = 1e-4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPassDerivative {
    core: FirstOrderCore,
    v: f32,
    p_prev: Option<f32>,
}

first_order_constructors!(LowPassDerivative, from_alpha);

impl LowPassDerivative {
    fn with_core(core: FirstOrderCore) -> Self {
        Self {
            core,
            v: 0.0,
            p_prev: None,
        }
    }

    /// The current velocity estimate (units of the position per second).
    pub fn output(&self) -> f32 {
        self.v
    }

    /// Sets the last position to `position` and the velocity to `velocity`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite value; nothing changes.
    pub fn reset(&mut self, position: f32, velocity: f32) -> Result<(), EstimatorError> {
        check_meas(position)?;
        check_meas(velocity)?;
        self.p_prev = Some(position);
        self.v = velocity;
        Ok(())
    }

    /// Forgets the state (velocity 0, no previous position).
    pub fn clear(&mut self) {
        self.v = 0.0;
        self.p_prev = None;
    }

    /// Filters position `p` taken `dt_s` seconds after the previous one; returns the velocity.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`]; the state is then unchanged.
    pub fn update(&mut self, p: f32, dt_s: f32) -> Result<f32, EstimatorError> {
        check_meas(p)?;
        check_dt(dt_s)?;
        let v = match self.p_prev {
            None => self.v,
            Some(pp) => {
                let c = self.core.coeffs(dt_s);
                c.a * self.v + 2.0 * c.b * ((p - pp) / dt_s)
            }
        };
        check_result(&[v])?;
        self.v = v;
        self.p_prev = Some(p);
        Ok(v)
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] if the filter has no fixed period.
    pub fn step(&mut self, p: f32) -> Result<f32, EstimatorError> {
        self.update(p, self.core.cached.period_s)
    }

    /// No measurement this sample: the velocity is held and the stored position is advanced
    /// by `velocity * dt_s` (zero innovation), so the next difference quotient spans only the
    /// next step.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidTimeStep`], [`EstimatorError::NonFiniteResult`].
    pub fn predict(&mut self, dt_s: f32) -> Result<f32, EstimatorError> {
        check_dt(dt_s)?;
        if let Some(pp) = self.p_prev {
            let p = pp + self.v * dt_s;
            check_result(&[p])?;
            self.p_prev = Some(p);
        }
        Ok(self.v)
    }
}

/// The thesis' global low-pass estimator on one camera axis: [`LowPass`] on the position
/// (4.27) and [`LowPassDerivative`] for the velocity (4.29), each with its own time constant.
///
/// # Example
/// ```
/// use quad_estimators::LowPassPositionFilter;
/// let mut f = LowPassPositionFilter::new(0.1, 0.3).unwrap();
/// let mut est = f.update(2.0, 1.0 / 30.0).unwrap();
/// for k in 1..300 {
///     est = f.update(2.0 + 0.2 * k as f32 / 30.0, 1.0 / 30.0).unwrap();
/// }
/// approx::assert_relative_eq!(est.velocity_m_s, 0.2, max_relative = 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPassPositionFilter {
    /// The position low-pass (4.27).
    pub position: LowPass,
    /// The velocity low-pass derivative (4.29).
    pub velocity: LowPassDerivative,
}

impl LowPassPositionFilter {
    /// Position time constant `position_time_constant_s` (tau_1), velocity time constant
    /// `velocity_time_constant_s` (tau_2), both > 0 s.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the bad time constant.
    pub fn new(
        position_time_constant_s: f32,
        velocity_time_constant_s: f32,
    ) -> Result<Self, EstimatorError> {
        check_positive(position_time_constant_s, "position_time_constant_s")?;
        check_positive(velocity_time_constant_s, "velocity_time_constant_s")?;
        Ok(Self {
            position: LowPass::new(position_time_constant_s)?,
            velocity: LowPassDerivative::new(velocity_time_constant_s)?,
        })
    }

    /// As [`new`](Self::new) with coefficients precomputed for `sample_period_s`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`].
    pub fn with_sample_period(
        position_time_constant_s: f32,
        velocity_time_constant_s: f32,
        sample_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        check_positive(position_time_constant_s, "position_time_constant_s")?;
        check_positive(velocity_time_constant_s, "velocity_time_constant_s")?;
        Ok(Self {
            position: LowPass::with_sample_period(position_time_constant_s, sample_period_s)?,
            velocity: LowPassDerivative::with_sample_period(
                velocity_time_constant_s,
                sample_period_s,
            )?,
        })
    }

    /// The current estimate.
    pub fn estimate(&self) -> PositionVelocity {
        PositionVelocity {
            position_m: self.position.output(),
            velocity_m_s: self.velocity.output(),
        }
    }

    /// Sets the estimate.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite value; nothing changes.
    pub fn reset(&mut self, estimate: PositionVelocity) -> Result<(), EstimatorError> {
        check_meas(estimate.position_m)?;
        check_meas(estimate.velocity_m_s)?;
        self.position.reset(estimate.position_m)?;
        self.velocity
            .reset(estimate.position_m, estimate.velocity_m_s)?;
        Ok(())
    }

    /// Forgets the state, as [`new`](Self::new) left it (the time constants and any fixed
    /// sample period are kept): the next update starts at its fix, with no velocity.
    /// [`reset`](Self::reset) instead holds a given estimate, against which the next fix is
    /// differenced.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::LowPassPositionFilter;
    /// let fresh = LowPassPositionFilter::new(0.05, 0.1).unwrap();
    /// let mut f = fresh;
    /// f.update(2.0, 0.04).unwrap();
    /// f.update(2.1, 0.04).unwrap();
    /// f.clear();
    /// assert_eq!(f, fresh);
    /// ```
    pub fn clear(&mut self) {
        self.position.clear();
        self.velocity.clear();
    }

    /// Filters camera position `position_m` taken `dt_s` after the previous one.
    ///
    /// # Errors
    /// [`EstimatorError::MeasurementOutOfRange`] for a fix beyond
    /// [`MAX_POSITION_FIX_M`](crate::MAX_POSITION_FIX_M); otherwise as [`LowPass::update`];
    /// nothing changes on error.
    pub fn update(
        &mut self,
        position_m: f32,
        dt_s: f32,
    ) -> Result<PositionVelocity, EstimatorError> {
        check_position_fix(position_m)?;
        let mut next = *self;
        next.position.update(position_m, dt_s)?;
        next.velocity.update(position_m, dt_s)?;
        *self = next;
        Ok(self.estimate())
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] without a fixed period.
    pub fn step(&mut self, position_m: f32) -> Result<PositionVelocity, EstimatorError> {
        check_position_fix(position_m)?;
        let mut next = *self;
        next.position.step(position_m)?;
        next.velocity.step(position_m)?;
        *self = next;
        Ok(self.estimate())
    }

    /// No camera fix this sample: velocity held, position held (see [`LowPass::predict`] and
    /// [`LowPassDerivative::predict`]).
    ///
    /// # Errors
    /// [`EstimatorError::InvalidTimeStep`], [`EstimatorError::NonFiniteResult`].
    pub fn predict(&mut self, dt_s: f32) -> Result<PositionVelocity, EstimatorError> {
        let mut next = *self;
        next.position.predict(dt_s)?;
        next.velocity.predict(dt_s)?;
        *self = next;
        Ok(self.estimate())
    }
}
