//! The configuration struct and its defaults.

use quad_control::{
    AttitudeEstimator, FlightConfig, FlightController, PidConfig, PositionFilterKind,
};

use crate::status::QuadStatus;

/// `attitude_estimator`: gyro through a high-pass and an integrator (thesis 4.7-4.9), time
/// constant `attitude_time_constant_s`; what the thesis flew (the default).
pub const QUAD_ATTITUDE_HIGH_PASS: i32 = 0;
/// `attitude_estimator`: complementary filter of gyro and accelerometer (thesis 4.12-4.13),
/// time constant `attitude_time_constant_s`.
pub const QUAD_ATTITUDE_COMPLEMENTARY: i32 = 1;
/// `attitude_estimator`: textbook angle/bias Kalman filter (thesis 4.16-4.24), quad-control's
/// default tuning.
pub const QUAD_ATTITUDE_KALMAN: i32 = 2;
/// `attitude_estimator`: the AR.Drone driver's angle/bias Kalman recurrences (Q_angle 0.001,
/// Q_gyro 0.003, R_angle 0.69).
pub const QUAD_ATTITUDE_DRIVER_KALMAN: i32 = 3;

/// `position_filter`: first-order low-pass on the fixes (thesis 4.27-4.30), time constants
/// `position_time_constant_s` and `velocity_time_constant_s` (the default).
pub const QUAD_POSITION_LOW_PASS: i32 = 0;
/// `position_filter`: complementary filter with the tilt-derived acceleration (thesis
/// 4.31-4.34), crossover time constant `position_time_constant_s`.
pub const QUAD_POSITION_COMPLEMENTARY: i32 = 1;
/// `position_filter`: position/velocity Kalman filter (thesis 4.35-4.37), quad-control's
/// default tuning.
pub const QUAD_POSITION_KALMAN: i32 = 2;

/// The gains of one PID channel, `u = kp e + ki integral(e) + kd de/dt` (derivative from the
/// measured rate: gyro, vertical speed, filtered velocity; positive `kd` damps). Each finite
/// and >= 0.
///
/// Units (output per error): the height channel outputs rotor speed (rad/s of the motor shaft)
/// per m of height error; roll, pitch and yaw rotor speed per rad; the position channels earth
/// acceleration (m/s^2) per m. The limits, integrator bands and the mixer keep quad-control's
/// AR.Drone values (`tests/abi.rs` checks these against `FlightConfig::ardrone()`):
///
/// | channel | integrator band (integrates only while \|error\| <= band) | error limit |
/// |---|---|---|
/// | height | 0.05 m | 1 m |
/// | roll, pitch | 0.03 rad | 0.6 rad |
/// | yaw | 0.05 rad | 0.6 rad |
/// | x, y (position hold) | 0.1 m | 2 m |
///
/// Outside its band a channel is P + D only, so a set-point step does not wind the integrator
/// up; the integrator is also stopped while the mixer saturates that channel.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadPidGains {
    /// Proportional gain.
    pub kp: f32,
    /// Integral gain (per s).
    pub ki: f32,
    /// Derivative gain (times s).
    pub kd: f32,
}

impl QuadPidGains {
    fn of(p: &PidConfig) -> Self {
        Self {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
        }
    }

    fn apply(&self, p: &mut PidConfig) {
        p.kp = self.kp;
        p.ki = self.ki;
        p.kd = self.kd;
    }
}

/// Configuration of a controller: the tunables of quad-control's `FlightConfig` that a driver
/// changes. Everything else (mixer, motor map, PID limits, Kalman tunings) keeps the thesis'
/// AR.Drone values.
///
/// Fill it with `quad_config_default` (the thesis' AR.Drone values), change what you need, and
/// pass it to `quad_controller_new`, which validates it. All times in s, lengths in m, angles
/// in rad.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadConfig {
    /// Roll/pitch filter, one of the `QUAD_ATTITUDE_*` values. Default high-pass.
    pub attitude_estimator: i32,
    /// Time constant of the high-pass or complementary attitude filter, s, > 0. Default 2 s.
    pub attitude_time_constant_s: f32,
    /// Position filter, one of the `QUAD_POSITION_*` values. Default low-pass.
    pub position_filter: i32,
    /// Position time constant of the low-pass filter (crossover of the complementary), s, > 0.
    pub position_time_constant_s: f32,
    /// Velocity time constant of the low-pass position filter, s, > 0.
    pub velocity_time_constant_s: f32,
    /// Height channel gains (rad/s of rotor speed per m).
    pub height_gains: QuadPidGains,
    /// Roll channel gains (rad/s of rotor speed per rad).
    pub roll_gains: QuadPidGains,
    /// Pitch channel gains (rad/s of rotor speed per rad).
    pub pitch_gains: QuadPidGains,
    /// Yaw channel gains (rad/s of rotor speed per rad).
    pub yaw_gains: QuadPidGains,
    /// Earth-x position channel gains (m/s^2 per m).
    pub x_gains: QuadPidGains,
    /// Earth-y position channel gains (m/s^2 per m).
    pub y_gains: QuadPidGains,
    /// Nominal sample period, s (0.005: the navboard's 200 Hz).
    pub nominal_dt_s: f32,
    /// Period of new altimeter heights, s (0.04: 25 Hz).
    pub height_period_s: f32,
    /// Smallest accepted `dt_s`, s, > 0 (default 1e-4). A smaller one (0 included) is rejected.
    pub dt_min_s: f32,
    /// Largest accepted `dt_s`, s (default 0.02: 4 navboard periods). A longer gap (first
    /// sample after a pause, recalibration, a wrong `dt`) is rejected: the gyro is not
    /// integrated over time that may not have passed.
    pub dt_max_s: f32,
    /// Roll and pitch set points are clamped to this, rad (default 12 deg, the driver's limit).
    pub max_tilt_rad: f32,
    /// Positive height set points are clamped to `height_min_m..height_max_m` (default
    /// 0.4..6 m, the driver's 40..600 cm).
    pub height_min_m: f32,
    /// See `height_min_m`.
    pub height_max_m: f32,
    /// First command of the take-off ramp, PWM counts (default 255, the driver's spin-up).
    pub spin_up_command: f32,
    /// Take-off ramp from `spin_up_command` to hover, s (default 1).
    pub takeoff_ramp_s: f32,
    /// Fastest climb of the height reference, m/s (default 0.5).
    pub climb_rate_m_s: f32,
    /// Fastest descent of the height reference (landing), m/s (default 0.3).
    pub descent_rate_m_s: f32,
    /// While landing, the motors stop below this height estimate, m (default 0.3).
    pub landing_cutoff_m: f32,
    /// After this many rejected samples in a row with the motors running, the failsafe
    /// descent starts (default 40 = 0.2 s), > 0.
    pub failsafe_after_rejected: u32,
    /// Failsafe descent thrust as a fraction of hover thrust, in (0, 1] (default 0.9).
    pub failsafe_thrust_fraction: f32,
    /// Failsafe descent duration, s, then motors off (default 3).
    pub failsafe_descent_s: f32,
    /// A position hold is flown only while the last fix is younger than this, s (default 0.5);
    /// otherwise roll and pitch references are level (`QUAD_FAULT_POSITION_STALE`).
    pub fix_timeout_s: f32,
    /// Innovation gate of the altimeter, m, in 0.01..10 (default 0.3; 10 never refuses): a new
    /// height farther than this from the prediction (height plus vertical speed times the time
    /// since the last height) is refused (`QUAD_FAULT_HEIGHT_REFUSED`) and the prediction
    /// stands in for it.
    pub height_gate_m: f32,
    /// Refused heights in a row, each within `height_gate_m` of the one before, after which the
    /// last is taken as a real step (a table, an offset), 1..1000 (default 5: 0.2 s at 25 Hz).
    pub height_reacquire_readings: u32,
    /// Innovation gate of the position fixes, m per axis, in 0.01..1e4 (default 0.2): a fix
    /// farther than this from the predicted position is refused
    /// (`QUAD_STATUS_FIX_REJECTED`, `QUAD_FAULT_FIX_REFUSED`) while the last fix is younger
    /// than `fix_timeout_s`.
    pub fix_gate_m: f32,
    /// Refused fixes in a row, each within `fix_gate_m` of the one before, after which the
    /// position filter restarts on the last, 1..1000 (default 5).
    pub fix_reacquire_fixes: u32,
    /// In flight, no accepted height for longer than this, s, in (0, 60] (default 0.5), holds
    /// the thrust at hover (`QUAD_FAULT_HEIGHT_STALE`).
    pub height_timeout_s: f32,
    /// A stale height or position is held this long, s, in 0..60 (default 2), then the
    /// descent starts (`QUAD_FAULT_DESCENDING`): for the height at
    /// `failsafe_thrust_fraction` of hover thrust for `failsafe_descent_s`, then motors off;
    /// for the position a closed-loop landing.
    pub stale_hold_s: f32,
    /// Motor fault: roll or pitch off its reference by more than this, rad, in (0, pi]
    /// (default 0.35 = 20 deg), with a mixer channel limited, for `motor_fault_s`.
    pub motor_fault_attitude_error_rad: f32,
    /// See `motor_fault_attitude_error_rad`; s, in (0, 10] (default 0.05).
    pub motor_fault_s: f32,
    /// After a motor fault (`QUAD_FAULT_MOTOR`) the controller lands giving up yaw and stops the
    /// motors below this height, m, in 0..`height_max_m` (default 1).
    pub motor_fault_cutoff_m: f32,
}

impl QuadConfig {
    /// The thesis' AR.Drone defaults (what `quad_config_default` writes): the values of
    /// `quad_control::FlightConfig::ardrone()`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// let c = quad_ffi::QuadConfig::thesis();
    /// assert_relative_eq!(c.max_tilt_rad, 12.0_f32.to_radians());
    /// assert_eq!(c.attitude_estimator, quad_ffi::QUAD_ATTITUDE_HIGH_PASS);
    /// assert!(c.validate().is_ok());
    /// ```
    #[must_use]
    pub fn thesis() -> Self {
        Self::from_flight_config(&FlightConfig::ardrone())
    }

    /// The C view of a Rust configuration (its tunables; the rest is dropped). Estimators
    /// without a C equivalent map to the default high-pass / low-pass.
    #[must_use]
    pub fn from_flight_config(f: &FlightConfig) -> Self {
        let (attitude_estimator, attitude_time_constant_s) = match f.attitude_estimator {
            AttitudeEstimator::Complementary { time_constant_s } => {
                (QUAD_ATTITUDE_COMPLEMENTARY, time_constant_s)
            }
            AttitudeEstimator::Kalman(_) => (QUAD_ATTITUDE_KALMAN, 2.0),
            AttitudeEstimator::DriverKalman(_) => (QUAD_ATTITUDE_DRIVER_KALMAN, 2.0),
            AttitudeEstimator::HighPass { time_constant_s } => {
                (QUAD_ATTITUDE_HIGH_PASS, time_constant_s)
            }
            _ => (QUAD_ATTITUDE_HIGH_PASS, 2.0),
        };
        let (position_filter, position_time_constant_s, velocity_time_constant_s) =
            match f.position_filter {
                PositionFilterKind::LowPass {
                    position_time_constant_s,
                    velocity_time_constant_s,
                } => (
                    QUAD_POSITION_LOW_PASS,
                    position_time_constant_s,
                    velocity_time_constant_s,
                ),
                PositionFilterKind::Complementary(c) => {
                    (QUAD_POSITION_COMPLEMENTARY, c.time_constant_s, 0.1)
                }
                PositionFilterKind::Kalman(_) => (QUAD_POSITION_KALMAN, 0.05, 0.1),
                _ => (QUAD_POSITION_LOW_PASS, 0.05, 0.1),
            };
        Self {
            attitude_estimator,
            attitude_time_constant_s,
            position_filter,
            position_time_constant_s,
            velocity_time_constant_s,
            height_gains: QuadPidGains::of(&f.local.height),
            roll_gains: QuadPidGains::of(&f.local.roll),
            pitch_gains: QuadPidGains::of(&f.local.pitch),
            yaw_gains: QuadPidGains::of(&f.local.yaw),
            x_gains: QuadPidGains::of(&f.global.x),
            y_gains: QuadPidGains::of(&f.global.y),
            nominal_dt_s: f.nominal_dt_s,
            height_period_s: f.height_period_s,
            dt_min_s: f.dt_min_s,
            dt_max_s: f.dt_max_s,
            max_tilt_rad: f.max_tilt_setpoint_rad,
            height_min_m: f.height_min_m,
            height_max_m: f.height_max_m,
            spin_up_command: f.spin_up_command,
            takeoff_ramp_s: f.takeoff_ramp_s,
            climb_rate_m_s: f.climb_rate_m_s,
            descent_rate_m_s: f.descent_rate_m_s,
            landing_cutoff_m: f.landing_cutoff_m,
            failsafe_after_rejected: f.failsafe_after_rejected,
            failsafe_thrust_fraction: f.failsafe_thrust_fraction,
            failsafe_descent_s: f.failsafe_descent_s,
            fix_timeout_s: f.fix_timeout_s,
            height_gate_m: f.height_gate_m,
            height_reacquire_readings: f.height_reacquire_readings,
            fix_gate_m: f.fix_gate_m,
            fix_reacquire_fixes: f.fix_reacquire_fixes,
            height_timeout_s: f.height_timeout_s,
            stale_hold_s: f.stale_hold_s,
            motor_fault_attitude_error_rad: f.motor_fault_attitude_error_rad,
            motor_fault_s: f.motor_fault_s,
            motor_fault_cutoff_m: f.motor_fault_cutoff_m,
        }
    }

    /// The Rust configuration: `FlightConfig::ardrone()` with these tunables applied, validated.
    ///
    /// # Errors
    /// [`QuadStatus::InvalidConfig`] for an unknown estimator value or a field that fails
    /// `FlightConfig::validate`.
    pub fn to_flight_config(&self) -> Result<FlightConfig, QuadStatus> {
        let mut f = FlightConfig::ardrone();
        f.attitude_estimator = match self.attitude_estimator {
            QUAD_ATTITUDE_HIGH_PASS => AttitudeEstimator::HighPass {
                time_constant_s: self.attitude_time_constant_s,
            },
            QUAD_ATTITUDE_COMPLEMENTARY => AttitudeEstimator::Complementary {
                time_constant_s: self.attitude_time_constant_s,
            },
            QUAD_ATTITUDE_KALMAN => AttitudeEstimator::Kalman(Default::default()),
            QUAD_ATTITUDE_DRIVER_KALMAN => AttitudeEstimator::DriverKalman(Default::default()),
            _ => return Err(QuadStatus::InvalidConfig),
        };
        f.position_filter = match self.position_filter {
            QUAD_POSITION_LOW_PASS => PositionFilterKind::LowPass {
                position_time_constant_s: self.position_time_constant_s,
                velocity_time_constant_s: self.velocity_time_constant_s,
            },
            QUAD_POSITION_COMPLEMENTARY => {
                PositionFilterKind::Complementary(quad_estimators::PositionComplementaryConfig {
                    time_constant_s: self.position_time_constant_s,
                    ..Default::default()
                })
            }
            QUAD_POSITION_KALMAN => PositionFilterKind::Kalman(Default::default()),
            _ => return Err(QuadStatus::InvalidConfig),
        };
        self.height_gains.apply(&mut f.local.height);
        self.roll_gains.apply(&mut f.local.roll);
        self.pitch_gains.apply(&mut f.local.pitch);
        self.yaw_gains.apply(&mut f.local.yaw);
        self.x_gains.apply(&mut f.global.x);
        self.y_gains.apply(&mut f.global.y);
        f.nominal_dt_s = self.nominal_dt_s;
        f.height_period_s = self.height_period_s;
        f.dt_min_s = self.dt_min_s;
        f.dt_max_s = self.dt_max_s;
        f.max_tilt_setpoint_rad = self.max_tilt_rad;
        f.height_min_m = self.height_min_m;
        f.height_max_m = self.height_max_m;
        f.spin_up_command = self.spin_up_command;
        f.takeoff_ramp_s = self.takeoff_ramp_s;
        f.climb_rate_m_s = self.climb_rate_m_s;
        f.descent_rate_m_s = self.descent_rate_m_s;
        f.landing_cutoff_m = self.landing_cutoff_m;
        f.failsafe_after_rejected = self.failsafe_after_rejected;
        f.failsafe_thrust_fraction = self.failsafe_thrust_fraction;
        f.failsafe_descent_s = self.failsafe_descent_s;
        f.fix_timeout_s = self.fix_timeout_s;
        f.height_gate_m = self.height_gate_m;
        f.height_reacquire_readings = self.height_reacquire_readings;
        f.fix_gate_m = self.fix_gate_m;
        f.fix_reacquire_fixes = self.fix_reacquire_fixes;
        f.height_timeout_s = self.height_timeout_s;
        f.stale_hold_s = self.stale_hold_s;
        f.motor_fault_attitude_error_rad = self.motor_fault_attitude_error_rad;
        f.motor_fault_s = self.motor_fault_s;
        f.motor_fault_cutoff_m = self.motor_fault_cutoff_m;
        f.validate().map_err(|_| QuadStatus::InvalidConfig)?;
        Ok(f)
    }

    /// Checks every field: [`QuadConfig::to_flight_config`], and the filter parameters that
    /// only the FlightController's constructor checks (time constants against the period).
    ///
    /// # Errors
    /// [`QuadStatus::InvalidConfig`].
    pub fn validate(&self) -> Result<(), QuadStatus> {
        FlightController::new(self.to_flight_config()?)
            .map(|_| ())
            .map_err(|_| QuadStatus::InvalidConfig)
    }
}

impl Default for QuadConfig {
    /// [`QuadConfig::thesis`].
    fn default() -> Self {
        Self::thesis()
    }
}

/// Writes the thesis' AR.Drone defaults into `*out`.
///
/// Ownership: `out` is caller-owned; only written. Thread-safety: safe from any thread.
///
/// Returns `QUAD_STATUS_OK`, or `QUAD_STATUS_NULL_POINTER` (nothing written) if `out` is NULL.
///
/// # Safety
/// `out` must be NULL or valid for writing one `quad_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_config_default(out: *mut QuadConfig) -> QuadStatus {
    ffi_boundary!({
        if out.is_null() {
            return QuadStatus::NullPointer;
        }
        // SAFETY: non-NULL, and the caller guarantees it is valid for one write.
        unsafe { out.write(QuadConfig::thesis()) };
        QuadStatus::Ok
    })
}

/// Checks a configuration without creating a controller.
///
/// Returns `QUAD_STATUS_OK`, `QUAD_STATUS_INVALID_CONFIG`, or `QUAD_STATUS_NULL_POINTER`.
/// Ownership: `config` is only read. Thread-safety: safe from any thread.
///
/// # Safety
/// `config` must be NULL or point to a readable `quad_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_config_validate(config: *const QuadConfig) -> QuadStatus {
    ffi_boundary!({
        match try_ref!(config).validate() {
            Ok(()) => QuadStatus::Ok,
            Err(e) => e,
        }
    })
}
