//! The quadrotor model: Newton-Euler equations in the body frame (2.14, 2.15, 2.20, 2.21,
//! corrected), the earth-frame form (3.1, 3.2, corrected), and the fixed-step RK4 integrator.

use core::fmt;

use nalgebra::{ComplexField, Vector3};

use crate::air::AirResistance;
use crate::kernel::{self, Flat, FlatDerivative};
use crate::params::{ArDrone, ParamsError};
use crate::rotation::RotationError;
use crate::rotor::{Allocation, Wrench};
use crate::state::{EarthFrameDerivative, EarthFrameState, Input, State, StateDerivative};

mod aero;
mod step;

/// Why a step was refused or failed. The state passed in is never modified.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// The time step was not finite and positive.
    TimeStep,
    /// The input contained NaN or infinity.
    NonFiniteInput,
    /// A commanded motor speed was negative (the AR.Drone's motors do not reverse).
    NegativeMotorSpeed,
    /// The state passed in was not finite.
    NonFiniteState,
    /// The step produced a non-finite state (overflow: the motion diverged, or dt was far too
    /// large for the rates involved).
    Diverged,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::TimeStep => "time step must be finite and > 0 s",
            Self::NonFiniteInput => "input contains NaN or infinity",
            Self::NegativeMotorSpeed => "commanded motor speed is negative",
            Self::NonFiniteState => "state contains NaN or infinity",
            Self::Diverged => "integration produced a non-finite state",
        })
    }
}

impl core::error::Error for StepError {}

/// A validated parameter set with its allocation: evaluates the equations of motion and steps
/// them with RK4.
///
/// Body-frame equations (thesis 2.14, 2.15, 2.19, 2.20, 2.21, with the corrections listed in
/// `docs/errata.md`), forces and torques in the body frame (x forward, y left, z up):
///
/// ```text
/// V_a^B     = V^B - R^T W^E                                      (air-relative velocity, wind W^E)
/// f^B       = (0, 0, F) + R^T (0, 0, -m g) - diag(c) V_a^B + F_a  (thrust, gravity, drag)
/// dV^B/dt   = f^B / m - Omega x V^B                              (2.14)
/// dOmega/dt = I^-1 (tau + M_a - Omega x (I Omega))               (2.15)
/// dS^E/dt   = R V^B                                              (2.5)
/// dq/dt     = q (0, Omega) / 2                                   (2.7, as a quaternion)
/// domega_i/dt = (omega_cmd,i - omega_i) / tau_m                  (optional motor lag)
/// ```
///
/// where `R^T (0, 0, -m g) = m g (sin(theta), -cos(theta) sin(phi), -cos(theta) cos(phi))`,
/// `c` the optional linear drag ([`ArDrone::linear_drag_n_s_m`]) and `(F_a, M_a)` the rotor
/// drag, flapping moment and body drag of [`AirResistance`] ([`Model::with_air_resistance`];
/// none by default, the thesis' model).
///
/// Wind: the methods named `..._in_wind` take the wind velocity in the earth frame (m/s,
/// z up) as a separate argument, held over the step like the input; the others fly in still
/// air. Every drag term acts on the air-relative velocity `V_a`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::{ArDrone, Input, Model};
/// let model = Model::new(ArDrone::thesis()).unwrap();
/// let hover = model.hover_state();
/// let w = model.params().hover().unwrap().motor_speed_rad_s;
/// let next = model.step(&hover, &Input::MotorSpeedRadS([w; 4]), 0.01).unwrap();
/// assert_relative_eq!(next.position_m.z, 0.0, epsilon = 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    params: ArDrone,
    allocation: Allocation<f64>,
    air: AirResistance,
    /// `!air.is_zero()`: the aerodynamic terms are evaluated at all.
    air_active: bool,
}

impl Model {
    /// Validates the parameters and builds the model.
    ///
    /// # Errors
    /// The [`ParamsError`] of [`ArDrone::validate`].
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::{ArDrone, Model, ParamsError};
    /// assert!(Model::new(ArDrone::thesis()).is_ok());
    /// let bad = ArDrone { arm_length_m: f64::NAN, ..ArDrone::thesis() };
    /// assert_eq!(Model::new(bad).err(), Some(ParamsError::ArmLength));
    /// ```
    pub fn new(params: ArDrone) -> Result<Self, ParamsError> {
        let allocation = params.allocation()?;
        Ok(Self {
            params,
            allocation,
            air: AirResistance::none(),
            air_active: false,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ArDrone {
        &self.params
    }

    /// The allocation (motor shaft speeds squared to thrust and torques).
    pub fn allocation(&self) -> &Allocation<f64> {
        &self.allocation
    }

    /// Hovering at the origin: level, at rest, motors at the hover speed. If the hover speed
    /// is outside the motor map the motors are still set to the speed that balances gravity.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{ArDrone, Model};
    /// let m = Model::new(ArDrone::thesis()).unwrap();
    /// assert_relative_eq!(m.hover_state().motor_speed_rad_s[0], 3054.4, epsilon = 0.1);
    /// ```
    pub fn hover_state(&self) -> State {
        let w = ComplexField::sqrt(
            self.params.mass_kg * self.params.gravity_m_s2
                / (4.0 * self.allocation.thrust_coefficient()),
        );
        State {
            motor_speed_rad_s: [w; 4],
            ..State::default()
        }
    }

    /// The motor speeds that act on the body: the state's with a motor lag, else the command.
    pub(crate) fn acting_speeds(&self, state: &State, commanded: &[f64; 4]) -> [f64; 4] {
        if self.params.motor_time_constant_s.is_some() {
            state.motor_speed_rad_s
        } else {
            *commanded
        }
    }

    /// Thrust and body torque acting in `state` under `input` (2.16 to 2.18).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{ArDrone, Input, Model};
    /// let m = Model::new(ArDrone::thesis()).unwrap();
    /// let s = m.hover_state();
    /// let w = m.wrench(&s, &Input::MotorSpeedRadS(s.motor_speed_rad_s));
    /// assert_relative_eq!(w.thrust_n, 0.4305 * 9.81, max_relative = 1e-14);
    /// ```
    pub fn wrench(&self, state: &State, input: &Input) -> Wrench<f64> {
        match input {
            Input::MotorSpeedRadS(cmd) => self
                .allocation
                .wrench_from_speed(&self.acting_speeds(state, cmd)),
            Input::Wrench(w) => *w,
        }
    }

    fn motor_acceleration(&self, state: &State, input: &Input) -> [f64; 4] {
        match (input, self.params.motor_time_constant_s) {
            (Input::MotorSpeedRadS(cmd), Some(tau)) => {
                let mut a = [0.0; 4];
                for i in 0..4 {
                    a[i] = (cmd[i] - state.motor_speed_rad_s[i]) / tau;
                }
                a
            }
            _ => [0.0; 4],
        }
    }

    /// Body-frame drag force `-diag(c) V^B`, N (zero when off).
    fn drag_body_n(&self, velocity_body_m_s: &Vector3<f64>) -> Vector3<f64> {
        match self.params.linear_drag_n_s_m {
            Some(c) => -c.component_mul(velocity_body_m_s),
            None => Vector3::zeros(),
        }
    }

    /// Angular acceleration `I^-1 (tau - Omega x I Omega)` (2.15 corrected, 2.20), rad/s^2.
    fn angular_acceleration(&self, omega: &Vector3<f64>, torque: &Vector3<f64>) -> Vector3<f64> {
        let i = &self.params.inertia_kg_m2;
        let h = i.component_mul(omega);
        (torque - omega.cross(&h)).component_div(i)
    }

    /// Specific force in the body frame, `(thrust + drag) / m` (what an ideal accelerometer at
    /// the centre of mass measures: acceleration minus gravity, resolved in the body frame),
    /// m/s^2, in still air ([`Model::specific_force_body_in_wind`] in wind). Level hover reads
    /// `(0, 0, +g)`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{ArDrone, Input, Model};
    /// let model = Model::new(ArDrone::thesis()).unwrap();
    /// let s = model.hover_state();
    /// let f = model.specific_force_body(&s, &Input::MotorSpeedRadS(s.motor_speed_rad_s));
    /// assert_relative_eq!(f.z, 9.81, max_relative = 1e-12);
    /// ```
    pub fn specific_force_body(&self, state: &State, input: &Input) -> Vector3<f64> {
        self.specific_force_body_in_wind(state, input, &Vector3::zeros())
    }

    /// Specific force in the body frame (as [`Model::specific_force_body`]) in the wind
    /// `wind_earth_m_s` (m/s, earth frame): thrust, linear drag and [`AirResistance`] force over
    /// the mass, m/s^2. The rotor drag is what a correct accelerometer reads of the horizontal
    /// motion (thesis 4.2): `-mu S v_x / m` on body x.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use nalgebra::Vector3;
    /// use quad_dynamics::{AirResistance, ArDrone, Input, Model};
    /// let air = AirResistance::ar_drone_estimate();
    /// let m = Model::new(ArDrone::thesis()).unwrap().with_air_resistance(air).unwrap();
    /// let mut s = m.hover_state();
    /// s.velocity_body_m_s.x = 1.0;
    /// let u = Input::MotorSpeedRadS(s.motor_speed_rad_s);
    /// let f = m.specific_force_body_in_wind(&s, &u, &Vector3::zeros());
    /// let sum: f64 = s.motor_speed_rad_s.iter().sum();
    /// assert_relative_eq!(f.x, -air.rotor_drag_x_n_s2_per_m_rad * sum / 0.4305, max_relative = 1e-12);
    /// ```
    pub fn specific_force_body_in_wind(
        &self,
        state: &State,
        input: &Input,
        wind_earth_m_s: &Vector3<f64>,
    ) -> Vector3<f64> {
        let wrench = self.wrench(state, input);
        let v_air = self.air_velocity_body_m_s(state, wind_earth_m_s);
        let mut f = Vector3::new(0.0, 0.0, wrench.thrust_n) + self.drag_body_n(&v_air);
        if self.air_active {
            f += self.aero_wrench_at(state, input, &v_air).force_n;
        }
        f / self.params.mass_kg
    }

    /// The state derivative `x_dot = f(x, u)` of the body-frame equations (see the type's
    /// doc) in still air, for users who bring their own integrator. Allocation-free. A non-finite state or
    /// input gives a non-finite derivative ([`StateDerivative::is_finite`]); nothing panics.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{ArDrone, EulerAngles, Input, Model, State, Wrench};
    /// let m = Model::new(ArDrone::thesis()).unwrap();
    /// // Free fall while rolled 90 degrees: gravity points along body +y.
    /// let s = State::from_euler(EulerAngles::new(core::f64::consts::FRAC_PI_2, 0.0, 0.0));
    /// let d = m.derivative(&s, &Input::Wrench(Wrench::zero()));
    /// assert_relative_eq!(d.acceleration_body_m_s2, nalgebra::Vector3::new(0.0, -9.81, 0.0), epsilon = 1e-14);
    /// ```
    pub fn derivative(&self, state: &State, input: &Input) -> StateDerivative {
        self.derivative_in_wind(state, input, &Vector3::zeros())
    }

    /// The state derivative (as [`Model::derivative`]) in the wind `wind_earth_m_s` (m/s,
    /// earth frame): every drag term acts on the air-relative velocity.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use nalgebra::Vector3;
    /// use quad_dynamics::{AirResistance, ArDrone, Input, Model};
    /// let m = Model::new(ArDrone::thesis()).unwrap()
    ///     .with_air_resistance(AirResistance::ar_drone_estimate()).unwrap();
    /// let s = m.hover_state();
    /// let u = Input::MotorSpeedRadS(s.motor_speed_rad_s);
    /// // A wind toward +x pushes the hovering drone toward +x ...
    /// let d = m.derivative_in_wind(&s, &u, &Vector3::new(1.0, 0.0, 0.0));
    /// assert!(d.acceleration_body_m_s2.x > 0.0);
    /// // ... and flying at 1 m/s with the wind is flying in still air.
    /// let mut moving = s;
    /// moving.velocity_body_m_s.x = 1.0;
    /// let e = m.derivative_in_wind(&moving, &u, &Vector3::new(1.0, 0.0, 0.0));
    /// assert_relative_eq!(e.acceleration_body_m_s2.x, 0.0, epsilon = 1e-12);
    /// ```
    pub fn derivative_in_wind(
        &self,
        state: &State,
        input: &Input,
        wind_earth_m_s: &Vector3<f64>,
    ) -> StateDerivative {
        let drive = self.drive(state, input);
        self.derivative_driven(state, &drive, wind_earth_m_s)
    }

    /// What the rotors give in `state` under `input`: the wrench, the summed rotor speed of the
    /// air resistance, and the motor accelerations.
    fn drive(&self, state: &State, input: &Input) -> Drive {
        Drive {
            wrench: self.wrench(state, input),
            rotor_speed_sum_rad_s: if self.air_active {
                self.rotor_speed_sum(state, input)
            } else {
                0.0
            },
            motor_acceleration_rad_s2: self.motor_acceleration(state, input),
        }
    }

    /// The body-frame equations for a given drive (see [`Model::derivative_in_wind`]).
    fn derivative_driven(
        &self,
        state: &State,
        drive: &Drive,
        wind_earth_m_s: &Vector3<f64>,
    ) -> StateDerivative {
        let wind = Air::of(wind_earth_m_s);
        let s = Flat::of(state);
        match (self.air_active, wind.still) {
            (true, true) => self.flat_derivative::<true, true>(&s, drive, &wind),
            (true, false) => self.flat_derivative::<true, false>(&s, drive, &wind),
            (false, true) => self.flat_derivative::<false, true>(&s, drive, &wind),
            (false, false) => self.flat_derivative::<false, false>(&s, drive, &wind),
        }
        .derivative()
    }

    /// The body-frame equations on plain numbers (see the type's doc, and [`crate::kernel`]
    /// for why): the operations of the vector form, in its order. `AIR` is
    /// `self.air_active`, `STILL` is `wind.still`: fixed for a whole step, so each combination
    /// is compiled without the branches.
    #[inline(always)]
    fn flat_derivative<const AIR: bool, const STILL: bool>(
        &self,
        s: &Flat,
        drive: &Drive,
        wind: &Air,
    ) -> FlatDerivative {
        let p = &self.params;
        let mut torque = kernel::v3(&drive.wrench.torque_n_m);
        let v = &s.velocity;
        let omega = &s.rate;
        let q = &s.attitude;
        // Gravity resolved in the body frame: R^T (0, 0, -g) (2.19 corrected).
        let gravity_body = kernel::rotate_back(q, &[0.0, 0.0, -p.gravity_m_s2]);
        // V_a = V^B - R^T W^E; exactly V^B in still air.
        let v_air = if STILL {
            *v
        } else {
            let w = kernel::rotate_back(q, &wind.earth_m_s);
            [v[0] - w[0], v[1] - w[1], v[2] - w[2]]
        };
        let mut force_body = [0.0, 0.0, drive.wrench.thrust_n];
        // Adding the zero of "no linear drag" changes no bit of the thrust (never -0): skip it.
        if let Some(c) = &p.linear_drag_n_s_m {
            // -diag(c) V_a
            let drag = [-(c.x * v_air[0]), -(c.y * v_air[1]), -(c.z * v_air[2])];
            for (f, d) in force_body.iter_mut().zip(drag) {
                *f += d;
            }
        }
        if AIR {
            let (force, moment) = kernel::aero(&self.air, &v_air, drive.rotor_speed_sum_rad_s);
            for i in 0..3 {
                force_body[i] += force[i];
                torque[i] += moment[i];
            }
        }
        // 2.14: m (dV/dt + Omega x V) = f.
        let coriolis = kernel::cross(omega, v);
        let mut acceleration = [0.0; 3];
        for i in 0..3 {
            acceleration[i] = force_body[i] / p.mass_kg + gravity_body[i] - coriolis[i];
        }
        // 2.15: I^-1 (tau - Omega x I Omega).
        let inertia = kernel::v3(&p.inertia_kg_m2);
        let h = [
            inertia[0] * omega[0],
            inertia[1] * omega[1],
            inertia[2] * omega[2],
        ];
        let gyroscopic = kernel::cross(omega, &h);
        let mut angular_acceleration = [0.0; 3];
        for i in 0..3 {
            angular_acceleration[i] = (torque[i] - gyroscopic[i]) / inertia[i];
        }
        FlatDerivative {
            velocity_earth: kernel::rotate(q, v),
            acceleration,
            attitude_rate: kernel::attitude_rate(q, omega),
            angular_acceleration,
            motor_acceleration: drive.motor_acceleration_rad_s2,
        }
    }

    /// The earth-frame form (equation 3.2, corrected): earth-frame acceleration from 3.1,
    ///
    /// ```text
    /// x_ddot = (sin psi sin phi + cos psi sin theta cos phi) F/m
    /// y_ddot = (-cos psi sin phi + sin psi sin theta cos phi) F/m
    /// z_ddot = -g + cos theta cos phi F/m
    /// ```
    /// (plus `R (-diag(c) V^B + F_a) / m` with drag, in still air), Euler rates `T Omega` (2.7, 2.8), and the
    /// rotational equations as in the body frame. In 3.1 the Coriolis term is not neglected: it
    /// cancels exactly, since `R_dot V^B = R (Omega x V^B)`.
    ///
    /// # Errors
    /// [`RotationError::GimbalLock`] at pitch = +-90 degrees, where T is singular;
    /// [`RotationError::NonFinite`] for non-finite angles.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{ArDrone, EulerAngles, Input, Model, State};
    /// let model = Model::new(ArDrone::thesis()).unwrap();
    /// let s = State::from_euler(EulerAngles::new(0.0, 0.2, 0.0));
    /// let hover_w = model.params().hover().unwrap().motor_speed_rad_s;
    /// let d = model.earth_frame_derivative(&s.to_earth_frame(), &Input::MotorSpeedRadS([hover_w; 4])).unwrap();
    /// // Positive pitch tilts the thrust forward: accelerate toward +x.
    /// assert_relative_eq!(d.acceleration_earth_m_s2.x, 9.81 * 0.2_f64.sin(), max_relative = 1e-12);
    /// ```
    pub fn earth_frame_derivative(
        &self,
        state: &EarthFrameState,
        input: &Input,
    ) -> Result<EarthFrameDerivative, RotationError> {
        let p = &self.params;
        let a = &state.attitude;
        let t = a.euler_rate_matrix()?;
        let r = a.rotation_matrix();
        let body = State {
            position_m: state.position_m,
            velocity_body_m_s: r.transpose() * state.velocity_earth_m_s,
            attitude: a.to_quaternion(),
            angular_velocity_body_rad_s: state.angular_velocity_body_rad_s,
            motor_speed_rad_s: state.motor_speed_rad_s,
        };
        let mut wrench = self.wrench(&body, input);
        let mut drag_body = self.drag_body_n(&body.velocity_body_m_s);
        if self.air_active {
            let aero = self.aero_wrench_at(&body, input, &body.velocity_body_m_s);
            drag_body += aero.force_n;
            wrench.torque_n_m += aero.moment_n_m;
        }
        let f_m = wrench.thrust_n / p.mass_kg;
        let (sf, cf) = ComplexField::sin_cos(a.roll);
        let (st, ct) = ComplexField::sin_cos(a.pitch);
        let (sp, cp) = ComplexField::sin_cos(a.yaw);
        let drag_earth = r * drag_body / p.mass_kg;
        let acceleration_earth_m_s2 = Vector3::new(
            (sp * sf + cp * st * cf) * f_m,
            (-cp * sf + sp * st * cf) * f_m,
            -p.gravity_m_s2 + ct * cf * f_m,
        ) + drag_earth;
        Ok(EarthFrameDerivative {
            velocity_earth_m_s: state.velocity_earth_m_s,
            acceleration_earth_m_s2,
            euler_rates_rad_s: t * state.angular_velocity_body_rad_s,
            angular_acceleration_body_rad_s2: self
                .angular_acceleration(&state.angular_velocity_body_rad_s, &wrench.torque_n_m),
            motor_acceleration_rad_s2: self.motor_acceleration(&body, input),
        })
    }
}

/// The wind of a step as the kernel takes it, and whether it is still air (then the
/// air-relative velocity is the body velocity itself, as [`Model::air_velocity_body_m_s`]).
struct Air {
    earth_m_s: kernel::V3,
    still: bool,
}

impl Air {
    #[inline(always)]
    fn of(wind_earth_m_s: &Vector3<f64>) -> Self {
        Self {
            earth_m_s: kernel::v3(wind_earth_m_s),
            still: *wind_earth_m_s == Vector3::zeros(),
        }
    }
}

/// The rotors' contribution to the equations of motion in one state.
#[derive(Clone, Copy)]
struct Drive {
    wrench: Wrench<f64>,
    rotor_speed_sum_rad_s: f64,
    motor_acceleration_rad_s2: [f64; 4],
}

#[cfg(test)]
mod tests;
