//! The Kinect position camera: thesis equations 3.4 and 3.10, Table 3.2.

use crate::clock::{Reading, SampleClock};
use crate::error::{SensorError, finite, non_negative};
use crate::rng::NoiseRng;

/// One Kinect axis in the fitted form `k = scale * p + offset + n`, valid for true positions
/// `min_m < p < max_m` (earth frame, metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinectAxis {
    /// Scale (dimensionless), finite.
    pub scale: f32,
    /// Offset (m), finite.
    pub offset_m: f32,
    /// Noise standard deviation (m), finite, >= 0.
    pub noise_std_m: f32,
    /// Lower end of the valid range of true positions (m), finite.
    pub min_m: f32,
    /// Upper end of the valid range (m), finite, > `min_m`.
    pub max_m: f32,
}

impl KinectAxis {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        finite(self.scale, "scale")?;
        finite(self.offset_m, "offset_m")?;
        non_negative(self.noise_std_m, "noise_std_m")?;
        finite(self.min_m, "min_m")?;
        if !(self.max_m.is_finite() && self.max_m > self.min_m) {
            return Err(SensorError::InvalidParameter { name: "max_m" });
        }
        Ok(())
    }

    /// True when `p_m` lies inside the valid range.
    pub fn in_range(&self, p_m: f32) -> bool {
        p_m > self.min_m && p_m < self.max_m
    }
}

/// Kinect parameters: earth x and y (the thesis models no z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinectConfig {
    /// Frame rate (Hz), finite, > 0.
    pub rate_hz: f32,
    /// Earth x.
    pub x: KinectAxis,
    /// Earth y.
    pub y: KinectAxis,
}

impl Default for KinectConfig {
    /// [`KinectConfig::measured`]: the noise Table 3.2 measured.
    fn default() -> Self {
        Self::measured()
    }
}

impl KinectConfig {
    /// The Kinect as Table 3.2 measured it, the default (and what the simulator flies): equation
    /// 3.10's scales, offsets, x noise and ranges ([`KinectConfig::thesis`]) with the y noise
    /// the table gives by the thesis' own method, sigma 0.026 m (the mean `Y_std` of the rows the
    /// y fit used; `docs/errata.md`, test `kinect_y_sigma_does_not_follow_from_table_3_2`).
    ///
    /// # Example
    /// ```
    /// use quad_sensors::KinectConfig;
    /// let c = KinectConfig::measured();
    /// approx::assert_relative_eq!(c.y.noise_std_m, 0.026);
    /// assert_eq!(c.x, KinectConfig::thesis().x);
    /// assert_eq!(c, KinectConfig::default());
    /// ```
    pub fn measured() -> Self {
        let mut c = Self::thesis();
        c.y.noise_std_m = Self::MEASURED_Y_NOISE_STD_M;
        c
    }

    /// Table 3.2's y noise, m: the mean `Y_std` of the rows the y fit of equation 3.10 used.
    pub const MEASURED_Y_NOISE_STD_M: f32 = 0.026;

    /// Equation 3.10 as printed, at the Kinect's 30 Hz: x scale 1 - 0.1153, offset 0.297 m,
    /// sigma 0.025 m for 1.641 < x < 3.936 m; y scale 1 + 0.3637, offset -1.1203 m, sigma
    /// 0.007 m for 2.009 < y < 3.837 m. (The y sigma does not follow from Table 3.2, which gives
    /// 0.026 m by the thesis' own method; see `docs/errata.md`. [`KinectConfig::measured`], the
    /// default, uses that.)
    pub fn thesis() -> Self {
        Self {
            rate_hz: 30.0,
            x: KinectAxis {
                scale: 1.0 - 0.1153,
                offset_m: 0.297,
                noise_std_m: 0.025,
                min_m: 1.641,
                max_m: 3.936,
            },
            y: KinectAxis {
                scale: 1.0 + 0.3637,
                offset_m: -1.1203,
                noise_std_m: 0.007,
                min_m: 2.009,
                max_m: 3.837,
            },
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(SensorError::InvalidRate);
        }
        self.x.validate()?;
        self.y.validate()
    }
}

/// The Kinect model.
///
/// # Example
/// ```
/// use quad_sensors::{Kinect, KinectConfig, Reading};
/// let mut k = Kinect::new(KinectConfig::thesis(), 9).unwrap();
/// let fix = k.sample(0.0, [2.799, 2.923]).unwrap().value().unwrap();
/// approx::assert_abs_diff_eq!(fix[0], 0.8847 * 2.799 + 0.297, epsilon = 0.15);
/// // Outside the identified area: no fix.
/// assert_eq!(k.sample(1.0, [5.0, 2.9]).unwrap(), Reading::OutOfRange);
/// ```
#[derive(Clone, Debug)]
pub struct Kinect {
    config: KinectConfig,
    clock: SampleClock,
    rng: NoiseRng,
}

const KINECT_STREAM: u64 = 0x6b69_6e65_6374;

impl Kinect {
    /// A Kinect with `config`, its noise drawn from `seed`.
    pub fn new(config: KinectConfig, seed: u64) -> Result<Self, SensorError> {
        config.validate()?;
        Ok(Self {
            config,
            clock: SampleClock::new(config.rate_hz)?,
            rng: NoiseRng::new(seed, KINECT_STREAM),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &KinectConfig {
        &self.config
    }

    /// Samples at `t_s` (s) with the true earth position `[x, y]` (m). Outside the valid area
    /// there is no fix. Errors (state unchanged) on non-finite input or time going backwards.
    pub fn sample(
        &mut self,
        t_s: f64,
        true_position_m: [f32; 2],
    ) -> Result<Reading<[f32; 2]>, SensorError> {
        if true_position_m.iter().any(|p| !p.is_finite()) {
            return Err(SensorError::NonFiniteInput);
        }
        if !self.clock.tick(t_s)? {
            return Ok(Reading::NotDue);
        }
        let [px, py] = true_position_m;
        if !(self.config.x.in_range(px) && self.config.y.in_range(py)) {
            return Ok(Reading::OutOfRange);
        }
        let nx = self.rng.standard_normal();
        let ny = self.rng.standard_normal();
        let x = &self.config.x;
        let y = &self.config.y;
        Ok(Reading::Value([
            x.scale * px + x.offset_m + x.noise_std_m * nx,
            y.scale * py + y.offset_m + y.noise_std_m * ny,
        ]))
    }
}
