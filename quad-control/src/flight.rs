//! `FlightController`: the per-sample composition (estimators, PIDs, mixer) that the simulator,
//! the Rust user and the C ABI all call.

use core::fmt;

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::MotorMap;
use quad_estimators::{
    AccelTilt, AngleBiasKalman, AngleBiasKalmanConfig, AngleEstimator, ArDroneKalman,
    ArDroneKalmanConfig, ComplementaryFilter, EstimatorError, HighPassGyroIntegrator,
    LowPassPositionFilter, PositionComplementaryConfig, PositionComplementaryFilter,
    PositionKalman, PositionKalmanConfig, PositionVelocity, RegressionDerivative,
    horizontal_acceleration,
};

use crate::global::{GlobalConfig, GlobalController, GlobalError, PositionEstimate, TiltReference};
use crate::local::{
    LocalConfig, LocalController, LocalError, LocalEstimate, LocalSetpoint, MIN_FLYING_COMMAND,
};
use crate::mixer::{ChannelCommand, ChannelLimits};
use crate::util::{all_finite, clamp_f, clamp_ordered, map4, wrap_pi};

/// Largest accepted gyro rate magnitude, rad/s (the AR.Drone's gyro reads +-2000 deg/s = 35 rad/s).
const MAX_GYRO_RAD_S: f32 = 100.0;
/// Largest accepted accelerometer magnitude per axis, G.
const MAX_ACCEL_G: f32 = 100.0;
/// Largest accepted height magnitude, m (the sonar reads up to about 6 m).
const MAX_HEIGHT_M: f32 = 100.0;

/// Full scale of the motor board's 9-bit PWM command.
pub const PWM_FULL_SCALE: u16 = 511;

/// Which filter estimates roll and pitch (thesis 4.2; one instance per axis).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AttitudeEstimator {
    /// Gyro through a high-pass and an integrator (4.7-4.9), time constant in s: what the thesis
    /// flew. Uses no accelerometer.
    HighPass {
        /// Time constant tau, s, > 0.
        time_constant_s: f32,
    },
    /// Complementary filter (4.12, 4.13), time constant in s.
    Complementary {
        /// Time constant tau, s, > 0.
        time_constant_s: f32,
    },
    /// Textbook angle/bias Kalman filter (4.16-4.24).
    Kalman(AngleBiasKalmanConfig),
    /// The driver's angle/bias Kalman recurrences.
    DriverKalman(ArDroneKalmanConfig),
}

/// Which filter estimates the horizontal position and velocity from the fixes (thesis 4.4;
/// one instance per earth axis, updated at each fix with the time since the previous one).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PositionFilterKind {
    /// First-order low-pass on position and velocity (4.27-4.30): what the thesis flew.
    LowPass {
        /// Position time constant tau_1, s, > 0.
        position_time_constant_s: f32,
        /// Velocity time constant tau_2, s, > 0.
        velocity_time_constant_s: f32,
    },
    /// Complementary filter with the tilt-derived acceleration (4.31-4.34, figure 4.11).
    Complementary(PositionComplementaryConfig),
    /// Position/velocity Kalman filter with the tilt-derived acceleration (4.35-4.37).
    Kalman(PositionKalmanConfig),
}

/// Everything [`FlightController::new`] needs, with the thesis' AR.Drone values in
/// [`FlightConfig::ardrone`] (also `Default`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightConfig {
    /// Height and attitude loops and the mixer.
    pub local: LocalConfig,
    /// Position loop.
    pub global: GlobalConfig,
    /// Roll/pitch filter.
    pub attitude_estimator: AttitudeEstimator,
    /// Position filter.
    pub position_filter: PositionFilterKind,
    /// Nominal sample period, s (5 ms: the navboard's 200 Hz). Filters precompute their
    /// coefficients for it, and the failsafe counts time in it.
    pub nominal_dt_s: f32,
    /// Period of the altimeter's new heights, s (40 ms: 25 Hz), for the regression derivative.
    pub height_period_s: f32,
    /// Samples with `dt_s` outside `[dt_min_s, dt_max_s]` are rejected. `dt_min_s > 0`.
    pub dt_min_s: f32,
    /// Largest accepted `dt_s`, s (default 0.1 s).
    pub dt_max_s: f32,
    /// Roll and pitch set points are clamped to this, rad (the driver: 12 degrees).
    pub max_tilt_setpoint_rad: f32,
    /// Positive height set points are clamped to `[height_min_m, height_max_m]` (the driver:
    /// 40..600 cm).
    pub height_min_m: f32,
    /// See `height_min_m`.
    pub height_max_m: f32,
    /// Motor command map (counts to motor shaft speed). Its command range must lie within the
    /// PWM range `0..=PWM_FULL_SCALE` (0..511): a map reaching outside it is refused.
    pub motor_map: MotorMap<f32>,
    /// First command of the take-off ramp, counts (about 0xff for a reliable spin-up).
    pub spin_up_command: f32,
    /// Duration of the take-off ramp from `spin_up_command` to the hover speed, s.
    pub takeoff_ramp_s: f32,
    /// Fastest rise of the internal height reference, m/s (take-off and set-point steps up).
    pub climb_rate_m_s: f32,
    /// Fastest fall of the internal height reference, m/s (landing and set-point steps down).
    pub descent_rate_m_s: f32,
    /// While landing, the motors stop once the height estimate is below this, m (the sonar is
    /// not valid below about 0.26 m).
    pub landing_cutoff_m: f32,
    /// After this many rejected samples in a row while the motors run, the failsafe starts.
    pub failsafe_after_rejected: u32,
    /// Failsafe descent: all four motors at the speed that gives this fraction of the hover
    /// thrust (speed `sqrt(fraction) * hover`), in (0, 1].
    pub failsafe_thrust_fraction: f32,
    /// Failsafe descent duration, s (counted in `nominal_dt_s` per rejected sample), then motors
    /// off.
    pub failsafe_descent_s: f32,
    /// A position set point is flown only while the last fix is younger than this, s; otherwise
    /// the tilt references are zero (hold level).
    pub fix_timeout_s: f32,
}

impl FlightConfig {
    /// The thesis' AR.Drone 1: [`LocalConfig::ardrone`], [`GlobalConfig::ardrone`], the
    /// high-pass gyro integrator with tau = 2 s (the filter the thesis flew), the low-pass position
    /// filter (tau_1 = 0.05 s, tau_2 = 0.1 s), 200 Hz samples, 25 Hz heights, dt accepted in
    /// [0.1 ms, 100 ms], 12 degree tilt and 0.4..6 m height set points (the driver's limits),
    /// spin-up at 255 counts ramping to hover in 1 s, climb 0.5 m/s, descent 0.3 m/s, landing
    /// cut-off 0.3 m, failsafe after 40 rejected samples (0.2 s) with 90 % hover thrust for
    /// 3 s, fix timeout 0.5 s.
    ///
    /// # Example
    /// ```
    /// use quad_control::FlightConfig;
    /// assert!(FlightConfig::ardrone().validate().is_ok());
    /// ```
    #[must_use]
    #[inline(never)]
    #[cold]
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
            dt_max_s: 0.1,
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
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`FlightError::InvalidConfig`] naming the field, or the nested error.
    #[inline(never)]
    #[cold]
    pub fn validate(&self) -> Result<(), FlightError> {
        self.local.validate().map_err(FlightError::Local)?;
        self.global.validate().map_err(FlightError::Global)?;
        let map = self.motor_map;
        if map.validate().is_err()
            || !(map.command_min >= 0.0 && map.command_max <= f32::from(PWM_FULL_SCALE))
        {
            return Err(FlightError::InvalidConfig { field: "motor_map" });
        }
        let pos = |x: f32| x.is_finite() && x > 0.0;
        let bad = |field| Err(FlightError::InvalidConfig { field });
        let checks: [(bool, &'static str); 15] = [
            (pos(self.nominal_dt_s), "nominal_dt_s"),
            (pos(self.height_period_s), "height_period_s"),
            (pos(self.dt_min_s), "dt_min_s"),
            (
                pos(self.dt_max_s) && self.dt_max_s >= self.dt_min_s,
                "dt_max_s",
            ),
            (
                pos(self.max_tilt_setpoint_rad) && self.max_tilt_setpoint_rad <= 1.2,
                "max_tilt_setpoint_rad",
            ),
            (pos(self.height_min_m), "height_min_m"),
            (
                pos(self.height_max_m) && self.height_max_m >= self.height_min_m,
                "height_max_m",
            ),
            (
                self.spin_up_command.is_finite()
                    && self.spin_up_command >= MIN_FLYING_COMMAND
                    && self.spin_up_command <= f32::from(PWM_FULL_SCALE),
                "spin_up_command",
            ),
            (pos(self.takeoff_ramp_s), "takeoff_ramp_s"),
            (pos(self.climb_rate_m_s), "climb_rate_m_s"),
            (pos(self.descent_rate_m_s), "descent_rate_m_s"),
            (
                self.landing_cutoff_m.is_finite() && self.landing_cutoff_m >= 0.0,
                "landing_cutoff_m",
            ),
            (
                pos(self.failsafe_thrust_fraction) && self.failsafe_thrust_fraction <= 1.0,
                "failsafe_thrust_fraction",
            ),
            (
                self.failsafe_descent_s.is_finite() && self.failsafe_descent_s >= 0.0,
                "failsafe_descent_s",
            ),
            (pos(self.fix_timeout_s), "fix_timeout_s"),
        ];
        for (ok, field) in checks {
            if !ok {
                return bad(field);
            }
        }
        if self.failsafe_after_rejected == 0 {
            return bad("failsafe_after_rejected");
        }
        Ok(())
    }
}

impl Default for FlightConfig {
    fn default() -> Self {
        Self::ardrone()
    }
}

/// One calibrated navboard sample, in SI units except the accelerometer (G, as the AR.Drone 1
/// driver reports it). Body frame x forward, y left, z up.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuSample {
    /// Gyro (p, q, r): roll right +, pitch nose-down +, yaw left +, rad/s.
    pub gyro_rad_s: [f32; 3],
    /// Accelerometer specific force (x, y, z), G (`z = +1` when level). For the AR.Drone 2
    /// (m/s^2, z about -9.81 when level) divide by -9.81 first.
    pub accel_g: [f32; 3],
    /// Altimeter height above ground, m (the driver's cm / 100).
    pub height_m: f32,
    /// `true` when `height_m` is a new altimeter reading (the driver's `h_meas`).
    pub new_height: bool,
    /// Time since the previous sample, s.
    pub dt_s: f32,
}

/// A horizontal position fix (camera, Kinect) in the earth frame, m.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PositionFix {
    /// Earth x, m.
    pub x_m: f32,
    /// Earth y, m.
    pub y_m: f32,
}

/// The set points of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SetPoints {
    /// Height above ground, m. `<= 0` means motors off (as in the driver): from the ground the
    /// motors stay off; in flight the controller lands first (controlled descent). Positive
    /// values are clamped to `[height_min_m, height_max_m]`.
    pub height_m: f32,
    /// Roll, rad (right side down +), clamped to `max_tilt_setpoint_rad`. Ignored while a
    /// position set point is flown.
    pub roll_rad: f32,
    /// Pitch, rad (nose down +), clamped likewise; ignored while a position set point is flown.
    pub pitch_rad: f32,
    /// Yaw, rad (counter-clockwise from above +), absolute.
    pub yaw_rad: f32,
    /// Earth-frame position set point (x, y in m): when `Some`, the global loop commands roll and
    /// pitch at the rate of the position fixes.
    pub position_m: Option<[f32; 2]>,
}

/// What the controller is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum FlightMode {
    /// Motors stopped (command 0); estimators run.
    #[default]
    MotorsOff,
    /// Take-off ramp: thrust ramps open loop from the spin-up command to hover while the
    /// attitude loops run; then hands over bumplessly to [`FlightMode::Flying`].
    TakeOff,
    /// Closed loop on all four channels.
    Flying,
    /// Controlled descent at `descent_rate_m_s`, then motors off below `landing_cutoff_m`.
    Landing,
    /// Too many rejected samples: open-loop descent at a fixed fraction of hover thrust for
    /// `failsafe_descent_s`, then motors off. A valid sample switches to a closed-loop
    /// [`FlightMode::Landing`] that positive height set points do not interrupt; after a
    /// failsafe, a new take-off needs a height set point `<= 0` first.
    Failsafe,
}

/// The state estimate, as telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// Roll, rad.
    pub roll_rad: f32,
    /// Pitch, rad.
    pub pitch_rad: f32,
    /// Yaw, rad, wrapped to (-pi, pi].
    pub yaw_rad: f32,
    /// Body rates (gyro), rad/s.
    pub body_rate_rad_s: [f32; 3],
    /// Height, m (last altimeter reading).
    pub height_m: f32,
    /// Vertical speed from the regression over the last 3 heights, m/s.
    pub vertical_speed_m_s: f32,
    /// Filtered horizontal position and velocity (earth frame).
    pub position: PositionEstimate,
    /// Time since the last accepted position fix, s (infinite before the first).
    pub fix_age_s: f32,
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightOutput {
    /// Motor commands as fractions 0..1 of full scale (the driver's threaded wrapper format,
    /// `pwm = fraction * 511`), motors front-left, front-right, rear-right, rear-left.
    pub motor_fraction: [f32; 4],
    /// Motor commands as 9-bit PWM counts 0..511, same order (`round(fraction * 511)`).
    pub motor_pwm: [u16; 4],
    /// Commanded motor shaft speeds, rad/s (0 when off), same order.
    pub motor_speed_rad_s: [f32; 4],
    /// Mode after this step.
    pub mode: FlightMode,
    /// Estimates after this step.
    pub estimate: Estimate,
    /// The set points the local loop flew in this step: exactly the [`LocalSetpoint`] the
    /// height and attitude PIDs were given (see [`FlightController::reference`] for each mode).
    pub reference: LocalSetpoint,
    /// Which mixer channels were limited in the last closed-loop step.
    pub limits: ChannelLimits,
    /// `true` if a position fix came with this sample but was not finite and was dropped (the
    /// rest of the sample was used).
    pub fix_rejected: bool,
    /// Rejected samples in a row, up to and including this one (0 after an accepted sample).
    pub rejected_in_a_row: u32,
}

/// Why a sample (or a configuration) was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FlightError {
    /// A configuration field is out of range.
    InvalidConfig {
        /// The field's name.
        field: &'static str,
    },
    /// The local controller's configuration or step failed.
    Local(LocalError),
    /// The global controller's configuration or step failed.
    Global(GlobalError),
    /// An estimator rejected its configuration or the sample.
    Estimator(EstimatorError),
    /// A gyro, accelerometer or height value is NaN or infinite.
    NonFiniteSample,
    /// `dt_s` is outside `[dt_min_s, dt_max_s]` (or NaN).
    DtOutOfRange,
    /// A sample value is outside what the sensors can report: |gyro| > 100 rad/s,
    /// |accelerometer| > 100 G, or |height| > 100 m.
    SampleOutOfRange,
    /// A set point is NaN or infinite.
    NonFiniteSetPoint,
}

impl fmt::Display for FlightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FlightError::InvalidConfig { field } => {
                write!(f, "invalid flight configuration: `{field}`")
            }
            FlightError::Local(e) => write!(f, "local controller: {e}"),
            FlightError::Global(e) => write!(f, "global controller: {e}"),
            FlightError::Estimator(e) => write!(f, "estimator: {e}"),
            FlightError::NonFiniteSample => f.write_str("sample has a NaN or infinite value"),
            FlightError::DtOutOfRange => f.write_str("sample dt is outside the accepted range"),
            FlightError::SampleOutOfRange => {
                f.write_str("sample value is outside the physical range of the sensors")
            }
            FlightError::NonFiniteSetPoint => f.write_str("set point is NaN or infinite"),
        }
    }
}

impl core::error::Error for FlightError {}

/// A rejected step: why, and what to send to the motors anyway.
///
/// `output` holds the last valid motor command (unchanged estimates, `rejected_in_a_row`
/// counted up) until `failsafe_after_rejected` samples in a row were rejected while the motors
/// ran; from then on it holds the failsafe descent command, and after `failsafe_descent_s` zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rejected {
    /// Why the sample was rejected.
    pub error: FlightError,
    /// What to send to the motors.
    pub output: FlightOutput,
}

impl fmt::Display for Rejected {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "sample rejected ({} in a row): {}",
            self.output.rejected_in_a_row, self.error
        )
    }
}

impl core::error::Error for Rejected {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        Some(&self.error)
    }
}

/// The scalars of [`FlightConfig`] the step needs (the loops keep their own configuration).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Settings {
    nominal_dt_s: f32,
    dt_min_s: f32,
    dt_max_s: f32,
    max_tilt_setpoint_rad: f32,
    height_min_m: f32,
    height_max_m: f32,
    takeoff_ramp_s: f32,
    climb_rate_m_s: f32,
    descent_rate_m_s: f32,
    landing_cutoff_m: f32,
    failsafe_after_rejected: u32,
    failsafe_thrust_fraction: f32,
    failsafe_descent_s: f32,
    fix_timeout_s: f32,
    /// The motor map as `counts = command_min + (speed - speed_at_min) * counts_per_rad_s`
    /// within `command_min..=command_max` (inside `0..=PWM_FULL_SCALE`, validated), derived
    /// once from [`MotorMap`] (whose checked functions validate on every call).
    command_min: f32,
    command_max: f32,
    speed_at_min_rad_s: f32,
    counts_per_rad_s: f32,
    /// Motor speed of `spin_up_command`, rad/s.
    spin_up_speed_rad_s: f32,
}

impl Settings {
    /// The settings of a validated configuration, with the motor map's linear coefficients
    /// derived.
    fn new(c: &FlightConfig) -> Result<Self, FlightError> {
        let m = c.motor_map;
        let bad = |_| FlightError::InvalidConfig { field: "motor_map" };
        let lo = m
            .motor_speed_rad_s_from_command(m.command_min)
            .map_err(bad)?;
        let hi = m
            .motor_speed_rad_s_from_command(m.command_max)
            .map_err(bad)?;
        let spin_up_speed_rad_s = m
            .saturating_motor_speed_rad_s_from_command(c.spin_up_command)
            .map_err(bad)?
            .0;
        Ok(Self {
            nominal_dt_s: c.nominal_dt_s,
            dt_min_s: c.dt_min_s,
            dt_max_s: c.dt_max_s,
            max_tilt_setpoint_rad: c.max_tilt_setpoint_rad,
            height_min_m: c.height_min_m,
            height_max_m: c.height_max_m,
            takeoff_ramp_s: c.takeoff_ramp_s,
            climb_rate_m_s: c.climb_rate_m_s,
            descent_rate_m_s: c.descent_rate_m_s,
            landing_cutoff_m: c.landing_cutoff_m,
            failsafe_after_rejected: c.failsafe_after_rejected,
            failsafe_thrust_fraction: c.failsafe_thrust_fraction,
            failsafe_descent_s: c.failsafe_descent_s,
            fix_timeout_s: c.fix_timeout_s,
            command_min: m.command_min,
            command_max: m.command_max,
            speed_at_min_rad_s: lo,
            counts_per_rad_s: (m.command_max - m.command_min) / (hi - lo),
            spin_up_speed_rad_s,
        })
    }
}

/// The roll and pitch filters, one variant per [`AttitudeEstimator`], the pair stored together
/// so that a step dispatches once on the filter kind (not once per call and angle) and calls
/// the concrete filter's methods directly.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Attitude {
    HighPass([HighPassGyroIntegrator; 2]),
    Complementary([ComplementaryFilter; 2]),
    Kalman([AngleBiasKalman; 2]),
    ArDrone([ArDroneKalman; 2]),
}

impl Attitude {
    /// Roll and pitch, rad.
    #[inline]
    fn angles_rad(&self) -> [f32; 2] {
        fn of<F: AngleEstimator>(f: &[F; 2]) -> [f32; 2] {
            [f[0].angle_rad(), f[1].angle_rad()]
        }
        match self {
            Attitude::HighPass(f) => of(f),
            Attitude::Complementary(f) => of(f),
            Attitude::Kalman(f) => of(f),
            Attitude::ArDrone(f) => of(f),
        }
    }

    /// One sample, in place: Euler rates (roll, pitch) in rad/s, the accelerometer's
    /// `[ax, ay, az]` in G, dt in s. The high-pass integrator uses no accelerometer (the two
    /// atan2 are skipped); the others predict on the gyro alone in free fall (zero specific
    /// force: no gravity direction). Atomic: on an error both filters are as they were (each
    /// filter leaves itself unchanged on its own error; the roll filter is restored from a copy
    /// if the pitch filter fails).
    #[inline]
    fn update(
        &mut self,
        rates: [f32; 2],
        accel: [f32; 3],
        dt: f32,
    ) -> Result<[f32; 2], EstimatorError> {
        #[inline(always)]
        fn pair<F: AngleEstimator + Copy>(
            f: &mut [F; 2],
            rates: [f32; 2],
            tilt: Option<AccelTilt>,
            dt: f32,
        ) -> Result<[f32; 2], EstimatorError> {
            let [roll, pitch] = f;
            let roll_before = *roll;
            let (roll_rad, pitch_result) = match tilt {
                Some(t) => (
                    roll.update_angle(rates[0], t.roll_rad, dt)?,
                    pitch.update_angle(rates[1], t.pitch_rad, dt),
                ),
                None => (
                    roll.predict_angle(rates[0], dt)?,
                    pitch.predict_angle(rates[1], dt),
                ),
            };
            match pitch_result {
                Ok(pitch_rad) => Ok([roll_rad, pitch_rad]),
                Err(e) => {
                    *roll = roll_before;
                    Err(e)
                }
            }
        }
        let tilt = || AccelTilt::from_accel(accel[0], accel[1], accel[2]).ok();
        match self {
            Attitude::HighPass(f) => pair(f, rates, None, dt),
            Attitude::Complementary(f) => pair(f, rates, tilt(), dt),
            Attitude::Kalman(f) => pair(f, rates, tilt(), dt),
            Attitude::ArDrone(f) => pair(f, rates, tilt(), dt),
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
            Attitude::HighPass(f) => zero(f),
            // As new: the next update starts at the accelerometer's angle.
            Attitude::Complementary(f) => f.iter_mut().for_each(ComplementaryFilter::clear),
            Attitude::Kalman(f) => zero(f),
            Attitude::ArDrone(f) => zero(f),
        }
    }
}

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
    #[inline]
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

    /// `cos(phi) cos(theta)`: the vertical component of the body z axis (R33 of eq. 2.6).
    #[inline]
    fn vertical_share(&self) -> f32 {
        self.cos_roll * self.cos_pitch
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum PositionFilter {
    LowPass([LowPassPositionFilter; 2]),
    Complementary([PositionComplementaryFilter; 2]),
    Kalman([PositionKalman; 2]),
}

impl PositionFilter {
    fn new(kind: &PositionFilterKind) -> Result<Self, EstimatorError> {
        Ok(match *kind {
            PositionFilterKind::LowPass {
                position_time_constant_s,
                velocity_time_constant_s,
            } => {
                let f =
                    LowPassPositionFilter::new(position_time_constant_s, velocity_time_constant_s)?;
                PositionFilter::LowPass([f; 2])
            }
            PositionFilterKind::Complementary(c) => {
                PositionFilter::Complementary([PositionComplementaryFilter::new(c)?; 2])
            }
            PositionFilterKind::Kalman(c) => PositionFilter::Kalman([PositionKalman::new(c)?; 2]),
        })
    }

    fn update(&mut self, fix: [f32; 2], accel: [f32; 2], dt_s: f32) -> Result<(), EstimatorError> {
        let mut next = *self;
        match &mut next {
            PositionFilter::LowPass(f) => {
                f[0].update(fix[0], dt_s)?;
                f[1].update(fix[1], dt_s)?;
            }
            PositionFilter::Complementary(f) => {
                f[0].update(fix[0], accel[0], dt_s)?;
                f[1].update(fix[1], accel[1], dt_s)?;
            }
            PositionFilter::Kalman(f) => {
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
            PositionFilter::LowPass(f) => f.iter_mut().for_each(LowPassPositionFilter::clear),
            PositionFilter::Complementary(f) => {
                f.iter_mut().for_each(PositionComplementaryFilter::clear);
            }
            PositionFilter::Kalman(f) => f.iter_mut().for_each(|f| {
                let c = *f.config();
                let _ = f.reset(zero, c.initial_position_std_m, c.initial_velocity_std_m_s);
            }),
        }
    }

    fn estimate(&self) -> PositionEstimate {
        let [x, y]: [PositionVelocity; 2] = match self {
            PositionFilter::LowPass(f) => [f[0].estimate(), f[1].estimate()],
            PositionFilter::Complementary(f) => [f[0].estimate(), f[1].estimate()],
            PositionFilter::Kalman(f) => [f[0].estimate(), f[1].estimate()],
        };
        PositionEstimate {
            x_m: x.position_m,
            y_m: y.position_m,
            vx_m_s: x.velocity_m_s,
            vy_m_s: y.velocity_m_s,
        }
    }
}

/// The per-sample flight controller: estimators, the global and local loops, and the mixer.
///
/// Per accepted sample ([`FlightController::step`]):
/// 1. roll and pitch filters (configured [`AttitudeEstimator`]) with the Euler rates of the gyro
///    (eq. 2.8 at the previous estimate) and the accelerometer tilt (4.10, 4.11); yaw integrates
///    its Euler rate, wrapped;
/// 2. on a new height: the height and its regression derivative (3 samples, 4.6);
/// 3. on a position fix: the position filter (time since the last fix), then, if a position set
///    point is given, the global loop ([`GlobalController`]) at the rate of the fixes;
/// 4. the local loop and the mixer ([`LocalController`]) according to the [`FlightMode`];
/// 5. motor speeds to commands through the motor map (0..1 and 0..511).
///
/// A rejected sample changes nothing but the rejected-sample counter (and, past
/// `failsafe_after_rejected`, the failsafe timer): see [`Rejected`].
///
/// Size: see the crate README (under 1 KiB; a test checks it). No heap, no globals: any number
/// of controllers can run side by side.
///
/// # Example
/// ```
/// use quad_control::{FlightConfig, FlightController, FlightMode, ImuSample, SetPoints};
/// let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
/// let level = ImuSample { accel_g: [0.0, 0.0, 1.0], height_m: 0.3, new_height: true, dt_s: 0.005,
///                         ..ImuSample::default() };
/// // Height set point 0: motors off.
/// let out = fc.step(&level, &SetPoints::default(), None).unwrap();
/// assert_eq!(out.mode, FlightMode::MotorsOff);
/// assert_eq!(out.motor_pwm, [0; 4]);
/// // A height set point starts the take-off ramp at the spin-up command.
/// let sp = SetPoints { height_m: 1.0, ..SetPoints::default() };
/// let out = fc.step(&level, &sp, None).unwrap();
/// assert_eq!(out.mode, FlightMode::TakeOff);
/// assert!(out.motor_pwm.iter().all(|&p| (250..=262).contains(&p)));
/// approx::assert_relative_eq!(out.motor_fraction[0] * 511.0, out.motor_pwm[0] as f32, epsilon = 0.5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightController {
    config: Settings,
    local: LocalController,
    global: GlobalController,
    /// Roll and pitch filters.
    attitude: Attitude,
    /// Their angles (roll, pitch) in rad, kept with every change of `attitude`.
    attitude_rad: [f32; 2],
    /// The sines and cosines of `attitude_rad`, kept with it.
    attitude_trig: AttitudeTrig,
    yaw_rad: f32,
    vertical_speed: RegressionDerivative<3>,
    height_m: f32,
    vertical_speed_m_s: f32,
    body_rate: [f32; 3],
    position: PositionFilter,
    /// Its estimate, kept with every change of `position`.
    position_estimate: PositionEstimate,
    fix_age_s: f32,
    /// The set points the local loop flew in the last accepted step ([`FlightOutput::reference`]),
    /// and the state they carry between steps: `height_m` is the slewed height reference;
    /// `roll_rad` and `pitch_rad` hold the global loop's last tilt reference between position
    /// fixes while a position set point is flown (one field for both, so that reporting the
    /// flown set points costs no bytes: the controller stays under 1 KiB).
    reference: LocalSetpoint,
    mode: FlightMode,
    /// Take-off ramp progress 0..1, or failsafe time elapsed (s).
    timer: f32,
    rejected: u32,
    motor_speed: [f32; 4],
    limits: ChannelLimits,
    /// Set by a failsafe: land, and take off again only after a height set point <= 0.
    failsafe_latched: bool,
    /// The global loop has run since its last reset, so a sample without a position set point
    /// resets it (once: resetting a loop at rest again would change nothing).
    global_active: bool,
}

impl FlightController {
    /// A controller with motors off and every estimator at rest.
    ///
    /// # Errors
    /// As [`FlightConfig::validate`], and [`FlightError::Estimator`] for a rejected filter
    /// parameter.
    #[inline(never)]
    #[cold]
    pub fn new(config: FlightConfig) -> Result<Self, FlightError> {
        config.validate()?;
        let est = FlightError::Estimator;
        let dt = config.nominal_dt_s;
        let attitude = match config.attitude_estimator {
            AttitudeEstimator::HighPass { time_constant_s } => Attitude::HighPass(
                [HighPassGyroIntegrator::with_sample_period(time_constant_s, dt).map_err(est)?; 2],
            ),
            AttitudeEstimator::Complementary { time_constant_s } => Attitude::Complementary(
                [ComplementaryFilter::with_sample_period(time_constant_s, dt).map_err(est)?; 2],
            ),
            AttitudeEstimator::Kalman(c) => {
                Attitude::Kalman([AngleBiasKalman::with_sample_period(c, dt).map_err(est)?; 2])
            }
            AttitudeEstimator::DriverKalman(c) => {
                Attitude::ArDrone([ArDroneKalman::with_sample_period(c, dt).map_err(est)?; 2])
            }
        };
        let position = PositionFilter::new(&config.position_filter).map_err(est)?;
        Ok(Self {
            config: Settings::new(&config)?,
            local: LocalController::new(config.local).map_err(FlightError::Local)?,
            global: GlobalController::new(config.global).map_err(FlightError::Global)?,
            attitude_rad: attitude.angles_rad(),
            attitude_trig: AttitudeTrig::of(attitude.angles_rad()),
            attitude,
            yaw_rad: 0.0,
            vertical_speed: RegressionDerivative::new(config.height_period_s).map_err(est)?,
            height_m: 0.0,
            vertical_speed_m_s: 0.0,
            body_rate: [0.0; 3],
            position,
            position_estimate: position.estimate(),
            fix_age_s: f32::INFINITY,
            reference: LocalSetpoint::default(),
            mode: FlightMode::MotorsOff,
            timer: 0.0,
            rejected: 0,
            motor_speed: [0.0; 4],
            limits: ChannelLimits::default(),
            failsafe_latched: false,
            global_active: false,
        })
    }

    /// Back to the state of [`FlightController::new`]: motors off, loops at rest, estimates
    /// zero. The Kalman attitude filters keep their learned gyro bias and covariance (a
    /// calibration, not flight state); rebuild with `new` to clear those too.
    pub fn reset(&mut self) {
        self.enter_motors_off();
        self.attitude.reset_angles();
        self.attitude_rad = self.attitude.angles_rad();
        self.attitude_trig = AttitudeTrig::of(self.attitude_rad);
        self.yaw_rad = 0.0;
        self.vertical_speed.reset();
        self.height_m = 0.0;
        self.vertical_speed_m_s = 0.0;
        self.body_rate = [0.0; 3];
        self.position.reset();
        self.position_estimate = self.position.estimate();
        self.fix_age_s = f32::INFINITY;
        self.rejected = 0;
        self.failsafe_latched = false;
    }

    /// Stops the motors now (emergency), whatever the mode; estimators keep running.
    pub fn kill(&mut self) {
        self.enter_motors_off();
    }

    /// The current mode.
    #[must_use]
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// The current estimate.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        let [roll_rad, pitch_rad] = self.attitude_rad;
        Estimate {
            roll_rad,
            pitch_rad,
            yaw_rad: self.yaw_rad,
            body_rate_rad_s: self.body_rate,
            height_m: self.height_m,
            vertical_speed_m_s: self.vertical_speed_m_s,
            position: self.position_estimate,
            fix_age_s: self.fix_age_s,
        }
    }

    /// The set points the local loop flew in the last accepted step (also
    /// [`FlightOutput::reference`]): the very [`LocalSetpoint`] passed to the height and
    /// attitude loops, not a recomputation. Frames and signs as [`SetPoints`]; m and rad.
    ///
    /// | mode | `height_m` | `roll_rad`, `pitch_rad` | `yaw_rad` |
    /// |---|---|---|---|
    /// | [`FlightMode::MotorsOff`] | 0 | 0 | 0 (no loop runs: all zero, as [`LocalSetpoint::default`]) |
    /// | [`FlightMode::TakeOff`] | the height estimate (the ramp flies the thrust; the height PID is held at the estimate) | as in flight, but zero with a position set point (the global loop runs only in flight) | the set point |
    /// | [`FlightMode::Flying`], [`FlightMode::Landing`] | the slewed height reference (climb and descent rates; toward 0 when landing) | with a position set point, the global loop's tilt reference ([`TiltReference`], held between fixes, zero without a fresh fix); without one, the set points clamped to `max_tilt_setpoint_rad` | the set point |
    /// | [`FlightMode::Failsafe`] | the last flown (the open-loop descent flies no set point; a rejected sample changes nothing) | the last flown | the last flown |
    ///
    /// A rejected sample leaves it as it was, so [`Rejected::output`] repeats it.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::{FlightConfig, FlightController, ImuSample, LocalSetpoint, SetPoints};
    /// let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    /// let level = ImuSample { accel_g: [0.0, 0.0, 1.0], height_m: 0.3, new_height: true,
    ///                         dt_s: 0.005, ..ImuSample::default() };
    /// // Motors off: no set point is flown.
    /// let out = fc.step(&level, &SetPoints::default(), None).unwrap();
    /// assert_eq!(out.reference, LocalSetpoint::default());
    /// // Take-off with a 20 degree roll request: clamped to the 12 degree limit, height held at
    /// // the estimate while the ramp runs.
    /// let sp = SetPoints { height_m: 1.0, roll_rad: 20f32.to_radians(), yaw_rad: 0.5,
    ///                      ..SetPoints::default() };
    /// let out = fc.step(&level, &sp, None).unwrap();
    /// assert_relative_eq!(out.reference.roll_rad, 12f32.to_radians());
    /// assert_eq!(out.reference.height_m, 0.3);
    /// assert_eq!(out.reference.yaw_rad, 0.5);
    /// assert_eq!(fc.reference(), out.reference);
    /// ```
    #[must_use]
    pub fn reference(&self) -> LocalSetpoint {
        self.reference
    }

    /// The output for the current state (the last command and the current estimates).
    #[must_use]
    #[inline(never)]
    pub fn output(&self) -> FlightOutput {
        self.output_with(false)
    }

    /// [`FlightController::output`] with `fix_rejected` set, built in the caller's slot.
    #[inline(always)]
    fn output_with(&self, fix_rejected: bool) -> FlightOutput {
        let c = &self.config;
        // Motors off: 0; running: the motor map, clamped to its command range, which lies in
        // the PWM range (validated; the mixer's limits keep the speed inside it anyway, for a
        // map consistent with them). A selection, not a branch, and each step taken for the four
        // motors together (`map4`), so that they compile to packed instructions (with the
        // branch, motor by motor, the step took 5 ns more on x86-64).
        // (Plain compares: the map's range is validated, and a motor's speed is finite; the
        // map is evaluated for a motor that is off too, and its value then not taken.)
        let counts = map4(self.motor_speed, |w| {
            let mapped = clamp_f(
                c.command_min + (w - c.speed_at_min_rad_s) * c.counts_per_rad_s,
                c.command_min,
                c.command_max,
            );
            if w > 0.0 { mapped } else { 0.0 }
        });
        let motor_fraction = map4(counts, |n| n / f32::from(PWM_FULL_SCALE));
        // In 0..=511 by the clamp above, so adding one half and truncating rounds to nearest
        // (half up) without a call to `roundf`.
        // (Through i32: one conversion instruction on ARM, whose saturation is Rust's.)
        let [n0, n1, n2, n3] = counts;
        let pwm = |n: f32| (n + 0.5) as i32 as u16;
        let motor_pwm = [pwm(n0), pwm(n1), pwm(n2), pwm(n3)];
        FlightOutput {
            motor_fraction,
            motor_pwm,
            motor_speed_rad_s: self.motor_speed,
            mode: self.mode,
            estimate: self.estimate(),
            reference: self.reference,
            limits: self.limits,
            fix_rejected,
            rejected_in_a_row: self.rejected,
        }
    }

    fn enter_motors_off(&mut self) {
        self.mode = FlightMode::MotorsOff;
        self.motor_speed = [0.0; 4];
        self.timer = 0.0;
        self.limits = ChannelLimits::default();
        self.reference = LocalSetpoint::default();
        self.local.reset();
        self.global.reset();
        self.global_active = false;
    }

    fn motors_running(&self) -> bool {
        !matches!(self.mode, FlightMode::MotorsOff)
    }

    /// One sample: estimators, loops, mixer. `fix` is a position fix that arrived with this
    /// sample, if any.
    ///
    /// # Errors
    /// [`Rejected`] (non-finite sample or set point, dt out of range, an estimator overflow):
    /// nothing changed except the rejected-sample counter and the failsafe; the error carries
    /// the output to send (see [`Rejected`]).
    #[allow(
        clippy::result_large_err,
        reason = "the rejected output is what the caller must send; 136 bytes on the stack, no heap"
    )]
    pub fn step(
        &mut self,
        sample: &ImuSample,
        setpoints: &SetPoints,
        fix: Option<&PositionFix>,
    ) -> Result<FlightOutput, Rejected> {
        match self.try_step(sample, setpoints, fix) {
            Ok(fix_rejected) => {
                self.rejected = 0;
                Ok(self.output_with(fix_rejected))
            }
            Err(error) => {
                self.reject();
                Err(Rejected {
                    error,
                    output: self.output(),
                })
            }
        }
    }

    /// Bookkeeping of a rejected sample: count, and the failsafe.
    fn reject(&mut self) {
        self.rejected = self.rejected.saturating_add(1);
        if !self.motors_running() {
            return;
        }
        if self.mode != FlightMode::Failsafe && self.rejected >= self.config.failsafe_after_rejected
        {
            self.mode = FlightMode::Failsafe;
            self.failsafe_latched = true;
            self.timer = 0.0;
            let w = self.local.hover_speed_rad_s() * self.config.failsafe_thrust_fraction.sqrt();
            let lim = self.local.motor_limits();
            self.motor_speed = [clamp_ordered(w, lim.min, lim.max); 4];
        }
        if self.mode == FlightMode::Failsafe {
            self.timer += self.config.nominal_dt_s;
            if self.timer > self.config.failsafe_descent_s {
                self.enter_motors_off();
            }
        }
    }

    /// The step, atomic: every check first; then the fallible estimator updates, each atomic
    /// itself and in place: the height regression (restored from a copy if a later one fails),
    /// the attitude pair, the position filter (the last one that can fail; if it does, the
    /// attitude pair is restored from a copy made only when a usable fix came); then the commit
    /// and the loops, which cannot fail on checked inputs. Returns whether a fix was dropped.
    fn try_step(
        &mut self,
        s: &ImuSample,
        sp: &SetPoints,
        fix: Option<&PositionFix>,
    ) -> Result<bool, FlightError> {
        let c = self.config;
        // 0. Validate.
        if !(s.dt_s >= c.dt_min_s && s.dt_s <= c.dt_max_s) {
            return Err(FlightError::DtOutOfRange);
        }
        let [p, q, r] = s.gyro_rad_s;
        let [ax, ay, az] = s.accel_g;
        // `|x| <= limit` is false for NaN and infinities too, so one pass of compares accepts
        // every good sample; only a bad one is looked at again to name the error.
        let in_range = (p.abs() <= MAX_GYRO_RAD_S)
            & (q.abs() <= MAX_GYRO_RAD_S)
            & (r.abs() <= MAX_GYRO_RAD_S)
            & (ax.abs() <= MAX_ACCEL_G)
            & (ay.abs() <= MAX_ACCEL_G)
            & (az.abs() <= MAX_ACCEL_G)
            & (s.height_m.abs() <= MAX_HEIGHT_M);
        if !in_range {
            return Err(if all_finite(&[p, q, r, ax, ay, az, s.height_m]) {
                FlightError::SampleOutOfRange
            } else {
                FlightError::NonFiniteSample
            });
        }
        // (The position set point only when there is one: the common case checks four values.)
        if !(all_finite(&[sp.height_m, sp.roll_rad, sp.pitch_rad, sp.yaw_rad])
            && sp.position_m.is_none_or(|[x, y]| all_finite(&[x, y])))
        {
            return Err(FlightError::NonFiniteSetPoint);
        }
        let dt = s.dt_s;
        let est = FlightError::Estimator;

        // 1. Attitude: Euler rates (eq. 2.8) at the previous estimate.
        let AttitudeTrig {
            sin_roll: sphi,
            cos_roll: cphi,
            sin_pitch: sth,
            cos_pitch: cth,
        } = self.attitude_trig;
        let (roll_rate, pitch_rate, yaw_rate) = if cth.abs() > 0.1 {
            let tth = sth / cth;
            (
                p + sphi * tth * q + cphi * tth * r,
                cphi * q - sphi * r,
                (sphi * q + cphi * r) / cth,
            )
        } else {
            (p, q, r)
        };
        // 2. Height, in place (the regression's update is atomic itself), with a copy of the
        // window as it was to restore if the attitude or the position filter fails below.
        // (Updating a copy and storing it back would load the fields just stored, in wider
        // pieces than they were stored in: a store-forwarding stall on every height sample.)
        let mut vertical_speed = None;
        if s.new_height {
            let before = self.vertical_speed;
            let derivative = self.vertical_speed.update(s.height_m).map_err(est)?;
            vertical_speed = Some((before, derivative));
        }
        let restore_height = |fc: &mut Self| {
            if let Some((before, _)) = vertical_speed {
                fc.vertical_speed = before;
            }
        };

        // The attitude filters update in place (atomically); a copy to restore is kept only if
        // a position fix, which can still fail, comes with the sample.
        let attitude_before = fix
            .filter(|f| f.x_m.is_finite() && f.y_m.is_finite())
            .map(|_| self.attitude);
        let attitude_rad = match self
            .attitude
            .update([roll_rate, pitch_rate], [ax, ay, az], dt)
        {
            Ok(a) => a,
            Err(e) => {
                restore_height(self);
                return Err(est(e));
            }
        };
        let attitude_trig = AttitudeTrig::of(attitude_rad);

        // 3. Position fix (the filter's update is atomic itself, and last of the fallible ones).
        let mut fix_age_s = self.fix_age_s + dt;
        let mut fix_rejected = false;
        let mut fix_dt = None;
        if let Some(f) = fix {
            if f.x_m.is_finite() && f.y_m.is_finite() {
                let g = self.global.gravity_m_s2();
                let [roll, pitch] = attitude_rad;
                // 4.33/4.34 give the acceleration in the heading frame (forward, left); the
                // position filters run in the earth frame, so rotate it by the yaw (the thesis
                // only flew at yaw 0, where the two agree; see docs/errata.md).
                let [a_f, a_l] = horizontal_acceleration(pitch, roll, ax * g, ay * g);
                let (sin_yaw, cos_yaw) = (self.yaw_rad + yaw_rate * dt).sin_cos();
                let accel = [cos_yaw * a_f - sin_yaw * a_l, sin_yaw * a_f + cos_yaw * a_l];
                let dt_fix = if fix_age_s.is_finite() {
                    fix_age_s.min(1.0)
                } else {
                    c.nominal_dt_s
                };
                if let Err(e) = self.position.update([f.x_m, f.y_m], accel, dt_fix) {
                    if let Some(a) = attitude_before {
                        self.attitude = a;
                    }
                    restore_height(self);
                    return Err(est(e));
                }
                self.position_estimate = self.position.estimate();
                fix_age_s = 0.0;
                fix_dt = Some(dt_fix);
            } else {
                fix_rejected = true;
            }
        }

        // Commit the estimators.
        self.attitude_rad = attitude_rad;
        self.attitude_trig = attitude_trig;
        let yaw_rad = wrap_pi(self.yaw_rad + yaw_rate * dt);
        self.yaw_rad = yaw_rad;
        self.body_rate = s.gyro_rad_s;
        if let Some((_, derivative)) = vertical_speed {
            if let Some(v) = derivative {
                self.vertical_speed_m_s = v;
            }
            self.height_m = s.height_m;
        }
        self.fix_age_s = fix_age_s;
        // The local loop's estimate, from the values just committed rather than read back from
        // the fields (a read of the two angles as one piece right after their separate stores
        // can stall: see `local_setpoint`).
        let [roll_rad, pitch_rad] = attitude_rad;
        let local_estimate = LocalEstimate {
            roll_rad,
            pitch_rad,
            yaw_rad,
            body_rate_rad_s: s.gyro_rad_s,
            height_m: self.height_m,
            vertical_speed_m_s: self.vertical_speed_m_s,
        };

        // 4. The global loop at the rate of the fixes (its inputs are finite and checked: it
        // cannot fail here). Its tilt reference is held in `reference` between fixes; without
        // a position set point `local_setpoint` overwrites it with the user's.
        if let (Some(dt_fix), Some([x, y]), FlightMode::Flying) = (fix_dt, sp.position_m, self.mode)
        {
            let pe = self.position_estimate;
            let TiltReference {
                roll_rad,
                pitch_rad,
            } = self
                .global
                .update(x, y, &pe, yaw_rad, dt_fix)
                .map_err(FlightError::Global)?;
            self.reference.roll_rad = roll_rad;
            self.reference.pitch_rad = pitch_rad;
            self.global_active = true;
        }
        // Level while the global loop has no reference to hold: no position set point, a stale
        // fix, not flying, or no fix yet since the position set point came (then `reference`
        // still holds the user's set points of the last step).
        if sp.position_m.is_none()
            || self.fix_age_s > c.fix_timeout_s
            || self.mode != FlightMode::Flying
            || !self.global_active
        {
            if sp.position_m.is_none() && self.global_active {
                self.global.reset();
                self.global_active = false;
            }
            self.reference.roll_rad = 0.0;
            self.reference.pitch_rad = 0.0;
        }

        // 5. Mode logic and the local loop (cannot fail on checked inputs).
        self.run_modes(sp, dt, &local_estimate)?;
        Ok(fix_rejected)
    }

    /// The set points the local loop flies in this step, stored in `reference` (whose height
    /// the caller has set): the global loop's held tilt reference with a position set point,
    /// else the user's clamped; the user's yaw.
    #[inline(always)]
    fn local_setpoint(&mut self, sp: &SetPoints) -> LocalSetpoint {
        // The fields are stored one by one and the value returned is built from the same
        // values, not read back: reading `self.reference` right after storing its fields would
        // load them in one wide piece, which x86-64 cores cannot forward from the fields'
        // separate stores (a stall of the load wherever the value is passed through memory,
        // as in a build that keeps the local loop a call).
        let (roll_rad, pitch_rad) = if sp.position_m.is_none() {
            let lim = self.config.max_tilt_setpoint_rad;
            (
                clamp_ordered(sp.roll_rad, -lim, lim),
                clamp_ordered(sp.pitch_rad, -lim, lim),
            )
        } else {
            (self.reference.roll_rad, self.reference.pitch_rad)
        };
        self.reference.roll_rad = roll_rad;
        self.reference.pitch_rad = pitch_rad;
        self.reference.yaw_rad = sp.yaw_rad;
        LocalSetpoint {
            height_m: self.reference.height_m,
            roll_rad,
            pitch_rad,
            yaw_rad: sp.yaw_rad,
        }
    }

    /// Moves the internal height reference toward `target` within the climb and descent rates.
    fn slew_height_reference(&mut self, target: f32, dt: f32) {
        let c = &self.config;
        let d = clamp_ordered(
            target - self.reference.height_m,
            -c.descent_rate_m_s * dt,
            c.climb_rate_m_s * dt,
        );
        self.reference.height_m += d;
    }

    /// The mode logic and the local loop, flying `est` (the estimate this step committed).
    fn run_modes(
        &mut self,
        sp: &SetPoints,
        dt: f32,
        est: &LocalEstimate,
    ) -> Result<(), FlightError> {
        let c = self.config;
        let wants_flight = sp.height_m > 0.0;
        let target = clamp_ordered(sp.height_m, c.height_min_m, c.height_max_m);
        let local_err = FlightError::Local;
        match self.mode {
            FlightMode::MotorsOff => {
                if !wants_flight {
                    self.failsafe_latched = false;
                }
                if wants_flight && !self.failsafe_latched {
                    self.mode = FlightMode::TakeOff;
                    self.timer = 0.0;
                    self.local.reset();
                    return self.run_modes(sp, dt, est);
                }
                self.motor_speed = [0.0; 4];
            }
            FlightMode::TakeOff => {
                if !wants_flight {
                    self.enter_motors_off();
                    return Ok(());
                }
                self.timer = (self.timer + dt / c.takeoff_ramp_s).min(1.0);
                let start = c.spin_up_speed_rad_s;
                let hover = self.local.hover_speed_rad_s();
                let w = start + (hover - start) * self.timer;
                // Attitude loops run; the thrust channel is the ramp. At the end the height
                // PID is handed over at the ramp's value, so the switch to Flying does not jump.
                self.reference.height_m = est.height_m;
                let lsp = self.local_setpoint(sp);
                let k = self
                    .local
                    .tilt_for_share(self.attitude_trig.vertical_share());
                let thrust = self.local.thrust_channel_for_speed(w) * k;
                // Checked inputs (see `try_step`), a finite ramp: the local step cannot fail.
                let out = self
                    .local
                    .run_checked_outlined(&lsp, est, dt, k, Some(thrust));
                self.motor_speed = out.motors;
                self.limits = out.limits;
                let ramp = ChannelCommand {
                    thrust,
                    ..out.achieved
                };
                if self.timer >= 1.0 {
                    self.local
                        .handover(&ramp, &lsp, est, dt)
                        .map_err(local_err)?;
                    self.mode = FlightMode::Flying;
                }
            }
            FlightMode::Flying | FlightMode::Landing | FlightMode::Failsafe => {
                if self.mode == FlightMode::Failsafe {
                    // Valid data again: land under closed-loop control, whatever the set point.
                    self.mode = FlightMode::Landing;
                    self.failsafe_latched = true;
                    self.reference.height_m = self.height_m;
                }
                if wants_flight && !self.failsafe_latched {
                    self.mode = FlightMode::Flying;
                    self.slew_height_reference(target, dt);
                } else {
                    self.mode = FlightMode::Landing;
                    self.slew_height_reference(0.0, dt);
                    if self.height_m < c.landing_cutoff_m {
                        self.enter_motors_off();
                        return Ok(());
                    }
                }
                let lsp = self.local_setpoint(sp);
                // Checked inputs (see `try_step`): the local step cannot fail.
                let k = self
                    .local
                    .tilt_for_share(self.attitude_trig.vertical_share());
                let out = self.local.run_checked(&lsp, est, dt, k, None);
                self.motor_speed = out.motors;
                self.limits = out.limits;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The attitude pair is atomic: a pitch filter that fails (its angle overflows) leaves the
    /// roll filter, already updated, as it was.
    #[test]
    fn a_failing_pitch_filter_leaves_the_roll_filter_as_it_was() {
        let f = HighPassGyroIntegrator::with_sample_period(2.0, 0.005).unwrap();
        let mut attitude = Attitude::HighPass([f; 2]);
        // A finite but huge pitch rate: the next one makes the bilinear sum `rate + previous`
        // overflow.
        attitude
            .update([0.1, f32::MAX / 2.0], [0.0; 3], 0.005)
            .unwrap();
        let before = attitude;
        let e = attitude.update([0.3, f32::MAX], [0.0; 3], 0.005);
        assert_eq!(e, Err(EstimatorError::NonFiniteResult));
        assert_eq!(attitude, before);
        // The roll update alone succeeds (and changes the roll filter).
        let Attitude::HighPass([mut roll, _]) = before else {
            unreachable!()
        };
        let roll_before = roll;
        assert!(roll.update(0.3, 0.005).is_ok());
        assert_ne!(roll, roll_before);
    }
}
