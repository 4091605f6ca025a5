#![doc = include_str!("../README.md")]
//!
//! # Features
//!
//! None. quad-ffi always uses `std` (for the panic boundary, `std::panic::catch_unwind`) and
//! builds quad-control with its `libm` feature, so the float results are the same on x86 and
//! on the drone's 32-bit ARM.
// The C ABI needs `unsafe`: raw pointers from C are dereferenced (after a NULL check) and the
// exported symbols are `#[unsafe(no_mangle)]`. Every other crate of the family forbids it.
#![allow(
    unsafe_code,
    reason = "the C ABI dereferences caller pointers and exports symbols"
)]

mod config;
mod controller;
mod status;
mod types;

pub use config::{
    QUAD_ATTITUDE_COMPLEMENTARY, QUAD_ATTITUDE_DRIVER_KALMAN, QUAD_ATTITUDE_HIGH_PASS,
    QUAD_ATTITUDE_KALMAN, QUAD_POSITION_COMPLEMENTARY, QUAD_POSITION_KALMAN,
    QUAD_POSITION_LOW_PASS, QuadConfig, QuadPidGains, quad_config_default, quad_config_validate,
};
pub use controller::{
    QuadController, quad_controller_free, quad_controller_kill, quad_controller_new,
    quad_controller_reset, quad_controller_step, quad_controller_step_si, quad_version,
};
pub use status::{QuadStatus, quad_status_str};
pub use types::{
    QUAD_G_M_S2, QUAD_PWM_MAX, QuadEstimate, QuadMode, QuadOutput, QuadPositionFix, QuadReference,
    QuadSample, QuadSampleSi, QuadSetpoint, QuadSetpointSi,
};
