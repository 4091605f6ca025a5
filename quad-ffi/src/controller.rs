//! The opaque controller handle and the exported step.

use core::alloc::Layout;
use core::ffi::c_char;
use core::panic::AssertUnwindSafe;
use std::alloc::{alloc, dealloc};
use std::panic::catch_unwind;

use quad_control::{FlightController, FlightError, ImuSample, PositionFix, SetPoints};

use crate::config::QuadConfig;
use crate::status::QuadStatus;
use crate::types::{
    QUAD_G_M_S2, QuadOutput, QuadPositionFix, QuadSample, QuadSampleSi, QuadSetpoint,
    QuadSetpointSi,
};

/// Runs `f` behind the panic boundary: a panic becomes [`QuadStatus::Internal`] instead of
/// unwinding into C.
pub(crate) fn boundary(f: impl FnOnce() -> QuadStatus) -> QuadStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(status) => status,
        Err(payload) => {
            forget_payload(payload);
            QuadStatus::Internal
        }
    }
}

/// Disposes of a caught panic's payload without running its destructor: a destructor that
/// panicked in turn would unwind into C (and a drop through the payload's vtable is a call the
/// optimiser cannot prove unwind-free, which keeps std's panic machinery, about 290 KB, linked
/// into the firmware even though no panic is reachable). Leaks the payload's few bytes, once per
/// caught panic (a bug in quad, which `.ci/ffi.sh` checks cannot be reached).
#[cold]
fn forget_payload(payload: Box<dyn core::any::Any + Send>) {
    core::mem::forget(payload);
}

/// The controller: opaque to C. Create with `quad_controller_new`, free with
/// `quad_controller_free`.
///
/// Holds quad-control's `FlightController` (estimators, PIDs, mixer state, the last command)
/// and the configuration's set-point limits. No globals: any number of controllers can run
/// side by side.
#[derive(Debug, Clone, Copy)]
pub struct QuadController {
    fc: FlightController,
    /// Set-point limits, to report clamping (the FlightController clamps silently).
    max_tilt_rad: f32,
    height_min_m: f32,
    height_max_m: f32,
}

/// One step's inputs in the FlightController's units.
#[derive(Debug, Clone, Copy)]
struct StepInput {
    sample: ImuSample,
    setpoints: SetPoints,
    fix: Option<PositionFix>,
    /// The position targets are finite (checked even without a hold, as documented).
    targets_finite: bool,
}

impl QuadController {
    /// A controller at rest (motors off) for a configuration.
    ///
    /// # Errors
    /// [`QuadStatus::InvalidConfig`].
    pub fn new(config: &QuadConfig) -> Result<Self, QuadStatus> {
        let flight = config.to_flight_config()?;
        let fc = FlightController::new(flight).map_err(|_| QuadStatus::InvalidConfig)?;
        Ok(Self {
            fc,
            max_tilt_rad: flight.max_tilt_setpoint_rad,
            height_min_m: flight.height_min_m,
            height_max_m: flight.height_max_m,
        })
    }

    /// The wrapped FlightController (read only).
    #[must_use]
    pub fn flight_controller(&self) -> &FlightController {
        &self.fc
    }

    /// `true` if the step will clamp one of these finite set points.
    fn clamps(&self, sp: &SetPoints) -> bool {
        let tilt = |a: f32| sp.position_m.is_none() && a.abs() > self.max_tilt_rad;
        let h = sp.height_m;
        tilt(sp.roll_rad)
            || tilt(sp.pitch_rad)
            || h < 0.0
            || (h > 0.0 && (h < self.height_min_m || h > self.height_max_m))
    }

    /// One step; returns the status and the output for C.
    fn step(&mut self, input: Option<&StepInput>) -> (QuadStatus, QuadOutput) {
        let Some(input) = input else {
            return (QuadStatus::NullPointer, self.reject());
        };
        if !input.targets_finite {
            return (QuadStatus::InvalidSetpoint, self.reject());
        }
        match self
            .fc
            .step(&input.sample, &input.setpoints, input.fix.as_ref())
        {
            Ok(out) => {
                let status = if out.fix_rejected {
                    QuadStatus::FixRejected
                } else if self.clamps(&input.setpoints) {
                    QuadStatus::SetpointClamped
                } else {
                    QuadStatus::Ok
                };
                (status, QuadOutput::of(&out))
            }
            Err(rejected) => (status_of(&rejected.error), QuadOutput::of(&rejected.output)),
        }
    }

    /// Counts a sample the boundary rejected itself (NULL input, caught panic) as a rejected
    /// sample of the FlightController, so that its held command and failsafe apply alike.
    fn reject(&mut self) -> QuadOutput {
        QuadOutput::of(&self.fc.reject_sample())
    }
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

/// The library's version, `"MAJOR.MINOR.PATCH"` (quad-ffi's Cargo.toml version). Compare it
/// with the header's `QUAD_VERSION_STRING` to catch a header/library mismatch.
///
/// Ownership: static; never free it. Thread-safety: safe from any thread. Never NULL.
///
/// # Safety
/// None: takes no arguments.
#[unsafe(no_mangle)]
pub extern "C" fn quad_version() -> *const c_char {
    const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    VERSION.as_ptr().cast()
}

/// Creates a controller at rest (motors off) from a configuration.
///
/// On `QUAD_STATUS_OK`, `*out` holds a new controller that the caller owns and must release
/// with `quad_controller_free`. On any other status `*out` is set to NULL (if `out` itself is
/// not NULL). This is the only function that allocates (one block of
/// `sizeof` about 1 KiB from the system allocator, `malloc`).
///
/// Returns `QUAD_STATUS_OK`, `QUAD_STATUS_NULL_POINTER` (`config` or `out` NULL),
/// `QUAD_STATUS_INVALID_CONFIG`, `QUAD_STATUS_OUT_OF_MEMORY`, or `QUAD_STATUS_INTERNAL`.
///
/// Thread-safety: safe from any thread; the new controller is not shared with anything.
///
/// # Safety
/// `config` must be NULL or point to a readable `quad_config`; `out` must be NULL or valid
/// for writing one pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_new(
    config: *const QuadConfig,
    out: *mut *mut QuadController,
) -> QuadStatus {
    if out.is_null() {
        return QuadStatus::NullPointer;
    }
    // SAFETY: `out` is non-NULL and the caller guarantees it is writable.
    unsafe { out.write(core::ptr::null_mut()) };
    boundary(|| {
        // SAFETY: the caller guarantees NULL or a readable, aligned quad_config.
        let Some(config) = (unsafe { config.as_ref() }) else {
            return QuadStatus::NullPointer;
        };
        match QuadController::new(config) {
            Ok(c) => {
                // `alloc` instead of `Box::new`: an allocation failure becomes a status here
                // instead of std's out-of-memory handler, which would link std's panic and
                // backtrace code (about 300 KB on ARM) into every driver.
                let layout = Layout::new::<QuadController>();
                // SAFETY: the layout has a non-zero size (the struct holds the controller).
                let p = unsafe { alloc(layout) }.cast::<QuadController>();
                if p.is_null() {
                    return QuadStatus::OutOfMemory;
                }
                // SAFETY: `p` is fresh, aligned and sized for one QuadController; `out` is
                // writable by the caller's guarantee.
                unsafe {
                    p.write(c);
                    out.write(p);
                }
                QuadStatus::Ok
            }
            Err(e) => e,
        }
    })
}

/// Frees a controller made by `quad_controller_new`. NULL is accepted and does nothing.
///
/// Ownership: takes back the controller; `controller` is dangling afterwards.
/// Thread-safety: no other call may use this controller at the same time or afterwards.
///
/// # Safety
/// `controller` must be NULL or a pointer returned by `quad_controller_new` that has not been
/// freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_free(controller: *mut QuadController) {
    if controller.is_null() {
        return;
    }
    // SAFETY: the caller guarantees it came from quad_controller_new (allocated with this
    // layout) and is freed once. QuadController is Copy: nothing to drop.
    unsafe { dealloc(controller.cast(), Layout::new::<QuadController>()) };
}

/// Resets a controller to the state right after `quad_controller_new` (motors off, loops at
/// rest, estimates zero), keeping its configuration. The Kalman attitude filters keep their
/// learned gyro bias (a calibration, not flight state): free and create a new controller to
/// clear that too.
///
/// Returns `QUAD_STATUS_OK` or `QUAD_STATUS_NULL_POINTER`.
/// Thread-safety: no other call may use this controller at the same time.
///
/// # Safety
/// `controller` must be NULL or a live controller from `quad_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_reset(controller: *mut QuadController) -> QuadStatus {
    boundary(|| {
        // SAFETY: the caller guarantees NULL or a live, exclusively used controller.
        match unsafe { controller.as_mut() } {
            None => QuadStatus::NullPointer,
            Some(c) => {
                c.fc.reset();
                QuadStatus::Ok
            }
        }
    })
}

/// Stops the motors now, whatever the mode (emergency stop); the estimators keep running and
/// the next step with a positive height set point starts a new take-off.
///
/// Returns `QUAD_STATUS_OK` or `QUAD_STATUS_NULL_POINTER`.
/// Thread-safety: no other call may use this controller at the same time.
///
/// # Safety
/// `controller` must be NULL or a live controller from `quad_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_kill(controller: *mut QuadController) -> QuadStatus {
    boundary(|| {
        // SAFETY: the caller guarantees NULL or a live, exclusively used controller.
        match unsafe { controller.as_mut() } {
            None => QuadStatus::NullPointer,
            Some(c) => {
                c.fc.kill();
                QuadStatus::Ok
            }
        }
    })
}

/// The step behind the panic boundary, writing `out` as documented.
///
/// # Safety
/// `controller` NULL or live and exclusive; `out` non-NULL and writable.
unsafe fn step_raw(
    controller: *mut QuadController,
    input: Option<StepInput>,
    out: *mut QuadOutput,
) -> QuadStatus {
    // SAFETY: the caller guarantees NULL or a live, exclusively used controller.
    let Some(c) = (unsafe { controller.as_mut() }) else {
        // SAFETY: `out` is non-NULL and writable by the caller's guarantee.
        unsafe { out.write(QuadOutput::OFF) };
        return QuadStatus::NullPointer;
    };
    let snapshot = *c;
    let (status, output) = match catch_unwind(AssertUnwindSafe(|| c.step(input.as_ref()))) {
        Ok(r) => r,
        Err(payload) => {
            forget_payload(payload);
            // A bug in quad: restore the state of before the call, then count the sample as
            // rejected (held command, failsafe).
            *c = snapshot;
            let held = match catch_unwind(AssertUnwindSafe(|| c.reject())) {
                Ok(held) => held,
                Err(payload) => {
                    forget_payload(payload);
                    QuadOutput::of(&snapshot.fc.output())
                }
            };
            (QuadStatus::Internal, held)
        }
    };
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
/// Status, and what `*out` then holds:
/// - `QUAD_STATUS_OK`, `QUAD_STATUS_SETPOINT_CLAMPED`, `QUAD_STATUS_FIX_REJECTED`: the step
///   ran; `*out` is fresh and `rejected_in_row` is 0.
/// - a rejection (`QUAD_STATUS_NULL_POINTER` for `sample` or `setpoint`,
///   `QUAD_STATUS_INVALID_SAMPLE`, `QUAD_STATUS_INVALID_DT`, `QUAD_STATUS_INVALID_SETPOINT`,
///   `QUAD_STATUS_OUT_OF_RANGE`, `QUAD_STATUS_INTERNAL`): the estimates and loops are
///   unchanged and `*out` holds **the command to send**: the last accepted command, with
///   `rejected_in_row` counting the rejections; once `failsafe_after_rejected` samples in a row
///   were rejected with the motors running, the failsafe descent command (`mode` =
///   `QUAD_MODE_FAILSAFE`), and after `failsafe_descent_s` zero. So the driver can always send
///   `out->pwm`, as its 5 ms resend thread would.
/// - `controller` NULL: `QUAD_STATUS_NULL_POINTER` and `*out` is motors off.
/// - `out` NULL: `QUAD_STATUS_NULL_POINTER`; nothing is computed or written.
///
/// No allocation, no locks, no I/O, bounded time. Thread-safety: a controller must not be used
/// by two threads at once; different controllers are independent.
///
/// # Safety
/// `controller` must be NULL or a live controller from `quad_controller_new`; `sample`,
/// `setpoint` and `fix` must each be NULL or point to a readable value of their type; `out`
/// must be NULL or valid for writing one `quad_output`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_step(
    controller: *mut QuadController,
    sample: *const QuadSample,
    setpoint: *const QuadSetpoint,
    fix: *const QuadPositionFix,
    out: *mut QuadOutput,
) -> QuadStatus {
    if out.is_null() {
        return QuadStatus::NullPointer;
    }
    boundary(|| {
        // SAFETY: the caller guarantees NULL or readable, aligned values.
        let (sample, setpoint, fix) = unsafe { (sample.as_ref(), setpoint.as_ref(), fix.as_ref()) };
        let input = match (sample, setpoint) {
            (Some(s), Some(sp)) => Some(StepInput {
                sample: ImuSample {
                    gyro_rad_s: [s.gx_rad_s, s.gy_rad_s, s.gz_rad_s],
                    accel_g: [s.ax_g, s.ay_g, s.az_g],
                    // A non-finite h_cm is refused even without h_meas (as documented).
                    height_m: (s.h_meas != 0 || !s.h_cm.is_finite()).then_some(s.h_cm / 100.0),
                    dt_s: s.dt_s as f32,
                },
                setpoints: setpoints(
                    sp.height_cm / 100.0,
                    sp.roll_rad,
                    sp.pitch_rad,
                    sp.yaw_rad,
                    sp.position_hold,
                    sp.x_target_m,
                    sp.y_target_m,
                ),
                fix: fix.map(|f| PositionFix {
                    x_m: f.x_m,
                    y_m: f.y_m,
                }),
                targets_finite: sp.x_target_m.is_finite() && sp.y_target_m.is_finite(),
            }),
            _ => None,
        };
        // SAFETY: forwarded caller guarantees; `out` is non-NULL.
        unsafe { step_raw(controller, input, out) }
    })
}

/// One control step with a sample in SI units (m/s^2, rad/s, m, s), for the AR.Drone 2 fork of
/// the driver. Same behaviour, statuses and outputs as `quad_controller_step`; the accelerometer
/// is divided by `QUAD_G_M_S2` (9.81) to the G the controller works in. See `quad_sample_si` for
/// the accelerometer sign (+9.81 when level).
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
    if out.is_null() {
        return QuadStatus::NullPointer;
    }
    boundary(|| {
        // SAFETY: the caller guarantees NULL or readable, aligned values.
        let (sample, setpoint, fix) = unsafe { (sample.as_ref(), setpoint.as_ref(), fix.as_ref()) };
        let input = match (sample, setpoint) {
            (Some(s), Some(sp)) => Some(StepInput {
                sample: ImuSample {
                    gyro_rad_s: [s.gx_rad_s, s.gy_rad_s, s.gz_rad_s],
                    accel_g: [
                        s.ax_m_s2 / QUAD_G_M_S2,
                        s.ay_m_s2 / QUAD_G_M_S2,
                        s.az_m_s2 / QUAD_G_M_S2,
                    ],
                    height_m: (s.h_meas != 0 || !s.h_m.is_finite()).then_some(s.h_m),
                    dt_s: s.dt_s as f32,
                },
                setpoints: setpoints(
                    sp.height_m,
                    sp.roll_rad,
                    sp.pitch_rad,
                    sp.yaw_rad,
                    sp.position_hold,
                    sp.x_target_m,
                    sp.y_target_m,
                ),
                fix: fix.map(|f| PositionFix {
                    x_m: f.x_m,
                    y_m: f.y_m,
                }),
                targets_finite: sp.x_target_m.is_finite() && sp.y_target_m.is_finite(),
            }),
            _ => None,
        };
        // SAFETY: forwarded caller guarantees; `out` is non-NULL.
        unsafe { step_raw(controller, input, out) }
    })
}

/// The FlightController's set points (the position target only with a hold).
fn setpoints(
    height_m: f32,
    roll_rad: f32,
    pitch_rad: f32,
    yaw_rad: f32,
    position_hold: i32,
    x_target_m: f32,
    y_target_m: f32,
) -> SetPoints {
    SetPoints {
        height_m,
        roll_rad,
        pitch_rad,
        yaw_rad,
        position_m: (position_hold != 0).then_some([x_target_m, y_target_m]),
    }
}
