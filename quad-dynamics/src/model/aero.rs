//! The model's air resistance: setting it, the air-relative velocity and the aerodynamic
//! wrench the equations of motion add.

use nalgebra::Vector3;

use super::Model;
use crate::air::{AeroWrench, AirResistance, AirResistanceError, equal_rotor_speed_sum};
use crate::state::{Input, State};

impl Model {
    /// The same model with air resistance (rotor drag, flapping moment, body drag). With
    /// [`AirResistance::none`] the model is the drag-free one, bit for bit.
    ///
    /// # Errors
    /// The [`AirResistanceError`] of [`AirResistance::validate`].
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::{AirResistance, ArDrone, Model};
    /// let m = Model::new(ArDrone::thesis()).unwrap()
    ///     .with_air_resistance(AirResistance::ar_drone_estimate())
    ///     .unwrap();
    /// assert_eq!(*m.air_resistance(), AirResistance::ar_drone_estimate());
    /// ```
    pub fn with_air_resistance(self, air: AirResistance) -> Result<Self, AirResistanceError> {
        air.validate()?;
        Ok(Self {
            air,
            air_active: !air.is_zero(),
            ..self
        })
    }

    /// The air resistance ([`AirResistance::none`] unless set).
    pub fn air_resistance(&self) -> &AirResistance {
        &self.air
    }

    /// Velocity relative to the air in the body frame, `V^B - R^T W^E`, m/s, for the earth-frame
    /// wind `wind_earth_m_s` (m/s). Exactly `V^B` in still air.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use nalgebra::Vector3;
    /// use quad_dynamics::{ArDrone, EulerAngles, Model, State};
    /// let m = Model::new(ArDrone::thesis()).unwrap();
    /// // Facing earth +y (yaw 90 degrees) at rest in a 3 m/s wind toward +y: the air comes
    /// // from ahead, the drone moves backward through it.
    /// let s = State::from_euler(EulerAngles::new(0.0, 0.0, core::f64::consts::FRAC_PI_2));
    /// let v = m.air_velocity_body_m_s(&s, &Vector3::new(0.0, 3.0, 0.0));
    /// assert_relative_eq!(v, Vector3::new(-3.0, 0.0, 0.0), epsilon = 1e-12);
    /// ```
    pub fn air_velocity_body_m_s(
        &self,
        state: &State,
        wind_earth_m_s: &Vector3<f64>,
    ) -> Vector3<f64> {
        if *wind_earth_m_s == Vector3::zeros() {
            state.velocity_body_m_s
        } else {
            state.velocity_body_m_s - state.attitude.inverse() * wind_earth_m_s
        }
    }

    /// Force and moment of the [`AirResistance`] in the body frame acting in `state` under
    /// `input` in the wind `wind_earth_m_s` (m/s, earth frame). The rotor speed sum is that of
    /// the acting motor speeds; under [`Input::Wrench`] it is that of four equal rotors carrying
    /// the wrench's thrust, `4 sqrt(F / 4 b)`. Zero without air resistance. The optional linear
    /// drag ([`crate::ArDrone::linear_drag_n_s_m`]) is not included.
    ///
    /// # Example
    /// ```
    /// use nalgebra::Vector3;
    /// use quad_dynamics::{AirResistance, ArDrone, Input, Model};
    /// let m = Model::new(ArDrone::thesis()).unwrap()
    ///     .with_air_resistance(AirResistance::ar_drone_estimate()).unwrap();
    /// let s = m.hover_state();
    /// // Hovering in a 2 m/s wind toward earth +x: pushed downwind, pitched nose down.
    /// let w = m.aero_wrench(&s, &Input::MotorSpeedRadS(s.motor_speed_rad_s), &Vector3::new(2.0, 0.0, 0.0));
    /// assert!(w.force_n.x > 0.0 && w.moment_n_m.y > 0.0);
    /// ```
    pub fn aero_wrench(
        &self,
        state: &State,
        input: &Input,
        wind_earth_m_s: &Vector3<f64>,
    ) -> AeroWrench {
        if !self.air_active {
            return AeroWrench::zero();
        }
        let v_air = self.air_velocity_body_m_s(state, wind_earth_m_s);
        self.aero_wrench_at(state, input, &v_air)
    }

    pub(super) fn aero_wrench_at(
        &self,
        state: &State,
        input: &Input,
        v_air: &Vector3<f64>,
    ) -> AeroWrench {
        self.air
            .wrench_body(v_air, self.rotor_speed_sum(state, input))
    }

    /// The summed rotor speed the air resistance sees: that of the acting motor speeds, or
    /// under a wrench that of four equal rotors carrying its thrust, rad/s.
    pub(super) fn rotor_speed_sum(&self, state: &State, input: &Input) -> f64 {
        match input {
            Input::MotorSpeedRadS(cmd) => self.acting_speeds(state, cmd).iter().sum(),
            Input::Wrench(w) => {
                equal_rotor_speed_sum(w.thrust_n, self.allocation.thrust_coefficient())
            }
        }
    }
}
