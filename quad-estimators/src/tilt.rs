//! Roll and pitch from the accelerometer (thesis 4.10, 4.11; the driver's signs).

use crate::error::EstimatorError;
use num_traits::Float;

/// Roll and pitch of the gravity direction seen by the accelerometer, in rad.
///
/// With the specific force `(a_x, a_y, a_z)` in the body frame (x forward, y left, z up; the
/// AR.Drone 1 driver's axes, `a_z = +1 G` when level), a drone at rest with roll `phi` (right
/// side down positive) and pitch `theta` (nose down positive) reads
/// `a = g (-sin theta, cos theta sin phi, cos theta cos phi)`, so
///
/// - `roll_rad = atan2(a_y, a_z)` (4.11, with `atan2` for the full range),
/// - `pitch_rad = -atan2(a_x, a_z)` (4.10 as the driver computes it).
///
/// Exact at rest for `|phi| < pi/2` and pitch with `phi = 0` (`atan2(a_x, a_z)` ignores the
/// roll's `cos phi` on `a_z`; the driver does the same). Any unit works (G or m/s²); the
/// AR.Drone 2 firmware reports `a_z` about -9.81 m/s² when level, so negate its vector first.
///
/// # Example
/// ```
/// use quad_estimators::AccelTilt;
/// let theta = 0.2_f32; // nose down
/// let t = AccelTilt::from_accel(-theta.sin(), 0.0, theta.cos()).unwrap();
/// approx::assert_relative_eq!(t.pitch_rad, 0.2, max_relative = 1e-6);
/// approx::assert_relative_eq!(t.roll_rad, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccelTilt {
    /// Roll, rad, positive right side down.
    pub roll_rad: f32,
    /// Pitch, rad, positive nose down.
    pub pitch_rad: f32,
}

impl AccelTilt {
    /// Tilt from the specific force `(ax, ay, az)` (body x forward, y left, z up; any unit).
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] if a component is not finite;
    /// [`EstimatorError::DegenerateMeasurement`] if all components are zero (free fall: no
    /// gravity direction).
    pub fn from_accel(ax: f32, ay: f32, az: f32) -> Result<Self, EstimatorError> {
        if !(ax.is_finite() && ay.is_finite() && az.is_finite()) {
            return Err(EstimatorError::NonFiniteMeasurement);
        }
        if ax == 0.0 && ay == 0.0 && az == 0.0 {
            return Err(EstimatorError::DegenerateMeasurement);
        }
        Ok(Self {
            roll_rad: Float::atan2(ay, az),
            pitch_rad: -Float::atan2(ax, az),
        })
    }
}
