//! The exported step, in both unit forms, through one body.

use quad_control::{
    FlightController, FlightError, ImuSample, PositionFix, SetPoints, TrajectorySample,
};

use crate::controller::QuadController;
use crate::status::QuadStatus;
use crate::types::{
    QUAD_G_M_S2, QuadOutput, QuadPositionFix, QuadSample, QuadSampleSi, QuadSetpoint,
    QuadSetpointSi, QuadTrajectorySample,
};

impl From<QuadTrajectorySample> for TrajectorySample {
    /// The x and y the global loop tracks; the rest (height, yaw: the set point's) zero.
    fn from(r: QuadTrajectorySample) -> Self {
        Self {
            position_m: [r.x_m, r.y_m, 0.0],
            velocity_m_s: [r.vx_m_s, r.vy_m_s, 0.0],
            acceleration_m_s2: [r.ax_m_s2, r.ay_m_s2, 0.0],
            ..Self::default()
        }
    }
}

impl From<QuadSample> for ImuSample {
    /// The AR.Drone 1 driver's units: G stays G, cm / 100 to m, the double `dt_s` to float.
    fn from(s: QuadSample) -> Self {
        Self {
            gyro_rad_s: [s.gx_rad_s, s.gy_rad_s, s.gz_rad_s],
            accel_g: [s.ax_g, s.ay_g, s.az_g],
            // A non-finite h_cm is refused even without h_meas (as documented).
            height_m: (s.h_meas != 0 || !s.h_cm.is_finite()).then_some(s.h_cm / 100.0),
            dt_s: s.dt_s as f32,
        }
    }
}

impl From<QuadSampleSi> for ImuSample {
    /// SI: m/s^2 / `QUAD_G_M_S2` to the G the controller works in.
    fn from(s: QuadSampleSi) -> Self {
        Self {
            gyro_rad_s: [s.gx_rad_s, s.gy_rad_s, s.gz_rad_s],
            accel_g: [
                s.ax_m_s2 / QUAD_G_M_S2,
                s.ay_m_s2 / QUAD_G_M_S2,
                s.az_m_s2 / QUAD_G_M_S2,
            ],
            // A non-finite h_m is refused even without h_meas (as documented).
            height_m: (s.h_meas != 0 || !s.h_m.is_finite()).then_some(s.h_m),
            dt_s: s.dt_s as f32,
        }
    }
}

impl From<PositionFix> for QuadPositionFix {
    fn from(f: PositionFix) -> Self {
        Self {
            x_m: f.x_m,
            y_m: f.y_m,
        }
    }
}

impl From<QuadPositionFix> for PositionFix {
    fn from(f: QuadPositionFix) -> Self {
        Self {
            x_m: f.x_m,
            y_m: f.y_m,
        }
    }
}

/// A set point of either unit form, in the FlightController's terms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Command {
    setpoints: SetPoints,
    /// The position targets are finite (checked even without a hold, as documented).
    targets_finite: bool,
}

impl Command {
    fn new(
        height_m: f32,
        roll_rad: f32,
        pitch_rad: f32,
        yaw_rad: f32,
        hold: i32,
        x: f32,
        y: f32,
    ) -> Self {
        Self {
            setpoints: SetPoints {
                height_m,
                roll_rad,
                pitch_rad,
                yaw_rad,
                position_m: (hold != 0).then_some([x, y]),
            },
            targets_finite: x.is_finite() && y.is_finite(),
        }
    }
}

impl From<QuadSetpoint> for Command {
    fn from(s: QuadSetpoint) -> Self {
        let h = s.height_cm / 100.0;
        Self::new(
            h,
            s.roll_rad,
            s.pitch_rad,
            s.yaw_rad,
            s.position_hold,
            s.x_target_m,
            s.y_target_m,
        )
    }
}

impl From<QuadSetpointSi> for Command {
    fn from(s: QuadSetpointSi) -> Self {
        let h = s.height_m;
        Self::new(
            h,
            s.roll_rad,
            s.pitch_rad,
            s.yaw_rad,
            s.position_hold,
            s.x_target_m,
            s.y_target_m,
        )
    }
}

/// Counts a sample that never reached the FlightController (a NULL sample or set point, a
/// non-finite position target) as rejected, so that its held command and failsafe apply alike.
fn count_rejected(fc: &mut FlightController) -> QuadOutput {
    QuadOutput::of(&fc.reject_sample())
}

/// The status for a FlightController rejection.
fn status_of(e: &FlightError) -> QuadStatus {
    match e {
        FlightError::NonFiniteSample => QuadStatus::InvalidSample,
        FlightError::DtOutOfRange => QuadStatus::InvalidDt,
        FlightError::NonFiniteSetPoint => QuadStatus::InvalidSetpoint,
        FlightError::InvalidConfig { .. } => QuadStatus::InvalidConfig,
        _ => QuadStatus::OutOfRange,
    }
}

/// The one body of both exported steps: the NULL checks, the panic boundary around the
/// FlightController's step, the status, `*out`.
///
/// # Safety
/// The contract of `quad_controller_step`.
unsafe fn step<S, P>(
    controller: *mut QuadController,
    sample: *const S,
    setpoint: *const P,
    fix: *const QuadPositionFix,
    out: *mut QuadOutput,
) -> QuadStatus
where
    S: Copy + Into<ImuSample>,
    P: Copy + Into<Command>,
{
    if out.is_null() {
        return QuadStatus::NullPointer;
    }
    // SAFETY: NULL or live and exclusively ours for the call (the caller's contract).
    let Some(c) = (unsafe { controller.as_mut() }) else {
        // SAFETY: `out` is non-NULL and writable (the caller's contract).
        unsafe { out.write(QuadOutput::OFF) };
        return QuadStatus::NullPointer;
    };
    let (status, output) = ffi_boundary!(
        on_panic: {
            // A bug in quad: the state may be half updated, so refuse steps until a reset.
            c.poisoned = true;
            (QuadStatus::Internal, QuadOutput::OFF)
        },
        {
            if c.poisoned {
                return (QuadStatus::Internal, QuadOutput::OFF);
            }
            // SAFETY: each NULL or readable and aligned (the caller's contract); read by value.
            let (sample, setpoint, fix) = unsafe { (sample.as_ref(), setpoint.as_ref(), fix.as_ref()) };
            let (Some(sample), Some(setpoint)) = (sample, setpoint) else {
                return (QuadStatus::NullPointer, count_rejected(&mut c.fc));
            };
            let command: Command = (*setpoint).into();
            if !command.targets_finite {
                return (QuadStatus::InvalidSetpoint, count_rejected(&mut c.fc));
            }
            let fix = fix.map(|f| PositionFix::from(*f));
            match c.fc.step(&(*sample).into(), &command.setpoints, fix.as_ref()) {
                Ok(out) => {
                    let status = if out.fix_rejected {
                        QuadStatus::FixRejected
                    } else if out.setpoint_clamped {
                        QuadStatus::SetpointClamped
                    } else {
                        QuadStatus::Ok
                    };
                    (status, QuadOutput::of(&out))
                }
                Err(rejected) => (status_of(&rejected.error), QuadOutput::of(&rejected.output)),
            }
        }
    );
    // SAFETY: as above.
    unsafe { out.write(output) };
    status
}

/// One control step with a sample in the AR.Drone 1 driver's units (G, rad/s, cm, s); call it
/// once per navboard sample (200 Hz).
///
/// Updates the estimators (attitude, height and vertical speed, the position filter when `fix`
/// is not NULL), runs the mode logic (motors off, take-off ramp, flying, landing, failsafe),
/// the height, attitude and (with a position hold) position loops and the mixer, and writes the
/// four motor commands, the mode, the estimates and the references the loops flew to `*out`.
/// Units in: accelerometer in G as the driver reports it, gyro rad/s, height cm (`/ 100` to m),
/// `dt_s` in s (a double, converted to float); out: SI (`reference.height_m` in m).
///
/// Arguments: `sample` and `setpoint` are required; `fix` is optional (NULL = no camera fix in
/// this sample); `out` is required.
///
/// Hard input limits (the sensors cannot report more; a finite value beyond one rejects the
/// sample with `QUAD_STATUS_OUT_OF_RANGE`): |gyro| <= 100 rad/s per axis, |accelerometer| <=
/// 100 G per axis (981 m/s^2 in the SI form), |height| <= 100 m (10000 cm); `dt_s` within
/// `dt_min_s..dt_max_s` of the configuration (else `QUAD_STATUS_INVALID_DT`).
///
/// Faults (`out->faults`, `QUAD_FAULT_*` bits; `FlightConfig` and `quad_config` name the
/// thresholds): a new height or a fix far from the filter's prediction is refused
/// (`HEIGHT_REFUSED`, `FIX_REFUSED`) until enough consistent refusals show a real step; a
/// height stale in flight holds the hover thrust (`HEIGHT_STALE`), a position hold without
/// fixes holds level (`POSITION_STALE`), each for `stale_hold_s`, then descends
/// (`DESCENDING`, mode `QUAD_MODE_LANDING`); a motor that cannot deliver (`MOTOR`) lands giving
/// up yaw and stops the motors below `motor_fault_cutoff_m`. A driver logs the bits and may
/// warn the pilot; the controller reacts by itself.
///
/// Status, and what `*out` then holds:
/// - `QUAD_STATUS_OK`, `QUAD_STATUS_SETPOINT_CLAMPED`, `QUAD_STATUS_FIX_REJECTED`: the step
///   ran; `*out` is fresh and `rejected_in_row` is 0.
/// - a rejection (`QUAD_STATUS_NULL_POINTER` for `sample` or `setpoint`,
///   `QUAD_STATUS_INVALID_SAMPLE`, `QUAD_STATUS_INVALID_DT`, `QUAD_STATUS_INVALID_SETPOINT`,
///   `QUAD_STATUS_OUT_OF_RANGE`): the sample counts as rejected, the estimates and loops are
///   unchanged and `*out` holds **the command to send**, with `rejected_in_row` counting the
///   rejections: in closed-loop flight (`QUAD_MODE_FLYING`, `QUAD_MODE_LANDING`) the last
///   accepted command levelled, all four motors at the root mean square of its speeds (the
///   same total thrust, no torque: held through a burst of rejected samples, the last torque
///   would turn the drone by an angle no estimate records); in the take-off ramp the last
///   accepted command as it was; motors off stay off. Once `failsafe_after_rejected` samples
///   in a row were rejected with the motors running, the failsafe descent command (`mode` =
///   `QUAD_MODE_FAILSAFE`), and after `failsafe_descent_s` zero. So the driver can always send
///   `out->pwm`, as its 5 ms resend thread would.
/// - `controller` NULL: `QUAD_STATUS_NULL_POINTER` and `*out` is motors off.
/// - `out` NULL: `QUAD_STATUS_NULL_POINTER`; nothing is read, computed, counted or written.
/// - `QUAD_STATUS_INTERNAL` (desktop build only; a bug in quad): a panic was caught in this
///   step or an earlier one. The controller is poisoned: `*out` is motors off and every step
///   returns `QUAD_STATUS_INTERNAL` until `quad_controller_reset`. The firmware build cannot
///   panic (proven when it links), so it never returns this.
///
/// No allocation, no locks, no I/O, bounded time. Thread-safety: a controller must not be used
/// by two threads at once; different controllers are independent.
///
/// # Safety
/// `controller` must be NULL or a live controller; `sample`, `setpoint` and `fix` must each be
/// NULL or point to a readable value of their type; `out` must be NULL or valid for writing one
/// `quad_output`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_step(
    controller: *mut QuadController,
    sample: *const QuadSample,
    setpoint: *const QuadSetpoint,
    fix: *const QuadPositionFix,
    out: *mut QuadOutput,
) -> QuadStatus {
    // SAFETY: forwarded contract.
    unsafe { step(controller, sample, setpoint, fix, out) }
}

/// One control step with a sample in SI units (m/s^2, rad/s, m, s), for the AR.Drone 2 fork of
/// the driver. Same behaviour, limits, statuses and outputs as `quad_controller_step`; the
/// accelerometer is divided by `QUAD_G_M_S2` (9.81) to the G the controller works in. See
/// `quad_sample_si` for the accelerometer sign (+9.81 when level).
///
/// # Safety
/// As for `quad_controller_step`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_step_si(
    controller: *mut QuadController,
    sample: *const QuadSampleSi,
    setpoint: *const QuadSetpointSi,
    fix: *const QuadPositionFix,
    out: *mut QuadOutput,
) -> QuadStatus {
    // SAFETY: forwarded contract.
    unsafe { step(controller, sample, setpoint, fix, out) }
}

/// Gives the next step (`quad_controller_step` or `quad_controller_step_si`) a moving
/// reference to track: with `position_hold` set in flight, that step's global loop flies
/// `reference` with velocity and acceleration feed-forward (quad-control's
/// `FlightController::track`) instead of holding the set point's `x_target_m`, `y_target_m`
/// still. The next step consumes it, accepted or rejected: call this before every step that
/// should track (a trajectory generator's sample for the step's time). Without it the step is
/// the thesis' cascade.
///
/// Returns `QUAD_STATUS_OK`; `QUAD_STATUS_NULL_POINTER` (a NULL `controller` or `reference`)
/// or `QUAD_STATUS_INVALID_SETPOINT` (a NaN or infinite field), and then nothing is stored.
/// Thread-safety: no other call may use this controller at the same time.
///
/// # Safety
/// `controller` must be NULL or a live controller; `reference` NULL or a readable
/// `quad_trajectory_sample`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_track(
    controller: *mut QuadController,
    reference: *const QuadTrajectorySample,
) -> QuadStatus {
    ffi_boundary!({
        let c = try_mut!(controller);
        let r = try_ref!(reference);
        match c.fc.track(&TrajectorySample::from(*r)) {
            Ok(()) => QuadStatus::Ok,
            Err(_) => QuadStatus::InvalidSetpoint,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::QuadConfig;
    use crate::controller::quad_controller_reset;

    /// A poisoned controller (what a caught panic leaves) refuses every step with
    /// `QUAD_STATUS_INTERNAL` and motors off, also with NULL inputs, until a reset.
    #[test]
    fn poisoned_controller_refuses_steps_until_reset() {
        let mut c = QuadController::new(&QuadConfig::thesis()).expect("valid");
        let s = QuadSample {
            dt_s: 0.005,
            az_g: 1.0,
            h_cm: 30.0,
            h_meas: 1,
            ..QuadSample::default()
        };
        let sp = QuadSetpoint {
            height_cm: 80.0,
            ..QuadSetpoint::default()
        };
        let mut out = QuadOutput::default();
        // SAFETY: a live controller and valid pointers, here and below.
        let status = unsafe { quad_controller_step(&mut c, &s, &sp, core::ptr::null(), &mut out) };
        assert_eq!(status, QuadStatus::Ok);
        assert!(out.pwm.iter().all(|&p| p > 0));
        c.poisoned = true;
        for _ in 0..3 {
            let status =
                unsafe { quad_controller_step(&mut c, &s, &sp, core::ptr::null(), &mut out) };
            assert_eq!(status, QuadStatus::Internal);
            assert_eq!(out, QuadOutput::OFF);
            let status = unsafe {
                quad_controller_step(&mut c, core::ptr::null(), &sp, core::ptr::null(), &mut out)
            };
            assert_eq!(status, QuadStatus::Internal);
        }
        assert!(c.is_poisoned());
        assert_eq!(unsafe { quad_controller_reset(&mut c) }, QuadStatus::Ok);
        assert!(!c.is_poisoned());
        let status = unsafe { quad_controller_step(&mut c, &s, &sp, core::ptr::null(), &mut out) };
        assert_eq!(status, QuadStatus::Ok);
    }
}
