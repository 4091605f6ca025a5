#![doc = include_str!("../README.md")]
//!
//! # Features
//!
//! - `std` (default): use the standard library for floating-point math.
//! - `libm`: floating-point math from `libm`, for `no_std` targets. Build with
//!   `default-features = false, features = ["libm"]`.
#![no_std]
#![forbid(unsafe_code)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!(
    "quad-control needs its `std` feature (default) or its `libm` feature for floating-point math"
);

#[cfg(feature = "std")]
extern crate std;

mod allocation;
mod design;
mod flight;
mod geometric;
mod global;
mod local;
mod mixer;
mod pid;
mod throttle;
mod trajectory;
mod util;

pub use allocation::PhysicalAllocator;
pub use design::{LocalDesign, LoopDesign};
pub use flight::{
    AttitudeEstimator, Estimate, Faults, FlightConfig, FlightController, FlightError, FlightLoops,
    FlightMode, FlightOutput, ImuSample, LoopOutput, MAX_ACCEL_G, MAX_GYRO_RAD_S, MAX_HEIGHT_M,
    PWM_FULL_SCALE, PositionFilterKind, PositionFix, Rejected, SetPoints,
};
pub use geometric::{
    GeometricConfig, GeometricController, GeometricError, GeometricOutput, RigidBodyState,
};
pub use global::{GlobalConfig, GlobalController, GlobalError, PositionEstimate, TiltReference};
pub use local::{
    LocalConfig, LocalController, LocalError, LocalSetpoint, MIN_FLYING_COMMAND, Mixing,
};
/// The filter configurations a [`FlightConfig`] holds, re-exported so that a user of this crate
/// can build every [`AttitudeEstimator`] and [`PositionFilterKind`] without naming
/// quad-estimators.
pub use quad_estimators::{
    AngleBiasKalmanConfig, ArDroneKalmanConfig, MAX_POSITION_FIX_M, PositionComplementaryConfig,
    PositionKalmanConfig,
};
pub use throttle::{tilt_compensation_speed, tilt_compensation_thrust};
pub use trajectory::{
    Circle, FigureEight, MinimumJerkPath, Trajectory, TrajectoryError, TrajectorySample, Waypoint,
};

pub use mixer::{
    ChannelCommand, ChannelLimits, MixError, MixOutput, MotorLimits, RpmMixer, mix_rpm, unmix_rpm,
};
pub use pid::{AntiWindup, DerivativeMode, Limit, Pid, PidConfig, PidError, PidInput};
