//! Simulator configuration: loop rates, mode, seed, camera latency, drag and wind, divergence
//! limits.

use core::fmt;

use serde::{Deserialize, Serialize};

use super::air::{Drag, WindConfig};

/// Perfect or realistic closed loop (thesis sections 5.1 and 5.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The thesis' Simulink stage: the controllers see the true state, no sensor noise, no
    /// filters in the loop (the estimator bank still runs on ideal sensors for comparison).
    Perfect,
    /// The thesis' C++ stage: gyro, accelerometer, sonar and camera error models, and the
    /// filters of chapter 4 in the loop (quad-control's FlightController).
    Realistic,
    /// The perfect loop (true state fed back), with the realistic sensor models feeding only
    /// the filter bank: every filter is compared on one and the same flight, which the
    /// filters do not disturb (used for figure 5.10).
    Observe,
}

/// The position controller of a run (issue 18).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositionControl {
    /// The thesis' cascade: the global PIDs hold the reference's current position, without
    /// its velocity or acceleration (the default; every thesis experiment).
    #[default]
    Cascaded,
    /// The same cascade with the reference's velocity and acceleration fed forward
    /// (quad-control's `GlobalController::track`).
    FeedForward,
    /// Thrust and body torques from the reference and the full state: quad-control's
    /// `GeometricController` (SE(3)), through the physical allocation.
    Geometric,
}

/// Why a configuration or scenario value was refused. Every variant names the field with its
/// path in the scenario (for example `config.plant_rate_hz`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A value that is not finite or lies outside its physical range.
    NonPhysical {
        /// Path of the field, e.g. `reference.circle.radius_m`.
        field: String,
        /// The value found.
        value: f64,
        /// The range it must lie in, in words.
        expected: &'static str,
    },
    /// A required value is missing (for example an empty list of set points).
    Missing {
        /// Path of the field.
        field: String,
    },
    /// The scenario file could not be parsed (serde's message names the missing or unknown
    /// field and its line and column).
    Parse {
        /// The parser's message.
        message: String,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonPhysical {
                field,
                value,
                expected,
            } => write!(
                f,
                "`{field}` = {value} is not physical: expected {expected}"
            ),
            Self::Missing { field } => write!(f, "`{field}` is missing"),
            Self::Parse { message } => write!(f, "scenario file: {message}"),
        }
    }
}

impl core::error::Error for ConfigError {}

/// Check `lo <= value <= hi` (and finite); the error names `field`.
pub(crate) fn check_range(
    field: &str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), ConfigError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ConfigError::NonPhysical {
            field: field.to_owned(),
            value,
            expected,
        })
    }
}

/// Limits beyond which a run is declared diverged and stopped (see [`crate::sim::Divergence`]).
///
/// They are generous on purpose: a tracking flight of the thesis stays within 20 degrees of
/// tilt and 2 m/s; values past these limits mean the loop has lost control, not that it is
/// flying badly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DivergenceLimits {
    /// Largest |roll| or |pitch| in rad (default 80 degrees).
    pub max_tilt_rad: f64,
    /// Largest |p|, |q| or |r| in rad/s (default 20 rad/s).
    pub max_body_rate_rad_s: f64,
    /// Largest speed in m/s (default 20 m/s).
    pub max_speed_m_s: f64,
    /// Largest distance from the start point, horizontal, in m (default 50 m).
    pub max_excursion_m: f64,
    /// Lowest height in m; below it the drone has hit the floor (default 0 m).
    pub min_height_m: f64,
    /// Highest height in m (default 20 m).
    pub max_height_m: f64,
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        Self {
            max_tilt_rad: 80_f64.to_radians(),
            max_body_rate_rad_s: 20.0,
            max_speed_m_s: 20.0,
            max_excursion_m: 50.0,
            min_height_m: 0.0,
            max_height_m: 20.0,
        }
    }
}

/// Linear body drag, the air resistance the thesis' model leaves out (sections 5.3.1, 5.4).
///
/// Force in the body frame `f_drag = -[kx u, ky v, kz w]` (N), with `(u, v, w)` the body-frame
/// velocity in m/s; coefficients in N s/m, each in `[0, 10]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyDrag {
    /// Drag along body x, N s/m.
    pub kx_n_s_m: f64,
    /// Drag along body y, N s/m.
    pub ky_n_s_m: f64,
    /// Drag along body z, N s/m.
    pub kz_n_s_m: f64,
}

impl BodyDrag {
    /// A moderate drag for a 0.43 kg drone with its hull: 0.2 N s/m on x and y, so that a
    /// 15 degree tilt settles at about `m g tan(15 deg) / 0.2 = 5.7 m/s`; 0.3 N s/m on z.
    pub const fn ardrone_estimate() -> Self {
        Self {
            kx_n_s_m: 0.2,
            ky_n_s_m: 0.2,
            kz_n_s_m: 0.3,
        }
    }
}

/// How the loop runs: mode, seed and the rates of figure 5.8.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Perfect or realistic loop.
    pub mode: Mode,
    /// Seed of every random number in the run (sensor noise, gyro bias walk, camera noise).
    pub seed: u64,
    /// Plant integration rate in Hz (RK4, f64); at least 1000 Hz.
    pub plant_rate_hz: f64,
    /// Gyro and accelerometer sampling rate in Hz (navboard: 200 Hz).
    pub imu_rate_hz: f64,
    /// Ultrasonic altimeter rate in Hz (25 Hz).
    pub sonar_rate_hz: f64,
    /// Camera (Kinect) rate in Hz (30 Hz); the global loop runs at this rate.
    pub camera_rate_hz: f64,
    /// Camera latency in s: a fix taken at `t` reaches the global loop at `t + latency`.
    pub camera_latency_s: f64,
    /// FlightController rate in Hz (navboard: 200 Hz).
    pub controller_rate_hz: f64,
    /// Air resistance of the plant (rotor drag, flapping moment, body drag): [`Drag::Auto`]
    /// (the default) flies realistic and observe modes with drag and perfect mode without;
    /// [`Drag::Off`] is the thesis' drag-free model in every mode (`"drag": "off"`).
    pub drag: Drag,
    /// The wind (default: still air).
    pub wind: WindConfig,
    /// Extra linear body drag on top of [`SimConfig::drag`]; `None` (the default): none.
    pub body_drag: Option<BodyDrag>,
    /// Rate at which samples are recorded for CSV and plots, in Hz; 0 records nothing (Monte
    /// Carlo runs keep only metrics).
    pub record_rate_hz: f64,
    /// Run the filter bank (every chapter 4 filter side by side, the samples' `bank_*`
    /// columns; it never feeds back). Default true; it runs only while samples are recorded,
    /// and its columns are NaN when it is off.
    pub filter_bank: bool,
    /// The position controller ([`PositionControl::Cascaded`] by default). The feed-forward
    /// cascade flies in every mode (in realistic and observe mode through
    /// `FlightController::track`); the geometric controller in perfect mode only, since the
    /// FlightController does not offer it yet.
    pub position_control: PositionControl,
    /// Divergence limits.
    pub limits: DivergenceLimits,
    /// Faults injected in the realistic loop ([`super::Fault`]); none by default.
    pub faults: Vec<super::Fault>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            mode: Mode::Realistic,
            seed: 1,
            plant_rate_hz: 1000.0,
            imu_rate_hz: 200.0,
            sonar_rate_hz: 25.0,
            camera_rate_hz: 30.0,
            camera_latency_s: 0.0,
            controller_rate_hz: 200.0,
            drag: Drag::Auto,
            wind: WindConfig::default(),
            body_drag: None,
            record_rate_hz: 100.0,
            filter_bank: true,
            position_control: PositionControl::Cascaded,
            limits: DivergenceLimits::default(),
            faults: Vec::new(),
        }
    }
}

impl SimConfig {
    /// The perfect loop of section 5.1 with the default rates.
    pub fn perfect() -> Self {
        Self {
            mode: Mode::Perfect,
            ..Self::default()
        }
    }

    /// The realistic loop of section 5.2 with the default rates and the given seed.
    pub fn realistic(seed: u64) -> Self {
        Self {
            mode: Mode::Realistic,
            seed,
            ..Self::default()
        }
    }

    /// Check every value; the error names the first bad field (prefixed `config.`).
    ///
    /// Ranges: plant 1 kHz..1 MHz; sensors and controller 1 Hz..the plant rate; camera latency
    /// 0..1 s; record rate 0..the plant rate; drag coefficients 0..10 N s/m; limits positive.
    ///
    /// # Example
    /// ```
    /// use quad_sim::sim::{ConfigError, SimConfig};
    /// let mut c = SimConfig::default();
    /// assert!(c.validate().is_ok());
    /// c.plant_rate_hz = 100.0;
    /// let e = c.validate().unwrap_err();
    /// assert!(matches!(e, ConfigError::NonPhysical { ref field, .. } if field == "config.plant_rate_hz"));
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.position_control == PositionControl::Geometric && self.mode != Mode::Perfect {
            return Err(ConfigError::NonPhysical {
                field: "config.position_control".to_owned(),
                value: f64::NAN,
                expected: "\"cascaded\" or \"feed_forward\" outside perfect mode (the FlightController flies the cascade, with feed-forward through FlightController::track)",
            });
        }
        check_range(
            "config.plant_rate_hz",
            self.plant_rate_hz,
            1000.0,
            1.0e6,
            "1000 Hz <= plant rate <= 1 MHz",
        )?;
        let p = self.plant_rate_hz;
        for (field, v) in [
            ("config.imu_rate_hz", self.imu_rate_hz),
            ("config.sonar_rate_hz", self.sonar_rate_hz),
            ("config.camera_rate_hz", self.camera_rate_hz),
            ("config.controller_rate_hz", self.controller_rate_hz),
        ] {
            check_range(field, v, 1.0, p, "1 Hz <= rate <= plant rate")?;
        }
        check_range(
            "config.camera_latency_s",
            self.camera_latency_s,
            0.0,
            1.0,
            "0 s <= latency <= 1 s",
        )?;
        check_range(
            "config.record_rate_hz",
            self.record_rate_hz,
            0.0,
            p,
            "0 Hz (off) <= record rate <= plant rate",
        )?;
        if let Some(d) = &self.body_drag {
            for (field, v) in [
                ("config.body_drag.kx_n_s_m", d.kx_n_s_m),
                ("config.body_drag.ky_n_s_m", d.ky_n_s_m),
                ("config.body_drag.kz_n_s_m", d.kz_n_s_m),
            ] {
                check_range(field, v, 0.0, 10.0, "0 <= drag <= 10 N s/m")?;
            }
        }
        super::air::validate(&self.drag, &self.wind)?;
        let l = &self.limits;
        for (field, v) in [
            ("config.limits.max_tilt_rad", l.max_tilt_rad),
            ("config.limits.max_body_rate_rad_s", l.max_body_rate_rad_s),
            ("config.limits.max_speed_m_s", l.max_speed_m_s),
            ("config.limits.max_excursion_m", l.max_excursion_m),
        ] {
            check_range(field, v, 1.0e-6, f64::MAX, "a positive limit")?;
        }
        check_range(
            "config.limits.max_tilt_rad",
            l.max_tilt_rad,
            0.0,
            core::f64::consts::FRAC_PI_2,
            "0 < tilt limit < pi/2 (the ZYX Euler angles are singular at 90 degrees pitch)",
        )?;
        check_range(
            "config.limits.min_height_m",
            l.min_height_m,
            -1.0e3,
            l.max_height_m,
            "min height <= max height",
        )?;
        check_range(
            "config.limits.max_height_m",
            l.max_height_m,
            l.min_height_m,
            1.0e4,
            "min height <= max height <= 10 km",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(e: ConfigError) -> String {
        match e {
            ConfigError::NonPhysical { field, .. } | ConfigError::Missing { field } => field,
            ConfigError::Parse { message } => message,
        }
    }

    #[test]
    fn default_is_valid() {
        assert_eq!(SimConfig::default().validate(), Ok(()));
    }

    #[test]
    fn each_bad_value_names_its_field() {
        type Case = (&'static str, fn(&mut SimConfig));
        let cases: [Case; 7] = [
            ("config.plant_rate_hz", |c| c.plant_rate_hz = f64::NAN),
            ("config.imu_rate_hz", |c| c.imu_rate_hz = 5000.0),
            ("config.sonar_rate_hz", |c| c.sonar_rate_hz = 0.0),
            ("config.camera_latency_s", |c| c.camera_latency_s = -0.01),
            ("config.record_rate_hz", |c| {
                c.record_rate_hz = f64::INFINITY
            }),
            ("config.body_drag.ky_n_s_m", |c| {
                c.body_drag = Some(BodyDrag {
                    ky_n_s_m: -1.0,
                    ..BodyDrag::ardrone_estimate()
                })
            }),
            ("config.limits.max_tilt_rad", |c| {
                c.limits.max_tilt_rad = 2.0
            }),
        ];
        for (field, spoil) in cases {
            let mut c = SimConfig::default();
            spoil(&mut c);
            assert_eq!(field_of(c.validate().unwrap_err()), field);
        }
    }
}
