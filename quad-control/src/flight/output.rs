//! The output stage: motor shaft speeds to motor-board commands through the motor map.

use quad_dynamics::MotorMap;

use super::io::{FlightError, PWM_FULL_SCALE};
use crate::util::clamp_f;

/// The motor map as `counts = command_min + (speed - speed_at_min) * counts_per_rad_s` within
/// `command_min..=command_max` (inside `0..=PWM_FULL_SCALE`, validated), derived once from
/// [`MotorMap`] (whose checked functions validate on every call).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct MotorOutput {
    command_min: f32,
    command_max: f32,
    speed_at_min_rad_s: f32,
    counts_per_rad_s: f32,
}

/// Motor commands in the three forms of [`super::FlightOutput`].
pub(super) struct Commands {
    pub(super) fraction: [f32; 4],
    pub(super) pwm: [u16; 4],
}

impl MotorOutput {
    /// The linear form of a validated map (command range within the PWM range).
    pub(super) fn new(m: &MotorMap<f32>) -> Result<Self, FlightError> {
        let bad = |_| FlightError::InvalidConfig { field: "motor_map" };
        let lo = m
            .motor_speed_rad_s_from_command(m.command_min)
            .map_err(bad)?;
        let hi = m
            .motor_speed_rad_s_from_command(m.command_max)
            .map_err(bad)?;
        Ok(Self {
            command_min: m.command_min,
            command_max: m.command_max,
            speed_at_min_rad_s: lo,
            counts_per_rad_s: (m.command_max - m.command_min) / (hi - lo),
        })
    }

    /// Commands for four motor speeds (rad/s, finite): 0 for a motor that is off (speed 0),
    /// else the map clamped to its command range; fractions of full scale, and 9-bit counts
    /// rounded to nearest (half up).
    #[inline]
    pub(super) fn commands(&self, speeds: [f32; 4]) -> Commands {
        let counts = speeds.map(|w| {
            if w > 0.0 {
                clamp_f(
                    self.command_min + (w - self.speed_at_min_rad_s) * self.counts_per_rad_s,
                    self.command_min,
                    self.command_max,
                )
            } else {
                0.0
            }
        });
        let full = f32::from(PWM_FULL_SCALE);
        // In 0..=511 by the clamp, so adding one half and truncating rounds to nearest (the
        // i32 conversion, a plain truncation, is exact for every value here).
        Commands {
            fraction: counts.map(|n| n / full),
            pwm: counts.map(|n| (n + 0.5) as i32 as u16),
        }
    }
}
