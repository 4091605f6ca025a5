//! quad-control's FlightController from Python: its configuration with the AR.Drone defaults,
//! the set points, and `step` (one navboard sample in, motor commands and estimates out).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::control::{
    AttitudeEstimator, Estimate, FlightConfig, FlightController, FlightMode, FlightOutput,
    ImuSample, Limit, PidConfig, PositionFilterKind, PositionFix, PositionKalmanConfig, SetPoints,
};
use quad_sim::estimators::{CameraAxis, PositionComplementaryConfig};

use crate::errors::{self, IntoPyErr};
use crate::estimators_angle::{PyAngleBiasKalmanConfig, PyArDroneKalmanConfig};

/// Getters and setters of the FlightConfig's scalar fields, and the other methods.
macro_rules! config_fields {
    ($($field:ident / $set:ident: $ty:ty => $doc:literal;)* { $($methods:tt)* }) => {
        #[pymethods]
        impl PyFlightConfig {
            $(
                #[doc = $doc]
                #[getter]
                fn $field(&self) -> $ty {
                    self.inner.$field
                }

                #[setter]
                fn $set(&mut self, value: $ty) {
                    self.inner.$field = value;
                }
            )*
            $($methods)*
        }
    };
}

/// Everything FlightController needs; `FlightConfig()` is the thesis' AR.Drone 1
/// (`FlightConfig.ardrone()`): high-pass gyro integrator (tau 2 s), low-pass position filter
/// (0.05 s, 0.1 s), 200 Hz samples, 25 Hz heights, 12 degree tilt, 0.4..6 m heights. Set
/// fields, choose filters with the `use_*` methods and gains with `set_pid`; `validate()` (and
/// FlightController) raise FlightError naming a field out of its range.
#[pyclass(module = "quad_sim", name = "FlightConfig", from_py_object)]
#[derive(Clone)]
pub(crate) struct PyFlightConfig {
    pub(crate) inner: FlightConfig,
}

fn pid_of<'a>(c: &'a mut FlightConfig, channel: &str) -> PyResult<&'a mut PidConfig> {
    Ok(match channel {
        "height" => &mut c.local.height,
        "roll" => &mut c.local.roll,
        "pitch" => &mut c.local.pitch,
        "yaw" => &mut c.local.yaw,
        "x" => &mut c.global.x,
        "y" => &mut c.global.y,
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown PID channel {other:?}: height, roll, pitch, yaw, x or y"
            )));
        }
    })
}

config_fields! {
    nominal_dt_s / set_nominal_dt_s: f32 => "Nominal sample period, s (0.005: 200 Hz).";
    height_period_s / set_height_period_s: f32 => "Period of new altimeter heights, s (0.04: 25 Hz).";
    dt_min_s / set_dt_min_s: f32 => "Smallest accepted dt, s.";
    dt_max_s / set_dt_max_s: f32 => "Largest accepted dt, s.";
    max_tilt_setpoint_rad / set_max_tilt_setpoint_rad: f32 => "Roll and pitch set points are clamped to this, rad.";
    height_min_m / set_height_min_m: f32 => "Smallest positive height set point, m.";
    height_max_m / set_height_max_m: f32 => "Largest height set point, m.";
    spin_up_command / set_spin_up_command: f32 => "First command of the take-off ramp, PWM counts (0..511).";
    takeoff_ramp_s / set_takeoff_ramp_s: f32 => "Duration of the take-off ramp, s.";
    climb_rate_m_s / set_climb_rate_m_s: f32 => "Fastest rise of the height reference, m/s.";
    descent_rate_m_s / set_descent_rate_m_s: f32 => "Fastest fall of the height reference, m/s.";
    landing_cutoff_m / set_landing_cutoff_m: f32 => "Landing: motors stop below this height, m.";
    failsafe_after_rejected / set_failsafe_after_rejected: u32 => "Rejected samples in a row before the failsafe.";
    failsafe_thrust_fraction / set_failsafe_thrust_fraction: f32 => "Failsafe descent thrust, fraction of hover.";
    failsafe_descent_s / set_failsafe_descent_s: f32 => "Failsafe descent duration, s.";
    fix_timeout_s / set_fix_timeout_s: f32 => "Position set points are flown while the last fix is younger than this, s.";
    {
        #[new]
        fn new() -> Self {
            Self { inner: FlightConfig::ardrone() }
        }

        /// The thesis' AR.Drone 1 (the default).
        #[staticmethod]
        fn ardrone() -> Self {
            Self::new()
        }

        /// Raises FlightError naming the first field out of range.
        fn validate(&self) -> PyResult<()> {
            self.inner.validate().py()
        }

        /// The roll/pitch filter, as a dict `{"kind": ..., parameters}`.
        #[getter]
        fn attitude_estimator<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            match self.inner.attitude_estimator {
                AttitudeEstimator::HighPass { time_constant_s } => {
                    d.set_item("kind", "high_pass")?;
                    d.set_item("time_constant_s", time_constant_s)?;
                }
                AttitudeEstimator::Complementary { time_constant_s } => {
                    d.set_item("kind", "complementary")?;
                    d.set_item("time_constant_s", time_constant_s)?;
                }
                AttitudeEstimator::Kalman(c) => {
                    d.set_item("kind", "kalman")?;
                    d.set_item("config", PyAngleBiasKalmanConfig::from(c))?;
                }
                AttitudeEstimator::DriverKalman(c) => {
                    d.set_item("kind", "driver_kalman")?;
                    d.set_item("config", PyArDroneKalmanConfig::from(c))?;
                }
                _ => d.set_item("kind", "unknown")?,
            }
            Ok(d)
        }

        /// The position filter, as a dict `{"kind": ..., parameters}`.
        #[getter]
        fn position_filter<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            match self.inner.position_filter {
                PositionFilterKind::LowPass { position_time_constant_s, velocity_time_constant_s } => {
                    d.set_item("kind", "low_pass")?;
                    d.set_item("position_time_constant_s", position_time_constant_s)?;
                    d.set_item("velocity_time_constant_s", velocity_time_constant_s)?;
                }
                PositionFilterKind::Complementary(c) => {
                    d.set_item("kind", "complementary")?;
                    d.set_item("time_constant_s", c.time_constant_s)?;
                    d.set_item("damping_ratio", c.damping_ratio)?;
                }
                PositionFilterKind::Kalman(c) => {
                    d.set_item("kind", "kalman")?;
                    d.set_item("accel_noise_std_m_s2", c.accel_noise_std_m_s2)?;
                    d.set_item("measurement_std_m", c.measurement_std_m)?;
                    d.set_item("camera_scale", c.camera.scale)?;
                    d.set_item("camera_offset_m", c.camera.offset_m)?;
                }
                _ => d.set_item("kind", "unknown")?,
            }
            Ok(d)
        }

        /// Roll/pitch from the high-pass-integrated gyro (thesis 4.7-4.9), tau in s.
        fn use_high_pass(&mut self, time_constant_s: f32) {
            self.inner.attitude_estimator = AttitudeEstimator::HighPass { time_constant_s };
        }

        /// Roll/pitch from the complementary filter (thesis 4.12, 4.13), tau in s.
        fn use_complementary(&mut self, time_constant_s: f32) {
            self.inner.attitude_estimator = AttitudeEstimator::Complementary { time_constant_s };
        }

        /// Roll/pitch from the angle/bias Kalman filter (thesis 4.16-4.24).
        #[pyo3(signature = (config = None))]
        fn use_kalman(&mut self, config: Option<PyAngleBiasKalmanConfig>) -> PyResult<()> {
            let c = match config {
                Some(c) => c.to_rust()?,
                None => Default::default(),
            };
            self.inner.attitude_estimator = AttitudeEstimator::Kalman(c);
            Ok(())
        }

        /// Roll/pitch from the AR.Drone driver's Kalman recurrences.
        #[pyo3(signature = (config = None))]
        fn use_driver_kalman(&mut self, config: Option<PyArDroneKalmanConfig>) {
            let c = config.map_or_else(Default::default, |c| c.to_rust());
            self.inner.attitude_estimator = AttitudeEstimator::DriverKalman(c);
        }

        /// Position from the low-pass filter (thesis 4.27-4.30), tau_1 and tau_2 in s.
        fn use_low_pass_position(&mut self, position_time_constant_s: f32, velocity_time_constant_s: f32) {
            self.inner.position_filter =
                PositionFilterKind::LowPass { position_time_constant_s, velocity_time_constant_s };
        }

        /// Position from the complementary filter (thesis 4.31-4.34): tau (s), damping ratio.
        #[pyo3(signature = (time_constant_s = 0.5, damping_ratio = 1.0))]
        fn use_complementary_position(&mut self, time_constant_s: f32, damping_ratio: f32) {
            self.inner.position_filter = PositionFilterKind::Complementary(
                PositionComplementaryConfig { time_constant_s, damping_ratio },
            );
        }

        /// Position from the Kalman filter (thesis 4.35-4.37): sigma_a (m/s^2), sigma_z (m),
        /// camera scale and offset (m).
        #[pyo3(signature = (accel_noise_std_m_s2 = 1.0, measurement_std_m = 0.025, camera_scale = 1.0, camera_offset_m = 0.0))]
        fn use_kalman_position(&mut self, accel_noise_std_m_s2: f32, measurement_std_m: f32, camera_scale: f32, camera_offset_m: f32) {
            self.inner.position_filter = PositionFilterKind::Kalman(PositionKalmanConfig {
                accel_noise_std_m_s2,
                measurement_std_m,
                camera: CameraAxis { scale: camera_scale, offset_m: camera_offset_m },
                ..PositionKalmanConfig::default()
            });
        }

        /// The PID gains {kp, ki, kd} of a channel: "height", "roll", "pitch", "yaw" (local
        /// loop: rad/s of rotor speed per m or rad) or "x", "y" (position loop: rad per m).
        fn pid<'py>(&mut self, py: Python<'py>, channel: &str) -> PyResult<Bound<'py, PyDict>> {
            let p = *pid_of(&mut self.inner, channel)?;
            let d = PyDict::new(py);
            d.set_item("kp", p.kp)?;
            d.set_item("ki", p.ki)?;
            d.set_item("kd", p.kd)?;
            Ok(d)
        }

        /// Sets some of the PID gains of a channel (see `pid`).
        #[pyo3(signature = (channel, kp = None, ki = None, kd = None))]
        fn set_pid(&mut self, channel: &str, kp: Option<f32>, ki: Option<f32>, kd: Option<f32>) -> PyResult<()> {
            let p = pid_of(&mut self.inner, channel)?;
            p.kp = kp.unwrap_or(p.kp);
            p.ki = ki.unwrap_or(p.ki);
            p.kd = kd.unwrap_or(p.kd);
            Ok(())
        }

        fn __repr__(&self) -> String {
            format!("{:?}", self.inner)
        }
    }
}

/// The set points of a sample: height above ground (m; <= 0 means motors off, landing first
/// in flight), roll and pitch (rad; ignored while a position set point is flown), yaw (rad,
/// absolute), and an optional earth position [x, y] (m) for the position loop.
#[pyclass(
    module = "quad_sim",
    name = "SetPoints",
    get_all,
    set_all,
    from_py_object
)]
#[derive(Clone)]
pub(crate) struct PySetPoints {
    /// Height above ground, m.
    height_m: f32,
    /// Roll, rad (right side down +).
    roll_rad: f32,
    /// Pitch, rad (nose down +).
    pitch_rad: f32,
    /// Yaw, rad (counter-clockwise from above +).
    yaw_rad: f32,
    /// Earth position set point [x, y], m, or None.
    position_m: Option<[f32; 2]>,
}

#[pymethods]
impl PySetPoints {
    #[new]
    #[pyo3(signature = (height_m = 0.0, roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0, position_m = None))]
    fn new(
        height_m: f32,
        roll_rad: f32,
        pitch_rad: f32,
        yaw_rad: f32,
        position_m: Option<[f32; 2]>,
    ) -> Self {
        Self {
            height_m,
            roll_rad,
            pitch_rad,
            yaw_rad,
            position_m,
        }
    }
}

impl PySetPoints {
    fn to_rust(&self) -> SetPoints {
        SetPoints {
            height_m: self.height_m,
            roll_rad: self.roll_rad,
            pitch_rad: self.pitch_rad,
            yaw_rad: self.yaw_rad,
            position_m: self.position_m,
        }
    }
}

fn mode_name(m: FlightMode) -> &'static str {
    match m {
        FlightMode::MotorsOff => "motors_off",
        FlightMode::TakeOff => "take_off",
        FlightMode::Flying => "flying",
        FlightMode::Landing => "landing",
        FlightMode::Failsafe => "failsafe",
        _ => "unknown",
    }
}

fn limit_name(l: Limit) -> &'static str {
    match l {
        Limit::Free => "free",
        Limit::Upper => "upper",
        Limit::Lower => "lower",
        _ => "unknown",
    }
}

fn estimate_dict<'py>(py: Python<'py>, e: &Estimate) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("roll_rad", e.roll_rad)?;
    d.set_item("pitch_rad", e.pitch_rad)?;
    d.set_item("yaw_rad", e.yaw_rad)?;
    d.set_item("body_rate_rad_s", e.body_rate_rad_s)?;
    d.set_item("height_m", e.height_m)?;
    d.set_item("vertical_speed_m_s", e.vertical_speed_m_s)?;
    d.set_item("position_m", [e.position.x_m, e.position.y_m])?;
    d.set_item("velocity_m_s", [e.position.vx_m_s, e.position.vy_m_s])?;
    d.set_item("fix_age_s", e.fix_age_s)?;
    Ok(d)
}

/// The result of one step: motor commands (motors front-left, front-right, rear-right,
/// rear-left) as fractions 0..1, as 9-bit PWM counts and as shaft speeds (rad/s); the mode; the
/// estimates (`estimate`, a dict: roll/pitch/yaw rad, body rates rad/s, height m, vertical
/// speed m/s, position m, velocity m/s, fix age s); the reference the local loop flew.
#[pyclass(module = "quad_sim", name = "FlightOutput", frozen)]
pub(crate) struct PyFlightOutput {
    inner: FlightOutput,
}

#[pymethods]
impl PyFlightOutput {
    /// Motor commands, fractions 0..1 of full scale.
    #[getter]
    fn motor_fraction(&self) -> [f32; 4] {
        self.inner.motor_fraction
    }

    /// Motor commands, PWM counts 0..511.
    #[getter]
    fn motor_pwm(&self) -> [u16; 4] {
        self.inner.motor_pwm
    }

    /// Commanded motor shaft speeds, rad/s.
    #[getter]
    fn motor_speed_rad_s(&self) -> [f32; 4] {
        self.inner.motor_speed_rad_s
    }

    /// "motors_off", "take_off", "flying", "landing" or "failsafe".
    #[getter]
    fn mode(&self) -> &'static str {
        mode_name(self.inner.mode)
    }

    /// The estimates after this step (dict).
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        estimate_dict(py, &self.inner.estimate)
    }

    /// The set points the local loop flew: (height m, roll rad, pitch rad, yaw rad).
    #[getter]
    fn reference(&self) -> (f32, f32, f32, f32) {
        let r = self.inner.reference;
        (r.height_m, r.roll_rad, r.pitch_rad, r.yaw_rad)
    }

    /// Which mixer channels were limited: {thrust, roll, pitch, yaw} -> "free"/"upper"/"lower".
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.inner.limits;
        let d = PyDict::new(py);
        d.set_item("thrust", limit_name(l.thrust))?;
        d.set_item("roll", limit_name(l.roll))?;
        d.set_item("pitch", limit_name(l.pitch))?;
        d.set_item("yaw", limit_name(l.yaw))?;
        Ok(d)
    }

    /// A position fix came with this sample but was refused.
    #[getter]
    fn fix_rejected(&self) -> bool {
        self.inner.fix_rejected
    }

    /// A set point was clamped in this step.
    #[getter]
    fn setpoint_clamped(&self) -> bool {
        self.inner.setpoint_clamped
    }

    /// Rejected samples in a row, up to and including this one.
    #[getter]
    fn rejected_in_a_row(&self) -> u32 {
        self.inner.rejected_in_a_row
    }

    fn __repr__(&self) -> String {
        format!(
            "FlightOutput(mode={}, motor_pwm={:?})",
            self.mode(),
            self.inner.motor_pwm
        )
    }
}

/// The flight controller of the AR.Drone (quad-control): estimators, PIDs and mixer per
/// navboard sample, the same code the C driver and the simulator run.
///
/// `step(gyro_rad_s, accel_g, dt_s, height_m=None, setpoints=None, fix_m=None)`: gyro (p, q,
/// r) rad/s, accelerometer (x, y, z) in G (z = +1 level), dt s, a new altimeter height m (None:
/// none this sample), SetPoints (None: motors off), a position fix [x, y] m. Returns a
/// FlightOutput; a refused sample raises SampleRejected (its `output`: what to send anyway).
#[pyclass(module = "quad_sim", name = "FlightController")]
pub(crate) struct PyFlightController {
    inner: FlightController,
}

fn output(py: Python<'_>, o: FlightOutput) -> PyResult<Py<PyFlightOutput>> {
    Py::new(py, PyFlightOutput { inner: o })
}

#[pymethods]
impl PyFlightController {
    #[new]
    #[pyo3(signature = (config = None))]
    fn new(config: Option<PyFlightConfig>) -> PyResult<Self> {
        let c = config.map_or_else(FlightConfig::ardrone, |c| c.inner);
        Ok(Self {
            inner: FlightController::new(c).py()?,
        })
    }

    #[pyo3(signature = (gyro_rad_s, accel_g, dt_s, height_m = None, setpoints = None, fix_m = None))]
    #[allow(
        clippy::too_many_arguments,
        reason = "keyword arguments with defaults, as Python has them"
    )]
    fn step(
        &mut self,
        py: Python<'_>,
        gyro_rad_s: [f32; 3],
        accel_g: [f32; 3],
        dt_s: f32,
        height_m: Option<f32>,
        setpoints: Option<PyRef<'_, PySetPoints>>,
        fix_m: Option<[f32; 2]>,
    ) -> PyResult<Py<PyFlightOutput>> {
        let sample = ImuSample {
            gyro_rad_s,
            accel_g,
            height_m,
            dt_s,
        };
        let sp = setpoints.map(|s| s.to_rust()).unwrap_or_default();
        let fix = fix_m.map(|[x_m, y_m]| PositionFix { x_m, y_m });
        match self.inner.step(&sample, &sp, fix.as_ref()) {
            Ok(o) => output(py, o),
            Err(r) => {
                let e = errors::to_py::<errors::SampleRejected>(r);
                e.value(py).setattr("output", output(py, r.output)?)?;
                Err(e)
            }
        }
    }

    /// Counts a sample that never arrived as a rejected one; returns what to send.
    fn reject_sample(&mut self, py: Python<'_>) -> PyResult<Py<PyFlightOutput>> {
        let o = self.inner.reject_sample();
        output(py, o)
    }

    /// Back to the start state (motors off, filters reset).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Stops the motors now (emergency); the next height set point > 0 takes off again.
    fn kill(&mut self) {
        self.inner.kill();
    }

    /// The mode now.
    #[getter]
    fn mode(&self) -> &'static str {
        mode_name(self.inner.mode())
    }

    /// The estimates now (dict, see FlightOutput.estimate).
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        estimate_dict(py, &self.inner.estimate())
    }

    /// The output for the current state.
    #[getter]
    fn output(&self, py: Python<'_>) -> PyResult<Py<PyFlightOutput>> {
        output(py, self.inner.output())
    }
}
