#![doc = include_str!("../README.md")]
//!
//! # Features
//!
//! - `std` (default): the desktop build. Every exported function runs behind
//!   `std::panic::catch_unwind`: a panic (a bug in quad) becomes `QUAD_STATUS_INTERNAL` and
//!   poisons the controller until `quad_controller_reset`. The handle comes from the Rust global
//!   allocator.
//! - without `std`: `#![no_std]`, the firmware build of `quad-ffi/firmware.sh` (profile
//!   `firmware`, `panic = "abort"`). The handle comes from the C library's `malloc` (or from
//!   caller storage with `quad_controller_init`), and the panic handler calls an external symbol
//!   that nothing defines (`quad_ffi_panic_is_reachable`): a panic that the optimiser cannot
//!   prove unreachable fails the link of the C program, so the firmware cannot panic at all.
//!
//! Both builds share one header and one behaviour, and build quad-control with its `libm`
//! feature, so the float results are the same on x86 and on the drones' ARM.
#![no_std]
// The C ABI needs `unsafe`: raw pointers from C are dereferenced (after a NULL check) and the
// exported symbols are `#[unsafe(no_mangle)]`. Every other crate of the family forbids it.
#![allow(
    unsafe_code,
    reason = "the C ABI dereferences caller pointers and exports symbols"
)]

#[cfg(feature = "std")]
extern crate std;

#[macro_use]
mod boundary;
mod config;
mod controller;
mod status;
mod step;
mod types;

pub use config::{
    QUAD_ATTITUDE_COMPLEMENTARY, QUAD_ATTITUDE_DRIVER_KALMAN, QUAD_ATTITUDE_HIGH_PASS,
    QUAD_ATTITUDE_KALMAN, QUAD_POSITION_COMPLEMENTARY, QUAD_POSITION_KALMAN,
    QUAD_POSITION_LOW_PASS, QuadConfig, QuadPidGains, quad_config_default, quad_config_validate,
};
pub use controller::{
    QuadController, quad_controller_align, quad_controller_free, quad_controller_init,
    quad_controller_kill, quad_controller_new, quad_controller_reset, quad_controller_size,
    quad_version,
};
pub use status::{QuadStatus, quad_status_str};
pub use step::{quad_controller_step, quad_controller_step_si, quad_controller_track};
pub use types::{
    QUAD_FAULT_DESCENDING, QUAD_FAULT_FIX_REFUSED, QUAD_FAULT_HEIGHT_REFUSED,
    QUAD_FAULT_HEIGHT_STALE, QUAD_FAULT_MOTOR, QUAD_FAULT_POSITION_STALE, QUAD_G_M_S2,
    QUAD_PWM_MAX, QuadEstimate, QuadMode, QuadOutput, QuadPositionFix, QuadReference, QuadSample,
    QuadSampleSi, QuadSetpoint, QuadSetpointSi, QuadTrajectorySample, fraction_of_pwm,
};
