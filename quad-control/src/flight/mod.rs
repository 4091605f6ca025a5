//! `FlightController`: the per-sample pipeline (estimation, supervisor, control, output) that
//! the simulator, the Rust user and the C ABI all call.
//!
//! One stage per file: [`config`] (the configuration and its ranges), [`io`] (what goes in and
//! out, and the check of a whole sample), [`estimation`] (the filters, one [`Estimate`] out),
//! [`supervisor`] (the mode), [`control`] (the loops), [`output`] (the motor map).

mod config;
mod control;
mod estimation;
mod io;
mod output;
mod supervisor;

pub use config::{AttitudeEstimator, FlightConfig, PositionFilterKind};
pub use control::{FlightLoops, LoopOutput};
pub use io::{
    Estimate, Faults, FlightError, FlightMode, FlightOutput, ImuSample, MAX_ACCEL_G,
    MAX_GYRO_RAD_S, MAX_HEIGHT_M, PWM_FULL_SCALE, PositionFix, Rejected, SetPoints,
};

use estimation::Estimation;
use output::MotorOutput;
use supervisor::{Command, Freshness, Mode, Plan, Supervisor};

use crate::local::LocalSetpoint;
use crate::mixer::ChannelLimits;
use crate::trajectory::TrajectorySample;
use crate::util::all_finite;

/// The per-sample flight controller: estimators, the supervisor, the global and local loops,
/// and the motor map.
///
/// Per sample ([`FlightController::step`]):
/// 1. the whole sample is checked against its documented ranges ([`ImuSample`],
///    [`SetPoints`]); a sample out of range is rejected before any stage changes;
/// 2. estimation: roll and pitch (configured [`AttitudeEstimator`]) from the gyro's Euler rates
///    (eq. 2.8) and the accelerometer tilt (4.10, 4.11), yaw integrating its Euler rate; on a new
///    height the height and its regression derivative (3 samples, 4.6); on a plausible position
///    fix the position filter (an implausible one is refused alone: `fix_rejected`);
/// 3. the supervisor ([`FlightMode`]) decides what the loops fly;
/// 4. the control stage ([`FlightLoops`]): the global loop at the rate of the fixes while
///    flying a position set point, the local loop and the mixer;
/// 5. the output: motor speeds to commands through the motor map (0..1 and 0..511).
///
/// A rejected sample changes nothing but the rejected-sample counter and the held command
/// (levelled in closed-loop flight; past `failsafe_after_rejected`, the failsafe's): see
/// [`Rejected`]. No heap, no globals: any number of controllers can run side by side.
///
/// # Example
/// ```
/// use quad_control::{FlightConfig, FlightController, FlightMode, ImuSample, SetPoints};
/// let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
/// let level = ImuSample { accel_g: [0.0, 0.0, 1.0], height_m: Some(0.3), dt_s: 0.005,
///                         ..ImuSample::default() };
/// // Height set point 0: motors off.
/// let out = fc.step(&level, &SetPoints::default(), None).unwrap();
/// assert_eq!(out.mode, FlightMode::MotorsOff);
/// assert_eq!(out.motor_pwm, [0; 4]);
/// // A height set point starts the take-off ramp at the spin-up command.
/// let sp = SetPoints { height_m: 1.0, ..SetPoints::default() };
/// let out = fc.step(&level, &sp, None).unwrap();
/// assert_eq!(out.mode, FlightMode::TakeOff);
/// assert!(out.motor_pwm.iter().all(|&p| (250..=262).contains(&p)));
/// approx::assert_relative_eq!(out.motor_fraction[0] * 511.0, out.motor_pwm[0] as f32, epsilon = 0.5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightController {
    estimation: Estimation,
    supervisor: Supervisor,
    loops: FlightLoops,
    motors: MotorOutput,
    dt_min_s: f32,
    dt_max_s: f32,
    /// What the motors were last commanded (a rejection's held level or failsafe speed
    /// included), with the limits and set points of the last accepted step.
    command: Command,
    rejected: u32,
    /// The trajectory sample of [`FlightController::track`], and whether the next step
    /// tracks it (a flag beside the sample, so that a step does not move the sample itself).
    tracking: TrajectorySample,
    tracking_given: bool,
}

impl FlightController {
    /// A controller with motors off and every estimator at rest.
    ///
    /// # Errors
    /// As [`FlightConfig::validate`].
    pub fn new(config: FlightConfig) -> Result<Self, FlightError> {
        config.validate()?;
        Ok(Self {
            estimation: Estimation::new(&config)?,
            supervisor: Supervisor::new(&config)?,
            loops: FlightLoops::new(config.local, config.global, config.fix_timeout_s)?,
            motors: MotorOutput::new(&config.motor_map)?,
            dt_min_s: config.dt_min_s,
            dt_max_s: config.dt_max_s,
            command: Command::OFF,
            rejected: 0,
            tracking: TrajectorySample::default(),
            tracking_given: false,
        })
    }

    /// Back to the state of [`FlightController::new`]: motors off, loops at rest, estimates
    /// zero, no failsafe latch. The Kalman attitude filters keep their learned gyro bias and
    /// covariance (a calibration, not flight state); rebuild with `new` to clear those too.
    pub fn reset(&mut self) {
        self.enter_motors_off(false);
        self.supervisor.clear_faults();
        self.estimation.reset();
        self.rejected = 0;
        self.tracking = TrajectorySample::default();
    }

    /// Stops the motors now (emergency), whatever the mode; estimators keep running. The next
    /// height set point `> 0` takes off again, also after a failsafe (kill clears its latch).
    pub fn kill(&mut self) {
        self.enter_motors_off(false);
    }

    /// The current mode.
    #[must_use]
    pub fn mode(&self) -> FlightMode {
        self.supervisor.mode.flight_mode()
    }

    /// The current estimate.
    #[must_use]
    pub fn estimate(&self) -> Estimate {
        *self.estimation.estimate()
    }

    /// The set points the local loop flew in the last accepted step (also
    /// [`FlightOutput::reference`]): the very [`LocalSetpoint`] passed to the height and
    /// attitude loops, not a recomputation. Frames and signs as [`SetPoints`]; m and rad.
    ///
    /// | mode | `height_m` | `roll_rad`, `pitch_rad` | `yaw_rad` |
    /// |---|---|---|---|
    /// | [`FlightMode::MotorsOff`] | 0 | 0 | 0 (no loop runs: all zero, as [`LocalSetpoint::default`]) |
    /// | [`FlightMode::TakeOff`] | the height estimate (the ramp flies the thrust; the height PID is held at the estimate) | as in flight, but zero with a position set point (the global loop runs only in flight) | the set point |
    /// | [`FlightMode::Flying`], [`FlightMode::Landing`] | the slewed height reference (climb and descent rates; toward 0 when landing) | with a position set point, the global loop's tilt reference (held between fixes, zero without a fresh fix and while landing); without one, the set points clamped to `max_tilt_setpoint_rad` | the set point |
    /// | [`FlightMode::Failsafe`] | the last flown (the open-loop descent flies no set point) | the last flown | the last flown |
    ///
    /// A rejected sample leaves it as it was, so [`Rejected::output`] repeats it.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::{FlightConfig, FlightController, ImuSample, LocalSetpoint, SetPoints};
    /// let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    /// let level = ImuSample { accel_g: [0.0, 0.0, 1.0], height_m: Some(0.3), dt_s: 0.005,
    ///                         ..ImuSample::default() };
    /// // Motors off: no set point is flown.
    /// let out = fc.step(&level, &SetPoints::default(), None).unwrap();
    /// assert_eq!(out.reference, LocalSetpoint::default());
    /// // Take-off with a 20 degree roll request: clamped to the 12 degree limit, height held at
    /// // the estimate while the ramp runs.
    /// let sp = SetPoints { height_m: 1.0, roll_rad: 20f32.to_radians(), yaw_rad: 0.5,
    ///                      ..SetPoints::default() };
    /// let out = fc.step(&level, &sp, None).unwrap();
    /// assert!(out.setpoint_clamped);
    /// assert_relative_eq!(out.reference.roll_rad, 12f32.to_radians());
    /// assert_eq!(out.reference.height_m, 0.3);
    /// assert_eq!(out.reference.yaw_rad, 0.5);
    /// assert_eq!(fc.reference(), out.reference);
    /// ```
    #[must_use]
    pub fn reference(&self) -> LocalSetpoint {
        self.command.reference
    }

    /// The output for the current state (the last command sent, a rejection's held one
    /// included, and the current estimates), with `fix_rejected`, `setpoint_clamped` and the
    /// gates' flags (`faults.height_refused`, `faults.fix_refused`) false.
    #[must_use]
    pub fn output(&self) -> FlightOutput {
        self.output_with(false, false, Faults::default())
    }

    /// The output record; `gates` brings the estimation's flags of this sample.
    fn output_with(
        &self,
        fix_rejected: bool,
        setpoint_clamped: bool,
        gates: Faults,
    ) -> FlightOutput {
        let commands = self.motors.commands(self.command.motor_speed_rad_s);
        FlightOutput {
            motor_fraction: commands.fraction,
            motor_pwm: commands.pwm,
            motor_speed_rad_s: self.command.motor_speed_rad_s,
            mode: self.mode(),
            estimate: *self.estimation.estimate(),
            reference: self.command.reference,
            limits: self.command.limits,
            fix_rejected,
            setpoint_clamped,
            rejected_in_a_row: self.rejected,
            faults: Faults {
                height_refused: gates.height_refused,
                fix_refused: gates.fix_refused,
                ..self.supervisor.faults
            },
        }
    }

    fn enter_motors_off(&mut self, latched: bool) {
        self.supervisor.mode = Mode::MotorsOff { latched };
        self.command = Command::OFF;
        self.loops.reset();
        self.tracking_given = false;
    }

    /// A moving reference for the next step only (accepted or rejected, the step consumes
    /// it; give one with every sample, as the set points): with a position set point in
    /// flight, the global loop tracks `reference`'s x and y position, velocity and
    /// acceleration with feed-forward ([`crate::GlobalController::track`]) instead of holding
    /// [`SetPoints::position_m`] still, which then only says that the position loop is on.
    /// Height and yaw still come from the [`SetPoints`]. Without a call, the step is the
    /// thesis' cascade.
    ///
    /// # Errors
    /// [`FlightError::NonFiniteSetPoint`] for a NaN or infinite x or y position, velocity or
    /// acceleration; nothing changed.
    ///
    /// # Example
    /// ```
    /// use quad_control::{FlightConfig, FlightController, TrajectorySample};
    /// let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    /// let r = TrajectorySample { position_m: [1.0, 0.0, 1.0], velocity_m_s: [0.5, 0.0, 0.0],
    ///                            ..TrajectorySample::default() };
    /// assert!(fc.track(&r).is_ok());
    /// let bad = TrajectorySample { velocity_m_s: [f32::NAN, 0.0, 0.0], ..r };
    /// assert!(fc.track(&bad).is_err());
    /// ```
    pub fn track(&mut self, reference: &TrajectorySample) -> Result<(), FlightError> {
        let [x, y, _] = reference.position_m;
        let [vx, vy, _] = reference.velocity_m_s;
        let [ax, ay, _] = reference.acceleration_m_s2;
        if !all_finite(&[x, y, vx, vy, ax, ay]) {
            return Err(FlightError::NonFiniteSetPoint);
        }
        self.tracking = *reference;
        self.tracking_given = true;
        Ok(())
    }

    /// One sample: checks, estimators, supervisor, loops, motor map. `fix` is a position fix
    /// that arrived with this sample, if any; a reference given with
    /// [`FlightController::track`] since the last step is flown, and consumed.
    ///
    /// # Errors
    /// [`Rejected`] (a sample value, dt or set point out of its documented range): no
    /// estimator or loop changed, only the rejected-sample counter, the held command
    /// (levelled in closed-loop flight) and the failsafe; the error carries the output to send
    /// (see [`Rejected`]). An implausible fix is not an error: it is refused alone
    /// ([`FlightOutput::fix_rejected`]) and the rest of the sample is used.
    #[allow(
        clippy::result_large_err,
        reason = "the rejected output is what the caller must send; on the stack, no heap"
    )]
    pub fn step(
        &mut self,
        sample: &ImuSample,
        setpoints: &SetPoints,
        fix: Option<&PositionFix>,
    ) -> Result<FlightOutput, Rejected> {
        let tracking = core::mem::replace(&mut self.tracking_given, false);
        // Every check first: a refused sample changes nothing but the rejection count.
        let plausible = match io::check_sample(sample, setpoints, fix, self.dt_min_s, self.dt_max_s)
        {
            Ok(plausible) => plausible,
            Err(error) => return Err(self.rejection(error)),
        };
        let used = match self.estimation.update(sample, plausible) {
            Ok(used) => used,
            Err(error) => return Err(self.rejection(error)),
        };
        let est = self.estimation.estimate();
        let dt = sample.dt_s;
        let k = self.loops.tilt_for_share(self.estimation.vertical_share());
        let fresh = Freshness {
            position_dt_s: used.fix_dt_s,
            height_age_s: self.estimation.height_age_s(),
        };
        match self
            .supervisor
            .plan(&mut self.loops, setpoints, est, fresh, dt, k)
        {
            Plan::Stop { latched } => self.enter_motors_off(latched),
            Plan::Fly {
                setpoints: flown,
                position_dt_s,
                thrust,
            } => {
                let out = match self.loops.fly(
                    &flown,
                    tracking.then_some(&self.tracking),
                    est,
                    position_dt_s,
                    dt,
                    k,
                    thrust,
                ) {
                    Ok(out) => out,
                    Err(error) => return Err(self.rejection(error)),
                };
                if let Err(error) = self
                    .supervisor
                    .flown(&mut self.loops, &out, thrust, est, dt)
                {
                    return Err(self.rejection(error));
                }
                self.command = Command {
                    motor_speed_rad_s: out.mix.motors,
                    limits: out.mix.limits,
                    reference: out.reference,
                };
            }
        }
        self.rejected = 0;
        let fix_rejected = used.fix_rejected || (fix.is_some() && plausible.is_none());
        let gates = Faults {
            height_refused: used.height_refused,
            fix_refused: used.fix_refused,
            ..Faults::default()
        };
        Ok(self.output_with(fix_rejected, self.supervisor.clamps(setpoints), gates))
    }

    /// Counts a sample that never reached the controller (a NULL pointer or a caught panic at
    /// the C boundary, a lost packet) exactly as a rejected one: the held command (levelled in
    /// closed-loop flight), the rejected-sample counter and the failsafe apply alike. Returns
    /// what to send to the motors.
    pub fn reject_sample(&mut self) -> FlightOutput {
        self.rejection(FlightError::MissingSample).output
    }

    /// Bookkeeping of a rejected sample (the count, the held command levelled in closed-loop
    /// flight, and the failsafe), and its output.
    fn rejection(&mut self, error: FlightError) -> Rejected {
        self.rejected = self.rejected.saturating_add(1);
        let (held_speed, stop) =
            self.supervisor
                .reject(&self.loops, self.rejected, &self.command.motor_speed_rad_s);
        if let Some(w) = held_speed {
            self.command.motor_speed_rad_s = [w; 4];
        }
        if stop {
            self.enter_motors_off(true);
        }
        Rejected {
            error,
            output: self.output(),
        }
    }

    /// The limits of the last closed-loop step.
    #[must_use]
    pub fn limits(&self) -> ChannelLimits {
        self.command.limits
    }
}
