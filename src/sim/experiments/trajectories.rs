//! Trajectory tracking (issue 18, the thesis' chapter 7): the square, the figure eight and the
//! thesis circle flown by the cascade without feed-forward, with it, and by the geometric
//! controller, in perfect mode; and by the two cascades in realistic mode (the
//! FlightController, with `FlightController::track` for the feed-forward), with drag.

use super::{ExperimentOutput, Figure, fly, mode_name, tracking_error};
use crate::sim::config::PositionControl;
use crate::sim::engine::SimError;
use crate::sim::plot::{Panel, Series};
use crate::sim::record::Run;
use crate::sim::scenario::{
    CAMERA_CENTER_M, GlobalFilter, HOVER_HEIGHT_M, LocalFilter, MetricsWindow, Reference, Scenario,
};
use crate::sim::summary::{Claim, SummaryRow};
use crate::sim::{Mode, SimConfig};

/// The controllers compared, with the name each run carries.
const CONTROLLERS: [(PositionControl, &str); 3] = [
    (PositionControl::Cascaded, "cascaded"),
    (PositionControl::FeedForward, "feed_forward"),
    (PositionControl::Geometric, "geometric"),
];

/// Issue 18's bound on the RMS tracking error in perfect mode, m.
const PERFECT_RMS_BOUND_M: f64 = 0.05;
/// Issue 18's bound on the thesis circle's RMS tracking error in realistic mode, m.
const REALISTIC_CIRCLE_RMS_BOUND_M: f64 = 0.10;

/// A scenario of `reference` in `config` (its mode, sensors and drag) for each of
/// `controllers`, starting on the reference's start point. Outside perfect mode the position
/// filter is the Kalman filter (4.35-4.37): the feed-forward compares the reference's velocity
/// with the estimate's, and the low-pass filter's velocity lags enough to make the 1 m
/// square diverge (with the cascade on the Kalman attitude filter too).
fn scenarios(
    name: &str,
    reference: Reference,
    duration_s: f64,
    start_s: f64,
    config: &SimConfig,
    controllers: &[(PositionControl, &str)],
) -> Vec<Scenario> {
    let start = reference
        .trajectory_sample(0.0)
        .map_or(CAMERA_CENTER_M, |s| {
            [f64::from(s.position_m[0]), f64::from(s.position_m[1])]
        });
    controllers
        .iter()
        .map(|&(control, label)| Scenario {
            name: format!("trajectory_{name}_{label}"),
            duration_s,
            initial_position_m: [start[0], start[1], HOVER_HEIGHT_M],
            initial_yaw_rad: 0.0,
            reference: reference.clone(),
            local_filter: LocalFilter::HighPass,
            global_filter: if config.mode == Mode::Perfect {
                GlobalFilter::LowPass
            } else {
                GlobalFilter::Kalman
            },
            metrics: MetricsWindow { from_s: start_s },
            config: SimConfig {
                position_control: control,
                ..config.clone()
            },
        })
        .collect()
}

/// The 1 m square at 1 m/s (three laps), the figure eight 2 m by 1 m at 1.5 m/s peak (three
/// figures) and the thesis circle (two laps), each flown by the three position controllers in
/// perfect mode. Rows: the RMS tracking error of each (all of it, not only radial; the figure
/// eight after its first figure, which starts from rest on a reference already at its peak
/// speed), with issue 18's claims: at most half the cascade's on the square and the figure
/// eight for both new controllers, and at most 5 cm for the geometric controller (and for the
/// feed-forward cascade on the circle).
pub fn trajectory_tracking() -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let [cx, cy] = CAMERA_CENTER_M;
    let start_s = 1.0;
    let square = Reference::Square {
        corner_x_m: cx - 0.5,
        corner_y_m: cy - 0.5,
        side_m: 1.0,
        average_speed_m_s: 1.0,
        height_m: HOVER_HEIGHT_M,
        yaw_rad: 0.0,
        start_s,
    };
    let eight = Reference::FigureEight {
        center_x_m: cx,
        center_y_m: cy,
        half_length_m: 1.0,
        half_width_m: 0.5,
        peak_speed_m_s: 1.5,
        height_m: HOVER_HEIGHT_M,
        yaw_rad: 0.0,
        start_s,
    };
    let eight_period_s = 2.0 * core::f64::consts::PI * 1.0f64.hypot(0.5) / 1.5;
    let mut circle = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 2.0);
    let circle_start = circle.metrics.from_s;
    let circle_reference = core::mem::replace(&mut circle.reference, Reference::AtRest);
    let perfect = SimConfig {
        mode: Mode::Perfect,
        ..SimConfig::default()
    };
    // Realistic: the FlightController's two cascades (the geometric controller is not one of
    // its controllers yet), thesis sensors, drag on (the realistic default).
    let realistic = SimConfig::realistic(1);
    let mut panels = Vec::new();
    for (config, controllers) in [
        (&perfect, &CONTROLLERS[..]),
        (&realistic, &CONTROLLERS[..2]),
    ] {
        let shapes = [
            (
                "square",
                scenarios(
                    "square",
                    square.clone(),
                    start_s + 14.0,
                    start_s,
                    config,
                    controllers,
                ),
            ),
            (
                "figure_eight",
                scenarios(
                    "figure_eight",
                    eight.clone(),
                    start_s + 3.0 * eight_period_s,
                    start_s + eight_period_s,
                    config,
                    controllers,
                ),
            ),
            (
                "circle",
                scenarios(
                    "circle",
                    circle_reference.clone(),
                    circle.duration_s,
                    circle_start,
                    config,
                    controllers,
                ),
            ),
        ];
        for (shape, scenarios) in shapes {
            // Realistic, the figure eight at 1.5 m/s is not flown: with the feed-forward the
            // drone hits the floor within three figures (docs/experiments.md), an open item.
            if config.mode != Mode::Perfect && shape == "figure_eight" {
                continue;
            }
            let runs = scenarios
                .iter()
                .map(|s| fly(&mut out, s))
                .collect::<Result<Vec<Run>, _>>()?;
            track_rows(&mut out, shape, &runs, controllers);
            panels.push(track_panel(shape, &runs, controllers));
            out.runs.extend(runs);
        }
    }
    out.figures.push(Figure {
        file: "trajectory_tracking".into(),
        title: "Trajectory tracking: the cascade without and with feed-forward, and the \
                geometric controller (issue 18)"
            .into(),
        panels,
    });
    Ok(out)
}

/// The rows of one shape's runs (one per controller of `controllers`, in its order): the RMS
/// tracking error of each, and of the new controllers over the cascade's, with issue 18's
/// claims.
fn track_rows(
    out: &mut ExperimentOutput,
    shape: &str,
    runs: &[Run],
    controllers: &[(PositionControl, &str)],
) {
    let rms: Vec<f64> = runs
        .iter()
        .map(|r| tracking_error(r).unwrap_or(f64::NAN))
        .collect();
    for (k, run) in runs.iter().enumerate() {
        let exp = &run.scenario.name;
        let perfect = run.scenario.config.mode == Mode::Perfect;
        let mode = mode_name(run.scenario.config.mode);
        let mut row = SummaryRow::new(exp, mode, "rms_tracking_error", rms[k], "m");
        // Perfect mode: the 5 cm bound for the controller that commands the motors everywhere,
        // and for the feed-forward cascade on the circle; on the square and the figure eight
        // the cascade's 12 degree tilt limit caps its acceleration at g tan(12 deg), below what
        // those paths ask, so its error there is an observation. Realistic mode: the circle's
        // 10 cm for the feed-forward cascade.
        let (control, _) = controllers[k];
        let bound = match (perfect, control) {
            (true, PositionControl::Geometric) => Some(PERFECT_RMS_BOUND_M),
            (true, PositionControl::FeedForward) if shape == "circle" => Some(PERFECT_RMS_BOUND_M),
            (false, PositionControl::FeedForward) if shape == "circle" => {
                Some(REALISTIC_CIRCLE_RMS_BOUND_M)
            }
            _ => None,
        };
        if let Some(b) = bound {
            row = row.with_claim(Claim::at_most(b));
        }
        out.rows.push(row);
        if k > 0 && shape != "circle" {
            out.rows.push(
                SummaryRow::new(
                    exp,
                    mode,
                    "rms_tracking_error_vs_cascaded",
                    rms[k] / rms[0],
                    "ratio",
                )
                .with_claim(Claim::at_most(0.5)),
            );
        }
    }
}

/// The x-y plot of one shape's runs beside the reference.
fn track_panel(shape: &str, runs: &[Run], controllers: &[(PositionControl, &str)]) -> Panel {
    let mut series = Vec::new();
    if let Some(first) = runs.first() {
        let (_, x) = first.series(0.0, |s| s.ref_position_m[0]);
        let (_, y) = first.series(0.0, |s| s.ref_position_m[1]);
        series.push(Series::new("reference", &x, &y));
    }
    for (run, (_, label)) in runs.iter().zip(controllers) {
        let (_, x) = run.series(0.0, |s| s.position_m[0]);
        let (_, y) = run.series(0.0, |s| s.position_m[1]);
        series.push(Series::new(label, &x, &y));
    }
    let mode = runs
        .first()
        .map_or("", |r| mode_name(r.scenario.config.mode));
    Panel {
        title: format!("{shape} ({mode} mode)"),
        x_label: "x [m]".to_owned(),
        y_label: "y [m]".to_owned(),
        series,
        equal_axes: true,
    }
}
