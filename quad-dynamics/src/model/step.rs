//! The fixed-step RK4 integrator of [`Model`]: checked steps, in wind, in place.

use nalgebra::Vector3;

use super::{Air, Drive, Model, StepError};
use crate::kernel::{Flat, FlatDerivative};
use crate::state::{Input, State};

impl Model {
    /// One classical fourth-order Runge-Kutta step of length `dt` (s) with the input held
    /// constant over the step: `state, input, dt -> state`. Allocation-free. The quaternion is
    /// renormalised at each stage and at the end; without a motor lag the returned motor
    /// speeds are the commanded ones.
    ///
    /// Accuracy: local error O(dt^5), global O(dt^4). For the AR.Drone, dt = 1e-3 s keeps a
    /// 10 rad/s tumble's energy and angular momentum to 1e-6 over 10 s (see the tests).
    ///
    /// # Errors
    /// [`StepError`] for a bad dt, input or state, and [`StepError::Diverged`] when the result
    /// is not finite. The input state is never modified.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{ArDrone, Input, Model, State, StepError, Wrench};
    /// let model = Model::new(ArDrone::thesis()).unwrap();
    /// let fall = Input::Wrench(Wrench::zero());
    /// let s = model.step(&State::default(), &fall, 0.5).unwrap();
    /// assert_relative_eq!(s.position_m.z, -0.5 * 9.81 * 0.25, epsilon = 1e-12);
    /// assert_eq!(model.step(&s, &fall, -1.0), Err(StepError::TimeStep));
    /// ```
    pub fn step(&self, state: &State, input: &Input, dt: f64) -> Result<State, StepError> {
        self.step_in_wind(state, input, &Vector3::zeros(), dt)
    }

    /// One RK4 step (as [`Model::step`]) in the wind `wind_earth_m_s` (m/s, earth frame), held
    /// constant over the step like the input.
    ///
    /// # Errors
    /// As [`Model::step`]; a non-finite wind is [`StepError::NonFiniteInput`].
    ///
    /// # Example
    /// ```
    /// use nalgebra::Vector3;
    /// use quad_dynamics::{AirResistance, ArDrone, Input, Model};
    /// let m = Model::new(ArDrone::thesis()).unwrap()
    ///     .with_air_resistance(AirResistance::ar_drone_estimate()).unwrap();
    /// let mut s = m.hover_state();
    /// let u = Input::MotorSpeedRadS(s.motor_speed_rad_s);
    /// for _ in 0..1000 {
    ///     s = m.step_in_wind(&s, &u, &Vector3::new(3.0, 0.0, 0.0), 1e-3).unwrap();
    /// }
    /// assert!(s.velocity_earth_m_s().x > 0.0); // carried downwind
    /// ```
    pub fn step_in_wind(
        &self,
        state: &State,
        input: &Input,
        wind_earth_m_s: &Vector3<f64>,
        dt: f64,
    ) -> Result<State, StepError> {
        let mut next = *state;
        self.advance_in_wind(&mut next, input, wind_earth_m_s, dt)?;
        Ok(next)
    }

    /// [`Model::step_in_wind`] in place: `state` becomes the state one RK4 step later (the same
    /// numbers), for a simulator that keeps its state in one place instead of copying it out
    /// of a result at every tick.
    ///
    /// # Errors
    /// As [`Model::step_in_wind`]; `state` is then unchanged.
    ///
    /// # Example
    /// ```
    /// use nalgebra::Vector3;
    /// use quad_dynamics::{ArDrone, Input, Model};
    /// let m = Model::new(ArDrone::thesis()).unwrap();
    /// let s = m.hover_state();
    /// let u = Input::MotorSpeedRadS([3100.0; 4]);
    /// let mut t = s;
    /// m.advance_in_wind(&mut t, &u, &Vector3::zeros(), 1e-3).unwrap();
    /// assert_eq!(Ok(t), m.step(&s, &u, 1e-3));
    /// assert!(m.advance_in_wind(&mut t, &u, &Vector3::zeros(), -1.0).is_err());
    /// assert_eq!(Ok(t), m.step(&s, &u, 1e-3));
    /// ```
    pub fn advance_in_wind(
        &self,
        state: &mut State,
        input: &Input,
        wind_earth_m_s: &Vector3<f64>,
        dt: f64,
    ) -> Result<(), StepError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::TimeStep);
        }
        if !input.is_finite() || !wind_earth_m_s.iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFiniteInput);
        }
        if let Input::MotorSpeedRadS(w) = input
            && w.iter().any(|&x| x < 0.0)
        {
            return Err(StepError::NegativeMotorSpeed);
        }
        // A non-finite state is found after the step, where it shows in the result (NaN and
        // infinity propagate through every stage), so that the finite states a simulation
        // feeds back are checked once, not twice. Only the motor speeds do not propagate
        // without a motor lag (the result takes the command): check them now.
        if !state.motor_speed_rad_s.iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFiniteState);
        }
        let wind = Air::of(wind_earth_m_s);
        // Without a motor lag (or under a wrench) the rotors' drive is the same at every stage:
        // evaluate it once (the same numbers, bit for bit).
        let lagged = matches!(input, Input::MotorSpeedRadS(_))
            && self.params.motor_time_constant_s.is_some();
        let fixed = self.drive(state, input);
        let s1 = Flat::of(state);
        let next = match (lagged, self.air_active, wind.still) {
            (false, true, true) => self.rk4::<false, true, true>(&s1, input, &fixed, &wind, dt),
            (false, true, false) => self.rk4::<false, true, false>(&s1, input, &fixed, &wind, dt),
            (false, false, true) => self.rk4::<false, false, true>(&s1, input, &fixed, &wind, dt),
            (false, false, false) => self.rk4::<false, false, false>(&s1, input, &fixed, &wind, dt),
            (true, true, true) => self.rk4::<true, true, true>(&s1, input, &fixed, &wind, dt),
            (true, true, false) => self.rk4::<true, true, false>(&s1, input, &fixed, &wind, dt),
            (true, false, true) => self.rk4::<true, false, true>(&s1, input, &fixed, &wind, dt),
            (true, false, false) => self.rk4::<true, false, false>(&s1, input, &fixed, &wind, dt),
        };
        if next.is_finite() {
            next.write_to(state);
            Ok(())
        } else if !state.is_finite() {
            Err(StepError::NonFiniteState)
        } else {
            Err(StepError::Diverged)
        }
    }

    /// The four RK4 stages from `s1` and the weighted step, for one combination of motor lag
    /// (`LAGGED`: the stages' drive is their own, else `fixed`), air resistance and still air.
    #[inline(always)]
    fn rk4<const LAGGED: bool, const AIR: bool, const STILL: bool>(
        &self,
        s1: &Flat,
        input: &Input,
        fixed: &Drive,
        wind: &Air,
        dt: f64,
    ) -> Flat {
        let stage = |s: &Flat| {
            if LAGGED {
                self.drive(&s.state(), input)
            } else {
                *fixed
            }
        };
        let k1 = self.flat_derivative::<AIR, STILL>(s1, fixed, wind);
        let s2 = s1.advanced(&k1, 0.5 * dt);
        let k2 = self.flat_derivative::<AIR, STILL>(&s2, &stage(&s2), wind);
        let s3 = s1.advanced(&k2, 0.5 * dt);
        let k3 = self.flat_derivative::<AIR, STILL>(&s3, &stage(&s3), wind);
        let s4 = s1.advanced(&k3, dt);
        let k4 = self.flat_derivative::<AIR, STILL>(&s4, &stage(&s4), wind);
        let k = FlatDerivative::rk4_weighted(&k1, &k2, &k3, &k4);
        let mut next = s1.advanced(&k, dt);
        if !LAGGED
            && self.params.motor_time_constant_s.is_none()
            && let Input::MotorSpeedRadS(w) = input
        {
            next.motor = *w;
        }
        next
    }
}
