//! Local reference following: the height and attitude steps.

use super::{DEG, ExperimentOutput, Figure, fly, local_step_metrics, mode_name, step_rows};
use crate::sim::engine::SimError;
use crate::sim::plot::{Panel, Series};
use crate::sim::scenario::Scenario;
use crate::sim::summary::{Claim, SummaryRow};
use crate::sim::{Mode, SimConfig};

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
