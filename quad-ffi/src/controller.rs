//! The opaque controller handle: creation (heap or caller storage), reset, kill, free.

use core::alloc::Layout;
use core::ffi::{c_char, c_void};

use quad_control::FlightController;

use crate::boundary::{allocate, release};
use crate::config::QuadConfig;
use crate::status::QuadStatus;

/// The controller: opaque to C. Create with `quad_controller_new` (heap) or
/// `quad_controller_init` (caller storage), release with `quad_controller_free`.
///
/// Holds quad-control's `FlightController` (estimators, PIDs, mixer state, the last command)
/// and whether a caught panic poisoned it. No globals: any number of controllers can run
/// side by side. `Clone` for tests (a copy made in Rust is a value, not a handle to free).
#[derive(Debug, Clone)]
pub struct QuadController {
    pub(crate) fc: FlightController,
    /// A panic was caught inside a call on this controller (std build only; a bug in quad):
    /// its state cannot be trusted, so steps are refused until `quad_controller_reset`.
    pub(crate) poisoned: bool,
    /// Made by `quad_controller_new` (so `quad_controller_free` releases it), not by
    /// `quad_controller_init` in the caller's storage.
    on_heap: bool,
}

// `malloc` aligns for any fundamental type: at least 8 bytes on every target the driver runs on.
const _: () = assert!(core::mem::align_of::<QuadController>() <= 8);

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
            poisoned: false,
            on_heap: false,
        })
    }

    /// The wrapped FlightController (read only).
    #[must_use]
    pub fn flight_controller(&self) -> &FlightController {
        &self.fc
    }

    /// `true` once a panic was caught in a call on this controller (std build; a bug in quad):
    /// the step then returns `QUAD_STATUS_INTERNAL` until `quad_controller_reset`.
    #[must_use]
    pub fn is_poisoned(&self) -> bool {
        self.poisoned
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

/// Bytes of storage a controller needs, for `quad_controller_init`: `sizeof` of the opaque
/// `quad_controller` of this library build (the same for the desktop and firmware builds of one
/// target; it can change between versions, so ask at run time rather than hard-coding it).
///
/// # Safety
/// None: takes no arguments.
#[unsafe(no_mangle)]
pub extern "C" fn quad_controller_size() -> usize {
    core::mem::size_of::<QuadController>()
}

/// Alignment in bytes the storage of `quad_controller_init` must have (at most 8; `malloc`'d
/// memory and a `double` array always qualify).
///
/// # Safety
/// None: takes no arguments.
#[unsafe(no_mangle)]
pub extern "C" fn quad_controller_align() -> usize {
    core::mem::align_of::<QuadController>()
}

/// Writes `c` into `p` and hands it out through `out`.
///
/// # Safety
/// `p` is aligned, writable storage for one `QuadController`; `out` is writable.
unsafe fn emplace(
    p: *mut QuadController,
    c: QuadController,
    on_heap: bool,
    out: *mut *mut QuadController,
) -> QuadStatus {
    // SAFETY: the caller's guarantees.
    unsafe {
        p.write(QuadController { on_heap, ..c });
        out.write(p);
    }
    QuadStatus::Ok
}

/// Creates a controller at rest (motors off) from a configuration, in one block from the
/// system allocator (`malloc`).
///
/// On `QUAD_STATUS_OK`, `*out` holds a new controller that the caller owns and must release
/// with `quad_controller_free`. On any other status `*out` is set to NULL (if `out` itself is
/// not NULL). This and `quad_controller_init` are the only functions that write a controller;
/// this is the only one that allocates. Without a heap, use `quad_controller_init`.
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
    ffi_boundary!({
        let config = try_ref!(config);
        // Built first, so that a bad configuration allocates nothing.
        let c = match QuadController::new(config) {
            Ok(c) => c,
            Err(e) => return e,
        };
        let layout = Layout::new::<QuadController>();
        // SAFETY: the layout has a non-zero size (the struct holds the controller).
        let p = unsafe { allocate(layout) }.cast::<QuadController>();
        if p.is_null() {
            return QuadStatus::OutOfMemory;
        }
        // SAFETY: `p` is fresh, aligned (allocate's guarantee) and sized for one controller;
        // `out` is writable.
        unsafe { emplace(p, c, true, out) }
    })
}

/// Creates a controller at rest (motors off) from a configuration in caller-provided storage:
/// no allocation, for firmware without a heap (or to keep the controller in a static buffer).
///
/// `storage` must hold `storage_size >= quad_controller_size()` bytes aligned to
/// `quad_controller_align()`; it then belongs to the controller until the caller stops using
/// it (nothing needs to be released: `quad_controller_free` on it does nothing). On
/// `QUAD_STATUS_OK`, `*out` is the controller (the same address as `storage`); on any other
/// status `*out` is set to NULL (if `out` is not NULL) and the storage is not written.
///
/// Returns `QUAD_STATUS_OK`, `QUAD_STATUS_NULL_POINTER` (`storage`, `config` or `out` NULL),
/// `QUAD_STATUS_INVALID_STORAGE` (too small or misaligned), `QUAD_STATUS_INVALID_CONFIG`, or
/// `QUAD_STATUS_INTERNAL`.
///
/// # Safety
/// `storage` must be NULL or valid for writing `storage_size` bytes, not used for anything
/// else while the controller lives; `config` NULL or a readable `quad_config`; `out` NULL or
/// valid for writing one pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_init(
    storage: *mut c_void,
    storage_size: usize,
    config: *const QuadConfig,
    out: *mut *mut QuadController,
) -> QuadStatus {
    if out.is_null() {
        return QuadStatus::NullPointer;
    }
    // SAFETY: `out` is non-NULL and the caller guarantees it is writable.
    unsafe { out.write(core::ptr::null_mut()) };
    ffi_boundary!({
        let config = try_ref!(config);
        if storage.is_null() {
            return QuadStatus::NullPointer;
        }
        let p = storage.cast::<QuadController>();
        if storage_size < quad_controller_size() || !p.is_aligned() {
            return QuadStatus::InvalidStorage;
        }
        let c = match QuadController::new(config) {
            Ok(c) => c,
            Err(e) => return e,
        };
        // SAFETY: non-NULL, large enough and aligned (checked), writable by the caller's
        // guarantee; `out` is writable.
        unsafe { emplace(p, c, false, out) }
    })
}

/// Releases a controller. NULL is accepted and does nothing. A controller of
/// `quad_controller_new` is freed; one of `quad_controller_init` is only forgotten (its
/// storage is the caller's).
///
/// Ownership: takes back the controller; `controller` is dangling afterwards.
/// Thread-safety: no other call may use this controller at the same time or afterwards.
///
/// # Safety
/// `controller` must be NULL or a live controller from `quad_controller_new` or
/// `quad_controller_init` that has not been freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_free(controller: *mut QuadController) {
    // SAFETY: NULL or live, by the caller's guarantee.
    let Some(c) = (unsafe { controller.as_ref() }) else {
        return;
    };
    if c.on_heap {
        // SAFETY: made by quad_controller_new with this layout, released once. Nothing in a
        // QuadController needs dropping.
        unsafe { release(controller.cast(), Layout::new::<QuadController>()) };
    }
}

/// Resets a controller to the state right after its creation (motors off, loops at rest,
/// estimates zero, not poisoned), keeping its configuration. The Kalman attitude filters keep
/// their learned gyro bias (a calibration, not flight state): free and create a new controller
/// to clear that too.
///
/// Returns `QUAD_STATUS_OK` or `QUAD_STATUS_NULL_POINTER`.
/// Thread-safety: no other call may use this controller at the same time.
///
/// # Safety
/// `controller` must be NULL or a live controller.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_reset(controller: *mut QuadController) -> QuadStatus {
    ffi_boundary!({
        let c = try_mut!(controller);
        c.fc.reset();
        c.poisoned = false;
        QuadStatus::Ok
    })
}

/// Stops the motors now, whatever the mode (emergency stop); the estimators keep running and
/// the next step with a positive height set point starts a new take-off. (A poisoned
/// controller stays poisoned: only `quad_controller_reset` clears it.)
///
/// Returns `QUAD_STATUS_OK` or `QUAD_STATUS_NULL_POINTER`.
/// Thread-safety: no other call may use this controller at the same time.
///
/// # Safety
/// `controller` must be NULL or a live controller.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn quad_controller_kill(controller: *mut QuadController) -> QuadStatus {
    ffi_boundary!({
        let c = try_mut!(controller);
        c.fc.kill();
        QuadStatus::Ok
    })
}
