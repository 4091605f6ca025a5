//! The sensor models of quad-sensors, stepwise (`sample`) and over arrays (`run`), with their
//! configurations as objects holding the thesis' identified values.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use quad_sim::dynamics::EulerAngles;
use quad_sim::sensors::{
    Accelerometer, AccelerometerConfig, Altimeter, AltimeterConfig, BiasWalk, Gyro, GyroAxis,
    GyroConfig, Kinect, KinectAxis, KinectConfig, Reading, SensorError,
};

use crate::arrays::{In1, In2, f32s, f64s, out2, rows, same_len, slice};
use crate::errors::{self, IntoPyErr};

/// Runs a sensor over times and true values: the readings (NaN where none: not due, or out of
/// range) and whether each sample was due.
fn run_sensor<const I: usize, const O: usize>(
    t_s: &[f64],
    truth: &[[f64; I]],
    mut sample: impl FnMut(f64, [f32; I]) -> Result<Reading<[f32; O]>, SensorError>,
) -> PyResult<(Vec<[f64; O]>, Vec<bool>)> {
    same_len(&[("t_s", t_s.len()), ("true values", truth.len())])?;
    let mut values = Vec::with_capacity(t_s.len());
    let mut due = Vec::with_capacity(t_s.len());
    for (k, (&t, x)) in t_s.iter().zip(truth).enumerate() {
        let r = sample(t, f32s(*x)).map_err(|e| errors::at_sample::<errors::SensorError>(k, e))?;
        due.push(r.was_due());
        values.push(r.value().map_or([f64::NAN; O], f64s));
    }
    Ok((values, due))
}

/// One reading for Python: None when not due, NaN values when out of range.
fn reading<const O: usize>(r: Reading<[f32; O]>) -> Option<[f64; O]> {
    match r {
        Reading::NotDue => None,
        Reading::OutOfRange => Some([f64::NAN; O]),
        Reading::Value(v) => Some(f64s(v)),
    }
}

type Run2<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>);
type Run1<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<bool>>);

fn run_out<'py, const O: usize>(py: Python<'py>, r: (Vec<[f64; O]>, Vec<bool>)) -> Run2<'py> {
    (out2(py, r.0), numpy::IntoPyArray::into_pyarray(r.1, py))
}

/// The rate gyro of thesis equation 3.5, per axis (roll, pitch, yaw = body x, y, z):
/// `g = w + b_c + d t + b_w + n`. Lists of three, one value per axis; assign whole lists.
///
/// The walking bias b_w: with `bias_averaging_time_s[i] > 0` the thesis' form (bias
/// instability BS `bias_instability_rad_s[i]` at that tau, equations 3.6, 3.12); otherwise a
/// rate random walk K `rate_random_walk_rad_s_sqrt_s[i]` (0: none).
#[pyclass(
    module = "quad_sim",
    name = "GyroConfig",
    get_all,
    set_all,
    from_py_object
)]
#[derive(Clone)]
pub(crate) struct PyGyroConfig {
    /// Sample rate, Hz (> 0).
    rate_hz: f32,
    /// Constant bias b_c per axis, rad/s.
    constant_bias_rad_s: [f32; 3],
    /// Linear bias drift d per axis, rad/s per s.
    bias_drift_rad_s2: [f32; 3],
    /// Angle random walk N per axis, rad/sqrt(s) (>= 0).
    angle_random_walk_rad_sqrt_s: [f32; 3],
    /// Rate random walk K per axis, rad/s/sqrt(s) (>= 0), used where bias_averaging_time_s is 0.
    rate_random_walk_rad_s_sqrt_s: [f32; 3],
    /// Bias instability BS per axis, rad/s (>= 0), used where bias_averaging_time_s > 0.
    bias_instability_rad_s: [f32; 3],
    /// Averaging time tau of BS per axis, s (0: use the rate random walk instead).
    bias_averaging_time_s: [f32; 3],
}

impl From<GyroConfig> for PyGyroConfig {
    fn from(c: GyroConfig) -> Self {
        let a = c.axes;
        let walk = |i: usize| match a[i].bias_walk {
            BiasWalk::RateRandomWalk { rad_s_per_sqrt_s } => (rad_s_per_sqrt_s, 0.0, 0.0),
            BiasWalk::BiasInstability {
                bias_instability_rad_s,
                averaging_time_s,
            } => (0.0, bias_instability_rad_s, averaging_time_s),
            _ => (0.0, 0.0, 0.0),
        };
        Self {
            rate_hz: c.rate_hz,
            constant_bias_rad_s: a.map(|x| x.constant_bias_rad_s),
            bias_drift_rad_s2: a.map(|x| x.bias_drift_rad_s2),
            angle_random_walk_rad_sqrt_s: a.map(|x| x.angle_random_walk_rad_sqrt_s),
            rate_random_walk_rad_s_sqrt_s: [0, 1, 2].map(|i| walk(i).0),
            bias_instability_rad_s: [0, 1, 2].map(|i| walk(i).1),
            bias_averaging_time_s: [0, 1, 2].map(|i| walk(i).2),
        }
    }
}

impl PyGyroConfig {
    pub(crate) fn to_rust(&self) -> GyroConfig {
        let axis = |i: usize| GyroAxis {
            constant_bias_rad_s: self.constant_bias_rad_s[i],
            bias_drift_rad_s2: self.bias_drift_rad_s2[i],
            angle_random_walk_rad_sqrt_s: self.angle_random_walk_rad_sqrt_s[i],
            bias_walk: if self.bias_averaging_time_s[i] > 0.0 {
                BiasWalk::BiasInstability {
                    bias_instability_rad_s: self.bias_instability_rad_s[i],
                    averaging_time_s: self.bias_averaging_time_s[i],
                }
            } else if self.rate_random_walk_rad_s_sqrt_s[i] != 0.0 {
                BiasWalk::RateRandomWalk {
                    rad_s_per_sqrt_s: self.rate_random_walk_rad_s_sqrt_s[i],
                }
            } else {
                BiasWalk::None
            },
        };
        GyroConfig {
            rate_hz: self.rate_hz,
            axes: [axis(0), axis(1), axis(2)],
        }
    }
}

#[pymethods]
impl PyGyroConfig {
    /// The AR.Drone gyros of thesis Table 3.3 at 200 Hz (the default).
    #[new]
    fn new() -> Self {
        GyroConfig::thesis().into()
    }

    /// The AR.Drone gyros of thesis Table 3.3 at 200 Hz.
    #[staticmethod]
    fn thesis() -> Self {
        GyroConfig::thesis().into()
    }

    /// Raises SensorError naming the first field out of range.
    fn validate(&self) -> PyResult<()> {
        self.to_rust().validate().py()
    }
}

/// The accelerometer: specific force in the body frame, in G, with bias, white noise, range
/// and quantisation.
#[pyclass(
    module = "quad_sim",
    name = "AccelerometerConfig",
    get_all,
    set_all,
    from_py_object
)]
#[derive(Clone)]
pub(crate) struct PyAccelerometerConfig {
    /// Sample rate, Hz (> 0).
    rate_hz: f32,
    /// Bias per axis (x, y, z), G.
    bias_g: [f32; 3],
    /// White-noise standard deviation per axis, G (>= 0).
    noise_std_g: [f32; 3],
    /// Saturation +-range, G (None: none).
    range_g: Option<f32>,
    /// Quantisation step, G (None: none).
    lsb_g: Option<f32>,
}

impl PyAccelerometerConfig {
    pub(crate) fn to_rust(&self) -> AccelerometerConfig {
        AccelerometerConfig {
            rate_hz: self.rate_hz,
            bias_g: self.bias_g,
            noise_std_g: self.noise_std_g,
            range_g: self.range_g,
            lsb_g: self.lsb_g,
        }
    }
}

#[pymethods]
impl PyAccelerometerConfig {
    /// The AR.Drone's 10-bit +-2 G part at 200 Hz, 0.004 G noise (the default).
    #[new]
    fn new() -> Self {
        Self::ardrone()
    }

    /// The AR.Drone's 10-bit +-2 G part at 200 Hz, 0.004 G noise.
    #[staticmethod]
    fn ardrone() -> Self {
        let c = AccelerometerConfig::ardrone();
        Self {
            rate_hz: c.rate_hz,
            bias_g: c.bias_g,
            noise_std_g: c.noise_std_g,
            range_g: c.range_g,
            lsb_g: c.lsb_g,
        }
    }

    /// Raises SensorError naming the first field out of range.
    fn validate(&self) -> PyResult<()> {
        self.to_rust().validate().py()
    }
}

/// The ultrasonic altimeter of thesis equation 3.13: `a = floor_output_m + n(floor_noise)`
/// below `threshold_m`, `a = scale h + offset_m + n(noise_std_m)` above, no echo beyond
/// `max_range_m`.
#[pyclass(
    module = "quad_sim",
    name = "AltimeterConfig",
    get_all,
    set_all,
    from_py_object
)]
#[derive(Clone)]
pub(crate) struct PyAltimeterConfig {
    /// Sample rate, Hz (> 0).
    rate_hz: f32,
    /// Height below which the output is the floor value, m.
    threshold_m: f32,
    /// Output below the threshold, m.
    floor_output_m: f32,
    /// Noise standard deviation below the threshold, m.
    floor_noise_std_m: f32,
    /// Scale above the threshold (dimensionless).
    scale: f32,
    /// Offset above the threshold, m.
    offset_m: f32,
    /// Noise standard deviation above the threshold, m.
    noise_std_m: f32,
    /// Largest height with an echo, m.
    max_range_m: f32,
}

impl PyAltimeterConfig {
    pub(crate) fn to_rust(&self) -> AltimeterConfig {
        AltimeterConfig {
            rate_hz: self.rate_hz,
            threshold_m: self.threshold_m,
            floor_output_m: self.floor_output_m,
            floor_noise_std_m: self.floor_noise_std_m,
            scale: self.scale,
            offset_m: self.offset_m,
            noise_std_m: self.noise_std_m,
            max_range_m: self.max_range_m,
        }
    }
}

#[pymethods]
impl PyAltimeterConfig {
    /// Equation 3.13 as printed, 25 Hz, 6 m range (the default).
    #[new]
    fn new() -> Self {
        Self::thesis()
    }

    /// Equation 3.13 as printed, 25 Hz, 6 m range.
    #[staticmethod]
    fn thesis() -> Self {
        let c = AltimeterConfig::thesis();
        Self {
            rate_hz: c.rate_hz,
            threshold_m: c.threshold_m,
            floor_output_m: c.floor_output_m,
            floor_noise_std_m: c.floor_noise_std_m,
            scale: c.scale,
            offset_m: c.offset_m,
            noise_std_m: c.noise_std_m,
            max_range_m: c.max_range_m,
        }
    }

    /// Raises SensorError naming the first field out of range.
    fn validate(&self) -> PyResult<()> {
        self.to_rust().validate().py()
    }
}

/// The Kinect position camera of thesis equation 3.10, per earth axis [x, y]:
/// `reading = scale p + offset_m + n(noise_std_m)` for `min_m < p < max_m`, no fix outside.
#[pyclass(
    module = "quad_sim",
    name = "KinectConfig",
    get_all,
    set_all,
    from_py_object
)]
#[derive(Clone)]
pub(crate) struct PyKinectConfig {
    /// Fix rate, Hz (> 0).
    rate_hz: f32,
    /// Scale per axis [x, y] (dimensionless).
    scale: [f32; 2],
    /// Offset per axis, m.
    offset_m: [f32; 2],
    /// Noise standard deviation per axis, m.
    noise_std_m: [f32; 2],
    /// Lower end of the valid area per axis, m.
    min_m: [f32; 2],
    /// Upper end of the valid area per axis, m.
    max_m: [f32; 2],
}

impl From<KinectConfig> for PyKinectConfig {
    fn from(c: KinectConfig) -> Self {
        let a = [c.x, c.y];
        Self {
            rate_hz: c.rate_hz,
            scale: a.map(|x| x.scale),
            offset_m: a.map(|x| x.offset_m),
            noise_std_m: a.map(|x| x.noise_std_m),
            min_m: a.map(|x| x.min_m),
            max_m: a.map(|x| x.max_m),
        }
    }
}

impl PyKinectConfig {
    pub(crate) fn to_rust(&self) -> KinectConfig {
        let axis = |i: usize| KinectAxis {
            scale: self.scale[i],
            offset_m: self.offset_m[i],
            noise_std_m: self.noise_std_m[i],
            min_m: self.min_m[i],
            max_m: self.max_m[i],
        };
        KinectConfig {
            rate_hz: self.rate_hz,
            x: axis(0),
            y: axis(1),
        }
    }
}

#[pymethods]
impl PyKinectConfig {
    /// Table 3.2 as measured (the default; what the simulator flies).
    #[new]
    fn new() -> Self {
        KinectConfig::measured().into()
    }

    /// Table 3.2 as measured (y noise 0.026 m by the thesis' own method).
    #[staticmethod]
    fn measured() -> Self {
        KinectConfig::measured().into()
    }

    /// Equation 3.10 as printed (y noise 0.007 m).
    #[staticmethod]
    fn thesis() -> Self {
        KinectConfig::thesis().into()
    }

    /// Raises SensorError naming the first field out of range.
    fn validate(&self) -> PyResult<()> {
        self.to_rust().validate().py()
    }
}

/// A seeded rate gyro (see GyroConfig). `sample(t_s, true_rate_rad_s)` returns the reading
/// (p, q, r) in rad/s, or None when no sample is due at `t_s` (s); `run(t_s, true_rate_rad_s)`
/// does it over arrays (n,) and (n, 3): (readings (n, 3) with NaN where none, due (n,)).
/// Time must not go backwards (SensorError, state unchanged).
#[pyclass(module = "quad_sim", name = "Gyro")]
pub(crate) struct PyGyro {
    inner: Gyro,
}

#[pymethods]
impl PyGyro {
    #[new]
    #[pyo3(signature = (config = None, seed = 0))]
    fn new(config: Option<PyGyroConfig>, seed: u64) -> PyResult<Self> {
        let c = config.map_or_else(GyroConfig::thesis, |c| c.to_rust());
        Ok(Self {
            inner: Gyro::new(c, seed).py()?,
        })
    }

    fn sample(&mut self, t_s: f64, true_rate_rad_s: [f64; 3]) -> PyResult<Option<[f64; 3]>> {
        Ok(reading(self.inner.sample(t_s, f32s(true_rate_rad_s)).py()?))
    }

    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t_s: In1<'py>,
        true_rate_rad_s: In2<'py>,
    ) -> PyResult<Run2<'py>> {
        let truth = rows::<3>(&true_rate_rad_s, "true_rate_rad_s")?;
        let r = run_sensor(&slice(&t_s), &truth, |t, w| self.inner.sample(t, w))?;
        Ok(run_out(py, r))
    }

    /// The walking bias b_w now, rad/s per axis.
    #[getter]
    fn walking_bias_rad_s(&self) -> [f64; 3] {
        f64s(self.inner.walking_bias_rad_s())
    }

    /// The configuration (a copy).
    #[getter]
    fn config(&self) -> PyGyroConfig {
        (*self.inner.config()).into()
    }
}

/// A seeded accelerometer (see AccelerometerConfig). `sample(t_s, specific_force_m_s2)` takes
/// the true specific force in the body frame (m/s^2, `specific_force_body` computes it) and
/// returns the reading in G, or None when not due; `run` does it over (n,) and (n, 3) arrays.
#[pyclass(module = "quad_sim", name = "Accelerometer")]
pub(crate) struct PyAccelerometer {
    inner: Accelerometer,
}

#[pymethods]
impl PyAccelerometer {
    #[new]
    #[pyo3(signature = (config = None, seed = 0))]
    fn new(config: Option<PyAccelerometerConfig>, seed: u64) -> PyResult<Self> {
        let c = config.map_or_else(AccelerometerConfig::ardrone, |c| c.to_rust());
        Ok(Self {
            inner: Accelerometer::new(c, seed).py()?,
        })
    }

    fn sample(&mut self, t_s: f64, specific_force_m_s2: [f64; 3]) -> PyResult<Option<[f64; 3]>> {
        let r = self.inner.sample(t_s, f32s(specific_force_m_s2)).py()?;
        Ok(reading(map_reading(r, |a| a.specific_force_g)))
    }

    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t_s: In1<'py>,
        specific_force_m_s2: In2<'py>,
    ) -> PyResult<Run2<'py>> {
        let truth = rows::<3>(&specific_force_m_s2, "specific_force_m_s2")?;
        let r = run_sensor(&slice(&t_s), &truth, |t, f| {
            Ok(map_reading(self.inner.sample(t, f)?, |a| {
                a.specific_force_g
            }))
        })?;
        Ok(run_out(py, r))
    }
}

fn map_reading<T, U>(r: Reading<T>, f: impl FnOnce(T) -> U) -> Reading<U> {
    match r {
        Reading::NotDue => Reading::NotDue,
        Reading::OutOfRange => Reading::OutOfRange,
        Reading::Value(v) => Reading::Value(f(v)),
    }
}

/// A seeded ultrasonic altimeter (see AltimeterConfig). `sample(t_s, true_height_m)` returns
/// the calibrated output in m (NaN: no echo), or None when not due; `run(t_s, true_height_m)`
/// over (n,) arrays returns (heights (n,) with NaN where none, due (n,)).
#[pyclass(module = "quad_sim", name = "Altimeter")]
pub(crate) struct PyAltimeter {
    inner: Altimeter,
}

#[pymethods]
impl PyAltimeter {
    #[new]
    #[pyo3(signature = (config = None, seed = 0))]
    fn new(config: Option<PyAltimeterConfig>, seed: u64) -> PyResult<Self> {
        let c = config.map_or_else(AltimeterConfig::thesis, |c| c.to_rust());
        Ok(Self {
            inner: Altimeter::new(c, seed).py()?,
        })
    }

    fn sample(&mut self, t_s: f64, true_height_m: f64) -> PyResult<Option<f64>> {
        let r = self.inner.sample(t_s, true_height_m as f32).py()?;
        Ok(reading(map_reading(r, |a| [a.height_m])).map(|v| v[0]))
    }

    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t_s: In1<'py>,
        true_height_m: In1<'py>,
    ) -> PyResult<Run1<'py>> {
        let truth: Vec<[f64; 1]> = slice(&true_height_m).iter().map(|&h| [h]).collect();
        let (v, due) = run_sensor(&slice(&t_s), &truth, |t, [h]| {
            Ok(map_reading(self.inner.sample(t, h)?, |a| [a.height_m]))
        })?;
        let v: Vec<f64> = v.into_iter().map(|[h]| h).collect();
        Ok((
            crate::arrays::out1(py, v),
            numpy::IntoPyArray::into_pyarray(due, py),
        ))
    }
}

/// A seeded Kinect (see KinectConfig). `sample(t_s, true_position_m)` takes the true earth
/// [x, y] (m) and returns the fix (m, NaN outside the valid area) or None when not due; `run`
/// over (n,) and (n, 2) arrays returns (fixes (n, 2) with NaN where none, due (n,)).
#[pyclass(module = "quad_sim", name = "Kinect")]
pub(crate) struct PyKinect {
    inner: Kinect,
}

#[pymethods]
impl PyKinect {
    #[new]
    #[pyo3(signature = (config = None, seed = 0))]
    fn new(config: Option<PyKinectConfig>, seed: u64) -> PyResult<Self> {
        let c = config.map_or_else(KinectConfig::measured, |c| c.to_rust());
        Ok(Self {
            inner: Kinect::new(c, seed).py()?,
        })
    }

    fn sample(&mut self, t_s: f64, true_position_m: [f64; 2]) -> PyResult<Option<[f64; 2]>> {
        Ok(reading(self.inner.sample(t_s, f32s(true_position_m)).py()?))
    }

    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t_s: In1<'py>,
        true_position_m: In2<'py>,
    ) -> PyResult<Run2<'py>> {
        let truth = rows::<2>(&true_position_m, "true_position_m")?;
        let r = run_sensor(&slice(&t_s), &truth, |t, p| self.inner.sample(t, p))?;
        Ok(run_out(py, r))
    }
}

/// The specific force in the body frame (m/s^2) that an accelerometer measures, from the
/// earth-frame acceleration (n, 3) in m/s^2 (z up) and the ZYX Euler angles (n, 3)
/// [roll, pitch, yaw] in rad: `f_B = R^T (a_E - g_E)`, g_E = (0, 0, -g). Level at rest: (0, 0, +g).
#[pyfunction]
pub(crate) fn specific_force_body<'py>(
    py: Python<'py>,
    accel_earth_m_s2: In2<'py>,
    euler_rad: In2<'py>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = rows::<3>(&accel_earth_m_s2, "accel_earth_m_s2")?;
    let e = rows::<3>(&euler_rad, "euler_rad")?;
    same_len(&[("accel_earth_m_s2", a.len()), ("euler_rad", e.len())])?;
    let f = a
        .iter()
        .zip(e.iter())
        .map(|(a, e)| {
            quad_sim::sensors::specific_force_body(*a, &EulerAngles::new(e[0], e[1], e[2]))
        })
        .collect();
    Ok(out2(py, f))
}
