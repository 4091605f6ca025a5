//! The linear-regression derivative of thesis 4.5, 4.6 (quad-estimators), stepwise and over
//! arrays, for every supported window length.

use pyo3::prelude::*;
use quad_sim::estimators::{EstimatorError, RegressionDerivative, TimedRegressionDerivative};

use crate::arrays::{Dt, In1, slice};
use crate::errors::{self, IntoPyErr};
use crate::estimators_position::run_filter;

type Arr<'py> = Bound<'py, numpy::PyArray1<f64>>;

/// A regression window of any supported length, dispatched at run time (the Rust type's
/// window is a const generic).
macro_rules! windows {
    ($($n:literal => $v:ident),*) => {
        #[derive(Clone, Copy)]
        enum Uniform { $($v(RegressionDerivative<$n>)),* }
        #[derive(Clone, Copy)]
        enum Timed { $($v(TimedRegressionDerivative<$n>)),* }
        const WINDOWS: &[usize] = &[$($n),*];

        macro_rules! each {
            ($e:expr, $f:ident => $body:expr) => {
                match $e { $(Self::$v($f) => $body),* }
            };
        }

        impl Uniform {
            fn new(window: usize, period: f32) -> Result<Option<Self>, EstimatorError> {
                Ok(match window {
                    $($n => Some(Self::$v(RegressionDerivative::<$n>::new(period)?)),)*
                    _ => None,
                })
            }
            fn update(&mut self, y: f32) -> Result<Option<f32>, EstimatorError> { each!(self, f => f.update(y)) }
            fn derivative(&self) -> Option<f32> { each!(self, f => f.derivative()) }
            fn reset(&mut self) { each!(self, f => f.reset()) }
            fn reset_to(&mut self, v: f32, d: f32) -> Result<(), EstimatorError> { each!(self, f => f.reset_to(v, d)) }
            /// The array run, dispatched on the window once, not per sample.
            fn run<'py>(&mut self, py: Python<'py>, y: &[f64]) -> PyResult<Arr<'py>> {
                each!(self, f => run_uniform(py, f, y))
            }
        }

        impl Timed {
            fn new(window: usize) -> Option<Self> {
                match window {
                    $($n => Some(Self::$v(TimedRegressionDerivative::<$n>::new())),)*
                    _ => None,
                }
            }
            fn update(&mut self, y: f32, dt: f32) -> Result<Option<f32>, EstimatorError> { each!(self, f => f.update(y, dt)) }
            fn derivative(&self) -> Option<f32> { each!(self, f => f.derivative()) }
            fn reset(&mut self) { each!(self, f => f.reset()) }
            fn reset_to(&mut self, v: f32, d: f32, t: f32) -> Result<(), EstimatorError> { each!(self, f => f.reset_to(v, d, t)) }
            /// The array run, dispatched on the window once, not per sample.
            fn run<'py>(&mut self, py: Python<'py>, y: &[f64], dt: &Dt) -> PyResult<Arr<'py>> {
                each!(self, f => run_timed(py, f, y, dt))
            }
        }
    };
}

windows!(2 => W2, 3 => W3, 4 => W4, 5 => W5, 6 => W6, 7 => W7, 8 => W8, 10 => W10, 16 => W16);

fn run_uniform<'py, const N: usize>(
    py: Python<'py>,
    f: &mut RegressionDerivative<N>,
    y: &[f64],
) -> PyResult<Arr<'py>> {
    let (d, _) = run_filter(py, (y, "y"), None, &Dt::Step, false, |z, _, _| {
        let z = z.ok_or(EstimatorError::NonFiniteMeasurement)?;
        Ok([f.update(z)?.unwrap_or(f32::NAN), 0.0])
    })?;
    Ok(d)
}

fn run_timed<'py, const N: usize>(
    py: Python<'py>,
    f: &mut TimedRegressionDerivative<N>,
    y: &[f64],
    dt: &Dt,
) -> PyResult<Arr<'py>> {
    let (d, _) = run_filter(py, (y, "y"), None, dt, false, |z, _, dt| {
        let z = z.ok_or(EstimatorError::NonFiniteMeasurement)?;
        let dt = dt.ok_or(EstimatorError::InvalidTimeStep)?;
        Ok([f.update(z, dt)?.unwrap_or(f32::NAN), 0.0])
    })?;
    Ok(d)
}

fn bad_window(window: usize) -> PyErr {
    errors::to_py::<errors::EstimatorError>(format!("window {window} is not one of {WINDOWS:?}"))
}

/// The linear-regression derivative of thesis 4.5, 4.6 over the last `window` samples taken
/// `sample_period_s` (s) apart (the driver: 3 sonar heights at 25 Hz): the least-squares slope,
/// per second. Windows: 2-8, 10, 16.
#[pyclass(module = "quad_sim", name = "RegressionDerivative")]
pub(crate) struct PyRegression {
    inner: Uniform,
}

#[pymethods]
impl PyRegression {
    #[new]
    #[pyo3(signature = (sample_period_s, window = 3))]
    fn new(sample_period_s: f32, window: usize) -> PyResult<Self> {
        let inner = Uniform::new(window, sample_period_s)
            .py()?
            .ok_or_else(|| bad_window(window))?;
        Ok(Self { inner })
    }

    /// One sample; the derivative (per s), or None before two samples.
    fn update(&mut self, y: f32) -> PyResult<Option<f32>> {
        self.inner.update(y).py()
    }

    /// The derivative now (per s), or None before two samples.
    #[getter]
    fn derivative(&self) -> Option<f32> {
        self.inner.derivative()
    }

    /// Empties the window.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Fills the window on the line of newest value `value` and slope `derivative_per_s`.
    fn reset_to(&mut self, value: f32, derivative_per_s: f32) -> PyResult<()> {
        self.inner.reset_to(value, derivative_per_s).py()
    }

    /// The derivative over samples (n,): (n,) per s, NaN before two samples.
    fn run<'py>(&mut self, py: Python<'py>, y: In1<'py>) -> PyResult<Arr<'py>> {
        self.inner.run(py, &slice(&y))
    }
}

/// The linear-regression derivative of thesis 4.6 with a dt per sample (jittery sampling):
/// the least-squares slope over the last `window` samples against their times, per second.
#[pyclass(module = "quad_sim", name = "TimedRegressionDerivative")]
pub(crate) struct PyTimedRegression {
    inner: Timed,
}

#[pymethods]
impl PyTimedRegression {
    #[new]
    #[pyo3(signature = (window = 3))]
    fn new(window: usize) -> PyResult<Self> {
        let inner = Timed::new(window).ok_or_else(|| bad_window(window))?;
        Ok(Self { inner })
    }

    /// One sample, `dt_s` (s) after the previous; the derivative (per s) or None.
    fn update(&mut self, y: f32, dt_s: f32) -> PyResult<Option<f32>> {
        self.inner.update(y, dt_s).py()
    }

    /// The derivative now (per s), or None before two samples.
    #[getter]
    fn derivative(&self) -> Option<f32> {
        self.inner.derivative()
    }

    /// Empties the window.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Fills the window with samples `sample_period_s` (s) apart on the line of newest value
    /// `value` and slope `derivative_per_s`.
    fn reset_to(
        &mut self,
        value: f32,
        derivative_per_s: f32,
        sample_period_s: f32,
    ) -> PyResult<()> {
        self.inner
            .reset_to(value, derivative_per_s, sample_period_s)
            .py()
    }

    /// The derivative over samples (n,) with dt_s a number or an array (n,) in s: (n,) per s,
    /// NaN before two samples.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        y: In1<'py>,
        dt_s: &Bound<'py, PyAny>,
    ) -> PyResult<Arr<'py>> {
        let dt = Dt::from_arg(Some(dt_s))?;
        self.inner.run(py, &slice(&y), &dt)
    }
}
