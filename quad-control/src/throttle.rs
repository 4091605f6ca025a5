//! Tilt compensation of the height channel (thesis 4.1).

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

/// `cos(phi) cos(theta)` floored at `cos(tilt_limit_rad)`: the vertical (earth z) component of
/// the body z axis (element R33 of eq. 2.6), never below the limit, so the compensation stops
/// growing beyond `tilt_limit_rad` and never divides by zero or a negative number (inverted).
fn vertical_share(roll_rad: f32, pitch_rad: f32, tilt_limit_rad: f32) -> f32 {
    vertical_share_floored(roll_rad, pitch_rad, tilt_floor(tilt_limit_rad))
}

/// `cos(tilt_limit_rad)` with the limit clamped to [0, 1.5] rad: the floor of
/// [`vertical_share_floored`], computed once by the controllers (not per step).
pub(crate) fn tilt_floor(tilt_limit_rad: f32) -> f32 {
    // The cosine of sin_cos: the firmware then links one sin/cos routine (the same value).
    tilt_limit_rad.clamp(0.0, 1.5).sin_cos().1
}

/// `cos(phi) cos(theta)` floored at `floor` (from [`tilt_floor`]); a NaN angle gives `floor`,
/// a NaN floor (a NaN tilt limit given to the public functions) leaves the share unfloored.
#[inline]
pub(crate) fn vertical_share_floored(roll_rad: f32, pitch_rad: f32, floor: f32) -> f32 {
    let c = roll_rad.sin_cos().1 * pitch_rad.sin_cos().1;
    if c.is_nan() { floor } else { c.max(floor) }
}

/// A vertical share `cos(phi) cos(theta)` floored at a validated (finite, positive) `floor`;
/// NaN gives `floor` (one compare: it is false for NaN). The controllers' hot path.
#[inline]
pub(crate) fn floor_share(vertical_share: f32, floor: f32) -> f32 {
    if vertical_share > floor {
        vertical_share
    } else {
        floor
    }
}

/// Tilt compensation factor for a rotor-speed (RPM-domain) thrust channel, eq. 4.1:
///
/// ```text
/// k = 1 / sqrt(max(cos(phi) cos(theta), cos(tilt_limit)))
/// ```
///
/// Why the square root: tilted by roll phi and pitch theta, the thrust F along body z has the
/// vertical component `F cos(phi) cos(theta)` (R33 of eq. 2.6). To hold the weight, F must grow
/// by `1 / (cos(phi) cos(theta))`; thrust is `b Omega^2` (eq. 2.16), so the rotor speed, which is
/// what the thesis' channels carry, grows by the square root of that. (Appendix C has the square
/// root; the pseudo code of 4.1 divides by `cos(theta) cos(psi)` without it: see
/// `docs/errata.md`.)
///
/// Units: rad in; factor >= 1 out. `tilt_limit_rad` is clamped to [0, 1.5] rad; beyond it the
/// factor stays at `1 / sqrt(cos(tilt_limit))`. A NaN angle gives the limit factor.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::tilt_compensation_speed;
/// let k = tilt_compensation_speed(0.3, 0.2, 0.6);
/// assert_relative_eq!(k, 1.0 / (0.3f32.cos() * 0.2f32.cos()).sqrt(), epsilon = 1e-6);
/// // Beyond the limit the factor stops growing.
/// assert_relative_eq!(tilt_compensation_speed(1.2, 0.0, 0.6), 1.0 / 0.6f32.cos().sqrt(),
///                     epsilon = 1e-6);
/// ```
#[must_use]
pub fn tilt_compensation_speed(roll_rad: f32, pitch_rad: f32, tilt_limit_rad: f32) -> f32 {
    1.0 / vertical_share(roll_rad, pitch_rad, tilt_limit_rad).sqrt()
}

/// Tilt compensation factor for a thrust channel in N (physical allocation):
/// `1 / max(cos(phi) cos(theta), cos(tilt_limit))`, no square root (see
/// [`tilt_compensation_speed`] for the derivation and ranges).
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::tilt_compensation_thrust;
/// assert_relative_eq!(tilt_compensation_thrust(0.2, 0.0, 0.6), 1.0 / 0.2f32.cos(), epsilon = 1e-6);
/// ```
#[must_use]
pub fn tilt_compensation_thrust(roll_rad: f32, pitch_rad: f32, tilt_limit_rad: f32) -> f32 {
    1.0 / vertical_share(roll_rad, pitch_rad, tilt_limit_rad)
}
