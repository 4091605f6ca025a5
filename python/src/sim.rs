//! The closed-loop simulator from Python: a thesis experiment or a scenario (dict or JSON) in,
//! the log as numpy columns and the summary as a dict out.

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quad_sim::sim::{
    self, ExperimentOutput, GlobalFilter, Models, Run, Scenario, SimConfig, Summary, csv_columns,
};

use crate::arrays::out1;
use crate::errors::{self, IntoPyErr};
use crate::flight::PyFlightConfig;
use crate::sensors::{PyAccelerometerConfig, PyAltimeterConfig, PyGyroConfig, PyKinectConfig};

/// Python's `json.loads(text)`.
fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A scenario from a dict (the JSON format as Python objects) or a JSON string.
fn scenario_from(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let text: String = match scenario.extract::<String>() {
        Ok(s) => s,
        Err(_) => py
            .import("json")?
            .call_method1("dumps", (scenario,))?
            .extract()?,
    };
    Scenario::from_json(&text).py()
}

/// One simulated flight: `log` (dict of numpy columns, the CSV's names and units: `t_s`, `x_m`,
/// `roll_rad`, `est_x_m`, `rotor0_rad_s`, ...; `pandas.DataFrame(run.log)` makes a table),
/// `outcome` ("completed" or {"diverged": report}), `scenario` (the dict flown).
#[pyclass(module = "quad_sim", name = "SimRun", frozen)]
pub(crate) struct PySimRun {
    pub(crate) inner: Run,
}

#[pymethods]
impl PySimRun {
    /// The recorded samples as columns: {name: float64 array (n,)}.
    #[getter]
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let names = csv_columns();
        let mut cols: Vec<Vec<f64>> =
            vec![Vec::with_capacity(self.inner.samples.len()); names.len()];
        for s in &self.inner.samples {
            for (c, v) in cols.iter_mut().zip(s.values()) {
                c.push(v);
            }
        }
        let d = PyDict::new(py);
        for (name, col) in names.iter().zip(cols) {
            let a: Bound<'py, PyArray1<f64>> = out1(py, col);
            d.set_item(name, a)?;
        }
        Ok(d)
    }

    /// The column names of `log`, in the CSV's order.
    #[staticmethod]
    fn columns() -> Vec<String> {
        csv_columns()
    }

    /// "completed", or {"diverged": {time, reason, ...}}.
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner.outcome)
            .map_err(errors::to_py::<errors::SimError>)?;
        json_loads(py, &text)
    }

    /// True when the run reached its duration.
    #[getter]
    fn completed(&self) -> bool {
        self.inner.completed()
    }

    /// Simulated time reached, s.
    #[getter]
    fn end_time_s(&self) -> f64 {
        self.inner.end_time_s
    }

    /// The scenario flown, as a dict (the JSON format `simulate` reads).
    #[getter]
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_loads(py, &self.inner.scenario.to_json())
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.scenario.name.clone()
    }

    /// Writes the samples as CSV (the log's columns, full precision).
    fn write_csv(&self, path: std::path::PathBuf) -> PyResult<()> {
        self.inner
            .write_csv_file(&path)
            .map_err(|e| errors::to_py::<errors::SimError>(format!("{}: {e}", path.display())))
    }

    /// The circle metrics: (RMS radial error %, worst radial error %) from the metrics window.
    fn circle_metrics(&self) -> PyResult<(f64, f64)> {
        sim::circle_metrics(&self.inner).map_err(errors::to_py::<errors::SimError>)
    }

    /// The run as a replay FlightLog named `name` (time, true position and attitude,
    /// reference, camera fixes, motor commands).
    fn to_flight_log(&self, name: &str) -> PyResult<crate::replay::PyFlightLog> {
        Ok(crate::replay::PyFlightLog {
            inner: self.inner.to_flight_log(name).py()?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "SimRun({:?}, {} samples, {})",
            self.inner.scenario.name,
            self.inner.samples.len(),
            if self.inner.completed() {
                "completed"
            } else {
                "diverged"
            }
        )
    }
}

/// Flies `scenario` (a dict in the JSON scenario format, or its JSON text) and returns the
/// SimRun. Models: `models="experiments"` (the thesis experiments' models, as
/// `cargo run --example thesis` flies them) or `"family_defaults"` (the crates' shipped
/// limits); any of `flight` (FlightConfig), `gyro`, `accelerometer`, `altimeter`, `kinect`
/// replaces that part. A divergence is not an error (see `outcome`); a bad scenario raises
/// SimError naming the field. The GIL is released while the simulation runs.
#[pyfunction]
#[pyo3(signature = (scenario, models = "experiments", flight = None, gyro = None, accelerometer = None, altimeter = None, kinect = None))]
#[allow(
    clippy::too_many_arguments,
    reason = "keyword arguments with defaults, as Python has them"
)]
pub(crate) fn simulate(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    models: &str,
    flight: Option<PyFlightConfig>,
    gyro: Option<PyGyroConfig>,
    accelerometer: Option<PyAccelerometerConfig>,
    altimeter: Option<PyAltimeterConfig>,
    kinect: Option<PyKinectConfig>,
) -> PyResult<PySimRun> {
    let scenario = scenario_from(py, scenario)?;
    let mut m = match models {
        "experiments" => Models::experiments(),
        "family_defaults" => Models::family_defaults(),
        other => {
            return Err(PyValueError::new_err(format!(
                "models must be \"experiments\" or \"family_defaults\", not {other:?}"
            )));
        }
    };
    if let Some(f) = flight {
        m.flight = f.inner;
    }
    if let Some(g) = gyro {
        m.gyro = g.to_rust();
    }
    if let Some(a) = accelerometer {
        m.accelerometer = a.to_rust();
    }
    if let Some(a) = altimeter {
        m.altimeter = a.to_rust();
    }
    if let Some(k) = kinect {
        m.kinect = k.to_rust();
    }
    let run = py.detach(|| sim::simulate_with(&scenario, &m)).py()?;
    Ok(PySimRun { inner: run })
}

fn summary_dict<'py>(py: Python<'py>, rows: &[sim::SummaryRow]) -> PyResult<Bound<'py, PyAny>> {
    let s = Summary {
        rows: rows.to_vec(),
    };
    json_loads(py, &s.to_json())
}

/// Runs one thesis experiment of chapter 5 with the realistic runs' `seed`, as
/// `cargo run --example thesis` does: "local_reference_following" (figure 5.12),
/// "filters_at_rest" (5.9), "filters_roll_step" (5.10, 5.11), "point_to_point" (5.14),
/// "circle" (5.16) or "family_defaults". Returns {"summary": {"rows": [...], "failures": n}
/// (the summary.json format), "runs": [SimRun, ...], "notes": [str, ...]}. Raises SimError.
#[pyfunction]
#[pyo3(signature = (name, seed = 1))]
pub(crate) fn thesis_experiment<'py>(
    py: Python<'py>,
    name: &str,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let f: fn(u64) -> Result<ExperimentOutput, sim::SimError> = match name {
        "local_reference_following" => sim::local_reference_following,
        "filters_at_rest" => sim::filters_at_rest,
        "filters_roll_step" => sim::filters_roll_step,
        "point_to_point" => sim::point_to_point,
        "circle" => sim::circle,
        "family_defaults" => sim::family_defaults_check,
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown experiment {other:?}: local_reference_following, filters_at_rest, \
                 filters_roll_step, point_to_point, circle or family_defaults"
            )));
        }
    };
    let out = py.detach(|| f(seed)).py()?;
    let d = PyDict::new(py);
    d.set_item("summary", summary_dict(py, &out.rows)?)?;
    let runs = PyList::empty(py);
    for run in out.runs {
        runs.append(Py::new(py, PySimRun { inner: run })?)?;
    }
    d.set_item("runs", runs)?;
    d.set_item("notes", out.notes)?;
    Ok(d)
}

/// A thesis scenario as a dict in the JSON scenario format, to change and fly with `simulate`:
/// "hover" (duration_s), "height_steps", "point_to_point" (global_filter), "circle"
/// (global_filter, yaw_rad, laps). `mode`: "perfect" or "realistic" (with `seed`);
/// `global_filter`: "low_pass", "complementary" or "kalman".
#[pyfunction]
#[pyo3(signature = (name, mode = "perfect", seed = 1, global_filter = "low_pass", yaw_rad = 0.0, laps = 1.0, duration_s = 10.0))]
#[allow(
    clippy::too_many_arguments,
    reason = "keyword arguments with defaults, as Python has them"
)]
pub(crate) fn thesis_scenario<'py>(
    py: Python<'py>,
    name: &str,
    mode: &str,
    seed: u64,
    global_filter: &str,
    yaw_rad: f64,
    laps: f64,
    duration_s: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let config = match mode {
        "perfect" => SimConfig::perfect(),
        "realistic" => SimConfig::realistic(seed),
        other => {
            return Err(PyValueError::new_err(format!(
                "mode must be \"perfect\" or \"realistic\", not {other:?}"
            )));
        }
    };
    let filter: GlobalFilter = serde_json::from_value(serde_json::Value::String(global_filter.into()))
        .map_err(|_| {
            PyValueError::new_err(format!(
                "global_filter must be \"low_pass\", \"complementary\" or \"kalman\", not {global_filter:?}"
            ))
        })?;
    let s = match name {
        "hover" => Scenario::hover(config, duration_s),
        "height_steps" => Scenario::height_steps(config),
        "point_to_point" => Scenario::point_to_point(config, filter),
        "circle" => Scenario::circle(config, filter, yaw_rad, laps),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown scenario {other:?}: hover, height_steps, point_to_point or circle"
            )));
        }
    };
    json_loads(py, &s.to_json())
}
