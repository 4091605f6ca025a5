//! One PID channel: the thesis' design (4.1, 4.2, Appendix C `PICon`) plus what a flight
//! controller needs on top (per-call dt, derivative choice and filter, feed-forward, asymmetric
//! limits, saturation-aware anti-windup, bumpless hand-over).

use core::fmt;

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::wrap_angle;

use crate::util::{BIG, all_finite, bounded, clamp_f, clamp_ordered, max_f, min_f};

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
/// the mixer, reported through [`Pid::report_achieved`]).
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

/// One sample for [`Pid::update`].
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

/// A PID channel: its configuration and state.
///
/// Non-finite rule: an input with a NaN or infinite field, or a `dt_s` that is not finite and
/// positive, returns an error and leaves the state exactly as it was (so the caller can keep
/// its last output). No input makes the state non-finite: the integrator is clamped and every
/// term is computed from finite values.
///
/// # Example
/// Roll channel of the thesis (4.2): angle error in rad, gyro rate as derivative input.
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{Pid, PidConfig, PidInput};
/// let mut pid = Pid::new(PidConfig { kp: 200.0, ki: 10.0, kd: 20.0, wrap_error: true,
///                                    ..PidConfig::default() }).unwrap();
/// let u = pid.update(&PidInput { setpoint: 0.1, measurement: 0.0, rate: 0.5,
///                                feed_forward: 0.0, dt_s: 0.005 }).unwrap();
/// // P = 200 * 0.1, I = 10 * 0.1 * 0.005, D = -20 * 0.5
/// assert_relative_eq!(u, 20.0 + 0.005 - 10.0, epsilon = 1e-4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    config: PidConfig,
    integral: f32,
    /// The previous measurement ([`DerivativeMode::OnMeasurement`]) or error
    /// ([`DerivativeMode::OnError`]).
    previous: f32,
    derivative: f32,
    /// Output before the output limits, of the last update.
    unlimited: f32,
    /// Output actually achieved (after own limits and the mixer's report), of the last update.
    achieved: f32,
    initialized: bool,
}

impl Pid {
    /// A channel at rest (integrator zero, no history).
    ///
    /// # Errors
    /// [`PidError::InvalidConfig`] if `config` fails [`PidConfig::validate`].
    pub fn new(config: PidConfig) -> Result<Self, PidError> {
        config.validate()?;
        Ok(Self {
            config,
            integral: 0.0,
            previous: 0.0,
            derivative: 0.0,
            unlimited: 0.0,
            achieved: 0.0,
            initialized: false,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &PidConfig {
        &self.config
    }

    /// Replaces gains and limits in flight. The integrator (kept in output units) is kept, then
    /// clamped to the new `integral_limit`, so the output does not jump when only `ki` changes.
    ///
    /// # Errors
    /// [`PidError::InvalidConfig`]; the old configuration stays.
    pub fn set_config(&mut self, config: PidConfig) -> Result<(), PidError> {
        config.validate()?;
        if config.derivative != self.config.derivative {
            // The stored history means something else in the new mode.
            self.initialized = false;
        }
        self.config = config;
        self.integral = clamp_sym(self.integral, config.integral_limit);
        Ok(())
    }

    /// Back to rest: integrator, derivative filter and history cleared.
    pub fn reset(&mut self) {
        // Field by field: the configuration is not copied.
        self.integral = 0.0;
        self.previous = 0.0;
        self.derivative = 0.0;
        self.unlimited = 0.0;
        self.achieved = 0.0;
        self.initialized = false;
    }

    /// The integrator, in output units.
    #[must_use]
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// The output returned by the last [`Pid::update`] (0 before the first).
    #[must_use]
    pub fn output(&self) -> f32 {
        clamp_ordered(
            self.unlimited,
            self.config.output_min,
            self.config.output_max,
        )
    }

    /// How the last output was limited (own limits, or the mixer's report).
    #[must_use]
    pub fn limit(&self) -> Limit {
        Limit::of(self.unlimited, self.achieved)
    }

    /// The error term as the update computes it: bounded by `b` (the difference of two finite
    /// values may be infinite, which the wrap would make NaN; [`Pid::law`] unbounded has
    /// checked that it is within the bound), wrapped (if configured) and saturated.
    fn error(&self, input: &PidInput, b: impl Fn(f32) -> f32) -> f32 {
        let mut e = b(input.setpoint - input.measurement);
        if self.config.wrap_error {
            e = wrap_angle(e);
        }
        clamp_sym(e, self.config.error_limit)
    }

    /// The raw (unfiltered) derivative term for this input, 0 where history is missing; `b`
    /// bounds a term (see [`Pid::law`]).
    fn raw_derivative(&self, input: &PidInput, e: f32, b: impl Fn(f32) -> f32) -> f32 {
        let c = &self.config;
        match c.derivative {
            DerivativeMode::MeasuredRate => b(-c.kd * input.rate),
            DerivativeMode::OnMeasurement if self.initialized => {
                // Differences of finite values are finite or +-inf: bound before wrapping.
                let mut dm = bounded(input.measurement - self.previous);
                if c.wrap_error {
                    dm = wrap_angle(dm);
                }
                b(-c.kd * dm / input.dt_s)
            }
            DerivativeMode::OnError if self.initialized => {
                b(c.kd * bounded(e - self.previous) / input.dt_s)
            }
            _ => 0.0,
        }
    }

    /// The value the derivative of the next call differences against.
    fn history(&self, input: &PidInput, e: f32) -> f32 {
        match self.config.derivative {
            DerivativeMode::OnError => e,
            _ => input.measurement,
        }
    }

    fn check(input: &PidInput) -> Result<(), PidError> {
        if !(input.dt_s.is_finite() && input.dt_s > 0.0) {
            return Err(PidError::InvalidDt);
        }
        if !all_finite(&[
            input.setpoint,
            input.measurement,
            input.rate,
            input.feed_forward,
        ]) {
            return Err(PidError::NonFiniteInput);
        }
        Ok(())
    }

    /// One control period: returns the output within `[output_min, output_max]`.
    ///
    /// Anti-windup uses the limit of the previous output (own limits, or what the mixer
    /// reported through [`Pid::report_achieved`]) and the own output limit of this call.
    ///
    /// # Errors
    /// [`PidError::InvalidDt`] or [`PidError::NonFiniteInput`]; the state is unchanged.
    pub fn update(&mut self, input: &PidInput) -> Result<f32, PidError> {
        Self::check(input)?;
        Ok(self.update_checked(input))
    }

    /// [`Pid::update`] for an input the caller has already checked (finite values, finite
    /// positive dt): the controllers check all their PIDs' inputs at once.
    #[inline]
    pub(crate) fn update_checked(&mut self, input: &PidInput) -> f32 {
        // The law in plain f32; only if the error is beyond f32::MAX / 8 or a term overflowed
        // (kp * 1e38, a tiny dt, ...) is it computed again with every term bounded to
        // f32::MAX / 8, so that no finite input can make the state non-finite.
        match self.law(input, false) {
            Some(output) => output,
            None => self.law(input, true).unwrap_or(0.0),
        }
    }

    /// The control law (see [`PidConfig`]): stores the new state and returns the output, or,
    /// unbounded, returns `None` and stores nothing if the error is beyond `f32::MAX / 8` or a
    /// term overflowed. With `bound`, every term is bounded to `f32::MAX / 8` so that sums of
    /// them stay finite, and it always stores. One function for both (a run-time flag, not a
    /// const parameter): the AR.Drone 1's firmware has room for one copy of the law, not two.
    #[inline(never)]
    fn law(&mut self, input: &PidInput, bound: bool) -> Option<f32> {
        let b = |x: f32| if bound { bounded(x) } else { x };
        // The inputs are finite, so the difference is finite or infinite, never NaN.
        if !bound && (input.setpoint - input.measurement).abs() > BIG {
            return None;
        }
        let c = &self.config;
        let dt = input.dt_s;
        let e = self.error(input, b);
        let p = b(c.kp * e);
        let ff = b(input.feed_forward);
        let raw_d = self.raw_derivative(input, e, b);
        let d = if self.initialized && c.derivative_lowpass_s > 0.0 {
            self.derivative + dt / (c.derivative_lowpass_s + dt) * (raw_d - self.derivative)
        } else {
            raw_d
        };

        // Integrator: candidate step, then anti-windup.
        let e_int = if e.abs() <= c.integral_band { e } else { 0.0 };
        let mut integral = b(self.integral + b(c.ki * e_int * dt));
        let conditional = match c.anti_windup {
            AntiWindup::None => false,
            AntiWindup::Clamp => true,
            AntiWindup::BackCalculation { tracking_time_s } => {
                if self.initialized {
                    let excess = b(self.achieved - self.unlimited);
                    // At most the whole excess per step (dt > tracking time would overshoot).
                    let k = min_f(dt / tracking_time_s, 1.0);
                    integral = b(integral + k * excess);
                }
                true
            }
        };
        if conditional && integral != self.integral {
            let previous_limit = if self.initialized {
                self.limit()
            } else {
                Limit::Free
            };
            let base = p + d + ff;
            let blocked_up = integral > self.integral
                && (previous_limit == Limit::Upper || base + integral > c.output_max);
            let blocked_down = integral < self.integral
                && (previous_limit == Limit::Lower || base + integral < c.output_min);
            if blocked_up || blocked_down {
                integral = self.integral;
            }
        }
        let integral = clamp_sym(integral, c.integral_limit);
        // The sum of the integral, the derivative and the other terms: finite only if every
        // one of them is, so this one test covers every value stored.
        let unlimited = p + integral + d + ff;
        if !bound && !unlimited.is_finite() {
            return None;
        }
        let output = clamp_f(unlimited, c.output_min, c.output_max);
        self.previous = self.history(input, e);
        self.integral = integral;
        self.derivative = d;
        self.unlimited = unlimited;
        self.achieved = output;
        self.initialized = true;
        Some(output)
    }

    /// The mixer's report: the value of this channel that was actually produced, in output units.
    /// If it differs from the last output, the channel counts as limited in that direction for
    /// the next update's anti-windup. Non-finite values are ignored.
    pub fn report_achieved(&mut self, achieved: f32) {
        if achieved.is_finite() {
            self.report_achieved_finite(achieved);
        }
    }

    /// [`Pid::report_achieved`] for a value the caller knows to be finite (the local
    /// controller's mixer outputs).
    pub(crate) fn report_achieved_finite(&mut self, achieved: f32) {
        // Replaces the PID's own (output-limited) value: the mixer's achieved value is what the
        // plant got, so the next update's anti-windup compares the demand with it.
        self.achieved = achieved;
    }

    /// Bumpless hand-over: seeds the integrator (and the derivative history) so that an update
    /// with `input` right now returns `output` (up to the one integration step `ki * e * dt`),
    /// e.g. when switching from a take-off ramp or from another controller. `output` is first
    /// clamped to the output limits. If the needed integrator exceeds `integral_limit`, it is
    /// clamped and the output will jump by the excess.
    ///
    /// # Errors
    /// [`PidError::NonFiniteInput`] or [`PidError::InvalidDt`]; nothing changed.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::{Pid, PidConfig, PidInput};
    /// let mut pid = Pid::new(PidConfig { kp: 2.0, ki: 0.5, kd: 1.0, ..PidConfig::default() })
    ///     .unwrap();
    /// let input = PidInput { setpoint: 1.0, measurement: 0.2, rate: 0.1, feed_forward: 3.0,
    ///                        dt_s: 0.01 };
    /// pid.handover(7.0, &input).unwrap();
    /// let u = pid.update(&input).unwrap();
    /// assert_relative_eq!(u, 7.0 + 0.5 * 0.8 * 0.01, epsilon = 1e-5);
    /// ```
    pub fn handover(&mut self, output: f32, input: &PidInput) -> Result<(), PidError> {
        Self::check(input)?;
        if !output.is_finite() {
            return Err(PidError::NonFiniteInput);
        }
        let c = self.config;
        let output = clamp_ordered(output, c.output_min, c.output_max);
        let e = self.error(input, bounded);
        let mut fresh = *self;
        fresh.initialized = false;
        let d = fresh.raw_derivative(input, e, bounded);
        let (p, ff) = (bounded(c.kp * e), bounded(input.feed_forward));
        let integral = clamp_sym(bounded(bounded(output) - p - d - ff), c.integral_limit);
        let unlimited = p + integral + d + ff;
        self.integral = integral;
        self.derivative = d;
        self.previous = self.history(input, e);
        self.unlimited = unlimited;
        self.achieved = clamp_ordered(unlimited, c.output_min, c.output_max);
        self.initialized = true;
        Ok(())
    }
}

/// `x` clamped to `[-limit, limit]` (`limit >= 0`, may be infinite).
/// NaN stays NaN (so the fast path of `update` notices it).
fn clamp_sym(x: f32, limit: f32) -> f32 {
    // Plain compares (no assertion on the limits, which are validated); NaN fails both
    // compares and stays.
    let lo = -limit;
    let x = if lo > x { lo } else { x };
    if limit < x { limit } else { x }
}
