//! The air the simulated drone flies in: which drag the plant has ([`Drag`]) and the wind
//! ([`WindConfig`]), as scenario settings, and the wind field a run steps through.

use nalgebra::Vector3;
use quad_dynamics::{
    AirResistance, CosineGust, DrydenConfig, DrydenTurbulence, Wind, WindStep, wind_axes_to_earth,
};
use quad_sensors::NoiseRng;
use serde::{Deserialize, Serialize};

use super::config::{ConfigError, Mode, check_range};

/// Which air resistance the plant has (quad-dynamics' [`AirResistance`]).
///
/// In a scenario file: `"drag": "auto"` (the default), `"off"`, `"on"`, or
/// `"drag": {"custom": {"rotor_drag_x_n_s2_per_m_rad": ..., ...}}`.
///
/// # Example
/// ```
/// use quad_sim::sim::{Drag, Mode};
/// // The switch that gives the thesis' drag-free simulation in realistic mode:
/// assert!(Drag::Off.air_resistance(Mode::Realistic, &quad_dynamics::AirResistance::ar_drone_estimate()).is_zero());
/// assert!(!Drag::Auto.air_resistance(Mode::Realistic, &quad_dynamics::AirResistance::ar_drone_estimate()).is_zero());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Drag {
    /// Realistic and observe modes fly with the models' air resistance
    /// ([`crate::sim::Models::air_resistance`]); perfect mode, the thesis' Simulink stage,
    /// flies without.
    #[default]
    Auto,
    /// No air resistance in any mode: the thesis' drag-free model (the same trajectory, bit for
    /// bit, as before the air resistance existed).
    Off,
    /// The models' air resistance in every mode.
    On,
    /// These coefficients in every mode.
    Custom(AirResistanceConfig),
}

impl Drag {
    /// The air resistance a run in `mode` flies with, given the models' own.
    pub fn air_resistance(&self, mode: Mode, models: &AirResistance) -> AirResistance {
        match self {
            Self::Auto if mode == Mode::Perfect => AirResistance::none(),
            Self::Auto | Self::On => *models,
            Self::Off => AirResistance::none(),
            Self::Custom(c) => c.to_air_resistance(),
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        let Self::Custom(c) = self else {
            return Ok(());
        };
        for (field, v, hi) in [
            (
                "config.drag.custom.rotor_drag_x_n_s2_per_m_rad",
                c.rotor_drag_x_n_s2_per_m_rad,
                1.0e-2,
            ),
            (
                "config.drag.custom.rotor_drag_y_n_s2_per_m_rad",
                c.rotor_drag_y_n_s2_per_m_rad,
                1.0e-2,
            ),
            (
                "config.drag.custom.flapping_moment_n_m_s2_per_m_rad",
                c.flapping_moment_n_m_s2_per_m_rad,
                1.0e-3,
            ),
            (
                "config.drag.custom.body_drag_area_m2",
                c.body_drag_area_m2,
                1.0,
            ),
            (
                "config.drag.custom.air_density_kg_m3",
                c.air_density_kg_m3,
                2.0,
            ),
        ] {
            check_range(field, v, 0.0, hi, "0 <= coefficient <= a physical bound")?;
        }
        Ok(())
    }
}

/// [`AirResistance`]'s coefficients as a scenario writes them (same names and units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirResistanceConfig {
    /// Rotor drag along body x, N s^2/(m rad) (N per m/s of air speed per rad/s of summed
    /// motor speed).
    pub rotor_drag_x_n_s2_per_m_rad: f64,
    /// Rotor drag along body y, N s^2/(m rad).
    pub rotor_drag_y_n_s2_per_m_rad: f64,
    /// Flapping moment, N m s^2/(m rad).
    pub flapping_moment_n_m_s2_per_m_rad: f64,
    /// Quadratic body drag `C_d A`, m^2.
    #[serde(default)]
    pub body_drag_area_m2: f64,
    /// Air density, kg/m^3 (default: sea level, 1.225).
    #[serde(default = "sea_level")]
    pub air_density_kg_m3: f64,
}

fn sea_level() -> f64 {
    quad_dynamics::AIR_DENSITY_SEA_LEVEL_KG_M3
}

impl AirResistanceConfig {
    /// The quad-dynamics parameters.
    pub fn to_air_resistance(&self) -> AirResistance {
        AirResistance {
            rotor_drag_x_n_s2_per_m_rad: self.rotor_drag_x_n_s2_per_m_rad,
            rotor_drag_y_n_s2_per_m_rad: self.rotor_drag_y_n_s2_per_m_rad,
            flapping_moment_n_m_s2_per_m_rad: self.flapping_moment_n_m_s2_per_m_rad,
            body_drag_area_m2: self.body_drag_area_m2,
            air_density_kg_m3: self.air_density_kg_m3,
        }
    }

    /// The scenario form of quad-dynamics' parameters.
    pub fn from_air_resistance(a: &AirResistance) -> Self {
        Self {
            rotor_drag_x_n_s2_per_m_rad: a.rotor_drag_x_n_s2_per_m_rad,
            rotor_drag_y_n_s2_per_m_rad: a.rotor_drag_y_n_s2_per_m_rad,
            flapping_moment_n_m_s2_per_m_rad: a.flapping_moment_n_m_s2_per_m_rad,
            body_drag_area_m2: a.body_drag_area_m2,
            air_density_kg_m3: a.air_density_kg_m3,
        }
    }
}

/// A step of the wind at `time_s` (scenario time) by `change_m_s` (earth frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindStepConfig {
    /// Scenario time of the step, s.
    pub time_s: f64,
    /// Change of the wind, earth frame (x, y, z up), m/s.
    pub change_m_s: [f64; 3],
}

/// A 1-cosine gust (quad-dynamics' [`CosineGust`]) in scenario time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustConfig {
    /// Scenario time the gust starts, s.
    pub start_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Peak, earth frame, m/s.
    pub peak_m_s: [f64; 3],
}

/// Dryden turbulence (MIL-F-8785C low altitude; quad-dynamics' [`DrydenTurbulence`]), seeded
/// by the scenario's seed, stepped at [`TURBULENCE_RATE_HZ`] and held between steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceConfig {
    /// Altitude the scale lengths are taken at, m (fixed for the run).
    pub altitude_m: f64,
    /// Intensity: wind speed at 20 ft, m/s (light 7.7, moderate 15.4, severe 23.2).
    pub wind_speed_20ft_m_s: f64,
    /// Speed that carries the turbulence past the drone, m/s (>= 0.1).
    pub airspeed_m_s: f64,
    /// Heading of the turbulence's u axis, from earth +x toward +y, rad.
    #[serde(default)]
    pub heading_rad: f64,
}

/// Rate at which the Dryden turbulence is stepped, Hz (held between steps: the hold's
/// `sinc^2` droop is 0.04 dB at 5 Hz, and the aliasing of the spectrum beyond 50 Hz is as
/// small).
pub const TURBULENCE_RATE_HZ: f64 = 100.0;

/// The PCG stream of the wind's noise (the sensors use other streams).
const WIND_STREAM: u64 = 0x7769_6e64;

/// The wind of a scenario, earth frame: constant, step, 1-cosine gust and Dryden turbulence,
/// summed (all optional; the default is still air).
///
/// # Example
/// ```
/// use quad_sim::sim::{Scenario, SimConfig, WindConfig};
/// let mut s = Scenario::hover(SimConfig::realistic(1), 10.0);
/// s.config.wind = WindConfig { constant_m_s: [1.0, 0.0, 0.0], ..WindConfig::default() };
/// assert!(s.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindConfig {
    /// Constant wind, earth frame (x, y, z up), m/s.
    pub constant_m_s: [f64; 3],
    /// Optional step.
    pub step: Option<WindStepConfig>,
    /// Optional 1-cosine gust.
    pub gust: Option<GustConfig>,
    /// Optional Dryden turbulence.
    pub turbulence: Option<TurbulenceConfig>,
}

impl WindConfig {
    /// True for still air.
    pub fn is_still(&self) -> bool {
        *self == Self::default()
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        const SPEED: &str = "|wind| <= 30 m/s";
        const TIME: &str = "|time| <= 1e5 s";
        let v3 = |field: &str, v: &[f64; 3]| -> Result<(), ConfigError> {
            for (i, x) in v.iter().enumerate() {
                check_range(&format!("{field}[{i}]"), *x, -30.0, 30.0, SPEED)?;
            }
            Ok(())
        };
        v3("config.wind.constant_m_s", &self.constant_m_s)?;
        if let Some(s) = &self.step {
            check_range("config.wind.step.time_s", s.time_s, -1.0e5, 1.0e5, TIME)?;
            v3("config.wind.step.change_m_s", &s.change_m_s)?;
        }
        if let Some(g) = &self.gust {
            check_range("config.wind.gust.start_s", g.start_s, -1.0e5, 1.0e5, TIME)?;
            check_range(
                "config.wind.gust.duration_s",
                g.duration_s,
                1.0e-3,
                1.0e3,
                "1 ms <= duration <= 1000 s",
            )?;
            v3("config.wind.gust.peak_m_s", &g.peak_m_s)?;
        }
        if let Some(t) = &self.turbulence {
            check_range(
                "config.wind.turbulence.altitude_m",
                t.altitude_m,
                0.0,
                1.0e4,
                "0 m <= altitude <= 10 km",
            )?;
            check_range(
                "config.wind.turbulence.wind_speed_20ft_m_s",
                t.wind_speed_20ft_m_s,
                0.0,
                50.0,
                "0 <= W20 <= 50 m/s",
            )?;
            check_range(
                "config.wind.turbulence.airspeed_m_s",
                t.airspeed_m_s,
                0.1,
                100.0,
                "0.1 m/s <= advection speed <= 100 m/s",
            )?;
            check_range(
                "config.wind.turbulence.heading_rad",
                t.heading_rad,
                -10.0,
                10.0,
                "|heading| <= 10 rad",
            )?;
        }
        Ok(())
    }

    fn deterministic(&self) -> Wind {
        let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
        Wind {
            constant_m_s: v(self.constant_m_s),
            step: self.step.map(|s| WindStep {
                time_s: s.time_s,
                change_m_s: v(s.change_m_s),
            }),
            gust: self.gust.map(|g| CosineGust {
                start_s: g.start_s,
                duration_s: g.duration_s,
                peak_m_s: v(g.peak_m_s),
            }),
        }
    }
}

/// Validation of the air settings of a [`crate::sim::SimConfig`].
pub(crate) fn validate(drag: &Drag, wind: &WindConfig) -> Result<(), ConfigError> {
    drag.validate()?;
    wind.validate()
}

#[derive(Debug, Clone)]
struct Turbulence {
    dryden: DrydenTurbulence,
    heading_rad: f64,
    rng: NoiseRng,
    /// Steps taken; the next is due at `steps / TURBULENCE_RATE_HZ`.
    steps: u64,
    earth_m_s: Vector3<f64>,
}

/// The wind a run flies through, stepped on the plant clock.
#[derive(Debug, Clone)]
pub(crate) struct WindField {
    wind: Wind,
    still: bool,
    turbulence: Option<Turbulence>,
}

impl WindField {
    pub(crate) fn new(config: &WindConfig, seed: u64) -> Result<Self, String> {
        let wind = config.deterministic();
        wind.validate().map_err(|e| e.to_string())?;
        let turbulence = match &config.turbulence {
            None => None,
            Some(t) => Some(Turbulence {
                dryden: DrydenTurbulence::new(
                    DrydenConfig {
                        altitude_m: t.altitude_m,
                        wind_speed_20ft_m_s: t.wind_speed_20ft_m_s,
                        airspeed_m_s: t.airspeed_m_s,
                    },
                    1.0 / TURBULENCE_RATE_HZ,
                )
                .map_err(|e| e.to_string())?,
                heading_rad: t.heading_rad,
                rng: NoiseRng::new(seed, WIND_STREAM),
                steps: 0,
                earth_m_s: Vector3::zeros(),
            }),
        };
        Ok(Self {
            still: config.is_still(),
            wind,
            turbulence,
        })
    }

    /// The wind at plant time `tau_s` (turbulence clock) and scenario time `t_s`, m/s. Call
    /// with a non-decreasing `tau_s`.
    pub(crate) fn at(&mut self, tau_s: f64, t_s: f64) -> Vector3<f64> {
        if self.still {
            return Vector3::zeros();
        }
        let mut w = self.wind.at(t_s);
        if let Some(tb) = &mut self.turbulence {
            while tau_s + 1e-9 >= tb.steps as f64 / TURBULENCE_RATE_HZ {
                let mut white = [0.0; 5];
                for x in &mut white {
                    *x = tb.rng.standard_normal_f64();
                }
                let uvw = tb.dryden.step(&white);
                tb.earth_m_s = wind_axes_to_earth(&uvw, tb.heading_rad);
                tb.steps += 1;
            }
            w += tb.earth_m_s;
        }
        w
    }
}
