//! One PID channel: the thesis' design (4.1, 4.2, Appendix C `PICon`) plus what a flight
//! controller needs on top (per-call dt, derivative choice and filter, feed-forward, asymmetric
//! limits, saturation-aware anti-windup, bumpless hand-over).

mod config;
mod law;

pub use config::{AntiWindup, DerivativeMode, Limit, PidConfig, PidError, PidInput};

use crate::util::{bounded, clamp_ordered};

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
    /// The configuration is the common one (see `Pid::is_common`).
    common: bool,
}

impl Pid {
    /// Derivative on the measured rate, no derivative low-pass, clamping anti-windup: what the
    /// flight controller's channels use, and what [`Pid::law`] is specialised for.
    fn is_common(c: &PidConfig) -> bool {
        c.derivative == DerivativeMode::MeasuredRate
            && c.derivative_lowpass_s == 0.0
            && c.anti_windup == AntiWindup::Clamp
    }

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
            common: Self::is_common(&config),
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
        self.common = Self::is_common(&config);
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
        let d = fresh.raw_derivative(c.derivative, input, e, bounded);
        let (p, ff) = (bounded(c.kp * e), bounded(input.feed_forward));
        let integral = clamp_sym(bounded(bounded(output) - p - d - ff), c.integral_limit);
        let unlimited = p + integral + d + ff;
        self.integral = integral;
        self.derivative = d;
        self.previous = Self::history(c.derivative, input, e);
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
