//! The local filters at rest and during a roll step.

use super::{
    DEG, ExperimentOutput, Figure, direct_integration_drift, filter_metrics, fly, mode_name,
};
use crate::sim::engine::SimError;
use crate::sim::plot::{Panel, Series};
use crate::sim::scenario::{LocalFilter, Scenario};
use crate::sim::summary::{Claim, SummaryRow};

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
            let g = crate::sim::engine::thesis_gyro_pitch();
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

/// Local filters during a 15 degree roll step (figures 5.10 and 5.11), without and with the
/// plant's drag. Reports each filter's mean and largest under-reading in the transient (4.5 s
/// to 5 s) and its error at the end (6.5 s to 7.5 s), and, for the complementary and Kalman
/// filters, whether they come back toward the truth after the transient (5.3.1; claimed with
/// drag).
pub fn filters_roll_step(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let mut panels = Vec::new();
    let mut accel = Vec::new();
    for drag in [false, true] {
        let scenario = Scenario::filters_roll_step(seed, drag);
        let run = fly(&mut out, &scenario)?;
        let exp = scenario.name.as_str();
        let mode = mode_name(scenario.config.mode);
        // (filter, transient max under-reading, late mean under-reading), rad.
        let mut recovery: Vec<(LocalFilter, f64, f64)> = Vec::new();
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
                if window == "transient" {
                    recovery.push((f, max, f64::NAN));
                } else if let Some(r) = recovery.iter_mut().find(|r| r.0 == f) {
                    r.2 = mean;
                }
            }
        }
        // 5.3.1: after the transient, the accelerometer-aided filters "had the trend of going
        // up" toward the truth on the real drone. Two rows each: the slope of the estimate from
        // 5 s to the end (deg/s; claimed at least 0 with drag, the thesis' "trend of going
        // up"), and the late mean under-reading minus the transient's largest (negative when
        // the filter has come back past its worst; shown, not claimed). Drag-free both are
        // only shown: without air resistance the accelerometer reads no tilt at all.
        for (f, transient_max, late_mean) in recovery {
            if !matches!(f, LocalFilter::Complementary | LocalFilter::Kalman) {
                continue;
            }
            let k = LocalFilter::ALL.iter().position(|g| *g == f).unwrap_or(0);
            let (t, y) = run.series(5.0, |s| s.bank_roll_rad[k]);
            let trend = SummaryRow::new(
                exp,
                mode,
                &format!("{}_steady_trend", f.name()),
                least_squares_slope(&t, &y) * DEG,
                "deg/s",
            );
            out.rows.push(if drag {
                trend.with_claim(Claim::at_least(0.0))
            } else {
                trend
            });
            out.rows.push(SummaryRow::new(
                exp,
                mode,
                &format!("{}_late_minus_transient_under_reading", f.name()),
                (late_mean - transient_max) * DEG,
                "deg",
            ));
        }
        let mut series = Vec::new();
        let (t, y) = run.series(4.0, |s| s.euler_rad[0] * DEG);
        series.push(Series::new("true", &t, &y));
        for (k, f) in LocalFilter::ALL.iter().enumerate() {
            let (t, y) = run.series(4.0, |s| s.bank_roll_rad[k] * DEG);
            series.push(Series::new(f.name(), &t, &y));
        }
        let label = if drag {
            "with rotor drag"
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

/// Slope of the least-squares line through `(t, y)` (NaN for fewer than two distinct times).
fn least_squares_slope(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sty, mut stt) = (0.0, 0.0);
    for (a, b) in t.iter().zip(y) {
        sty += (a - mt) * (b - my);
        stt += (a - mt) * (a - mt);
    }
    if stt > 0.0 { sty / stt } else { f64::NAN }
}
