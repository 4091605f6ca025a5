//! The plant of quad-dynamics: the AR.Drone's rigid-body equations of motion with its rotors
//! (thesis chapter 2, parameters of chapter 3), integrated by fixed-step RK4 in f64.

use nalgebra::Vector3;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::dynamics::{ArDrone, EulerAngles, Input, Model, State};

use crate::arrays::{In2, out2, rows};
use crate::errors::{self, IntoPyErr};

/// The AR.Drone plant: `drone` "thesis" (drone 1) or "thesis_drone_2" (its 0.4365 kg twin).
/// State: earth position (m, z up), body-frame velocity (m/s), ZYX attitude (rad), body rates
/// (rad/s), motor shaft speeds (rad/s, motors front-left, front-right, rear-right, rear-left).
/// Starts at rest at the origin, level, motors stopped; `hover()` sets the hover state.
#[pyclass(module = "quad_sim", name = "Plant")]
pub(crate) struct PyPlant {
    model: Model,
    state: State,
}

fn columns<'py>(py: Python<'py>, states: &[State]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&State) -> [f64; 3]| -> Bound<'py, PyArray2<f64>> {
        out2(py, states.iter().map(f).collect())
    };
    d.set_item("position_m", col(&|s| s.position_m.into()))?;
    d.set_item("velocity_body_m_s", col(&|s| s.velocity_body_m_s.into()))?;
    d.set_item(
        "euler_rad",
        col(&|s| {
            let e = s.euler();
            [e.roll, e.pitch, e.yaw]
        }),
    )?;
    d.set_item(
        "body_rate_rad_s",
        col(&|s| s.angular_velocity_body_rad_s.into()),
    )?;
    let m: Vec<[f64; 4]> = states.iter().map(|s| s.motor_speed_rad_s).collect();
    d.set_item("motor_speed_rad_s", out2(py, m))?;
    Ok(d)
}

#[pymethods]
impl PyPlant {
    #[new]
    #[pyo3(signature = (drone = "thesis"))]
    fn new(drone: &str) -> PyResult<Self> {
        let params = match drone {
            "thesis" => ArDrone::thesis(),
            "thesis_drone_2" => ArDrone::thesis_drone_2(),
            other => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "drone must be \"thesis\" or \"thesis_drone_2\", not {other:?}"
                )));
            }
        };
        let model = Model::new(params).map_err(errors::to_py::<errors::DynamicsError>)?;
        Ok(Self {
            model,
            state: State::default(),
        })
    }

    /// The hover state at `position_m` (m): level, at rest, motors at the hover speed.
    #[pyo3(signature = (position_m = [0.0, 0.0, 1.0]))]
    fn hover(&mut self, position_m: [f64; 3]) {
        self.state = self.model.hover_state();
        self.state.position_m = Vector3::from(position_m);
    }

    /// Sets the state (any part left None keeps its value).
    #[pyo3(signature = (position_m = None, velocity_body_m_s = None, euler_rad = None, body_rate_rad_s = None, motor_speed_rad_s = None))]
    fn set_state(
        &mut self,
        position_m: Option<[f64; 3]>,
        velocity_body_m_s: Option<[f64; 3]>,
        euler_rad: Option<[f64; 3]>,
        body_rate_rad_s: Option<[f64; 3]>,
        motor_speed_rad_s: Option<[f64; 4]>,
    ) {
        let s = &mut self.state;
        s.position_m = position_m.map_or(s.position_m, Vector3::from);
        s.velocity_body_m_s = velocity_body_m_s.map_or(s.velocity_body_m_s, Vector3::from);
        if let Some([r, p, y]) = euler_rad {
            s.attitude = EulerAngles::new(r, p, y).to_quaternion();
        }
        s.angular_velocity_body_rad_s =
            body_rate_rad_s.map_or(s.angular_velocity_body_rad_s, Vector3::from);
        s.motor_speed_rad_s = motor_speed_rad_s.unwrap_or(s.motor_speed_rad_s);
    }

    /// One RK4 step of `dt_s` (s) with the commanded motor speeds (rad/s) held. Raises
    /// DynamicsError (bad dt or input, or a diverged state); the state is then unchanged.
    fn step(&mut self, motor_speed_rad_s: [f64; 4], dt_s: f64) -> PyResult<()> {
        let input = Input::MotorSpeedRadS(motor_speed_rad_s);
        self.state = self.model.step(&self.state, &input, dt_s).py()?;
        Ok(())
    }

    /// Steps of `dt_s` (s) over motor speed commands (n, 4) in rad/s; the state after each
    /// step as columns: position_m, velocity_body_m_s, euler_rad, body_rate_rad_s (n, 3),
    /// motor_speed_rad_s (n, 4). Raises DynamicsError naming the step (the steps before it
    /// were applied).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        motor_speed_rad_s: In2<'py>,
        dt_s: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let commands = rows::<4>(&motor_speed_rad_s, "motor_speed_rad_s")?;
        let mut states = Vec::with_capacity(commands.len());
        for (k, &c) in commands.iter().enumerate() {
            self.state = self
                .model
                .step(&self.state, &Input::MotorSpeedRadS(c), dt_s)
                .map_err(|e| errors::at_sample::<errors::DynamicsError>(k, e))?;
            states.push(self.state);
        }
        columns(py, &states)
    }

    /// The state now, as a dict of the `run` columns' rows.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.state;
        let e = s.euler();
        let d = PyDict::new(py);
        d.set_item("position_m", <[f64; 3]>::from(s.position_m))?;
        d.set_item("velocity_body_m_s", <[f64; 3]>::from(s.velocity_body_m_s))?;
        d.set_item("euler_rad", [e.roll, e.pitch, e.yaw])?;
        d.set_item(
            "body_rate_rad_s",
            <[f64; 3]>::from(s.angular_velocity_body_rad_s),
        )?;
        d.set_item("motor_speed_rad_s", s.motor_speed_rad_s)?;
        Ok(d)
    }

    /// The hover motor speed, rad/s.
    #[getter]
    fn hover_speed_rad_s(&self) -> f64 {
        self.model.hover_state().motor_speed_rad_s[0]
    }

    /// The gravity of the model, m/s^2.
    #[getter]
    fn gravity_m_s2(&self) -> f64 {
        self.model.params().gravity_m_s2
    }

    /// The mass, kg.
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.model.params().mass_kg
    }
}
