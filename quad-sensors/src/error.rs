//! The error of the sensor models.

use core::fmt;

/// Why a sensor model refused a configuration or an input.
///
/// A model that returns an error leaves its state (clock, random walk, generator) unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SensorError {
    /// The sample rate is not finite and positive.
    InvalidRate,
    /// A parameter (named) is non-finite, or negative where it must not be.
    InvalidParameter {
        /// The parameter's name, as spelled in the constructor or configuration.
        name: &'static str,
    },
    /// An averaging time (bias instability's tau) is not finite and positive.
    InvalidAveragingTime,
    /// The time or a true value given to `sample` is not finite.
    NonFiniteInput,
    /// Time went backwards: a sample was asked for before the previous one.
    TimeWentBackwards,
}

impl fmt::Display for SensorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidRate => f.write_str("sample rate must be finite and positive"),
            Self::InvalidParameter { name } => {
                write!(f, "sensor parameter `{name}` is non-finite or out of range")
            }
            Self::InvalidAveragingTime => f.write_str("averaging time must be finite and positive"),
            Self::NonFiniteInput => f.write_str("time and true values must be finite"),
            Self::TimeWentBackwards => {
                f.write_str("sample time is earlier than the previous sample")
            }
        }
    }
}

impl core::error::Error for SensorError {}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(value: f32, name: &'static str) -> Result<(), SensorError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SensorError::InvalidParameter { name })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(value: f32, name: &'static str) -> Result<(), SensorError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SensorError::InvalidParameter { name })
    }
}
