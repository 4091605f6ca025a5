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

/// What the estimation stage did with the sample's measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Used {
    /// The fix was used: the time since the previous one, s (the global loop's period).
    pub(super) fix_dt_s: Option<f32>,
    /// A fix came and was refused (implausible, or refused by the filter): no filter saw it.
    pub(super) fix_rejected: bool,
    /// A fix came and the innovation gate refused it.
    pub(super) fix_refused: bool,
    /// A new height came and the innovation gate refused it (the prediction stood in).
    pub(super) height_refused: bool,
}

/// The height stage's result for one new reading, before it is committed.
struct HeightUpdate {
    window: RegressionDerivative<3>,
    height_m: f32,
    derivative: Option<f32>,
    /// Refused readings in a row after this one (0: accepted).
    refused_run: u32,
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
    /// The gates and their re-acquisition counts ([`FlightConfig`]).
    height_gate_m: f32,
    height_reacquire: u32,
    fix_gate_m: f32,
    fix_reacquire: u32,
    fix_timeout_s: f32,
    /// Time since the last height that entered the regression window (accepted, or the
    /// prediction standing in for a refused one), s: the prediction's horizon.
    height_since_s: f32,
    /// Time since the last accepted height, s (infinite before the first).
    height_age_s: f32,
    /// Refused heights in a row, and the last of them.
    height_refused_run: u32,
    height_candidate_m: f32,
    /// Refused fixes in a row, and the last of them.
    fix_refused_run: u32,
    fix_candidate_m: [f32; 2],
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
            height_gate_m: c.height_gate_m,
            height_reacquire: c.height_reacquire_readings,
            fix_gate_m: c.fix_gate_m,
            fix_reacquire: c.fix_reacquire_fixes,
            fix_timeout_s: c.fix_timeout_s,
            height_since_s: 0.0,
            height_age_s: f32::INFINITY,
            height_refused_run: 0,
            height_candidate_m: 0.0,
            fix_refused_run: 0,
            fix_candidate_m: [0.0; 2],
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
        self.height_since_s = 0.0;
        self.height_age_s = f32::INFINITY;
        self.height_refused_run = 0;
        self.height_candidate_m = 0.0;
        self.fix_refused_run = 0;
        self.fix_candidate_m = [0.0; 2];
    }

    /// Time since the last accepted height, s (infinite before the first).
    pub(super) fn height_age_s(&self) -> f32 {
        self.height_age_s
    }

    /// A new height `h` (m, checked) through the innovation gate and the regression, not yet
    /// committed. Once the window holds a height, a reading farther than `height_gate_m` from
    /// the prediction `h_est + v_est * t` (`t` the time since the last reading, `since_s`) is
    /// refused and the prediction enters the window in its place, so that the window keeps its
    /// one-period spacing and the vertical speed keeps updating; `height_reacquire` refused
    /// readings in a row, each within the gate of the one before, restart the window on the
    /// last (vertical speed 0 until the next reading). The gate stays closed however long the height has been stale
    /// (unlike the fixes'): a spike after a dropout is refused too, and a real change of height
    /// during it is re-acquired like any step.
    fn gate_height(&self, h: f32, since_s: f32) -> Result<HeightUpdate, FlightError> {
        let est = FlightError::Estimator;
        let e = &self.estimate;
        let gate = self.height_gate_m;
        let predicted = e.height_m + e.vertical_speed_m_s * since_s;
        let mut window = self.vertical_speed;
        if window.is_empty() || (h - predicted).abs() <= gate {
            let derivative = window.update(h).map_err(est)?;
            return Ok(HeightUpdate {
                window,
                height_m: h,
                derivative,
                refused_run: 0,
            });
        }
        let consistent = self.height_refused_run > 0 && (h - self.height_candidate_m).abs() <= gate;
        let refused_run = if consistent {
            self.height_refused_run + 1
        } else {
            1
        };
        if refused_run >= self.height_reacquire {
            // The window restarts on the reading (the vertical speed 0 until the next one).
            window.reset();
            window.update(h).map_err(est)?;
            return Ok(HeightUpdate {
                window,
                height_m: h,
                derivative: Some(0.0),
                refused_run: 0,
            });
        }
        let derivative = window.update(predicted).map_err(est)?;
        Ok(HeightUpdate {
            window,
            height_m: predicted,
            derivative,
            refused_run,
        })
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
    /// 4.11), yaw integrating its Euler rate; a new height through its innovation gate
    /// ([`Estimation::gate_height`]) and the regression derivative (3 samples, 4.6); a plausible
    /// fix through its gate (while the last fix is younger than `fix_timeout_s`: farther than
    /// `fix_gate_m` on an axis from the position plus velocity times the fix age is refused,
    /// until `fix_reacquire` consistent refusals restart the filter on the last) and the
    /// position filter (time since the last fix).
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
    ) -> Result<Used, FlightError> {
        let est = FlightError::Estimator;
        let dt = s.dt_s;
        let since_s = self.height_since_s + dt;
        let age_s = self.height_age_s + dt;
        let [ax, ay, az] = s.accel_g;
        // Eq. 2.8 at the previous estimate; the body rates themselves near the gimbal lock. The
        // gyro was checked with the sample and the sines and cosines are of the finite estimate,
        // so only the gimbal guard is left to test.
        let [roll_rate, pitch_rate, yaw_rate] = self.trig.euler_rates_or_body_checked(s.gyro_rad_s);
        let height = match s.height_m {
            Some(h) => Some((self.gate_height(h, since_s)?, h)),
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
        self.height_since_s = since_s;
        self.height_age_s = age_s;
        let mut used = Used {
            fix_dt_s: None,
            fix_rejected: false,
            fix_refused: false,
            height_refused: false,
        };
        if let Some((u, h)) = height {
            self.vertical_speed = u.window;
            e.height_m = u.height_m;
            if let Some(v) = u.derivative {
                e.vertical_speed_m_s = v;
            }
            self.height_since_s = 0.0;
            used.height_refused = u.refused_run > 0;
            if !used.height_refused {
                self.height_age_s = 0.0;
            }
            self.height_refused_run = u.refused_run;
            self.height_candidate_m = h;
        }
        e.fix_age_s += dt;

        let Some(f) = fix else {
            return Ok(used);
        };
        // Within the plausible range (checked with the sample): the gate, then only a
        // filter's own refusal of the tilt-derived acceleration is left.
        let refused = Used {
            fix_rejected: true,
            ..used
        };
        // The gate, while the last fix is recent enough to predict from.
        let gate = self.fix_gate_m;
        let p = &e.position;
        let age = e.fix_age_s;
        let outside = age <= self.fix_timeout_s
            && ((f.x_m - (p.x_m + p.vx_m_s * age)).abs() > gate
                || (f.y_m - (p.y_m + p.vy_m_s * age)).abs() > gate);
        let mut reacquire = false;
        if outside {
            let [cx, cy] = self.fix_candidate_m;
            let consistent = self.fix_refused_run > 0
                && (f.x_m - cx).abs() <= gate
                && (f.y_m - cy).abs() <= gate;
            let run = if consistent {
                self.fix_refused_run + 1
            } else {
                1
            };
            self.fix_candidate_m = [f.x_m, f.y_m];
            if run < self.fix_reacquire {
                self.fix_refused_run = run;
                return Ok(Used {
                    fix_refused: true,
                    ..refused
                });
            }
            reacquire = true;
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
        let mut position = self.position;
        if reacquire {
            // A real jump of the position (or a lasting offset): the filter restarts on it.
            position.reset();
        }
        if position.update([f.x_m, f.y_m], accel, dt_fix).is_err() {
            return Ok(refused);
        }
        self.position = position;
        self.fix_refused_run = 0;
        e.position = position_estimate(&self.position);
        e.fix_age_s = 0.0;
        Ok(Used {
            fix_dt_s: Some(dt_fix),
            ..used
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
