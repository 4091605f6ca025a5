//! Metrics of a run, as the experiments report them.

use crate::sim::metrics::{
    AngleErrorMetrics, StepMetrics, angle_error_metrics, circle_radial_error_pct,
    rms_tracking_error, step_metrics,
};
use crate::sim::record::Run;
use crate::sim::scenario::{LocalFilter, Reference};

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
) -> Vec<(f64, f64, Result<StepMetrics, crate::sim::MetricsError>)> {
    let Reference::Local { steps } = &run.scenario.reference else {
        return Vec::new();
    };
    let value = |s: &crate::sim::LocalStep| match channel {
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
) -> Vec<(
    LocalFilter,
    Result<AngleErrorMetrics, crate::sim::MetricsError>,
)> {
    let sel: Vec<&crate::sim::Sample> = run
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
pub fn circle_metrics(run: &Run) -> Result<(f64, f64), crate::sim::MetricsError> {
    let Reference::Circle {
        center_x_m,
        center_y_m,
        radius_m,
        ..
    } = run.scenario.reference
    else {
        return Err(crate::sim::MetricsError::NoSamples);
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
pub fn tracking_error(run: &Run) -> Result<f64, crate::sim::MetricsError> {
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
