//! The checks of every value of a scenario; an error names the bad field by its path.

use core::f64::consts::PI;

use super::{Reference, Scenario};
use crate::sim::config::{ConfigError, PositionControl, check_range};

impl Reference {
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
            Self::Square {
                corner_x_m,
                corner_y_m,
                side_m,
                average_speed_m_s,
                height_m,
                yaw_rad,
                start_s,
            } => {
                let f = |name: &str| format!("reference.square.{name}");
                check_range(&f("corner_x_m"), *corner_x_m, -1.0e3, 1.0e3, "|x| <= 1 km")?;
                check_range(&f("corner_y_m"), *corner_y_m, -1.0e3, 1.0e3, "|y| <= 1 km")?;
                check_range(&f("side_m"), *side_m, 0.1, 100.0, "0.1 m <= side <= 100 m")?;
                check_range(
                    &f("average_speed_m_s"),
                    *average_speed_m_s,
                    0.01,
                    5.0,
                    "0.01 m/s <= average speed <= 5 m/s",
                )?;
                check_range(&f("height_m"), *height_m, 0.3, 10.0, HEIGHT)?;
                check_range(&f("yaw_rad"), *yaw_rad, -PI, PI, "|yaw| <= pi")?;
                check_range(&f("start_s"), *start_s, 0.0, 1.0e5, "0 s <= start <= 1e5 s")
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
                let f = |name: &str| format!("reference.figure_eight.{name}");
                check_range(&f("center_x_m"), *center_x_m, -1.0e3, 1.0e3, "|x| <= 1 km")?;
                check_range(&f("center_y_m"), *center_y_m, -1.0e3, 1.0e3, "|y| <= 1 km")?;
                let size = "0.1 m <= half size <= 100 m";
                check_range(&f("half_length_m"), *half_length_m, 0.1, 100.0, size)?;
                check_range(&f("half_width_m"), *half_width_m, 0.1, 100.0, size)?;
                // The period 2 pi sqrt(A^2 + B^2) / v must lie in quad-control's 0.5..1e4 s.
                let size = half_length_m.hypot(*half_width_m);
                check_range(
                    &f("peak_speed_m_s"),
                    *peak_speed_m_s,
                    2.0 * PI * size / 1.0e4,
                    (2.0 * PI * size / 0.5).min(5.0),
                    "a peak speed of at most 5 m/s and a period within 0.5..1e4 s",
                )?;
                check_range(&f("height_m"), *height_m, 0.3, 10.0, HEIGHT)?;
                check_range(&f("yaw_rad"), *yaw_rad, -PI, PI, "|yaw| <= pi")?;
                check_range(&f("start_s"), *start_s, 0.0, 1.0e5, "0 s <= start <= 1e5 s")
            }
        }
    }
}

impl Scenario {
    /// Check every value; the error names the first bad field with its path.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.config.position_control != PositionControl::Cascaded && !self.reference.is_global()
        {
            return Err(ConfigError::NonPhysical {
                field: "config.position_control".to_owned(),
                value: f64::NAN,
                expected: "\"cascaded\" for a local reference (the others track a position)",
            });
        }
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
}
