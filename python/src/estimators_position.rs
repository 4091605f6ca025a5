//! The global position filters of thesis section 4.4, the first-order low-pass filters and the
//! regression derivative (quad-estimators), stepwise and over arrays. Positions in m, velocities
//! in m/s, accelerations in m/s^2, times in s; f32 inside, as on the drone.

use numpy::PyArray1;
use pyo3::prelude::*;
use quad_sim::estimators::{
    CameraAxis, EstimatorError, LowPass, LowPassDerivative, LowPassPositionFilter,
    PositionComplementaryConfig, PositionComplementaryFilter, PositionKalman, PositionKalmanConfig,
    PositionVelocity,
};

use crate::arrays::{Dt, In1, Samples, run_samples, same_len, slice, zeros};
use crate::errors::IntoPyErr;

type Arr<'py> = Bound<'py, PyArray1<f64>>;

/// [`run_samples`] over measurements `meas` (NaN: none this sample), named `name`, and
/// optional accelerations; the one or two (`two`) results.
pub(crate) fn run_filter<'py>(
    py: Python<'py>,
    meas: (&[f64], &str),
    accel_m_s2: Option<&[f64]>,
    dt: &Dt,
    two: bool,
    f: impl FnMut(Option<f32>, f32, Option<f32>) -> Result<[f32; 2], EstimatorError>,
) -> PyResult<(Arr<'py>, Arr<'py>)> {
    let s = Samples {
        meas: Some(meas),
        input: accel_m_s2.map(|u| (u, "accel_m_s2")),
    };
    let (a, b) = run_samples(py, &s, dt, two, f)?;
    // Without `two`, the second result is an empty array (callers drop it).
    let b = b.unwrap_or_else(|| zeros(py, 0));
    Ok((a, b))
}

fn need_period(dt: Option<f32>, period: Option<f32>) -> Result<f32, EstimatorError> {
    dt.or(period).ok_or(EstimatorError::InvalidParameter {
        name: "sample_period_s (run without dt_s needs the filter built with sample_period_s)",
    })
}

fn estimate(position_m: f32, velocity_m_s: f32) -> PositionVelocity {
    PositionVelocity {
        position_m,
        velocity_m_s,
    }
}

fn pv(e: PositionVelocity) -> (f32, f32) {
    (e.position_m, e.velocity_m_s)
}

/// The methods of the two first-order scalar filters (LowPass, LowPassDerivative).
macro_rules! first_order {
    ($py:ident, $rust:ty, $name:literal, $doc:literal, $reset:item) => {
        #[doc = $doc]
        #[pyclass(module = "quad_sim", name = $name)]
        pub(crate) struct $py {
            inner: $rust,
            period: Option<f32>,
        }

        #[pymethods]
        impl $py {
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

            /// The thesis' tuning form: the pole alpha in [0, 1) at the fixed period (s).
            #[staticmethod]
            fn from_alpha(alpha: f32, sample_period_s: f32) -> PyResult<Self> {
                let inner = <$rust>::from_alpha(alpha, sample_period_s).py()?;
                Ok(Self { inner, period: Some(sample_period_s) })
            }

            /// One input over dt (s); the output.
            fn update(&mut self, u: f32, dt_s: f32) -> PyResult<f32> {
                self.inner.update(u, dt_s).py()
            }

            /// One input at the fixed sample period; the output.
            fn step(&mut self, u: f32) -> PyResult<f32> {
                self.inner.step(u).py()
            }

            /// Advances dt (s) without an input; the output.
            fn predict(&mut self, dt_s: f32) -> PyResult<f32> {
                self.inner.predict(dt_s).py()
            }

            /// Forgets the state (the next input starts the filter).
            fn clear(&mut self) {
                self.inner.clear();
            }

            $reset

            /// The output now.
            #[getter]
            fn output(&self) -> f32 {
                self.inner.output()
            }

            /// The time constant, s.
            #[getter]
            fn time_constant_s(&self) -> f32 {
                self.inner.time_constant_s()
            }

            /// The filter over inputs (n,) (NaN: none this sample, predict only); dt_s None
            /// (the fixed period), a number or an array (n,) in s. Returns the outputs (n,).
            #[pyo3(signature = (u, dt_s = None))]
            fn run<'py>(&mut self, py: Python<'py>, u: In1<'py>, dt_s: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
                let dt = Dt::from_arg(dt_s)?;
                let (inner, period) = (&mut self.inner, self.period);
                let (y, _) = run_filter(py, (&slice(&u), "u"), None, &dt, false, |z, _, dt| {
                    let y = match (z, dt) {
                        (Some(z), Some(dt)) => inner.update(z, dt)?,
                        (Some(z), None) => inner.step(z)?,
                        (None, dt) => inner.predict(need_period(dt, period)?)?,
                    };
                    Ok([y, 0.0])
                })?;
                Ok(y)
            }
        }
    };
}

first_order!(
    PyLowPass,
    LowPass,
    "LowPass",
    "First-order low-pass of thesis 4.27, 4.28 (Tustin), time constant `time_constant_s` (s).",
    /// Sets the output.
    fn reset(&mut self, value: f32) -> PyResult<()> {
        self.inner.reset(value).py()
    }
);

first_order!(
    PyLowPassDerivative,
    LowPassDerivative,
    "LowPassDerivative",
    "Low-passed derivative of thesis 4.29, 4.30: the derivative (per s) of its input, filtered \
     with time constant `time_constant_s` (s).",
    /// Sets the last input (position) and the output (velocity).
    fn reset(&mut self, position: f32, velocity: f32) -> PyResult<()> {
        self.inner.reset(position, velocity).py()
    }
);

/// The low-pass position filter of thesis 4.27-4.30 (what the thesis flew): a camera position
/// (m) low-passed with tau_1 and differentiated with tau_2 (s) into a velocity (m/s).
#[pyclass(module = "quad_sim", name = "LowPassPositionFilter")]
pub(crate) struct PyLowPassPosition {
    inner: LowPassPositionFilter,
    period: Option<f32>,
}

#[pymethods]
impl PyLowPassPosition {
    #[new]
    #[pyo3(signature = (position_time_constant_s, velocity_time_constant_s, sample_period_s = None))]
    fn new(
        position_time_constant_s: f32,
        velocity_time_constant_s: f32,
        sample_period_s: Option<f32>,
    ) -> PyResult<Self> {
        let (p, v) = (position_time_constant_s, velocity_time_constant_s);
        let inner = match sample_period_s {
            Some(t) => LowPassPositionFilter::with_sample_period(p, v, t),
            None => LowPassPositionFilter::new(p, v),
        }
        .py()?;
        Ok(Self {
            inner,
            period: sample_period_s,
        })
    }

    /// One position fix (m) over dt (s); (position m, velocity m/s).
    fn update(&mut self, position_m: f32, dt_s: f32) -> PyResult<(f32, f32)> {
        self.inner.update(position_m, dt_s).map(pv).py()
    }

    /// One position fix (m) at the fixed period; (position m, velocity m/s).
    fn step(&mut self, position_m: f32) -> PyResult<(f32, f32)> {
        self.inner.step(position_m).map(pv).py()
    }

    /// Advances dt (s) without a fix; (position m, velocity m/s).
    fn predict(&mut self, dt_s: f32) -> PyResult<(f32, f32)> {
        self.inner.predict(dt_s).map(pv).py()
    }

    /// Sets position (m) and velocity (m/s).
    fn reset(&mut self, position_m: f32, velocity_m_s: f32) -> PyResult<()> {
        self.inner.reset(estimate(position_m, velocity_m_s)).py()
    }

    /// (position m, velocity m/s) now.
    #[getter]
    fn estimate(&self) -> (f32, f32) {
        pv(self.inner.estimate())
    }

    /// The filter over fixes (n,) in m (NaN: no fix, predict only); dt_s None (the fixed
    /// period), a number or an array (n,) in s. Returns (positions (n,) m, velocities (n,) m/s).
    #[pyo3(signature = (position_m, dt_s = None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        position_m: In1<'py>,
        dt_s: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Arr<'py>, Arr<'py>)> {
        let dt = Dt::from_arg(dt_s)?;
        let (inner, period) = (&mut self.inner, self.period);
        let (p, v) = run_filter(
            py,
            (&slice(&position_m), "position_m"),
            None,
            &dt,
            true,
            |z, _, dt| {
                let e = match (z, dt) {
                    (Some(z), Some(dt)) => inner.update(z, dt)?,
                    (Some(z), None) => inner.step(z)?,
                    (None, dt) => inner.predict(need_period(dt, period)?)?,
                };
                Ok([e.position_m, e.velocity_m_s])
            },
        )?;
        Ok((p, v))
    }
}

/// The methods of the two filters of a camera fix with the tilt-derived acceleration.
macro_rules! accel_position_filter {
    ($py:ident, $rust:ty, { $($extra:tt)* }) => {
        #[pymethods]
        impl $py {
            $($extra)*

            /// One fix (m) with the acceleration (m/s^2) over dt (s); (position m, velocity m/s).
            fn update(&mut self, position_m: f32, accel_m_s2: f32, dt_s: f32) -> PyResult<(f32, f32)> {
                self.inner.update(position_m, accel_m_s2, dt_s).map(pv).py()
            }

            /// One fix (m) with the acceleration (m/s^2) at the fixed period.
            fn step(&mut self, position_m: f32, accel_m_s2: f32) -> PyResult<(f32, f32)> {
                self.inner.step(position_m, accel_m_s2).map(pv).py()
            }

            /// Advances dt (s) on the acceleration (m/s^2) alone, without a fix.
            fn predict(&mut self, accel_m_s2: f32, dt_s: f32) -> PyResult<(f32, f32)> {
                self.inner.predict(accel_m_s2, dt_s).map(pv).py()
            }

            /// (position m, velocity m/s) now.
            #[getter]
            fn estimate(&self) -> (f32, f32) {
                pv(self.inner.estimate())
            }

            /// The filter over fixes (n,) in m (NaN: no fix, predict only) and accelerations
            /// (n,) in m/s^2; dt_s None (the fixed period), a number or an array (n,) in s.
            /// Returns (positions (n,) m, velocities (n,) m/s).
            #[pyo3(signature = (position_m, accel_m_s2, dt_s = None))]
            fn run<'py>(
                &mut self,
                py: Python<'py>,
                position_m: In1<'py>,
                accel_m_s2: In1<'py>,
                dt_s: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<(Arr<'py>, Arr<'py>)> {
                let dt = Dt::from_arg(dt_s)?;
                let (inner, period) = (&mut self.inner, self.period);
                let (p, v) = run_filter(py, (&slice(&position_m), "position_m"), Some(&slice(&accel_m_s2)), &dt, true, |z, a, dt| {
                    let e = match (z, dt) {
                        (Some(z), Some(dt)) => inner.update(z, a, dt)?,
                        (Some(z), None) => inner.step(z, a)?,
                        (None, dt) => inner.predict(a, need_period(dt, period)?)?,
                    };
                    Ok([e.position_m, e.velocity_m_s])
                })?;
                Ok((p, v))
            }
        }
    };
}

/// The position complementary filter of thesis 4.31-4.34 (figure 4.11): the camera trusted
/// below 1 / `time_constant_s` (s), the integrated acceleration above, with damping ratio
/// `damping_ratio` (defaults 0.5 s and 1).
#[pyclass(module = "quad_sim", name = "PositionComplementaryFilter")]
pub(crate) struct PyPositionComplementary {
    inner: PositionComplementaryFilter,
    period: Option<f32>,
}

accel_position_filter!(PyPositionComplementary, PositionComplementaryFilter, {
    #[new]
    #[pyo3(signature = (time_constant_s = 0.5, damping_ratio = 1.0, sample_period_s = None))]
    fn new(
        time_constant_s: f32,
        damping_ratio: f32,
        sample_period_s: Option<f32>,
    ) -> PyResult<Self> {
        let c = PositionComplementaryConfig {
            time_constant_s,
            damping_ratio,
        };
        let inner = match sample_period_s {
            Some(t) => PositionComplementaryFilter::with_sample_period(c, t),
            None => PositionComplementaryFilter::new(c),
        }
        .py()?;
        Ok(Self {
            inner,
            period: sample_period_s,
        })
    }

    /// Sets position (m) and velocity (m/s).
    fn reset(&mut self, position_m: f32, velocity_m_s: f32) -> PyResult<()> {
        self.inner.reset(estimate(position_m, velocity_m_s)).py()
    }
});

/// The position/velocity Kalman filter of thesis 4.35-4.37 on one earth axis: input the
/// tilt-derived acceleration (m/s^2), measurement the camera reading (m) through
/// `reading = camera_scale p + camera_offset_m`. Defaults: sigma_a 1 m/s^2, sigma_z 0.025 m,
/// identity camera, initial stds 10 m and 1 m/s.
#[pyclass(module = "quad_sim", name = "PositionKalman")]
pub(crate) struct PyPositionKalman {
    inner: PositionKalman,
    period: Option<f32>,
}

accel_position_filter!(PyPositionKalman, PositionKalman, {
    #[new]
    #[pyo3(signature = (
        accel_noise_std_m_s2 = 1.0,
        measurement_std_m = 0.025,
        camera_scale = 1.0,
        camera_offset_m = 0.0,
        initial_position_std_m = 10.0,
        initial_velocity_std_m_s = 1.0,
        sample_period_s = None
    ))]
    #[allow(
        clippy::too_many_arguments,
        reason = "keyword arguments with defaults, as Python has them"
    )]
    fn new(
        accel_noise_std_m_s2: f32,
        measurement_std_m: f32,
        camera_scale: f32,
        camera_offset_m: f32,
        initial_position_std_m: f32,
        initial_velocity_std_m_s: f32,
        sample_period_s: Option<f32>,
    ) -> PyResult<Self> {
        let c = PositionKalmanConfig {
            accel_noise_std_m_s2,
            measurement_std_m,
            camera: CameraAxis {
                scale: camera_scale,
                offset_m: camera_offset_m,
            },
            initial_position_std_m,
            initial_velocity_std_m_s,
        };
        let inner = match sample_period_s {
            Some(t) => PositionKalman::with_sample_period(c, t),
            None => PositionKalman::new(c),
        }
        .py()?;
        Ok(Self {
            inner,
            period: sample_period_s,
        })
    }

    /// Measurement update only with a camera reading (m).
    fn correct(&mut self, reading_m: f32) -> PyResult<(f32, f32)> {
        self.inner.correct(reading_m).map(pv).py()
    }

    /// Sets position (m), velocity (m/s) and the covariance diagonal from stds (m, m/s).
    fn reset(
        &mut self,
        position_m: f32,
        velocity_m_s: f32,
        position_std_m: f32,
        velocity_std_m_s: f32,
    ) -> PyResult<()> {
        let e = estimate(position_m, velocity_m_s);
        self.inner.reset(e, position_std_m, velocity_std_m_s).py()
    }

    /// The covariance [[P_pp, P_pv], [P_vp, P_vv]] (m^2, m^2/s, m^2/s^2).
    #[getter]
    fn covariance(&self) -> [[f32; 2]; 2] {
        self.inner.covariance()
    }

    /// The last Kalman gain [K_position, K_velocity].
    #[getter]
    fn gain(&self) -> [f32; 2] {
        self.inner.gain()
    }
});

/// The horizontal acceleration (m/s^2) the position filters take, from pitch and roll (rad,
/// (n,) each) and the body x, y accelerometer readings (m/s^2, (n,) each):
/// `[g pitch + ax, -g roll + ay]` (small angles). Returns (n, 2).
#[pyfunction]
pub(crate) fn horizontal_acceleration<'py>(
    py: Python<'py>,
    pitch_rad: In1<'py>,
    roll_rad: In1<'py>,
    accel_x_m_s2: In1<'py>,
    accel_y_m_s2: In1<'py>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let (p, r, x, y) = (
        slice(&pitch_rad),
        slice(&roll_rad),
        slice(&accel_x_m_s2),
        slice(&accel_y_m_s2),
    );
    let n = same_len(&[
        ("pitch_rad", p.len()),
        ("roll_rad", r.len()),
        ("accel_x_m_s2", x.len()),
        ("accel_y_m_s2", y.len()),
    ])?;
    let rows = (0..n)
        .map(|k| {
            let a = quad_sim::estimators::horizontal_acceleration(
                p[k] as f32,
                r[k] as f32,
                x[k] as f32,
                y[k] as f32,
            );
            crate::arrays::f64s(a)
        })
        .collect();
    Ok(crate::arrays::out2(py, rows))
}
