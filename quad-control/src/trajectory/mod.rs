//! Trajectories: what a position controller tracks, as position, velocity, acceleration and
//! jerk, with yaw and yaw rate, at any time.
//!
//! A waypoint list or a step in the set point asks the controller for a position it cannot
//! reach at once, and a controller without the reference's velocity lags a moving one by
//! `kd v / kp` (the thesis circle's tangential error). A trajectory gives the controller the
//! derivatives as well, exactly, so that feed-forward can cancel that lag.
//!
//! - [`MinimumJerkPath`]: through timed waypoints, one quintic per segment (the minimum-jerk
//!   curve between its end states, Flash and Hogan 1985), continuous in position, velocity and
//!   acceleration at every waypoint, at rest at both ends.
//! - [`Circle`] and [`FigureEight`]: closed-form periodic paths with exact derivatives.
//!
//! Frames and units: the earth frame of the flight controller (x, y horizontal, z up), m, s,
//! rad; time from the trajectory's own start. f32, no heap; evaluation never panics.

mod path;
mod periodic;
mod quintic;

use core::fmt;

pub use path::{MinimumJerkPath, Waypoint};
pub use periodic::{Circle, FigureEight};

/// One sample of a trajectory: the reference and its time derivatives, earth frame (z up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrajectorySample {
    /// Position, m.
    pub position_m: [f32; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f32; 3],
    /// Acceleration, m/s^2 (kinematic: gravity not included).
    pub acceleration_m_s2: [f32; 3],
    /// Jerk, m/s^3.
    pub jerk_m_s3: [f32; 3],
    /// Yaw (ZYX), rad.
    pub yaw_rad: f32,
    /// Yaw rate (the Euler yaw's derivative), rad/s.
    pub yaw_rate_rad_s: f32,
}

/// A reference a position controller can track: a sample for any time.
pub trait Trajectory {
    /// The sample at `t_s` seconds from the trajectory's start. Before the start, the start
    /// (at rest where the trajectory starts at rest); after the end of a finite trajectory, its
    /// end.
    ///
    /// # Errors
    /// [`TrajectoryError::NonFiniteTime`] for a NaN or infinite `t_s`.
    fn sample(&self, t_s: f32) -> Result<TrajectorySample, TrajectoryError>;

    /// The time at which the trajectory ends, s, or `None` for a periodic one.
    fn duration_s(&self) -> Option<f32>;
}

/// Why a trajectory cannot be built or sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// A parameter (named) is NaN, infinite or outside its documented range.
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
    },
    /// Waypoint times are not strictly increasing from a finite first time, or fewer than two
    /// waypoints were given.
    InvalidTiming,
    /// The sample time is NaN or infinite.
    NonFiniteTime,
}

impl fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrajectoryError::InvalidParameter { name } => {
                write!(f, "invalid trajectory parameter: `{name}`")
            }
            TrajectoryError::InvalidTiming => f.write_str(
                "trajectory needs at least two waypoints at strictly increasing finite times",
            ),
            TrajectoryError::NonFiniteTime => f.write_str("trajectory sample time is not finite"),
        }
    }
}

impl core::error::Error for TrajectoryError {}

/// `Ok(t)` for a finite time.
fn finite_time(t_s: f32) -> Result<f32, TrajectoryError> {
    if t_s.is_finite() {
        Ok(t_s)
    } else {
        Err(TrajectoryError::NonFiniteTime)
    }
}
