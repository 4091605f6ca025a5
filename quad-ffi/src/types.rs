//! The plain `#[repr(C)]` data of the C API: samples, set points, position fixes, outputs.
//!
//! Every field name carries its unit. Frames: body x forward, y left, z up; earth z up; roll
//! positive right side down, pitch positive nose down, yaw positive counter-clockwise seen from
//! above (the AR.Drone 1 driver's "facing up is positive" convention, which is also quad's).

use quad_control::{Faults, FlightMode, FlightOutput, LocalSetpoint};

/// Standard gravity as the AR.Drone driver converts it: 1 G = 9.81 m/s^2.
pub const QUAD_G_M_S2: f32 = 9.81;

/// Largest PWM command of the motor board (9 bits).
pub const QUAD_PWM_MAX: u16 = 511;

/// `quad_output.faults`: this sample's new height was refused by the innovation gate
/// (`height_gate_m`); the prediction stood in for it.
pub const QUAD_FAULT_HEIGHT_REFUSED: u32 = 1;
/// `quad_output.faults`: this sample's position fix was refused by the innovation gate
/// (`fix_gate_m`); the step also returns `QUAD_STATUS_FIX_REJECTED`.
pub const QUAD_FAULT_FIX_REFUSED: u32 = 1 << 1;
/// `quad_output.faults`: in flight, no accepted height for longer than `height_timeout_s`: the
/// thrust is held at hover, then (after `stale_hold_s`) the descent.
pub const QUAD_FAULT_HEIGHT_STALE: u32 = 1 << 2;
/// `quad_output.faults`: a position hold without a fix for longer than `fix_timeout_s`: level
/// hold, then (after `stale_hold_s`) a landing.
pub const QUAD_FAULT_POSITION_STALE: u32 = 1 << 3;
/// `quad_output.faults`: a motor cannot deliver (attitude error with the mixer saturated for
/// `motor_fault_s`): landing giving up yaw, motors off below `motor_fault_cutoff_m`. Latched
/// until the next take-off.
pub const QUAD_FAULT_MOTOR: u32 = 1 << 4;
/// `quad_output.faults`: the descent of a stale sensor or a motor fault is under way (mode
/// `LANDING`; positive height set points do not interrupt it).
pub const QUAD_FAULT_DESCENDING: u32 = 1 << 5;

/// The `QUAD_FAULT_*` bits of a step's faults.
#[must_use]
pub(crate) fn fault_bits(f: &Faults) -> u32 {
    [
        (f.height_refused, QUAD_FAULT_HEIGHT_REFUSED),
        (f.fix_refused, QUAD_FAULT_FIX_REFUSED),
        (f.height_stale, QUAD_FAULT_HEIGHT_STALE),
        (f.position_stale, QUAD_FAULT_POSITION_STALE),
        (f.motor_fault, QUAD_FAULT_MOTOR),
        (f.descending, QUAD_FAULT_DESCENDING),
    ]
    .iter()
    .fold(0, |bits, &(on, bit)| bits | (u32::from(on) * bit))
}

/// One calibrated navboard sample in the AR.Drone 1 driver's own units.
///
/// | field | unit | sign / range |
/// |---|---|---|
/// | `dt_s` | s since the previous sample | finite, `0 < dt_s <= dt_max_s` of the config |
/// | `ax_g`, `ay_g`, `az_g` | G (1 G = 9.81 m/s^2) | specific force, body x front, y left, z up; `az_g` = +1 level at rest |
/// | `gx_rad_s`, `gy_rad_s`, `gz_rad_s` | rad/s | roll right +, pitch nose-down +, yaw left (counter-clockwise from above) + |
/// | `h_cm` | cm above ground (ultrasound) | up +; below about 26 cm the sonar is not valid |
/// | `h_meas` | flag | non-zero when this sample carries a new height (25 Hz); else `h_cm` is ignored |
///
/// Every float must be finite (also `h_cm` when `h_meas` is 0), or the step is rejected with
/// `QUAD_STATUS_INVALID_SAMPLE` (`QUAD_STATUS_INVALID_DT` for `dt_s`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadSample {
    /// Time since the previous sample in s (a double, as the driver computes it from its
    /// double timestamps).
    pub dt_s: f64,
    /// Accelerometer x (forward) in G.
    pub ax_g: f32,
    /// Accelerometer y (left) in G.
    pub ay_g: f32,
    /// Accelerometer z (up) in G, +1 when level at rest.
    pub az_g: f32,
    /// Gyro about x (roll rate, right side down +) in rad/s.
    pub gx_rad_s: f32,
    /// Gyro about y (pitch rate, nose down +) in rad/s.
    pub gy_rad_s: f32,
    /// Gyro about z (yaw rate, counter-clockwise from above +) in rad/s.
    pub gz_rad_s: f32,
    /// Ultrasonic height above ground in cm.
    pub h_cm: f32,
    /// Non-zero when `h_cm` is a new height measurement in this sample.
    pub h_meas: i32,
}

/// One calibrated sample in SI units, for the AR.Drone 2 fork of the driver (and any other
/// source).
///
/// Same frames and signs as `quad_sample`: body x forward, y left, z up, and the accelerometer
/// gives the specific force, so `az_m_s2` is about **+9.81** when level at rest. The AR.Drone 2
/// fork reports `az` about -9.81 when level: pass `-az` for it, and check its x and y the same
/// way (at rest, nose down must give `ax_m_s2 < 0`, right side down `ay_m_s2 > 0`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadSampleSi {
    /// Time since the previous sample in s.
    pub dt_s: f64,
    /// Specific force along body x (forward) in m/s^2.
    pub ax_m_s2: f32,
    /// Specific force along body y (left) in m/s^2.
    pub ay_m_s2: f32,
    /// Specific force along body z (up) in m/s^2, about +9.81 when level at rest.
    pub az_m_s2: f32,
    /// Roll rate (right side down +) in rad/s.
    pub gx_rad_s: f32,
    /// Pitch rate (nose down +) in rad/s.
    pub gy_rad_s: f32,
    /// Yaw rate (counter-clockwise from above +) in rad/s.
    pub gz_rad_s: f32,
    /// Height above ground in m.
    pub h_m: f32,
    /// Non-zero when `h_m` is a new height measurement in this sample.
    pub h_meas: i32,
}

/// Set points as the AR.Drone driver sends them (attitude in rad, height in cm), and an
/// optional position hold for the global loop.
///
/// - `height_cm <= 0` means **motors off**: on the ground the motors stay off; in flight the
///   controller first lands (controlled descent at `descent_rate_m_s`, motors off below
///   `landing_cutoff_m`). Use `quad_controller_kill` to stop the motors at once.
/// - `height_cm > 0` starts the take-off ramp from the ground and is then flown, clamped to
///   `height_min_m..height_max_m` of the config.
/// - Roll and pitch are clamped to `+-max_tilt_rad`. Yaw is absolute (the controller wraps the
///   error).
/// - `position_hold` non-zero: the global loop flies to (`x_target_m`, `y_target_m`) from the
///   position fixes and roll and pitch are ignored; without a fix for `fix_timeout_s` it holds
///   level. Zero: the targets are ignored.
///
/// A clamped value gives `QUAD_STATUS_SETPOINT_CLAMPED` (the step still runs); NaN or infinity
/// in any field (also an ignored one) gives `QUAD_STATUS_INVALID_SETPOINT`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadSetpoint {
    /// Pitch set point in rad, nose down +.
    pub pitch_rad: f32,
    /// Roll set point in rad, right side down +.
    pub roll_rad: f32,
    /// Yaw set point in rad (absolute), counter-clockwise from above +.
    pub yaw_rad: f32,
    /// Height set point in cm above ground; 0 (or less) = motors off.
    pub height_cm: f32,
    /// Non-zero: hold the earth position (`x_target_m`, `y_target_m`) with the global loop.
    pub position_hold: i32,
    /// Target earth x in m (used with `position_hold`).
    pub x_target_m: f32,
    /// Target earth y in m (used with `position_hold`).
    pub y_target_m: f32,
}

/// Set points in SI units, for `quad_sample_si` users: as `quad_setpoint` with the height in
/// m (`height_m <= 0` = motors off).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadSetpointSi {
    /// Pitch set point in rad, nose down +.
    pub pitch_rad: f32,
    /// Roll set point in rad, right side down +.
    pub roll_rad: f32,
    /// Yaw set point in rad (absolute), counter-clockwise from above +.
    pub yaw_rad: f32,
    /// Height set point in m above ground; 0 (or less) = motors off.
    pub height_m: f32,
    /// Non-zero: hold the earth position (`x_target_m`, `y_target_m`) with the global loop.
    pub position_hold: i32,
    /// Target earth x in m (used with `position_hold`).
    pub x_target_m: f32,
    /// Target earth y in m (used with `position_hold`).
    pub y_target_m: f32,
}

/// A moving reference for the global loop, earth frame (z up), SI: where the drone should be
/// now in x and y, and how fast and with what acceleration that point moves (from a trajectory
/// generator: a minimum-jerk path, a circle, ...). Give one to `quad_controller_track` before
/// each step that should track it; with `position_hold` set, that step's global loop flies it
/// with velocity and acceleration feed-forward instead of holding `x_target_m`, `y_target_m`
/// still. Height and yaw still come from the set point.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadTrajectorySample {
    /// Reference earth x, m.
    pub x_m: f32,
    /// Reference earth y, m.
    pub y_m: f32,
    /// Its velocity along earth x, m/s.
    pub vx_m_s: f32,
    /// Its velocity along earth y, m/s.
    pub vy_m_s: f32,
    /// Its acceleration along earth x, m/s^2 (kinematic: gravity not included).
    pub ax_m_s2: f32,
    /// Its acceleration along earth y, m/s^2.
    pub ay_m_s2: f32,
}

/// An external (camera, Kinect) position fix for the global loop: earth frame, z up, in m.
///
/// Pass one to the step with the sample during which the camera's fix arrived (the thesis'
/// Kinect gave 30 Hz); pass NULL on the other samples. A fix with a NaN or infinite field is
/// dropped (status `QUAD_STATUS_FIX_REJECTED`) and the rest of the sample is used.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadPositionFix {
    /// Measured earth x in m.
    pub x_m: f32,
    /// Measured earth y in m.
    pub y_m: f32,
}

/// What the controller is doing (`quad_output.mode`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum QuadMode {
    /// Motors stopped (command 0); the estimators run.
    #[default]
    MotorsOff = 0,
    /// Take-off ramp from the spin-up command to hover, attitude loops closed.
    TakeOff = 1,
    /// Closed loop on height, attitude (and position, with a position hold).
    Flying = 2,
    /// Controlled descent, then motors off.
    Landing = 3,
    /// Too many rejected samples: open-loop descent at a fraction of hover thrust, then motors
    /// off. The next valid sample switches to landing.
    Failsafe = 4,
    /// A mode of a newer quad-control than this header knows.
    Other = 255,
}

impl From<FlightMode> for QuadMode {
    fn from(m: FlightMode) -> Self {
        match m {
            FlightMode::MotorsOff => Self::MotorsOff,
            FlightMode::TakeOff => Self::TakeOff,
            FlightMode::Flying => Self::Flying,
            FlightMode::Landing => Self::Landing,
            FlightMode::Failsafe => Self::Failsafe,
            _ => Self::Other,
        }
    }
}

/// The controller's estimates, for telemetry. SI units.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadEstimate {
    /// Roll angle in rad, right side down +.
    pub roll_rad: f32,
    /// Pitch angle in rad, nose down +.
    pub pitch_rad: f32,
    /// Yaw angle in rad, counter-clockwise from above +, wrapped to (-pi, pi].
    pub yaw_rad: f32,
    /// Body rates (gyro of the last accepted sample: roll, pitch, yaw) in rad/s.
    pub body_rate_rad_s: [f32; 3],
    /// Height above ground in m (last altimeter reading).
    pub height_m: f32,
    /// Vertical speed in m/s, up + (regression over the last 3 heights).
    pub vertical_speed_m_s: f32,
    /// Filtered earth x position in m (0 until the first position fix).
    pub x_m: f32,
    /// Filtered earth y position in m.
    pub y_m: f32,
    /// Filtered earth x velocity in m/s.
    pub vx_m_s: f32,
    /// Filtered earth y velocity in m/s.
    pub vy_m_s: f32,
    /// Time since the last accepted position fix in s; `INFINITY` before the first one (the
    /// only field that can be infinite; none is ever NaN).
    pub fix_age_s: f32,
}

/// The set points the height and attitude loops flew in a step (`quad_output.reference`), for
/// logging what the controller aimed at next to `quad_output.estimate`. SI units, the frames
/// and signs of `quad_estimate`; never NaN or infinite.
///
/// By the mode after the step:
/// - `MOTORS_OFF`: all 0 (no loop runs).
/// - `TAKE_OFF`: roll and pitch the set points clamped to `max_tilt_rad` (0 with
///   `position_hold`: the global loop flies only in `FLYING`), yaw the set point, height the
///   height estimate (the thrust is the ramp's).
/// - `FLYING`, `LANDING`: roll and pitch with `position_hold` the global loop's references
///   (held between fixes; 0 before its first fix and with a fix older than `fix_timeout_s`),
///   else the set points clamped to `max_tilt_rad`; yaw the set point; height the reference
///   slewed toward the set point (toward 0 when landing) at `climb_rate_m_s` and
///   `descent_rate_m_s`.
/// - `FAILSAFE`: the last flown (the open-loop descent flies none).
///
/// A rejected step leaves it unchanged (it is part of the held output).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadReference {
    /// Roll reference in rad, right side down +.
    pub roll_rad: f32,
    /// Pitch reference in rad, nose down +.
    pub pitch_rad: f32,
    /// Yaw reference in rad (absolute, as the set point gave it: not wrapped), counter-clockwise
    /// from above +.
    pub yaw_rad: f32,
    /// Height reference above ground in m (the set point's `height_cm` / 100 once the slew has
    /// reached it).
    pub height_m: f32,
}

impl QuadReference {
    fn of(r: &LocalSetpoint) -> Self {
        Self {
            roll_rad: r.roll_rad,
            pitch_rad: r.pitch_rad,
            yaw_rad: r.yaw_rad,
            height_m: r.height_m,
        }
    }
}

/// What the step gives: the four motor commands, the mode, the estimates and the references
/// the loops flew.
///
/// Motor order is the driver's: index 0 front-left, 1 front-right, 2 rear-right, 3 rear-left
/// (0 and 2 spin clockwise seen from above).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QuadOutput {
    /// Motor commands as fractions of full scale, each in `0.0..=1.0`, for the driver's
    /// threaded motor wrapper, which sends `(int)(m * 511)`: `motor[i]` is `pwm[i] / 511`
    /// rounded up to the next float, so that this truncation gives exactly `pwm[i]`, whether
    /// the product is computed in float or in double (tested for every count).
    pub motor: [f32; 4],
    /// The commands as 9-bit PWM counts for the raw motor board, each in `0..=511`: the
    /// controller's command rounded to the nearest count. The command the drone flies.
    pub pwm: [u16; 4],
    /// Commanded motor shaft speeds in rad/s (0 when off), same order.
    pub motor_speed_rad_s: [f32; 4],
    /// Mode after this step.
    pub mode: QuadMode,
    /// Rejected samples in a row up to and including this one (0 after an accepted sample).
    pub rejected_in_row: u32,
    /// Estimates after this step (unchanged on a rejected step).
    pub estimate: QuadEstimate,
    /// The set points the height and attitude loops flew in this step (unchanged on a rejected
    /// step; all zero with the motors off).
    pub reference: QuadReference,
    /// The faults the controller sees and is handling, `QUAD_FAULT_*` bits (0 in a flight
    /// without faults). The gates' bits (`HEIGHT_REFUSED`, `FIX_REFUSED`) are of this sample
    /// and 0 on a rejected step; the others are the state after the last accepted step.
    pub faults: u32,
}

/// `pwm / 511` rounded up to a float: the fraction whose product with 511 truncates to `pwm`,
/// in float and in double arithmetic (the float nearest `pwm / 511` can lie just below it).
#[must_use]
pub fn fraction_of_pwm(pwm: u16) -> f32 {
    let n = f32::from(pwm);
    let m = n / f32::from(QUAD_PWM_MAX);
    // The product of a float and 511 is exact in double: compare there.
    if f64::from(m) * f64::from(QUAD_PWM_MAX) < f64::from(n) {
        f32::from_bits(m.to_bits() + 1)
    } else {
        m
    }
}

impl QuadOutput {
    /// The C view of a step's output.
    pub(crate) fn of(o: &FlightOutput) -> Self {
        let e = &o.estimate;
        let [p0, p1, p2, p3] = o.motor_pwm;
        Self {
            motor: [
                fraction_of_pwm(p0),
                fraction_of_pwm(p1),
                fraction_of_pwm(p2),
                fraction_of_pwm(p3),
            ],
            pwm: o.motor_pwm,
            motor_speed_rad_s: o.motor_speed_rad_s,
            mode: o.mode.into(),
            rejected_in_row: o.rejected_in_a_row,
            estimate: QuadEstimate {
                roll_rad: e.roll_rad,
                pitch_rad: e.pitch_rad,
                yaw_rad: e.yaw_rad,
                body_rate_rad_s: e.body_rate_rad_s,
                height_m: e.height_m,
                vertical_speed_m_s: e.vertical_speed_m_s,
                x_m: e.position.x_m,
                y_m: e.position.y_m,
                vx_m_s: e.position.vx_m_s,
                vy_m_s: e.position.vy_m_s,
                fix_age_s: e.fix_age_s,
            },
            reference: QuadReference::of(&o.reference),
            faults: fault_bits(&o.faults),
        }
    }

    /// Motors off, estimates and references zero (what the step writes when the controller pointer is NULL).
    pub(crate) const OFF: Self = Self {
        motor: [0.0; 4],
        pwm: [0; 4],
        motor_speed_rad_s: [0.0; 4],
        mode: QuadMode::MotorsOff,
        rejected_in_row: 0,
        estimate: QuadEstimate {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: 0.0,
            body_rate_rad_s: [0.0; 3],
            height_m: 0.0,
            vertical_speed_m_s: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            vx_m_s: 0.0,
            vy_m_s: 0.0,
            fix_age_s: f32::INFINITY,
        },
        reference: QuadReference {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: 0.0,
            height_m: 0.0,
        },
        faults: 0,
    };
}
