//! The model-based estimators of the thesis' chapter 7 (quad-estimators, issue 17), each
//! stepwise (`update`) and over arrays (`run`): the horizontal air velocity from the rotor drag
//! the accelerometer reads, the position and the wind from that velocity and the camera's
//! fixes, and roll and pitch from the input torque. SI inside (m, m/s, m/s^2, rad, rad/s, s);
//! f32, as on the drone.

use std::borrow::Cow;

use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use quad_sim::estimators::{
    DragReading, DragSample, DragVelocityConfig, DragVelocityFilter, EstimatorError,
    TorqueAttitudeComplementary, TorqueAttitudeConfig, TorqueAttitudeKalman, TorqueAttitudeSample,
    WindPositionConfig, WindPositionFilter,
};

use crate::arrays::{Dt, In1, In2, f32s, f64s, rows, rows_mut, same_len, slice, zeros2};
use crate::errors::{self, IntoPyErr};

type Arr2<'py> = Bound<'py, PyArray2<f64>>;

fn need_dt(dt: Option<f32>) -> Result<f32, EstimatorError> {
    dt.ok_or(EstimatorError::InvalidParameter {
        name: "dt_s (these filters have no fixed sample period: give a number or an array)",
    })
}

/// One sample of the drag filter from the bindings' f64 values.
fn drag_sample(
    accel_m_s2: [f64; 3],
    roll_pitch_rad: [f64; 2],
    body_rate_rad_s: [f64; 3],
    vertical_speed_m_s: f64,
    rotor_speed_sum_rad_s: f64,
    dt_s: f32,
) -> DragSample {
    DragSample {
        accel_m_s2: f32s(accel_m_s2),
        roll_pitch_rad: f32s(roll_pitch_rad),
        body_rate_rad_s: f32s(body_rate_rad_s),
        vertical_speed_m_s: vertical_speed_m_s as f32,
        rotor_speed_sum_rad_s: rotor_speed_sum_rad_s as f32,
        dt_s,
    }
}

/// An `(x, y)` of f32 as Python's pair of floats (exact).
fn pair([x, y]: [f32; 2]) -> (f64, f64) {
    (f64::from(x), f64::from(y))
}

fn sample_error(k: usize, e: EstimatorError) -> PyErr {
    errors::at_sample::<errors::EstimatorError>(k, e)
}

/// The drag-aided horizontal velocity: one two-state Kalman filter per body axis (air-relative
/// velocity and accelerometer bias) on the accelerometer's x and y as a drag sensor
/// (`a_x = -k u + b`, `k` the drag rate `drag_per_rotor_speed * sum(omega)`), with the attitude
/// from an attitude filter. Velocities in m/s, body frame (x forward, y left).
#[pyclass(module = "quad_sim", name = "DragVelocityFilter")]
pub(crate) struct PyDragVelocity {
    inner: DragVelocityFilter,
}

#[pymethods]
impl PyDragVelocity {
    /// quad-estimators' defaults (the AR.Drone estimate of the drag, 0.2 N s/m at hover) for the
    /// arguments not given: drag rate per rad/s of summed rotor speed (1/s per rad/s), the
    /// accelerometer's white noise (m/s^2), the velocity and bias random walks (per sqrt(s)),
    /// the initial standard deviations of the velocity (m/s) and the bias (m/s^2).
    #[new]
    #[pyo3(signature = (drag_per_rotor_speed = None, accel_noise_std_m_s2 = None,
                        velocity_process_std = None, bias_process_std = None, initial_std = None))]
    fn new(
        drag_per_rotor_speed: Option<f32>,
        accel_noise_std_m_s2: Option<f32>,
        velocity_process_std: Option<f32>,
        bias_process_std: Option<f32>,
        initial_std: Option<[f32; 2]>,
    ) -> PyResult<Self> {
        let d = DragVelocityConfig::default();
        let config = DragVelocityConfig {
            drag_per_rotor_speed: drag_per_rotor_speed.unwrap_or(d.drag_per_rotor_speed),
            accel_noise_std_m_s2: accel_noise_std_m_s2.unwrap_or(d.accel_noise_std_m_s2),
            velocity_process_std: velocity_process_std.unwrap_or(d.velocity_process_std),
            bias_process_std: bias_process_std.unwrap_or(d.bias_process_std),
            initial_std: initial_std.unwrap_or(d.initial_std),
        };
        Ok(Self {
            inner: DragVelocityFilter::new(config).py()?,
        })
    }

    /// One sample: the accelerometer (specific force, body frame, m/s^2, level at rest
    /// `(0, 0, 9.81)`), roll and pitch (rad), body rates (rad/s), the earth vertical speed
    /// (m/s), the sum of the four rotor speeds (rad/s) and dt (s). Returns the body-frame air
    /// velocity `(u, v)` in m/s.
    #[allow(clippy::too_many_arguments, reason = "the fields of one DragSample")]
    fn update(
        &mut self,
        accel_m_s2: [f64; 3],
        roll_pitch_rad: [f64; 2],
        body_rate_rad_s: [f64; 3],
        vertical_speed_m_s: f64,
        rotor_speed_sum_rad_s: f64,
        dt_s: f64,
    ) -> PyResult<(f64, f64)> {
        let s = drag_sample(
            accel_m_s2,
            roll_pitch_rad,
            body_rate_rad_s,
            vertical_speed_m_s,
            rotor_speed_sum_rad_s,
            dt_s as f32,
        );
        self.inner.update(&s).py().map(pair)
    }

    /// The body-frame air velocity `(u, v)`, m/s.
    #[getter]
    fn air_velocity_body_m_s(&self) -> (f64, f64) {
        pair(self.inner.air_velocity_body_m_s())
    }

    /// The accelerometer's x and y bias, m/s^2.
    #[getter]
    fn accel_bias_m_s2(&self) -> (f64, f64) {
        pair(self.inner.accel_bias_m_s2())
    }

    /// The filter over arrays: accelerometer (n, 3) m/s^2, roll and pitch (n, 2) rad, body
    /// rates (n, 3) rad/s, vertical speed (n,) m/s, rotor-speed sums (n,) rad/s, dt_s a number
    /// or an array (n,) in s. Returns the air velocities (n, 2) in m/s. Raises EstimatorError
    /// naming the sample; the samples before it have been applied.
    #[allow(clippy::too_many_arguments, reason = "the columns of the samples")]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        accel_m_s2: In2<'py>,
        roll_pitch_rad: In2<'py>,
        body_rate_rad_s: In2<'py>,
        vertical_speed_m_s: In1<'py>,
        rotor_speed_sum_rad_s: In1<'py>,
        dt_s: &Bound<'py, PyAny>,
    ) -> PyResult<Arr2<'py>> {
        let accel = rows::<3>(&accel_m_s2, "accel_m_s2")?;
        let angles = rows::<2>(&roll_pitch_rad, "roll_pitch_rad")?;
        let rates = rows::<3>(&body_rate_rad_s, "body_rate_rad_s")?;
        let (vz, sum) = (slice(&vertical_speed_m_s), slice(&rotor_speed_sum_rad_s));
        let n = same_len(&[
            ("accel_m_s2", accel.len()),
            ("roll_pitch_rad", angles.len()),
            ("body_rate_rad_s", rates.len()),
            ("vertical_speed_m_s", vz.len()),
            ("rotor_speed_sum_rad_s", sum.len()),
        ])?;
        let dt = Dt::from_arg(Some(dt_s))?;
        dt.check_len(n)?;
        let out = zeros2::<2>(py, n);
        {
            let mut w = out.readwrite();
            let o = rows_mut::<2>(&mut w)?;
            for k in 0..n {
                let step = need_dt(dt.at(k)).map_err(|e| sample_error(k, e))?;
                let s = drag_sample(accel[k], angles[k], rates[k], vz[k], sum[k], step);
                o[k] = f64s(self.inner.update(&s).map_err(|e| sample_error(k, e))?);
            }
        }
        Ok(out)
    }
}

/// The earth-frame position and the wind: per earth axis a two-state Kalman filter predicting
/// with the air velocity (m/s, earth frame, from `DragVelocityFilter` rotated by the attitude)
/// plus the wind state, corrected by the camera's fixes (m). Without fixes it dead-reckons on
/// the air velocity and the held wind.
#[pyclass(module = "quad_sim", name = "WindPositionFilter")]
pub(crate) struct PyWindPosition {
    inner: WindPositionFilter,
}

#[pymethods]
impl PyWindPosition {
    /// quad-estimators' defaults for the arguments not given: the fix's noise (m), the position
    /// and wind random walks (per sqrt(s)), the initial standard deviations of the position (m)
    /// and the wind (m/s).
    #[new]
    #[pyo3(signature = (fix_noise_std_m = None, position_process_std = None,
                        wind_process_std = None, initial_std = None))]
    fn new(
        fix_noise_std_m: Option<f32>,
        position_process_std: Option<f32>,
        wind_process_std: Option<f32>,
        initial_std: Option<[f32; 2]>,
    ) -> PyResult<Self> {
        let d = WindPositionConfig::default();
        let config = WindPositionConfig {
            fix_noise_std_m: fix_noise_std_m.unwrap_or(d.fix_noise_std_m),
            position_process_std: position_process_std.unwrap_or(d.position_process_std),
            wind_process_std: wind_process_std.unwrap_or(d.wind_process_std),
            initial_std: initial_std.unwrap_or(d.initial_std),
        };
        Ok(Self {
            inner: WindPositionFilter::new(config).py()?,
        })
    }

    /// Prediction over dt (s) with the earth-frame air velocity `(vx, vy)` (m/s); the position
    /// (m).
    fn predict(&mut self, air_velocity_m_s: [f64; 2], dt_s: f64) -> PyResult<(f64, f64)> {
        self.inner
            .predict(f32s(air_velocity_m_s), dt_s as f32)
            .py()
            .map(pair)
    }

    /// Correction with a camera fix `(x, y)` (m); the position (m).
    fn correct(&mut self, fix_m: [f64; 2]) -> PyResult<(f64, f64)> {
        self.inner.correct(f32s(fix_m)).py().map(pair)
    }

    /// The position `(x, y)`, m.
    #[getter]
    fn position_m(&self) -> (f64, f64) {
        pair(self.inner.position_m())
    }

    /// The wind `(x, y)`, m/s.
    #[getter]
    fn wind_m_s(&self) -> (f64, f64) {
        pair(self.inner.wind_m_s())
    }

    /// The filter over arrays: earth air velocities (n, 2) m/s, fixes (n, 2) m (a row with a
    /// NaN: no fix this sample), dt_s a number or an array (n,) in s: predict, then correct
    /// where a fix came. Returns (positions (n, 2) m, winds (n, 2) m/s).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        air_velocity_m_s: In2<'py>,
        fix_m: In2<'py>,
        dt_s: &Bound<'py, PyAny>,
    ) -> PyResult<(Arr2<'py>, Arr2<'py>)> {
        let air = rows::<2>(&air_velocity_m_s, "air_velocity_m_s")?;
        let fixes = rows::<2>(&fix_m, "fix_m")?;
        let n = same_len(&[("air_velocity_m_s", air.len()), ("fix_m", fixes.len())])?;
        let dt = Dt::from_arg(Some(dt_s))?;
        dt.check_len(n)?;
        let (pos, wind) = (zeros2::<2>(py, n), zeros2::<2>(py, n));
        {
            let (mut wp, mut ww) = (pos.readwrite(), wind.readwrite());
            let (op, ow) = (rows_mut::<2>(&mut wp)?, rows_mut::<2>(&mut ww)?);
            for k in 0..n {
                let step = need_dt(dt.at(k)).map_err(|e| sample_error(k, e))?;
                let mut p = self
                    .inner
                    .predict(f32s(air[k]), step)
                    .map_err(|e| sample_error(k, e))?;
                if !fixes[k].iter().any(|v| v.is_nan()) {
                    p = self
                        .inner
                        .correct(f32s(fixes[k]))
                        .map_err(|e| sample_error(k, e))?;
                }
                op[k] = f64s(p);
                ow[k] = f64s(self.inner.wind_m_s());
            }
        }
        Ok((pos, wind))
    }
}

/// The inputs of the torque-model attitude filters for one sample.
fn torque_sample(
    angular_acceleration: [f64; 2],
    gyro: [f64; 2],
    accel_angle: [f64; 2],
    drag: Option<([f64; 2], f64)>,
    dt: f32,
) -> TorqueAttitudeSample {
    TorqueAttitudeSample {
        angular_acceleration_rad_s2: f32s(angular_acceleration),
        gyro_rad_s: f32s(gyro),
        accel_angle_rad: (!accel_angle.iter().any(|v| v.is_nan())).then(|| f32s(accel_angle)),
        drag: drag.map(|(a, k)| DragReading {
            accel_xy_m_s2: f32s(a),
            drag_rate_per_s: k as f32,
        }),
        dt_s: dt,
    }
}

/// Rows of `(n, K)` values, borrowed from a C-contiguous array or copied.
type Rows<'a, const K: usize> = Cow<'a, [[f64; K]]>;

/// The columns of a torque-model run, checked to one length.
struct TorqueColumns<'a> {
    alpha: Rows<'a, 2>,
    gyro: Rows<'a, 2>,
    angle: Rows<'a, 2>,
    drag: Option<(Rows<'a, 2>, Cow<'a, [f64]>)>,
    n: usize,
}

fn torque_columns<'a>(
    alpha: &'a In2<'_>,
    gyro: &'a In2<'_>,
    angle: &'a In2<'_>,
    drag: Option<(&'a In2<'_>, &'a In1<'_>)>,
) -> PyResult<TorqueColumns<'a>> {
    let alpha = rows::<2>(alpha, "angular_acceleration_rad_s2")?;
    let gyro = rows::<2>(gyro, "gyro_rad_s")?;
    let angle = rows::<2>(angle, "accel_angle_rad")?;
    let drag = match drag {
        Some((a, k)) => Some((rows::<2>(a, "drag_accel_xy_m_s2")?, slice(k))),
        None => None,
    };
    let mut lens = vec![
        ("angular_acceleration_rad_s2", alpha.len()),
        ("gyro_rad_s", gyro.len()),
        ("accel_angle_rad", angle.len()),
    ];
    if let Some((a, k)) = &drag {
        lens.push(("drag_accel_xy_m_s2", a.len()));
        lens.push(("drag_rate_per_s", k.len()));
    }
    let n = same_len(&lens)?;
    Ok(TorqueColumns {
        alpha,
        gyro,
        angle,
        drag,
        n,
    })
}

/// A torque-model filter's `update` over the columns `c`, sample by sample; (n, 2) rad.
fn run_torque<'py>(
    py: Python<'py>,
    c: &TorqueColumns<'_>,
    dt_s: &Bound<'py, PyAny>,
    mut update: impl FnMut(&TorqueAttitudeSample) -> Result<[f32; 2], EstimatorError>,
) -> PyResult<Arr2<'py>> {
    let dt = Dt::from_arg(Some(dt_s))?;
    dt.check_len(c.n)?;
    let out = zeros2::<2>(py, c.n);
    {
        let mut w = out.readwrite();
        let o = rows_mut::<2>(&mut w)?;
        for k in 0..c.n {
            let step = need_dt(dt.at(k)).map_err(|e| sample_error(k, e))?;
            let d = c.drag.as_ref().map(|(a, r)| (a[k], r[k]));
            let s = torque_sample(c.alpha[k], c.gyro[k], c.angle[k], d, step);
            o[k] = f64s(update(&s).map_err(|e| sample_error(k, e))?);
        }
    }
    Ok(out)
}

/// Roll and pitch from the input torque (thesis chapter 7), a Kalman filter per axis on the
/// modelled angular acceleration (rad/s^2, from the commanded rotor speeds), the gyro (rad/s),
/// the accelerometer's angle (rad, weakly) and, when given, the accelerometer as a drag sensor
/// (states: angle, rate, gyro bias, air velocity).
#[pyclass(module = "quad_sim", name = "TorqueAttitudeKalman")]
pub(crate) struct PyTorqueKalman {
    inner: TorqueAttitudeKalman,
}

#[pymethods]
impl PyTorqueKalman {
    /// quad-estimators' defaults for the arguments not given (SI, per body axis; see
    /// `TorqueAttitudeConfig`).
    #[new]
    #[pyo3(signature = (gyro_noise_std_rad_s = None, accel_angle_noise_std_rad = None,
                        angular_acceleration_std = None, gyro_bias_process_std = None,
                        accel_noise_std_m_s2 = None, air_velocity_process_std = None,
                        initial_std = None))]
    #[allow(
        clippy::too_many_arguments,
        reason = "the fields of TorqueAttitudeConfig"
    )]
    fn new(
        gyro_noise_std_rad_s: Option<f32>,
        accel_angle_noise_std_rad: Option<f32>,
        angular_acceleration_std: Option<f32>,
        gyro_bias_process_std: Option<f32>,
        accel_noise_std_m_s2: Option<f32>,
        air_velocity_process_std: Option<f32>,
        initial_std: Option<[f32; 4]>,
    ) -> PyResult<Self> {
        let d = TorqueAttitudeConfig::default();
        let config = TorqueAttitudeConfig {
            gyro_noise_std_rad_s: gyro_noise_std_rad_s.unwrap_or(d.gyro_noise_std_rad_s),
            accel_angle_noise_std_rad: accel_angle_noise_std_rad
                .unwrap_or(d.accel_angle_noise_std_rad),
            angular_acceleration_std: angular_acceleration_std
                .unwrap_or(d.angular_acceleration_std),
            gyro_bias_process_std: gyro_bias_process_std.unwrap_or(d.gyro_bias_process_std),
            accel_noise_std_m_s2: accel_noise_std_m_s2.unwrap_or(d.accel_noise_std_m_s2),
            air_velocity_process_std: air_velocity_process_std
                .unwrap_or(d.air_velocity_process_std),
            initial_std: initial_std.unwrap_or(d.initial_std),
        };
        Ok(Self {
            inner: TorqueAttitudeKalman::new(config).py()?,
        })
    }

    /// One sample: the modelled angular acceleration about body x and y (rad/s^2), the gyro's
    /// roll and pitch rates (rad/s), the accelerometer's roll and pitch (rad; NaN: none), the
    /// accelerometer's body x and y (m/s^2) with the drag rate (1/s) or None, dt (s). Returns
    /// (roll, pitch) in rad.
    #[pyo3(signature = (angular_acceleration_rad_s2, gyro_rad_s, accel_angle_rad, dt_s,
                        drag_accel_xy_m_s2 = None, drag_rate_per_s = 0.0))]
    fn update(
        &mut self,
        angular_acceleration_rad_s2: [f64; 2],
        gyro_rad_s: [f64; 2],
        accel_angle_rad: [f64; 2],
        dt_s: f64,
        drag_accel_xy_m_s2: Option<[f64; 2]>,
        drag_rate_per_s: f64,
    ) -> PyResult<(f64, f64)> {
        let s = torque_sample(
            angular_acceleration_rad_s2,
            gyro_rad_s,
            accel_angle_rad,
            drag_accel_xy_m_s2.map(|a| (a, drag_rate_per_s)),
            dt_s as f32,
        );
        self.inner.update(&s).py().map(pair)
    }

    /// The filter over arrays: angular accelerations (n, 2) rad/s^2, gyro rates (n, 2) rad/s,
    /// accelerometer angles (n, 2) rad (a row with a NaN: none), dt_s a number or an array (n,)
    /// in s, and optionally the drag reading: accelerometer x and y (n, 2) m/s^2 with the drag
    /// rates (n,) 1/s. Returns (roll, pitch) per sample, (n, 2) rad.
    #[pyo3(signature = (angular_acceleration_rad_s2, gyro_rad_s, accel_angle_rad, dt_s,
                        drag_accel_xy_m_s2 = None, drag_rate_per_s = None))]
    #[allow(clippy::too_many_arguments, reason = "the columns of the samples")]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        angular_acceleration_rad_s2: In2<'py>,
        gyro_rad_s: In2<'py>,
        accel_angle_rad: In2<'py>,
        dt_s: &Bound<'py, PyAny>,
        drag_accel_xy_m_s2: Option<In2<'py>>,
        drag_rate_per_s: Option<In1<'py>>,
    ) -> PyResult<Arr2<'py>> {
        let drag = match (&drag_accel_xy_m_s2, &drag_rate_per_s) {
            (Some(a), Some(k)) => Some((a, k)),
            (None, None) => None,
            _ => {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "give both drag_accel_xy_m_s2 and drag_rate_per_s, or neither",
                ));
            }
        };
        let c = torque_columns(
            &angular_acceleration_rad_s2,
            &gyro_rad_s,
            &accel_angle_rad,
            drag,
        )?;
        run_torque(py, &c, dt_s, |s| self.inner.update(s))
    }
}

/// The complementary form of the torque-model attitude: the rate from the model, pulled to the
/// gyro with `rate_time_constant_s`, the angle integrating it, pulled to the accelerometer's
/// angle with `angle_time_constant_s`, and a gyro-bias integrator with
/// `bias_time_constant_s` (each s, in (0, 1e3]).
#[pyclass(module = "quad_sim", name = "TorqueAttitudeComplementary")]
pub(crate) struct PyTorqueComplementary {
    inner: TorqueAttitudeComplementary,
}

#[pymethods]
impl PyTorqueComplementary {
    #[new]
    fn new(
        rate_time_constant_s: f32,
        angle_time_constant_s: f32,
        bias_time_constant_s: f32,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: TorqueAttitudeComplementary::new(
                rate_time_constant_s,
                angle_time_constant_s,
                bias_time_constant_s,
            )
            .py()?,
        })
    }

    /// One sample, as `TorqueAttitudeKalman.update` without the drag reading; (roll, pitch) in
    /// rad.
    fn update(
        &mut self,
        angular_acceleration_rad_s2: [f64; 2],
        gyro_rad_s: [f64; 2],
        accel_angle_rad: [f64; 2],
        dt_s: f64,
    ) -> PyResult<(f64, f64)> {
        let s = torque_sample(
            angular_acceleration_rad_s2,
            gyro_rad_s,
            accel_angle_rad,
            None,
            dt_s as f32,
        );
        self.inner.update(&s).py().map(pair)
    }

    /// Over arrays, as `TorqueAttitudeKalman.run` without the drag reading; (n, 2) rad.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        angular_acceleration_rad_s2: In2<'py>,
        gyro_rad_s: In2<'py>,
        accel_angle_rad: In2<'py>,
        dt_s: &Bound<'py, PyAny>,
    ) -> PyResult<Arr2<'py>> {
        let c = torque_columns(
            &angular_acceleration_rad_s2,
            &gyro_rad_s,
            &accel_angle_rad,
            None,
        )?;
        run_torque(py, &c, dt_s, |s| self.inner.update(s))
    }
}
