//! Scenarios: what the drone is asked to do, for how long, with which filters; the thesis
//! experiments of chapter 5 as named constructors; loading from a JSON scenario file.

use core::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::config::{ConfigError, SimConfig, check_range};

/// Local (attitude) estimator: the four ways of section 4.2 to get an angle from the gyro.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LocalFilter {
    /// Plain gyro integral (no correction; drifts with the bias).
    DirectIntegration,
    /// Gyro integral through a first-order high-pass filter (equation 4.9), the thesis' choice.
    HighPass,
    /// Complementary filter of gyro and accelerometer angle (equations 4.13 to 4.15).
    Complementary,
    /// Two-state angle/bias Kalman filter (equations 4.17 to 4.24).
    Kalman,
}

impl LocalFilter {
    /// All four, in the order of figure 5.9.
    pub const ALL: [Self; 4] = [
        Self::DirectIntegration,
        Self::HighPass,
        Self::Complementary,
        Self::Kalman,
    ];

    /// A short name for columns and legends.
    pub const fn name(self) -> &'static str {
        match self {
            Self::DirectIntegration => "direct",
            Self::HighPass => "high_pass",
            Self::Complementary => "complementary",
            Self::Kalman => "kalman",
        }
    }
}

/// Global (position) estimator of section 4.4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GlobalFilter {
    /// First-order low-pass position and velocity filters (equations 4.27 to 4.30), the
    /// thesis' choice.
    LowPass,
    /// Complementary filter of camera position and estimated acceleration (figure 4.11).
    Complementary,
    /// Position/velocity Kalman filter with acceleration input (equations 4.35 to 4.37).
    Kalman,
}

impl GlobalFilter {
    /// All three, in the order of figure 5.14.
    pub const ALL: [Self; 3] = [Self::LowPass, Self::Complementary, Self::Kalman];

    /// A short name for columns and legends.
    pub const fn name(self) -> &'static str {
        match self {
            Self::LowPass => "low_pass",
            Self::Complementary => "complementary",
            Self::Kalman => "kalman",
        }
    }
}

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
        matches!(self, Self::Waypoints { .. } | Self::Circle { .. })
    }

    fn validate(&self) -> Result<(), ConfigError> {
        const HEIGHT: &str = "0.3 m (sonar threshold 0.26 m) <= height <= 10 m";
        const ANGLE: &str = "|angle| <= 45 degrees";
        const TIME: &str = "0 s <= time <= 1e5 s, in increasing order";
        let quarter = PI / 4.0;
        match self {
            Self::AtRest => Ok(()),
            Self::Local { steps } => {
                if steps.is_empty() {
                    return Err(ConfigError::Missing {
                        field: "reference.local.steps".to_owned(),
                    });
                }
                let mut last = 0.0;
                for (i, s) in steps.iter().enumerate() {
                    let f = |name: &str| format!("reference.local.steps[{i}].{name}");
                    check_range(&f("at_s"), s.at_s, last, 1.0e5, TIME)?;
                    last = s.at_s;
                    check_range(&f("height_m"), s.height_m, 0.3, 10.0, HEIGHT)?;
                    check_range(&f("roll_rad"), s.roll_rad, -quarter, quarter, ANGLE)?;
                    check_range(&f("pitch_rad"), s.pitch_rad, -quarter, quarter, ANGLE)?;
                    check_range(&f("yaw_rad"), s.yaw_rad, -PI, PI, "|yaw| <= pi")?;
                }
                Ok(())
            }
            Self::Waypoints {
                height_m,
                yaw_rad,
                points,
            } => {
                check_range("reference.waypoints.height_m", *height_m, 0.3, 10.0, HEIGHT)?;
                check_range(
                    "reference.waypoints.yaw_rad",
                    *yaw_rad,
                    -PI,
                    PI,
                    "|yaw| <= pi",
                )?;
                if points.is_empty() {
                    return Err(ConfigError::Missing {
                        field: "reference.waypoints.points".to_owned(),
                    });
                }
                let mut last = 0.0;
                for (i, p) in points.iter().enumerate() {
                    let f = |name: &str| format!("reference.waypoints.points[{i}].{name}");
                    check_range(&f("at_s"), p.at_s, last, 1.0e5, TIME)?;
                    last = p.at_s;
                    check_range(&f("x_m"), p.x_m, -1.0e3, 1.0e3, "|x| <= 1 km")?;
                    check_range(&f("y_m"), p.y_m, -1.0e3, 1.0e3, "|y| <= 1 km")?;
                }
                Ok(())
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
                let f = |name: &str| format!("reference.circle.{name}");
                check_range(&f("center_x_m"), *center_x_m, -1.0e3, 1.0e3, "|x| <= 1 km")?;
                check_range(&f("center_y_m"), *center_y_m, -1.0e3, 1.0e3, "|y| <= 1 km")?;
                check_range(
                    &f("radius_m"),
                    *radius_m,
                    0.01,
                    100.0,
                    "0.01 m <= radius <= 100 m",
                )?;
                check_range(
                    &f("period_s"),
                    *period_s,
                    1.0,
                    1.0e4,
                    "1 s <= period <= 1e4 s",
                )?;
                // Centripetal acceleration R w^2 must stay below g tan(20 deg): more would ask
                // for a tilt the thesis' controller never flies.
                check_range(
                    &f("period_s"),
                    *period_s,
                    2.0 * PI * (radius_m / (9.81 * 20_f64.to_radians().tan())).sqrt(),
                    1.0e4,
                    "a period long enough that radius * (2 pi / period)^2 <= g tan(20 deg)",
                )?;
                check_range(&f("height_m"), *height_m, 0.3, 10.0, HEIGHT)?;
                check_range(&f("yaw_rad"), *yaw_rad, -PI, PI, "|yaw| <= pi")?;
                check_range(&f("start_s"), *start_s, 0.0, 1.0e5, "0 s <= start <= 1e5 s")
            }
        }
    }
}

/// When the metrics of a run are computed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsWindow {
    /// Metrics use samples from this time on, s (skips the start-up transient).
    pub from_s: f64,
}

/// A complete experiment: what to fly, how long, with which filters, and the loop settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name, used for file names (`target/thesis/<name>.csv`).
    pub name: String,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Initial earth-frame position (x, y, z), m; the drone starts level, at rest, hovering
    /// (motors at hover speed) unless the reference is [`Reference::AtRest`].
    pub initial_position_m: [f64; 3],
    /// Initial yaw, rad.
    #[serde(default)]
    pub initial_yaw_rad: f64,
    /// The reference to follow.
    pub reference: Reference,
    /// The local filter whose angle is fed back in realistic mode.
    #[serde(default = "default_local")]
    pub local_filter: LocalFilter,
    /// The global filter whose position and velocity are fed back in realistic mode.
    #[serde(default = "default_global")]
    pub global_filter: GlobalFilter,
    /// When the metrics start.
    #[serde(default = "default_window")]
    pub metrics: MetricsWindow,
    /// Loop settings.
    #[serde(default)]
    pub config: SimConfig,
}

fn default_local() -> LocalFilter {
    LocalFilter::HighPass
}
fn default_global() -> GlobalFilter {
    GlobalFilter::LowPass
}
fn default_window() -> MetricsWindow {
    MetricsWindow { from_s: 0.0 }
}

/// Centre of the thesis' Kinect area: the `Mid` point of table 3.2, m.
pub const CAMERA_CENTER_M: [f64; 2] = [2.799, 2.923];

/// Valid x range of the Kinect model (equation 3.10), m.
pub const CAMERA_X_RANGE_M: [f64; 2] = [1.641, 3.936];

/// Valid y range of the Kinect model (equation 3.10), m.
pub const CAMERA_Y_RANGE_M: [f64; 2] = [2.009, 3.837];

/// Hover height of the thesis-style experiments, m (well above the 0.26 m sonar threshold).
pub const HOVER_HEIGHT_M: f64 = 1.0;

impl Scenario {
    /// Parse a JSON scenario file and validate it.
    ///
    /// A missing or unknown field is reported by name with its line and column; a
    /// non-physical value by its path (see [`Scenario::validate`]).
    ///
    /// # Example
    /// ```
    /// use quad_sim::sim::{ConfigError, Scenario};
    /// let json = r#"{ "name": "hover", "duration_s": 5.0,
    ///                 "initial_position_m": [0.0, 0.0, 1.0],
    ///                 "reference": { "local": { "steps": [
    ///                     { "at_s": 0.0, "height_m": 1.0, "roll_rad": 0.0,
    ///                       "pitch_rad": 0.0, "yaw_rad": 0.0 } ] } } }"#;
    /// assert!(Scenario::from_json(json).is_ok());
    /// let missing = json.replace(r#""duration_s": 5.0,"#, "");
    /// let e = Scenario::from_json(&missing).unwrap_err();
    /// assert!(e.to_string().contains("duration_s"));
    /// ```
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let s: Self = serde_json::from_str(text).map_err(|e| ConfigError::Parse {
            message: e.to_string(),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario as pretty JSON (the format [`Scenario::from_json`] reads).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Check every value; the error names the first bad field with its path.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.name.trim().is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(ConfigError::Missing {
                field: "name (non-empty, letters, digits, '_' or '-')".to_owned(),
            });
        }
        check_range(
            "duration_s",
            self.duration_s,
            0.01,
            1.0e5,
            "0.01 s <= duration <= 1e5 s",
        )?;
        for (i, v) in self.initial_position_m.iter().enumerate() {
            check_range(
                &format!("initial_position_m[{i}]"),
                *v,
                -1.0e3,
                1.0e3,
                "|coordinate| <= 1 km",
            )?;
        }
        if !matches!(self.reference, Reference::AtRest) {
            check_range(
                "initial_position_m[2]",
                self.initial_position_m[2],
                0.3,
                10.0,
                "0.3 m <= initial height <= 10 m (the drone starts hovering)",
            )?;
        }
        check_range(
            "initial_yaw_rad",
            self.initial_yaw_rad,
            -PI,
            PI,
            "|yaw| <= pi",
        )?;
        check_range(
            "metrics.from_s",
            self.metrics.from_s,
            0.0,
            self.duration_s,
            "0 s <= metrics start <= duration",
        )?;
        self.reference.validate()?;
        self.config.validate()
    }

    fn base(name: &str, duration_s: f64, reference: Reference, config: SimConfig) -> Self {
        Self {
            name: name.to_owned(),
            duration_s,
            initial_position_m: [CAMERA_CENTER_M[0], CAMERA_CENTER_M[1], HOVER_HEIGHT_M],
            initial_yaw_rad: 0.0,
            reference,
            local_filter: LocalFilter::HighPass,
            global_filter: GlobalFilter::LowPass,
            metrics: MetricsWindow { from_s: 0.0 },
            config,
        }
    }

    fn level(at_s: f64, height_m: f64) -> LocalStep {
        LocalStep {
            at_s,
            height_m,
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: 0.0,
        }
    }

    /// Height steps (figure 5.12): hover at 1 m, step to 1.5 m at 1 s, down to 0.8 m at 6 s,
    /// up to 1.2 m at 11 s; 16 s in all.
    pub fn height_steps(config: SimConfig) -> Self {
        let steps = vec![
            Self::level(0.0, 1.0),
            Self::level(1.0, 1.5),
            Self::level(6.0, 0.8),
            Self::level(11.0, 1.2),
        ];
        Self::base("height_steps", 16.0, Reference::Local { steps }, config)
    }

    /// A 15 degree attitude step on one channel (figure 5.12): level hover for `at_s`, the step
    /// for `hold_s`, then level again until `at_s + hold_s + 2 s`.
    ///
    /// `channel` is `"roll"`, `"pitch"` or `"yaw"`; the angle is in rad. Anything else gives a
    /// height-only hover.
    pub fn attitude_step(
        channel: &str,
        angle_rad: f64,
        at_s: f64,
        hold_s: f64,
        config: SimConfig,
    ) -> Self {
        let mut step = Self::level(at_s, HOVER_HEIGHT_M);
        match channel {
            "roll" => step.roll_rad = angle_rad,
            "pitch" => step.pitch_rad = angle_rad,
            "yaw" => step.yaw_rad = angle_rad,
            _ => {}
        }
        let steps = vec![
            Self::level(0.0, HOVER_HEIGHT_M),
            step,
            Self::level(at_s + hold_s, HOVER_HEIGHT_M),
        ];
        let mut s = Self::base(
            &format!("{channel}_step"),
            at_s + hold_s + 2.0,
            Reference::Local { steps },
            config,
        );
        if channel == "yaw" {
            // Yaw does not move the drone: hold the step longer to see it settle.
            s.duration_s = at_s + hold_s + 3.0;
        }
        s
    }

    /// Local filters at rest (figure 5.9): three minutes level and still, motors off.
    pub fn filters_at_rest(seed: u64) -> Self {
        let mut s = Self::base(
            "filters_at_rest",
            180.0,
            Reference::AtRest,
            SimConfig::realistic(seed),
        );
        s.initial_position_m[2] = 0.0;
        s.config.record_rate_hz = 25.0;
        s
    }

    /// Local filters during a 15 degree roll step (figure 5.10): hover 4.5 s, then roll
    /// 15 degrees until 7.5 s, with or without body drag in the plant. The loop is
    /// [`super::Mode::Observe`]: the true attitude is fed back, so the step is the same clean
    /// 15 degrees for every filter, and the realistic sensors feed the filter bank.
    pub fn filters_roll_step(seed: u64, drag: bool) -> Self {
        let mut config = SimConfig::realistic(seed);
        config.mode = super::Mode::Observe;
        if drag {
            config.body_drag = Some(super::config::BodyDrag::ardrone_estimate());
        }
        let steps = vec![
            Self::level(0.0, HOVER_HEIGHT_M),
            LocalStep {
                roll_rad: 15_f64.to_radians(),
                ..Self::level(4.5, HOVER_HEIGHT_M)
            },
        ];
        let name = if drag {
            "filters_roll_step_drag"
        } else {
            "filters_roll_step"
        };
        let mut s = Self::base(name, 7.5, Reference::Local { steps }, config);
        s.config.record_rate_hz = 200.0;
        s
    }

    /// Point-to-point global tracking (figure 5.14): from the camera centre, 0.5 m along +x at
    /// 2 s, 0.5 m along +y at 10 s, back to the centre at 18 s; 26 s in all, at 1 m height and
    /// zero yaw, flying on `filter`.
    pub fn point_to_point(config: SimConfig, filter: GlobalFilter) -> Self {
        let [cx, cy] = CAMERA_CENTER_M;
        let points = vec![
            Waypoint {
                at_s: 0.0,
                x_m: cx,
                y_m: cy,
            },
            Waypoint {
                at_s: 2.0,
                x_m: cx + 0.5,
                y_m: cy,
            },
            Waypoint {
                at_s: 10.0,
                x_m: cx + 0.5,
                y_m: cy + 0.5,
            },
            Waypoint {
                at_s: 18.0,
                x_m: cx,
                y_m: cy,
            },
        ];
        let mut s = Self::base(
            &format!("point_to_point_{}", filter.name()),
            26.0,
            Reference::Waypoints {
                height_m: HOVER_HEIGHT_M,
                yaw_rad: 0.0,
                points,
            },
            config,
        );
        s.global_filter = filter;
        s
    }

    /// Circle tracking (figure 5.16): radius 0.6 m around the camera centre (inside the
    /// Kinect's valid area), one lap in 20 s, at 1 m and constant yaw `yaw_rad`; the drone
    /// starts hovering on the circle at `(cx + 0.6, cy)` and flies `laps` laps; metrics skip
    /// the first quarter lap.
    pub fn circle(config: SimConfig, filter: GlobalFilter, yaw_rad: f64, laps: f64) -> Self {
        let [cx, cy] = CAMERA_CENTER_M;
        let radius_m = 0.6;
        let period_s = 20.0;
        let start_s = 1.0;
        let yaw_deg = yaw_rad.to_degrees().round();
        let mut s = Self::base(
            &format!("circle_yaw{yaw_deg:.0}_{}", filter.name()),
            start_s + laps * period_s,
            Reference::Circle {
                center_x_m: cx,
                center_y_m: cy,
                radius_m,
                period_s,
                height_m: HOVER_HEIGHT_M,
                yaw_rad,
                start_s,
            },
            config,
        );
        s.initial_position_m = [cx + radius_m, cy, HOVER_HEIGHT_M];
        s.initial_yaw_rad = yaw_rad;
        s.global_filter = filter;
        s.metrics.from_s = start_s + period_s / 4.0;
        s
    }

    /// Hover at the camera centre for `duration_s` (the Monte Carlo hover flight), flying the
    /// global loop on the low-pass filter.
    pub fn hover(config: SimConfig, duration_s: f64) -> Self {
        let [cx, cy] = CAMERA_CENTER_M;
        let mut s = Self::base(
            "hover",
            duration_s,
            Reference::Waypoints {
                height_m: HOVER_HEIGHT_M,
                yaw_rad: 0.0,
                points: vec![Waypoint {
                    at_s: 0.0,
                    x_m: cx,
                    y_m: cy,
                }],
            },
            config,
        );
        s.metrics.from_s = (duration_s / 4.0).min(2.0);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis_scenarios() -> Vec<Scenario> {
        let p = SimConfig::perfect;
        let mut v = vec![
            Scenario::height_steps(p()),
            Scenario::attitude_step("roll", 0.26, 1.0, 1.0, p()),
            Scenario::filters_at_rest(3),
            Scenario::filters_roll_step(3, true),
            Scenario::hover(p(), 10.0),
        ];
        for f in GlobalFilter::ALL {
            v.push(Scenario::point_to_point(p(), f));
            v.push(Scenario::circle(p(), f, 0.0, 1.0));
            v.push(Scenario::circle(p(), f, PI / 4.0, 1.0));
        }
        v
    }

    #[test]
    fn thesis_scenarios_are_valid_and_round_trip_through_json() {
        for s in thesis_scenarios() {
            assert_eq!(s.validate(), Ok(()), "{}", s.name);
            let back = Scenario::from_json(&s.to_json()).unwrap();
            assert_eq!(back, s);
        }
    }

    #[test]
    fn circle_stays_inside_the_camera_area() {
        let s = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0);
        for k in 0..=400 {
            let p = s
                .reference
                .setpoint(f64::from(k) * 0.05)
                .position_m
                .unwrap();
            assert!(p[0] > CAMERA_X_RANGE_M[0] && p[0] < CAMERA_X_RANGE_M[1]);
            assert!(p[1] > CAMERA_Y_RANGE_M[0] && p[1] < CAMERA_Y_RANGE_M[1]);
        }
    }

    #[test]
    fn circle_velocity_is_the_derivative_of_position() {
        let s = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0);
        let h = 1e-5;
        for t in [1.5, 4.0, 13.3] {
            let a = s.reference.setpoint(t - h).position_m.unwrap();
            let b = s.reference.setpoint(t + h).position_m.unwrap();
            let v = s.reference.setpoint(t).velocity_m_s.unwrap();
            for i in 0..2 {
                approx::assert_relative_eq!((b[i] - a[i]) / (2.0 * h), v[i], epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn bad_scenario_values_name_their_field() {
        let mut s = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0);
        if let Reference::Circle { radius_m, .. } = &mut s.reference {
            *radius_m = -0.6;
        }
        let e = s.validate().unwrap_err();
        assert!(e.to_string().contains("reference.circle.radius_m"), "{e}");

        let mut s = Scenario::height_steps(SimConfig::perfect());
        if let Reference::Local { steps } = &mut s.reference {
            steps[2].at_s = 0.5; // out of order
        }
        let e = s.validate().unwrap_err();
        assert!(
            e.to_string().contains("reference.local.steps[2].at_s"),
            "{e}"
        );

        let mut s = Scenario::height_steps(SimConfig::perfect());
        s.config.camera_rate_hz = f64::NAN;
        let e = s.validate().unwrap_err();
        assert!(e.to_string().contains("config.camera_rate_hz"), "{e}");

        let json = s.to_json().replace("\"duration_s\"", "\"duration\"");
        let e = Scenario::from_json(&json).unwrap_err();
        assert!(e.to_string().contains("duration"), "{e}");
    }
}
