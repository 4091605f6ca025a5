//! The closed-loop simulator: the thesis chapter 5 experiments, perfect and realistic.
//!
//! - [`Scenario`] / [`SimConfig`]: what to fly and how the loop runs (rates of figure 5.8,
//!   [`Mode`], seed, camera latency, body drag, divergence limits), validated with errors that
//!   name the field; [`Scenario::from_json`] reads a scenario file. Named constructors give the
//!   thesis experiments ([`Scenario::height_steps`], [`Scenario::circle`], ...).
//! - [`simulate`] / [`simulate_with`] / [`Simulator`]: the multi-rate loop: quad-dynamics'
//!   RK4 plant at 1 kHz or faster (f64), quad-sensors' gyro, accelerometer (200 Hz), sonar
//!   (25 Hz) and Kinect (30 Hz, optional latency) models, quad-control's loops (perfect mode,
//!   true state fed back) or its [`FlightController`](crate::control::FlightController)
//!   (realistic mode) at 200 Hz, the global loop at the camera rate, and a bank of every
//!   quad-estimators filter side by side. [`Models`] holds every model and gain.
//! - Fault injection ([`Fault`], [`FaultKind`] in [`SimConfig::faults`], issue 20): sonar
//!   dropout, spikes and stuck value, gyro spikes and saturation, accelerometer clipping and
//!   vibration, camera outliers, outages and latency jitter, lost navboard samples and bad
//!   `dt`, a weak or lost motor, each over a window of scenario time, seeded; the fault
//!   experiments ([`fault_flights`], [`fault_monte_carlo`]) give the summary's `fault_*` rows.
//! - [`Run`]: the recorded [`Sample`]s, CSV ([`Run::write_csv`]), the replay's flight log
//!   ([`Run::to_flight_log`]), and how it ended ([`Outcome`]); a divergence stops the run with
//!   a [`Divergence`] report.
//! - Metrics ([`step_metrics`], [`circle_radial_error_pct`], [`angle_error_metrics`], ...),
//!   [`monte_carlo`] over seeds on all cores, SVG figures ([`write_svg`]), the [`Summary`]
//!   table and its JSON.
//! - The experiments of chapter 5 ([`local_reference_following`], [`filters_at_rest`],
//!   [`filters_roll_step`], [`point_to_point`], [`circle`], [`monte_carlo_flights`]) and
//!   [`run_all`], which `cargo run --release --example thesis` calls.
//!
//! # Example
//! ```
//! use quad_sim::sim::{GlobalFilter, Scenario, SimConfig, circle_metrics, simulate};
//! // One lap of the 0.6 m circle, perfect loop.
//! let run = simulate(&Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0))?;
//! assert!(run.completed());
//! let (radial_pct, _) = circle_metrics(&run)?;
//! assert!(radial_pct < 2.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod air;
mod bank;
mod config;
mod divergence;
mod engine;
mod experiments;
mod faults;
mod metrics;
mod monte_carlo;
mod plot;
mod record;
mod scenario;
mod summary;
mod target_dir;

pub use air::{
    AirResistanceConfig, Drag, GustConfig, TURBULENCE_RATE_HZ, TurbulenceConfig, WindConfig,
    WindStepConfig,
};
pub use bank::BankConfig;
pub use config::{BodyDrag, ConfigError, DivergenceLimits, Mode, PositionControl, SimConfig};
pub use divergence::{Divergence, DivergenceReason, EnvelopeState, check_envelope};
pub use engine::{Models, SimError, Simulator, simulate, simulate_with, thesis_gyro_pitch};
pub use experiments::{
    ExperimentOutput, Figure, ReplayFigure, ThesisError, ThesisOptions, circle, circle_metrics,
    direct_integration_drift, drag_attitude_deficit, drag_point_to_point, family_defaults_check,
    filter_metrics, filters_at_rest, filters_roll_step, local_reference_following,
    local_step_metrics, mode_name, model_estimators, monte_carlo_flight, monte_carlo_flights,
    point_to_point, run_all, tracking_error, trajectory_tracking,
};
pub use experiments::{
    LostMotorEffect, SpikeEffect, camera_outliers_circle_pct, fault_flights, fault_monte_carlo,
    fault_monte_carlo_rows, lost_motor, random_fault, sonar_dropout, sonar_spike, weak_motor,
};
pub use faults::{ACCEL_FULL_SCALE_G, Fault, FaultKind, FaultState, GYRO_FULL_SCALE_RAD_S};
pub use metrics::{
    AngleErrorMetrics, MetricsError, StepMetrics, angle_error_metrics, circle_radial_error_pct,
    median_and_worst, no_worse_than_fraction, rms, rms_tracking_error, step_metrics,
};
pub use monte_carlo::{MetricStats, MonteCarlo, RunMetrics, monte_carlo};
pub use plot::{Panel, PlotError, Series, write_svg};
pub use record::{CsvFormat, Outcome, Run, Sample, csv_columns};
pub use scenario::{
    CAMERA_CENTER_M, CAMERA_X_RANGE_M, CAMERA_Y_RANGE_M, GlobalFilter, HOVER_HEIGHT_M, LocalFilter,
    LocalStep, MetricsWindow, Reference, Scenario, Setpoint, Waypoint,
};
pub use summary::{Claim, Status, Summary, SummaryRow};
pub use target_dir::example_target_dir;
