//! The flight step's configuration, the physical range of every field, and its validation.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::MotorMap;
use quad_estimators::{
    AngleBiasKalman, AngleBiasKalmanConfig, ArDroneKalman, ArDroneKalmanConfig, AttitudePair,
    ComplementaryFilter, HighPassGyroIntegrator, LowPassPositionFilter, MAX_POSITION_FIX_M,
    PositionComplementaryConfig, PositionComplementaryFilter, PositionKalman, PositionKalmanConfig,
    PositionPair,
};

use super::io::{FlightError, MAX_HEIGHT_M, PWM_FULL_SCALE};
use crate::global::GlobalConfig;
use crate::local::{LocalConfig, MIN_FLYING_COMMAND};

/// Which filter estimates roll and pitch (thesis 4.2; one instance per axis).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AttitudeEstimator {
    /// Gyro through a high-pass and an integrator (4.7-4.9), time constant in s: what the thesis
    /// flew. Uses no accelerometer.
    HighPass {
        /// Time constant tau, s, in `[nominal_dt_s, 1e4]` (1e4 s is a plain integral to within
        /// 1e-4 relative over an hour).
        time_constant_s: f32,
    },
    /// Complementary filter (4.12, 4.13), time constant in s.
    Complementary {
        /// Time constant tau, s, in `[nominal_dt_s, 1e4]`.
        time_constant_s: f32,
    },
    /// Textbook angle/bias Kalman filter (4.16-4.24); its fields as
    /// [`AngleBiasKalmanConfig`] documents them.
    Kalman(AngleBiasKalmanConfig),
    /// The driver's angle/bias Kalman recurrences; fields as [`ArDroneKalmanConfig`].
    DriverKalman(ArDroneKalmanConfig),
}

/// Which filter estimates the horizontal position and velocity from the fixes (thesis 4.4;
/// one instance per earth axis, updated at each fix with the time since the previous one).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PositionFilterKind {
    /// First-order low-pass on position and velocity (4.27-4.30): what the thesis flew.
    LowPass {
        /// Position time constant tau_1, s, in `[1e-3, 100]`.
        position_time_constant_s: f32,
        /// Velocity time constant tau_2, s, in `[1e-3, 100]`.
        velocity_time_constant_s: f32,
    },
    /// Complementary filter with the tilt-derived acceleration (4.31-4.34, figure 4.11).
    Complementary(PositionComplementaryConfig),
    /// Position/velocity Kalman filter with the tilt-derived acceleration (4.35-4.37).
    Kalman(PositionKalmanConfig),
}

/// Longest attitude-filter time constant, s.
const MAX_ATTITUDE_TAU_S: f32 = 1.0e4;
/// Range of the low-pass position filter's time constants, s.
const POSITION_TAU_RANGE_S: (f32, f32) = (1.0e-3, 100.0);

/// Everything [`crate::FlightController::new`] needs, with the thesis' AR.Drone values in
/// [`FlightConfig::ardrone`] (also `Default`).
///
/// Every numeric field has the physical range its doc gives; [`FlightConfig::validate`] refuses
/// a value outside it with [`FlightError::InvalidConfig`] naming the field (nested
/// configurations: [`FlightError::Local`], [`FlightError::Global`], [`FlightError::Estimator`]).
///
/// `#[non_exhaustive]`: start from [`FlightConfig::ardrone`] and set fields, so that a field
/// added later is not a breaking change.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct FlightConfig {
    /// Height and attitude loops and the mixer.
    pub local: LocalConfig,
    /// Position loop.
    pub global: GlobalConfig,
    /// Roll/pitch filter.
    pub attitude_estimator: AttitudeEstimator,
    /// Position filter.
    pub position_filter: PositionFilterKind,
    /// Nominal sample period, s, in `[dt_min_s, dt_max_s]` (5 ms: the navboard's 200 Hz).
    /// Filters precompute their coefficients for it, and the failsafe counts time in it.
    pub nominal_dt_s: f32,
    /// Period of the altimeter's new heights, s, in `[1e-3, 1]` (40 ms: 25 Hz), for the
    /// regression derivative.
    pub height_period_s: f32,
    /// Smallest accepted `dt_s`, s, in `[1e-6, 1]` and at most `dt_max_s`.
    pub dt_min_s: f32,
    /// Largest accepted `dt_s`, s, in `[dt_min_s, 1]`. Default 0.02 s (4 navboard periods): a
    /// sample reporting a longer time is refused like one reporting 0. The step integrates the
    /// gyro, the PIDs and the filters over the reported `dt_s`, and the high-pass attitude
    /// estimate forgets a wrong angle only over its time constant: a run of samples reporting
    /// 50 ms while they come every 5 ms turned the attitude estimate by ten times their
    /// rotation (the fault Monte Carlo's worst hover).
    pub dt_max_s: f32,
    /// Roll and pitch set points are clamped to this, rad, in `(0, 1.2]` (the driver: 12
    /// degrees).
    pub max_tilt_setpoint_rad: f32,
    /// Positive height set points are clamped to `[height_min_m, height_max_m]` (the driver:
    /// 40..600 cm); m, in `(0, height_max_m]`.
    pub height_min_m: f32,
    /// See `height_min_m`; m, in `[height_min_m, MAX_HEIGHT_M]` (the altimeter's range).
    pub height_max_m: f32,
    /// Motor command map (counts to motor shaft speed). Its command range must lie within the
    /// PWM range `0..=PWM_FULL_SCALE`: a map reaching outside it is refused.
    pub motor_map: MotorMap<f32>,
    /// First command of the take-off ramp, counts, in `[MIN_FLYING_COMMAND, PWM_FULL_SCALE]`
    /// (about 0xff for a reliable spin-up).
    pub spin_up_command: f32,
    /// Duration of the take-off ramp from `spin_up_command` to the hover speed, s, in
    /// `(0, 60]`.
    pub takeoff_ramp_s: f32,
    /// Fastest rise of the internal height reference, m/s, in `(0, 10]`.
    pub climb_rate_m_s: f32,
    /// Fastest fall of the internal height reference, m/s, in `(0, 10]`.
    pub descent_rate_m_s: f32,
    /// While landing, the motors stop once the height estimate is below this, m, in
    /// `[0, height_max_m]` (the sonar is not valid below about 0.26 m).
    pub landing_cutoff_m: f32,
    /// After this many rejected samples in a row while the motors run, the failsafe starts;
    /// in `[1, 10_000]`.
    pub failsafe_after_rejected: u32,
    /// Failsafe descent: all four motors at the speed that gives this fraction of the hover
    /// thrust (speed `sqrt(fraction) * hover`), in `(0, 1]`.
    pub failsafe_thrust_fraction: f32,
    /// Failsafe descent duration, s, in `[0, 60]` (counted in `nominal_dt_s` per rejected
    /// sample), then motors off.
    pub failsafe_descent_s: f32,
    /// A position set point is flown only while the last fix is younger than this, s, in
    /// `(0, 60]`; otherwise the tilt references are zero (hold level), and the output reports
    /// [`crate::Faults::position_stale`].
    pub fix_timeout_s: f32,
    /// Innovation gate of the altimeter, m, in `[0.01, MAX_HEIGHT_M]` (`MAX_HEIGHT_M` never
    /// refuses): a new height farther than this from the prediction (the height estimate plus
    /// the vertical speed times the time since the last height) is refused, and the prediction
    /// stands in for it. Default 0.3 m: a spike to the sonar's 6 m ceiling, or to its 0.26 m
    /// floor from above 0.56 m, is refused, while between two heights (40 ms) the drone moves a
    /// few centimetres at most.
    pub height_gate_m: f32,
    /// Re-acquisition of the altimeter: this many refused heights in a row, each within
    /// `height_gate_m` of the one before (a real step, such as flying over a table, or a
    /// persistent offset, not a scatter of spikes), and the last is accepted: the height and
    /// its regression restart from it (vertical speed 0). In `[1, 1000]`; default 5 (0.2 s at
    /// 25 Hz).
    pub height_reacquire_readings: u32,
    /// Innovation gate of the position fixes, m per earth axis, in `[0.01, MAX_POSITION_FIX_M]`:
    /// a fix farther than this on either axis from the prediction (the position estimate plus
    /// its velocity times the fix age) is refused, no filter sees it. Applied only while the
    /// last fix is younger than `fix_timeout_s` (an older prediction is not trusted: the next
    /// plausible fix is taken as it is). Default 0.2 m: about 8 standard deviations of the
    /// Kinect's measured noise (0.026 m), below the 0.3 m outliers of the issue's fault
    /// catalogue.
    pub fix_gate_m: f32,
    /// Re-acquisition of the fixes: this many refused fixes in a row, each within
    /// `fix_gate_m` of the one before on both axes, and the last restarts the position filter
    /// on it. In `[1, 1000]`; default 5 (1/6 s at 30 Hz).
    pub fix_reacquire_fixes: u32,
    /// In closed-loop flight, no accepted height for longer than this, s, in `(0, 60]`, makes
    /// the height stale ([`crate::Faults::height_stale`]): the thrust is held at hover (tilt
    /// compensated) while the attitude and position loops fly on. Default 0.5 s (12 heights at
    /// 25 Hz).
    pub height_timeout_s: f32,
    /// How long a stale sensor is held before the descent starts, s, in `[0, 60]`: the height
    /// after `height_timeout_s + stale_hold_s` descends open loop on thrust
    /// (`failsafe_thrust_fraction` of hover, `failsafe_descent_s`, then motors off); the
    /// position after `fix_timeout_s + stale_hold_s` lands closed loop. Default 2 s.
    pub stale_hold_s: f32,
    /// Motor fault detection: roll or pitch off its reference by more than this, rad, in
    /// `(0, pi]`, while the mixer limits a channel (roll, pitch or yaw), for longer than
    /// `motor_fault_s`. Default 0.35 rad (20 degrees): above the 12 degree tilt set point limit,
    /// so a healthy drone in flight does not reach it.
    pub motor_fault_attitude_error_rad: f32,
    /// See `motor_fault_attitude_error_rad`; s, in `(0, 10]`. Default 0.05 s: the identified
    /// AR.Drone tilts about 80 degrees within 0.2 s of losing a motor, so a longer wait sees the
    /// flip rather than prevents it.
    pub motor_fault_s: f32,
    /// After a motor fault the controller lands giving up yaw, and stops the motors once the
    /// height estimate is below this, m, in `[0, height_max_m]` (at once if it already is).
    /// Default 1 m: a drop from there is what the hull takes (4.4 m/s), a flip from higher
    /// is not.
    pub motor_fault_cutoff_m: f32,
}

impl FlightConfig {
    /// The thesis' AR.Drone 1: [`LocalConfig::ardrone`], [`GlobalConfig::ardrone`], the
    /// high-pass gyro integrator with tau = 2 s (the filter the thesis flew), the low-pass position
    /// filter (tau_1 = 0.05 s, tau_2 = 0.1 s), 200 Hz samples, 25 Hz heights, dt accepted in
    /// [0.1 ms, 20 ms], 12 degree tilt and 0.4..6 m height set points (the driver's limits),
    /// spin-up at 255 counts ramping to hover in 1 s, climb 0.5 m/s, descent 0.3 m/s, landing
    /// cut-off 0.3 m, failsafe after 40 rejected samples (0.2 s) with 90 % hover thrust for
    /// 3 s, fix timeout 0.5 s; innovation gates 0.3 m (height) and 0.2 m (fixes) with
    /// re-acquisition after 5 consistent refusals, height timeout 0.5 s, stale sensors held
    /// 2 s before descending; a motor fault after 0.05 s of 20 degrees attitude error with a
    /// limited mixer, motors off after it below 1 m.
    ///
    /// # Example
    /// ```
    /// use quad_control::FlightConfig;
    /// assert!(FlightConfig::ardrone().validate().is_ok());
    /// ```
    #[must_use]
    pub fn ardrone() -> Self {
        Self {
            local: LocalConfig::ardrone(),
            global: GlobalConfig::ardrone(),
            attitude_estimator: AttitudeEstimator::HighPass {
                time_constant_s: 2.0,
            },
            position_filter: PositionFilterKind::LowPass {
                position_time_constant_s: 0.05,
                velocity_time_constant_s: 0.1,
            },
            nominal_dt_s: 0.005,
            height_period_s: 0.04,
            dt_min_s: 1e-4,
            dt_max_s: 0.02,
            max_tilt_setpoint_rad: 12.0f32.to_radians(),
            height_min_m: 0.4,
            height_max_m: 6.0,
            motor_map: MotorMap::thesis(),
            spin_up_command: 255.0,
            takeoff_ramp_s: 1.0,
            climb_rate_m_s: 0.5,
            descent_rate_m_s: 0.3,
            landing_cutoff_m: 0.3,
            failsafe_after_rejected: 40,
            failsafe_thrust_fraction: 0.9,
            failsafe_descent_s: 3.0,
            fix_timeout_s: 0.5,
            height_gate_m: 0.3,
            height_reacquire_readings: 5,
            fix_gate_m: 0.2,
            fix_reacquire_fixes: 5,
            height_timeout_s: 0.5,
            stale_hold_s: 2.0,
            motor_fault_attitude_error_rad: 0.35,
            motor_fault_s: 0.05,
            motor_fault_cutoff_m: 1.0,
        }
    }

    /// Checks every field against the range its doc gives, and builds the filters once so
    /// that their own parameters are checked too (whichever estimator is selected).
    ///
    /// # Errors
    /// [`FlightError::InvalidConfig`] naming the first field out of range, or the nested
    /// configuration's error.
    pub fn validate(&self) -> Result<(), FlightError> {
        self.local.validate().map_err(FlightError::Local)?;
        self.global.validate().map_err(FlightError::Global)?;
        let map = self.motor_map;
        if map.validate().is_err()
            || !(map.command_min >= 0.0 && map.command_max <= f32::from(PWM_FULL_SCALE))
        {
            return Err(FlightError::InvalidConfig { field: "motor_map" });
        }
        // `lo <= x <= hi` is false for NaN, so one compare pair also refuses it.
        let within = |x: f32, lo: f32, hi: f32| x >= lo && x <= hi;
        let above = |x: f32, lo: f32, hi: f32| x > lo && x <= hi;
        let pwm = f32::from(PWM_FULL_SCALE);
        let checks: [(bool, &'static str); 25] = [
            (within(self.dt_min_s, 1e-6, 1.0), "dt_min_s"),
            (within(self.dt_max_s, self.dt_min_s, 1.0), "dt_max_s"),
            (
                within(self.nominal_dt_s, self.dt_min_s, self.dt_max_s),
                "nominal_dt_s",
            ),
            (within(self.height_period_s, 1e-3, 1.0), "height_period_s"),
            (
                above(self.max_tilt_setpoint_rad, 0.0, 1.2),
                "max_tilt_setpoint_rad",
            ),
            (within(self.height_max_m, 0.0, MAX_HEIGHT_M), "height_max_m"),
            (
                above(self.height_min_m, 0.0, self.height_max_m),
                "height_min_m",
            ),
            (
                within(self.spin_up_command, MIN_FLYING_COMMAND, pwm),
                "spin_up_command",
            ),
            (above(self.takeoff_ramp_s, 0.0, 60.0), "takeoff_ramp_s"),
            (above(self.climb_rate_m_s, 0.0, 10.0), "climb_rate_m_s"),
            (above(self.descent_rate_m_s, 0.0, 10.0), "descent_rate_m_s"),
            (
                within(self.landing_cutoff_m, 0.0, self.height_max_m),
                "landing_cutoff_m",
            ),
            (
                (1..=10_000).contains(&self.failsafe_after_rejected),
                "failsafe_after_rejected",
            ),
            (
                above(self.failsafe_thrust_fraction, 0.0, 1.0),
                "failsafe_thrust_fraction",
            ),
            (
                within(self.failsafe_descent_s, 0.0, 60.0),
                "failsafe_descent_s",
            ),
            (above(self.fix_timeout_s, 0.0, 60.0), "fix_timeout_s"),
            (
                within(self.height_gate_m, 0.01, MAX_HEIGHT_M),
                "height_gate_m",
            ),
            (
                (1..=1000).contains(&self.height_reacquire_readings),
                "height_reacquire_readings",
            ),
            (
                within(self.fix_gate_m, 0.01, MAX_POSITION_FIX_M),
                "fix_gate_m",
            ),
            (
                (1..=1000).contains(&self.fix_reacquire_fixes),
                "fix_reacquire_fixes",
            ),
            (above(self.height_timeout_s, 0.0, 60.0), "height_timeout_s"),
            (within(self.stale_hold_s, 0.0, 60.0), "stale_hold_s"),
            (
                above(
                    self.motor_fault_attitude_error_rad,
                    0.0,
                    core::f32::consts::PI,
                ),
                "motor_fault_attitude_error_rad",
            ),
            (above(self.motor_fault_s, 0.0, 10.0), "motor_fault_s"),
            (
                within(self.motor_fault_cutoff_m, 0.0, self.height_max_m),
                "motor_fault_cutoff_m",
            ),
        ];
        for (ok, field) in checks {
            if !ok {
                return Err(FlightError::InvalidConfig { field });
            }
        }
        self.check_filters()
    }

    /// The filter parameters: the time constants against their ranges, then each filter built
    /// for `nominal_dt_s` (its constructor checks the rest).
    fn check_filters(&self) -> Result<(), FlightError> {
        let bad = |field| Err(FlightError::InvalidConfig { field });
        let tau_ok = |t: f32| t >= self.nominal_dt_s && t <= MAX_ATTITUDE_TAU_S;
        let (lo, hi) = POSITION_TAU_RANGE_S;
        match self.attitude_estimator {
            AttitudeEstimator::HighPass { time_constant_s }
            | AttitudeEstimator::Complementary { time_constant_s }
                if !tau_ok(time_constant_s) =>
            {
                return bad("attitude_estimator.time_constant_s");
            }
            _ => {}
        }
        if let PositionFilterKind::LowPass {
            position_time_constant_s: p,
            velocity_time_constant_s: v,
        } = self.position_filter
        {
            if !(p >= lo && p <= hi) {
                return bad("position_filter.position_time_constant_s");
            }
            if !(v >= lo && v <= hi) {
                return bad("position_filter.velocity_time_constant_s");
            }
        }
        build_attitude(&self.attitude_estimator, self.nominal_dt_s)?;
        build_position(&self.position_filter)?;
        Ok(())
    }
}

impl Default for FlightConfig {
    fn default() -> Self {
        Self::ardrone()
    }
}

/// The roll and pitch filters of a configuration, for samples of period `dt` (s).
pub(super) fn build_attitude(
    kind: &AttitudeEstimator,
    dt: f32,
) -> Result<AttitudePair, FlightError> {
    let est = FlightError::Estimator;
    Ok(match *kind {
        AttitudeEstimator::HighPass { time_constant_s } => AttitudePair::HighPass(
            [HighPassGyroIntegrator::with_sample_period(time_constant_s, dt).map_err(est)?; 2],
        ),
        AttitudeEstimator::Complementary { time_constant_s } => AttitudePair::Complementary(
            [ComplementaryFilter::with_sample_period(time_constant_s, dt).map_err(est)?; 2],
        ),
        AttitudeEstimator::Kalman(c) => {
            AttitudePair::Kalman([AngleBiasKalman::with_sample_period(c, dt).map_err(est)?; 2])
        }
        AttitudeEstimator::DriverKalman(c) => {
            AttitudePair::ArDrone([ArDroneKalman::with_sample_period(c, dt).map_err(est)?; 2])
        }
    })
}

/// The x and y position filters of a configuration.
pub(super) fn build_position(kind: &PositionFilterKind) -> Result<PositionPair, FlightError> {
    let est = FlightError::Estimator;
    Ok(match *kind {
        PositionFilterKind::LowPass {
            position_time_constant_s,
            velocity_time_constant_s,
        } => PositionPair::LowPass(
            [LowPassPositionFilter::new(position_time_constant_s, velocity_time_constant_s)
                .map_err(est)?; 2],
        ),
        PositionFilterKind::Complementary(c) => {
            PositionPair::Complementary([PositionComplementaryFilter::new(c).map_err(est)?; 2])
        }
        PositionFilterKind::Kalman(c) => {
            PositionPair::Kalman([PositionKalman::new(c).map_err(est)?; 2])
        }
    })
}
