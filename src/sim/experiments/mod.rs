//! The thesis' chapter 5 experiments: run them, measure them, plot them.
//!
//! Each function flies its scenarios with [`simulate`], and returns the runs, the figures and
//! the summary rows. [`run_all`] does everything and writes it to a directory.
//!
//! One group of experiments per file: the local loop's steps (`local.rs`), the local filters at
//! rest and during a roll step (`filters.rs`), the global point-to-point and circle flights
//! (`global.rs`), the observations the thesis blames on air resistance, flown with and without
//! drag (`drag.rs`), the family's shipped defaults (`family_defaults.rs`), the Monte Carlo batches
//! and their rows (`monte_carlo.rs`); the metrics of a run they share (`measure.rs`); [`run_all`]
//! and its options (`run_all.rs`).

mod drag;
mod family_defaults;
mod faults;
mod filters;
mod global;
mod local;
mod measure;
mod model_estimators;
mod monte_carlo;
mod run_all;
mod trajectories;

pub use drag::{drag_attitude_deficit, drag_point_to_point};
pub use family_defaults::family_defaults_check;
pub use faults::{
    LostMotorEffect, SpikeEffect, camera_outliers_circle_pct, fault_flights, fault_monte_carlo,
    fault_monte_carlo_rows, lost_motor, random_fault, sonar_dropout, sonar_spike, weak_motor,
};
pub use filters::{filters_at_rest, filters_roll_step};
pub use global::{circle, point_to_point};
pub use local::local_reference_following;
pub use measure::{
    circle_metrics, direct_integration_drift, filter_metrics, local_step_metrics, tracking_error,
};
pub use model_estimators::model_estimators;
pub use monte_carlo::{monte_carlo_flight, monte_carlo_flights};
pub use run_all::{ThesisError, ThesisOptions, run_all};
pub use trajectories::trajectory_tracking;

use super::Mode;
use super::engine::{SimError, simulate};
use super::metrics::StepMetrics;
use super::plot::Panel;
use super::record::{Outcome, Run};
use super::scenario::Scenario;
use super::summary::{Claim, SummaryRow};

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
