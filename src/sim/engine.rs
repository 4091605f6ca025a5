//! The multi-rate closed loop of figure 5.8.
//!
//! ```text
//! every plant tick (>= 1 kHz):   RK4 step of quad-dynamics' Model, f64, motor speeds held
//! at the IMU rate (200 Hz):      gyro and accelerometer models sample the true state
//! at the sonar rate (25 Hz):     altimeter model samples the true height
//! at the camera rate (30 Hz):    Kinect model samples the true position; the fix reaches the
//!                                global loop `camera_latency_s` later
//! at the controller rate (200 Hz):
//!     perfect:   quad-control's FlightLoops (local and global loops) on the true state
//!                and velocity at the camera rate
//!     realistic: quad-control's FlightController on the calibrated sensor samples
//! every record period:           one Sample
//! ```
//!
//! Sensor readings are converted to the controller's calibrated SI inputs at this edge: the
//! altimeter and camera readings through the inverse of their identified linear models (3.13,
//! 3.10), which is what a calibrated driver does.

use core::fmt;

use nalgebra::Vector3;
use quad_control::{
    AttitudeEstimator, Estimate, FlightConfig, FlightController, FlightLoops, FlightMode,
    GeometricConfig, GeometricController, ImuSample, PositionEstimate, PositionFilterKind,
    PositionFix, RigidBodyState, SetPoints, TrajectorySample,
};
use quad_dynamics::{AirResistance, ArDrone, EulerAngles, Input, Model, State};
use quad_estimators::CameraAxis;
use quad_sensors::{
    Accelerometer, AccelerometerConfig, Altimeter, AltimeterConfig, BiasWalk, Gyro, GyroAxis,
    GyroConfig, Kinect, KinectAxis, KinectConfig, Reading,
};

use super::air::WindField;
use super::bank::{BankConfig, FilterBank};
use super::config::{ConfigError, Mode, PositionControl, check_range};
use super::divergence::{Divergence, DivergenceReason, EnvelopeState, check_envelope};
use super::record::{Outcome, Run, Sample};
use super::scenario::{GlobalFilter, LocalFilter, Reference, Scenario, Setpoint};

mod control;
mod models;
mod sensing;

use control::{Controller, flight_config};
pub use models::Models;

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// The scenario, its configuration or [`Models::preroll_s`] is invalid (the error names
    /// the field: `config.plant_rate_hz`, `models.preroll_s`, ...).
    Config(ConfigError),
    /// A family crate refused the configuration the simulator built from the scenario.
    Setup {
        /// Which part (`"quad-sensors gyro"`, `"quad-control"`, ...).
        part: &'static str,
        /// Its error message.
        message: String,
    },
    /// A run that had to complete diverged (from the experiment drivers).
    Diverged {
        /// The run (`<scenario>_<mode>`).
        scenario: String,
        /// When and why.
        report: Divergence,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(e) => write!(f, "invalid scenario: {e}"),
            Self::Setup { part, message } => {
                write!(f, "{part} refused its configuration: {message}")
            }
            Self::Diverged { scenario, report } => write!(f, "{scenario}: {report}"),
        }
    }
}

impl core::error::Error for SimError {}

impl From<ConfigError> for SimError {
    fn from(e: ConfigError) -> Self {
        Self::Config(e)
    }
}

fn setup<E: fmt::Display>(part: &'static str) -> impl FnOnce(E) -> SimError {
    move |e| SimError::Setup {
        part,
        message: e.to_string(),
    }
}

/// The thesis' pitch gyro (table 3.3) as `(b0 rad/s, b1 rad/s^2, ARW rad/sqrt(s), rate random
/// walk rad/s/sqrt(s))`, read from quad-sensors' model.
pub fn thesis_gyro_pitch() -> (f64, f64, f64, f64) {
    let a = GyroConfig::thesis().axes[1];
    let k = a.bias_walk.rate_random_walk().unwrap_or(0.0);
    (
        f64::from(a.constant_bias_rad_s),
        f64::from(a.bias_drift_rad_s2),
        f64::from(a.angle_random_walk_rad_sqrt_s),
        f64::from(k),
    )
}

/// A fixed-rate schedule on the plant clock: due at `k / rate`, k = 0, 1, 2, ...
#[derive(Debug, Clone, Copy)]
struct Schedule {
    period_s: f64,
    next: u64,
}

impl Schedule {
    fn new(rate_hz: f64) -> Self {
        Self {
            period_s: if rate_hz > 0.0 {
                1.0 / rate_hz
            } else {
                f64::INFINITY
            },
            next: 0,
        }
    }

    /// True (and advance) when `t_s` has reached the next due time (to a millionth of a
    /// period, so that exact multiples are not lost to rounding).
    fn due(&mut self, t_s: f64) -> bool {
        if !self.period_s.is_finite() {
            return false;
        }
        let due = self.next as f64 * self.period_s;
        if t_s + 1e-6 * self.period_s >= due {
            let k = (t_s / self.period_s + 1e-6).floor() as u64;
            self.next = k.max(self.next) + 1;
            true
        } else {
            false
        }
    }
}

/// Run a scenario with the models of the thesis experiments ([`Models::experiments`]).
///
/// A run that diverges is not an error: it returns `Ok` with [`Outcome::Diverged`] and the
/// samples recorded before the divergence (none of them holds a NaN).
///
/// # Errors
/// [`SimError::Config`] naming the first invalid field of the scenario (or
/// `models.preroll_s`); [`SimError::Setup`] when a family crate refuses the configuration (a
/// model or gain in [`Models`] out of its range).
pub fn simulate(scenario: &Scenario) -> Result<Run, SimError> {
    simulate_with(scenario, &Models::experiments())
}

/// Run a scenario with the given models (to change a gain or a filter).
///
/// # Errors
/// As [`simulate`].
pub fn simulate_with(scenario: &Scenario, models: &Models) -> Result<Run, SimError> {
    let mut sim = Simulator::new(scenario, models)?;
    sim.run_to_end();
    Ok(sim.finish())
}

/// What the controller sees of the sensors (calibrated, SI).
#[derive(Debug, Clone, Copy, Default)]
struct SensorState {
    gyro: [f32; 3],
    accel_g: [f32; 3],
    accel_m_s2: [f32; 3],
    sonar_m: Option<f32>,
    /// A new altimeter reading arrived since the last controller step.
    sonar_new: bool,
    /// Last camera fix (calibrated) delivered to the global loop.
    camera_m: Option<[f32; 2]>,
    /// A fix delivered since the last controller step, not yet given to the controller.
    pending_fix: Option<[f32; 2]>,
    camera_fixes: u64,
}

/// A running simulation: build it from a scenario, step it, collect the run.
///
/// Time: the plant clock `tau` starts at 0; the scenario's time is `t = tau - preroll`, where
/// the pre-roll (realistic mode only, [`Models::preroll_s`]) is the take-off before the
/// scenario starts.
#[derive(Debug, Clone)]
pub struct Simulator {
    scenario: Scenario,
    model: Model,
    state: State,
    input: Input,
    wind: WindField,
    /// The wind over the current plant tick, earth frame, m/s.
    wind_m_s: Vector3<f64>,
    dt_s: f64,
    tick: u64,
    ticks: u64,
    preroll_ticks: u64,
    gyro: Gyro,
    accel: Accelerometer,
    altimeter: Altimeter,
    kinect: Kinect,
    sonar_due: sensing::SensorDue,
    camera_due: sensing::SensorDue,
    altimeter_cfg: AltimeterConfig,
    camera_axes: [CameraAxis; 2],
    imu_schedule: Schedule,
    controller_schedule: Schedule,
    record_schedule: Schedule,
    camera_queue: std::collections::VecDeque<(f64, [f32; 2])>,
    sensors: SensorState,
    bank: FilterBank,
    /// The bank runs: it is on and something records it.
    run_bank: bool,
    last_imu_s: Option<f64>,
    last_controller_s: Option<f64>,
    controller: Controller,
    setpoint: Setpoint,
    estimate: Estimate,
    est_position: [f64; 2],
    est_velocity: [f64; 2],
    start_xy: [f64; 2],
    samples: Vec<Sample>,
    outcome: Option<Divergence>,
    at_rest: bool,
    faults: super::faults::FaultState,
}

impl Simulator {
    /// Build the loop for `scenario`: the plant hovering at the initial position (perfect
    /// mode), on the floor below it ready for the pre-roll take-off (realistic mode) or resting
    /// ([`Reference::AtRest`]); the sensors (ideal in perfect mode), the filter bank and the
    /// controller.
    ///
    /// # Errors
    /// As [`simulate`].
    pub fn new(scenario: &Scenario, models: &Models) -> Result<Self, SimError> {
        scenario.validate()?;
        // A NaN or negative pre-roll would otherwise become 0 s without a word (`max(0)`),
        // and the realistic run would "diverge" at t = 0 on the floor.
        check_range(
            "models.preroll_s",
            models.preroll_s,
            0.0,
            600.0,
            "0 s <= pre-roll <= 600 s",
        )?;
        let c = &scenario.config;
        let mut models = models.clone();
        if c.mode == Mode::Perfect {
            models.ideal_sensors();
        }
        let mut vehicle = models.vehicle;
        if let Some(d) = c.body_drag {
            vehicle.linear_drag_n_s_m = Some(Vector3::new(d.kx_n_s_m, d.ky_n_s_m, d.kz_n_s_m));
        }
        let air = c.drag.air_resistance(c.mode, &models.air_resistance);
        let model = Model::new(vehicle)
            .map_err(setup("quad-dynamics model"))?
            .with_air_resistance(air)
            .map_err(setup("quad-dynamics air resistance"))?;
        let wind = WindField::new(&c.wind, c.seed).map_err(|message| SimError::Setup {
            part: "quad-dynamics wind",
            message,
        })?;
        let at_rest = matches!(scenario.reference, Reference::AtRest);
        let preroll = c.mode == Mode::Realistic && !at_rest;
        let mut state = model.hover_state();
        let [x, y, z] = scenario.initial_position_m;
        state.position_m = Vector3::new(x, y, z);
        if at_rest || preroll {
            state.motor_speed_rad_s = [0.0; 4];
            state.position_m.z = 0.0;
        }
        // The FlightController's yaw is the gyro integral from power-on (like the driver's):
        // in realistic mode the drone is powered on facing earth +x (yaw 0) and turns to its
        // yaw set point during the pre-roll. `initial_yaw_rad` is the perfect loop's start.
        let yaw0 = if preroll {
            0.0
        } else {
            scenario.initial_yaw_rad
        };
        state.attitude = EulerAngles::new(0.0, 0.0, yaw0).to_quaternion();
        let input = Input::MotorSpeedRadS(state.motor_speed_rad_s);

        models.gyro.rate_hz = c.imu_rate_hz as f32;
        models.accelerometer.rate_hz = c.imu_rate_hz as f32;
        models.altimeter.rate_hz = c.sonar_rate_hz as f32;
        models.kinect.rate_hz = c.camera_rate_hz as f32;
        let seed = c.seed;
        let gyro = Gyro::new(models.gyro, seed).map_err(setup("quad-sensors gyro"))?;
        let accel = Accelerometer::new(models.accelerometer, seed)
            .map_err(setup("quad-sensors accelerometer"))?;
        let altimeter =
            Altimeter::new(models.altimeter, seed).map_err(setup("quad-sensors altimeter"))?;
        let kinect = Kinect::new(models.kinect, seed).map_err(setup("quad-sensors kinect"))?;
        let camera_axes = [
            CameraAxis {
                scale: models.kinect.x.scale,
                offset_m: models.kinect.x.offset_m,
            },
            CameraAxis {
                scale: models.kinect.y.scale,
                offset_m: models.kinect.y.offset_m,
            },
        ];
        let imu_period = (1.0 / c.imu_rate_hz) as f32;
        let mut bank = FilterBank::new(&models.bank, camera_axes, imu_period)
            .map_err(setup("quad-estimators filter bank"))?;
        bank.start_at([x, y])
            .map_err(setup("quad-estimators filter bank"))?;

        let controller = match c.mode {
            Mode::Perfect if c.position_control == PositionControl::Geometric => {
                Controller::Geometric(
                    GeometricController::new(GeometricConfig::ardrone())
                        .map_err(setup("quad-control GeometricController"))?,
                )
            }
            Mode::Perfect | Mode::Observe => Controller::Perfect {
                loops: FlightLoops::new(
                    models.flight.local,
                    models.flight.global,
                    models.flight.fix_timeout_s,
                )
                .map_err(setup("quad-control FlightLoops"))?,
                global_schedule: Schedule::new(c.camera_rate_hz),
                last_global_s: None,
            },
            Mode::Realistic => Controller::Realistic(
                FlightController::new(flight_config(&models, scenario))
                    .map_err(setup("quad-control FlightController"))?,
            ),
        };
        let dt_s = 1.0 / c.plant_rate_hz;
        let preroll_ticks = if preroll {
            (models.preroll_s.max(0.0) / dt_s).round() as u64
        } else {
            0
        };
        let ticks = preroll_ticks + (scenario.duration_s / dt_s).round() as u64;
        let record_capacity = (scenario.duration_s * c.record_rate_hz) as usize + 2;
        Ok(Self {
            scenario: scenario.clone(),
            model,
            state,
            input,
            wind,
            wind_m_s: Vector3::zeros(),
            dt_s,
            tick: 0,
            ticks,
            preroll_ticks,
            gyro,
            accel,
            altimeter,
            kinect,
            sonar_due: sensing::SensorDue::new(models.altimeter.rate_hz),
            camera_due: sensing::SensorDue::new(models.kinect.rate_hz),
            altimeter_cfg: models.altimeter,
            camera_axes,
            imu_schedule: Schedule::new(c.imu_rate_hz),
            controller_schedule: Schedule::new(c.controller_rate_hz),
            record_schedule: Schedule::new(c.record_rate_hz),
            camera_queue: std::collections::VecDeque::with_capacity(8),
            sensors: SensorState::default(),
            bank,
            run_bank: c.filter_bank && c.record_rate_hz > 0.0,
            last_imu_s: None,
            last_controller_s: None,
            controller,
            setpoint: scenario.reference.setpoint(0.0),
            estimate: Estimate::default(),
            est_position: [x, y],
            est_velocity: [0.0; 2],
            start_xy: [x, y],
            samples: Vec::with_capacity(record_capacity),
            outcome: None,
            at_rest,
            faults: super::faults::FaultState::new(&c.faults, c.seed).map_err(setup("faults"))?,
        })
    }

    /// Plant clock, s (0 at the start of the pre-roll).
    fn clock_s(&self) -> f64 {
        self.tick as f64 * self.dt_s
    }

    /// Scenario time, s (negative during the pre-roll).
    pub fn time_s(&self) -> f64 {
        (self.tick as f64 - self.preroll_ticks as f64) * self.dt_s
    }

    /// True once the run has reached its duration or diverged.
    pub fn finished(&self) -> bool {
        self.tick >= self.ticks || self.outcome.is_some()
    }

    /// Run until the end of the scenario's `duration_s` (or a divergence).
    pub fn run_to_end(&mut self) {
        while !self.finished() {
            self.step();
        }
    }

    /// The run so far (its samples, and [`Outcome::Completed`] unless it diverged; a run
    /// stopped before its end by the caller also reads as completed, with `end_time_s`
    /// telling how far it got, s).
    pub fn finish(self) -> Run {
        let end_time_s = self.time_s();
        Run {
            scenario: self.scenario,
            samples: self.samples,
            outcome: match self.outcome {
                None => Outcome::Completed,
                Some(d) => Outcome::Diverged(d),
            },
            end_time_s,
        }
    }

    fn diverge(&mut self, state: &'static str, reason: DivergenceReason, detail: String) {
        self.outcome = Some(Divergence {
            time_s: self.time_s(),
            state,
            value: f64::NAN,
            limit: f64::NAN,
            reason,
            detail,
        });
    }

    fn in_preroll(&self) -> bool {
        self.tick < self.preroll_ticks
    }

    /// One plant tick of `1 / plant_rate_hz` s: sensors, controller and recording when due,
    /// then one RK4 step. Does nothing once [`Simulator::finished`].
    pub fn step(&mut self) {
        if self.finished() {
            return;
        }
        let tau = self.clock_s();
        let t = self.time_s();
        self.wind_m_s = self.wind.at(tau, t);
        if self.tick == self.preroll_ticks
            && self.preroll_ticks > 0
            && let Controller::Realistic(fc) = &self.controller
            && fc.mode() != FlightMode::Flying
        {
            {
                let mode = fc.mode();
                self.diverge(
                    "flight_mode",
                    DivergenceReason::StepRefused,
                    format!("not flying after the pre-roll take-off (mode {mode:?})"),
                );
                return;
            }
        }
        if let Err((what, e)) = self.sample_sensors(tau) {
            self.diverge(what, DivergenceReason::StepRefused, e);
            return;
        }
        if self.controller_schedule.due(tau) {
            if let Err((what, e)) = self.control(tau, t) {
                self.diverge(what, DivergenceReason::StepRefused, e);
                return;
            }
            let env = self.envelope();
            let mut limits = self.scenario.config.limits;
            if self.in_preroll() {
                limits.min_height_m = limits.min_height_m.min(-1.0e-3);
            }
            if let Some(d) = check_envelope(t, &env, self.start_xy, &limits) {
                self.outcome = Some(d);
                return;
            }
        }
        if !self.in_preroll() && self.record_schedule.due(t) {
            let s = self.sample(t);
            self.samples.push(s);
        }
        if !self.at_rest {
            // In place: the state is not copied out of a result at every tick.
            if let Err(e) =
                self.model
                    .advance_in_wind(&mut self.state, &self.input, &self.wind_m_s, self.dt_s)
            {
                self.diverge("state", DivergenceReason::NonFinite, e.to_string());
                return;
            }
            if self.in_preroll() && self.state.position_m.z < 0.0 {
                self.ground_contact();
            }
        }
        self.tick += 1;
        if self.tick >= self.ticks && !self.at_rest {
            // Final state check, so a run never "completes" on a non-physical state.
            let env = self.envelope();
            if let Some(d) = check_envelope(
                self.time_s(),
                &env,
                self.start_xy,
                &self.scenario.config.limits,
            ) {
                self.outcome = Some(d);
            }
        }
    }

    /// The floor during the pre-roll take-off: the drone rests level on it (only the yaw is
    /// kept) until the thrust lifts it.
    fn ground_contact(&mut self) {
        let yaw = self.state.euler().yaw;
        self.state.position_m.z = 0.0;
        self.state.velocity_body_m_s = Vector3::zeros();
        self.state.angular_velocity_body_rad_s = Vector3::zeros();
        self.state.attitude = EulerAngles::new(0.0, 0.0, yaw).to_quaternion();
    }

    fn on_the_floor(&self) -> bool {
        self.at_rest || (self.in_preroll() && self.state.position_m.z <= 0.0)
    }

    fn envelope(&self) -> EnvelopeState {
        let e = self.state.euler();
        let v = self.state.velocity_earth_m_s();
        let p = &self.state.position_m;
        let w = &self.state.angular_velocity_body_rad_s;
        EnvelopeState {
            position_m: [p.x, p.y, p.z],
            velocity_m_s: [v.x, v.y, v.z],
            euler_rad: [e.roll, e.pitch, e.yaw],
            body_rate_rad_s: [w.x, w.y, w.z],
        }
    }

    /// Specific force in the body frame, m/s^2: `R^T (a - g)` with `g = (0, 0, -g)`, which is
    /// `(thrust + drag) / m` ([`Model::specific_force_body_in_wind`]); on the floor the
    /// floor's reaction makes it `R^T (0, 0, g)`.
    fn specific_force(&self) -> [f32; 3] {
        let f = if self.on_the_floor() {
            let g = self.model.params().gravity_m_s2;
            self.state.attitude.inverse() * Vector3::new(0.0, 0.0, g)
        } else {
            self.model
                .specific_force_body_in_wind(&self.state, &self.input, &self.wind_m_s)
        };
        [f.x as f32, f.y as f32, f.z as f32]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_hits_every_multiple_and_non_integer_rates() {
        let mut s = Schedule::new(200.0);
        let hits = (0..1000).filter(|&k| s.due(f64::from(k) * 1e-3)).count();
        assert_eq!(hits, 200);
        let mut s = Schedule::new(30.0);
        let hits: Vec<u32> = (0..1000u32)
            .filter(|&k| s.due(f64::from(k) * 1e-3))
            .collect();
        assert_eq!(hits.len(), 30);
        // Each fix is taken at the first plant tick at or after k / 30 s.
        for (k, &tick) in hits.iter().enumerate() {
            let due = k as f64 / 30.0;
            let t = f64::from(tick) * 1e-3;
            assert!(t >= due - 1e-9 && t < due + 1e-3, "{k}: {t} vs {due}");
        }
    }
}
