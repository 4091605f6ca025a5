//! The one status enum of the C API.

use core::ffi::{CStr, c_char};
use core::fmt;

/// Result of every `quad_` function that can fail.
///
/// Values are explicit and stable (part of the ABI); new values may be added at the end, so a
/// C `switch` over it needs a `default:` branch.
///
/// Values below 16 (`QUAD_STATUS_OK`, `QUAD_STATUS_SETPOINT_CLAMPED`,
/// `QUAD_STATUS_FIX_REJECTED`) mean the call did its work (for the step: the output is fresh).
/// Every value from `QUAD_STATUS_NULL_POINTER` (16) up means the call was rejected: the outputs
/// hold what each function documents (for the step: the command to send, see
/// `quad_controller_step`). Test `status >= QUAD_STATUS_NULL_POINTER` for "rejected".
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[must_use]
pub enum QuadStatus {
    /// Success: the output is fresh.
    Ok = 0,
    /// The step ran with a set point clamped to the configured limits (roll or pitch beyond
    /// `max_tilt_rad` without a position hold, a positive height outside
    /// `height_min_m..height_max_m`, a negative height taken as 0 = motors off); the output is
    /// fresh.
    SetpointClamped = 1,
    /// The step ran but the position fix had a NaN or infinite field, lay beyond 1e4 m, or
    /// was refused by the innovation gate (`QUAD_FAULT_FIX_REFUSED`, `fix_gate_m`), and was
    /// dropped (the rest of the sample was used); the output is fresh. Reported before
    /// `SETPOINT_CLAMPED`.
    FixRejected = 2,
    /// A required pointer argument was NULL. What was written then is each function's own
    /// rule: the out-pointers that are not NULL are set as documented (`quad_controller_new`:
    /// `*out` = NULL); the step with a NULL `sample` or `setpoint` counts the sample as rejected
    /// (toward the failsafe) and writes the command to send, with a NULL `controller` it writes
    /// motors off, with a NULL `out` it does nothing at all.
    NullPointer = 16,
    /// The configuration failed validation (a gain, limit or time constant out of its range).
    InvalidConfig = 17,
    /// A sample field (accelerometer, gyro, height) was NaN or infinite (or became infinite in
    /// the unit conversion).
    InvalidSample = 18,
    /// `dt_s` was NaN, outside `dt_min_s..dt_max_s` of the config (0, negative and huge
    /// included).
    InvalidDt = 19,
    /// A set point (also a position target without a hold) was NaN or infinite.
    InvalidSetpoint = 20,
    /// A finite sample that an estimator or loop cannot take (it would overflow).
    OutOfRange = 21,
    /// An internal error was caught at the C boundary (a Rust panic: a bug in quad; desktop
    /// build only, the firmware build cannot panic). The controller is poisoned: the step
    /// writes motors off and returns this until `quad_controller_reset`.
    Internal = 22,
    /// `quad_controller_new` could not allocate the controller.
    OutOfMemory = 23,
    /// The storage given to `quad_controller_init` is smaller than `quad_controller_size()` or
    /// not aligned to `quad_controller_align()`.
    InvalidStorage = 24,
}

impl QuadStatus {
    /// `true` for the values below 16 ([`QuadStatus::Ok`], [`QuadStatus::SetpointClamped`],
    /// [`QuadStatus::FixRejected`]): the call did its work.
    ///
    /// # Example
    /// ```
    /// use quad_ffi::QuadStatus;
    /// assert!(QuadStatus::SetpointClamped.is_applied());
    /// assert!(!QuadStatus::InvalidDt.is_applied());
    /// ```
    #[must_use]
    pub fn is_applied(self) -> bool {
        (self as i32) < (Self::NullPointer as i32)
    }

    /// A short, static, English description (also what `quad_status_str` returns).
    ///
    /// # Example
    /// ```
    /// use quad_ffi::QuadStatus;
    /// assert_eq!(QuadStatus::NullPointer.description(), "a required pointer was NULL");
    /// ```
    #[must_use]
    pub fn description(self) -> &'static str {
        self.description_c().to_str().unwrap_or("")
    }

    /// [`QuadStatus::description`] as a NUL-terminated C string.
    pub(crate) fn description_c(self) -> &'static CStr {
        match self {
            Self::Ok => c"ok",
            Self::SetpointClamped => c"set point clamped to the configured limits",
            Self::FixRejected => {
                c"position fix refused (not finite, out of range or outside the gate), dropped"
            }
            Self::NullPointer => c"a required pointer was NULL",
            Self::InvalidConfig => c"invalid configuration",
            Self::InvalidSample => c"sample field NaN or infinite",
            Self::InvalidDt => c"dt NaN or outside dt_min_s..dt_max_s",
            Self::InvalidSetpoint => c"set point NaN or infinite",
            Self::OutOfRange => c"sample out of the estimators' range",
            Self::Internal => c"internal error caught at the C boundary",
            Self::OutOfMemory => c"out of memory",
            Self::InvalidStorage => c"controller storage too small or misaligned",
        }
    }

    /// The status with the raw value `value`, if there is one.
    ///
    /// # Example
    /// ```
    /// use quad_ffi::QuadStatus;
    /// assert_eq!(QuadStatus::from_raw(19), Some(QuadStatus::InvalidDt));
    /// assert_eq!(QuadStatus::from_raw(2), Some(QuadStatus::FixRejected));
    /// assert_eq!(QuadStatus::from_raw(3), None);
    /// ```
    #[must_use]
    pub fn from_raw(value: i32) -> Option<Self> {
        ALL_STATUSES.into_iter().find(|s| *s as i32 == value)
    }
}

/// Every status, in value order.
pub(crate) const ALL_STATUSES: [QuadStatus; 12] = [
    QuadStatus::Ok,
    QuadStatus::SetpointClamped,
    QuadStatus::FixRejected,
    QuadStatus::NullPointer,
    QuadStatus::InvalidConfig,
    QuadStatus::InvalidSample,
    QuadStatus::InvalidDt,
    QuadStatus::InvalidSetpoint,
    QuadStatus::OutOfRange,
    QuadStatus::Internal,
    QuadStatus::OutOfMemory,
    QuadStatus::InvalidStorage,
];

impl fmt::Display for QuadStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.description())
    }
}

/// A short, static, NUL-terminated English description of a status value.
///
/// Takes the raw `int` so that any value is safe to pass: values that are not a
/// `quad_status` give `"unknown status"`.
///
/// Ownership: the string is static; never free it. Thread-safety: safe from any thread.
/// Never returns NULL.
///
/// # Safety
/// None: any value is accepted.
#[unsafe(no_mangle)]
pub extern "C" fn quad_status_str(status: i32) -> *const c_char {
    match QuadStatus::from_raw(status) {
        Some(s) => s.description_c().as_ptr(),
        None => c"unknown status".as_ptr(),
    }
}
