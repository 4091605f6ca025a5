//! Every experiment in one call, written to a directory: [`run_all`] and its options.

use std::path::{Path, PathBuf};

use super::monte_carlo::monte_carlo_rows;
use super::{
    ExperimentOutput, circle, drag_attitude_deficit, drag_point_to_point, family_defaults_check,
    filters_at_rest, filters_roll_step, local_reference_following, model_estimators,
    monte_carlo_flights, point_to_point, run_name, trajectory_tracking,
};
use crate::sim::engine::SimError;
use crate::sim::plot::write_svg;
use crate::sim::summary::Summary;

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
    Plot(PathBuf, crate::sim::PlotError),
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
    progress(
        "air resistance: the roll/pitch deficit (5.3.2) and point to point (5.4), with and without drag",
    );
    all.merge(drag_attitude_deficit(options.seed)?);
    all.merge(drag_point_to_point(options.seed)?);
    progress("trajectory tracking: cascade, feed-forward, geometric (issue 18)");
    all.merge(trajectory_tracking()?);
    progress("model-based estimators: velocity from drag, wind, torque-model attitude (issue 17)");
    all.merge(model_estimators(100, options.seed)?);
    progress("the family's shipped safety limits, for comparison");
    all.merge(family_defaults_check(options.seed)?);
    progress("faults injected: sonar spike and dropout, camera outliers, weak and lost motor");
    all.merge(super::fault_flights(options.seed)?);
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
        progress(&format!(
            "Monte Carlo: {} realistic hover and circle flights each with a random fault",
            options.monte_carlo_seeds
        ));
        all.rows
            .extend(super::fault_monte_carlo_rows(&seeds, &mut progress));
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
