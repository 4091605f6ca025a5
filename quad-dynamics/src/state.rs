//! The plant state (body-frame form, attitude as a unit quaternion), its time derivative, the
//! earth-frame form of equations 3.1/3.2, and the input.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::kernel::{Flat, FlatDerivative, bad};
use crate::motor::MotorMapError;
use crate::params::ArDrone;
use crate::rotation::EulerAngles;
use crate::rotor::Wrench;

/// State of the rigid body in the body-frame form of equations 2.20/2.21.
///
/// - `position_m`: `S^E = (x, y, z)`, centre of mass in the earth frame (z up), m.
/// - `velocity_body_m_s`: `V^B = (u, v, w)`, velocity of the centre of mass relative to the
///   earth, resolved in the body frame, m/s.
/// - `attitude`: the body-to-earth rotation R as a unit quaternion (`v_E = R v_B`). Euler
///   angles are the interface ([`State::euler`], [`State::from_euler`]); the quaternion has no
///   singularity, so the integrator passes through pitch = +-90 degrees, where the Euler-rate
///   map T of 2.8 does not exist.
/// - `angular_velocity_body_rad_s`: `Omega^B = (p, q, r)`, body rates, rad/s.
/// - `motor_speed_rad_s`: motor shaft speeds of motors 0..3, rad/s. They are dynamic states
///   only with a motor lag ([`ArDrone::motor_time_constant_s`]); without one they follow the
///   commanded speed and the step sets them to it.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::{EulerAngles, State};
/// let s = State::from_euler(EulerAngles::new(0.1, -0.2, 0.3));
/// assert_relative_eq!(s.euler().pitch, -0.2, epsilon = 1e-14);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Position of the centre of mass in the earth frame, m.
    pub position_m: Vector3<f64>,
    /// Velocity `(u, v, w)` resolved in the body frame, m/s.
    pub velocity_body_m_s: Vector3<f64>,
    /// Body-to-earth rotation.
    pub attitude: UnitQuaternion<f64>,
    /// Body rates `(p, q, r)`, rad/s.
    pub angular_velocity_body_rad_s: Vector3<f64>,
    /// Motor shaft speeds, motors 0..3, rad/s.
    pub motor_speed_rad_s: [f64; 4],
}

impl Default for State {
    /// At rest at the origin, level, motors stopped.
    fn default() -> Self {
        Self {
            position_m: Vector3::zeros(),
            velocity_body_m_s: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            angular_velocity_body_rad_s: Vector3::zeros(),
            motor_speed_rad_s: [0.0; 4],
        }
    }
}

impl State {
    /// At rest at the origin with the given attitude, motors stopped.
    pub fn from_euler(angles: EulerAngles<f64>) -> Self {
        Self {
            attitude: angles.to_quaternion(),
            ..Self::default()
        }
    }

    /// Roll, pitch, yaw of the attitude (pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi]).
    pub fn euler(&self) -> EulerAngles<f64> {
        EulerAngles::from_quaternion(&self.attitude)
    }

    /// Velocity in the earth frame, `V^E = R V^B` (2.5), m/s.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{EulerAngles, State};
    /// let mut s = State::from_euler(EulerAngles::new(0.0, 0.0, core::f64::consts::FRAC_PI_2));
    /// s.velocity_body_m_s = nalgebra::Vector3::new(1.0, 0.0, 0.0); // forward, nose toward earth +y
    /// assert_relative_eq!(s.velocity_earth_m_s(), nalgebra::Vector3::new(0.0, 1.0, 0.0), epsilon = 1e-15);
    /// ```
    pub fn velocity_earth_m_s(&self) -> Vector3<f64> {
        self.attitude * self.velocity_body_m_s
    }

    /// True when every component is finite (and the quaternion is not degenerate).
    #[inline]
    pub fn is_finite(&self) -> bool {
        !(bad(self.position_m.as_slice())
            | bad(self.velocity_body_m_s.as_slice())
            | bad(self.attitude.coords.as_slice())
            | bad(self.angular_velocity_body_rad_s.as_slice())
            | bad(&self.motor_speed_rad_s))
    }

    /// The state advanced by `h` times a derivative, `x + h x_dot`, with the quaternion
    /// renormalised: the building block of explicit integrators (RK4 uses it for its stages).
    /// A user's own integrator can combine [`crate::Model::derivative`] and this.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{Input, Model, State, ArDrone, Wrench};
    /// let model = Model::new(ArDrone::thesis()).unwrap();
    /// let s = State::default();
    /// let d = model.derivative(&s, &Input::Wrench(Wrench::zero()));
    /// let s1 = s.advanced(&d, 0.1); // one explicit Euler step of free fall
    /// assert_relative_eq!(s1.velocity_body_m_s.z, -0.981, epsilon = 1e-12);
    /// ```
    pub fn advanced(&self, d: &StateDerivative, h: f64) -> Self {
        Flat::of(self).advanced(&FlatDerivative::of(d), h).state()
    }

    /// The same state in the earth-frame form of equations 3.1/3.2.
    pub fn to_earth_frame(&self) -> EarthFrameState {
        EarthFrameState {
            position_m: self.position_m,
            velocity_earth_m_s: self.velocity_earth_m_s(),
            attitude: self.euler(),
            angular_velocity_body_rad_s: self.angular_velocity_body_rad_s,
            motor_speed_rad_s: self.motor_speed_rad_s,
        }
    }
}

/// Time derivative of a [`State`] ([`crate::Model::derivative`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateDerivative {
    /// `dS^E/dt = R V^B` (2.5), m/s.
    pub velocity_earth_m_s: Vector3<f64>,
    /// `dV^B/dt` as seen in the body frame (2.20 corrected), m/s^2. Not the acceleration: the
    /// earth-frame acceleration is `R (dV^B/dt + Omega x V^B)`
    /// ([`StateDerivative::acceleration_earth_m_s2`]).
    pub acceleration_body_m_s2: Vector3<f64>,
    /// `dq/dt = q (0, Omega^B) / 2` (quaternion kinematics, the singularity-free form of 2.7).
    pub attitude_rate: Quaternion<f64>,
    /// `dOmega^B/dt = I^-1 (tau - Omega x I Omega)` (2.15 corrected), rad/s^2.
    pub angular_acceleration_body_rad_s2: Vector3<f64>,
    /// Motor shaft accelerations (zero without motor lag), rad/s^2.
    pub motor_acceleration_rad_s2: [f64; 4],
}

impl StateDerivative {
    /// Acceleration of the centre of mass in the earth frame, `R (dV^B/dt + Omega x V^B)`
    /// (derivative of 2.5: `R_dot V^B = R (Omega x V^B)`), m/s^2.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{ArDrone, Input, Model, State, Wrench};
    /// let m = Model::new(ArDrone::thesis()).unwrap();
    /// let mut s = State::default();
    /// s.velocity_body_m_s.x = 2.0;
    /// s.angular_velocity_body_rad_s.z = 1.0; // turning: dV^B/dt != 0, but no earth acceleration
    /// let d = m.derivative(&s, &Input::Wrench(Wrench::new(0.4305 * 9.81, 0.0, 0.0, 0.0)));
    /// assert!(d.acceleration_body_m_s2.norm() > 1.0);
    /// assert_relative_eq!(d.acceleration_earth_m_s2(&s).norm(), 0.0, epsilon = 1e-14);
    /// ```
    pub fn acceleration_earth_m_s2(&self, state: &State) -> Vector3<f64> {
        state.attitude
            * (self.acceleration_body_m_s2
                + state
                    .angular_velocity_body_rad_s
                    .cross(&state.velocity_body_m_s))
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.velocity_earth_m_s.iter().all(|x| x.is_finite())
            && self.acceleration_body_m_s2.iter().all(|x| x.is_finite())
            && self.attitude_rate.coords.iter().all(|x| x.is_finite())
            && self
                .angular_acceleration_body_rad_s2
                .iter()
                .all(|x| x.is_finite())
            && self.motor_acceleration_rad_s2.iter().all(|x| x.is_finite())
    }
}

/// The state in the earth-frame form of equations 3.1/3.2: earth-frame velocity and Euler
/// angles instead of body velocity and quaternion. Units and frames as in [`State`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthFrameState {
    /// Position in the earth frame, m.
    pub position_m: Vector3<f64>,
    /// Velocity in the earth frame `(x_dot, y_dot, z_dot)`, m/s.
    pub velocity_earth_m_s: Vector3<f64>,
    /// Roll, pitch, yaw, rad.
    pub attitude: EulerAngles<f64>,
    /// Body rates `(p, q, r)`, rad/s.
    pub angular_velocity_body_rad_s: Vector3<f64>,
    /// Motor shaft speeds, rad/s.
    pub motor_speed_rad_s: [f64; 4],
}

impl EarthFrameState {
    /// The same state in the body-frame form.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{EulerAngles, State};
    /// let mut s = State::from_euler(EulerAngles::new(0.1, 0.2, 0.3));
    /// s.velocity_body_m_s = nalgebra::Vector3::new(1.0, 2.0, 3.0);
    /// let back = s.to_earth_frame().to_state();
    /// assert_relative_eq!(back.velocity_body_m_s, s.velocity_body_m_s, epsilon = 1e-14);
    /// ```
    pub fn to_state(&self) -> State {
        let attitude = self.attitude.to_quaternion();
        State {
            position_m: self.position_m,
            velocity_body_m_s: attitude.inverse() * self.velocity_earth_m_s,
            attitude,
            angular_velocity_body_rad_s: self.angular_velocity_body_rad_s,
            motor_speed_rad_s: self.motor_speed_rad_s,
        }
    }
}

/// Time derivative of an [`EarthFrameState`] (equation 3.2, corrected).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthFrameDerivative {
    /// `(x_dot, y_dot, z_dot)`, m/s.
    pub velocity_earth_m_s: Vector3<f64>,
    /// `(x_ddot, y_ddot, z_ddot)` (3.1 corrected), m/s^2.
    pub acceleration_earth_m_s2: Vector3<f64>,
    /// `(phi_dot, theta_dot, psi_dot) = T Omega^B` (2.7), rad/s.
    pub euler_rates_rad_s: Vector3<f64>,
    /// `dOmega^B/dt`, rad/s^2.
    pub angular_acceleration_body_rad_s2: Vector3<f64>,
    /// Motor shaft accelerations, rad/s^2.
    pub motor_acceleration_rad_s2: [f64; 4],
}

/// What drives the plant over a step (held constant over the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Input {
    /// Commanded motor shaft speeds of motors 0..3, rad/s (>= 0). The rotors produce
    /// `F_i = b Omega_i^2`, `tau_i = d Omega_i^2` (2.16, 2.17) through the allocation of 2.18,
    /// with `b`, `d` referred to the motor shaft; with a motor lag the actual speeds follow.
    MotorSpeedRadS([f64; 4]),
    /// Thrust and body torque applied directly (rotors bypassed; motor speeds held).
    Wrench(Wrench<f64>),
}

impl Input {
    /// Motor speeds for four motor commands (PWM counts, 56..=511) through the parameters'
    /// motor map.
    ///
    /// # Errors
    /// A [`MotorMapError`] when a command is not finite or outside the identified range.
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::{ArDrone, Input};
    /// let p = ArDrone::thesis();
    /// assert!(Input::from_commands(&p, [318.0; 4]).is_ok());
    /// assert!(Input::from_commands(&p, [600.0; 4]).is_err());
    /// ```
    pub fn from_commands(params: &ArDrone, commands: [f64; 4]) -> Result<Self, MotorMapError> {
        let mut w = [0.0; 4];
        for (wi, c) in w.iter_mut().zip(commands) {
            *wi = params.motor_map.motor_speed_rad_s_from_command(c)?;
        }
        Ok(Self::MotorSpeedRadS(w))
    }

    /// True when every number in the input is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Self::MotorSpeedRadS(w) => w.iter().all(|x| x.is_finite()),
            Self::Wrench(w) => w.is_finite(),
        }
    }
}
