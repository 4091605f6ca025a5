#![doc = include_str!("../README.md")]
//!
//! # Features
//!
//! - `std` (default): use the standard library for floating-point math; implies `alloc`.
//! - `alloc`: the allocating conveniences of the identification tools
//!   ([`AllanDeviation::compute_alloc`]). Everything else, models and identification alike,
//!   is heap-free: the Allan deviation takes a caller-provided scratch buffer and returns a
//!   fixed-capacity result.
//! - `libm`: floating-point math from `libm`, for `no_std` targets. Build with
//!   `default-features = false, features = ["libm"]`.
#![no_std]
#![forbid(unsafe_code)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!(
    "quad-sensors needs its `std` feature (default) or its `libm` feature for floating-point math"
);

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

mod accelerometer;
mod allan;
mod altimeter;
mod clock;
mod error;
mod fit;
mod gyro;
mod kinect;
mod noise_id;
mod rng;

pub use accelerometer::{
    Accelerometer, AccelerometerConfig, AccelerometerReading, ONE_G_M_S2, specific_force_body,
};
pub use allan::{AllanDeviation, AllanError, AllanPoint, MAX_ALLAN_POINTS, TauGrid};
pub use altimeter::{Altimeter, AltimeterConfig, AltimeterReading};
pub use clock::{Reading, SampleClock};
pub use error::SensorError;
pub use fit::{
    DragFit, FitError, LineFit, MotorSpeedFit, NoiseStats, ScaleOffsetFit, ThrustFit,
    fit_drag_coefficient, fit_line, fit_motor_speed, fit_scale_offset, fit_thrust_coefficient,
    noise_stats, pooled_std_dev,
};
pub use gyro::{BiasWalk, Gyro, GyroAxis, GyroAxisPerSample, GyroConfig};
pub use kinect::{Kinect, KinectAxis, KinectConfig};
pub use noise_id::{
    FLICKER_FLOOR_FACTOR, GyroNoise, NoiseEstimate, NoiseTerm, identify_gyro_noise,
};
pub use rng::NoiseRng;
