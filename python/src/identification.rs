//! Identification: the overlapping Allan deviation of a numpy array and the gyro noise terms
//! read from it (quad-sensors' `AllanDeviation`, `identify_gyro_noise`).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::sensors::{
    AllanDeviation, AllanPoint, NoiseEstimate, TauGrid, identify_gyro_noise as identify,
};

use crate::arrays::{In1, out1, slice};
use crate::errors::IntoPyErr;

/// The overlapping Allan deviation of `samples` (any unit u, e.g. rad/s) taken at
/// `sample_rate_hz` (Hz), IEEE Std 952:
/// `sigma^2(tau) = sum (x[j+2m] - 2 x[j+m] + x[j])^2 / (2 tau^2 (N - 2m + 1))` with the phase
/// `x` the cumulative sum of the samples times dt, for each averaging factor m, tau = m / rate.
///
/// `grid`: `"octave"` (m = 1, 2, 4, ... up to N/2), `"decade"` (`points_per_decade`, 1..=20,
/// log-spaced factors per decade) or a strictly increasing sequence of factors m >= 1, at most
/// N/2. At most 128 points. Raises AllanError (fewer than 2 samples, a NaN or infinite sample,
/// a bad rate or grid).
///
/// The arrays `tau_s` (s), `averaging_factor`, `deviation` (u) and `clusters` (N - 2m + 1)
/// hold the curve in increasing tau; `to_dict()` gives them as columns (pandas-friendly).
#[pyclass(module = "quad_sim", name = "AllanDeviation", frozen)]
pub(crate) struct PyAllanDeviation {
    inner: AllanDeviation,
}

fn grid_factors(grid: Option<&Bound<'_, PyAny>>) -> PyResult<Result<String, Vec<usize>>> {
    match grid {
        None => Ok(Ok("octave".into())),
        Some(g) => match g.extract::<String>() {
            Ok(s) => Ok(Ok(s)),
            Err(_) => g.extract::<Vec<usize>>().map(Err).map_err(|_| {
                PyValueError::new_err("grid must be \"octave\", \"decade\" or a list of factors")
            }),
        },
    }
}

fn point_dict<'py>(py: Python<'py>, p: &AllanPoint) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("tau_s", p.tau_s)?;
    d.set_item("averaging_factor", p.averaging_factor)?;
    d.set_item("deviation", p.deviation)?;
    d.set_item("clusters", p.clusters)?;
    Ok(d)
}

#[pymethods]
impl PyAllanDeviation {
    #[new]
    #[pyo3(signature = (samples, sample_rate_hz, grid = None, points_per_decade = 10))]
    fn new(
        samples: In1<'_>,
        sample_rate_hz: f64,
        grid: Option<&Bound<'_, PyAny>>,
        points_per_decade: u32,
    ) -> PyResult<Self> {
        let y = slice(&samples);
        let factors = grid_factors(grid)?;
        let grid = match &factors {
            Ok(name) if name == "octave" => TauGrid::Octave,
            Ok(name) if name == "decade" => TauGrid::Decade { points_per_decade },
            Ok(name) => {
                return Err(PyValueError::new_err(format!(
                    "unknown grid {name:?}: \"octave\", \"decade\" or a list of factors"
                )));
            }
            Err(m) => TauGrid::Custom(m),
        };
        let mut scratch = vec![0.0; y.len() + 1];
        let inner = AllanDeviation::compute(&y, sample_rate_hz, grid, &mut scratch).py()?;
        Ok(Self { inner })
    }

    /// Averaging times tau (s).
    #[getter]
    fn tau_s<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        out1(py, self.inner.points().iter().map(|p| p.tau_s).collect())
    }

    /// Averaging factors m (samples per cluster).
    #[getter]
    fn averaging_factor<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<u64>> {
        use numpy::IntoPyArray;
        let v: Vec<u64> = self
            .inner
            .points()
            .iter()
            .map(|p| p.averaging_factor as u64)
            .collect();
        v.into_pyarray(py)
    }

    /// Allan deviations sigma(tau), in the unit of the samples.
    #[getter]
    fn deviation<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        out1(
            py,
            self.inner.points().iter().map(|p| p.deviation).collect(),
        )
    }

    /// Overlapping clusters behind each point, N - 2m + 1.
    #[getter]
    fn clusters<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<u64>> {
        use numpy::IntoPyArray;
        let v: Vec<u64> = self
            .inner
            .points()
            .iter()
            .map(|p| p.clusters as u64)
            .collect();
        v.into_pyarray(py)
    }

    /// The sample rate the curve was computed for (Hz).
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.inner.sample_rate_hz()
    }

    /// The number of samples behind the curve.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples()
    }

    /// The point of smallest deviation (the thesis' "BS at tau"), as a dict
    /// `{tau_s, averaging_factor, deviation, clusters}`.
    #[getter]
    fn minimum<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        point_dict(py, &self.inner.minimum())
    }

    /// The curve as columns `{tau_s, averaging_factor, deviation, clusters}` (numpy arrays).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("tau_s", self.tau_s(py))?;
        d.set_item("averaging_factor", self.averaging_factor(py))?;
        d.set_item("deviation", self.deviation(py))?;
        d.set_item("clusters", self.clusters(py))?;
        Ok(d)
    }

    /// The gyro noise terms of this curve; see `identify_gyro_noise`.
    fn identify_gyro_noise<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        identify_gyro_noise(py, self)
    }

    fn __len__(&self) -> usize {
        self.inner.points().len()
    }

    fn __repr__(&self) -> String {
        format!(
            "AllanDeviation({} points, {} samples at {} Hz)",
            self.inner.points().len(),
            self.inner.samples(),
            self.inner.sample_rate_hz()
        )
    }
}

/// The noise terms of one gyro axis from its Allan deviation curve, fitted jointly:
/// `sigma^2(tau) = N^2/tau + (0.664 B)^2 + K^2 tau/3 + R^2 tau^2/2`.
///
/// Returns a dict: `angle_random_walk` N (u sqrt(s), rad/sqrt(s) for rad/s samples),
/// `bias_instability` B (u), `rate_random_walk` K (u/sqrt(s)), `rate_ramp` R (u/s), each a
/// dict `{value, tau_min_s, tau_max_s}` (the tau range where the term dominates) or None when
/// the curve does not show it; `minimum`, the lowest point of the curve. Raises AllanError.
#[pyfunction]
pub(crate) fn identify_gyro_noise<'py>(
    py: Python<'py>,
    curve: &PyAllanDeviation,
) -> PyResult<Bound<'py, PyDict>> {
    let noise = identify(&curve.inner).py()?;
    let d = PyDict::new(py);
    let term = |e: NoiseEstimate| -> PyResult<Option<Bound<'py, PyDict>>> {
        e.term()
            .map(|t| {
                let td = PyDict::new(py);
                td.set_item("value", t.value)?;
                td.set_item("tau_min_s", t.tau_min_s)?;
                td.set_item("tau_max_s", t.tau_max_s)?;
                Ok(td)
            })
            .transpose()
    };
    d.set_item("angle_random_walk", term(noise.angle_random_walk)?)?;
    d.set_item("bias_instability", term(noise.bias_instability)?)?;
    d.set_item("rate_random_walk", term(noise.rate_random_walk)?)?;
    d.set_item("rate_ramp", term(noise.rate_ramp)?)?;
    d.set_item("minimum", point_dict(py, &noise.minimum)?)?;
    Ok(d)
}
