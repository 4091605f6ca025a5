//! The attitude estimators of thesis section 4.2 (quad-estimators), each stepwise (`update`
//! with a dt, `step` at the fixed sample period, `predict` without an accelerometer angle) and
//! over arrays (`run`). Angles in rad, rates in rad/s, times in s; f32 inside, as on the drone.

use numpy::PyArray1;
use pyo3::prelude::*;
use quad_sim::estimators::{
    AlphaComplementaryFilter, AngleBiasKalman, AngleBiasKalmanConfig, ArDroneKalman,
    ArDroneKalmanConfig, ComplementaryFilter, CovarianceUpdate, EstimatorError,
    HighPassGyroIntegrator,
};

use crate::arrays::{Dt, In1, Samples, out1, run_samples, slice};
use crate::errors::{self, IntoPyErr};

type Arr<'py> = Bound<'py, PyArray1<f64>>;

fn no_period() -> EstimatorError {
    EstimatorError::InvalidParameter {
        name: "sample_period_s (run without dt_s needs the filter built with sample_period_s)",
    }
}

/// The methods every gyro + accelerometer angle filter shares; `tau` adds the constructor of
/// the first-order ones, `(time_constant_s, sample_period_s=None)`.
macro_rules! angle_filter {
    ($py:ident, tau = $rust:ty, { $($extra:tt)* }) => {
        angle_filter!($py, bias = |_: &$rust| 0.0f32, with_bias = false, {
            #[new]
            #[pyo3(signature = (time_constant_s, sample_period_s = None))]
            fn new(time_constant_s: f32, sample_period_s: Option<f32>) -> PyResult<Self> {
                let inner = match sample_period_s {
                    Some(t) => <$rust>::with_sample_period(time_constant_s, t),
                    None => <$rust>::new(time_constant_s),
                }
                .py()?;
                Ok(Self { inner, period: sample_period_s })
            }

            /// Sets the angle (rad).
            fn reset(&mut self, angle_rad: f32) -> PyResult<()> {
                self.inner.reset(angle_rad).py()
            }

            $($extra)*
        });
    };
    ($py:ident, bias = $bias:expr, with_bias = $with_bias:literal, { $($ctor:tt)* }) => {
        #[pymethods]
        impl $py {
            $($ctor)*

            /// One sample: gyro rate (rad/s), accelerometer angle (rad), dt (s); the angle (rad).
            fn update(&mut self, rate_rad_s: f32, accel_angle_rad: f32, dt_s: f32) -> PyResult<f32> {
                self.inner.update(rate_rad_s, accel_angle_rad, dt_s).py()
            }

            /// One sample at the fixed sample period; the angle (rad).
            fn step(&mut self, rate_rad_s: f32, accel_angle_rad: f32) -> PyResult<f32> {
                self.inner.step(rate_rad_s, accel_angle_rad).py()
            }

            /// Gyro only (no accelerometer angle this sample) over dt (s); the angle (rad).
            fn predict(&mut self, rate_rad_s: f32, dt_s: f32) -> PyResult<f32> {
                self.inner.predict(rate_rad_s, dt_s).py()
            }

            /// The angle estimate, rad.
            #[getter]
            fn angle_rad(&self) -> f32 {
                self.inner.angle_rad()
            }

            /// The filter over arrays: gyro rates (n,) rad/s, accelerometer angles (n,) rad
            /// (NaN: none this sample, predict only), dt_s None (the fixed sample period), a
            /// number or an array (n,) in s. Returns the angles (n,) in rad; the Kalman filters
            /// return (angles, gyro biases in rad/s). Raises EstimatorError naming the sample;
            /// the samples before it have been applied.
            #[pyo3(signature = (rate_rad_s, accel_angle_rad, dt_s = None))]
            fn run<'py>(
                &mut self,
                py: Python<'py>,
                rate_rad_s: In1<'py>,
                accel_angle_rad: In1<'py>,
                dt_s: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Py<PyAny>> {
                let dt = Dt::from_arg(dt_s)?;
                let period = self.period;
                let inner = &mut self.inner;
                let bias = $bias;
                let (rate, accel) = (slice(&rate_rad_s), slice(&accel_angle_rad));
                let samples = Samples {
                    meas: Some((&accel, "accel_angle_rad")),
                    input: Some((&rate, "rate_rad_s")),
                };
                let (a, b) = run_samples(py, &samples, &dt, $with_bias, |acc, w, dt| {
                    let angle = match (acc, dt) {
                        (Some(a), Some(dt)) => inner.update(w, a, dt)?,
                        (Some(a), None) => inner.step(w, a)?,
                        (None, dt) => inner.predict(w, dt.or(period).ok_or_else(no_period)?)?,
                    };
                    Ok::<_, EstimatorError>([angle, bias(&*inner)])
                })?;
                Ok(match b {
                    Some(b) => (a, b).into_pyobject(py)?.into_any().unbind(),
                    None => a.into_any().unbind(),
                })
            }
        }
    };
}

/// The high-pass-integrated gyro of thesis 4.7-4.9 (what the thesis flew): the angle from the
/// gyro rate alone, its drift removed by a first-order high-pass of time constant
/// `time_constant_s` (s). `sample_period_s` (s) precomputes the coefficients for `step`.
#[pyclass(module = "quad_sim", name = "HighPassGyroIntegrator")]
pub(crate) struct PyHighPass {
    inner: HighPassGyroIntegrator,
}

#[pymethods]
impl PyHighPass {
    #[new]
    #[pyo3(signature = (time_constant_s, sample_period_s = None))]
    fn new(time_constant_s: f32, sample_period_s: Option<f32>) -> PyResult<Self> {
        let inner = match sample_period_s {
            Some(t) => HighPassGyroIntegrator::with_sample_period(time_constant_s, t),
            None => HighPassGyroIntegrator::new(time_constant_s),
        }
        .py()?;
        Ok(Self { inner })
    }

    /// One gyro rate (rad/s) over dt (s); the angle (rad).
    fn update(&mut self, rate_rad_s: f32, dt_s: f32) -> PyResult<f32> {
        self.inner.update(rate_rad_s, dt_s).py()
    }

    /// One gyro rate (rad/s) at the fixed sample period; the angle (rad).
    fn step(&mut self, rate_rad_s: f32) -> PyResult<f32> {
        self.inner.step(rate_rad_s).py()
    }

    /// Sets the angle (rad).
    fn reset(&mut self, angle_rad: f32) -> PyResult<()> {
        self.inner.reset(angle_rad).py()
    }

    /// The angle estimate, rad.
    #[getter]
    fn angle_rad(&self) -> f32 {
        self.inner.angle_rad()
    }

    /// The time constant, s.
    #[getter]
    fn time_constant_s(&self) -> f32 {
        self.inner.time_constant_s()
    }

    /// The filter over gyro rates (n,) rad/s; dt_s None (the fixed sample period), a number or
    /// an array (n,) in s. Returns the angles (n,) in rad.
    #[pyo3(signature = (rate_rad_s, dt_s = None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        rate_rad_s: In1<'py>,
        dt_s: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Arr<'py>> {
        let dt = Dt::from_arg(dt_s)?;
        let inner = &mut self.inner;
        let rate = slice(&rate_rad_s);
        let samples = Samples {
            meas: None,
            input: Some((&rate, "rate_rad_s")),
        };
        let (a, _) = run_samples(py, &samples, &dt, false, |_, w, dt| {
            let angle = match dt {
                Some(dt) => inner.update(w, dt)?,
                None => inner.step(w)?,
            };
            Ok::<_, EstimatorError>([angle, 0.0])
        })?;
        Ok(a)
    }
}

/// The complementary filter of thesis 4.12, 4.13 (bilinear form): gyro rate high-passed and
/// accelerometer angle low-passed with one time constant `time_constant_s` (s).
#[pyclass(module = "quad_sim", name = "ComplementaryFilter")]
pub(crate) struct PyComplementary {
    inner: ComplementaryFilter,
    period: Option<f32>,
}

angle_filter!(PyComplementary, tau = ComplementaryFilter, {});

/// The simplified complementary filter of thesis 4.14, 4.15:
/// `angle = alpha (angle + rate dt) + (1 - alpha) accel_angle`, `alpha = tau / (tau + dt)`.
#[pyclass(module = "quad_sim", name = "AlphaComplementaryFilter")]
pub(crate) struct PyAlphaComplementary {
    inner: AlphaComplementaryFilter,
    period: Option<f32>,
}

angle_filter!(PyAlphaComplementary, tau = AlphaComplementaryFilter, {
    /// The thesis' tuning form: alpha in [0, 1) at the fixed period `sample_period_s` (s).
    #[staticmethod]
    fn from_alpha(alpha: f32, sample_period_s: f32) -> PyResult<Self> {
        let inner = AlphaComplementaryFilter::from_alpha(alpha, sample_period_s).py()?;
        Ok(Self {
            inner,
            period: Some(sample_period_s),
        })
    }
});

/// Configuration of AngleBiasKalman (thesis 4.16-4.24), in density form. The default is the
/// AR.Drone driver's tuning: ARW^2 = 0.001 rad^2/s, BRW^2 = 0.003 rad^2/s^3, sigma_z^2 = 0.69
/// rad^2, initial stds 0.5 rad and 0.1 rad/s, Joseph covariance update.
#[pyclass(
    module = "quad_sim",
    name = "AngleBiasKalmanConfig",
    get_all,
    set_all,
    from_py_object
)]
#[derive(Clone)]
pub(crate) struct PyAngleBiasKalmanConfig {
    /// Gyro angle random walk ARW (white-noise density), rad/sqrt(s), >= 0.
    angle_random_walk_rad_sqrt_s: f32,
    /// Gyro bias random-walk density BRW, rad/s/sqrt(s), >= 0.
    bias_random_walk_rad_s_sqrt_s: f32,
    /// Standard deviation of the accelerometer angle sigma_z, rad, > 0.
    measurement_std_rad: f32,
    /// Initial angle standard deviation, rad, >= 0.
    initial_angle_std_rad: f32,
    /// Initial bias standard deviation, rad/s, >= 0.
    initial_bias_std_rad_s: f32,
    /// Covariance update: "joseph" or "textbook".
    covariance_update: String,
}

impl PyAngleBiasKalmanConfig {
    pub(crate) fn to_rust(&self) -> PyResult<AngleBiasKalmanConfig> {
        let covariance_update = match self.covariance_update.as_str() {
            "joseph" => CovarianceUpdate::Joseph,
            "textbook" => CovarianceUpdate::Textbook,
            other => {
                return Err(errors::to_py::<errors::EstimatorError>(format!(
                    "covariance_update must be \"joseph\" or \"textbook\", not {other:?}"
                )));
            }
        };
        Ok(AngleBiasKalmanConfig {
            angle_random_walk_rad_sqrt_s: self.angle_random_walk_rad_sqrt_s,
            bias_random_walk_rad_s_sqrt_s: self.bias_random_walk_rad_s_sqrt_s,
            measurement_std_rad: self.measurement_std_rad,
            initial_angle_std_rad: self.initial_angle_std_rad,
            initial_bias_std_rad_s: self.initial_bias_std_rad_s,
            covariance_update,
        })
    }
}

impl From<AngleBiasKalmanConfig> for PyAngleBiasKalmanConfig {
    fn from(c: AngleBiasKalmanConfig) -> Self {
        Self {
            angle_random_walk_rad_sqrt_s: c.angle_random_walk_rad_sqrt_s,
            bias_random_walk_rad_s_sqrt_s: c.bias_random_walk_rad_s_sqrt_s,
            measurement_std_rad: c.measurement_std_rad,
            initial_angle_std_rad: c.initial_angle_std_rad,
            initial_bias_std_rad_s: c.initial_bias_std_rad_s,
            covariance_update: match c.covariance_update {
                CovarianceUpdate::Textbook => "textbook".into(),
                _ => "joseph".into(),
            },
        }
    }
}

#[pymethods]
impl PyAngleBiasKalmanConfig {
    /// The AR.Drone driver's tuning (the default).
    #[new]
    fn new() -> Self {
        AngleBiasKalmanConfig::default().into()
    }

    /// From per-sample standard deviations at `sample_period_s` (thesis Table 3.3):
    /// ARW = sigma_n sqrt(dt), BRW = sigma_b / sqrt(dt).
    #[staticmethod]
    fn from_per_sample(
        gyro_noise_std_rad_s: f32,
        bias_walk_std_rad_s: f32,
        sample_period_s: f32,
        measurement_std_rad: f32,
    ) -> PyResult<Self> {
        Ok(AngleBiasKalmanConfig::from_per_sample(
            gyro_noise_std_rad_s,
            bias_walk_std_rad_s,
            sample_period_s,
            measurement_std_rad,
        )
        .py()?
        .into())
    }

    /// Raises EstimatorError naming the first field out of range.
    fn validate(&self) -> PyResult<()> {
        self.to_rust()?.validate().py()
    }
}

/// The textbook angle/gyro-bias Kalman filter of thesis 4.16-4.24 (state: angle rad, bias
/// rad/s; input: gyro rate; measurement: accelerometer angle).
#[pyclass(module = "quad_sim", name = "AngleBiasKalman")]
pub(crate) struct PyAngleBiasKalman {
    inner: AngleBiasKalman,
    period: Option<f32>,
}

angle_filter!(
    PyAngleBiasKalman,
    bias = |k: &AngleBiasKalman| k.bias_rad_s(),
    with_bias = true,
    {
        #[new]
        #[pyo3(signature = (config = None, sample_period_s = None))]
        fn new(
            config: Option<PyAngleBiasKalmanConfig>,
            sample_period_s: Option<f32>,
        ) -> PyResult<Self> {
            let c = match config {
                Some(c) => c.to_rust()?,
                None => AngleBiasKalmanConfig::default(),
            };
            let inner = match sample_period_s {
                Some(t) => AngleBiasKalman::with_sample_period(c, t),
                None => AngleBiasKalman::new(c),
            }
            .py()?;
            Ok(Self {
                inner,
                period: sample_period_s,
            })
        }

        /// Measurement update only with an accelerometer angle (rad); the angle (rad).
        fn correct(&mut self, accel_angle_rad: f32) -> PyResult<f32> {
            self.inner.correct(accel_angle_rad).py()
        }

        /// Sets angle (rad), bias (rad/s) and the covariance diagonal from stds (rad, rad/s).
        fn reset(
            &mut self,
            angle_rad: f32,
            bias_rad_s: f32,
            angle_std_rad: f32,
            bias_std_rad_s: f32,
        ) -> PyResult<()> {
            self.inner
                .reset(angle_rad, bias_rad_s, angle_std_rad, bias_std_rad_s)
                .py()
        }

        /// The gyro bias estimate, rad/s.
        #[getter]
        fn bias_rad_s(&self) -> f32 {
            self.inner.bias_rad_s()
        }

        /// The covariance [[P_aa, P_ab], [P_ba, P_bb]] (rad^2, rad^2/s, rad^2/s^2).
        #[getter]
        fn covariance(&self) -> [[f32; 2]; 2] {
            self.inner.covariance()
        }

        /// The last Kalman gain [K_angle, K_bias].
        #[getter]
        fn gain(&self) -> [f32; 2] {
            self.inner.gain()
        }
    }
);

/// Configuration of ArDroneKalman: the driver's Q_angle, Q_gyro, R_angle (defaults 0.001,
/// 0.003, 0.69).
#[pyclass(
    module = "quad_sim",
    name = "ArDroneKalmanConfig",
    get_all,
    set_all,
    from_py_object
)]
#[derive(Clone)]
pub(crate) struct PyArDroneKalmanConfig {
    /// Angle process noise per second, rad^2/s, >= 0.
    q_angle: f32,
    /// Bias process noise per second, rad^2/s^3, >= 0.
    q_gyro: f32,
    /// Accelerometer angle variance, rad^2, > 0.
    r_angle: f32,
}

impl PyArDroneKalmanConfig {
    pub(crate) fn to_rust(&self) -> ArDroneKalmanConfig {
        ArDroneKalmanConfig {
            q_angle: self.q_angle,
            q_gyro: self.q_gyro,
            r_angle: self.r_angle,
        }
    }
}

impl From<ArDroneKalmanConfig> for PyArDroneKalmanConfig {
    fn from(c: ArDroneKalmanConfig) -> Self {
        Self {
            q_angle: c.q_angle,
            q_gyro: c.q_gyro,
            r_angle: c.r_angle,
        }
    }
}

#[pymethods]
impl PyArDroneKalmanConfig {
    /// The driver's values (the default).
    #[new]
    fn new() -> Self {
        ArDroneKalmanConfig::default().into()
    }

    /// Raises EstimatorError naming the first field out of range.
    fn validate(&self) -> PyResult<()> {
        self.to_rust().validate().py()
    }
}

/// The AR.Drone driver's per-axis angle/bias Kalman filter, its recurrences in f32 in the
/// driver's order (the same numbers as the driver).
#[pyclass(module = "quad_sim", name = "ArDroneKalman")]
pub(crate) struct PyArDroneKalman {
    inner: ArDroneKalman,
    period: Option<f32>,
}

angle_filter!(
    PyArDroneKalman,
    bias = |k: &ArDroneKalman| k.bias_rad_s(),
    with_bias = true,
    {
        #[new]
        #[pyo3(signature = (config = None, sample_period_s = None))]
        fn new(
            config: Option<PyArDroneKalmanConfig>,
            sample_period_s: Option<f32>,
        ) -> PyResult<Self> {
            let c = config.map_or_else(ArDroneKalmanConfig::default, |c| c.to_rust());
            let inner = match sample_period_s {
                Some(t) => ArDroneKalman::with_sample_period(c, t),
                None => ArDroneKalman::new(c),
            }
            .py()?;
            Ok(Self {
                inner,
                period: sample_period_s,
            })
        }

        /// Measurement update only with an accelerometer angle (rad); the angle (rad).
        fn correct(&mut self, accel_angle_rad: f32) -> PyResult<f32> {
            self.inner.correct(accel_angle_rad).py()
        }

        /// Sets angle (rad) and bias (rad/s).
        fn reset(&mut self, angle_rad: f32, bias_rad_s: f32) -> PyResult<()> {
            self.inner.reset(angle_rad, bias_rad_s).py()
        }

        /// The gyro bias estimate, rad/s.
        #[getter]
        fn bias_rad_s(&self) -> f32 {
            self.inner.bias_rad_s()
        }

        /// The covariance [[P00, P01], [P10, P11]].
        #[getter]
        fn covariance(&self) -> [[f32; 2]; 2] {
            self.inner.covariance()
        }
    }
);

/// Roll and pitch (rad) from accelerometer readings (n, 3) in any unit (G), body x forward, y
/// left, z up: roll = atan2(ay, az), pitch = -atan2(ax, az) (thesis 4.10, 4.11, the driver's
/// signs). Returns (roll (n,), pitch (n,)). Raises EstimatorError for a non-finite or all-zero
/// reading.
#[pyfunction]
pub(crate) fn accel_tilt<'py>(
    py: Python<'py>,
    accel_g: crate::arrays::In2<'py>,
) -> PyResult<(Arr<'py>, Arr<'py>)> {
    let a = crate::arrays::rows::<3>(&accel_g, "accel_g")?;
    let mut roll = Vec::with_capacity(a.len());
    let mut pitch = Vec::with_capacity(a.len());
    for (k, &[x, y, z]) in a.iter().enumerate() {
        let t = quad_sim::estimators::AccelTilt::from_accel(x as f32, y as f32, z as f32)
            .map_err(|e| errors::at_sample::<errors::EstimatorError>(k, e))?;
        roll.push(f64::from(t.roll_rad));
        pitch.push(f64::from(t.pitch_rad));
    }
    Ok((out1(py, roll), out1(py, pitch)))
}
