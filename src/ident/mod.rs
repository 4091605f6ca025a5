//! Identification of the rotor and air-resistance parameters from a flight log (thesis chapter
//! 7's first item of future work: "the air resistance force and torque").
//!
//! The model identified (body frame x forward, y left, z up; `omega_i` the motor shaft speeds,
//! rad/s; `v_b` the body-frame air-relative velocity, m/s):
//!
//! ```text
//! thrust        T   = k_T sum_i omega_i^2                              (2.16)
//! motor lag     d omega_i/dt = (omega_cmd,i - omega_i) / tau
//! rotor drag    F_x = -mu_x (sum_i omega_i) v_bx,  F_y = -mu_y (sum_i omega_i) v_by
//! flapping      M   = -k_m (sum_i omega_i) (e_z x v_b) = k_m S (v_by, -v_bx, 0)
//! ```
//!
//! From what a flight log has ([`IdentSample`]: accelerometer, gyro, an attitude, the motor
//! commands, all in SI), in three stages:
//!
//! 1. **`tau` and `k_T`** from the accelerometer's z axis, which reads `T / m` (rotor drag is
//!    horizontal): the commands, held between samples, run through the exact discrete
//!    first-order lag `omega_{k+1} = c_k + (omega_k - c_k) exp(-h_k / tau)`; for each `tau`,
//!    `a_z = (k_T / m) sum omega_i^2 + b_z` is linear in `k_T` and the accelerometer bias `b_z`
//!    (least squares), and a 1-D search (log grid, then golden section) minimises the residual
//!    over `tau`. Standard errors from the Gauss-Newton covariance `s^2 (J^T J)^-1`, with the
//!    `tau` column of `J` by central differences.
//! 2. **`mu_x`, `mu_y`** from the accelerometer's x and y axes, `f_x = -(mu_x / m) S v_bx`
//!    with `S = sum omega_i` from stage 1. The velocity is not in a driver log, so it comes
//!    from the kinematics, which are exact in the earth frame: `v_e(t) = v_e(t_w) + V(t)`,
//!    `V(t) = integral of (R f + g_e)` from the window start `t_w`, with `R` the attitude at
//!    the window start (the log's, an estimate is fine) propagated by the gyro. Per window
//!    the unknown start velocity enters linearly once multiplied by `mu / m`, and so does a
//!    velocity ramp that absorbs an error of the anchoring attitude or an accelerometer bias,
//!    plus an accelerometer offset: per window 7 nuisance columns, one shared coefficient.
//!    Frisch-Waugh-Lovell: each window's nuisance columns are projected out (QR), the
//!    coefficient is the least-squares slope of what remains, and its standard error is the
//!    one of the full regression (`s^2 / z~^T z~`, `s^2` over all windows' degrees of freedom).
//! 3. **`k_m`** from the gyro, through Euler's equation integrated over each window (so the
//!    gyro is never differentiated): for pitch
//!    `I_yy (q(t) - q(t_w)) - integral[(I_zz - I_xx) p r + tau_y(omega)] = -k_m integral S v_bx`,
//!    with the rotor torque `tau_y` from the allocation matrix (2.18) and `k_T` of stage 1
//!    integrated exactly over the lagged speeds, and `S v_bx = -(m / mu_x) f_x` from stage 2;
//!    roll likewise; one `k_m` for both axes, an offset and a ramp (gyro bias) per window and
//!    axis. Its standard error adds, in quadrature, the share of `mu`'s relative error (the
//!    regressor is divided by `mu`).
//!
//! Assumptions a log must meet (and the simulator's logs meet): one sample per control step,
//! the command logged at a sample is the one held until the next, and the accelerometer sample
//! at `t_k` is taken before that command acts; steady air (`v_b` is the air-relative velocity;
//! a constant wind is a constant offset from the ground velocity, which each window's start
//! velocity absorbs, but gusts and turbulence are not); little yaw rate within a window (the
//! anchoring attitude's error is absorbed as a ramp only while the body does not turn under
//! it).

mod compare;
mod excitation;
mod log;
mod motor;
mod regression;
mod rotor_drag;

use core::fmt;

use quad_dynamics::ArDrone;

pub use compare::{COMPARED_FILTERS, EstimatorComparison, compare_estimators};
pub use excitation::{
    EXCITATION_HEIGHT_STEP_M, EXCITATION_MAX_EXCURSION_M, EXCITATION_TILT_RAD, excitation_scenario,
};
pub use log::{SIM_IDENT_COLUMNS, read_ident_csv, read_ident_csv_file};

/// One logged sample, SI units, body frame x forward, y left, z up.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IdentSample {
    /// Time, s (strictly increasing).
    pub time_s: f64,
    /// Accelerometer: specific force in the body frame, m/s^2 (level hover reads `(0, 0, g)`).
    pub accel_m_s2: [f64; 3],
    /// Gyro: body rates p, q, r, rad/s.
    pub gyro_rad_s: [f64; 3],
    /// ZYX Euler angles `[roll, pitch, yaw]`, rad: the truth or an estimate (it only anchors
    /// each window; the gyro carries the attitude within it).
    pub attitude_rad: [f64; 3],
    /// Commanded motor shaft speeds, rad/s, motors 0..3 = front-left, front-right, rear-right,
    /// rear-left (a driver log's motor fractions through the motor map).
    pub motor_command_rad_s: [f64; 4],
}

/// A parameter with its standard error (same unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterEstimate {
    /// The estimate.
    pub value: f64,
    /// Its standard error.
    pub std_error: f64,
}

impl ParameterEstimate {
    /// `std_error / |value|` (infinite for a zero value).
    pub fn relative_std_error(&self) -> f64 {
        self.std_error / self.value.abs()
    }
}

impl fmt::Display for ParameterEstimate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.5e} +/- {:.2e}", self.value, self.std_error)
    }
}

/// What is known, and how the identification runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentConfig {
    /// The vehicle's known parameters: mass, inertia, arm length, gravity, yaw-drag
    /// coefficient (the thrust coefficient and motor lag in it are not used: they are
    /// identified).
    pub vehicle: ArDrone,
    /// Length of a kinematic window (stages 2 and 3), s. Shorter windows absorb more attitude
    /// and bias error, longer ones keep more of the velocity signal.
    pub window_s: f64,
    /// Time skipped at the start of the log, s (the motor lag starts at the first command).
    pub skip_s: f64,
    /// Range searched for the motor time constant, s (`lo > 0`, `lo < hi`).
    pub tau_range_s: (f64, f64),
}

impl Default for IdentConfig {
    /// The thesis' AR.Drone, 10 s windows, 0.5 s skipped, `tau` searched in 0.1 ms .. 1 s.
    fn default() -> Self {
        Self {
            vehicle: ArDrone::thesis(),
            window_s: 10.0,
            skip_s: 0.5,
            tau_range_s: (1.0e-4, 1.0),
        }
    }
}

/// The identified parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Identified {
    /// Thrust coefficient `k_T` referred to the motor shaft, N s^2/rad^2.
    pub thrust_coefficient_n_s2: ParameterEstimate,
    /// Motor time constant `tau`, s.
    pub motor_time_constant_s: ParameterEstimate,
    /// Rotor drag coefficient `mu_x`, N per (rad/s of summed motor speed) per (m/s), i.e.
    /// N s^2 / (rad m).
    pub rotor_drag_x_n_s2_per_m_rad: ParameterEstimate,
    /// Rotor drag coefficient `mu_y`, N s^2 / (rad m).
    pub rotor_drag_y_n_s2_per_m_rad: ParameterEstimate,
    /// Flapping moment coefficient `k_m`, N m per (rad/s) per (m/s), i.e. N s^2 / rad.
    pub flapping_moment_n_m_s2_per_m_rad: ParameterEstimate,
    /// The accelerometer's z offset fitted beside `k_T`, m/s^2.
    pub accel_z_bias_m_s2: f64,
    /// Residual standard deviation of stage 1 (accelerometer z), m/s^2.
    pub thrust_residual_m_s2: f64,
    /// Residual standard deviation of stage 2 (accelerometer x and y), m/s^2.
    pub drag_residual_m_s2: f64,
    /// Samples used (after the skip).
    pub samples: usize,
    /// Kinematic windows used.
    pub windows: usize,
}

/// Why the identification could not run.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum IdentError {
    /// The configuration is invalid (the field is named).
    Config(&'static str),
    /// Too few samples for the fits.
    TooFewSamples {
        /// Needed.
        needed: usize,
        /// Given (after the skip).
        got: usize,
    },
    /// A value is NaN or infinite.
    NonFinite {
        /// Index of the sample.
        sample: usize,
    },
    /// Time does not increase strictly.
    NonMonotonicTime {
        /// Index of the sample.
        sample: usize,
    },
    /// The log does not excite a parameter: its regressor is (numerically) zero once the
    /// nuisance terms are removed (hover without any tilt, for example).
    NotExcited(&'static str),
}

impl fmt::Display for IdentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(field) => write!(f, "invalid identification setting `{field}`"),
            Self::TooFewSamples { needed, got } => {
                write!(
                    f,
                    "identification needs at least {needed} samples, got {got}"
                )
            }
            Self::NonFinite { sample } => write!(f, "sample {sample}: a value is not finite"),
            Self::NonMonotonicTime { sample } => {
                write!(f, "sample {sample}: time does not increase strictly")
            }
            Self::NotExcited(what) => write!(
                f,
                "the log does not excite {what}: fly steps, a chirp or PRBS on the axes it needs"
            ),
        }
    }
}

impl core::error::Error for IdentError {}

/// Samples needed after the skip (a window of stage 2 has 7 nuisance columns).
const MIN_SAMPLES: usize = 50;

/// Identifies `k_T`, `tau`, `mu_x`, `mu_y` and `k_m` with standard errors from a log (method in
/// the module doc).
///
/// # Errors
/// [`IdentError`]: a bad setting, too few samples, a non-finite value, time not increasing, or
/// a parameter the log does not excite.
///
/// # Example
/// ```no_run
/// use quad_sim::ident::{IdentConfig, identify, samples_from_navlog};
/// use quad_sim::replay::read_navlog_file;
/// let log = read_navlog_file("flight_navlog.csv")?;
/// let fit = identify(&samples_from_navlog(&log), &IdentConfig::default())?;
/// println!("k_T = {} N s^2/rad^2", fit.thrust_coefficient_n_s2);
/// # Ok::<(), Box<dyn core::error::Error>>(())
/// ```
pub fn identify(samples: &[IdentSample], config: &IdentConfig) -> Result<Identified, IdentError> {
    validate(samples, config)?;
    let start = samples.partition_point(|s| s.time_s < samples[0].time_s + config.skip_s);
    let used = samples.len() - start;
    if used < MIN_SAMPLES {
        return Err(IdentError::TooFewSamples {
            needed: MIN_SAMPLES,
            got: used,
        });
    }
    let m = config.vehicle.mass_kg;
    let motor = motor::fit_motor(samples, start, m, config.tau_range_s)?;
    let speeds = motor::lagged_speeds(samples, motor.tau_s);
    let drag = rotor_drag::fit_rotor_drag(samples, start, &speeds, config)?;
    let km = rotor_drag::fit_flapping(samples, start, &speeds, &motor, &drag, config)?;
    Ok(Identified {
        thrust_coefficient_n_s2: motor.thrust_coefficient,
        motor_time_constant_s: motor.time_constant,
        rotor_drag_x_n_s2_per_m_rad: drag.mu[0],
        rotor_drag_y_n_s2_per_m_rad: drag.mu[1],
        flapping_moment_n_m_s2_per_m_rad: km,
        accel_z_bias_m_s2: motor.accel_z_bias_m_s2,
        thrust_residual_m_s2: motor.residual_m_s2,
        drag_residual_m_s2: drag.residual_m_s2,
        samples: used,
        windows: drag.windows,
    })
}

fn validate(samples: &[IdentSample], c: &IdentConfig) -> Result<(), IdentError> {
    c.vehicle
        .validate()
        .map_err(|_| IdentError::Config("vehicle"))?;
    if !(c.window_s.is_finite() && c.window_s > 0.0) {
        return Err(IdentError::Config("window_s"));
    }
    if !(c.skip_s.is_finite() && c.skip_s >= 0.0) {
        return Err(IdentError::Config("skip_s"));
    }
    let (lo, hi) = c.tau_range_s;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
        return Err(IdentError::Config("tau_range_s"));
    }
    if samples.len() < MIN_SAMPLES {
        return Err(IdentError::TooFewSamples {
            needed: MIN_SAMPLES,
            got: samples.len(),
        });
    }
    for (i, s) in samples.iter().enumerate() {
        let finite = s.time_s.is_finite()
            && s.accel_m_s2.iter().all(|v| v.is_finite())
            && s.gyro_rad_s.iter().all(|v| v.is_finite())
            && s.attitude_rad.iter().all(|v| v.is_finite())
            && s.motor_command_rad_s.iter().all(|v| v.is_finite());
        if !finite {
            return Err(IdentError::NonFinite { sample: i });
        }
        if i > 0 && s.time_s <= samples[i - 1].time_s {
            return Err(IdentError::NonMonotonicTime { sample: i });
        }
    }
    Ok(())
}

/// The samples of a driver navlog: its accelerometer and gyro, the driver's attitude estimate,
/// and the mixed motor fractions through the thesis' motor map (`command = fraction * 511`,
/// clamped to the identified 56..511).
pub fn samples_from_navlog(log: &crate::replay::Navlog) -> Vec<IdentSample> {
    let map = quad_dynamics::MotorMap::<f64>::thesis();
    log.samples
        .iter()
        .map(|s| IdentSample {
            time_s: s.time_s,
            accel_m_s2: s.accel_m_s2,
            gyro_rad_s: s.gyro_rad_s,
            attitude_rad: s.estimate_rad,
            motor_command_rad_s: s.motor_commands().map(|m| {
                map.saturating_motor_speed_rad_s_from_command(m * 511.0)
                    .map_or(f64::NAN, |(w, _)| w)
            }),
        })
        .collect()
}

/// The samples of a simulated run: its gyro and accelerometer readings, the controller's
/// attitude estimate (what a driver log would hold) and the commanded motor speeds.
pub fn samples_from_run(run: &crate::sim::Run) -> Vec<IdentSample> {
    run.samples
        .iter()
        .map(|s| IdentSample {
            time_s: s.t_s,
            accel_m_s2: s.accel_m_s2,
            gyro_rad_s: s.gyro_rad_s,
            attitude_rad: s.est_euler_rad,
            motor_command_rad_s: s.motor_command_rad_s,
        })
        .collect()
}
