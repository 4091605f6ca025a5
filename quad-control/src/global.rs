//! The global (position) controller of thesis 4.3: earth-frame x, y to roll and pitch
//! references, at any yaw.

use core::fmt;

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use crate::pid::{AntiWindup, DerivativeMode, Pid, PidConfig, PidError, PidInput};
use crate::trajectory::TrajectorySample;
use crate::util::{all_finite, clamp_ordered};

/// Configuration of the [`GlobalController`].
///
/// The two PIDs act in the earth frame (x, y horizontal, z up) and output a desired horizontal
/// acceleration in m/s^2 (gains: kp in (m/s^2)/m, ki in (m/s^2)/(m s), kd in (m/s^2)/(m/s), the
/// derivative from the filtered velocity). The thesis' PIDs (4.25, 4.26) output angles
/// directly, which is the same for small angles with gains divided by g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalConfig {
    /// Earth-x channel.
    pub x: PidConfig,
    /// Earth-y channel.
    pub y: PidConfig,
    /// Largest roll and pitch reference, rad, in (0, 1.2] (the driver: 12 degrees).
    pub max_tilt_rad: f32,
    /// Gravity, m/s^2, > 0.
    pub gravity_m_s2: f32,
}

impl GlobalConfig {
    /// Gains designed for the AR.Drone's attitude loop of [`crate::LocalConfig::ardrone`] and
    /// the FlightController's default low-pass position filter at 25 Hz fixes: a closed
    /// position loop for `x'' = a` with natural frequency `wn = 1.75` rad/s and damping 0.8
    /// (`kp = wn^2 = 3.0625`, `kd = 2 zeta wn = 2.8`), an integral `ki = 0.05 wn^3 = 0.268`
    /// active only within `integral_band = 0.1` m of the set point, a 12 degree tilt limit.
    ///
    /// - Bandwidth: the derivative acts on the filtered velocity (tau 0.1 s), behind the
    ///   attitude loop (12 rad/s) and the 25 Hz fixes. On that loop the least damped
    ///   closed-loop mode has damping 0.26 at 1.75 rad/s, against 0.16 at 2.0 and 0.03 at
    ///   2.5 rad/s, which keeps swinging (3 cm, 3 degrees, 1.3 s period); linearised with the
    ///   attitude loop as a 12 rad/s, 0.8 second-order lag, the high-pass attitude estimate
    ///   (tau 2 s), both filters and half a fix period of delay. The test `flight` asserts
    ///   that the position hold comes to rest.
    /// - Tracking: with `D` on the measured velocity the reference response is
    ///   `(kp s + ki) / (s^3 + kd s^2 + kp s + ki)`. Its gain below `wn` is
    ///   `1 - (kd^2 - 2 kp) w^2 / (2 kp^2) + ki kd / kp^2`: damping 0.8 keeps the first term
    ///   small (0.9 % at the thesis' 20 s circle), but a full-time integral raises the gain by
    ///   `ki kd / kp^2 = 2 zeta ki / wn^3` at every frequency between its slow pole
    ///   (`~ -ki/kp`) and `wn` — it integrates the velocity lag `kd v / kp` of a moving
    ///   reference (0.17 m on that circle) into a push outwards. The former `0.1 wn^3` active
    ///   within 0.2 m (as wide as the lag) flew the circle 14 % too wide. The band of 0.1 m is
    ///   narrower than the lag, so on the circle each axis integrates only around the zero
    ///   crossings of its error, which cancel: 1.3 % in quad's perfect simulation (claim: 2 %).
    /// - Bias removal: the band is wider than the offset `a / kp` a tilt bias leaves without
    ///   integral (5.6 cm per degree); the integral's slow pole, near `-ki/kp = -0.09` rad/s, takes it
    ///   out in some 20 s (test `flight`). A larger offset (more than 1.8 degrees) stays
    ///   proportional.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::GlobalConfig;
    /// let c = GlobalConfig::ardrone();
    /// assert_relative_eq!(c.x.kp, 3.0625);
    /// assert_relative_eq!(c.x.kd, 2.8);
    /// assert_relative_eq!(c.x.ki, 0.05 * 1.75f32.powi(3));
    /// assert_relative_eq!(c.x.integral_band, 0.1);
    /// assert!(c.validate().is_ok());
    /// ```
    #[must_use]
    #[inline(never)]
    #[cold]
    pub fn ardrone() -> Self {
        let wn = 1.75f32;
        let zeta = 0.8f32;
        let max_tilt_rad = 12.0f32.to_radians();
        let gravity_m_s2 = 9.81;
        let (sin_tilt, cos_tilt) = max_tilt_rad.sin_cos();
        let a_max = gravity_m_s2 * (sin_tilt / cos_tilt);
        let pid = PidConfig {
            kp: wn * wn,
            ki: 0.05 * wn * wn * wn,
            kd: 2.0 * zeta * wn,
            derivative: DerivativeMode::MeasuredRate,
            derivative_lowpass_s: 0.0,
            error_limit: 2.0,
            integral_limit: 0.5 * a_max,
            integral_band: 0.1,
            output_min: -a_max,
            output_max: a_max,
            anti_windup: AntiWindup::Clamp,
            wrap_error: false,
        };
        Self {
            x: pid,
            y: pid,
            max_tilt_rad,
            gravity_m_s2,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`GlobalError::Pid`] or [`GlobalError::InvalidConfig`].
    #[inline(never)]
    #[cold]
    pub fn validate(&self) -> Result<(), GlobalError> {
        self.x.validate().map_err(GlobalError::Pid)?;
        self.y.validate().map_err(GlobalError::Pid)?;
        if !(self.max_tilt_rad > 0.0 && self.max_tilt_rad <= 1.2) {
            return Err(GlobalError::InvalidConfig {
                field: "max_tilt_rad",
            });
        }
        if !(self.gravity_m_s2.is_finite() && self.gravity_m_s2 > 0.0) {
            return Err(GlobalError::InvalidConfig {
                field: "gravity_m_s2",
            });
        }
        Ok(())
    }
}

impl Default for GlobalConfig {
    fn default() -> Self {
        Self::ardrone()
    }
}

/// Error of the global controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum GlobalError {
    /// A configuration field is out of range.
    InvalidConfig {
        /// The field's name.
        field: &'static str,
    },
    /// One of the position PIDs rejected its configuration or input.
    Pid(PidError),
    /// A set point, estimate or yaw is NaN or infinite.
    NonFiniteInput,
}

impl fmt::Display for GlobalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GlobalError::InvalidConfig { field } => {
                write!(f, "invalid global controller configuration: `{field}`")
            }
            GlobalError::Pid(e) => write!(f, "position PID: {e}"),
            GlobalError::NonFiniteInput => {
                f.write_str("global controller input is NaN or infinite")
            }
        }
    }
}

impl core::error::Error for GlobalError {}

/// Horizontal position and velocity in the earth frame (from a global filter).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PositionEstimate {
    /// Earth x, m.
    pub x_m: f32,
    /// Earth y, m.
    pub y_m: f32,
    /// Earth-x velocity, m/s.
    pub vx_m_s: f32,
    /// Earth-y velocity, m/s.
    pub vy_m_s: f32,
}

/// Roll and pitch references (rad) for the local controller.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TiltReference {
    /// Roll reference, rad (positive: right side down, accelerates toward body -y).
    pub roll_rad: f32,
    /// Pitch reference, rad (positive: nose down, accelerates toward body +x).
    pub pitch_rad: f32,
}

/// Position controller: earth-frame PIDs to a desired acceleration, rotated into the heading
/// frame, then to tilt references.
///
/// ```text
/// a_x = PID_x(x_ref - x, -vx),   a_y = PID_y(y_ref - y, -vy)          (earth frame, m/s^2)
/// a_f =  cos(psi) a_x + sin(psi) a_y                                   (heading frame: forward)
/// a_l = -sin(psi) a_x + cos(psi) a_y                                   (left)
/// theta_ref =  atan(a_f / g),   phi_ref = -atan(a_l cos(theta_ref) / g)     (clamped)
/// ```
///
/// With the thrust tilt-compensated to hold height, pitch theta gives `a_f = g tan(theta)` and
/// roll phi gives `a_l = -g tan(phi) / cos(theta)` (eq. 3.2 rotated by -psi), which the last
/// line inverts. At psi = 0 and small angles this is the thesis' 4.26 and 4.25, except for
/// the sign of the roll channel: a positive roll accelerates toward -y (eq. 3.2, and 4.34), so
/// 4.25 with positive gains would push the drone away (see `docs/errata.md`). The references
/// are clamped to `max_tilt_rad`; the acceleration they actually give is reported back to the
/// PIDs (rotated into the earth frame) for anti-windup.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{GlobalConfig, GlobalController, PositionEstimate};
/// let mut c = GlobalController::new(GlobalConfig::ardrone()).unwrap();
/// // Target 0.5 m to the earth +y while facing +y (yaw 90 degrees): fly forward, nose down.
/// let r = c.update(0.0, 0.5, &PositionEstimate::default(), core::f32::consts::FRAC_PI_2, 0.005)
///     .unwrap();
/// assert!(r.pitch_rad > 0.01);
/// assert_relative_eq!(r.roll_rad, 0.0, epsilon = 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalController {
    x: Pid,
    y: Pid,
    max_tilt_rad: f32,
    gravity_m_s2: f32,
}

impl GlobalController {
    /// A controller at rest.
    ///
    /// # Errors
    /// As [`GlobalConfig::validate`].
    #[inline(never)]
    #[cold]
    pub fn new(config: GlobalConfig) -> Result<Self, GlobalError> {
        config.validate()?;
        Ok(Self {
            x: Pid::new(config.x).map_err(GlobalError::Pid)?,
            y: Pid::new(config.y).map_err(GlobalError::Pid)?,
            max_tilt_rad: config.max_tilt_rad,
            gravity_m_s2: config.gravity_m_s2,
        })
    }

    /// Clears both integrators and histories.
    pub fn reset(&mut self) {
        self.x.reset();
        self.y.reset();
    }

    /// One position-loop period: set point (earth x, y in m), estimate, yaw (rad), period (s).
    /// The set point is held still: [`GlobalController::track`] with zero velocity and
    /// acceleration, the same result bit for bit.
    ///
    /// # Errors
    /// [`GlobalError::NonFiniteInput`] or [`GlobalError::Pid`]; nothing changed.
    pub fn update(
        &mut self,
        x_ref_m: f32,
        y_ref_m: f32,
        estimate: &PositionEstimate,
        yaw_rad: f32,
        dt_s: f32,
    ) -> Result<TiltReference, GlobalError> {
        let still = TrajectorySample {
            position_m: [x_ref_m, y_ref_m, 0.0],
            ..TrajectorySample::default()
        };
        self.track(&still, estimate, yaw_rad, dt_s)
    }

    /// One position-loop period tracking a moving reference (earth frame; its x and y used,
    /// its height and yaw are the local loop's): with feed-forward, so that a reference moving
    /// at constant velocity is followed without the lag `kd v / kp` of [`update`](Self::update).
    ///
    /// ```text
    /// a_x = kp (x_ref - x) + ki int(...) + kd (vx_ref - vx) + ax_ref        (and y alike)
    /// ```
    ///
    /// The derivative term acts on the velocity error: each PID's measured rate is
    /// `vx - vx_ref` (the derivative mode of [`GlobalConfig::ardrone`],
    /// [`DerivativeMode::MeasuredRate`]; [`DerivativeMode::OnError`] sees the reference's
    /// velocity through the position error instead, [`DerivativeMode::OnMeasurement`] not at
    /// all), and the reference's acceleration is the feed-forward. The acceleration then becomes tilt references as in `update`, exact at any
    /// yaw for a height-holding thrust.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::{GlobalConfig, GlobalController, PositionEstimate, TrajectorySample};
    /// let mut c = GlobalController::new(GlobalConfig::ardrone()).unwrap();
    /// // On the reference, moving with it at 1 m/s along x: no correction, no tilt.
    /// let reference = TrajectorySample { velocity_m_s: [1.0, 0.0, 0.0], ..Default::default() };
    /// let est = PositionEstimate { vx_m_s: 1.0, ..Default::default() };
    /// let r = c.track(&reference, &est, 0.0, 0.005).unwrap();
    /// assert_relative_eq!(r.pitch_rad, 0.0);
    /// // Its acceleration of 1 m/s^2 along x becomes the pitch that gives it: atan(1 / g).
    /// let reference = TrajectorySample { acceleration_m_s2: [1.0, 0.0, 0.0], ..reference };
    /// let r = c.track(&reference, &est, 0.0, 0.005).unwrap();
    /// assert_relative_eq!(r.pitch_rad, (1.0f32 / 9.81).atan(), max_relative = 1e-6);
    /// ```
    ///
    /// # Errors
    /// [`GlobalError::NonFiniteInput`] (any input used, the reference's x and y position,
    /// velocity and acceleration included) or [`GlobalError::Pid`]; nothing changed.
    pub fn track(
        &mut self,
        reference: &TrajectorySample,
        estimate: &PositionEstimate,
        yaw_rad: f32,
        dt_s: f32,
    ) -> Result<TiltReference, GlobalError> {
        let [x_ref_m, y_ref_m, _] = reference.position_m;
        let [vx_ref, vy_ref, _] = reference.velocity_m_s;
        let [ax_ref, ay_ref, _] = reference.acceleration_m_s2;
        if !(all_finite(&[
            x_ref_m,
            y_ref_m,
            estimate.x_m,
            estimate.y_m,
            estimate.vx_m_s,
            estimate.vy_m_s,
            yaw_rad,
        ]) && all_finite(&[vx_ref, vy_ref, ax_ref, ay_ref]))
        {
            return Err(GlobalError::NonFiniteInput);
        }
        let input = |sp: f32, m: f32, v: f32, a_ref: f32| PidInput {
            setpoint: sp,
            measurement: m,
            rate: v,
            feed_forward: a_ref,
            dt_s,
        };
        // Update copies first, so that an error of the second leaves both unchanged.
        let (mut px, mut py) = (self.x, self.y);
        let ax = px
            .update(&input(
                x_ref_m,
                estimate.x_m,
                estimate.vx_m_s - vx_ref,
                ax_ref,
            ))
            .map_err(GlobalError::Pid)?;
        let ay = py
            .update(&input(
                y_ref_m,
                estimate.y_m,
                estimate.vy_m_s - vy_ref,
                ay_ref,
            ))
            .map_err(GlobalError::Pid)?;

        let (s, c) = yaw_rad.sin_cos();
        let g = self.gravity_m_s2;
        let a_f = c * ax + s * ay;
        let a_l = -s * ax + c * ay;
        let lim = self.max_tilt_rad;
        let pitch = clamp_ordered((a_f / g).atan(), -lim, lim);
        // Sines and cosines once each (tan as their ratio): the firmware links one sin/cos
        // routine instead of three.
        let (sin_pitch, cos_pitch) = pitch.sin_cos();
        let roll = clamp_ordered((-(a_l * cos_pitch) / g).atan(), -lim, lim);
        let (sin_roll, cos_roll) = roll.sin_cos();

        // What the clamped references give, back in the earth frame, for anti-windup.
        let a_f_ach = g * (sin_pitch / cos_pitch);
        let a_l_ach = -g * (sin_roll / cos_roll) / cos_pitch;
        px.report_achieved(c * a_f_ach - s * a_l_ach);
        py.report_achieved(s * a_f_ach + c * a_l_ach);
        self.x = px;
        self.y = py;
        Ok(TiltReference {
            roll_rad: roll,
            pitch_rad: pitch,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Circle, Trajectory};

    /// The position loop on an ideal plant (the tilt gives `a = g tan` at once: the attitude
    /// loop and the filters are the flight tests' business), flying `reference` for `t_end`
    /// seconds at 200 Hz; returns the largest position error over the last lap-sized stretch.
    fn worst_error(feed_forward: bool, reference: &impl Trajectory, t_end: f32) -> f32 {
        let mut c = GlobalController::new(GlobalConfig::ardrone()).unwrap();
        let dt = 0.005;
        let start = reference.sample(0.0).unwrap();
        let (mut p, mut v) = ([start.position_m[0], start.position_m[1]], [0.0f32; 2]);
        let mut worst = 0.0f32;
        let steps = (t_end / dt) as usize;
        for k in 0..steps {
            let r = reference.sample(k as f32 * dt).unwrap();
            let est = PositionEstimate {
                x_m: p[0],
                y_m: p[1],
                vx_m_s: v[0],
                vy_m_s: v[1],
            };
            let tilt = if feed_forward {
                c.track(&r, &est, 0.0, dt).unwrap()
            } else {
                c.update(r.position_m[0], r.position_m[1], &est, 0.0, dt)
                    .unwrap()
            };
            // Yaw 0: pitch accelerates toward +x, roll toward -y (tilt-compensated thrust).
            let a = [
                9.81 * tilt.pitch_rad.tan(),
                -9.81 * tilt.roll_rad.tan() / tilt.pitch_rad.cos(),
            ];
            for i in 0..2 {
                v[i] += a[i] * dt;
                p[i] += v[i] * dt;
            }
            if k > steps / 2 {
                let e = (p[0] - r.position_m[0]).hypot(p[1] - r.position_m[1]);
                worst = worst.max(e);
            }
        }
        worst
    }

    /// The thesis circle (1 m in 20 s): without feed-forward the loop lags by about
    /// `kd v / kp` (2.8 * 0.31 / 3.06 = 0.29 m, less the integral's share); with it the error
    /// is that of the Euler integration and the PIDs' one-sample delay, millimetres.
    #[test]
    fn feed_forward_removes_the_lag_on_the_circle() {
        let circle = Circle::new([0.0, 0.0, 1.0], 1.0, 20.0, 0.0, 0.0).unwrap();
        let lagging = worst_error(false, &circle, 60.0);
        let tracking = worst_error(true, &circle, 60.0);
        assert!(lagging > 0.1, "without feed-forward: {lagging} m");
        assert!(tracking < 0.01, "with feed-forward: {tracking} m");
    }

    /// `update` is `track` on a still reference, bit for bit.
    #[test]
    fn update_is_track_on_a_still_reference() {
        let (mut a, mut b) = (
            GlobalController::new(GlobalConfig::ardrone()).unwrap(),
            GlobalController::new(GlobalConfig::ardrone()).unwrap(),
        );
        let est = PositionEstimate {
            x_m: 0.3,
            y_m: -0.2,
            vx_m_s: 0.1,
            vy_m_s: -0.05,
        };
        let still = TrajectorySample {
            position_m: [1.0, 2.0, 0.0],
            ..TrajectorySample::default()
        };
        for _ in 0..100 {
            let ra = a.update(1.0, 2.0, &est, 0.4, 0.005).unwrap();
            let rb = b.track(&still, &est, 0.4, 0.005).unwrap();
            assert_eq!(ra, rb);
        }
        assert_eq!(a, b);
    }
}
