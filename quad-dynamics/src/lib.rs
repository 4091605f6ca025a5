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
    "quad-dynamics needs its `std` feature (default) or its `libm` feature for floating-point math"
);

#[cfg(feature = "std")]
extern crate std;

mod air;
mod euler_rates;
mod kernel;
mod model;
mod motor;
mod params;
mod rotation;
mod rotor;
mod state;
mod wind;

pub use air::{
    AIR_DENSITY_SEA_LEVEL_KG_M3, AeroWrench, AirResistance, AirResistanceError,
    HOVER_LINEAR_DRAG_N_S_M, ROTOR_HEIGHT_ABOVE_CG_M,
};
pub use euler_rates::RollPitchTrig;
pub use model::{Model, StepError};
pub use motor::{GearRatio, MotorMap, MotorMapError, rad_s_from_rpm, rpm_from_rad_s};
pub use params::{
    ArDrone, GRAVITY_M_S2, HoverPoint, MASS_DRONE_1_KG, MASS_DRONE_2_KG, ParamsError,
};
pub use rotation::{EulerAngles, RotationError, elementary_rotations, wrap_angle};
pub use rotor::{Allocation, AllocationError, Motor, Spin, Wrench};
pub use state::{EarthFrameDerivative, EarthFrameState, Input, State, StateDerivative};
pub use wind::{
    CosineGust, DrydenConfig, DrydenScales, DrydenTurbulence, W20_LIGHT_M_S, W20_MODERATE_M_S,
    W20_SEVERE_M_S, Wind, WindError, WindStep, wind_axes_to_earth,
};
