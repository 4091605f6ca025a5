//! Scenarios: what the drone is asked to do, for how long, with which filters; the thesis
//! experiments of chapter 5 as named constructors; loading from a JSON scenario file.
//!
//! One part per file: the filters to fly on (`filters.rs`), the reference to follow
//! (`reference.rs`), the checks of every value (`validate.rs`), JSON (`json.rs`), and the
//! thesis' set-up and experiments as named constructors (`thesis.rs`).

mod filters;
mod json;
mod reference;
mod thesis;
mod validate;

pub use filters::{GlobalFilter, LocalFilter};
pub use reference::{LocalStep, Reference, Setpoint, Waypoint};
pub use thesis::{CAMERA_CENTER_M, CAMERA_X_RANGE_M, CAMERA_Y_RANGE_M, HOVER_HEIGHT_M};

use serde::{Deserialize, Serialize};

use super::config::SimConfig;

/// When the metrics of a run are computed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsWindow {
    /// Metrics use samples from this time on, s (skips the start-up transient).
    pub from_s: f64,
}

/// A complete experiment: what to fly, how long, with which filters, and the loop settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name, used for file names (`target/thesis/<name>.csv`).
    pub name: String,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Initial earth-frame position (x, y, z), m; the drone starts level, at rest, hovering
    /// (motors at hover speed) unless the reference is [`Reference::AtRest`].
    pub initial_position_m: [f64; 3],
    /// Initial yaw, rad.
    #[serde(default)]
    pub initial_yaw_rad: f64,
    /// The reference to follow.
    pub reference: Reference,
    /// The local filter whose angle is fed back in realistic mode.
    #[serde(default = "default_local")]
    pub local_filter: LocalFilter,
    /// The global filter whose position and velocity are fed back in realistic mode.
    #[serde(default = "default_global")]
    pub global_filter: GlobalFilter,
    /// When the metrics start.
    #[serde(default = "default_window")]
    pub metrics: MetricsWindow,
    /// Loop settings.
    #[serde(default)]
    pub config: SimConfig,
}

fn default_local() -> LocalFilter {
    LocalFilter::HighPass
}
fn default_global() -> GlobalFilter {
    GlobalFilter::LowPass
}
fn default_window() -> MetricsWindow {
    MetricsWindow { from_s: 0.0 }
}

#[cfg(test)]
mod tests;
