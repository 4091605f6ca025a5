//! What the drone is asked to follow, and the set point it gives at each instant.

use core::f64::consts::PI;

use quad_control::{Circle, FigureEight, MinimumJerkPath, Trajectory, TrajectorySample};
use serde::{Deserialize, Serialize};

/// One piecewise-constant local set point, active from `at_s` until the next one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocalStep {
    /// Start time of this set point, s.
    pub at_s: f64,
    /// Height above the floor, m (earth z up).
    pub height_m: f64,
    /// Roll set point, rad (positive: right side down, accelerates toward -y).
    pub roll_rad: f64,
    /// Pitch set point, rad (positive: nose down, accelerates toward +x).
    pub pitch_rad: f64,
    /// Yaw set point, rad (positive: counter-clockwise seen from above).
    pub yaw_rad: f64,
}

/// One global waypoint, active from `at_s` until the next one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Start time of this waypoint, s.
    pub at_s: f64,
    /// Earth x, m.
    pub x_m: f64,
    /// Earth y, m.
    pub y_m: f64,
}

/// What the drone is asked to follow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Reference {
    /// The drone sits still and level on the floor with motors off; only the sensors and the
    /// filter bank run (figure 5.9).
    AtRest,
    /// Local reference following (figure 5.12): height and attitude set points, no global loop.
    Local {
        /// Set points in time order; the first starts at 0 s.
        steps: Vec<LocalStep>,
    },
    /// Point-to-point global tracking (figure 5.14) at fixed height and yaw.
    Waypoints {
        /// Height, m.
        height_m: f64,
        /// Yaw, rad.
        yaw_rad: f64,
        /// Waypoints in time order; the first starts at 0 s.
        points: Vec<Waypoint>,
    },
    /// Circle tracking (figure 5.16) at fixed height and yaw, counter-clockwise from
    /// `(center_x + radius, center_y)`, starting to move at `start_s`.
    Circle {
        /// Centre x, m.
        center_x_m: f64,
        /// Centre y, m.
        center_y_m: f64,
        /// Radius, m.
        radius_m: f64,
        /// Time for one lap, s.
        period_s: f64,
        /// Height, m.
        height_m: f64,
        /// Yaw, rad.
        yaw_rad: f64,
        /// Time at which the reference starts to move, s.
        start_s: f64,
    },
    /// A square flown three times through its corners (counter-clockwise from
    /// `(corner_x, corner_y)`), one minimum-jerk quintic per side (quad-control's
    /// `MinimumJerkPath`), at rest at the start and the end, at fixed height and yaw (issue 18).
    Square {
        /// First corner x, m.
        corner_x_m: f64,
        /// First corner y, m.
        corner_y_m: f64,
        /// Side, m.
        side_m: f64,
        /// Average speed along each side, m/s.
        average_speed_m_s: f64,
        /// Height, m.
        height_m: f64,
        /// Yaw, rad.
        yaw_rad: f64,
        /// Time at which the reference starts to move, s.
        start_s: f64,
    },
    /// A figure eight (lemniscate of Gerono, quad-control's `FigureEight`) at fixed height and
    /// yaw: `x = cx + A sin(w t)`, `y = cy + B sin(2 w t) / 2`, `w` from the peak speed.
    FigureEight {
        /// Centre x, m.
        center_x_m: f64,
        /// Centre y, m.
        center_y_m: f64,
        /// Half length A along x, m.
        half_length_m: f64,
        /// Half width B along y, m.
        half_width_m: f64,
        /// Speed at the crossing (the highest), m/s.
        peak_speed_m_s: f64,
        /// Height, m.
        height_m: f64,
        /// Yaw, rad.
        yaw_rad: f64,
        /// Time at which the reference starts to move, s.
        start_s: f64,
    },
}

/// The set point at one instant, as the references above define it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Setpoint {
    /// Height, m.
    pub height_m: f64,
    /// Roll, rad (ignored while the global loop is active).
    pub roll_rad: f64,
    /// Pitch, rad (ignored while the global loop is active).
    pub pitch_rad: f64,
    /// Yaw, rad.
    pub yaw_rad: f64,
    /// Global position set point (x, y), m, when the global loop is active.
    pub position_m: Option<[f64; 2]>,
    /// Reference velocity (x, y), m/s, when the global loop is active (zero for waypoints).
    pub velocity_m_s: Option<[f64; 2]>,
}

impl Reference {
    /// The set point at time `t_s`.
    ///
    /// Circle: `p(t) = c + R (cos w t', sin w t')`, `v(t) = R w (-sin w t', cos w t')`,
    /// `w = 2 pi / period`, `t' = max(0, t - start)`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_sim::sim::Reference;
    /// let c = Reference::Circle {
    ///     center_x_m: 2.8, center_y_m: 2.9, radius_m: 0.6, period_s: 20.0,
    ///     height_m: 1.0, yaw_rad: 0.0, start_s: 0.0,
    /// };
    /// let s = c.setpoint(5.0); // a quarter lap
    /// let p = s.position_m.unwrap();
    /// assert_relative_eq!(p[0], 2.8, epsilon = 1e-12);
    /// assert_relative_eq!(p[1], 3.5, epsilon = 1e-12);
    /// ```
    pub fn setpoint(&self, t_s: f64) -> Setpoint {
        match self {
            Self::AtRest => Setpoint::default(),
            Self::Local { steps } => {
                let s = steps
                    .iter()
                    .rev()
                    .find(|s| s.at_s <= t_s)
                    .or(steps.first())
                    .copied()
                    .unwrap_or(LocalStep {
                        at_s: 0.0,
                        height_m: 0.0,
                        roll_rad: 0.0,
                        pitch_rad: 0.0,
                        yaw_rad: 0.0,
                    });
                Setpoint {
                    height_m: s.height_m,
                    roll_rad: s.roll_rad,
                    pitch_rad: s.pitch_rad,
                    yaw_rad: s.yaw_rad,
                    position_m: None,
                    velocity_m_s: None,
                }
            }
            Self::Waypoints {
                height_m,
                yaw_rad,
                points,
            } => {
                let p = points
                    .iter()
                    .rev()
                    .find(|p| p.at_s <= t_s)
                    .or(points.first())
                    .map_or([0.0, 0.0], |p| [p.x_m, p.y_m]);
                Setpoint {
                    height_m: *height_m,
                    yaw_rad: *yaw_rad,
                    position_m: Some(p),
                    velocity_m_s: Some([0.0, 0.0]),
                    ..Setpoint::default()
                }
            }
            Self::Square {
                height_m, yaw_rad, ..
            }
            | Self::FigureEight {
                height_m, yaw_rad, ..
            } => {
                let r = self.trajectory_sample(t_s).unwrap_or_default();
                let f = |v: [f32; 3]| [f64::from(v[0]), f64::from(v[1])];
                Setpoint {
                    height_m: *height_m,
                    yaw_rad: *yaw_rad,
                    position_m: Some(f(r.position_m)),
                    velocity_m_s: Some(f(r.velocity_m_s)),
                    ..Setpoint::default()
                }
            }
            Self::Circle {
                center_x_m,
                center_y_m,
                radius_m,
                period_s,
                height_m,
                yaw_rad,
                start_s,
            } => {
                let w = 2.0 * PI / period_s;
                let tp = (t_s - start_s).max(0.0);
                let (s, c) = (w * tp).sin_cos();
                let moving = if t_s >= *start_s { 1.0 } else { 0.0 };
                Setpoint {
                    height_m: *height_m,
                    yaw_rad: *yaw_rad,
                    position_m: Some([center_x_m + radius_m * c, center_y_m + radius_m * s]),
                    velocity_m_s: Some([-radius_m * w * s * moving, radius_m * w * c * moving]),
                    ..Setpoint::default()
                }
            }
        }
    }

    /// True when the global (camera) loop flies this reference.
    pub const fn is_global(&self) -> bool {
        matches!(
            self,
            Self::Waypoints { .. }
                | Self::Circle { .. }
                | Self::Square { .. }
                | Self::FigureEight { .. }
        )
    }

    /// The reference with its derivatives at time `t_s` for the feed-forward and geometric
    /// controllers (earth frame, f32 as quad-control takes them): waypoints held still, the
    /// circle's closed form from `start_s` (at rest at its start before), the square's and the
    /// figure eight's from quad-control's trajectories. `None` for the local references, and
    /// for shape parameters quad-control's trajectories refuse (the scenario's validation
    /// refuses them first).
    pub fn trajectory_sample(&self, t_s: f64) -> Option<TrajectorySample> {
        let at = |x: f64, y: f64, h: f64, yaw: f64| TrajectorySample {
            position_m: [x as f32, y as f32, h as f32],
            yaw_rad: yaw as f32,
            ..TrajectorySample::default()
        };
        let lift = |mut s: TrajectorySample, h: f64| {
            s.position_m[2] = h as f32;
            s
        };
        match self {
            Self::AtRest | Self::Local { .. } => None,
            Self::Waypoints {
                height_m, yaw_rad, ..
            } => {
                let p = self.setpoint(t_s).position_m?;
                Some(at(p[0], p[1], *height_m, *yaw_rad))
            }
            Self::Circle {
                center_x_m,
                center_y_m,
                radius_m,
                period_s,
                height_m,
                yaw_rad,
                start_s,
            } => {
                let c = Circle::new(
                    [*center_x_m as f32, *center_y_m as f32, *height_m as f32],
                    *radius_m as f32,
                    *period_s as f32,
                    0.0,
                    *yaw_rad as f32,
                )
                .ok()?;
                if t_s < *start_s {
                    return Some(at(center_x_m + radius_m, *center_y_m, *height_m, *yaw_rad));
                }
                c.sample((t_s - start_s) as f32).ok()
            }
            Self::Square {
                corner_x_m,
                corner_y_m,
                side_m,
                average_speed_m_s,
                height_m,
                yaw_rad,
                start_s,
            } => {
                let (x, y, d) = (*corner_x_m as f32, *corner_y_m as f32, *side_m as f32);
                let corners = [[x, y], [x + d, y], [x + d, y + d], [x, y + d]];
                let lap: [[f32; 3]; 13] = core::array::from_fn(|k| {
                    let [cx, cy] = corners[k % 4];
                    [cx, cy, *height_m as f32]
                });
                let path = MinimumJerkPath::with_average_speed(
                    lap,
                    *yaw_rad as f32,
                    *average_speed_m_s as f32,
                )
                .ok()?;
                path.sample((t_s - start_s) as f32).ok()
            }
            Self::FigureEight {
                center_x_m,
                center_y_m,
                half_length_m,
                half_width_m,
                peak_speed_m_s,
                height_m,
                yaw_rad,
                start_s,
            } => {
                let f = FigureEight::with_peak_speed(
                    [*center_x_m as f32, *center_y_m as f32, *height_m as f32],
                    *half_length_m as f32,
                    *half_width_m as f32,
                    *peak_speed_m_s as f32,
                    *yaw_rad as f32,
                )
                .ok()?;
                if t_s < *start_s {
                    return Some(at(*center_x_m, *center_y_m, *height_m, *yaw_rad));
                }
                f.sample((t_s - start_s) as f32)
                    .ok()
                    .map(|s| lift(s, *height_m))
            }
        }
    }
}
