//! The thesis' set-up (the Kinect area, the hover height) and its chapter 5 experiments as
//! named [`Scenario`] constructors.

use super::{GlobalFilter, LocalFilter, LocalStep, MetricsWindow, Reference, Scenario, Waypoint};
use crate::sim::config::SimConfig;

/// Centre of the thesis' Kinect area: the `Mid` point of table 3.2, m.
pub const CAMERA_CENTER_M: [f64; 2] = [2.799, 2.923];

/// Valid x range of the Kinect model (equation 3.10), m.
pub const CAMERA_X_RANGE_M: [f64; 2] = [1.641, 3.936];

/// Valid y range of the Kinect model (equation 3.10), m.
pub const CAMERA_Y_RANGE_M: [f64; 2] = [2.009, 3.837];

/// Hover height of the thesis-style experiments, m (well above the 0.26 m sonar threshold).
pub const HOVER_HEIGHT_M: f64 = 1.0;

impl Scenario {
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
    /// 15 degrees until 7.5 s, with the plant's drag ([`crate::sim::Drag::Auto`]: the models'
    /// rotor drag) or without ([`crate::sim::Drag::Off`], the thesis' model). The loop is
    /// [`crate::sim::Mode::Observe`]: the true attitude is fed back, so the step is the same clean
    /// 15 degrees for every filter, and the realistic sensors feed the filter bank.
    pub fn filters_roll_step(seed: u64, drag: bool) -> Self {
        let mut config = SimConfig::realistic(seed);
        config.mode = crate::sim::Mode::Observe;
        config.drag = if drag {
            crate::sim::Drag::Auto
        } else {
            crate::sim::Drag::Off
        };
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
