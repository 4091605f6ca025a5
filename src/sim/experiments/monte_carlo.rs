//! The Monte Carlo batches and their summary rows.

use super::{circle_metrics, tracking_error};
use crate::sim::SimConfig;
use crate::sim::engine::simulate;
use crate::sim::monte_carlo::{MonteCarlo, RunMetrics, monte_carlo};
use crate::sim::record::Outcome;
use crate::sim::scenario::{GlobalFilter, Reference, Scenario};
use crate::sim::summary::{Claim, SummaryRow};

/// Metrics of one Monte Carlo flight (recording at 20 Hz): hover RMS position error (m) or
/// circle RMS radial error (%).
pub fn monte_carlo_flight(scenario: &Scenario) -> Result<RunMetrics, crate::sim::Divergence> {
    let run = simulate(scenario).map_err(|e| crate::sim::Divergence {
        time_s: 0.0,
        state: "setup",
        value: f64::NAN,
        limit: f64::NAN,
        reason: crate::sim::DivergenceReason::StepRefused,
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
        crate::sim::rms(&z).unwrap_or(f64::NAN),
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
        // The metrics read the flight, not the filter bank.
        config.filter_bank = false;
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

pub(super) fn monte_carlo_rows(name: &str, mc: &MonteCarlo) -> Vec<SummaryRow> {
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
