//! The ultrasonic altimeter: thesis equations 3.9 and 3.13, Table 3.5.

use crate::clock::{Reading, SampleClock};
use crate::error::{SensorError, finite, non_negative};
use crate::rng::NoiseRng;

/// Altimeter parameters (equation 3.13, in the fitted form `a = scale * h + offset + n`).
///
/// Below `threshold_m` the sensor reads a constant floor (`a = floor_output_m + n_floor`); from
/// the threshold up to `max_range_m` it follows the linear fit; beyond the range there is no
/// echo ([`Reading::OutOfRange`]). Heights are metres above the ground, earth z up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AltimeterConfig {
    /// Update rate (Hz), finite, > 0.
    pub rate_hz: f32,
    /// Low-height threshold (m), finite, >= 0.
    pub threshold_m: f32,
    /// Output below the threshold (m), finite.
    pub floor_output_m: f32,
    /// Noise standard deviation below the threshold (m), finite, >= 0.
    pub floor_noise_std_m: f32,
    /// Scale of the linear branch (dimensionless), finite.
    pub scale: f32,
    /// Offset of the linear branch (m), finite.
    pub offset_m: f32,
    /// Noise standard deviation of the linear branch (m), finite, >= 0.
    pub noise_std_m: f32,
    /// Largest measurable height (m), finite, > threshold.
    pub max_range_m: f32,
}

impl AltimeterConfig {
    /// Equation 3.13 as printed, at the driver's 25 Hz with the AR.Drone's 6 m range:
    /// `a = 0.27 + n(0.0002)` below 0.26 m, `a = 1.2256 h - 0.0441 + n(0.0017)` above.
    /// (The low-branch sigma of 0.0002 follows from Table 3.5 only without its h = 0 row;
    /// see `docs/errata.md`.)
    pub fn thesis() -> Self {
        Self {
            rate_hz: 25.0,
            threshold_m: 0.26,
            floor_output_m: 0.27,
            floor_noise_std_m: 0.0002,
            scale: 1.2256,
            offset_m: -0.0441,
            noise_std_m: 0.0017,
            max_range_m: 6.0,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(SensorError::InvalidRate);
        }
        non_negative(self.threshold_m, "threshold_m")?;
        finite(self.floor_output_m, "floor_output_m")?;
        non_negative(self.floor_noise_std_m, "floor_noise_std_m")?;
        finite(self.scale, "scale")?;
        finite(self.offset_m, "offset_m")?;
        non_negative(self.noise_std_m, "noise_std_m")?;
        if !(self.max_range_m.is_finite() && self.max_range_m > self.threshold_m) {
            return Err(SensorError::InvalidParameter {
                name: "max_range_m",
            });
        }
        Ok(())
    }

    /// The noiseless output (m) at true height `h_m`, or `None` beyond the range.
    ///
    /// # Example
    /// ```
    /// use quad_sensors::AltimeterConfig;
    /// let c = AltimeterConfig::thesis();
    /// approx::assert_abs_diff_eq!(c.nominal_output_m(0.1).unwrap(), 0.27, epsilon = 1e-6);
    /// approx::assert_abs_diff_eq!(c.nominal_output_m(1.0).unwrap(), 1.1815, epsilon = 1e-6);
    /// assert!(c.nominal_output_m(6.5).is_none());
    /// ```
    pub fn nominal_output_m(&self, h_m: f32) -> Option<f32> {
        if h_m > self.max_range_m {
            None
        } else if h_m < self.threshold_m {
            Some(self.floor_output_m)
        } else {
            Some(self.scale * h_m + self.offset_m)
        }
    }
}

/// A height reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AltimeterReading {
    /// Measured height (m).
    pub height_m: f32,
}

impl AltimeterReading {
    /// The same reading in the driver's centimetres (`100 * height_m`).
    ///
    /// # Example
    /// ```
    /// let r = quad_sensors::AltimeterReading { height_m: 1.25 };
    /// approx::assert_relative_eq!(r.height_cm(), 125.0);
    /// ```
    pub fn height_cm(&self) -> f32 {
        self.height_m * 100.0
    }
}

/// The altimeter model.
///
/// # Example
/// ```
/// use quad_sensors::{Altimeter, AltimeterConfig};
/// let mut alt = Altimeter::new(AltimeterConfig::thesis(), 5).unwrap();
/// let r = alt.sample(0.0, 1.0).unwrap().value().unwrap();
/// approx::assert_abs_diff_eq!(r.height_m, 1.1815, epsilon = 0.01);
/// approx::assert_abs_diff_eq!(r.height_cm(), 118.15, epsilon = 1.0);
/// // 25 Hz: nothing new 10 ms later.
/// assert!(!alt.sample(0.01, 1.0).unwrap().was_due());
/// ```
#[derive(Clone, Debug)]
pub struct Altimeter {
    config: AltimeterConfig,
    clock: SampleClock,
    rng: NoiseRng,
}

const ALTIMETER_STREAM: u64 = 0x0073_6f6e_6172;

impl Altimeter {
    /// An altimeter with `config`, its noise drawn from `seed`.
    pub fn new(config: AltimeterConfig, seed: u64) -> Result<Self, SensorError> {
        config.validate()?;
        Ok(Self {
            config,
            clock: SampleClock::new(config.rate_hz)?,
            rng: NoiseRng::new(seed, ALTIMETER_STREAM),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &AltimeterConfig {
        &self.config
    }

    /// Samples at `t_s` (s) with the true height `true_height_m` (m above ground). Errors
    /// (state unchanged) on non-finite input or time going backwards.
    pub fn sample(
        &mut self,
        t_s: f64,
        true_height_m: f32,
    ) -> Result<Reading<AltimeterReading>, SensorError> {
        if !true_height_m.is_finite() {
            return Err(SensorError::NonFiniteInput);
        }
        if !self.clock.tick(t_s)? {
            return Ok(Reading::NotDue);
        }
        let Some(nominal) = self.config.nominal_output_m(true_height_m) else {
            return Ok(Reading::OutOfRange);
        };
        let sigma = if true_height_m < self.config.threshold_m {
            self.config.floor_noise_std_m
        } else {
            self.config.noise_std_m
        };
        let height_m = nominal + sigma * self.rng.standard_normal();
        Ok(Reading::Value(AltimeterReading { height_m }))
    }
}
