//! The configuration of a PID channel, its input, its limit state and its errors.

use core::fmt;

use crate::util::max_f;

/// Where the derivative term comes from.
///
/// The derivative term is always written so that a positive `kd` damps:
/// `D = kd * d(error)/dt`, with `d(error)/dt = -d(measurement)/dt` for a constant set point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum DerivativeMode {
    /// The thesis' choice (4.1, 4.2): `D = -kd * rate`, with `rate` a measured derivative of the
    /// measurement (the gyro for an angle, the regression vertical speed for the height). No kick
    /// on a set-point step, no numerical differentiation.
    #[default]
    MeasuredRate,
    /// `D = -kd * (m_k - m_{k-1}) / dt`: derivative on measurement (no kick on a set-point step).
    /// With [`PidConfig::wrap_error`] the difference is wrapped to (-pi, pi].
    OnMeasurement,
    /// `D = kd * (e_k - e_{k-1}) / dt`: derivative on the (wrapped, saturated) error. Kicks on a
    /// set-point step; use the low-pass or one of the other modes where that matters.
    OnError,
}

/// What the integrator does when the output is limited (by the PID's own output limits or by
/// the mixer, reported through [`Pid::report_achieved`](super::Pid::report_achieved)).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum AntiWindup {
    /// Only the integral clamp of the thesis (`Integral_Ang_Max`); the integrator winds up to it.
    None,
    /// Conditional integration: while the output is limited in one direction, the integrator is
    /// not allowed to grow in that direction (it may still shrink).
    #[default]
    Clamp,
    /// Conditional integration as in [`AntiWindup::Clamp`], and in addition the integrator
    /// bleeds toward the achievable output:
    /// `I += min(dt / tracking_time_s, 1) * (achieved - unlimited)`.
    BackCalculation {
        /// Tracking time constant in s (finite, > 0). A common choice is `sqrt(Ti * Td)`.
        tracking_time_s: f32,
    },
}

/// Gains and limits of one PID channel.
///
/// Units: `O` is the unit of the output (rotor speed rad/s for the thesis' local loops, m/s^2 for
/// the position loops), `E` the unit of the error (m, rad).
///
/// Control law (thesis 4.1/4.2, discrete as in the pseudo code of 4.1), per call with period
/// `dt`:
///
/// ```text
/// e  = sat(wrap(setpoint - measurement), +-error_limit)
/// I += ki * e * dt              (only while |e| <= integral_band; stopped / back-calculated
///                                when saturated; |I| <= integral_limit)
/// D  = -kd * rate | -kd * dm/dt | kd * de/dt    (optionally low-passed, time constant tau)
/// u  = sat(kp * e + I + D + feed_forward, [output_min, output_max])
/// ```
///
/// The integrator is kept in output units (`I = ki * integral of e`), so that gains can change
/// in flight without a jump and a hand-over can seed it; `integral_limit` is therefore in `O`
/// (the thesis clamps the integral of the error instead: `integral_limit = ki *
/// Integral_Ang_Max`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidConfig {
    /// Proportional gain, `O / E`, finite, >= 0.
    pub kp: f32,
    /// Integral gain, `O / (E s)`, finite, >= 0.
    pub ki: f32,
    /// Derivative gain, `O / (E / s)`, finite, >= 0 (positive damps, in every [`DerivativeMode`]).
    pub kd: f32,
    /// Source of the derivative term.
    pub derivative: DerivativeMode,
    /// Time constant in s of a first-order low-pass on the derivative term (backward Euler,
    /// stable for every dt); 0 switches it off. Finite, >= 0.
    pub derivative_lowpass_s: f32,
    /// Error saturation `|e| <= error_limit`, `E`, > 0 (`f32::INFINITY` for none).
    pub error_limit: f32,
    /// Integrator clamp `|I| <= integral_limit`, `O`, >= 0 (`f32::INFINITY` for none).
    pub integral_limit: f32,
    /// Integral separation: the integrator only integrates while `|e| <= integral_band`, `E`,
    /// positive (`f32::INFINITY`: always). With P acting on the error, integrating through a
    /// large set-point step winds up an overshoot and a slow tail (the PI zero at `-ki/kp`);
    /// near the set point the integrator still removes steady offsets.
    pub integral_band: f32,
    /// Lower output limit, `O` (may be `-f32::INFINITY`).
    pub output_min: f32,
    /// Upper output limit, `O` (may be `f32::INFINITY`), > `output_min`.
    pub output_max: f32,
    /// Anti-windup strategy.
    pub anti_windup: AntiWindup,
    /// Wrap the error (and the measurement difference) to (-pi, pi]: set for angles in rad.
    pub wrap_error: bool,
}

impl Default for PidConfig {
    /// A pure proportional channel with unit gain and no limits.
    fn default() -> Self {
        Self {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
            derivative: DerivativeMode::MeasuredRate,
            derivative_lowpass_s: 0.0,
            error_limit: f32::INFINITY,
            integral_limit: f32::INFINITY,
            integral_band: f32::INFINITY,
            output_min: -f32::INFINITY,
            output_max: f32::INFINITY,
            anti_windup: AntiWindup::Clamp,
            wrap_error: false,
        }
    }
}

impl PidConfig {
    /// Checks every field against the ranges documented on it.
    ///
    /// # Errors
    /// [`PidError::InvalidConfig`] naming the first offending field.
    #[inline(never)]
    #[cold]
    pub fn validate(&self) -> Result<(), PidError> {
        let bad = |field: &'static str| Err(PidError::InvalidConfig { field });
        let gain_ok = |g: f32| g.is_finite() && g >= 0.0;
        if !gain_ok(self.kp) {
            return bad("kp");
        }
        if !gain_ok(self.ki) {
            return bad("ki");
        }
        if !gain_ok(self.kd) {
            return bad("kd");
        }
        if !gain_ok(self.derivative_lowpass_s) {
            return bad("derivative_lowpass_s");
        }
        if self.error_limit.is_nan() || self.error_limit <= 0.0 {
            return bad("error_limit");
        }
        if self.integral_limit.is_nan() || self.integral_limit < 0.0 {
            return bad("integral_limit");
        }
        if self.integral_band.is_nan() || self.integral_band <= 0.0 {
            return bad("integral_band");
        }
        if self.output_min.is_nan() || self.output_min == f32::INFINITY {
            return bad("output_min");
        }
        if self.output_max.is_nan() || self.output_max <= self.output_min {
            return bad("output_max");
        }
        if let AntiWindup::BackCalculation { tracking_time_s } = self.anti_windup
            && !(tracking_time_s.is_finite() && tracking_time_s > 0.0)
        {
            return bad("anti_windup.tracking_time_s");
        }
        Ok(())
    }
}

/// One sample for [`Pid::update`](super::Pid::update).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidInput {
    /// Set point, `E` (rad for angles, m for heights and positions).
    pub setpoint: f32,
    /// Measurement (estimate) of the controlled quantity, `E`.
    pub measurement: f32,
    /// Measured time derivative of the measurement, `E / s` (gyro rate, vertical speed). Used by
    /// [`DerivativeMode::MeasuredRate`] only; must still be finite (pass 0 when unused).
    pub rate: f32,
    /// Feed-forward added to the output before the output limits, `O` (hover speed for the
    /// height channel).
    pub feed_forward: f32,
    /// Time since the previous call in s, finite, > 0.
    pub dt_s: f32,
}

/// Which way an output is limited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Limit {
    /// Not limited: the demanded value was achieved.
    #[default]
    Free,
    /// Limited from above: less than the demand was achieved.
    Upper,
    /// Limited from below: more than the demand was achieved.
    Lower,
}

impl Limit {
    /// The limit direction of an achieved value against its demand, with a relative tolerance
    /// of 1e-5 (f32 rounding of the mixer's round trip is about 1e-7 relative).
    ///
    /// # Example
    /// ```
    /// use quad_control::Limit;
    /// assert_eq!(Limit::of(2.0, 1.5), Limit::Upper);
    /// assert_eq!(Limit::of(-2.0, -1.5), Limit::Lower);
    /// assert_eq!(Limit::of(1.0, 1.0 + 1e-7), Limit::Free);
    /// # approx::assert_relative_eq!(1.0_f32, 1.0);
    /// ```
    #[must_use]
    #[inline]
    pub fn of(demanded: f32, achieved: f32) -> Self {
        let tol = 1e-5 * max_f(max_f(demanded.abs(), achieved.abs()), 1.0);
        if achieved < demanded - tol {
            Limit::Upper
        } else if achieved > demanded + tol {
            Limit::Lower
        } else {
            Limit::Free
        }
    }
}

/// Error of the PID module.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PidError {
    /// A configuration field is out of its documented range.
    InvalidConfig {
        /// The field's name.
        field: &'static str,
    },
    /// An input value is NaN or infinite; nothing was changed.
    NonFiniteInput,
    /// `dt_s` is not finite and positive; nothing was changed.
    InvalidDt,
}

impl fmt::Display for PidError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PidError::InvalidConfig { field } => write!(f, "invalid PID configuration: `{field}`"),
            PidError::NonFiniteInput => f.write_str("PID input is NaN or infinite"),
            PidError::InvalidDt => f.write_str("PID dt must be finite and positive"),
        }
    }
}

impl core::error::Error for PidError {}
