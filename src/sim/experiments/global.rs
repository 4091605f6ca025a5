//! Global tracking: point to point and the circle.

use super::{
    ExperimentOutput, Figure, ReplayFigure, circle_metrics, fly, mode_name, step_rows,
    tracking_error,
};
use crate::sim::engine::SimError;
use crate::sim::metrics::step_metrics;
use crate::sim::plot::{Panel, Series};
use crate::sim::record::Run;
use crate::sim::scenario::{GlobalFilter, Reference, Scenario};
use crate::sim::summary::{Claim, SummaryRow};
use crate::sim::{Mode, SimConfig};

/// Point-to-point global tracking (figure 5.14): perfect, and realistic flying on each global
/// filter, with the other filters observed. Reports rise time, overshoot, settling (5 cm band)
/// and steady-state error of the x and y steps, and the RMS tracking error.
pub fn point_to_point(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let mut runs = Vec::new();
    runs.push(fly(
        &mut out,
        &Scenario::point_to_point(SimConfig::perfect(), GlobalFilter::LowPass),
    )?);
    for f in GlobalFilter::ALL {
        runs.push(fly(
            &mut out,
            &Scenario::point_to_point(SimConfig::realistic(seed), f),
        )?);
    }
    for run in &runs {
        let exp = run.scenario.name.clone();
        let mode = mode_name(run.scenario.config.mode);
        let Reference::Waypoints { points, .. } = &run.scenario.reference else {
            continue;
        };
        for (axis, name) in [(0usize, "x"), (1, "y")] {
            for (i, w) in points.windows(2).enumerate() {
                let (a, b) = if axis == 0 {
                    (w[0].x_m, w[1].x_m)
                } else {
                    (w[0].y_m, w[1].y_m)
                };
                if a == b {
                    continue;
                }
                let end = points.get(i + 2).map_or(run.end_time_s, |n| n.at_s);
                let (t, y) = run.series(0.0, |s| s.position_m[axis]);
                let Ok(m) = step_metrics(&t, &y, w[1].at_s, end, a, b, 0.05) else {
                    continue;
                };
                let label = format!("{name}_step_at_{:.0}s", w[1].at_s);
                step_rows(&mut out.rows, &exp, mode, &label, &m, "m", 1.0);
                out.rows.push(SummaryRow::new(
                    &exp,
                    mode,
                    &format!("{label}_settling_time"),
                    m.settling_time_s.unwrap_or(f64::NAN),
                    "s",
                ));
            }
        }
        out.rows.push(SummaryRow::new(
            &exp,
            mode,
            "rms_tracking_error",
            tracking_error(run).unwrap_or(f64::NAN),
            "m",
        ));
    }
    let mut panels = Vec::new();
    for (axis, name) in [(0usize, "x"), (1, "y")] {
        let lp = &runs[1];
        let mut series = Vec::new();
        let (t, r) = lp.run_series_ref(axis);
        series.push(Series::new("reference", &t, &r));
        let (t, k) = lp.series(0.0, |s| s.camera_m[axis]);
        series.push(Series::new("camera (calibrated)", &t, &k));
        let (t, y) = lp.series(0.0, |s| s.position_m[axis]);
        series.push(Series::new("true (flying on low-pass)", &t, &y));
        for (k, f) in GlobalFilter::ALL.iter().enumerate() {
            let (t, y) = lp.series(0.0, |s| {
                if axis == 0 {
                    s.bank_x_m[k]
                } else {
                    s.bank_y_m[k]
                }
            });
            series.push(Series::new(&format!("{} estimate", f.name()), &t, &y));
        }
        for run in runs.iter().skip(2) {
            let (t, y) = run.series(0.0, |s| s.position_m[axis]);
            series.push(Series::new(
                &format!("true (flying on {})", run.scenario.global_filter.name()),
                &t,
                &y,
            ));
        }
        let (t, y) = runs[0].series(0.0, |s| s.position_m[axis]);
        series.push(Series::new("true (perfect)", &t, &y));
        panels.push(Panel::time(
            &format!("global {name}"),
            &format!("{name} [m]"),
            series,
        ));
    }
    out.replays.push(ReplayFigure::of(
        "fig5_14_point_to_point",
        "Point-to-point tracking (thesis figure 5.14): perfect, and realistic with each global filter",
        &runs,
    ));
    out.figures.push(Figure {
        file: "fig5_14_point_to_point".into(),
        title: "Figure 5.14: point-to-point tracking with each global filter".into(),
        panels,
    });
    out.runs.extend(runs);
    Ok(out)
}

impl Run {
    fn run_series_ref(&self, axis: usize) -> (Vec<f64>, Vec<f64>) {
        self.series(0.0, |s| s.ref_position_m[axis])
    }
}

/// Circle tracking (figure 5.16): radius 0.6 m, 20 s per lap, at yaw 0 and at yaw 45 degrees;
/// perfect, and realistic flying on each global filter. Claims: perfect RMS radial error at
/// most 2 % of the radius; realistic on the low-pass filter (the thesis' choice) at most 10 %.
pub fn circle(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    for yaw_deg in [0.0_f64, 45.0] {
        let yaw = yaw_deg.to_radians();
        let mut runs = vec![fly(
            &mut out,
            &Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, yaw, 2.0),
        )?];
        for f in GlobalFilter::ALL {
            runs.push(fly(
                &mut out,
                &Scenario::circle(SimConfig::realistic(seed), f, yaw, 2.0),
            )?);
        }
        let mut series = Vec::new();
        for (i, run) in runs.iter().enumerate() {
            let exp = run.scenario.name.clone();
            let mode = mode_name(run.scenario.config.mode);
            let (radial, rms) = circle_metrics(run).unwrap_or((f64::NAN, f64::NAN));
            let row = SummaryRow::new(&exp, mode, "rms_radial_error", radial, "% of radius");
            out.rows.push(
                match (run.scenario.config.mode, run.scenario.global_filter) {
                    (Mode::Perfect, _) => row.with_claim(Claim::at_most(2.0)),
                    (Mode::Realistic, GlobalFilter::LowPass) => {
                        row.with_claim(Claim::at_most(10.0))
                    }
                    (Mode::Observe, _) => row,
                    _ => row,
                },
            );
            out.rows
                .push(SummaryRow::new(&exp, mode, "rms_tracking_error", rms, "m"));
            if i == 0 {
                let (xr, yr) = (
                    run.series(0.0, |s| s.ref_position_m[0]).1,
                    run.series(0.0, |s| s.ref_position_m[1]).1,
                );
                series.push(Series::new("reference", &xr, &yr));
            }
            let (x, y) = (
                run.series(0.0, |s| s.position_m[0]).1,
                run.series(0.0, |s| s.position_m[1]).1,
            );
            let label = match run.scenario.config.mode {
                Mode::Perfect => "perfect".to_owned(),
                _ => format!("realistic, {}", run.scenario.global_filter.name()),
            };
            series.push(Series::new(&label, &x, &y));
            if i == 1 {
                let (x, y) = (
                    run.series(0.0, |s| s.camera_m[0]).1,
                    run.series(0.0, |s| s.camera_m[1]).1,
                );
                series.push(Series::new("camera (realistic, low-pass run)", &x, &y));
            }
        }
        let mut panel = Panel {
            title: format!("circle, yaw {yaw_deg:.0} deg"),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series,
            equal_axes: true,
        };
        // Camera fixes are noisy: draw them first so the paths stay on top.
        if panel.series.len() > 3 {
            let cam = panel.series.remove(3);
            panel.series.insert(1, cam);
        }
        out.replays.push(ReplayFigure::of(
            &format!("fig5_16_circle_yaw{yaw_deg:.0}"),
            &format!(
                "Circle tracking (thesis figure 5.16), yaw {yaw_deg:.0} deg: perfect, and realistic with each global filter"
            ),
            &runs,
        ));
        out.figures.push(Figure {
            file: format!("fig5_16_circle_yaw{yaw_deg:.0}"),
            title: format!(
                "Figure 5.16: circle tracking, radius 0.6 m, 20 s per lap, yaw {yaw_deg:.0} deg"
            ),
            panels: vec![panel],
        });
        out.runs.extend(runs);
    }
    Ok(out)
}
