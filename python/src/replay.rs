//! The flight replay writer (chapter 6): flight logs from numpy columns or from a SimRun, their
//! CSV, the self-contained HTML player and the GIF animation.

use std::path::PathBuf;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::replay::{self, FlightLog, FlightSample, GifOptions, ReplayOptions};

use crate::arrays::{In1, In2, out1, out2, rows, same_len, slice};
use crate::errors::IntoPyErr;

/// A named flight for the replay: times (s, strictly increasing), earth positions [x, y, z]
/// (m, z up), ZYX attitudes [roll, pitch, yaw] (rad); optionally the reference position (m),
/// camera fixes (m; a row of NaN: no fix at that sample) and motor commands (fractions 0..1,
/// motors front-left, front-right, rear-right, rear-left). Raises ReplayError naming the bad
/// sample.
#[pyclass(module = "quad_sim", name = "FlightLog", frozen)]
pub(crate) struct PyFlightLog {
    pub(crate) inner: FlightLog,
}

fn optional<const K: usize>(
    a: Option<In2<'_>>,
    name: &str,
    n: usize,
) -> PyResult<Option<Vec<[f64; K]>>> {
    a.map(|a| {
        let r = rows::<K>(&a, name)?;
        same_len(&[("time_s", n), (name, r.len())])?;
        Ok(r.into_owned())
    })
    .transpose()
}

fn some_if_finite<const K: usize>(v: Option<&Vec<[f64; K]>>, k: usize) -> Option<[f64; K]> {
    v.map(|v| v[k]).filter(|r| !r.iter().any(|x| x.is_nan()))
}

#[pymethods]
impl PyFlightLog {
    #[new]
    #[pyo3(signature = (name, time_s, position_m, attitude_rad, reference_m = None, camera_fix_m = None, motor_commands = None))]
    fn new(
        name: &str,
        time_s: In1<'_>,
        position_m: In2<'_>,
        attitude_rad: In2<'_>,
        reference_m: Option<In2<'_>>,
        camera_fix_m: Option<In2<'_>>,
        motor_commands: Option<In2<'_>>,
    ) -> PyResult<Self> {
        let t = slice(&time_s);
        let p = rows::<3>(&position_m, "position_m")?;
        let a = rows::<3>(&attitude_rad, "attitude_rad")?;
        let n = same_len(&[
            ("time_s", t.len()),
            ("position_m", p.len()),
            ("attitude_rad", a.len()),
        ])?;
        let r = optional::<3>(reference_m, "reference_m", n)?;
        let c = optional::<3>(camera_fix_m, "camera_fix_m", n)?;
        let m = optional::<4>(motor_commands, "motor_commands", n)?;
        let mut log = FlightLog::new(name);
        for k in 0..n {
            let mut s = FlightSample::new(t[k], p[k], a[k]);
            s.reference_m = r.as_ref().map(|r| r[k]);
            s.camera_fix_m = some_if_finite(c.as_ref(), k);
            s.motor_commands = m.as_ref().map(|m| m[k]);
            log.push(s)
                .map_err(|e| crate::errors::at_sample::<crate::errors::ReplayError>(k, e))?;
        }
        Ok(Self { inner: log })
    }

    /// The flight's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Duration, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }

    fn __len__(&self) -> usize {
        self.inner.samples.len()
    }

    /// The columns: time_s (n,), position_m (n, 3), attitude_rad (n, 3), and reference_m
    /// (n, 3), camera_fix_m (n, 3), motor_commands (n, 4) with NaN where a sample has none.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner.samples;
        let d = PyDict::new(py);
        d.set_item("time_s", out1(py, s.iter().map(|s| s.time_s).collect()))?;
        let col3 = |f: &dyn Fn(&FlightSample) -> [f64; 3]| -> Bound<'py, PyArray2<f64>> {
            out2(py, s.iter().map(f).collect())
        };
        d.set_item("position_m", col3(&|s| s.position_m))?;
        d.set_item("attitude_rad", col3(&|s| s.attitude_rad))?;
        d.set_item(
            "reference_m",
            col3(&|s| s.reference_m.unwrap_or([f64::NAN; 3])),
        )?;
        d.set_item(
            "camera_fix_m",
            col3(&|s| s.camera_fix_m.unwrap_or([f64::NAN; 3])),
        )?;
        let m: Vec<[f64; 4]> = s
            .iter()
            .map(|s| s.motor_commands.unwrap_or([f64::NAN; 4]))
            .collect();
        d.set_item("motor_commands", out2(py, m))?;
        Ok(d)
    }

    /// Writes the log as the replay's CSV.
    fn write_csv(&self, path: PathBuf) -> PyResult<()> {
        replay::write_csv_file(&self.inner, path).py()
    }

    /// Reads a replay CSV (the flight named after the file).
    #[staticmethod]
    fn read_csv(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: replay::read_csv_file(path).py()?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "FlightLog({:?}, {} samples, {} s)",
            self.inner.name,
            self.inner.samples.len(),
            self.inner.duration_s()
        )
    }
}

fn options(title: &str, arm_length_m: f64, rotor_radius_m: f64) -> ReplayOptions {
    ReplayOptions {
        title: title.to_owned(),
        arm_length_m,
        rotor_radius_m,
        ..ReplayOptions::default()
    }
}

/// Writes the self-contained HTML 3D player of up to 6 flights (list of FlightLog) overlaid.
/// `arm_length_m` and `rotor_radius_m` (m) size the drawn drone. Raises ReplayError.
#[pyfunction]
#[pyo3(signature = (path, flights, title = "quad flight replay", arm_length_m = 0.18, rotor_radius_m = 0.08))]
pub(crate) fn write_replay_html(
    path: PathBuf,
    flights: Vec<PyRef<'_, PyFlightLog>>,
    title: &str,
    arm_length_m: f64,
    rotor_radius_m: f64,
) -> PyResult<()> {
    let logs: Vec<&FlightLog> = flights.iter().map(|f| &f.inner).collect();
    replay::write_html(path, &logs, &options(title, arm_length_m, rotor_radius_m)).py()
}

/// Writes a GIF animation of the flights (the first drawn as the drone): `width_px`,
/// `height_px` (16..=2048), `frames_per_second` (1..=50), `playback_speed` (flight seconds per
/// animation second), `max_frames` (>= 2). Returns the number of frames. Raises ReplayError.
#[pyfunction]
#[pyo3(signature = (path, flights, title = "quad flight replay", width_px = 480, height_px = 360, frames_per_second = 20.0, playback_speed = 1.0, max_frames = 600))]
#[allow(
    clippy::too_many_arguments,
    reason = "keyword arguments with defaults, as Python has them"
)]
pub(crate) fn write_replay_gif(
    path: PathBuf,
    flights: Vec<PyRef<'_, PyFlightLog>>,
    title: &str,
    width_px: u16,
    height_px: u16,
    frames_per_second: f64,
    playback_speed: f64,
    max_frames: usize,
) -> PyResult<usize> {
    let logs: Vec<&FlightLog> = flights.iter().map(|f| &f.inner).collect();
    let gif = GifOptions {
        width_px,
        height_px,
        frames_per_second,
        playback_speed,
        max_frames,
    };
    replay::write_gif(path, &logs, &options(title, 0.18, 0.08), &gif).py()
}
