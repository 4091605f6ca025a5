//! The control law of [`Pid`]: the error, derivative and integrator terms, anti-windup, and
//! the specialisation of the law by [`Terms`].

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::wrap_angle;

use super::{AntiWindup, DerivativeMode, Limit, Pid, PidError, PidInput, clamp_sym};
use crate::util::{BIG, all_finite, bounded, clamp_f, min_f};

/// How [`Pid::law`] treats its terms, and what it knows of the configuration. A type per
/// choice specialises the law for each: the common case (the flight controller's: derivative
/// on the measured rate, no derivative low-pass, clamping anti-windup; plain terms) without a
/// test per option or per term. A run-time flag keeps one copy of the law for every case.
trait Terms: Copy {
    /// Every term bounded to `f32::MAX / 8`.
    fn is_bounded(self) -> bool;
    /// The configuration is a common one (`Pid::is_common`).
    fn is_common(self) -> bool {
        false
    }
    #[inline]
    fn apply(self, x: f32) -> f32 {
        if self.is_bounded() { bounded(x) } else { x }
    }
}

/// Plain terms, a common configuration.
#[derive(Clone, Copy)]
#[cfg_attr(
    target_abi = "eabi",
    allow(dead_code, reason = "the soft-float ABI flies `Flag`")
)]
struct Common;

/// Plain terms, any configuration.
#[derive(Clone, Copy)]
#[cfg_attr(
    target_abi = "eabi",
    allow(dead_code, reason = "the soft-float ABI flies `Flag`")
)]
struct Plain;

/// Bounded terms, any configuration.
#[derive(Clone, Copy)]
#[cfg_attr(
    target_abi = "eabi",
    allow(dead_code, reason = "the soft-float ABI flies `Flag`")
)]
struct Bounded;

/// Bounded or not at run time, any configuration.
#[derive(Clone, Copy)]
#[cfg_attr(
    not(target_abi = "eabi"),
    allow(dead_code, reason = "only the soft-float ABI flies `Flag`")
)]
struct Flag(bool);

impl Terms for Common {
    fn is_bounded(self) -> bool {
        false
    }
    fn is_common(self) -> bool {
        true
    }
}

impl Terms for Plain {
    fn is_bounded(self) -> bool {
        false
    }
}

impl Terms for Bounded {
    fn is_bounded(self) -> bool {
        true
    }
}

impl Terms for Flag {
    fn is_bounded(self) -> bool {
        self.0
    }
}

impl Pid {
    /// The error term as the update computes it: bounded by `b` (the difference of two finite
    /// values may be infinite, which the wrap would make NaN; [`Pid::law`] unbounded has
    /// checked that it is within the bound), wrapped (if configured) and saturated.
    pub(super) fn error(&self, input: &PidInput, b: impl Fn(f32) -> f32) -> f32 {
        let mut e = b(input.setpoint - input.measurement);
        if self.config.wrap_error {
            e = wrap_angle(e);
        }
        clamp_sym(e, self.config.error_limit)
    }

    /// The raw (unfiltered) derivative term for this input, 0 where history is missing; `b`
    /// bounds a term (see [`Pid::law`]).
    pub(super) fn raw_derivative(
        &self,
        mode: DerivativeMode,
        input: &PidInput,
        e: f32,
        b: impl Fn(f32) -> f32,
    ) -> f32 {
        let c = &self.config;
        match mode {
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

    /// The value the derivative (in `mode`) of the next call differences against.
    pub(super) fn history(mode: DerivativeMode, input: &PidInput, e: f32) -> f32 {
        match mode {
            DerivativeMode::OnError => e,
            _ => input.measurement,
        }
    }

    pub(super) fn check(input: &PidInput) -> Result<(), PidError> {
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
        #[cfg(not(target_abi = "eabi"))]
        let (first, bounded) = if self.common {
            (self.law(input, Common), Bounded)
        } else {
            (self.law(input, Plain), Bounded)
        };
        // On the soft-float ABI (the AR.Drones' armel targets; the AR.Drone 1 has no FPU, and
        // code size is what its firmware is short of) one copy of the law, with a run-time
        // flag, serves every case.
        #[cfg(target_abi = "eabi")]
        let (first, bounded) = (self.law(input, Flag(false)), Flag(true));
        match first {
            Some(output) => output,
            None => self.law(input, bounded).unwrap_or(0.0),
        }
    }

    /// The control law (see [`PidConfig`]): stores the new state and returns the output, or,
    /// unbounded, returns `None` and stores nothing if the error is beyond `f32::MAX / 8` or a
    /// term overflowed. Bounded, every term is bounded to `f32::MAX / 8` so that sums of
    /// them stay finite, and it always stores.
    #[inline(never)]
    fn law(&mut self, input: &PidInput, terms: impl Terms) -> Option<f32> {
        let bound = terms.is_bounded();
        let b = |x: f32| terms.apply(x);
        // The inputs are finite, so the difference is finite or infinite, never NaN.
        if !bound && (input.setpoint - input.measurement).abs() > BIG {
            return None;
        }
        let c = &self.config;
        let dt = input.dt_s;
        let e = self.error(input, b);
        let p = b(c.kp * e);
        let ff = b(input.feed_forward);
        // What the common configuration fixes is known here, not looked up.
        let mode = if terms.is_common() {
            DerivativeMode::MeasuredRate
        } else {
            c.derivative
        };
        let raw_d = self.raw_derivative(mode, input, e, b);
        let d = if !terms.is_common() && self.initialized && c.derivative_lowpass_s > 0.0 {
            self.derivative + dt / (c.derivative_lowpass_s + dt) * (raw_d - self.derivative)
        } else {
            raw_d
        };

        // Integrator: candidate step, then anti-windup.
        let e_int = if e.abs() <= c.integral_band { e } else { 0.0 };
        let mut integral = b(self.integral + b(c.ki * e_int * dt));
        let anti_windup = if terms.is_common() {
            AntiWindup::Clamp
        } else {
            c.anti_windup
        };
        let conditional = match anti_windup {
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
        self.previous = Self::history(mode, input, e);
        self.integral = integral;
        self.derivative = d;
        self.unlimited = unlimited;
        self.achieved = output;
        self.initialized = true;
        Some(output)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::PidConfig;

    proptest! {
        /// The law specialised for the common configuration, the general one and the one-copy
        /// form with its run-time flag agree bit for bit, state and output, over a run of
        /// samples (what each is chosen for is speed or size, never a different result).
        #[test]
        fn every_form_of_the_law_agrees(
            kp in 0.0f32..2000.0, ki in 0.0f32..2000.0, kd in 0.0f32..1000.0,
            error_limit in 0.01f32..10.0, band in 0.01f32..10.0, integral_limit in 0.0f32..1000.0,
            output_min in -2000.0f32..0.0, span in 1.0f32..4000.0, wrap_error: bool,
            samples in prop::collection::vec(
                (-4.0f32..4.0, -4.0f32..4.0, -20.0f32..20.0, -100.0f32..100.0, 0.001f32..0.02,
                 -3000.0f32..3000.0),
                1..40,
            ),
        ) {
            let config = PidConfig {
                kp, ki, kd, error_limit, integral_band: band, integral_limit,
                output_min, output_max: output_min + span, wrap_error,
                ..PidConfig::default()
            };
            let mut common = Pid::new(config).unwrap();
            prop_assert!(common.common);
            let (mut plain, mut flag) = (common, common);
            for (setpoint, measurement, rate, feed_forward, dt_s, achieved) in samples {
                let input = PidInput { setpoint, measurement, rate, feed_forward, dt_s };
                let a = common.law(&input, Common);
                prop_assert_eq!(a.map(f32::to_bits), plain.law(&input, Plain).map(f32::to_bits));
                prop_assert_eq!(a.map(f32::to_bits), flag.law(&input, Flag(false)).map(f32::to_bits));
                prop_assert_eq!(common, plain);
                prop_assert_eq!(common, flag);
                // The mixer's report, so that the anti-windup's limit paths are taken too.
                for pid in [&mut common, &mut plain, &mut flag] {
                    pid.report_achieved(achieved);
                }
            }
        }
    }
}
