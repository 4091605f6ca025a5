//! The thesis' chapter 5 experiments: run them, measure them, plot them.
//!
//! Each function flies its scenarios with [`simulate`], and returns the runs, the figures and
//! the summary rows. [`run_all`] does everything and writes it to a directory.

use std::path::{Path, PathBuf};

use super::engine::{SimError, simulate};
use super::metrics::{
    AngleErrorMetrics, StepMetrics, angle_error_metrics, circle_radial_error_pct,
    rms_tracking_error, step_metrics,
};
use super::monte_carlo::{MonteCarlo, RunMetrics, monte_carlo};
use super::plot::{Panel, Series, write_svg};
use super::record::{Outcome, Run};
use super::scenario::{GlobalFilter, LocalFilter, Reference, Scenario};
use super::summary::{Claim, Summary, SummaryRow};
use super::{Mode, SimConfig};

const DEG: f64 = 180.0 / core::f64::consts::PI;

/// A figure to write: file stem, title and panels.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem (`fig5_16_circle` gives `fig5_16_circle.svg`).
    pub file: String,
    /// Title.
    pub title: String,
    /// Panels, stacked.
    pub panels: Vec<Panel>,
}

/// A 3D replay to write (thesis chapter 6): file stem, title and the flights overlaid in it.
#[derive(Debug, Clone)]
pub struct ReplayFigure {
    /// File stem (`fig5_16_circle_yaw0` gives `fig5_16_circle_yaw0.html` and `.gif`).
    pub file: String,
    /// Title shown in the player.
    pub title: String,
    /// The flights, at most [`crate::replay::MAX_FLIGHTS`]; the first is drawn in the GIF.
    pub flights: Vec<crate::replay::FlightLog>,
}

impl ReplayFigure {
    /// A replay of `runs` (each named by its mode and global filter), overlaid.
    fn of(file: &str, title: &str, runs: &[Run]) -> Self {
        let flights = runs
            .iter()
            .take(crate::replay::MAX_FLIGHTS)
            .filter_map(|run| {
                let label = match run.scenario.config.mode {
                    Mode::Perfect => "perfect".to_owned(),
                    m => format!("{}, {}", mode_name(m), run.scenario.global_filter.name()),
                };
                // A run without samples (diverged at once) has nothing to replay.
                run.to_flight_log(&label).ok()
            })
            .collect();
        Self {
            file: file.into(),
            title: title.into(),
            flights,
        }
    }
}

/// What an experiment produced.
#[derive(Debug, Clone, Default)]
pub struct ExperimentOutput {
    /// The runs (each written as `<scenario>_<mode>.csv`).
    pub runs: Vec<Run>,
    /// The figures.
    pub figures: Vec<Figure>,
    /// The 3D replays (HTML player and GIF), for the global experiments.
    pub replays: Vec<ReplayFigure>,
    /// The summary rows.
    pub rows: Vec<SummaryRow>,
    /// Notes for the reader (divergences, with their report).
    pub notes: Vec<String>,
}

impl ExperimentOutput {
    fn merge(&mut self, other: Self) {
        self.runs.extend(other.runs);
        self.figures.extend(other.figures);
        self.replays.extend(other.replays);
        self.rows.extend(other.rows);
        self.notes.extend(other.notes);
    }
}

/// `perfect` or `realistic`.
pub fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Perfect => "perfect",
        Mode::Realistic => "realistic",
        Mode::Observe => "observe",
    }
}

fn run_name(run: &Run) -> String {
    format!(
        "{}_{}",
        run.scenario.name,
        mode_name(run.scenario.config.mode)
    )
}

/// Fly a scenario. A divergence is not an error here: the run (cut at the divergence) is
/// returned, and a `diverged` row with the report goes into `out` (with a claim of 0, so that
/// it shows as a failure).
fn fly(out: &mut ExperimentOutput, scenario: &Scenario) -> Result<Run, SimError> {
    let run = simulate(scenario)?;
    if let Outcome::Diverged(d) = &run.outcome {
        out.rows.push(
            SummaryRow::new(
                &scenario.name,
                mode_name(scenario.config.mode),
                "diverged",
                1.0,
                "run",
            )
            .with_claim(Claim::at_most(0.0)),
        );
        out.notes.push(format!("{}: {d}", run_name(&run)));
    }
    Ok(run)
}

// ---------------------------------------------------------------------------------------------
// Metrics of a run.

/// Step metrics of every set-point change of a local run on one channel, with the settling
/// band `band` (m for height, rad for angles). Channel: 0 roll, 1 pitch, 2 yaw, 3 height.
///
/// Each step's window runs from its change to the next change (or the end of the run).
/// Returns, per step, `(time of the change in s, target in m or rad, metrics)`; the metrics'
/// steady-state error is in the channel's unit (m or rad).
pub fn local_step_metrics(
    run: &Run,
    channel: usize,
    band: f64,
) -> Vec<(f64, f64, Result<StepMetrics, super::MetricsError>)> {
    let Reference::Local { steps } = &run.scenario.reference else {
        return Vec::new();
    };
    let value = |s: &super::LocalStep| match channel {
        0 => s.roll_rad,
        1 => s.pitch_rad,
        2 => s.yaw_rad,
        _ => s.height_m,
    };
    let (t, y) = run.series(0.0, |s| match channel {
        0..=2 => s.euler_rad[channel],
        _ => s.position_m[2],
    });
    let mut out = Vec::new();
    for (i, w) in steps.windows(2).enumerate() {
        let (a, b) = (value(&w[0]), value(&w[1]));
        if a == b {
            continue;
        }
        let end = steps.get(i + 2).map_or(run.end_time_s, |n| n.at_s);
        out.push((
            w[1].at_s,
            b,
            step_metrics(&t, &y, w[1].at_s, end, a, b, band),
        ));
    }
    out
}

/// Angle error metrics of each local filter (order [`LocalFilter::ALL`]) on roll (`axis` 0) or
/// pitch (1), from `from_s` to `to_s`.
pub fn filter_metrics(
    run: &Run,
    axis: usize,
    from_s: f64,
    to_s: f64,
) -> Vec<(LocalFilter, Result<AngleErrorMetrics, super::MetricsError>)> {
    let sel: Vec<&super::Sample> = run
        .samples
        .iter()
        .filter(|s| s.t_s >= from_s && s.t_s <= to_s)
        .collect();
    let t: Vec<f64> = sel.iter().map(|s| s.t_s).collect();
    let truth: Vec<f64> = sel.iter().map(|s| s.euler_rad[axis]).collect();
    LocalFilter::ALL
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let est: Vec<f64> = sel
                .iter()
                .map(|s| {
                    if axis == 0 {
                        s.bank_roll_rad[k]
                    } else {
                        s.bank_pitch_rad[k]
                    }
                })
                .collect();
            (*f, angle_error_metrics(&t, &est, &truth))
        })
        .collect()
}

/// Circle metrics of a run from its metrics window on: (RMS radial error in % of the radius,
/// RMS tracking error in m).
pub fn circle_metrics(run: &Run) -> Result<(f64, f64), super::MetricsError> {
    let Reference::Circle {
        center_x_m,
        center_y_m,
        radius_m,
        ..
    } = run.scenario.reference
    else {
        return Err(super::MetricsError::NoSamples);
    };
    let from = run.scenario.metrics.from_s;
    let (_, x) = run.series(from, |s| s.position_m[0]);
    let (_, y) = run.series(from, |s| s.position_m[1]);
    let (_, xr) = run.series(from, |s| s.ref_position_m[0]);
    let (_, yr) = run.series(from, |s| s.ref_position_m[1]);
    Ok((
        circle_radial_error_pct(&x, &y, [center_x_m, center_y_m], radius_m)?,
        rms_tracking_error(&x, &y, &xr, &yr)?,
    ))
}

/// RMS horizontal distance between the true and the reference position, from the metrics
/// window on, m.
pub fn tracking_error(run: &Run) -> Result<f64, super::MetricsError> {
    let from = run.scenario.metrics.from_s;
    let (_, x) = run.series(from, |s| s.position_m[0]);
    let (_, y) = run.series(from, |s| s.position_m[1]);
    let (_, xr) = run.series(from, |s| s.ref_position_m[0]);
    let (_, yr) = run.series(from, |s| s.ref_position_m[1]);
    rms_tracking_error(&x, &y, &xr, &yr)
}

/// Predicted error of the direct gyro integral after `t_s` at rest, for a gyro axis with
/// constant bias `b0` (rad/s), linear bias drift `b1` (rad/s^2), angle random walk `arw`
/// (rad/sqrt(s)) and rate random walk `k` (rad/s/sqrt(s)): mean `b0 t + b1 t^2 / 2` and
/// standard deviation `sqrt(arw^2 t + k^2 t^3 / 3)` (rad).
///
/// The integral of white rate noise of density `arw` has variance `arw^2 t`; the integral of a
/// random-walk bias `b_w(t) = k W(t)` has variance `k^2 t^3 / 3`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// // The thesis' pitch gyro (table 3.3) over three minutes: -1.017 rad of drift.
/// let (mean, _) = quad_sim::sim::direct_integration_drift(180.0, -4.97e-5, -6.22e-5, 3e-4, 0.0);
/// assert_relative_eq!(mean, -4.97e-5 * 180.0 - 6.22e-5 * 180.0 * 180.0 / 2.0);
/// ```
pub fn direct_integration_drift(t_s: f64, b0: f64, b1: f64, arw: f64, k: f64) -> (f64, f64) {
    let mean = b0 * t_s + 0.5 * b1 * t_s * t_s;
    let sd = (arw * arw * t_s + k * k * t_s.powi(3) / 3.0).sqrt();
    (mean, sd)
}

// ---------------------------------------------------------------------------------------------
// The experiments.

fn step_rows(
    rows: &mut Vec<SummaryRow>,
    exp: &str,
    mode: &str,
    label: &str,
    m: &StepMetrics,
    unit: &str,
    scale: f64,
) {
    rows.push(SummaryRow::new(
        exp,
        mode,
        &format!("{label}_rise_time"),
        m.rise_time_s.unwrap_or(f64::NAN),
        "s",
    ));
    rows.push(SummaryRow::new(
        exp,
        mode,
        &format!("{label}_overshoot"),
        m.overshoot_pct,
        "%",
    ));
    rows.push(SummaryRow::new(
        exp,
        mode,
        &format!("{label}_steady_state_error"),
        m.steady_state_error * scale,
        unit,
    ));
}

/// Local reference following (section 5.3.2, figure 5.12): height steps and 15 degree roll,
/// pitch and yaw steps, perfect and realistic. Claims: every height step settles within 2 s
/// in a 2 cm band.
pub fn local_reference_following(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let step = 15_f64.to_radians();
    let mut panels: Vec<Panel> = Vec::new();
    for (channel, name) in [(3usize, "height"), (0, "roll"), (1, "pitch"), (2, "yaw")] {
        let mut series = Vec::new();
        for config in [SimConfig::perfect(), SimConfig::realistic(seed)] {
            let mode = mode_name(config.mode);
            let realistic = config.mode == Mode::Realistic;
            let scenario = if channel == 3 {
                Scenario::height_steps(config)
            } else {
                Scenario::attitude_step(name, step, 1.0, 1.5, config)
            };
            let run = fly(&mut out, &scenario)?;
            let exp = scenario.name.clone();
            let (band, unit, scale) = if channel == 3 {
                (0.02, "m", 1.0)
            } else {
                (1_f64.to_radians(), "deg", DEG)
            };
            for (i, (at, target, m)) in local_step_metrics(&run, channel, band)
                .into_iter()
                .enumerate()
            {
                let label = if channel == 3 {
                    format!("step{}_to_{target:.1}m", i + 1)
                } else {
                    format!("step{}_to_{:.0}deg", i + 1, target * DEG)
                };
                let Ok(m) = m else { continue };
                step_rows(&mut out.rows, &exp, mode, &label, &m, unit, scale);
                let settle = SummaryRow::new(
                    &exp,
                    mode,
                    &format!("{label}_settling_time"),
                    m.settling_time_s.unwrap_or(f64::NAN),
                    "s",
                );
                out.rows.push(if channel == 3 {
                    // Thesis/issue claim: height steps settle within 2 s and 2 cm.
                    settle.with_claim(Claim::at_most(2.0))
                } else {
                    settle
                });
                let _ = at;
            }
            let (t, y) = run.series(0.0, |s| {
                if channel == 3 {
                    s.position_m[2]
                } else {
                    s.euler_rad[channel] * DEG
                }
            });
            if series.is_empty() {
                let (tr, r) = run.series(0.0, |s| {
                    if channel == 3 {
                        s.ref_position_m[2]
                    } else {
                        s.ref_euler_rad[channel] * DEG
                    }
                });
                series.push(Series::new("reference", &tr, &r));
            }
            series.push(Series::new(&format!("true ({mode})"), &t, &y));
            if realistic {
                let (te, e) = run.series(0.0, |s| {
                    if channel == 3 {
                        s.est_position_m[2]
                    } else {
                        s.est_euler_rad[channel] * DEG
                    }
                });
                series.push(Series::new("estimate (realistic)", &te, &e));
            }
            out.runs.push(run);
        }
        let unit = if channel == 3 {
            "height [m]"
        } else {
            "angle [deg]"
        };
        panels.push(Panel::time(
            &format!("{name} reference following"),
            unit,
            series,
        ));
    }
    out.figures.push(Figure {
        file: "fig5_12_local_reference_following".into(),
        title: "Figure 5.12: local reference following (perfect and realistic)".into(),
        panels,
    });
    Ok(out)
}

/// Local filters at rest (figure 5.9): pitch from each local filter over three minutes with the
/// thesis' gyro model. Claims: complementary and Kalman stay within 0.5 degrees (after the
/// first second, their start from the first accelerometer reading); the direct integral's
/// final error lies within 3 standard deviations of the gyro model's prediction.
pub fn filters_at_rest(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let scenario = Scenario::filters_at_rest(seed);
    let run = fly(&mut out, &scenario)?;
    let exp = scenario.name.as_str();
    for (f, m) in filter_metrics(&run, 1, 0.0, run.end_time_s) {
        let Ok(m) = m else { continue };
        let n = f.name();
        out.rows.push(SummaryRow::new(
            exp,
            "realistic",
            &format!("{n}_pitch_error_rms"),
            m.rms_rad * DEG,
            "deg",
        ));
        out.rows.push(SummaryRow::new(
            exp,
            "realistic",
            &format!("{n}_pitch_error_max"),
            m.max_abs_rad * DEG,
            "deg",
        ));
        if matches!(f, LocalFilter::Complementary | LocalFilter::Kalman) {
            // The claim is about drift: after the first second, in which these filters start
            // from the first accelerometer angle (up to two counts of 1/256 G, 0.45 deg).
            let after = filter_metrics(&run, 1, 1.0, run.end_time_s);
            if let Some((_, Ok(a))) = after.iter().find(|(g, _)| *g == f) {
                out.rows.push(
                    SummaryRow::new(
                        exp,
                        "realistic",
                        &format!("{n}_pitch_error_max_after_1s"),
                        a.max_abs_rad * DEG,
                        "deg",
                    )
                    .with_claim(Claim::at_most(0.5)),
                );
            }
        }
        out.rows.push(SummaryRow::new(
            exp,
            "realistic",
            &format!("{n}_pitch_drift"),
            m.drift_rad * DEG,
            "deg",
        ));
        if f == LocalFilter::DirectIntegration {
            let g = super::engine::thesis_gyro_pitch();
            let (mean, sd) = direct_integration_drift(run.end_time_s, g.0, g.1, g.2, g.3);
            out.rows.push(SummaryRow::new(
                exp,
                "realistic",
                "direct_pitch_drift_predicted",
                mean * DEG,
                "deg",
            ));
            out.rows.push(SummaryRow::new(
                exp,
                "realistic",
                "direct_pitch_drift_predicted_sd",
                sd * DEG,
                "deg",
            ));
            out.rows.push(
                SummaryRow::new(
                    exp,
                    "realistic",
                    "direct_pitch_final_error_in_sd",
                    ((m.final_error_rad - mean) / sd).abs(),
                    "sd",
                )
                .with_claim(Claim::at_most(3.0)),
            );
        }
    }
    let mut series = Vec::new();
    let (t, y) = run.series(0.0, |s| s.euler_rad[1] * DEG);
    series.push(Series::new("true", &t, &y));
    for (k, f) in LocalFilter::ALL.iter().enumerate() {
        let (t, y) = run.series(0.0, |s| s.bank_pitch_rad[k] * DEG);
        series.push(Series::new(f.name(), &t, &y));
    }
    let mut zoom = series.clone();
    zoom.remove(1); // without the direct integral: the three filters at their own scale
    out.figures.push(Figure {
        file: "fig5_9_filters_at_rest".into(),
        title: "Figure 5.9: pitch from each local filter at rest (thesis gyro model)".into(),
        panels: vec![
            Panel::time("all four", "pitch [deg]", series),
            Panel::time("without the direct integral", "pitch [deg]", zoom),
        ],
    });
    out.runs.push(run);
    Ok(out)
}

/// Local filters during a 15 degree roll step (figures 5.10 and 5.11), without and with body
/// drag. Reports each filter's mean and largest under-reading in the transient (4.5 s to 5 s)
/// and its error at the end (6.5 s to 7.5 s).
pub fn filters_roll_step(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let mut panels = Vec::new();
    let mut accel = Vec::new();
    for drag in [false, true] {
        let scenario = Scenario::filters_roll_step(seed, drag);
        let run = fly(&mut out, &scenario)?;
        let exp = scenario.name.as_str();
        let mode = mode_name(scenario.config.mode);
        for (window, from, to) in [("transient", 4.5, 5.0), ("late", 6.5, 7.5)] {
            for (f, m) in filter_metrics(&run, 0, from, to) {
                let Ok(_) = m else { continue };
                // Mean under-reading = mean(truth - estimate), in degrees.
                let (_, e) = run.series(from, |s| {
                    if s.t_s <= to {
                        s.euler_rad[0]
                            - s.bank_roll_rad
                                [LocalFilter::ALL.iter().position(|g| *g == f).unwrap_or(0)]
                    } else {
                        f64::NAN
                    }
                });
                let e: Vec<f64> = e.into_iter().filter(|v| v.is_finite()).collect();
                let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
                let max = e.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b));
                out.rows.push(SummaryRow::new(
                    exp,
                    mode,
                    &format!("{}_{window}_mean_under_reading", f.name()),
                    mean * DEG,
                    "deg",
                ));
                out.rows.push(SummaryRow::new(
                    exp,
                    mode,
                    &format!("{}_{window}_max_under_reading", f.name()),
                    max * DEG,
                    "deg",
                ));
            }
        }
        let mut series = Vec::new();
        let (t, y) = run.series(4.0, |s| s.euler_rad[0] * DEG);
        series.push(Series::new("true", &t, &y));
        for (k, f) in LocalFilter::ALL.iter().enumerate() {
            let (t, y) = run.series(4.0, |s| s.bank_roll_rad[k] * DEG);
            series.push(Series::new(f.name(), &t, &y));
        }
        let label = if drag {
            "with body drag"
        } else {
            "without drag (thesis model)"
        };
        panels.push(Panel::time(&format!("roll, {label}"), "roll [deg]", series));
        let (t, ay) = run.series(4.0, |s| s.accel_m_s2[1]);
        let (_, az) = run.series(4.0, |s| s.accel_m_s2[2]);
        let (_, tilt) = run.series(4.0, |s| s.accel_m_s2[1].atan2(s.accel_m_s2[2]) * DEG);
        accel.push(Panel::time(
            &format!("accelerometer, {label}"),
            "specific force [m/s^2]",
            vec![Series::new("a_y", &t, &ay), Series::new("a_z", &t, &az)],
        ));
        accel.push(Panel::time(
            &format!("accelerometer roll atan2(a_y, a_z), {label}"),
            "roll [deg]",
            vec![Series::new("accelerometer roll", &t, &tilt)],
        ));
        out.runs.push(run);
    }
    out.figures.push(Figure {
        file: "fig5_10_filters_roll_step".into(),
        title: "Figure 5.10: local filters during a 15 degree roll step (true attitude fed back, realistic sensors)".into(),
        panels,
    });
    out.figures.push(Figure {
        file: "fig5_11_accelerometer_roll_step".into(),
        title: "Figure 5.11: accelerometer during the roll step".into(),
        panels: accel,
    });
    Ok(out)
}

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

/// The shipped defaults against the experiments' models ([`super::Models::family_defaults`]
/// against [`super::Models::experiments`]), reported (no claim). The gains are the same: the
/// perfect circle flown with the family's defaults (rows `perfect, family defaults`) equals the
/// experiments' perfect circle, and would show a change of the shipped gains or a gain
/// override in the experiments. The experiments open two of the driver's safety limits, which
/// only the FlightController applies (realistic mode): the 0.5 / 0.3 m/s height slew and the
/// 12 degree tilt clamp. The realistic height steps and roll step (seed `seed`, as the
/// experiments' realistic runs) flown with them show what they cost on the thesis' stepped
/// references (rows `realistic, family defaults`).
pub fn family_defaults_check(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let models = super::Models::family_defaults();
    let mode = "perfect, family defaults";
    let c = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 2.0);
    let run = super::simulate_with(&c, &models)?;
    let (radial, rms) = circle_metrics(&run).unwrap_or((f64::NAN, f64::NAN));
    out.rows.push(SummaryRow::new(
        &c.name,
        mode,
        "rms_radial_error",
        radial,
        "% of radius",
    ));
    out.rows.push(SummaryRow::new(
        &c.name,
        mode,
        "rms_tracking_error",
        rms,
        "m",
    ));
    let mode = "realistic, family defaults";
    let h = Scenario::height_steps(SimConfig::realistic(seed));
    let run = super::simulate_with(&h, &models)?;
    for (i, (_, target, m)) in local_step_metrics(&run, 3, 0.02).into_iter().enumerate() {
        let Ok(m) = m else { continue };
        let label = format!("step{}_to_{target:.1}m", i + 1);
        step_rows(&mut out.rows, &h.name, mode, &label, &m, "m", 1.0);
        out.rows.push(SummaryRow::new(
            &h.name,
            mode,
            &format!("{label}_settling_time"),
            m.settling_time_s.unwrap_or(f64::NAN),
            "s",
        ));
    }
    let r = Scenario::attitude_step(
        "roll",
        15_f64.to_radians(),
        1.0,
        1.5,
        SimConfig::realistic(seed),
    );
    let run = super::simulate_with(&r, &models)?;
    for (i, (_, target, m)) in local_step_metrics(&run, 0, 1_f64.to_radians())
        .into_iter()
        .enumerate()
    {
        let Ok(m) = m else { continue };
        let label = format!("step{}_to_{:.0}deg", i + 1, target * DEG);
        step_rows(&mut out.rows, &r.name, mode, &label, &m, "deg", DEG);
        out.rows.push(SummaryRow::new(
            &r.name,
            mode,
            &format!("{label}_settling_time"),
            m.settling_time_s.unwrap_or(f64::NAN),
            "s",
        ));
    }
    Ok(out)
}

/// Metrics of one Monte Carlo flight (recording at 20 Hz): hover RMS position error (m) or
/// circle RMS radial error (%).
pub fn monte_carlo_flight(scenario: &Scenario) -> Result<RunMetrics, super::Divergence> {
    let run = simulate(scenario).map_err(|e| super::Divergence {
        time_s: 0.0,
        state: "setup",
        value: f64::NAN,
        limit: f64::NAN,
        reason: super::DivergenceReason::StepRefused,
        detail: e.to_string(),
    })?;
    if let Outcome::Diverged(d) = run.outcome {
        return Err(d);
    }
    let mut m: RunMetrics = Vec::new();
    match run.scenario.reference {
        Reference::Circle { .. } => {
            let (radial, rms) = circle_metrics(&run).unwrap_or((f64::NAN, f64::NAN));
            m.push(("circle_rms_radial_error_pct", radial, true));
            m.push(("circle_rms_tracking_error_m", rms, true));
        }
        _ => m.push((
            "hover_rms_position_error_m",
            tracking_error(&run).unwrap_or(f64::NAN),
            true,
        )),
    }
    let (_, z) = run.series(run.scenario.metrics.from_s, |s| {
        s.position_m[2] - s.ref_position_m[2]
    });
    m.push((
        "height_rms_error_m",
        super::rms(&z).unwrap_or(f64::NAN),
        true,
    ));
    Ok(m)
}

/// The Monte Carlo batches: realistic hover (10 s) and circle (one lap) flights over `seeds`,
/// on `threads` threads (0: all cores).
pub fn monte_carlo_flights(seeds: &[u64], threads: usize) -> (MonteCarlo, MonteCarlo) {
    let make = |seed: u64, circle: bool| {
        let mut config = SimConfig::realistic(seed);
        config.record_rate_hz = 20.0;
        if circle {
            Scenario::circle(config, GlobalFilter::LowPass, 0.0, 1.0)
        } else {
            Scenario::hover(config, 10.0)
        }
    };
    let hover = monte_carlo(seeds, threads, |s| monte_carlo_flight(&make(s, false)));
    let circle = monte_carlo(seeds, threads, |s| monte_carlo_flight(&make(s, true)));
    (hover, circle)
}

fn monte_carlo_rows(name: &str, mc: &MonteCarlo) -> Vec<SummaryRow> {
    let mut rows = vec![
        SummaryRow::new(name, "monte_carlo", "runs", mc.runs as f64, "runs"),
        SummaryRow::new(
            name,
            "monte_carlo",
            "diverged",
            mc.diverged.len() as f64,
            "runs",
        )
        .with_claim(Claim::at_most(0.0)),
    ];
    for (metric, s) in &mc.stats {
        let (metric, unit) = split_unit(metric);
        rows.push(SummaryRow::new(
            name,
            "monte_carlo",
            &format!("{metric}_median"),
            s.median,
            unit,
        ));
        let p99 = SummaryRow::new(name, "monte_carlo", &format!("{metric}_p99"), s.p99, unit);
        // The thesis' bound on the circle (section 5.4: "the circle following is precise within
        // 10%") is about one flight; over the seeds it is checked as "99 % of the flights" (the
        // worst is reported beside it). docs/experiments.md, "Monte Carlo".
        rows.push(if metric == "circle_rms_radial_error" {
            p99.with_claim(Claim::at_most(10.0))
        } else {
            p99
        });
        rows.push(SummaryRow::new(
            name,
            "monte_carlo",
            &format!("{metric}_worst"),
            s.worst,
            unit,
        ));
    }
    rows
}

/// A Monte Carlo metric's name without its unit suffix, and the unit for the table's unit
/// column (`circle_rms_radial_error_pct` -> `circle_rms_radial_error`, `%`).
fn split_unit(metric: &str) -> (&str, &'static str) {
    const UNITS: [(&str, &str); 4] = [("_pct", "%"), ("_deg", "deg"), ("_m", "m"), ("_s", "s")];
    for (suffix, unit) in UNITS {
        if let Some(base) = metric.strip_suffix(suffix) {
            return (base, unit);
        }
    }
    (metric, "")
}

/// Options of [`run_all`].
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisOptions {
    /// Output directory (CSVs, SVGs, `summary.json`).
    pub out_dir: PathBuf,
    /// Seed of the realistic runs.
    pub seed: u64,
    /// Number of Monte Carlo seeds per batch (0: none).
    pub monte_carlo_seeds: u64,
}

impl Default for ThesisOptions {
    fn default() -> Self {
        Self {
            out_dir: PathBuf::from("target/thesis"),
            seed: 1,
            monte_carlo_seeds: 1000,
        }
    }
}

/// Why [`run_all`] stopped.
#[derive(Debug)]
#[non_exhaustive]
pub enum ThesisError {
    /// A simulation could not be set up or diverged.
    Sim(SimError),
    /// Writing a file failed.
    Io(PathBuf, std::io::Error),
    /// A figure could not be drawn.
    Plot(PathBuf, super::PlotError),
    /// A replay could not be written.
    Replay(PathBuf, crate::replay::ReplayError),
}

impl core::fmt::Display for ThesisError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Sim(e) => write!(f, "{e}"),
            Self::Io(p, e) => write!(f, "{}: {e}", p.display()),
            Self::Plot(p, e) => write!(f, "{}: {e}", p.display()),
            Self::Replay(p, e) => write!(f, "{}: {e}", p.display()),
        }
    }
}

impl core::error::Error for ThesisError {}

impl From<SimError> for ThesisError {
    fn from(e: SimError) -> Self {
        Self::Sim(e)
    }
}

/// Run every experiment of chapter 5, write a CSV per run, an SVG per figure and
/// `summary.json` into `options.out_dir`, and return the summary.
pub fn run_all(
    options: &ThesisOptions,
    mut progress: impl FnMut(&str),
) -> Result<Summary, ThesisError> {
    let mut all = ExperimentOutput::default();
    progress("local reference following (figure 5.12)");
    all.merge(local_reference_following(options.seed)?);
    progress("local filters at rest, 3 min (figure 5.9)");
    all.merge(filters_at_rest(options.seed)?);
    progress("local filters during a 15 degree roll step (figures 5.10, 5.11)");
    all.merge(filters_roll_step(options.seed)?);
    progress("point-to-point tracking (figure 5.14)");
    all.merge(point_to_point(options.seed)?);
    progress("circle tracking, yaw 0 and 45 degrees (figure 5.16)");
    all.merge(circle(options.seed)?);
    progress("the family's shipped safety limits, for comparison");
    all.merge(family_defaults_check(options.seed)?);
    if options.monte_carlo_seeds > 0 {
        progress(&format!(
            "Monte Carlo: {} realistic hover and circle flights each",
            options.monte_carlo_seeds
        ));
        let seeds: Vec<u64> = (0..options.monte_carlo_seeds).map(|k| 1000 + k).collect();
        let (hover, circle) = monte_carlo_flights(&seeds, 0);
        all.rows
            .extend(monte_carlo_rows("monte_carlo_hover", &hover));
        all.rows
            .extend(monte_carlo_rows("monte_carlo_circle", &circle));
        for (seed, d) in hover.diverged.iter().chain(&circle.diverged) {
            progress(&format!("  seed {seed}: {d}"));
        }
    }
    for note in &all.notes {
        progress(&format!("  diverged: {note}"));
    }
    write_outputs(&options.out_dir, &all)?;
    let summary = Summary { rows: all.rows };
    let json = options.out_dir.join("summary.json");
    summary
        .write_json(&json)
        .map_err(|e| ThesisError::Io(json, e))?;
    Ok(summary)
}

fn write_outputs(dir: &Path, out: &ExperimentOutput) -> Result<(), ThesisError> {
    for run in &out.runs {
        let path = dir.join(format!("{}.csv", run_name(run)));
        run.write_csv_file(&path)
            .map_err(|e| ThesisError::Io(path, e))?;
    }
    for fig in &out.figures {
        let path = dir.join(format!("{}.svg", fig.file));
        write_svg(&path, &fig.title, &fig.panels).map_err(|e| ThesisError::Plot(path, e))?;
    }
    for replay in &out.replays {
        if replay.flights.is_empty() {
            continue;
        }
        let flights: Vec<&crate::replay::FlightLog> = replay.flights.iter().collect();
        let options = crate::replay::ReplayOptions {
            title: replay.title.clone(),
            ..Default::default()
        };
        let html = dir.join(format!("{}.html", replay.file));
        crate::replay::write_html(&html, &flights, &options)
            .map_err(|e| ThesisError::Replay(html, e))?;
        // The GIF shows the first flight (the perfect run), twice as fast as real time.
        let gif = dir.join(format!("{}.gif", replay.file));
        let gif_options = crate::replay::GifOptions {
            playback_speed: 2.0,
            ..Default::default()
        };
        crate::replay::write_gif(&gif, &flights[..1], &options, &gif_options)
            .map_err(|e| ThesisError::Replay(gif, e))?;
    }
    Ok(())
}
