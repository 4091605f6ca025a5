//! The local controller of thesis 4.1 (figure 4.1): height, roll, pitch and yaw set points to
//! four rotor speeds, through four PIDs and a mixer.

use core::fmt;

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::Allocation;

use crate::allocation::PhysicalAllocator;
use crate::flight::Estimate;
use crate::mixer::{ChannelCommand, DEMAND_BOUND, MixError, MixOutput, MotorLimits, RpmMixer};
use crate::pid::{Pid, PidConfig, PidError, PidInput};
use crate::throttle::{floor_share, tilt_floor};
use crate::util::all_finite;

/// Lowest motor command while flying, counts of 0..511: about 0x50 keeps a running motor
/// turning (driver facts).
pub const MIN_FLYING_COMMAND: f32 = 80.0;

/// How channel commands become rotor speeds.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Mixing {
    /// The thesis' rotor-speed domain (4.1, 4.4): PID outputs are rotor speeds in rad/s, mixed
    /// by [`crate::mix_rpm`] with priority saturation ([`RpmMixer`]).
    RotorSpeed,
    /// Physical allocation: the height PID outputs vertical thrust in N, the attitude PIDs body
    /// torques in N m, allocated by [`PhysicalAllocator`] through this geometry.
    Physical(Allocation<f32>),
}

/// Configuration of the [`LocalController`].
///
/// Units of the PID outputs follow [`LocalConfig::mixing`]: rotor speed (motor shaft) in rad/s
/// for [`Mixing::RotorSpeed`]; N (height) and N m (attitude) for [`Mixing::Physical`]. Errors
/// are in m (height) and rad (angles, wrapped); the derivative inputs are the vertical speed
/// (m/s) and the body rates (gyro, rad/s), so `kd > 0` damps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalConfig {
    /// Height channel; its feed-forward is `hover_feed_forward`.
    pub height: PidConfig,
    /// Roll channel (error wrapped).
    pub roll: PidConfig,
    /// Pitch channel (error wrapped).
    pub pitch: PidConfig,
    /// Yaw channel (error wrapped).
    pub yaw: PidConfig,
    /// Mixing or allocation.
    pub mixing: Mixing,
    /// Height-channel feed-forward: the hover rotor speed (rad/s, `RPM_hov` of 4.1) or the
    /// weight (N) for [`Mixing::Physical`]. Finite, > 0.
    pub hover_feed_forward: f32,
    /// Tilt beyond which the tilt compensation stops growing, rad, in [0, 1.5].
    pub tilt_limit_rad: f32,
    /// Rotor speed limits, rad/s (motor shaft): `min` is the minimum spinning speed in flight.
    pub motor_limits: MotorLimits,
}

impl LocalConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// [`LocalError::Pid`], [`LocalError::Mix`] or [`LocalError::InvalidConfig`].
    #[inline(never)]
    #[cold]
    pub fn validate(&self) -> Result<(), LocalError> {
        for p in [&self.height, &self.roll, &self.pitch, &self.yaw] {
            p.validate().map_err(LocalError::Pid)?;
        }
        self.motor_limits.validate().map_err(LocalError::Mix)?;
        if !(self.hover_feed_forward.is_finite() && self.hover_feed_forward > 0.0) {
            return Err(LocalError::InvalidConfig {
                field: "hover_feed_forward",
            });
        }
        if !(self.tilt_limit_rad >= 0.0 && self.tilt_limit_rad <= 1.5) {
            return Err(LocalError::InvalidConfig {
                field: "tilt_limit_rad",
            });
        }
        Ok(())
    }
}

impl Default for LocalConfig {
    fn default() -> Self {
        Self::ardrone()
    }
}

/// Error of the local controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LocalError {
    /// A configuration field is out of range.
    InvalidConfig {
        /// The field's name.
        field: &'static str,
    },
    /// A PID rejected its configuration or input.
    Pid(PidError),
    /// The mixer rejected its limits or demand.
    Mix(MixError),
    /// A set point or estimate is NaN or infinite.
    NonFiniteInput,
}

impl fmt::Display for LocalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LocalError::InvalidConfig { field } => {
                write!(f, "invalid local controller configuration: `{field}`")
            }
            LocalError::Pid(e) => write!(f, "local PID: {e}"),
            LocalError::Mix(e) => write!(f, "mixer: {e}"),
            LocalError::NonFiniteInput => f.write_str("local controller input is NaN or infinite"),
        }
    }
}

impl core::error::Error for LocalError {}

/// Set points of the local controller.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LocalSetpoint {
    /// Height above ground, m.
    pub height_m: f32,
    /// Roll, rad (positive: right side down).
    pub roll_rad: f32,
    /// Pitch, rad (positive: nose down).
    pub pitch_rad: f32,
    /// Yaw, rad (positive: counter-clockwise seen from above), absolute.
    pub yaw_rad: f32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mixer {
    Rpm(RpmMixer),
    Physical(PhysicalAllocator),
}

/// Four PIDs and a mixer (thesis figure 4.1).
///
/// ```text
/// u_t = PID_h(h_ref - h, -h') + hover_feed_forward, then times the tilt compensation (4.1)
/// u_r = PID_roll(phi_ref - phi, -p),  u_p = PID_pitch(theta_ref - theta, -q),
/// u_y = PID_yaw(psi_ref - psi, -r)     (angle errors wrapped)
/// motors = mixer(u_t, u_r, u_p, u_y)  (priority: roll/pitch, yaw, thrust)
/// ```
///
/// The channel values the mixer achieved are reported back to the PIDs (the thrust divided by
/// the tilt compensation), so no integrator winds up against a saturated motor.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{LocalConfig, LocalController, Estimate, LocalSetpoint};
/// let config = LocalConfig::ardrone();
/// let mut c = LocalController::new(config).unwrap();
/// let est = Estimate { height_m: 1.0, ..Estimate::default() };
/// let out = c.update(&LocalSetpoint { height_m: 1.0, ..LocalSetpoint::default() }, &est, 0.005)
///     .unwrap();
/// // Level, at the set point: every motor at the hover speed.
/// for m in out.motors {
///     assert_relative_eq!(m, config.hover_feed_forward, max_relative = 1e-5);
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalController {
    height: Pid,
    roll: Pid,
    pitch: Pid,
    yaw: Pid,
    mixer: Mixer,
    hover_feed_forward: f32,
    /// `cos(tilt_limit_rad)`, computed once: the floor of `cos(phi) cos(theta)` in the tilt
    /// compensation.
    tilt_floor: f32,
    physical: bool,
    /// Every PID output limit is within the mixer's demand bound even after the largest tilt
    /// factor: the PID demands need no bounding before mixing (decided once, in `new`).
    pid_demands_bounded: bool,
}

impl LocalController {
    /// A controller at rest.
    ///
    /// # Errors
    /// As [`LocalConfig::validate`].
    #[inline(never)]
    #[cold]
    pub fn new(config: LocalConfig) -> Result<Self, LocalError> {
        config.validate()?;
        let (mixer, physical) = match config.mixing {
            Mixing::RotorSpeed => (
                Mixer::Rpm(RpmMixer::new(config.motor_limits).map_err(LocalError::Mix)?),
                false,
            ),
            Mixing::Physical(a) => (
                Mixer::Physical(
                    PhysicalAllocator::new(a, config.motor_limits).map_err(LocalError::Mix)?,
                ),
                true,
            ),
        };
        let pid = |c: PidConfig| Pid::new(c).map_err(LocalError::Pid);
        // The tilt factor is at most 1 / cos(1.5) < 16 (the limit is clamped to 1.5 rad).
        let bounded = |c: &PidConfig| {
            c.output_min.abs() <= DEMAND_BOUND / 16.0 && c.output_max.abs() <= DEMAND_BOUND / 16.0
        };
        let pid_demands_bounded = [&config.height, &config.roll, &config.pitch, &config.yaw]
            .into_iter()
            .all(bounded);
        Ok(Self {
            height: pid(config.height)?,
            roll: pid(config.roll)?,
            pitch: pid(config.pitch)?,
            yaw: pid(config.yaw)?,
            mixer,
            hover_feed_forward: config.hover_feed_forward,
            tilt_floor: tilt_floor(config.tilt_limit_rad),
            physical,
            pid_demands_bounded,
        })
    }

    /// Clears every PID.
    pub fn reset(&mut self) {
        for p in [
            &mut self.height,
            &mut self.roll,
            &mut self.pitch,
            &mut self.yaw,
        ] {
            p.reset();
        }
    }

    /// The height-channel feed-forward (rad/s or N).
    #[must_use]
    pub fn hover_feed_forward(&self) -> f32 {
        self.hover_feed_forward
    }

    /// The hover rotor speed, rad/s: the feed-forward for rotor-speed mixing, `sqrt(m g / 4 b)`
    /// for physical allocation.
    #[must_use]
    pub fn hover_speed_rad_s(&self) -> f32 {
        match &self.mixer {
            Mixer::Rpm(_) => self.hover_feed_forward,
            Mixer::Physical(a) => {
                (self.hover_feed_forward / (4.0 * a.allocation().thrust_coefficient())).sqrt()
            }
        }
    }

    /// The thrust-channel value (rad/s or N, by the mixing) that holds all four rotors at
    /// `speed_rad_s`.
    #[must_use]
    pub fn thrust_channel_for_speed(&self, speed_rad_s: f32) -> f32 {
        match &self.mixer {
            Mixer::Rpm(_) => speed_rad_s,
            Mixer::Physical(a) => {
                4.0 * a.allocation().thrust_coefficient() * speed_rad_s * speed_rad_s
            }
        }
    }

    /// The motor limits (rad/s).
    #[must_use]
    pub fn motor_limits(&self) -> MotorLimits {
        match &self.mixer {
            Mixer::Rpm(m) => m.limits(),
            Mixer::Physical(a) => a.limits(),
        }
    }

    /// The four PIDs: height, roll, pitch, yaw.
    #[must_use]
    pub fn pids(&self) -> [&Pid; 4] {
        [&self.height, &self.roll, &self.pitch, &self.yaw]
    }

    fn inputs(&self, sp: &LocalSetpoint, est: &Estimate, dt_s: f32) -> [PidInput; 4] {
        let i = |setpoint, measurement, rate, feed_forward| PidInput {
            setpoint,
            measurement,
            rate,
            feed_forward,
            dt_s,
        };
        [
            i(
                sp.height_m,
                est.height_m,
                est.vertical_speed_m_s,
                self.hover_feed_forward,
            ),
            i(sp.roll_rad, est.roll_rad, est.body_rate_rad_s[0], 0.0),
            i(sp.pitch_rad, est.pitch_rad, est.body_rate_rad_s[1], 0.0),
            i(sp.yaw_rad, est.yaw_rad, est.body_rate_rad_s[2], 0.0),
        ]
    }

    /// [`crate::tilt_compensation_thrust`] or [`crate::tilt_compensation_speed`] (by the
    /// mixing), with the floor `cos(tilt_limit_rad)` computed once in `new`.
    fn tilt(&self, est: &Estimate) -> f32 {
        self.tilt_for_share(est.roll_rad.sin_cos().1 * est.pitch_rad.sin_cos().1)
    }

    /// [`LocalController::tilt_factor`] for a known `cos(phi) cos(theta)`: the
    /// [`crate::FlightController`] has the sines and cosines of its attitude estimate already.
    #[inline]
    pub(crate) fn tilt_for_share(&self, vertical_share: f32) -> f32 {
        let c = floor_share(vertical_share, self.tilt_floor);
        if self.physical {
            1.0 / c
        } else {
            1.0 / c.sqrt()
        }
    }

    fn check(sp: &LocalSetpoint, est: &Estimate) -> Result<(), LocalError> {
        let r = est.body_rate_rad_s;
        let ok = all_finite(&[sp.height_m, sp.roll_rad, sp.pitch_rad, sp.yaw_rad])
            && all_finite(&[est.roll_rad, est.pitch_rad, est.yaw_rad, r[0], r[1], r[2]])
            && all_finite(&[est.height_m, est.vertical_speed_m_s]);
        if ok {
            Ok(())
        } else {
            Err(LocalError::NonFiniteInput)
        }
    }

    /// One control period (`dt_s` in s): rotor speeds (rad/s) within the motor limits, the
    /// achieved channels and their limits.
    ///
    /// # Errors
    /// [`LocalError::NonFiniteInput`], [`LocalError::Pid`] (dt); nothing changed.
    pub fn update(
        &mut self,
        setpoint: &LocalSetpoint,
        estimate: &Estimate,
        dt_s: f32,
    ) -> Result<MixOutput, LocalError> {
        self.run(setpoint, estimate, dt_s, None)
    }

    /// As [`LocalController::update`], but with the thrust channel given (already tilt
    /// compensated, in the mixer's unit) instead of the height PID, which is left untouched:
    /// the attitude loops fly while, for example, a take-off ramp drives the thrust.
    ///
    /// # Errors
    /// As [`LocalController::update`]; a non-finite `thrust` is [`LocalError::NonFiniteInput`].
    pub fn update_with_thrust(
        &mut self,
        setpoint: &LocalSetpoint,
        estimate: &Estimate,
        dt_s: f32,
        thrust: f32,
    ) -> Result<MixOutput, LocalError> {
        if !thrust.is_finite() {
            return Err(LocalError::NonFiniteInput);
        }
        self.run(setpoint, estimate, dt_s, Some(thrust))
    }

    fn run(
        &mut self,
        setpoint: &LocalSetpoint,
        estimate: &Estimate,
        dt_s: f32,
        thrust: Option<f32>,
    ) -> Result<MixOutput, LocalError> {
        Self::check(setpoint, estimate)?;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(LocalError::Pid(PidError::InvalidDt));
        }
        let k = self.tilt(estimate);
        Ok(self.run_checked(setpoint, estimate, dt_s, k, thrust))
    }

    /// The step of [`LocalController::update`] (`thrust: None`) or
    /// [`LocalController::update_with_thrust`], for inputs the caller has checked: every set
    /// point, estimate and the thrust finite, `dt_s` finite and positive.
    /// [`crate::FlightController`] checks its sample and set points once and builds these from
    /// them and its (finite) estimators. Nothing here can fail, so the PIDs update in place.
    /// `k` is the tilt factor of `estimate` ([`LocalController::tilt_factor`]).
    #[inline]
    pub(crate) fn run_checked(
        &mut self,
        setpoint: &LocalSetpoint,
        estimate: &Estimate,
        dt_s: f32,
        k: f32,
        thrust: Option<f32>,
    ) -> MixOutput {
        let [h, r, p, y] = self.inputs(setpoint, estimate, dt_s);
        let t = match thrust {
            Some(t) => t,
            None => self.height.update_checked(&h) * k,
        };
        let demand = ChannelCommand {
            thrust: t,
            roll: self.roll.update_checked(&r),
            pitch: self.pitch.update_checked(&p),
            yaw: self.yaw.update_checked(&y),
        };
        // No NaN: the PIDs' outputs are finite by construction and a given thrust was checked
        // above; only a height PID without output limits near f32::MAX could overflow the
        // thrust times the tilt factor (at most 1/cos(1.5)) to infinity, which the mixer
        // bounds like any other huge demand (so this step cannot fail half-way).
        let out = match &self.mixer {
            // The PIDs' own demands are bounded by their output limits (decided in `new`); a
            // given thrust may be anything finite.
            Mixer::Rpm(m) => {
                let d = if self.pid_demands_bounded && thrust.is_none() {
                    demand
                } else {
                    demand.bounded()
                };
                m.mix_bounded(&d, &demand)
            }
            Mixer::Physical(a) => a.allocate_finite(&demand),
        };
        // The achieved channels are finite: the mixers' motor outputs lie within the limits,
        // and the physical allocator refuses geometries whose wrench there could overflow.
        if thrust.is_none() {
            self.height.report_achieved_finite(out.achieved.thrust / k);
        }
        self.roll.report_achieved_finite(out.achieved.roll);
        self.pitch.report_achieved_finite(out.achieved.pitch);
        self.yaw.report_achieved_finite(out.achieved.yaw);
        out
    }

    /// The tilt compensation factor this controller applies for an estimate (speed or thrust
    /// form, by the mixing).
    #[must_use]
    pub fn tilt_factor(&self, estimate: &Estimate) -> f32 {
        self.tilt(estimate)
    }

    /// Bumpless hand-over: seeds the four integrators so that an update with these inputs
    /// produces `channels` (height channel before tilt compensation: `channels.thrust` is
    /// divided by it here). Used by [`crate::FlightController`] when the take-off ramp hands
    /// over to closed-loop flight.
    ///
    /// # Errors
    /// [`LocalError::NonFiniteInput`], [`LocalError::Pid`]; nothing changed.
    pub fn handover(
        &mut self,
        channels: &ChannelCommand,
        setpoint: &LocalSetpoint,
        estimate: &Estimate,
        dt_s: f32,
    ) -> Result<(), LocalError> {
        Self::check(setpoint, estimate)?;
        let inputs = self.inputs(setpoint, estimate, dt_s);
        let k = self.tilt(estimate);
        let targets = [
            channels.thrust / k,
            channels.roll,
            channels.pitch,
            channels.yaw,
        ];
        let mut next = *self;
        // Zipped, not indexed: an index the optimiser cannot bound at opt-level z would leave
        // a panic in the firmware step.
        for ((pid, target), input) in [
            &mut next.height,
            &mut next.roll,
            &mut next.pitch,
            &mut next.yaw,
        ]
        .into_iter()
        .zip(targets)
        .zip(&inputs)
        {
            pid.handover(target, input).map_err(LocalError::Pid)?;
        }
        *self = next;
        Ok(())
    }
}
