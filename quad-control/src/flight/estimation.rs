//! The estimation stage: roll and pitch, yaw, height and vertical speed, horizontal position;
//! one [`Estimate`] out.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_estimators::{
    AccelTilt, AngleEstimator, ComplementaryFilter, EstimatorError, LowPassPositionFilter,
    PositionComplementaryFilter, PositionVelocity, RegressionDerivative,
    horizontal_acceleration,
};

use super::config::{AttitudeFilters, FlightConfig, PositionFilters, build_attitude, build_position};
use super::io::{Estimate, FlightError, ImuSample, PositionFix};
use crate::global::PositionEstimate;
use crate::util::wrap_pi;

/// Sines and cosines of the roll and pitch estimate, computed once per sample when the
/// estimate changes: the tilt compensation of this sample and the Euler rates (eq. 2.8) of the
/// next one both need them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AttitudeTrig {
    sin_roll: f32,
    cos_roll: f32,
    sin_pitch: f32,
    cos_pitch: f32,
}

impl AttitudeTrig {
    fn of([roll_rad, pitch_rad]: [f32; 2]) -> Self {
        let (sin_roll, cos_roll) = roll_rad.sin_cos();
        let (sin_pitch, cos_pitch) = pitch_rad.sin_cos();
        Self {
            sin_roll,
            cos_roll,
            sin_pitch,
            cos_pitch,
        }
    }

    /// Euler rates (roll, pitch, yaw) of the body rates `[p, q, r]` at this attitude (eq. 2.8),
    /// the body rates themselves within 0.1 of the gimbal lock (`|cos(pitch)| <= 0.1`), where the
    /// map has no bounded value.
    fn euler_rates(&self, [p, q, r]: [f32; 3]) -> [f32; 3] {
        let (sphi, cphi, sth, cth) = (self.sin_roll, self.cos_roll, self.sin_pitch, self.cos_pitch);
        if cth.abs() > 0.1 {
            let tth = sth / cth;
            [
                p + sphi * tth * q + cphi * tth * r,
                cphi * q - sphi * r,
                (sphi * q + cphi * r) / cth,
            ]
        } else {
            [p, q, r]
        }
    }
}

impl AttitudeFilters {
    fn angles_rad(&self) -> [f32; 2] {
        fn of<F: AngleEstimator>(f: &[F; 2]) -> [f32; 2] {
            [f[0].angle_rad(), f[1].angle_rad()]
        }
        match self {
            AttitudeFilters::HighPass(f) => of(f),
            AttitudeFilters::Complementary(f) => of(f),
            AttitudeFilters::Kalman(f) => of(f),
            AttitudeFilters::DriverKalman(f) => of(f),
        }
    }

    /// One sample, both axes or neither: Euler rates (roll, pitch) in rad/s, the
    /// accelerometer in G, dt in s. The high-pass integrator uses no accelerometer; the others
    /// predict on the gyro alone in free fall (zero specific force: no gravity direction).
    fn update(
        &mut self,
        rates: [f32; 2],
        accel: [f32; 3],
        dt: f32,
    ) -> Result<[f32; 2], EstimatorError> {
        fn pair<F: AngleEstimator + Copy>(
            f: &mut [F; 2],
            rates: [f32; 2],
            tilt: Option<AccelTilt>,
            dt: f32,
        ) -> Result<[f32; 2], EstimatorError> {
            // Each filter leaves itself unchanged on its own error; both are updated as one
            // (the pair is committed only when both succeed).
            let mut next = *f;
            let [roll, pitch] = &mut next;
            let angles = match tilt {
                Some(t) => [
                    roll.update_angle(rates[0], t.roll_rad, dt)?,
                    pitch.update_angle(rates[1], t.pitch_rad, dt)?,
                ],
                None => [
                    roll.predict_angle(rates[0], dt)?,
                    pitch.predict_angle(rates[1], dt)?,
                ],
            };
            *f = next;
            Ok(angles)
        }
        let tilt = || AccelTilt::from_accel(accel[0], accel[1], accel[2]).ok();
        match self {
            AttitudeFilters::HighPass(f) => pair(f, rates, None, dt),
            AttitudeFilters::Complementary(f) => pair(f, rates, tilt(), dt),
            AttitudeFilters::Kalman(f) => pair(f, rates, tilt(), dt),
            AttitudeFilters::DriverKalman(f) => pair(f, rates, tilt(), dt),
        }
    }

    /// Both angles back to zero (the Kalman filters keep bias and covariance).
    fn reset_angles(&mut self) {
        fn zero<F: AngleEstimator>(f: &mut [F; 2]) {
            for f in f {
                let _ = f.reset_angle(0.0);
            }
        }
        match self {
            AttitudeFilters::HighPass(f) => zero(f),
            // As new: the next update starts at the accelerometer's angle.
            AttitudeFilters::Complementary(f) => {
                f.iter_mut().for_each(ComplementaryFilter::clear);
            }
            AttitudeFilters::Kalman(f) => zero(f),
            AttitudeFilters::DriverKalman(f) => zero(f),
        }
    }
}

impl PositionFilters {
    /// Both axes or neither.
    fn update(&mut self, fix: [f32; 2], accel: [f32; 2], dt_s: f32) -> Result<(), EstimatorError> {
        let mut next = *self;
        match &mut next {
            PositionFilters::LowPass(f) => {
                f[0].update(fix[0], dt_s)?;
                f[1].update(fix[1], dt_s)?;
            }
            PositionFilters::Complementary(f) => {
                f[0].update(fix[0], accel[0], dt_s)?;
                f[1].update(fix[1], accel[1], dt_s)?;
            }
            PositionFilters::Kalman(f) => {
                f[0].update(fix[0], accel[0], dt_s)?;
                f[1].update(fix[1], accel[1], dt_s)?;
            }
        }
        *self = next;
        Ok(())
    }

    /// Back to the state of `new`: no fix seen (so the first fix after a reset starts the
    /// filters, and is not differenced against a position of zero), the Kalman filter at zero
    /// with its configured initial uncertainty.
    fn reset(&mut self) {
        let zero = PositionVelocity::default();
        match self {
            PositionFilters::LowPass(f) => f.iter_mut().for_each(LowPassPositionFilter::clear),
            PositionFilters::Complementary(f) => {
                f.iter_mut().for_each(PositionComplementaryFilter::clear);
            }
            PositionFilters::Kalman(f) => f.iter_mut().for_each(|f| {
                let c = *f.config();
                let _ = f.reset(zero, c.initial_position_std_m, c.initial_velocity_std_m_s);
            }),
        }
    }

    fn estimate(&self) -> PositionEstimate {
        let [x, y]: [PositionVelocity; 2] = match self {
            PositionFilters::LowPass(f) => [f[0].estimate(), f[1].estimate()],
            PositionFilters::Complementary(f) => [f[0].estimate(), f[1].estimate()],
            PositionFilters::Kalman(f) => [f[0].estimate(), f[1].estimate()],
        };
        PositionEstimate {
            x_m: x.position_m,
            y_m: y.position_m,
            vx_m_s: x.velocity_m_s,
            vy_m_s: y.velocity_m_s,
        }
    }
}

/// What the estimation stage did with the sample's position fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct FixUse {
    /// The fix was used: the time since the previous one, s (the global loop's period).
    pub(super) dt_s: Option<f32>,
    /// A fix came and was refused (implausible, or refused by the filter): no filter saw it.
    pub(super) rejected: bool,
}

/// The filters and the estimate they give.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Estimation {
    attitude: AttitudeFilters,
    /// The sines and cosines of the attitude estimate, kept with it.
    trig: AttitudeTrig,
    vertical_speed: RegressionDerivative<3>,
    position: PositionFilters,
    /// Gravity of the global loop's configuration, m/s^2, for the tilt-derived acceleration.
    gravity_m_s2: f32,
    nominal_dt_s: f32,
    estimate: Estimate,
}

impl Estimation {
    pub(super) fn new(c: &FlightConfig) -> Result<Self, FlightError> {
        let attitude = build_attitude(&c.attitude_estimator, c.nominal_dt_s)?;
        let position = build_position(&c.position_filter)?;
        let vertical_speed =
            RegressionDerivative::new(c.height_period_s).map_err(FlightError::Estimator)?;
        let mut e = Self {
            attitude,
            trig: AttitudeTrig::of([0.0; 2]),
            vertical_speed,
            position,
            gravity_m_s2: c.global.gravity_m_s2,
            nominal_dt_s: c.nominal_dt_s,
            estimate: Estimate::default(),
        };
        e.reset();
        Ok(e)
    }

    /// Estimates back to zero, no fix seen (the Kalman attitude filters keep their bias and
    /// covariance).
    pub(super) fn reset(&mut self) {
        self.attitude.reset_angles();
        self.vertical_speed.reset();
        self.position.reset();
        let [roll_rad, pitch_rad] = self.attitude.angles_rad();
        self.trig = AttitudeTrig::of([roll_rad, pitch_rad]);
        self.estimate = Estimate {
            roll_rad,
            pitch_rad,
            position: self.position.estimate(),
            fix_age_s: f32::INFINITY,
            ..Estimate::default()
        };
    }

    pub(super) fn estimate(&self) -> &Estimate {
        &self.estimate
    }

    /// `cos(phi) cos(theta)` of the estimate: the vertical component of the body z axis (R33 of
    /// eq. 2.6), for the tilt compensation.
    pub(super) fn vertical_share(&self) -> f32 {
        self.trig.cos_roll * self.trig.cos_pitch
    }

    /// One checked sample ([`super::io::check_sample`]): the attitude pair with the Euler
    /// rates of the gyro (eq. 2.8 at the previous estimate) and the accelerometer tilt (4.10,
    /// 4.11), yaw integrating its Euler rate; a new height through the regression derivative (3
    /// samples, 4.6); a plausible fix through the position filter (time since the last fix).
    ///
    /// The attitude and height filters are updated together or not at all (an error leaves
    /// every filter as it was; within the checked ranges neither refuses). The fix comes last
    /// and alone: a fix refused here is reported, touches no filter and does not stop the rest
    /// of the sample.
    pub(super) fn update(
        &mut self,
        s: &ImuSample,
        fix: Option<&PositionFix>,
    ) -> Result<FixUse, FlightError> {
        let est = FlightError::Estimator;
        let dt = s.dt_s;
        let [ax, ay, az] = s.accel_g;
        let [roll_rate, pitch_rate, yaw_rate] = self.trig.euler_rates(s.gyro_rad_s);
        let height = match s.height_m {
            Some(h) => {
                let mut next = self.vertical_speed;
                let derivative = next.update(h).map_err(est)?;
                Some((next, h, derivative))
            }
            None => None,
        };
        let angles = self
            .attitude
            .update([roll_rate, pitch_rate], [ax, ay, az], dt)
            .map_err(est)?;

        // Committed: the attitude and height.
        let yaw_unwrapped = self.estimate.yaw_rad + yaw_rate * dt;
        let e = &mut self.estimate;
        [e.roll_rad, e.pitch_rad] = angles;
        self.trig = AttitudeTrig::of(angles);
        e.yaw_rad = wrap_pi(yaw_unwrapped);
        e.body_rate_rad_s = s.gyro_rad_s;
        if let Some((window, h, derivative)) = height {
            self.vertical_speed = window;
            e.height_m = h;
            if let Some(v) = derivative {
                e.vertical_speed_m_s = v;
            }
        }
        e.fix_age_s += dt;

        let Some(f) = fix else {
            return Ok(FixUse {
                dt_s: None,
                rejected: false,
            });
        };
        let refused = FixUse {
            dt_s: None,
            rejected: true,
        };
        if !f.is_plausible() {
            return Ok(refused);
        }
        // 4.33/4.34 give the acceleration in the heading frame (forward, left); the position
        // filters run in the earth frame, so rotate it by the yaw (the thesis only flew at yaw
        // 0, where the two agree; see docs/errata.md).
        let g = self.gravity_m_s2;
        let [a_f, a_l] = horizontal_acceleration(angles[1], angles[0], ax * g, ay * g);
        let (sin_yaw, cos_yaw) = yaw_unwrapped.sin_cos();
        let accel = [cos_yaw * a_f - sin_yaw * a_l, sin_yaw * a_f + cos_yaw * a_l];
        let dt_fix = if e.fix_age_s.is_finite() {
            e.fix_age_s.min(1.0)
        } else {
            self.nominal_dt_s
        };
        if self.position.update([f.x_m, f.y_m], accel, dt_fix).is_err() {
            return Ok(refused);
        }
        e.position = self.position.estimate();
        e.fix_age_s = 0.0;
        Ok(FixUse {
            dt_s: Some(dt_fix),
            rejected: false,
        })
    }
}
