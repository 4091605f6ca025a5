//! The multi-rate closed loop of figure 5.8.
//!
//! ```text
//! every plant tick (>= 1 kHz):   RK4 step of quad-dynamics' Model, f64, motor speeds held
//! at the IMU rate (200 Hz):      gyro and accelerometer models sample the true state
//! at the sonar rate (25 Hz):     altimeter model samples the true height
//! at the camera rate (30 Hz):    Kinect model samples the true position; the fix reaches the
//!                                global loop `camera_latency_s` later
//! at the controller rate (200 Hz):
//!     perfect:   LocalController on the true state; GlobalController on the true position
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
    AttitudeEstimator, FlightConfig, FlightController, FlightMode, GlobalController, ImuSample,
    LocalController, LocalEstimate, LocalSetpoint, PositionEstimate, PositionFilterKind,
    PositionFix, SetPoints,
};
use quad_dynamics::{ArDrone, EulerAngles, Input, Model, State};
use quad_estimators::CameraAxis;
use quad_sensors::{
    Accelerometer, AccelerometerConfig, Altimeter, AltimeterConfig, BiasWalk, Gyro, GyroAxis,
    GyroConfig, Kinect, KinectAxis, KinectConfig, Reading,
};

use super::bank::{BankConfig, FilterBank};
use super::config::{ConfigError, Mode, check_range};
use super::divergence::{Divergence, DivergenceReason, EnvelopeState, check_envelope};
use super::record::{Outcome, Run, Sample};
use super::scenario::{GlobalFilter, LocalFilter, Reference, Scenario, Setpoint};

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

/// The configuration of every model and controller the loop builds, open for users who want
/// to change a gain or a filter and see the difference.
#[derive(Debug, Clone, PartialEq)]
pub struct Models {
    /// The vehicle (the scenario's body drag is applied on top).
    pub vehicle: ArDrone,
    /// The FlightController (realistic mode). Its `local` and `global` loops are also the
    /// loops of perfect mode; its attitude and position filters are replaced by the scenario's
    /// choice, tuned as in `bank`.
    pub flight: FlightConfig,
    /// The filter bank's tunings (also the tunings of the filter fed back in realistic mode).
    pub bank: BankConfig,
    /// Gyro model (realistic mode).
    pub gyro: GyroConfig,
    /// Accelerometer model (realistic mode).
    pub accelerometer: AccelerometerConfig,
    /// Altimeter model (realistic mode).
    pub altimeter: AltimeterConfig,
    /// Kinect model (realistic mode).
    pub kinect: KinectConfig,
    /// Length of the realistic pre-roll, s: before the scenario's time 0 the drone takes off
    /// from the floor below its initial position under the FlightController and settles there
    /// (the thesis' experiments start from a steady hover, section 5.3.3). Not recorded.
    pub preroll_s: f64,
}

impl Models {
    /// The family's defaults as shipped: the thesis' AR.Drone 1 ([`ArDrone::thesis`]),
    /// [`FlightConfig::ardrone`], quad-sensors' identified models, and a bank tuned like the
    /// FlightController's filters.
    pub fn family_defaults() -> Self {
        let flight = FlightConfig::ardrone();
        let mut bank = BankConfig::default();
        if let AttitudeEstimator::HighPass { time_constant_s } = flight.attitude_estimator {
            bank.high_pass_tau_s = time_constant_s;
        }
        if let PositionFilterKind::LowPass {
            position_time_constant_s,
            velocity_time_constant_s,
        } = flight.position_filter
        {
            bank.low_pass_position_tau_s = position_time_constant_s;
            bank.low_pass_velocity_tau_s = velocity_time_constant_s;
        }
        Self {
            vehicle: ArDrone::thesis(),
            flight,
            bank,
            gyro: GyroConfig::thesis(),
            accelerometer: AccelerometerConfig::ardrone(),
            altimeter: AltimeterConfig::thesis(),
            kinect: KinectConfig::measured(),
            preroll_s: 8.0,
        }
    }

    /// The models of the thesis experiments: [`Models::family_defaults`] with two of the
    /// driver's safety limits opened, because the thesis steps its references:
    ///
    /// - height reference slew rates of 5 m/s, not the shipped 0.5 m/s up and 0.3 m/s down:
    ///   the thesis steps the height reference (eq. 4.1); the shipped ramps alone take 1 s to
    ///   2.3 s for the steps flown (summary rows `perfect, family defaults`);
    /// - attitude set points clamped at 20 degrees instead of the driver's 12: the thesis flies
    ///   15 degree roll and pitch steps (figures 5.10, 5.12).
    ///
    /// The gains are the shipped ones: the thesis prints none, and its claims (the 2 % perfect
    /// circle, the 2 s height steps, the 10 % realistic circle) hold with quad-control's
    /// defaults, integrators included: the height integrator of `LocalConfig::ardrone` (within
    /// 5 cm) and the position loop of `GlobalConfig::ardrone` (1.75 rad/s, damping 0.8,
    /// `ki = 0.05 wn^3` within 0.1 m). Thesis 4.1 finds an integral "usually not necessary,
    /// or much less compared to the other terms": with the integrators held inside their bands
    /// no `ki = 0` is needed to reproduce the experiments (a full-time position integral
    /// would be: it flies the circle wide by `ki kd / kp^2`, see `GlobalConfig::ardrone`).
    pub fn experiments() -> Self {
        let mut m = Self::family_defaults();
        m.flight.climb_rate_m_s = 5.0;
        m.flight.descent_rate_m_s = 5.0;
        m.flight.max_tilt_setpoint_rad = 20_f32.to_radians();
        m
    }

    /// Ideal sensors (perfect mode): no bias, no noise, unit scale, no quantisation, same
    /// rates.
    fn ideal_sensors(&mut self) {
        let axis = GyroAxis {
            constant_bias_rad_s: 0.0,
            bias_drift_rad_s2: 0.0,
            angle_random_walk_rad_sqrt_s: 0.0,
            bias_walk: BiasWalk::None,
        };
        self.gyro.axes = [axis; 3];
        self.accelerometer.bias_g = [0.0; 3];
        self.accelerometer.noise_std_g = [0.0; 3];
        self.accelerometer.range_g = None;
        self.accelerometer.lsb_g = None;
        self.altimeter.threshold_m = 0.0;
        self.altimeter.scale = 1.0;
        self.altimeter.offset_m = 0.0;
        self.altimeter.noise_std_m = 0.0;
        self.altimeter.floor_noise_std_m = 0.0;
        let ideal = |_: KinectAxis| KinectAxis {
            scale: 1.0,
            offset_m: 0.0,
            noise_std_m: 0.0,
            min_m: -1.0e3,
            max_m: 1.0e3,
        };
        self.kinect.x = ideal(self.kinect.x);
        self.kinect.y = ideal(self.kinect.y);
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

/// The controller in the loop.
#[derive(Debug, Clone)]
#[allow(
    clippy::large_enum_variant,
    reason = "one controller per simulator, stored inline to keep the step free of indirection"
)]
enum Controller {
    /// Perfect mode: the local and global loops on the true state.
    Perfect {
        local: LocalController,
        global: GlobalController,
        tilt_ref: [f32; 2],
        global_schedule: Schedule,
        last_global_s: Option<f64>,
    },
    /// Realistic mode: the FlightController on the sensor samples.
    Realistic(FlightController),
}

/// The FlightConfig of a realistic run: `models.flight` with the scenario's filters, tuned as
/// the bank's.
fn flight_config(models: &Models, scenario: &Scenario) -> FlightConfig {
    let b = &models.bank;
    let mut f = models.flight;
    f.nominal_dt_s = (1.0 / scenario.config.controller_rate_hz) as f32;
    f.height_period_s = (1.0 / scenario.config.sonar_rate_hz) as f32;
    f.attitude_estimator = match scenario.local_filter {
        LocalFilter::HighPass => AttitudeEstimator::HighPass {
            time_constant_s: b.high_pass_tau_s,
        },
        // The FlightController has no plain integral: a high-pass with a time constant of
        // 10^4 s is one to within 1e-4 relative over the longest run.
        LocalFilter::DirectIntegration => AttitudeEstimator::HighPass {
            time_constant_s: 1.0e4,
        },
        LocalFilter::Complementary => AttitudeEstimator::Complementary {
            time_constant_s: b.complementary_tau_s,
        },
        LocalFilter::Kalman => AttitudeEstimator::Kalman(b.kalman),
    };
    f.position_filter = match scenario.global_filter {
        GlobalFilter::LowPass => PositionFilterKind::LowPass {
            position_time_constant_s: b.low_pass_position_tau_s,
            velocity_time_constant_s: b.low_pass_velocity_tau_s,
        },
        GlobalFilter::Complementary => PositionFilterKind::Complementary(b.position_complementary),
        // Fixes reach the FlightController calibrated (this edge inverts the camera model),
        // so its Kalman filter's camera is the identity.
        GlobalFilter::Kalman => PositionFilterKind::Kalman(quad_estimators::PositionKalmanConfig {
            camera: CameraAxis::IDENTITY,
            ..b.position_kalman
        }),
    };
    f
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
    dt_s: f64,
    tick: u64,
    ticks: u64,
    preroll_ticks: u64,
    gyro: Gyro,
    accel: Accelerometer,
    altimeter: Altimeter,
    kinect: Kinect,
    altimeter_cfg: AltimeterConfig,
    camera_axes: [CameraAxis; 2],
    imu_schedule: Schedule,
    controller_schedule: Schedule,
    record_schedule: Schedule,
    camera_queue: std::collections::VecDeque<(f64, [f32; 2])>,
    sensors: SensorState,
    bank: FilterBank,
    last_imu_s: Option<f64>,
    last_controller_s: Option<f64>,
    controller: Controller,
    setpoint: Setpoint,
    estimate: LocalEstimate,
    est_position: [f64; 2],
    est_velocity: [f64; 2],
    start_xy: [f64; 2],
    samples: Vec<Sample>,
    outcome: Option<Divergence>,
    at_rest: bool,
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
        let model = Model::new(vehicle).map_err(setup("quad-dynamics model"))?;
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
            Mode::Perfect | Mode::Observe => Controller::Perfect {
                local: LocalController::new(models.flight.local)
                    .map_err(setup("quad-control local"))?,
                global: GlobalController::new(models.flight.global)
                    .map_err(setup("quad-control global"))?,
                tilt_ref: [0.0; 2],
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
            dt_s,
            tick: 0,
            ticks,
            preroll_ticks,
            gyro,
            accel,
            altimeter,
            kinect,
            altimeter_cfg: models.altimeter,
            camera_axes,
            imu_schedule: Schedule::new(c.imu_rate_hz),
            controller_schedule: Schedule::new(c.controller_rate_hz),
            record_schedule: Schedule::new(c.record_rate_hz),
            camera_queue: std::collections::VecDeque::with_capacity(8),
            sensors: SensorState::default(),
            bank,
            last_imu_s: None,
            last_controller_s: None,
            controller,
            setpoint: scenario.reference.setpoint(0.0),
            estimate: LocalEstimate::default(),
            est_position: [x, y],
            est_velocity: [0.0; 2],
            start_xy: [x, y],
            samples: Vec::with_capacity(record_capacity),
            outcome: None,
            at_rest,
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
            match self.model.step(&self.state, &self.input, self.dt_s) {
                Ok(next) => self.state = next,
                Err(e) => {
                    self.diverge("state", DivergenceReason::NonFinite, e.to_string());
                    return;
                }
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

    /// Specific force in the body frame, m/s^2: `R^T (a - g)` with `g = (0, 0, -g)`; on the
    /// floor the floor's reaction makes it `R^T (0, 0, g)`.
    fn specific_force(&self) -> [f32; 3] {
        let g = self.model.params().gravity_m_s2;
        let a = if self.on_the_floor() {
            Vector3::zeros()
        } else {
            let d = self.model.derivative(&self.state, &self.input);
            d.acceleration_earth_m_s2(&self.state)
        };
        let f = self.state.attitude.inverse() * (a + Vector3::new(0.0, 0.0, g));
        [f.x as f32, f.y as f32, f.z as f32]
    }

    fn sample_sensors(&mut self, tau: f64) -> Result<(), (&'static str, String)> {
        let mut imu_new = false;
        if self.imu_schedule.due(tau) {
            let w = &self.state.angular_velocity_body_rad_s;
            let rate = [w.x as f32, w.y as f32, w.z as f32];
            if let Reading::Value(g) = self
                .gyro
                .sample(tau, rate)
                .map_err(|e| ("gyro", e.to_string()))?
            {
                self.sensors.gyro = g;
                imu_new = true;
            }
            let f = self.specific_force();
            if let Reading::Value(a) = self
                .accel
                .sample(tau, f)
                .map_err(|e| ("accelerometer", e.to_string()))?
            {
                self.sensors.accel_g = a.specific_force_g;
                self.sensors.accel_m_s2 = a.specific_force_m_s2();
            }
        }
        let h = self.state.position_m.z.max(0.0) as f32;
        match self
            .altimeter
            .sample(tau, h)
            .map_err(|e| ("altimeter", e.to_string()))?
        {
            Reading::Value(r) => {
                let c = &self.altimeter_cfg;
                self.sensors.sonar_m = Some((r.height_m - c.offset_m) / c.scale);
                self.sensors.sonar_new = true;
            }
            Reading::OutOfRange => self.sensors.sonar_m = None,
            Reading::NotDue => {}
        }
        let p = &self.state.position_m;
        if let Reading::Value(k) = self
            .kinect
            .sample(tau, [p.x as f32, p.y as f32])
            .map_err(|e| ("camera", e.to_string()))?
        {
            self.camera_queue
                .push_back((tau + self.scenario.config.camera_latency_s, k));
        }
        while let Some(&(t_deliver, raw)) = self.camera_queue.front() {
            if t_deliver > tau + 1e-9 {
                break;
            }
            self.camera_queue.pop_front();
            let fix = [
                self.camera_axes[0].true_position(raw[0]),
                self.camera_axes[1].true_position(raw[1]),
            ];
            self.sensors.camera_m = Some(fix);
            self.sensors.pending_fix = Some(fix);
            self.sensors.camera_fixes += 1;
            self.bank
                .camera_fix(tau, raw)
                .map_err(|e| ("global filter bank", e.to_string()))?;
        }
        if imu_new {
            let dt = self
                .last_imu_s
                .map_or(1.0 / self.scenario.config.imu_rate_hz, |t0| tau - t0)
                as f32;
            self.last_imu_s = Some(tau);
            if dt > 0.0 {
                self.bank
                    .imu(
                        self.sensors.gyro,
                        self.sensors.accel_m_s2,
                        dt,
                        self.estimate.yaw_rad,
                        [self.estimate.roll_rad, self.estimate.pitch_rad],
                    )
                    .map_err(|e| ("local filter bank", e.to_string()))?;
            }
        }
        Ok(())
    }

    /// The set point at scenario time `t`; during the pre-roll, the start of the scenario held
    /// level.
    fn setpoint_at(&self, t: f64) -> Setpoint {
        let mut sp = self.scenario.reference.setpoint(t.max(0.0));
        if t < 0.0 {
            sp.roll_rad = 0.0;
            sp.pitch_rad = 0.0;
            if let Some(p) = &mut sp.position_m {
                *p = self.start_xy;
            }
            if let Some(v) = &mut sp.velocity_m_s {
                *v = [0.0; 2];
            }
        }
        sp
    }

    fn control(&mut self, tau: f64, t: f64) -> Result<(), (&'static str, String)> {
        let dt = self
            .last_controller_s
            .map_or(1.0 / self.scenario.config.controller_rate_hz, |t0| tau - t0)
            as f32;
        self.last_controller_s = Some(tau);
        self.setpoint = self.setpoint_at(t);
        if self.at_rest {
            // Motors off on the floor: only the sensors and the filter bank run.
            return Ok(());
        }
        let sp = self.setpoint;
        match &mut self.controller {
            Controller::Perfect {
                local,
                global,
                tilt_ref,
                global_schedule,
                last_global_s,
            } => {
                let e = self.state.euler();
                let w = &self.state.angular_velocity_body_rad_s;
                let v = self.state.velocity_earth_m_s();
                let p = self.state.position_m;
                self.estimate = LocalEstimate {
                    roll_rad: e.roll as f32,
                    pitch_rad: e.pitch as f32,
                    yaw_rad: e.yaw as f32,
                    body_rate_rad_s: [w.x as f32, w.y as f32, w.z as f32],
                    height_m: p.z as f32,
                    vertical_speed_m_s: v.z as f32,
                };
                self.est_position = [p.x, p.y];
                self.est_velocity = [v.x, v.y];
                let mut local_sp = LocalSetpoint {
                    height_m: sp.height_m as f32,
                    roll_rad: sp.roll_rad as f32,
                    pitch_rad: sp.pitch_rad as f32,
                    yaw_rad: sp.yaw_rad as f32,
                };
                if let Some([xr, yr]) = sp.position_m {
                    if global_schedule.due(tau) {
                        let gdt = last_global_s
                            .map_or(1.0 / self.scenario.config.camera_rate_hz, |t0| tau - t0);
                        *last_global_s = Some(tau);
                        let est = PositionEstimate {
                            x_m: p.x as f32,
                            y_m: p.y as f32,
                            vx_m_s: v.x as f32,
                            vy_m_s: v.y as f32,
                        };
                        let r = global
                            .update(xr as f32, yr as f32, &est, e.yaw as f32, gdt as f32)
                            .map_err(|e| ("global controller", e.to_string()))?;
                        *tilt_ref = [r.roll_rad, r.pitch_rad];
                    }
                    local_sp.roll_rad = tilt_ref[0];
                    local_sp.pitch_rad = tilt_ref[1];
                }
                let out = local
                    .update(&local_sp, &self.estimate, dt)
                    .map_err(|e| ("local controller", e.to_string()))?;
                self.setpoint.roll_rad = f64::from(local_sp.roll_rad);
                self.setpoint.pitch_rad = f64::from(local_sp.pitch_rad);
                self.input = Input::MotorSpeedRadS(out.motors.map(f64::from));
            }
            Controller::Realistic(fc) => {
                let s = &mut self.sensors;
                let sample = ImuSample {
                    gyro_rad_s: s.gyro,
                    accel_g: s.accel_g,
                    height_m: s.sonar_m.unwrap_or(0.0),
                    new_height: s.sonar_new && s.sonar_m.is_some(),
                    dt_s: dt,
                };
                s.sonar_new = false;
                let fix = s
                    .pending_fix
                    .take()
                    .map(|[x, y]| PositionFix { x_m: x, y_m: y });
                let setpoints = SetPoints {
                    height_m: sp.height_m as f32,
                    roll_rad: sp.roll_rad as f32,
                    pitch_rad: sp.pitch_rad as f32,
                    yaw_rad: sp.yaw_rad as f32,
                    position_m: sp.position_m.map(|p| p.map(|v| v as f32)),
                };
                let out = fc
                    .step(&sample, &setpoints, fix.as_ref())
                    .map_err(|r| ("FlightController", r.to_string()))?;
                let e = out.estimate;
                self.estimate = LocalEstimate {
                    roll_rad: e.roll_rad,
                    pitch_rad: e.pitch_rad,
                    yaw_rad: e.yaw_rad,
                    body_rate_rad_s: e.body_rate_rad_s,
                    height_m: e.height_m,
                    vertical_speed_m_s: e.vertical_speed_m_s,
                };
                self.est_position = [f64::from(e.position.x_m), f64::from(e.position.y_m)];
                self.est_velocity = [f64::from(e.position.vx_m_s), f64::from(e.position.vy_m_s)];
                if sp.position_m.is_some() {
                    // The roll and pitch the local loop flew: the global loop's tilt
                    // references (zero before its first fix, in the take-off, with a stale
                    // fix), as the step reports them. (Without a position set point the
                    // scenario's own set points are recorded, as in the perfect mode.)
                    self.setpoint.roll_rad = f64::from(out.reference.roll_rad);
                    self.setpoint.pitch_rad = f64::from(out.reference.pitch_rad);
                }
                self.input = Input::MotorSpeedRadS(out.motor_speed_rad_s.map(f64::from));
            }
        }
        Ok(())
    }

    fn sample(&self, t: f64) -> Sample {
        let env = self.envelope();
        let sp = &self.setpoint;
        let nan2 = [f64::NAN; 2];
        let pos_ref = sp.position_m.unwrap_or(nan2);
        let global = sp.position_m.is_some();
        let rotor = match self.input {
            Input::MotorSpeedRadS(w) if self.model.params().motor_time_constant_s.is_none() => w,
            _ => self.state.motor_speed_rad_s,
        };
        let e = &self.estimate;
        Sample {
            t_s: t,
            position_m: env.position_m,
            velocity_m_s: env.velocity_m_s,
            euler_rad: env.euler_rad,
            body_rate_rad_s: env.body_rate_rad_s,
            ref_position_m: [pos_ref[0], pos_ref[1], sp.height_m],
            ref_euler_rad: [sp.roll_rad, sp.pitch_rad, sp.yaw_rad],
            est_position_m: if global {
                [
                    self.est_position[0],
                    self.est_position[1],
                    f64::from(e.height_m),
                ]
            } else {
                [f64::NAN, f64::NAN, f64::from(e.height_m)]
            },
            est_velocity_m_s: [
                self.est_velocity[0],
                self.est_velocity[1],
                f64::from(e.vertical_speed_m_s),
            ],
            est_euler_rad: [
                f64::from(e.roll_rad),
                f64::from(e.pitch_rad),
                f64::from(e.yaw_rad),
            ],
            bank_roll_rad: self.bank.angles(0),
            bank_pitch_rad: self.bank.angles(1),
            bank_x_m: self.bank.positions(0),
            bank_y_m: self.bank.positions(1),
            gyro_rad_s: self.sensors.gyro.map(f64::from),
            accel_m_s2: self.sensors.accel_m_s2.map(f64::from),
            sonar_m: self.sensors.sonar_m.map_or(f64::NAN, f64::from),
            camera_m: self.sensors.camera_m.map_or(nan2, |c| c.map(f64::from)),
            camera_fixes: self.sensors.camera_fixes,
            rotor_rad_s: rotor,
        }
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
