//! The estimation stage: roll and pitch, yaw, height and vertical speed, horizontal position;
//! one [`Estimate`] out.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::{RollPitchTrig, wrap_angle};
use quad_estimators::{AttitudePair, PositionPair, RegressionDerivative, horizontal_acceleration};

use super::config::{FlightConfig, build_attitude, build_position};
use super::io::{Estimate, FlightError, ImuSample, PositionFix};
use crate::global::PositionEstimate;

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
    attitude: AttitudePair,
    /// The sines and cosines of the attitude estimate, kept with it: the tilt compensation of
    /// this sample and the Euler rates of the next one both need them.
    trig: RollPitchTrig,
    vertical_speed: RegressionDerivative<3>,
    position: PositionPair,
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
            trig: RollPitchTrig::LEVEL,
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
        self.trig = RollPitchTrig::from_angles(roll_rad, pitch_rad);
        self.estimate = Estimate {
            roll_rad,
            pitch_rad,
            position: position_estimate(&self.position),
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

    /// One checked sample and a plausible fix ([`super::io::check_sample`]): the attitude pair with the Euler
    /// rates of the gyro (eq. 2.8 at the previous estimate) and the accelerometer tilt (4.10,
    /// 4.11), yaw integrating its Euler rate; a new height through the regression derivative (3
    /// samples, 4.6); a plausible fix through the position filter (time since the last fix).
    ///
    /// The attitude and height filters are updated together or not at all (an error leaves
    /// every filter as it was; within the checked ranges neither refuses). The fix comes last
    /// and alone: a fix refused here is reported, touches no filter and does not stop the rest
    /// of the sample.
    #[inline]
    pub(super) fn update(
        &mut self,
        s: &ImuSample,
        fix: Option<&PositionFix>,
    ) -> Result<FixUse, FlightError> {
        let est = FlightError::Estimator;
        let dt = s.dt_s;
        let [ax, ay, az] = s.accel_g;
        // Eq. 2.8 at the previous estimate; the body rates themselves near the gimbal lock. The
        // gyro was checked with the sample and the sines and cosines are of the finite estimate,
        // so only the gimbal guard is left to test.
        let [roll_rate, pitch_rate, yaw_rate] = self.trig.euler_rates_or_body_checked(s.gyro_rad_s);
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
        self.trig = RollPitchTrig::from_angles(angles[0], angles[1]);
        e.yaw_rad = wrap_angle(yaw_unwrapped);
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
        // Within the plausible range (checked with the sample): only a filter's own refusal
        // of the tilt-derived acceleration is left.
        let refused = FixUse {
            dt_s: None,
            rejected: true,
        };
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
        e.position = position_estimate(&self.position);
        e.fix_age_s = 0.0;
        Ok(FixUse {
            dt_s: Some(dt_fix),
            rejected: false,
        })
    }
}

fn position_estimate(p: &PositionPair) -> PositionEstimate {
    let [x, y] = p.estimate();
    PositionEstimate {
        x_m: x.position_m,
        y_m: y.position_m,
        vx_m_s: x.velocity_m_s,
        vy_m_s: y.velocity_m_s,
    }
}
