//! The one error type of the crate.

use core::fmt;

/// Why an estimator rejected a call. Whenever a method returns an error, the estimator's state
/// is exactly what it was before the call.
///
/// # Example
/// ```
/// use quad_estimators::{EstimatorError, LowPass};
/// let mut lp = LowPass::new(0.5).unwrap();
/// assert_eq!(lp.update(1.0, 0.0), Err(EstimatorError::InvalidTimeStep));
/// assert_eq!(lp.update(f32::NAN, 0.01), Err(EstimatorError::NonFiniteMeasurement));
/// approx::assert_relative_eq!(lp.output(), 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EstimatorError {
    /// A measurement (accelerometer angle, height, camera position, acceleration vector) was
    /// NaN or infinite.
    NonFiniteMeasurement,
    /// An input signal (gyro rate, acceleration input) was NaN or infinite.
    NonFiniteInput,
    /// The time step was zero, negative, NaN or infinite; or `step` was called on a filter that
    /// was not built with a fixed sample period.
    InvalidTimeStep,
    /// A construction parameter was out of its documented range (named).
    InvalidParameter {
        /// The parameter's name, as spelled in the constructor or configuration.
        name: &'static str,
    },
    /// The step would have produced a non-finite state (overflow from huge but finite inputs
    /// or time step); nothing was changed.
    NonFiniteResult,
    /// A finite measurement outside the filter's documented plausible range (each filter
    /// states its range as an associated constant or in its configuration).
    MeasurementOutOfRange,
    /// A finite input signal (acceleration) outside the filter's documented plausible range.
    InputOutOfRange,
    /// The measurement carries no information (an accelerometer vector of zero length: free
    /// fall).
    DegenerateMeasurement,
}

impl fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFiniteMeasurement => f.write_str("measurement is not finite"),
            Self::NonFiniteInput => {
                f.write_str("input signal (gyro rate or acceleration) is not finite")
            }
            Self::InvalidTimeStep => f.write_str(
                "time step must be finite and > 0 s (or the filter has no fixed sample period)",
            ),
            Self::InvalidParameter { name } => write!(f, "parameter `{name}` is out of range"),
            Self::NonFiniteResult => {
                f.write_str("step would produce a non-finite state; state unchanged")
            }
            Self::MeasurementOutOfRange => {
                f.write_str("measurement is outside the filter's plausible range")
            }
            Self::InputOutOfRange => {
                f.write_str("input signal is outside the filter's plausible range")
            }
            Self::DegenerateMeasurement => {
                f.write_str("measurement carries no information (zero-length acceleration)")
            }
        }
    }
}

impl core::error::Error for EstimatorError {}

/// `Ok(())` if `dt` is a usable time step (finite, > 0).
pub(crate) fn check_dt(dt: f32) -> Result<(), EstimatorError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(EstimatorError::InvalidTimeStep)
    }
}

/// `Ok(())` if the measurement is finite.
pub(crate) fn check_meas(z: f32) -> Result<(), EstimatorError> {
    if z.is_finite() {
        Ok(())
    } else {
        Err(EstimatorError::NonFiniteMeasurement)
    }
}

/// `Ok(())` if the input signal is finite.
pub(crate) fn check_input(u: f32) -> Result<(), EstimatorError> {
    if u.is_finite() {
        Ok(())
    } else {
        Err(EstimatorError::NonFiniteInput)
    }
}

/// `Ok(())` if the parameter is finite and > 0.
// Out of line: a filter constructor checks several parameters, and an inlined copy of the
// error construction at each would grow every firmware build for no speed that matters.
#[inline(never)]
pub(crate) fn check_positive(x: f32, name: &'static str) -> Result<(), EstimatorError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(EstimatorError::InvalidParameter { name })
    }
}

/// `Ok(())` if the parameter is finite and >= 0.
// Out of line: a filter constructor checks several parameters, and an inlined copy of the
// error construction at each would grow every firmware build for no speed that matters.
#[inline(never)]
pub(crate) fn check_non_negative(x: f32, name: &'static str) -> Result<(), EstimatorError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(EstimatorError::InvalidParameter { name })
    }
}

/// `Ok(())` if every value is finite.
pub(crate) fn check_result(values: &[f32]) -> Result<(), EstimatorError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(EstimatorError::NonFiniteResult)
    }
}

/// Largest magnitude of a position fix the position filters accept, m: far beyond any camera
/// or indoor area (the thesis' Kinect sees a few metres), yet small enough that no filter
/// state driven by plausible fixes and accelerations can approach the f32 range. A fix beyond
/// it is refused ([`EstimatorError::MeasurementOutOfRange`]) and touches no state.
pub const MAX_POSITION_FIX_M: f32 = 1.0e4;

/// Largest magnitude of an acceleration input the position filters accept, m/s² (about
/// 100 g: far beyond what a quadrotor's tilt can give, whose horizontal acceleration is
/// `g tan(tilt)`). A larger one is refused ([`EstimatorError::InputOutOfRange`]).
pub const MAX_ACCELERATION_M_S2: f32 = 1.0e3;

/// `Ok(())` for a finite position fix within [`MAX_POSITION_FIX_M`].
pub(crate) fn check_position_fix(z: f32) -> Result<(), EstimatorError> {
    check_meas(z)?;
    if z.abs() <= MAX_POSITION_FIX_M {
        Ok(())
    } else {
        Err(EstimatorError::MeasurementOutOfRange)
    }
}

/// `Ok(())` for a finite acceleration within [`MAX_ACCELERATION_M_S2`].
pub(crate) fn check_acceleration(a: f32) -> Result<(), EstimatorError> {
    check_input(a)?;
    if a.abs() <= MAX_ACCELERATION_M_S2 {
        Ok(())
    } else {
        Err(EstimatorError::InputOutOfRange)
    }
}
