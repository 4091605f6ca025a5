//! The family's shipped defaults against the experiments' models.

use super::{DEG, ExperimentOutput, circle_metrics, local_step_metrics, step_rows};
use crate::sim::SimConfig;
use crate::sim::engine::SimError;
use crate::sim::scenario::{GlobalFilter, Scenario};
use crate::sim::summary::SummaryRow;

/// The shipped defaults against the experiments' models ([`crate::sim::Models::family_defaults`]
/// against [`crate::sim::Models::experiments`]), reported (no claim). The gains are the same: the
/// perfect circle flown with the family's defaults (rows `perfect, family defaults`) equals the
/// experiments' perfect circle, and would show a change of the shipped gains or a gain
/// override in the experiments. The experiments open two of the driver's safety limits, which
/// only the FlightController applies (realistic mode): the 0.5 / 0.3 m/s height slew and the
/// 12 degree tilt clamp. The realistic height steps and roll step (seed `seed`, as the
/// experiments' realistic runs) flown with them show what they cost on the thesis' stepped
/// references (rows `realistic, family defaults`).
pub fn family_defaults_check(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let models = crate::sim::Models::family_defaults();
    let mode = "perfect, family defaults";
    let c = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 2.0);
    let run = crate::sim::simulate_with(&c, &models)?;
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
    let run = crate::sim::simulate_with(&h, &models)?;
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
    let run = crate::sim::simulate_with(&r, &models)?;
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
