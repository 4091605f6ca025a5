//! The thesis' rotor-speed-domain ("RPM-domain") mixing (4.4), its exact inverse, and the
//! priority saturation shared with the physical allocation.

use core::f32::consts::FRAC_1_SQRT_2;
use core::fmt;

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use crate::pid::Limit;
use crate::util::{all_finite, clamp_f, clamp_ordered, dot4, map4, max_f, min_f, zip4};

/// Largest channel magnitude the mixers look at; larger demands are scaled down first (they are
/// far outside every motor range, so the result is the same, and no sum can overflow).
pub(crate) const DEMAND_BOUND: f32 = 1.0e30;

/// Roll signs per motor (front-left, front-right, rear-right, rear-left): the left motors (0, 3)
/// raise a positive roll torque (right side down, body x forward, y left, z up), eq. 2.18.
pub(crate) const ROLL_SIGN: [f32; 4] = [1.0, -1.0, -1.0, 1.0];
/// Pitch signs: the rear motors (2, 3) raise a positive (nose-down) pitch torque, eq. 2.18.
pub(crate) const PITCH_SIGN: [f32; 4] = [-1.0, -1.0, 1.0, 1.0];
/// Yaw signs: motors 0 and 2 spin clockwise seen from above, their drag reaction turns the body
/// counter-clockwise (positive yaw, z up), eq. 2.18.
pub(crate) const YAW_SIGN: [f32; 4] = [1.0, -1.0, 1.0, -1.0];
/// `(ROLL_SIGN[i], PITCH_SIGN[i], YAW_SIGN[i])` per motor, for [`map4`].
pub(crate) const SIGNS: [(f32, f32, f32); 4] = {
    let mut s = [(0.0, 0.0, 0.0); 4];
    let mut i = 0;
    while i < 4 {
        s[i] = (ROLL_SIGN[i], PITCH_SIGN[i], YAW_SIGN[i]);
        i += 1;
    }
    s
};

/// Four channel commands: thrust (throttle), roll, pitch, yaw.
///
/// In the rotor-speed domain of the thesis (4.1, 4.4) all four are rotor speeds in rad/s; for the
/// physical allocation they are thrust in N and torques in N m. Signs: body frame x forward, y
/// left, z up; positive roll is right side down, positive pitch nose down, positive yaw
/// counter-clockwise seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelCommand {
    /// Thrust channel (rad/s, or N).
    pub thrust: f32,
    /// Roll channel (rad/s, or N m about body x).
    pub roll: f32,
    /// Pitch channel (rad/s, or N m about body y).
    pub pitch: f32,
    /// Yaw channel (rad/s, or N m about body z).
    pub yaw: f32,
}

impl ChannelCommand {
    fn is_finite(&self) -> bool {
        all_finite(&[self.thrust, self.roll, self.pitch, self.yaw])
    }

    /// The same demand with every channel bounded to [`DEMAND_BOUND`]; roll and pitch are scaled
    /// together so that their direction is kept.
    pub(crate) fn bounded(&self) -> Self {
        let m = self.roll.abs().max(self.pitch.abs());
        let s = if m > DEMAND_BOUND {
            DEMAND_BOUND / m
        } else {
            1.0
        };
        Self {
            thrust: self.thrust.clamp(-DEMAND_BOUND, DEMAND_BOUND),
            roll: self.roll * s,
            pitch: self.pitch * s,
            yaw: self.yaw.clamp(-DEMAND_BOUND, DEMAND_BOUND),
        }
    }
}

/// How each channel was limited by the mixer (see [`Limit`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChannelLimits {
    /// Thrust channel.
    pub thrust: Limit,
    /// Roll channel.
    pub roll: Limit,
    /// Pitch channel.
    pub pitch: Limit,
    /// Yaw channel.
    pub yaw: Limit,
}

impl ChannelLimits {
    /// Compares achieved with demanded, channel by channel.
    #[must_use]
    #[inline]
    pub fn of(demanded: &ChannelCommand, achieved: &ChannelCommand) -> Self {
        Self {
            thrust: Limit::of(demanded.thrust, achieved.thrust),
            roll: Limit::of(demanded.roll, achieved.roll),
            pitch: Limit::of(demanded.pitch, achieved.pitch),
            yaw: Limit::of(demanded.yaw, achieved.yaw),
        }
    }

    /// `true` if any channel was limited.
    #[must_use]
    pub fn any(&self) -> bool {
        [self.thrust, self.roll, self.pitch, self.yaw]
            .iter()
            .any(|l| *l != Limit::Free)
    }
}

/// Per-motor limits in the mixer's domain (rotor speed rad/s for [`RpmMixer`], squared rotor
/// speed for the physical allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLimits {
    /// Lowest value per motor (the minimum spinning speed while flying), finite, >= 0.
    pub min: f32,
    /// Highest value per motor, finite, > `min`, at most 1e30.
    pub max: f32,
}

impl MotorLimits {
    /// Checks the documented ranges.
    ///
    /// # Errors
    /// [`MixError::InvalidLimits`].
    #[inline(never)]
    #[cold]
    pub fn validate(&self) -> Result<(), MixError> {
        let ok = self.min.is_finite()
            && self.max.is_finite()
            && self.min >= 0.0
            && self.max > self.min
            && self.max <= DEMAND_BOUND;
        if ok {
            Ok(())
        } else {
            Err(MixError::InvalidLimits)
        }
    }
}

/// Error of the mixers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MixError {
    /// A demanded channel is NaN or infinite.
    NonFiniteDemand,
    /// The motor limits are not finite, negative, or not increasing.
    InvalidLimits,
    /// The allocation geometry could not be used (see [`crate::PhysicalAllocator`]).
    InvalidGeometry,
}

impl fmt::Display for MixError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MixError::NonFiniteDemand => f.write_str("mixer demand is NaN or infinite"),
            MixError::InvalidLimits => {
                f.write_str("motor limits must be finite, min >= 0 and max > min")
            }
            MixError::InvalidGeometry => f.write_str("allocation geometry is not invertible"),
        }
    }
}

impl core::error::Error for MixError {}

/// Result of a mixing step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MixOutput {
    /// Per-motor values (front-left, front-right, rear-right, rear-left), each within the limits:
    /// rotor speeds in rad/s for [`RpmMixer`]; for the physical allocation also rotor speeds in
    /// rad/s (the square root of the allocated squared speeds).
    pub motors: [f32; 4],
    /// The channel values the motors actually produce (equal to the demand when feasible).
    pub achieved: ChannelCommand,
    /// Which channels were limited, and which way.
    pub limits: ChannelLimits,
}

/// Eq. 4.4 of the thesis: channel rotor speeds to motor rotor speeds, no limits.
///
/// ```text
/// u1 = ut + (ur - up)/sqrt2 + uy      (front-left,  clockwise)
/// u2 = ut + (-ur - up)/sqrt2 - uy     (front-right)
/// u3 = ut + (-ur + up)/sqrt2 + uy     (rear-right,  clockwise)
/// u4 = ut + (ur + up)/sqrt2 - uy      (rear-left)
/// ```
///
/// Units: rad/s in and out (any common unit works: the map is linear). Sign convention of
/// eq. 2.18 and of this family (body x forward, y left, z up; see [`ChannelCommand`]); thesis
/// motors 1..4 are our 0..3. Valid for all finite inputs.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{mix_rpm, ChannelCommand};
/// let m = mix_rpm(&ChannelCommand { thrust: 360.0, roll: 10.0, pitch: 0.0, yaw: 0.0 });
/// // Positive roll: left motors (0, 3) faster by 10/sqrt(2), right motors slower.
/// assert_relative_eq!(m[0], 360.0 + 10.0 / 2f32.sqrt(), epsilon = 1e-3);
/// assert_relative_eq!(m[1], 360.0 - 10.0 / 2f32.sqrt(), epsilon = 1e-3);
/// ```
#[must_use]
pub fn mix_rpm(c: &ChannelCommand) -> [f32; 4] {
    map4(SIGNS, |(r, p, y)| {
        c.thrust + FRAC_1_SQRT_2 * (r * c.roll + p * c.pitch) + y * c.yaw
    })
}

/// The exact inverse of eq. 4.4 (not eq. 4.3, which is off by a factor 2 in roll and pitch; see
/// `docs/errata.md`): motor rotor speeds to channel rotor speeds.
///
/// ```text
/// ut = (u1 + u2 + u3 + u4) / 4
/// ur = (u1 + u4 - u2 - u3) * sqrt2 / 4
/// up = (u3 + u4 - u1 - u2) * sqrt2 / 4
/// uy = (u1 + u3 - u2 - u4) / 4
/// ```
///
/// Units and signs as [`mix_rpm`]; valid for all finite inputs.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{mix_rpm, unmix_rpm, ChannelCommand};
/// let c = ChannelCommand { thrust: 350.0, roll: 12.0, pitch: -7.0, yaw: 3.0 };
/// let back = unmix_rpm(&mix_rpm(&c));
/// assert_relative_eq!(back.roll, 12.0, epsilon = 1e-3);
/// assert_relative_eq!(back.pitch, -7.0, epsilon = 1e-3);
/// ```
#[must_use]
#[inline]
pub fn unmix_rpm(m: &[f32; 4]) -> ChannelCommand {
    let dot = |s: &[f32; 4]| dot4(s, m);
    let k = core::f32::consts::SQRT_2 / 4.0;
    ChannelCommand {
        thrust: (m[0] + m[1] + m[2] + m[3]) / 4.0,
        roll: k * dot(&ROLL_SIGN),
        pitch: k * dot(&PITCH_SIGN),
        yaw: dot(&YAW_SIGN) / 4.0,
    }
}

/// The thesis' rotor-speed mixer (eq. 4.4) with motor limits and priority saturation.
///
/// Priority: roll and pitch first (scaled together, so the tilt direction is kept), then yaw
/// (scaled down to what fits), then thrust (shifted to what fits). Every output lies in
/// `[limits.min, limits.max]`; when the demand is feasible it is reproduced exactly (up to f32
/// rounding). The achieved channels are the exact inverse ([`unmix_rpm`]) of the outputs.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{ChannelCommand, Limit, MotorLimits, RpmMixer};
/// let mixer = RpmMixer::new(MotorLimits { min: 180.0, max: 500.0 }).unwrap();
/// // Far too much thrust: roll is kept, thrust is cut.
/// let out = mixer.mix(&ChannelCommand { thrust: 600.0, roll: 20.0, pitch: 0.0, yaw: 0.0 })
///     .unwrap();
/// assert_relative_eq!(out.achieved.roll, 20.0, epsilon = 1e-3);
/// assert!(out.motors.iter().all(|m| (180.0..=500.0).contains(m)));
/// assert_eq!(out.limits.thrust, Limit::Upper);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpmMixer {
    limits: MotorLimits,
}

impl RpmMixer {
    /// A mixer with validated limits (rotor speed rad/s).
    ///
    /// # Errors
    /// [`MixError::InvalidLimits`].
    pub fn new(limits: MotorLimits) -> Result<Self, MixError> {
        limits.validate()?;
        Ok(Self { limits })
    }

    /// The motor limits.
    #[must_use]
    pub fn limits(&self) -> MotorLimits {
        self.limits
    }

    /// Mixes one demand (rotor speeds rad/s).
    ///
    /// # Errors
    /// [`MixError::NonFiniteDemand`].
    pub fn mix(&self, demand: &ChannelCommand) -> Result<MixOutput, MixError> {
        if !demand.is_finite() {
            return Err(MixError::NonFiniteDemand);
        }
        Ok(self.mix_finite(demand))
    }

    /// [`RpmMixer::mix`] for a demand the caller knows to be finite (the local controller's
    /// PIDs return finite outputs by construction).
    #[inline]
    pub(crate) fn mix_finite(&self, demand: &ChannelCommand) -> MixOutput {
        self.mix_bounded(&demand.bounded(), demand)
    }

    /// The mixing of `demand`, given as `d`: `demand` itself if every channel is known to be
    /// within [`DEMAND_BOUND`] (the local controller's PIDs with bounded output limits), else
    /// `demand.bounded()`. The limits compare the achieved channels with `demand`.
    #[inline(always)]
    pub(crate) fn mix_bounded(&self, d: &ChannelCommand, demand: &ChannelCommand) -> MixOutput {
        let rp = map4(SIGNS, |(r, p, _)| {
            FRAC_1_SQRT_2 * (r * d.roll + p * d.pitch)
        });
        let yaw = map4(YAW_SIGN, |y| y * d.yaw);
        let motors = prioritize(d.thrust, &rp, &yaw, self.limits);
        let achieved = unmix_rpm(&motors);
        MixOutput {
            motors,
            achieved,
            limits: ChannelLimits::of(demand, &achieved),
        }
    }
}

/// Priority saturation on per-motor contributions: `motor_i = thrust + rp_i + yaw_i`, with the
/// roll/pitch and yaw contributions each summing to zero over the motors (torque-only), and a
/// thrust contribution equal on all motors. Every input finite with magnitude at most about
/// 1e36 (the callers bound theirs to 1e30), so that sums and spreads stay finite.
///
/// 1. roll/pitch: scaled by `s_rp <= 1` so that their spread fits the range `max - min`;
/// 2. yaw: the largest `s_y` in `[0, 1]` so that the spread of `rp + s_y yaw` still fits
///    (the spread is convex in `s_y`, so this is a minimum over motor pairs);
/// 3. thrust: clamped to the interval that keeps every motor within the limits;
/// 4. a final clamp removes f32 rounding beyond the limits.
#[inline(always)]
pub(crate) fn prioritize(
    thrust: f32,
    rp: &[f32; 4],
    yaw: &[f32; 4],
    limits: MotorLimits,
) -> [f32; 4] {
    let range = limits.max - limits.min;
    let spread = |v: &[f32; 4]| max4(v) - min4(v);

    // 1. Roll and pitch. Inputs are bounded by the callers (1e30), so the spread is finite;
    // one scale factor keeps the tilt direction.
    let mut rp_s = *rp;
    let rp_spread = spread(&rp_s);
    if rp_spread > range {
        let k = range / rp_spread;
        rp_s.iter_mut().for_each(|v| *v *= k);
    }

    // 2. Yaw. The common case: everything fits, no pair needs looking at.
    let full = map4(zip4(rp_s, *yaw), |(r, y)| r + y);
    let (full_min, full_max) = (min4(&full), max4(&full));
    let (a, a_min, a_max) = if full_max - full_min <= range {
        (full, full_min, full_max)
    } else {
        fit_yaw(&rp_s, yaw, range)
    };

    // 3. Thrust.
    let lo = limits.min - a_min;
    let hi = limits.max - a_max;
    let t = if lo <= hi {
        clamp_ordered(thrust, lo, hi)
    } else {
        0.5 * (lo + hi)
    };
    map4(a, |x| clamp_f(t + x, limits.min, limits.max))
}

/// Step 2 of [`prioritize`] when roll, pitch and yaw do not fit together: the motors with the
/// largest share of the yaw demand that fits beside the (already fitted) roll and pitch, and
/// their smallest and largest value. All values, `range` (the limits' `max - min`) among them,
/// are in the mixer's domain ([`MotorLimits`]: rad/s, or (rad/s)^2 for the physical
/// allocation). Out of line and cold: the common case is that everything fits, so the flying
/// step inlines only the test.
#[cold]
#[inline(never)]
fn fit_yaw(rp_s: &[f32; 4], yaw: &[f32; 4], range: f32) -> ([f32; 4], f32, f32) {
    // Yaw beyond twice the range is infeasible anyway (a torque-only contribution has
    // spread >= its largest magnitude); bounding it first keeps every difference finite.
    let bound = 2.0 * range;
    let m = yaw.iter().fold(0.0f32, |m, x| max_f(m, x.abs()));
    let s = if m > bound { bound / m } else { 1.0 };
    let yaw_b = map4(*yaw, |y| y * s);
    let mut s_yaw = 1.0f32;
    for (&yaw_i, &rp_i) in yaw_b.iter().zip(rp_s) {
        for (&yaw_j, &rp_j) in yaw_b.iter().zip(rp_s) {
            let slope = yaw_i - yaw_j;
            let base = rp_i - rp_j;
            if slope > 0.0 && base + slope > range {
                s_yaw = min_f(s_yaw, (range - base) / slope);
            }
        }
    }
    let s_yaw = clamp_f(s_yaw, 0.0, 1.0);
    let a = map4(zip4(*rp_s, yaw_b), |(r, y)| r + s_yaw * y);
    (a, min4(&a), max4(&a))
}

fn max4(v: &[f32; 4]) -> f32 {
    max_f(max_f(max_f(v[0], v[1]), v[2]), v[3])
}

fn min4(v: &[f32; 4]) -> f32 {
    min_f(min_f(min_f(v[0], v[1]), v[2]), v[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Eq. 4.3 exactly as printed in the thesis.
    fn thesis_eq_4_3(u: &[f32; 4]) -> ChannelCommand {
        let (u1, u2, u3, u4) = (u[0], u[1], u[2], u[3]);
        ChannelCommand {
            thrust: 0.25 * (u1 + u2 + u3 + u4),
            roll: 0.25 * (FRAC_1_SQRT_2 * (u1 + u4) - FRAC_1_SQRT_2 * (u2 + u3)),
            pitch: 0.25 * (FRAC_1_SQRT_2 * (u3 + u4) - FRAC_1_SQRT_2 * (u1 + u2)),
            yaw: 0.25 * (u1 + u3 - u2 - u4),
        }
    }

    #[test]
    fn eq_4_3_is_not_the_inverse_of_eq_4_4() {
        let c = ChannelCommand {
            thrust: 350.0,
            roll: 10.0,
            pitch: -6.0,
            yaw: 4.0,
        };
        let m = mix_rpm(&c);
        let printed = thesis_eq_4_3(&m);
        // Thrust and yaw come back, roll and pitch come back halved.
        assert_relative_eq!(printed.thrust, 350.0, epsilon = 1e-3);
        assert_relative_eq!(printed.yaw, 4.0, epsilon = 1e-3);
        assert_relative_eq!(printed.roll, 5.0, epsilon = 1e-3);
        assert_relative_eq!(printed.pitch, -3.0, epsilon = 1e-3);
        let exact = unmix_rpm(&m);
        assert_relative_eq!(exact.roll, 10.0, epsilon = 1e-3);
        assert_relative_eq!(exact.pitch, -6.0, epsilon = 1e-3);
    }

    /// Appendix C's `MotorMixing` (ChanCom = roll, pitch, yaw, throttle) as printed.
    fn appendix_c_motor_mixing(c: &ChannelCommand) -> [f32; 4] {
        let (r, p, y, t) = (c.roll, c.pitch, c.yaw, c.thrust);
        [
            t + (r + p) * FRAC_1_SQRT_2 - y,
            t + (-r + p) * FRAC_1_SQRT_2 + y,
            t + (-r - p) * FRAC_1_SQRT_2 - y,
            t + (r - p) * FRAC_1_SQRT_2 + y,
        ]
    }

    #[test]
    fn appendix_c_mixing_flips_pitch_and_yaw() {
        let c = ChannelCommand {
            thrust: 350.0,
            roll: 10.0,
            pitch: -6.0,
            yaw: 4.0,
        };
        let flipped = ChannelCommand {
            pitch: -c.pitch,
            yaw: -c.yaw,
            ..c
        };
        let a = appendix_c_motor_mixing(&c);
        let b = mix_rpm(&flipped);
        for i in 0..4 {
            assert_relative_eq!(a[i], b[i], epsilon = 1e-3);
        }
        // ... and is not eq. 4.4 itself.
        assert!((appendix_c_motor_mixing(&c)[0] - mix_rpm(&c)[0]).abs() > 1.0);
    }

    /// The driver's mixing (signs of 4.4, unit coefficients instead of 1/sqrt2).
    #[test]
    fn driver_mixing_has_the_signs_of_eq_4_4() {
        let (t, r, p, y) = (0.66f32, 0.05f32, -0.03f32, 0.02f32);
        let driver = [t + r - p + y, t - r - p - y, t - r + p + y, t + r + p - y];
        let ours = mix_rpm(&ChannelCommand {
            thrust: t,
            roll: r * core::f32::consts::SQRT_2,
            pitch: p * core::f32::consts::SQRT_2,
            yaw: y,
        });
        for i in 0..4 {
            assert_relative_eq!(driver[i], ours[i], epsilon = 1e-6);
        }
    }
}
