#![doc = include_str!("../README.md")]
//!
//! # Features
//!
//! - `std` (default): use the standard library for floating-point math.
//! - `libm`: floating-point math from `libm`, for `no_std` targets. Build with
//!   `default-features = false, features = ["libm"]`.
#![no_std]
#![forbid(unsafe_code)]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!("quad-control needs its `std` feature (default) or its `libm` feature for floating-point math");

#[cfg(feature = "std")]
extern crate std;
