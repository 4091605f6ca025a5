//! The supervisor: the flight mode, carrying its own data, and what the loops fly in it (the
//! take-off ramp, the slewed height reference, the landing, the failsafe).

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use super::config::FlightConfig;
use super::control::{FlightLoops, LoopOutput};
use super::io::{Estimate, Faults, FlightError, FlightMode, SetPoints};
use crate::Limit;
use crate::local::LocalSetpoint;
use crate::mixer::{ChannelCommand, ChannelLimits};
use crate::util::clamp_ordered;

/// The mode and its data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Mode {
    /// Motors stopped. `latched`: a failsafe ended here, and a take-off waits for a height set
    /// point `<= 0` first (or [`crate::FlightController::kill`], or a reset).
    MotorsOff { latched: bool },
    /// The open-loop thrust ramp, `ramp` its progress 0..1.
    TakeOff { ramp: f32 },
    /// Closed loop toward the height reference, which slews toward the set point.
    Flying { height_ref_m: f32 },
    /// Closed-loop descent; `latched`: after a failsafe, positive set points do not interrupt
    /// it.
    Landing { height_ref_m: f32, latched: bool },
    /// Open-loop descent for `elapsed_s` so far (counted in the nominal period per rejected
    /// sample).
    Failsafe { elapsed_s: f32 },
}

impl Mode {
    pub(super) fn flight_mode(&self) -> FlightMode {
        match self {
            Mode::MotorsOff { .. } => FlightMode::MotorsOff,
            Mode::TakeOff { .. } => FlightMode::TakeOff,
            Mode::Flying { .. } => FlightMode::Flying,
            Mode::Landing { .. } => FlightMode::Landing,
            Mode::Failsafe { .. } => FlightMode::Failsafe,
        }
    }
}

/// What the supervisor has the loops do in one accepted sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Plan {
    /// The motors stop (the mode is motors off, `latched` after a failsafe).
    Stop { latched: bool },
    /// The loops fly these set points; `thrust` is the take-off ramp's thrust channel, flown
    /// instead of the height loop's.
    Fly {
        setpoints: SetPoints,
        position_dt_s: Option<f32>,
        thrust: Option<f32>,
    },
}

/// What a mode commands the motors, for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Command {
    pub(super) motor_speed_rad_s: [f32; 4],
    pub(super) limits: ChannelLimits,
    pub(super) reference: LocalSetpoint,
}

impl Command {
    /// Motors off: no loop runs, so no limits and no set points.
    pub(super) const OFF: Self = Self {
        motor_speed_rad_s: [0.0; 4],
        limits: ChannelLimits {
            thrust: crate::Limit::Free,
            roll: crate::Limit::Free,
            pitch: crate::Limit::Free,
            yaw: crate::Limit::Free,
        },
        reference: LocalSetpoint {
            height_m: 0.0,
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: 0.0,
        },
    };
}

/// The mode and the limits and rates of [`FlightConfig`] it applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Supervisor {
    pub(super) mode: Mode,
    nominal_dt_s: f32,
    max_tilt_setpoint_rad: f32,
    height_min_m: f32,
    height_max_m: f32,
    takeoff_ramp_s: f32,
    climb_rate_m_s: f32,
    descent_rate_m_s: f32,
    landing_cutoff_m: f32,
    failsafe_after_rejected: u32,
    failsafe_thrust_fraction: f32,
    failsafe_descent_s: f32,
    /// Motor speed of `spin_up_command`, rad/s.
    spin_up_speed_rad_s: f32,
    height_timeout_s: f32,
    fix_timeout_s: f32,
    stale_hold_s: f32,
    motor_fault_attitude_error_rad: f32,
    motor_fault_s: f32,
    motor_fault_cutoff_m: f32,
    /// How long the attitude error and the mixer's limits have persisted together, s.
    motor_fault_clock_s: f32,
    /// A motor fault was detected (latched until the next take-off).
    motor_fault: bool,
    /// The stale-sensor and motor-fault flags of the last plan (the gates' are the
    /// estimation's).
    pub(super) faults: Faults,
}

/// The sensors' freshness, from the estimation stage, for [`Supervisor::plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Freshness {
    /// The sample brought a fix the filter used: the time since the previous one, s.
    pub(super) position_dt_s: Option<f32>,
    /// Time since the last accepted height, s (infinite before the first).
    pub(super) height_age_s: f32,
}

impl Supervisor {
    pub(super) fn new(c: &FlightConfig) -> Result<Self, FlightError> {
        let spin_up_speed_rad_s = c
            .motor_map
            .saturating_motor_speed_rad_s_from_command(c.spin_up_command)
            .map_err(|_| FlightError::InvalidConfig { field: "motor_map" })?
            .0;
        Ok(Self {
            mode: Mode::MotorsOff { latched: false },
            nominal_dt_s: c.nominal_dt_s,
            max_tilt_setpoint_rad: c.max_tilt_setpoint_rad,
            height_min_m: c.height_min_m,
            height_max_m: c.height_max_m,
            takeoff_ramp_s: c.takeoff_ramp_s,
            climb_rate_m_s: c.climb_rate_m_s,
            descent_rate_m_s: c.descent_rate_m_s,
            landing_cutoff_m: c.landing_cutoff_m,
            failsafe_after_rejected: c.failsafe_after_rejected,
            failsafe_thrust_fraction: c.failsafe_thrust_fraction,
            failsafe_descent_s: c.failsafe_descent_s,
            spin_up_speed_rad_s,
            height_timeout_s: c.height_timeout_s,
            fix_timeout_s: c.fix_timeout_s,
            stale_hold_s: c.stale_hold_s,
            motor_fault_attitude_error_rad: c.motor_fault_attitude_error_rad,
            motor_fault_s: c.motor_fault_s,
            motor_fault_cutoff_m: c.motor_fault_cutoff_m,
            motor_fault_clock_s: 0.0,
            motor_fault: false,
            faults: Faults::default(),
        })
    }

    /// No fault latched or reported (a reset).
    pub(super) fn clear_faults(&mut self) {
        self.motor_fault = false;
        self.motor_fault_clock_s = 0.0;
        self.faults = Faults::default();
    }

    /// `true` if these (checked) set points are clamped: a negative height (flown as 0, motors
    /// off), a positive height outside `[height_min_m, height_max_m]`, or, without a position set point, a roll or pitch beyond
    /// `max_tilt_setpoint_rad`.
    pub(super) fn clamps(&self, sp: &SetPoints) -> bool {
        let lim = self.max_tilt_setpoint_rad;
        let h = sp.height_m;
        h < 0.0
            || (h > 0.0 && (h < self.height_min_m || h > self.height_max_m))
            || (sp.position_m.is_none() && (sp.roll_rad.abs() > lim || sp.pitch_rad.abs() > lim))
    }

    /// What the loops fly in the current mode toward the height reference `height_m`: the
    /// user's roll and pitch clamped, or the position set point while flying (level with one
    /// in the other modes, where the global loop does not run).
    fn loop_setpoints(&self, sp: &SetPoints, height_m: f32) -> SetPoints {
        let lim = self.max_tilt_setpoint_rad;
        let flying = matches!(self.mode, Mode::Flying { .. });
        let (roll_rad, pitch_rad, position_m) = match sp.position_m {
            None => (
                clamp_ordered(sp.roll_rad, -lim, lim),
                clamp_ordered(sp.pitch_rad, -lim, lim),
                None,
            ),
            Some(p) if flying => (0.0, 0.0, Some(p)),
            Some(_) => (0.0, 0.0, None),
        };
        SetPoints {
            height_m,
            roll_rad,
            pitch_rad,
            yaw_rad: sp.yaw_rad,
            position_m,
        }
    }

    /// `from` moved toward `target` within the climb and descent rates.
    fn slew(&self, from: f32, target: f32, dt: f32) -> f32 {
        from + clamp_ordered(
            target - from,
            -self.descent_rate_m_s * dt,
            self.climb_rate_m_s * dt,
        )
    }

    /// One accepted sample: the mode's transition and what the loops are to fly (checked
    /// inputs; `k` the estimate's tilt factor, `fresh` the sensors' freshness).
    /// [`Plan::Stop`]: the mode is now motors off. Starting a take-off resets the loops; after
    /// they flew the plan, [`Supervisor::flown`] ends it.
    ///
    /// In closed-loop flight (flying, landing) the faults come first (see [`Faults`]): a motor
    /// fault lands giving up yaw (motors off below `motor_fault_cutoff_m`); a stale height
    /// holds the hover thrust for `stale_hold_s`, then descends at `failsafe_thrust_fraction`
    /// of it for `failsafe_descent_s`, then stops; a lost position (a fix seen, then none for
    /// `fix_timeout_s + stale_hold_s` while a position set point is flown) lands. A descent
    /// is a landing that positive set points do not interrupt.
    #[inline]
    pub(super) fn plan(
        &mut self,
        loops: &mut FlightLoops,
        sp: &SetPoints,
        est: &Estimate,
        fresh: Freshness,
        dt: f32,
        k: f32,
    ) -> Plan {
        let wants_flight = sp.height_m > 0.0;
        if let Mode::MotorsOff { latched } = self.mode {
            if !wants_flight || latched {
                let latched = latched && wants_flight;
                self.mode = Mode::MotorsOff { latched };
                self.faults = Faults {
                    motor_fault: self.motor_fault,
                    ..Faults::default()
                };
                return Plan::Stop { latched };
            }
            self.mode = Mode::TakeOff { ramp: 0.0 };
            loops.reset();
            self.motor_fault = false;
            self.motor_fault_clock_s = 0.0;
        }
        if let Mode::Failsafe { .. } = self.mode {
            // Valid data again: land under closed-loop control, whatever the set point.
            self.mode = Mode::Landing {
                height_ref_m: est.height_m,
                latched: true,
            };
        }
        // How long each sensor has been stale (negative: fresh); a position only with a
        // position set point, and lost only once a fix was seen.
        let closed_loop = matches!(self.mode, Mode::Flying { .. } | Mode::Landing { .. });
        let height_over_s = fresh.height_age_s - self.height_timeout_s;
        let fix_over_s = match sp.position_m {
            Some(_) => est.fix_age_s - self.fix_timeout_s,
            None => -1.0,
        };
        self.faults = Faults {
            height_stale: closed_loop && height_over_s > 0.0,
            position_stale: closed_loop && fix_over_s > 0.0,
            motor_fault: self.motor_fault,
            ..Faults::default()
        };
        let lost_fix = fix_over_s > self.stale_hold_s && est.fix_age_s.is_finite();
        if closed_loop && (self.motor_fault || height_over_s > self.stale_hold_s || lost_fix) {
            self.faults.descending = true;
            if let Mode::Flying { height_ref_m } | Mode::Landing { height_ref_m, .. } = self.mode {
                self.mode = Mode::Landing {
                    height_ref_m,
                    latched: true,
                };
            }
            let ground = self.motor_fault && est.height_m < self.motor_fault_cutoff_m;
            if ground || height_over_s > self.stale_hold_s + self.failsafe_descent_s {
                self.mode = Mode::MotorsOff { latched: true };
            }
        }
        let mut plan = self.mode_plan(loops, sp, est, fresh.position_dt_s, dt, k);
        if let Plan::Stop { .. } = plan {
            // Motors off: only the latched motor fault is left to report.
            self.faults = Faults {
                motor_fault: self.motor_fault,
                ..Faults::default()
            };
        }
        let degraded = closed_loop && (self.motor_fault || height_over_s > 0.0);
        if let (
            true,
            Plan::Fly {
                setpoints, thrust, ..
            },
        ) = (degraded, &mut plan)
        {
            if self.motor_fault {
                // Yaw given up: no yaw error, so the mixer's authority goes to roll, pitch and
                // thrust (it drops yaw first anyway).
                setpoints.yaw_rad = est.yaw_rad;
            }
            if height_over_s > 0.0 {
                let share = if height_over_s > self.stale_hold_s {
                    self.failsafe_thrust_fraction.sqrt()
                } else {
                    1.0
                };
                let w = loops.hover_speed_rad_s() * share;
                *thrust = Some(loops.thrust_channel_for_speed(w) * k);
                // The height loop is held at the estimate (as in the take-off ramp), so that
                // it takes over from zero error when the height comes back.
                setpoints.height_m = est.height_m;
                if let Mode::Flying { height_ref_m } | Mode::Landing { height_ref_m, .. } =
                    &mut self.mode
                {
                    *height_ref_m = est.height_m;
                }
            }
        }
        plan
    }

    /// The plan of the mode as it is after the faults (see [`Supervisor::plan`]).
    #[inline]
    fn mode_plan(
        &mut self,
        loops: &mut FlightLoops,
        sp: &SetPoints,
        est: &Estimate,
        position_dt_s: Option<f32>,
        dt: f32,
        k: f32,
    ) -> Plan {
        let wants_flight = sp.height_m > 0.0;
        let target = clamp_ordered(sp.height_m, self.height_min_m, self.height_max_m);
        match self.mode {
            Mode::TakeOff { ramp } => {
                if !wants_flight {
                    self.mode = Mode::MotorsOff { latched: false };
                    return Plan::Stop { latched: false };
                }
                let ramp = (ramp + dt / self.takeoff_ramp_s).min(1.0);
                self.mode = Mode::TakeOff { ramp };
                let start = self.spin_up_speed_rad_s;
                let w = start + (loops.hover_speed_rad_s() - start) * ramp;
                // The attitude loops run; the thrust channel is the ramp, and the height loop
                // is held at the estimate, so that at the end it takes over the ramp's value
                // without a jump.
                Plan::Fly {
                    setpoints: self.loop_setpoints(sp, est.height_m),
                    position_dt_s: None,
                    thrust: Some(loops.thrust_channel_for_speed(w) * k),
                }
            }
            Mode::Flying { height_ref_m }
            | Mode::Landing {
                height_ref_m,
                latched: false,
            } if wants_flight => {
                // The position loop runs only when the step started in flight.
                let setpoints = self.loop_setpoints(sp, self.slew(height_ref_m, target, dt));
                self.mode = Mode::Flying {
                    height_ref_m: setpoints.height_m,
                };
                Plan::Fly {
                    setpoints,
                    position_dt_s,
                    thrust: None,
                }
            }
            Mode::Flying { height_ref_m } | Mode::Landing { height_ref_m, .. } => {
                let latched = matches!(self.mode, Mode::Landing { latched: true, .. });
                if est.height_m < self.landing_cutoff_m {
                    self.mode = Mode::MotorsOff { latched };
                    return Plan::Stop { latched };
                }
                let setpoints = self.loop_setpoints(sp, self.slew(height_ref_m, 0.0, dt));
                self.mode = Mode::Landing {
                    height_ref_m: setpoints.height_m,
                    latched,
                };
                Plan::Fly {
                    setpoints,
                    position_dt_s,
                    thrust: None,
                }
            }
            // Handled above.
            Mode::MotorsOff { latched } => Plan::Stop { latched },
            Mode::Failsafe { .. } => Plan::Stop { latched: true },
        }
    }

    /// After the loops flew a [`Plan::Fly`] (`out`, with the `thrust` it gave): the end of the
    /// take-off ramp hands the loops over to closed-loop flight without a jump, as does each
    /// step of a held thrust in flight (a stale height), so that the height loop takes over
    /// bumplessly when the height comes back. In closed-loop flight, the motor fault detector:
    /// roll or pitch off its reference by more than `motor_fault_attitude_error_rad` while the
    /// mixer limits roll, pitch or yaw, for longer than `motor_fault_s`.
    #[inline]
    pub(super) fn flown(
        &mut self,
        loops: &mut FlightLoops,
        out: &LoopOutput,
        thrust: Option<f32>,
        est: &Estimate,
        dt: f32,
    ) -> Result<(), FlightError> {
        let closed_loop = matches!(self.mode, Mode::Flying { .. } | Mode::Landing { .. });
        if closed_loop {
            let r = &out.reference;
            let error = (r.roll_rad - est.roll_rad)
                .abs()
                .max((r.pitch_rad - est.pitch_rad).abs());
            let l = &out.mix.limits;
            // The error first: in a healthy flight it is small, and the limits are not looked at.
            if error > self.motor_fault_attitude_error_rad
                && (l.roll != Limit::Free || l.pitch != Limit::Free || l.yaw != Limit::Free)
            {
                self.motor_fault_clock_s += dt;
                self.motor_fault |= self.motor_fault_clock_s > self.motor_fault_s;
            } else {
                self.motor_fault_clock_s = 0.0;
            }
        }
        let Some(thrust) = thrust else {
            return Ok(());
        };
        let ramp_done = matches!(self.mode, Mode::TakeOff { ramp } if ramp >= 1.0);
        if ramp_done || closed_loop {
            let channels = ChannelCommand {
                thrust,
                ..out.mix.achieved
            };
            loops.handover(&channels, &out.reference, est, dt)?;
        }
        if ramp_done {
            self.mode = Mode::Flying {
                height_ref_m: est.height_m,
            };
        }
        Ok(())
    }

    /// A rejected sample, `rejected` in a row so far, `last` the motor speeds last commanded:
    /// the speed all four motors are to hold from now on, if it changes, and `true` in the
    /// second place when the motors are to stop.
    ///
    /// In closed-loop flight (flying, landing) the held command is levelled: all four motors
    /// at the root mean square of `last`, the same total thrust (rotor thrust goes with the
    /// speed squared) and no torque, because the last torque answered an attitude the loops no
    /// longer see, and held through a burst of lost samples it turns the drone by an angle no
    /// estimate records. The take-off ramp keeps its last command. After
    /// `failsafe_after_rejected` the failsafe descends open loop for `failsafe_descent_s`,
    /// then stops the motors; motors off stay off.
    pub(super) fn reject(
        &mut self,
        loops: &FlightLoops,
        rejected: u32,
        last: &[f32; 4],
    ) -> (Option<f32>, bool) {
        let held = match self.mode {
            Mode::MotorsOff { .. } => return (None, false),
            Mode::Failsafe { .. } => None,
            _ if rejected >= self.failsafe_after_rejected => {
                self.mode = Mode::Failsafe { elapsed_s: 0.0 };
                Some(loops.hover_speed_rad_s() * self.failsafe_thrust_fraction.sqrt())
            }
            Mode::TakeOff { .. } => return (None, false),
            Mode::Flying { .. } | Mode::Landing { .. } => {
                // Summed in pairs, so that a level command's mean square is exact and its root
                // gives the same speed back: each later rejection holds the same level.
                let [a, b, c, d] = last.map(|w| w * w);
                Some(0.5 * ((a + b) + (c + d)).sqrt())
            }
        };
        let lim = loops.motor_limits();
        let held = held.map(|w| clamp_ordered(w, lim.min, lim.max));
        if let Mode::Failsafe { elapsed_s } = self.mode {
            let elapsed_s = elapsed_s + self.nominal_dt_s;
            self.mode = Mode::Failsafe { elapsed_s };
            if elapsed_s > self.failsafe_descent_s {
                self.mode = Mode::MotorsOff { latched: true };
                return (held, true);
            }
        }
        (held, false)
    }
}
