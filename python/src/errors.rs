//! Rust errors as Python exceptions: one class per family error type, all under `QuadError`
//! (a `ValueError`, since every one of them reports a value out of its range), each raised with
//! the Rust error's own message.

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;

create_exception!(
    quad_sim,
    QuadError,
    PyValueError,
    "Base class of every error the Rust crates report (a ValueError)."
);
create_exception!(
    quad_sim,
    DynamicsError,
    QuadError,
    "The plant refused its parameters, a time step or an input, or diverged (quad-dynamics)."
);
create_exception!(
    quad_sim,
    SensorError,
    QuadError,
    "A sensor model refused its configuration or an input (quad-sensors' SensorError)."
);
create_exception!(
    quad_sim,
    AllanError,
    QuadError,
    "The Allan deviation or the noise identification could not be computed (AllanError)."
);
create_exception!(
    quad_sim,
    EstimatorError,
    QuadError,
    "An estimator refused a parameter or a sample; its state is unchanged (EstimatorError)."
);
create_exception!(
    quad_sim,
    FlightError,
    QuadError,
    "The FlightController refused its configuration (quad-control's FlightError)."
);
create_exception!(
    quad_sim,
    SampleRejected,
    FlightError,
    "FlightController.step refused a sample: `args[0]` is the message, `output` the \
     FlightOutput to send to the motors anyway (the last valid command, levelled in \
     closed-loop flight, or the failsafe's)."
);
create_exception!(
    quad_sim,
    SimError,
    QuadError,
    "The simulator could not set up or run a scenario (ConfigError, SimError, ThesisError)."
);
create_exception!(
    quad_sim,
    ReplayError,
    QuadError,
    "A flight log or replay could not be built or written (LogError, ReplayError, CsvError)."
);

/// Maps an error to the Python exception class `E`, with the Rust message.
pub(crate) fn to_py<E: pyo3::PyTypeInfo>(e: impl core::fmt::Display) -> PyErr {
    PyErr::new::<E, _>(e.to_string())
}

/// As [`to_py`], with the index of the sample of an array run that failed.
pub(crate) fn at_sample<E: pyo3::PyTypeInfo>(index: usize, e: impl core::fmt::Display) -> PyErr {
    PyErr::new::<E, _>(format!("sample {index}: {e}"))
}

/// Conversions used with `?`: each family error maps to its exception.
pub(crate) trait IntoPyErr<T> {
    /// The result with the error as a Python exception.
    fn py(self) -> pyo3::PyResult<T>;
}

macro_rules! into_py_err {
    ($($rust:ty => $py:ty),* $(,)?) => {$(
        impl<T> IntoPyErr<T> for Result<T, $rust> {
            fn py(self) -> pyo3::PyResult<T> {
                self.map_err(to_py::<$py>)
            }
        }
    )*};
}

into_py_err!(
    quad_sim::dynamics::StepError => DynamicsError,
    quad_sim::sensors::SensorError => SensorError,
    quad_sim::sensors::AllanError => AllanError,
    quad_sim::estimators::EstimatorError => EstimatorError,
    quad_sim::control::FlightError => FlightError,
    quad_sim::sim::ConfigError => SimError,
    quad_sim::sim::SimError => SimError,
    quad_sim::sim::ThesisError => SimError,
    quad_sim::replay::LogError => ReplayError,
    quad_sim::replay::ReplayError => ReplayError,
    quad_sim::replay::CsvError => ReplayError,
);
