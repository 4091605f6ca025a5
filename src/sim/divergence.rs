//! Divergence detection: a run that leaves the physical envelope stops with a report.

use core::fmt;

use serde::Serialize;

use super::config::DivergenceLimits;

/// Why a run was declared diverged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum DivergenceReason {
    /// The value became NaN or infinite.
    NonFinite,
    /// The value passed its limit in [`DivergenceLimits`].
    LimitExceeded,
    /// The drone went below the floor.
    HitTheFloor,
    /// A family crate refused a step (the message is in [`Divergence::detail`]).
    StepRefused,
}

/// A run that diverged: when, which state, its value, the limit, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// Simulated time at which the run stopped, s.
    pub time_s: f64,
    /// The state (or estimate, or component) that left the envelope, e.g. `"roll_rad"`.
    pub state: &'static str,
    /// Its value at that time (NaN when it was not finite).
    pub value: f64,
    /// The limit it passed (NaN when not applicable).
    pub limit: f64,
    /// Why.
    pub reason: DivergenceReason,
    /// More words (for example the error a family crate returned).
    pub detail: String,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "diverged at t = {:.3} s: `{}` ", self.time_s, self.state)?;
        match self.reason {
            DivergenceReason::NonFinite => write!(f, "is not finite")?,
            DivergenceReason::LimitExceeded => {
                write!(f, "= {:.4} passed its limit {:.4}", self.value, self.limit)?;
            }
            DivergenceReason::HitTheFloor => {
                write!(
                    f,
                    "= {:.4} m is below the floor ({:.4} m)",
                    self.value, self.limit
                )?;
            }
            DivergenceReason::StepRefused => write!(f, "step refused")?,
        }
        if !self.detail.is_empty() {
            write!(f, " ({})", self.detail)?;
        }
        Ok(())
    }
}

impl core::error::Error for Divergence {}

/// The plant values the divergence check looks at (earth frame, SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeState {
    /// Earth position (x, y, z), m.
    pub position_m: [f64; 3],
    /// Earth velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub euler_rad: [f64; 3],
    /// Body rates p, q, r, rad/s.
    pub body_rate_rad_s: [f64; 3],
}

const POSITION: [&str; 3] = ["x_m", "y_m", "z_m"];
const VELOCITY: [&str; 3] = ["vx_m_s", "vy_m_s", "vz_m_s"];
const EULER: [&str; 3] = ["roll_rad", "pitch_rad", "yaw_rad"];
const RATE: [&str; 3] = ["p_rad_s", "q_rad_s", "r_rad_s"];

fn report(
    time_s: f64,
    state: &'static str,
    value: f64,
    limit: f64,
    reason: DivergenceReason,
) -> Divergence {
    Divergence {
        time_s,
        state,
        value,
        limit,
        reason,
        detail: String::new(),
    }
}

/// Check one plant state against the limits; `start_m` is the horizontal start point.
///
/// Order: non-finite values first (any state), then the floor, height, tilt, body rate, speed
/// and excursion limits. Returns the first failure.
///
/// # Example
/// ```
/// use quad_sim::sim::{DivergenceLimits, DivergenceReason, EnvelopeState, check_envelope};
/// let mut s = EnvelopeState {
///     position_m: [0.0, 0.0, 1.0], velocity_m_s: [0.0; 3],
///     euler_rad: [0.0; 3], body_rate_rad_s: [0.0; 3],
/// };
/// let l = DivergenceLimits::default();
/// assert!(check_envelope(0.0, &s, [0.0, 0.0], &l).is_none());
/// s.euler_rad[1] = f64::NAN;
/// let d = check_envelope(2.5, &s, [0.0, 0.0], &l).unwrap();
/// assert_eq!((d.state, d.reason), ("pitch_rad", DivergenceReason::NonFinite));
/// ```
pub fn check_envelope(
    time_s: f64,
    s: &EnvelopeState,
    start_m: [f64; 2],
    limits: &DivergenceLimits,
) -> Option<Divergence> {
    let groups = [
        (&s.position_m, &POSITION),
        (&s.velocity_m_s, &VELOCITY),
        (&s.euler_rad, &EULER),
        (&s.body_rate_rad_s, &RATE),
    ];
    for (values, names) in groups {
        for (v, n) in values.iter().zip(names.iter()) {
            if !v.is_finite() {
                return Some(report(time_s, n, *v, f64::NAN, DivergenceReason::NonFinite));
            }
        }
    }
    let z = s.position_m[2];
    if z < limits.min_height_m {
        return Some(report(
            time_s,
            "z_m",
            z,
            limits.min_height_m,
            DivergenceReason::HitTheFloor,
        ));
    }
    if z > limits.max_height_m {
        return Some(report(
            time_s,
            "z_m",
            z,
            limits.max_height_m,
            DivergenceReason::LimitExceeded,
        ));
    }
    for (v, name) in s.euler_rad.iter().zip(EULER).take(2) {
        if v.abs() > limits.max_tilt_rad {
            return Some(report(
                time_s,
                name,
                *v,
                limits.max_tilt_rad,
                DivergenceReason::LimitExceeded,
            ));
        }
    }
    for (v, name) in s.body_rate_rad_s.iter().zip(RATE) {
        if v.abs() > limits.max_body_rate_rad_s {
            return Some(report(
                time_s,
                name,
                *v,
                limits.max_body_rate_rad_s,
                DivergenceReason::LimitExceeded,
            ));
        }
    }
    let [vx, vy, vz] = s.velocity_m_s;
    let speed = (vx * vx + vy * vy + vz * vz).sqrt();
    if speed > limits.max_speed_m_s {
        return Some(report(
            time_s,
            "speed_m_s",
            speed,
            limits.max_speed_m_s,
            DivergenceReason::LimitExceeded,
        ));
    }
    let excursion = (s.position_m[0] - start_m[0]).hypot(s.position_m[1] - start_m[1]);
    if excursion > limits.max_excursion_m {
        return Some(report(
            time_s,
            "horizontal_excursion_m",
            excursion,
            limits.max_excursion_m,
            DivergenceReason::LimitExceeded,
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level() -> EnvelopeState {
        EnvelopeState {
            position_m: [1.0, 2.0, 1.0],
            velocity_m_s: [0.1, 0.0, 0.0],
            euler_rad: [0.0; 3],
            body_rate_rad_s: [0.0; 3],
        }
    }

    #[test]
    fn each_limit_is_reported_with_its_state() {
        let l = DivergenceLimits::default();
        type Case = (&'static str, DivergenceReason, fn(&mut EnvelopeState));
        let cases: [Case; 7] = [
            ("z_m", DivergenceReason::HitTheFloor, |s| {
                s.position_m[2] = -0.01;
            }),
            ("z_m", DivergenceReason::LimitExceeded, |s| {
                s.position_m[2] = 25.0;
            }),
            ("roll_rad", DivergenceReason::LimitExceeded, |s| {
                s.euler_rad[0] = -1.5;
            }),
            ("r_rad_s", DivergenceReason::LimitExceeded, |s| {
                s.body_rate_rad_s[2] = 30.0;
            }),
            ("speed_m_s", DivergenceReason::LimitExceeded, |s| {
                s.velocity_m_s = [15.0, 15.0, 0.0];
            }),
            (
                "horizontal_excursion_m",
                DivergenceReason::LimitExceeded,
                |s| {
                    s.position_m[0] = 60.0;
                },
            ),
            ("vy_m_s", DivergenceReason::NonFinite, |s| {
                s.velocity_m_s[1] = f64::INFINITY;
            }),
        ];
        assert!(check_envelope(0.0, &level(), [1.0, 2.0], &l).is_none());
        for (state, reason, spoil) in cases {
            let mut s = level();
            spoil(&mut s);
            let d = check_envelope(3.0, &s, [1.0, 2.0], &l).expect(state);
            assert_eq!((d.state, d.reason), (state, reason));
            assert_eq!(d.time_s, 3.0);
            assert!(d.to_string().contains(state));
        }
    }
}
