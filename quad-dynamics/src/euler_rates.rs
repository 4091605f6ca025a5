//! The Euler-rate map T of equation 2.8 in plain f32, for the firmware path (no nalgebra, no
//! allocation, no panic), with its gimbal guard explicit.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use crate::RotationError;

/// Sines and cosines of roll `phi` and pitch `theta`: all the trigonometry the Euler-rate map
/// needs, so a caller that keeps them from the previous sample computes no sine or cosine.
///
/// Any values are accepted; [`RollPitchTrig::euler_rates`] refuses non-finite ones. Built with
/// [`RollPitchTrig::from_angles`] they are a consistent pair (`s^2 + c^2 = 1` up to rounding).
///
/// # Example
/// ```
/// use quad_dynamics::RollPitchTrig;
/// let t = RollPitchTrig::from_angles(0.0, 0.0);
/// assert_eq!(t, RollPitchTrig::LEVEL);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollPitchTrig {
    /// `sin(roll)`.
    pub sin_roll: f32,
    /// `cos(roll)`.
    pub cos_roll: f32,
    /// `sin(pitch)`.
    pub sin_pitch: f32,
    /// `cos(pitch)`.
    pub cos_pitch: f32,
}

impl RollPitchTrig {
    /// Smallest `|cos(pitch)|` at which the map is evaluated: the guard band around the gimbal
    /// lock at pitch = +-90 degrees. At 0.1 (pitch within about +-84.3 degrees) `tan(pitch)`
    /// and `1 / cos(pitch)` stay below 10, so the rates stay within ten times the body rates
    /// and no rounding of the cosine can blow them up; beyond it the drone is not flying the
    /// near-hover regime the filters of chapter 4 assume anyway.
    pub const MIN_COS_PITCH: f32 = 0.1;

    /// Roll and pitch zero.
    pub const LEVEL: Self = Self {
        sin_roll: 0.0,
        cos_roll: 1.0,
        sin_pitch: 0.0,
        cos_pitch: 1.0,
    };

    /// The sines and cosines of `roll_rad` and `pitch_rad` (ZYX Euler angles, rad).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::RollPitchTrig;
    /// let t = RollPitchTrig::from_angles(0.5, -0.25);
    /// assert_relative_eq!(t.sin_roll, 0.5_f32.sin());
    /// assert_relative_eq!(t.cos_pitch, 0.25_f32.cos());
    /// ```
    pub fn from_angles(roll_rad: f32, pitch_rad: f32) -> Self {
        let (sin_roll, cos_roll) = roll_rad.sin_cos();
        let (sin_pitch, cos_pitch) = pitch_rad.sin_cos();
        Self {
            sin_roll,
            cos_roll,
            sin_pitch,
            cos_pitch,
        }
    }

    /// Euler-angle rates `[roll_dot, pitch_dot, yaw_dot]` (rad/s) from body rates `[p, q, r]`
    /// (rad/s, body x forward, y left, z up): equation 2.8,
    ///
    /// ```text
    /// roll_dot  = p + sin(phi) tan(theta) q + cos(phi) tan(theta) r
    /// pitch_dot =     cos(phi) q            - sin(phi) r
    /// yaw_dot   =    (sin(phi) q            + cos(phi) r) / cos(theta)
    /// ```
    ///
    /// The same map as [`crate::EulerAngles::euler_rates`], evaluated in f32 (a property test
    /// compares the two).
    ///
    /// # Errors
    /// - [`RotationError::NonFinite`] if a rate or a sine or cosine is NaN or infinite.
    /// - [`RotationError::GimbalLock`] if `|cos(pitch)| <= MIN_COS_PITCH`
    ///   ([`RollPitchTrig::MIN_COS_PITCH`]): roll and yaw rates are not defined at the gimbal
    ///   lock and not trustworthy near it.
    /// - [`RotationError::Overflow`] if finite inputs give a rate beyond f32 (only for body
    ///   rates near `f32::MAX`, or sines and cosines far outside [-1, 1]).
    ///
    /// So the result is finite whenever it is `Ok`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{RollPitchTrig, RotationError};
    /// // Level: Euler rates are the body rates.
    /// assert_eq!(RollPitchTrig::LEVEL.euler_rates([0.1, 0.2, 0.3]), Ok([0.1, 0.2, 0.3]));
    /// // Rolled 90 degrees: a body q is a yaw rate.
    /// let t = RollPitchTrig::from_angles(core::f32::consts::FRAC_PI_2, 0.0);
    /// let [_, _, yaw_rate] = t.euler_rates([0.0, 1.0, 0.0]).unwrap();
    /// assert_relative_eq!(yaw_rate, 1.0);
    /// // Pitch 89 degrees: inside the guard band.
    /// let t = RollPitchTrig::from_angles(0.0, 89f32.to_radians());
    /// assert_eq!(t.euler_rates([0.0, 0.0, 1.0]), Err(RotationError::GimbalLock));
    /// ```
    pub fn euler_rates(&self, body_rate_rad_s: [f32; 3]) -> Result<[f32; 3], RotationError> {
        let Self {
            sin_roll: sphi,
            cos_roll: cphi,
            sin_pitch: sth,
            cos_pitch: cth,
        } = *self;
        let [p, q, r] = body_rate_rad_s;
        if ![sphi, cphi, sth, cth, p, q, r]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(RotationError::NonFinite);
        }
        if cth.abs() <= Self::MIN_COS_PITCH {
            return Err(RotationError::GimbalLock);
        }
        let tth = sth / cth;
        let rates = [
            p + sphi * tth * q + cphi * tth * r,
            cphi * q - sphi * r,
            (sphi * q + cphi * r) / cth,
        ];
        if rates.iter().all(|v| v.is_finite()) {
            Ok(rates)
        } else {
            Err(RotationError::Overflow)
        }
    }

    /// [`RollPitchTrig::euler_rates`], or the body rates themselves where it returns an error:
    /// the small-angle approximation (`T = I` at level), the documented fallback of the flight
    /// step inside the gimbal guard band.
    ///
    /// Never panics; finite body rates always give finite rates (within ten times their size,
    /// see [`RollPitchTrig::MIN_COS_PITCH`], for sines and cosines in [-1, 1]).
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::RollPitchTrig;
    /// let near_lock = RollPitchTrig::from_angles(0.3, 1.5);
    /// assert_eq!(near_lock.euler_rates_or_body([0.1, 0.2, 0.3]), [0.1, 0.2, 0.3]);
    /// ```
    pub fn euler_rates_or_body(&self, body_rate_rad_s: [f32; 3]) -> [f32; 3] {
        self.euler_rates(body_rate_rad_s).unwrap_or(body_rate_rad_s)
    }

    /// [`RollPitchTrig::euler_rates_or_body`] for values the caller has already checked: finite
    /// body rates, and sines and cosines in [-1, 1] (as [`RollPitchTrig::from_angles`] of
    /// finite angles gives). For those, [`RollPitchTrig::euler_rates`] can only refuse at the
    /// gimbal guard (the rates stay within ten times the body rates, so they cannot
    /// overflow), so only that is tested here: the same result, without checking the inputs
    /// again.
    ///
    /// Never panics; for inputs outside that contract the result may be non-finite (it is not
    /// an error path).
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::RollPitchTrig;
    /// let t = RollPitchTrig::from_angles(0.3, -0.2);
    /// let body = [0.1, 0.2, 0.3];
    /// assert_eq!(t.euler_rates_or_body_checked(body), t.euler_rates_or_body(body));
    /// let near_lock = RollPitchTrig::from_angles(0.3, 1.5);
    /// assert_eq!(near_lock.euler_rates_or_body_checked(body), body);
    /// ```
    #[inline]
    #[must_use]
    pub fn euler_rates_or_body_checked(&self, body_rate_rad_s: [f32; 3]) -> [f32; 3] {
        let Self {
            sin_roll: sphi,
            cos_roll: cphi,
            sin_pitch: sth,
            cos_pitch: cth,
        } = *self;
        let [p, q, r] = body_rate_rad_s;
        if cth.abs() <= Self::MIN_COS_PITCH {
            return body_rate_rad_s;
        }
        let tth = sth / cth;
        [
            p + sphi * tth * q + cphi * tth * r,
            cphi * q - sphi * r,
            (sphi * q + cphi * r) / cth,
        ]
    }
}
