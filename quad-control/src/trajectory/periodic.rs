//! Closed-form periodic paths: the circle and the figure eight.

use core::f32::consts::TAU;

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use super::{Trajectory, TrajectoryError, TrajectorySample, finite_time};

/// Checks a parameter: finite and within `(lo, hi]` (`lo` excluded).
fn within(x: f32, lo: f32, hi: f32, name: &'static str) -> Result<f32, TrajectoryError> {
    if x.is_finite() && x > lo && x <= hi {
        Ok(x)
    } else {
        Err(TrajectoryError::InvalidParameter { name })
    }
}

/// Checks an angle: finite and within 1e4 rad (any larger one has lost its f32 precision).
fn angle(x: f32, name: &'static str) -> Result<f32, TrajectoryError> {
    if x.is_finite() && x.abs() <= 1e4 {
        Ok(x)
    } else {
        Err(TrajectoryError::InvalidParameter { name })
    }
}

/// Checks a centre: each coordinate finite and within 1e4 m.
fn centre(c: [f32; 3]) -> Result<[f32; 3], TrajectoryError> {
    if c.iter().all(|v| v.is_finite() && v.abs() <= 1e4) {
        Ok(c)
    } else {
        Err(TrajectoryError::InvalidParameter { name: "center_m" })
    }
}

/// A horizontal circle flown at constant speed and height, with constant yaw:
/// `p = c + r (cos(w t + phase), sin(w t + phase), 0)`, `v = r w (-sin, cos, 0)`,
/// `a = -w^2 (p - c)`, `j = -w^2 v`, with `w = 2 pi / period` (positive: counter-clockwise
/// seen from above, z up). Its speed is `r |w|` from the start: it starts moving at once, as
/// the thesis' circle reference does.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{Circle, Trajectory};
/// // The thesis circle: 1 m radius in 20 s at 1 m height.
/// let c = Circle::new([0.0, 0.0, 1.0], 1.0, 20.0, 0.0, 0.0).unwrap();
/// let s = c.sample(5.0).unwrap(); // a quarter lap: at +y, moving toward -x
/// assert_relative_eq!(s.position_m[1], 1.0, epsilon = 1e-6);
/// assert_relative_eq!(s.velocity_m_s[0], -core::f32::consts::TAU / 20.0, epsilon = 1e-6);
/// assert_eq!(c.duration_s(), None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    center_m: [f32; 3],
    radius_m: f32,
    rate_rad_s: f32,
    phase_rad: f32,
    yaw_rad: f32,
}

impl Circle {
    /// Centre `center_m` (earth, m, within 1e4), `radius_m` in (0, 100], one lap in
    /// `period_s` (|period| in [0.5, 1e4] s; negative: clockwise), starting at angle
    /// `phase_rad` from +x, facing `yaw_rad` throughout (angles within 1e4 rad).
    ///
    /// # Errors
    /// [`TrajectoryError::InvalidParameter`] naming the parameter.
    pub fn new(
        center_m: [f32; 3],
        radius_m: f32,
        period_s: f32,
        phase_rad: f32,
        yaw_rad: f32,
    ) -> Result<Self, TrajectoryError> {
        let period = within(period_s.abs(), 0.499_999, 1e4, "period_s")?;
        Ok(Self {
            center_m: centre(center_m)?,
            radius_m: within(radius_m, 0.0, 100.0, "radius_m")?,
            rate_rad_s: TAU / period * period_s.signum(),
            phase_rad: angle(phase_rad, "phase_rad")?,
            yaw_rad: angle(yaw_rad, "yaw_rad")?,
        })
    }

    /// The constant speed along the circle, m/s.
    #[must_use]
    pub fn speed_m_s(&self) -> f32 {
        self.radius_m * self.rate_rad_s.abs()
    }
}

impl Trajectory for Circle {
    fn sample(&self, t_s: f32) -> Result<TrajectorySample, TrajectoryError> {
        let t = finite_time(t_s)?;
        let (w, r, [cx, cy, cz]) = (self.rate_rad_s, self.radius_m, self.center_m);
        // The angle reduced to one lap first, so that a long flight keeps f32 precision.
        let lap_s = TAU / w.abs();
        let angle = w * (t % lap_s) + self.phase_rad;
        let (s, c) = angle.sin_cos();
        let (v, a, j) = (r * w, -r * w * w, -r * w * w * w);
        Ok(TrajectorySample {
            position_m: [cx + r * c, cy + r * s, cz],
            velocity_m_s: [-v * s, v * c, 0.0],
            acceleration_m_s2: [a * c, a * s, 0.0],
            jerk_m_s3: [-j * s, j * c, 0.0],
            yaw_rad: self.yaw_rad,
            yaw_rate_rad_s: 0.0,
        })
    }

    fn duration_s(&self) -> Option<f32> {
        None
    }
}

/// A horizontal figure eight (the lemniscate of Gerono) at constant height and yaw:
/// `x = cx + A sin(w t)`, `y = cy + B sin(2 w t) / 2`, `w = 2 pi / period`. Its speed
/// `w sqrt(A^2 cos^2(w t) + B^2 cos^2(2 w t))` peaks at the crossing (`t = 0` and every half
/// period), at `w sqrt(A^2 + B^2)`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{FigureEight, Trajectory};
/// // 2 m by 1 m, at 1.5 m/s peak.
/// let f = FigureEight::with_peak_speed([0.0, 0.0, 1.0], 1.0, 0.5, 1.5, 0.0).unwrap();
/// let s = f.sample(0.0).unwrap();
/// let speed = s.velocity_m_s[0].hypot(s.velocity_m_s[1]);
/// assert_relative_eq!(speed, 1.5, max_relative = 1e-6);
/// assert_relative_eq!(f.peak_speed_m_s(), 1.5, max_relative = 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureEight {
    center_m: [f32; 3],
    half_length_m: f32,
    half_width_m: f32,
    rate_rad_s: f32,
    yaw_rad: f32,
}

impl FigureEight {
    /// Centre `center_m`, `half_length_m` A along x and `half_width_m` B (each in (0, 100]),
    /// one figure in `period_s` ([0.5, 1e4] s), facing `yaw_rad`.
    ///
    /// # Errors
    /// [`TrajectoryError::InvalidParameter`] naming the parameter.
    pub fn new(
        center_m: [f32; 3],
        half_length_m: f32,
        half_width_m: f32,
        period_s: f32,
        yaw_rad: f32,
    ) -> Result<Self, TrajectoryError> {
        Ok(Self {
            center_m: centre(center_m)?,
            half_length_m: within(half_length_m, 0.0, 100.0, "half_length_m")?,
            half_width_m: within(half_width_m, 0.0, 100.0, "half_width_m")?,
            rate_rad_s: TAU / within(period_s, 0.499_999, 1e4, "period_s")?,
            yaw_rad: angle(yaw_rad, "yaw_rad")?,
        })
    }

    /// As [`FigureEight::new`], with the period that gives `peak_speed_m_s` (> 0) at the
    /// crossing.
    ///
    /// # Errors
    /// As `new` (`peak_speed_m_s` when it is not positive or gives a period out of range).
    pub fn with_peak_speed(
        center_m: [f32; 3],
        half_length_m: f32,
        half_width_m: f32,
        peak_speed_m_s: f32,
        yaw_rad: f32,
    ) -> Result<Self, TrajectoryError> {
        let v = within(peak_speed_m_s, 0.0, 1e3, "peak_speed_m_s")?;
        let size = half_length_m.hypot(half_width_m);
        Self::new(
            center_m,
            half_length_m,
            half_width_m,
            TAU * size / v,
            yaw_rad,
        )
        .map_err(|e| match e {
            TrajectoryError::InvalidParameter { name: "period_s" } => {
                TrajectoryError::InvalidParameter {
                    name: "peak_speed_m_s",
                }
            }
            e => e,
        })
    }

    /// The speed at the crossing, the highest along the figure, m/s.
    #[must_use]
    pub fn peak_speed_m_s(&self) -> f32 {
        self.rate_rad_s * self.half_length_m.hypot(self.half_width_m)
    }
}

impl Trajectory for FigureEight {
    fn sample(&self, t_s: f32) -> Result<TrajectorySample, TrajectoryError> {
        let t = finite_time(t_s)?;
        let (w, a, b, [cx, cy, cz]) = (
            self.rate_rad_s,
            self.half_length_m,
            self.half_width_m,
            self.center_m,
        );
        let theta = w * (t % (TAU / w));
        let (s1, c1) = theta.sin_cos();
        let (s2, c2) = (2.0 * theta).sin_cos();
        Ok(TrajectorySample {
            position_m: [cx + a * s1, cy + 0.5 * b * s2, cz],
            velocity_m_s: [a * w * c1, b * w * c2, 0.0],
            acceleration_m_s2: [-a * w * w * s1, -2.0 * b * w * w * s2, 0.0],
            jerk_m_s3: [-a * w * w * w * c1, -4.0 * b * w * w * w * c2, 0.0],
            yaw_rad: self.yaw_rad,
            yaw_rate_rad_s: 0.0,
        })
    }

    fn duration_s(&self) -> Option<f32> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    /// Central difference of a sampled coordinate in f32, step `h`.
    fn diff(f: impl Fn(f32) -> f32, t: f32, h: f32) -> f32 {
        (f(t + h) - f(t - h)) / (2.0 * h)
    }

    proptest! {
        /// On the circle: |p - c| = r, the speed is r |w|, a = -w^2 (p - c), and the
        /// velocity is the position's derivative. Tolerances: f32 values of size r, and a
        /// central difference with step 1e-2 s (truncation r w^3 h^2 / 6, rounding
        /// 1e-7 r / h).
        #[test]
        fn circle_geometry(r in 0.1f32..5.0, period in 2.0f32..60.0, phase in -3.0f32..3.0,
                           t in 0.0f32..200.0) {
            let c = Circle::new([1.0, -2.0, 1.5], r, period, phase, 0.3).unwrap();
            let s = c.sample(t).unwrap();
            let d = [s.position_m[0] - 1.0, s.position_m[1] + 2.0];
            let w = TAU / period;
            prop_assert!((d[0].hypot(d[1]) - r).abs() <= 1e-5 * (1.0 + r));
            prop_assert!((s.velocity_m_s[0].hypot(s.velocity_m_s[1]) - r * w).abs() <= 1e-5);
            for (i, d) in d.into_iter().enumerate() {
                prop_assert!((s.acceleration_m_s2[i] + w * w * d).abs() <= 1e-4);
                prop_assert!((s.jerk_m_s3[i] + w * w * s.velocity_m_s[i]).abs() <= 1e-4);
                let v = diff(|t| c.sample(t).unwrap().position_m[i], t + 1.0, 1e-2);
                let exact = c.sample(t + 1.0).unwrap().velocity_m_s[i];
                prop_assert!((v - exact).abs() <= 2e-3 * (1.0 + r), "{} {}", v, exact);
            }
            prop_assert_eq!(s.position_m[2], 1.5);
        }

        /// On the figure eight, velocity, acceleration and jerk are the derivatives of the
        /// position, velocity and acceleration (central differences, step 1e-2 s).
        #[test]
        fn figure_eight_derivatives(a in 0.2f32..3.0, b in 0.2f32..3.0, period in 4.0f32..60.0,
                                    t in 1.0f32..100.0) {
            let f = FigureEight::new([0.0, 0.0, 1.0], a, b, period, 0.0).unwrap();
            let at = |t: f32| f.sample(t).unwrap();
            let s = at(t);
            let w = TAU / period;
            let scale = (a + b) * (1.0 + w) * (1.0 + w) * (1.0 + w);
            for i in 0..2 {
                let v = diff(|t| at(t).position_m[i], t, 1e-2);
                let acc = diff(|t| at(t).velocity_m_s[i], t, 1e-2);
                let j = diff(|t| at(t).acceleration_m_s2[i], t, 1e-2);
                prop_assert!((v - s.velocity_m_s[i]).abs() <= 2e-3 * scale);
                prop_assert!((acc - s.acceleration_m_s2[i]).abs() <= 2e-3 * scale);
                prop_assert!((j - s.jerk_m_s3[i]).abs() <= 2e-3 * scale);
            }
        }
    }

    #[test]
    fn circle_direction_and_errors() {
        let ccw = Circle::new([0.0; 3], 1.0, 10.0, 0.0, 0.0).unwrap();
        let cw = Circle::new([0.0; 3], 1.0, -10.0, 0.0, 0.0).unwrap();
        assert!(ccw.sample(0.0).unwrap().velocity_m_s[1] > 0.0);
        assert!(cw.sample(0.0).unwrap().velocity_m_s[1] < 0.0);
        assert_relative_eq!(ccw.speed_m_s(), TAU / 10.0);
        assert_eq!(
            Circle::new([0.0; 3], 0.0, 10.0, 0.0, 0.0),
            Err(TrajectoryError::InvalidParameter { name: "radius_m" })
        );
        assert_eq!(
            Circle::new([0.0; 3], 1.0, 0.1, 0.0, 0.0),
            Err(TrajectoryError::InvalidParameter { name: "period_s" })
        );
        assert_eq!(
            Circle::new([f32::NAN, 0.0, 0.0], 1.0, 10.0, 0.0, 0.0),
            Err(TrajectoryError::InvalidParameter { name: "center_m" })
        );
        assert_eq!(
            ccw.sample(f32::INFINITY),
            Err(TrajectoryError::NonFiniteTime)
        );
        assert_eq!(
            FigureEight::with_peak_speed([0.0; 3], 1.0, 1.0, 0.0, 0.0),
            Err(TrajectoryError::InvalidParameter {
                name: "peak_speed_m_s"
            })
        );
    }
}
