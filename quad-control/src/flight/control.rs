//! The control stage: the global (position) loop and the local (height and attitude) loop
//! with its mixer, flying an [`Estimate`].

use super::io::{Estimate, FlightError, SetPoints};
use crate::global::{GlobalConfig, GlobalController};
use crate::local::{LocalConfig, LocalController, LocalSetpoint};
use crate::mixer::{ChannelCommand, MixOutput, MotorLimits};
use crate::trajectory::TrajectorySample;
use crate::util::all_finite;

/// What [`FlightLoops::step`] produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoopOutput {
    /// Rotor speeds (rad/s) within the motor limits, the achieved channels and their limits.
    pub mix: MixOutput,
    /// The set points the local loop flew: the height reference and yaw given, the roll and
    /// pitch given or the global loop's.
    pub reference: LocalSetpoint,
}

/// The control stage of [`crate::FlightController`]: the global loop ([`GlobalController`])
/// turns a position set point into roll and pitch references at the rate of the position
/// estimates; the local loop ([`LocalController`]) turns the height, attitude and yaw set
/// points into four rotor speeds.
///
/// The flight controller runs it on its filters' estimate, after its supervisor has chosen what
/// to fly (clamped set points, the slewed height reference, the take-off ramp). The simulator's
/// perfect mode runs it on the true state through [`FlightLoops::step`], with the set points as
/// they are.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{Estimate, FlightConfig, FlightLoops, SetPoints};
/// let c = FlightConfig::ardrone();
/// let mut loops = FlightLoops::new(c.local, c.global, c.fix_timeout_s).unwrap();
/// let est = Estimate { height_m: 1.0, ..Estimate::default() };
/// let sp = SetPoints { height_m: 1.0, ..SetPoints::default() };
/// let out = loops.step(&sp, &est, None, 0.005).unwrap();
/// // Level, at the set point: every motor at the hover speed.
/// for m in out.mix.motors {
///     assert_relative_eq!(m, c.local.hover_feed_forward, max_relative = 1e-5);
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightLoops {
    local: LocalController,
    global: GlobalController,
    /// The global loop's last tilt reference (roll, pitch), rad, held between its updates.
    held_tilt_rad: [f32; 2],
    /// The global loop has run since its last reset.
    global_active: bool,
    /// The global loop's reference is flown only while the position estimate is younger than
    /// this, s.
    fix_timeout_s: f32,
}

impl FlightLoops {
    /// Both loops at rest.
    ///
    /// # Errors
    /// [`FlightError::Local`], [`FlightError::Global`]; [`FlightError::InvalidConfig`] for a
    /// `fix_timeout_s` that is not positive.
    pub fn new(
        local: LocalConfig,
        global: GlobalConfig,
        fix_timeout_s: f32,
    ) -> Result<Self, FlightError> {
        if fix_timeout_s.is_nan() || fix_timeout_s <= 0.0 {
            return Err(FlightError::InvalidConfig {
                field: "fix_timeout_s",
            });
        }
        Ok(Self {
            local: LocalController::new(local).map_err(FlightError::Local)?,
            global: GlobalController::new(global).map_err(FlightError::Global)?,
            held_tilt_rad: [0.0; 2],
            global_active: false,
            fix_timeout_s,
        })
    }

    /// Both loops back to rest.
    pub fn reset(&mut self) {
        self.local.reset();
        self.global.reset();
        self.held_tilt_rad = [0.0; 2];
        self.global_active = false;
    }

    /// The local loop.
    #[must_use]
    pub fn local(&self) -> &LocalController {
        &self.local
    }

    /// One control period, `dt_s` in s. `setpoints.height_m` is the height reference flown as
    /// it is (no clamping, slewing or motors-off meaning: those are the flight controller's
    /// supervisor's), roll and pitch are flown without a position set point; with one, the
    /// global loop runs when `position_dt_s` (the time since its previous update, s) is given,
    /// on `estimate.position`, and its reference is held in between (level before its first
    /// update, and while `estimate.fix_age_s` exceeds the fix timeout).
    ///
    /// # Errors
    /// [`FlightError::NonFiniteSetPoint`], [`FlightError::NonFiniteSample`] (estimate),
    /// [`FlightError::DtOutOfRange`] (`dt_s` or `position_dt_s` not finite and positive);
    /// nothing changed.
    pub fn step(
        &mut self,
        setpoints: &SetPoints,
        estimate: &Estimate,
        position_dt_s: Option<f32>,
        dt_s: f32,
    ) -> Result<LoopOutput, FlightError> {
        check_inputs(setpoints, estimate, position_dt_s, dt_s)?;
        let k = self.local.tilt_factor(estimate);
        self.fly(setpoints, None, estimate, position_dt_s, dt_s, k, None)
    }

    /// [`FlightLoops::step`] tracking a moving reference: with a position set point, the
    /// global loop runs [`GlobalController::track`] on `reference` (its x and y position,
    /// velocity and acceleration; `setpoints.position_m` only says that the position loop is
    /// on) instead of holding `setpoints.position_m` still. Height and yaw come from
    /// `setpoints`, as in `step`.
    ///
    /// # Errors
    /// As [`FlightLoops::step`]; [`FlightError::NonFiniteSetPoint`] for a non-finite
    /// reference too. Nothing changed.
    pub fn step_tracking(
        &mut self,
        setpoints: &SetPoints,
        reference: &TrajectorySample,
        estimate: &Estimate,
        position_dt_s: Option<f32>,
        dt_s: f32,
    ) -> Result<LoopOutput, FlightError> {
        check_inputs(setpoints, estimate, position_dt_s, dt_s)?;
        let r = reference;
        let [x, y, _] = r.position_m;
        let [vx, vy, _] = r.velocity_m_s;
        let [ax, ay, _] = r.acceleration_m_s2;
        if !all_finite(&[x, y, vx, vy, ax, ay]) {
            return Err(FlightError::NonFiniteSetPoint);
        }
        let k = self.local.tilt_factor(estimate);
        self.fly(
            setpoints,
            Some(reference),
            estimate,
            position_dt_s,
            dt_s,
            k,
            None,
        )
    }

    /// [`FlightLoops::step`] on checked inputs, with the tilt factor `k` of the estimate and,
    /// for the take-off ramp, the thrust channel given (tilt compensated) instead of the
    /// height loop's; with `reference`, the global loop tracks it.
    #[inline]
    #[allow(
        clippy::too_many_arguments,
        reason = "the control stage's inputs, each a different quantity; one call site each"
    )]
    pub(super) fn fly(
        &mut self,
        sp: &SetPoints,
        reference: Option<&TrajectorySample>,
        est: &Estimate,
        position_dt_s: Option<f32>,
        dt_s: f32,
        k: f32,
        thrust: Option<f32>,
    ) -> Result<LoopOutput, FlightError> {
        let [roll_rad, pitch_rad] = match sp.position_m {
            None => {
                if self.global_active {
                    self.global.reset();
                    self.global_active = false;
                }
                [sp.roll_rad, sp.pitch_rad]
            }
            Some([x, y]) => {
                if let Some(gdt) = position_dt_s {
                    let t = match reference {
                        Some(r) => self.global.track(r, &est.position, est.yaw_rad, gdt),
                        None => self.global.update(x, y, &est.position, est.yaw_rad, gdt),
                    }
                    .map_err(FlightError::Global)?;
                    self.held_tilt_rad = [t.roll_rad, t.pitch_rad];
                    self.global_active = true;
                }
                if self.global_active && est.fix_age_s <= self.fix_timeout_s {
                    self.held_tilt_rad
                } else {
                    [0.0; 2]
                }
            }
        };
        let reference = LocalSetpoint {
            height_m: sp.height_m,
            roll_rad,
            pitch_rad,
            yaw_rad: sp.yaw_rad,
        };
        let mix = self.local.run_checked(&reference, est, dt_s, k, thrust);
        Ok(LoopOutput { mix, reference })
    }

    /// Bumpless hand-over of the local loop to `channels` (see [`LocalController::handover`]).
    pub(super) fn handover(
        &mut self,
        channels: &ChannelCommand,
        reference: &LocalSetpoint,
        est: &Estimate,
        dt_s: f32,
    ) -> Result<(), FlightError> {
        self.local
            .handover(channels, reference, est, dt_s)
            .map_err(FlightError::Local)
    }

    pub(super) fn hover_speed_rad_s(&self) -> f32 {
        self.local.hover_speed_rad_s()
    }

    pub(super) fn thrust_channel_for_speed(&self, w: f32) -> f32 {
        self.local.thrust_channel_for_speed(w)
    }

    pub(super) fn motor_limits(&self) -> MotorLimits {
        self.local.motor_limits()
    }

    pub(super) fn tilt_for_share(&self, vertical_share: f32) -> f32 {
        self.local.tilt_for_share(vertical_share)
    }
}

/// The checks of [`FlightLoops::step`]: finite set points and estimate, positive finite
/// periods.
fn check_inputs(
    sp: &SetPoints,
    e: &Estimate,
    position_dt_s: Option<f32>,
    dt_s: f32,
) -> Result<(), FlightError> {
    if !(all_finite(&[sp.height_m, sp.roll_rad, sp.pitch_rad, sp.yaw_rad])
        && sp.position_m.is_none_or(|[x, y]| all_finite(&[x, y])))
    {
        return Err(FlightError::NonFiniteSetPoint);
    }
    let p = &e.position;
    let [r0, r1, r2] = e.body_rate_rad_s;
    if !(all_finite(&[e.roll_rad, e.pitch_rad, e.yaw_rad, r0, r1, r2])
        && all_finite(&[e.height_m, e.vertical_speed_m_s])
        && all_finite(&[p.x_m, p.y_m, p.vx_m_s, p.vy_m_s])
        && !e.fix_age_s.is_nan())
    {
        return Err(FlightError::NonFiniteSample);
    }
    let dt_ok = |dt: f32| dt.is_finite() && dt > 0.0;
    if !(dt_ok(dt_s) && position_dt_s.is_none_or(dt_ok)) {
        return Err(FlightError::DtOutOfRange);
    }
    Ok(())
}
