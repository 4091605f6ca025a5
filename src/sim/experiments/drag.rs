//! The thesis' flight observations that it blames on air resistance, flown with and without
//! the plant's drag: the roll/pitch deficit at speed (5.3.2) and point to point lagging the
//! drag-free simulation (5.4). The third, the local filters returning toward the truth after
//! the roll step (5.3.1), is in `filters.rs` beside the runs it comes from.

use super::{DEG, ExperimentOutput, Figure, fly};
use crate::sim::SimConfig;
use crate::sim::air::Drag;
use crate::sim::engine::SimError;
use crate::sim::plot::{Panel, Series};
use crate::sim::record::Run;
use crate::sim::scenario::{GlobalFilter, Scenario};
use crate::sim::summary::{Claim, SummaryRow};

/// Mode column of every row (the drag-free twins are told apart by their experiment name,
/// `drag_free_...`).
const MODE: &str = "realistic";

fn config(seed: u64, drag: Drag) -> SimConfig {
    let mut c = SimConfig::realistic(seed);
    c.drag = drag;
    c
}

/// Mean of `f` over the samples with `from_s <= t <= to_s`.
fn mean_over(run: &Run, from_s: f64, to_s: f64, f: impl Fn(&crate::sim::Sample) -> f64) -> f64 {
    let v: Vec<f64> = run
        .samples
        .iter()
        .filter(|s| s.t_s >= from_s && s.t_s <= to_s)
        .map(f)
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The shift (s) of `b` against `a` in `0..=max_s`, both sampled at the same times, that best
/// lines up their horizontal paths (least mean squared distance over the samples from
/// `from_s`): positive when `b` lags `a`. `None` without samples.
fn path_lag_s(a: &Run, b: &Run, from_s: f64, max_s: f64) -> Option<f64> {
    let dt = a.samples.get(1)?.t_s - a.samples.first()?.t_s;
    let start = a.samples.iter().position(|s| s.t_s >= from_s)?;
    let n = a.samples.len().min(b.samples.len());
    let max_k = (max_s / dt).round() as usize;
    (0..=max_k)
        .filter(|&k| start + k < n)
        .map(|k| {
            let m = n - start - k;
            let d: f64 = (0..m)
                .map(|i| {
                    let (p, q) = (&a.samples[start + i], &b.samples[start + i + k]);
                    let dx = p.position_m[0] - q.position_m[0];
                    let dy = p.position_m[1] - q.position_m[1];
                    dx * dx + dy * dy
                })
                .sum();
            (k, d / m as f64)
        })
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(k, _)| k as f64 * dt)
}

/// The steady roll and pitch deficit of 5.3.2: the realistic 15 degree steps (held 1 s to
/// 2.5 s, the drone speeding up all along), with the plant's drag and without. Rows per run:
/// the deficit `reference - estimate` (what the thesis plotted: its flights had no truth, only
/// the drone's own high-pass-gyro estimate) and `reference - truth`, both averaged over the last
/// half second of the hold, and the speed at the end of the hold. The thesis' claim, "around 3
/// to 4 degrees" of deficit, is checked on the estimate of the run with drag, as two rows (at
/// least 3, at most 4).
pub fn drag_attitude_deficit(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let step = 15_f64.to_radians();
    let (at, hold) = (1.0, 1.5);
    let mut panels = Vec::new();
    for (axis, name) in [(0usize, "roll"), (1, "pitch")] {
        let mut series = Vec::new();
        for (drag, prefix) in [(Drag::Auto, "drag"), (Drag::Off, "drag_free")] {
            let mut scenario = Scenario::attitude_step(name, step, at, hold, config(seed, drag));
            scenario.name = format!("{prefix}_{name}_step");
            let run = fly(&mut out, &scenario)?;
            let exp = scenario.name.as_str();
            let (from, to) = (at + hold - 0.5, at + hold);
            let est = mean_over(&run, from, to, |s| {
                s.ref_euler_rad[axis] - s.est_euler_rad[axis]
            }) * DEG;
            let truth = mean_over(&run, from, to, |s| {
                s.ref_euler_rad[axis] - s.euler_rad[axis]
            }) * DEG;
            let speed = run
                .samples
                .iter()
                .rfind(|s| s.t_s <= to)
                .map_or(f64::NAN, |s| s.velocity_m_s[0].hypot(s.velocity_m_s[1]));
            let row =
                |metric: &str, v: f64, unit: &str| SummaryRow::new(exp, MODE, metric, v, unit);
            if drag == Drag::Auto {
                out.rows
                    .push(row("estimate_deficit", est, "deg").with_claim(Claim::at_least(3.0)));
                out.rows.push(
                    row("estimate_deficit_upper", est, "deg").with_claim(Claim::at_most(4.0)),
                );
            } else {
                out.rows.push(row("estimate_deficit", est, "deg"));
            }
            out.rows.push(row("true_deficit", truth, "deg"));
            out.rows.push(row("speed_at_end_of_hold", speed, "m/s"));
            let (t, r) = run.series(0.0, |s| s.ref_euler_rad[axis] * DEG);
            if series.is_empty() {
                series.push(Series::new("reference", &t, &r));
            }
            let label = if drag == Drag::Auto {
                "drag"
            } else {
                "drag-free"
            };
            let (t, y) = run.series(0.0, |s| s.euler_rad[axis] * DEG);
            series.push(Series::new(&format!("true ({label})"), &t, &y));
            let (t, e) = run.series(0.0, |s| s.est_euler_rad[axis] * DEG);
            series.push(Series::new(&format!("estimate ({label})"), &t, &e));
            out.runs.push(run);
        }
        panels.push(Panel::time(&format!("{name} step"), "angle [deg]", series));
    }
    out.figures.push(Figure {
        file: "drag_attitude_deficit".into(),
        title: "Section 5.3.2: 15 degree steps, realistic, with and without drag".into(),
        panels,
    });
    Ok(out)
}

/// Point to point with drag lagging the drag-free simulation (5.4): the realistic
/// point-to-point flight on the low-pass filter, with the plant's drag and without, the same
/// seed (the same sensor noise). Rows: the shift that best lines up the drag run's path with
/// the drag-free one (positive: the drag run lags; claim: at least one record period), and the
/// RMS tracking errors of both.
pub fn drag_point_to_point(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let mut runs = Vec::new();
    for (drag, name) in [
        (Drag::Auto, "drag_point_to_point"),
        (Drag::Off, "drag_free_point_to_point"),
    ] {
        let mut scenario = Scenario::point_to_point(config(seed, drag), GlobalFilter::LowPass);
        scenario.name = name.into();
        runs.push(fly(&mut out, &scenario)?);
    }
    let record_period = 1.0 / runs[0].scenario.config.record_rate_hz;
    let lag = path_lag_s(&runs[1], &runs[0], 2.0, 2.0).unwrap_or(f64::NAN);
    out.rows.push(
        SummaryRow::new(
            "drag_point_to_point",
            MODE,
            "path_lag_behind_drag_free",
            lag,
            "s",
        )
        .with_claim(Claim::at_least(record_period)),
    );
    for run in &runs {
        out.rows.push(SummaryRow::new(
            &run.scenario.name,
            MODE,
            "rms_tracking_error",
            super::tracking_error(run).unwrap_or(f64::NAN),
            "m",
        ));
    }
    let mut panels = Vec::new();
    for (axis, name) in [(0usize, "x"), (1, "y")] {
        let (t, r) = runs[0].series(0.0, |s| s.ref_position_m[axis]);
        let mut series = vec![Series::new("reference", &t, &r)];
        for (run, label) in runs.iter().zip(["drag", "drag-free"]) {
            let (t, y) = run.series(0.0, |s| s.position_m[axis]);
            series.push(Series::new(&format!("true ({label})"), &t, &y));
        }
        panels.push(Panel::time(
            &format!("global {name}"),
            &format!("{name} [m]"),
            series,
        ));
    }
    out.figures.push(Figure {
        file: "drag_point_to_point".into(),
        title: "Section 5.4: point to point, realistic, with and without drag".into(),
        panels,
    });
    out.runs.extend(runs);
    Ok(out)
}
