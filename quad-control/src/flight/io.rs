//! What goes into a step and what comes out: the sample, the set points, the position fix,
//! the estimate, the output record and the errors; and the check of a whole sample against
//! the documented plausible ranges, made before any stage updates anything.

use core::fmt;

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_estimators::{EstimatorError, MAX_POSITION_FIX_M};

use crate::global::{GlobalError, PositionEstimate};
use crate::local::{LocalError, LocalSetpoint};
use crate::mixer::ChannelLimits;
use crate::util::all_finite;

/// Largest accepted gyro rate magnitude per axis, rad/s (the AR.Drone's gyro reads +-2000
/// deg/s, about 35 rad/s).
pub const MAX_GYRO_RAD_S: f32 = 100.0;
/// Largest accepted accelerometer magnitude per axis, G.
pub const MAX_ACCEL_G: f32 = 100.0;
/// Largest accepted altimeter height, m: new heights must lie in `[0, MAX_HEIGHT_M]`. The
/// AR.Drone's sonar reads up to about 6 m; below 0.26 m (on the ground) it reads a nearly
/// constant value, which is accepted as it is (the landing logic and the take-off from the
/// ground need it): heights from 0 to about 0.26 m are the ground band, not a measurement of
/// the height there.
pub const MAX_HEIGHT_M: f32 = 10.0;

/// Full scale of the motor board's 9-bit PWM command.
pub const PWM_FULL_SCALE: u16 = 511;

/// One calibrated navboard sample, in SI units except the accelerometer (G, as the AR.Drone 1
/// driver reports it). Body frame x forward, y left, z up.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuSample {
    /// Gyro (p, q, r): roll right +, pitch nose-down +, yaw left +, rad/s, each within
    /// `+-MAX_GYRO_RAD_S`.
    pub gyro_rad_s: [f32; 3],
    /// Accelerometer specific force (x, y, z), G (`z = +1` when level), each within
    /// `+-MAX_ACCEL_G`. For the AR.Drone 2 (m/s^2, z about -9.81 when level) divide by -9.81
    /// first.
    pub accel_g: [f32; 3],
    /// A new altimeter height above ground, m (the driver's cm / 100, when its `h_meas` flag is
    /// set), in `[0, MAX_HEIGHT_M]`; `None` when no new reading came with this sample.
    pub height_m: Option<f32>,
    /// Time since the previous sample, s, in `[dt_min_s, dt_max_s]`.
    pub dt_s: f32,
}

/// A horizontal position fix (camera, Kinect) in the earth frame, m, plausible within
/// `+-MAX_POSITION_FIX_M` per axis (quad-estimators' range of its position filters: a fix
/// beyond it, or not finite, is refused before any filter sees it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PositionFix {
    /// Earth x, m.
    pub x_m: f32,
    /// Earth y, m.
    pub y_m: f32,
}

impl PositionFix {
    /// `true` if both coordinates are finite and within `+-MAX_POSITION_FIX_M`.
    #[must_use]
    pub fn is_plausible(&self) -> bool {
        // False for NaN and infinities too.
        self.x_m.abs() <= MAX_POSITION_FIX_M && self.y_m.abs() <= MAX_POSITION_FIX_M
    }
}

/// The set points of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SetPoints {
    /// Height above ground, m. `<= 0` means motors off (as in the driver): from the ground the
    /// motors stay off; in flight the controller lands first (controlled descent). A negative
    /// value is flown as 0, and positive values are clamped to `[height_min_m, height_max_m]`;
    /// both are reported as [`FlightOutput::setpoint_clamped`].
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

/// What the controller is doing (for reporting; the controller's own mode carries its data).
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
    /// [`FlightMode::Landing`] that positive height set points do not interrupt. After a
    /// failsafe the controller takes off again once the height set point has been `<= 0`, or
    /// right away after [`crate::FlightController::kill`] or
    /// [`crate::FlightController::reset`] (a take-off always needs a height set point `> 0`).
    Failsafe,
}

/// The state estimate: what the control stage flies, and the telemetry.
///
/// [`crate::FlightController`] builds it from its filters; the simulator's perfect mode builds
/// it from the true state and gives it to [`crate::FlightLoops`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// Roll phi, rad.
    pub roll_rad: f32,
    /// Pitch theta, rad.
    pub pitch_rad: f32,
    /// Yaw psi, rad, wrapped to (-pi, pi].
    pub yaw_rad: f32,
    /// Body rates (p, q, r) from the gyro, rad/s: the derivative inputs of the attitude PIDs (as
    /// in the thesis and the driver; equal to the Euler rates near level).
    pub body_rate_rad_s: [f32; 3],
    /// Height above ground, m: the last altimeter reading the innovation gate accepted (or the
    /// prediction that stood in for a refused one, see [`Faults::height_refused`]).
    pub height_m: f32,
    /// Vertical speed, m/s (up positive): the regression over the last 3 heights.
    pub vertical_speed_m_s: f32,
    /// Horizontal position and velocity (earth frame).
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
    /// height and attitude PIDs were given (see [`crate::FlightController::reference`]).
    pub reference: LocalSetpoint,
    /// Which mixer channels were limited in the last closed-loop step.
    pub limits: ChannelLimits,
    /// `true` if a position fix came with this sample but was refused (not finite, beyond
    /// `MAX_POSITION_FIX_M`, or outside the innovation gate: then also
    /// [`Faults::fix_refused`]): no filter saw it, and the rest of the sample was used.
    pub fix_rejected: bool,
    /// `true` if the user's height set point (negative, flown as 0; or positive, outside
    /// `[height_min_m, height_max_m]`) or roll or pitch set point (beyond `max_tilt_setpoint_rad`, without a position set point)
    /// was clamped in this step.
    pub setpoint_clamped: bool,
    /// Rejected samples in a row, up to and including this one (0 after an accepted sample).
    pub rejected_in_a_row: u32,
    /// The sensor and motor faults the controller sees and is reacting to (all `false` in a
    /// flight without faults); see [`Faults`].
    pub faults: Faults,
}

/// The faults the step detected and is handling, for the driver to read
/// ([`FlightOutput::faults`]; the C API's `quad_output.faults` bits `QUAD_FAULT_*`).
///
/// | flag | set when | reaction |
/// |---|---|---|
/// | `height_refused` | this sample's new height lay outside `height_gate_m` of the prediction | the prediction stands in for it (height and regression window), until `height_reacquire_readings` consistent refused readings are taken as a real step |
/// | `fix_refused` | this sample's fix lay outside `fix_gate_m` of the prediction (per axis) | no filter sees it, until `fix_reacquire_fixes` consistent refused fixes restart the filter on the new position |
/// | `height_stale` | no accepted height for longer than `height_timeout_s` in closed-loop flight | the thrust is held at hover (tilt compensated), the attitude and position loops fly on; after `stale_hold_s` more, a descent at `failsafe_thrust_fraction` of hover for `failsafe_descent_s`, then motors off |
/// | `position_stale` | a position set point is flown and the last fix is older than `fix_timeout_s` | level hold on the gyro (tilt references zero); after `stale_hold_s` more, a closed-loop landing that positive set points do not interrupt |
/// | `motor_fault` | roll or pitch missed its reference by more than `motor_fault_attitude_error_rad` with a mixer channel limited, for longer than `motor_fault_s` | a landing giving up yaw (yaw reference = estimate), motors off below `motor_fault_cutoff_m`; latched until the next take-off |
/// | `descending` | a stale sensor's or a motor fault's descent is under way | as above |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Faults {
    /// The new height of this sample was refused by the innovation gate.
    pub height_refused: bool,
    /// The position fix of this sample was refused by the innovation gate.
    pub fix_refused: bool,
    /// No accepted height for longer than `height_timeout_s` while flying.
    pub height_stale: bool,
    /// No fix for longer than `fix_timeout_s` while a position set point is flown.
    pub position_stale: bool,
    /// A motor cannot deliver (latched until the next take-off).
    pub motor_fault: bool,
    /// The descent of a stale sensor or a motor fault is under way.
    pub descending: bool,
}

/// Why a sample (or a configuration) was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FlightError {
    /// A configuration field is out of its documented range.
    InvalidConfig {
        /// The field's name (nested fields as `attitude_estimator.time_constant_s`).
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
    /// A gyro or accelerometer value is outside what the sensors can report (`MAX_GYRO_RAD_S`,
    /// `MAX_ACCEL_G`).
    SampleOutOfRange,
    /// A new height is outside the altimeter's range `[0, MAX_HEIGHT_M]` (negative, or beyond).
    HeightOutOfRange,
    /// A set point is NaN or infinite.
    NonFiniteSetPoint,
    /// The sample never reached the controller ([`crate::FlightController::reject_sample`]:
    /// for example a NULL pointer at the C boundary).
    MissingSample,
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
            FlightError::HeightOutOfRange => f.write_str("height is outside the altimeter's range"),
            FlightError::NonFiniteSetPoint => f.write_str("set point is NaN or infinite"),
            FlightError::MissingSample => f.write_str("the sample never reached the controller"),
        }
    }
}

impl core::error::Error for FlightError {}

/// A rejected step: why, and what to send to the motors anyway.
///
/// `output` holds the command to send (unchanged estimates, `rejected_in_a_row` counted up):
/// in closed-loop flight ([`FlightMode::Flying`], [`FlightMode::Landing`]) the last valid
/// command levelled, all four motors at the root mean square of its speeds (the same total
/// thrust, no torque: the last torque answered an attitude the loops no longer see, and held
/// through a burst of rejected samples it would turn the drone by an angle no estimate records);
/// during the take-off ramp the last valid command as it was; with the motors off zero. Once
/// `failsafe_after_rejected` samples in a row were rejected while the motors ran, it holds the
/// failsafe descent command, and after `failsafe_descent_s` zero.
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

/// Checks every input of a step against its documented range: dt, gyro, accelerometer, a new
/// height, the set points; returns the fix if it is plausible ([`PositionFix::is_plausible`]).
/// An implausible fix is refused alone, not the sample.
#[inline]
pub(super) fn check_sample<'a>(
    s: &ImuSample,
    sp: &SetPoints,
    fix: Option<&'a PositionFix>,
    dt_min_s: f32,
    dt_max_s: f32,
) -> Result<Option<&'a PositionFix>, FlightError> {
    if !(s.dt_s >= dt_min_s && s.dt_s <= dt_max_s) {
        return Err(FlightError::DtOutOfRange);
    }
    let [p, q, r] = s.gyro_rad_s;
    let [ax, ay, az] = s.accel_g;
    // `|x| <= limit` is false for NaN and infinities too; only a sample out of range is looked
    // at again to name the error.
    let in_range = p.abs() <= MAX_GYRO_RAD_S
        && q.abs() <= MAX_GYRO_RAD_S
        && r.abs() <= MAX_GYRO_RAD_S
        && ax.abs() <= MAX_ACCEL_G
        && ay.abs() <= MAX_ACCEL_G
        && az.abs() <= MAX_ACCEL_G;
    if !in_range {
        return Err(if all_finite(&[p, q, r, ax, ay, az]) {
            FlightError::SampleOutOfRange
        } else {
            FlightError::NonFiniteSample
        });
    }
    if let Some(h) = s.height_m
        && !(0.0..=MAX_HEIGHT_M).contains(&h)
    {
        return Err(if h.is_finite() {
            FlightError::HeightOutOfRange
        } else {
            FlightError::NonFiniteSample
        });
    }
    if !(all_finite(&[sp.height_m, sp.roll_rad, sp.pitch_rad, sp.yaw_rad])
        && sp.position_m.is_none_or(|[x, y]| all_finite(&[x, y])))
    {
        return Err(FlightError::NonFiniteSetPoint);
    }
    Ok(fix.filter(|f| f.is_plausible()))
}
