//! The rate gyro: thesis equation 3.5 with the noise levels of Table 3.3.

use crate::clock::{Reading, SampleClock};
use crate::error::{SensorError, finite, non_negative};
use crate::rng::NoiseRng;
use num_traits::Float;

/// How the walking bias `b_w` of equation 3.5 is specified.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BiasWalk {
    /// No walking bias.
    None,
    /// Rate random walk K (rad/s/sqrt(s)), as read from the +1/2 slope of an Allan plot at
    /// tau = 3 s: the bias is a random walk whose per-sample step has standard deviation
    /// `K * sqrt(dt)`; its Allan deviation is `K * sqrt(tau / 3)`.
    RateRandomWalk {
        /// K (rad/s/sqrt(s)), finite, >= 0.
        rad_s_per_sqrt_s: f32,
    },
    /// The thesis' form (equations 3.6 and 3.12): bias instability BS (rad/s) at averaging time
    /// tau (s), turned into a random walk with per-sample step `BS * sqrt(dt / tau)`, that is
    /// K = BS / sqrt(tau). (Such a walk's Allan deviation at tau is BS / sqrt(3), not BS: the
    /// thesis' conversion is a modelling choice that keeps the drift over tau at the level BS.)
    BiasInstability {
        /// BS (rad/s), finite, >= 0.
        bias_instability_rad_s: f32,
        /// tau (s), finite, > 0.
        averaging_time_s: f32,
    },
}

impl BiasWalk {
    /// The equivalent rate random walk K (rad/s/sqrt(s)): K itself, `BS / sqrt(tau)` for the
    /// thesis' form (equations 3.6, 3.12: per-sample step `K sqrt(dt) = BS sqrt(dt / tau)`),
    /// or 0.
    ///
    /// # Errors
    /// [`SensorError::InvalidParameter`] for a negative or non-finite K or BS,
    /// [`SensorError::InvalidAveragingTime`] for a tau that is not finite and positive.
    ///
    /// # Example
    /// ```
    /// use quad_sensors::BiasWalk;
    /// // Table 3.3's yaw gyro: BS = 0.00013 rad/s at tau = 3 s.
    /// let w = BiasWalk::BiasInstability { bias_instability_rad_s: 0.00013, averaging_time_s: 3.0 };
    /// approx::assert_relative_eq!(w.rate_random_walk().unwrap(), 0.00013 / 3f32.sqrt(), max_relative = 1e-6);
    /// ```
    pub fn rate_random_walk(&self) -> Result<f32, SensorError> {
        match *self {
            Self::None => Ok(0.0),
            Self::RateRandomWalk { rad_s_per_sqrt_s } => {
                non_negative(rad_s_per_sqrt_s, "rate_random_walk")?;
                Ok(rad_s_per_sqrt_s)
            }
            Self::BiasInstability {
                bias_instability_rad_s,
                averaging_time_s,
            } => {
                non_negative(bias_instability_rad_s, "bias_instability")?;
                if !(averaging_time_s.is_finite() && averaging_time_s > 0.0) {
                    return Err(SensorError::InvalidAveragingTime);
                }
                Ok(bias_instability_rad_s / Float::sqrt(averaging_time_s))
            }
        }
    }
}

/// One gyro axis, in datasheet / Allan-analysis form (independent of the sample rate).
///
/// Output (equation 3.5): `g = w + b_c + d * t + b_w + n` with `w` the true rate, `b_c` the
/// constant bias, `d` a linear bias drift (t = time since the first sample), `b_w` the walking
/// bias and `n` white noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroAxis {
    /// Constant bias b_c (rad/s), finite.
    pub constant_bias_rad_s: f32,
    /// Linear bias drift d (rad/s per s), finite: the thesis' pitch gyro (Table 3.3).
    pub bias_drift_rad_s2: f32,
    /// Angle random walk N (rad/sqrt(s)), finite, >= 0: the Allan deviation of the -1/2 slope
    /// at tau = 1 s (equation 3.8).
    pub angle_random_walk_rad_sqrt_s: f32,
    /// The walking bias.
    pub bias_walk: BiasWalk,
}

impl GyroAxis {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        finite(self.constant_bias_rad_s, "constant_bias_rad_s")?;
        finite(self.bias_drift_rad_s2, "bias_drift_rad_s2")?;
        non_negative(
            self.angle_random_walk_rad_sqrt_s,
            "angle_random_walk_rad_sqrt_s",
        )?;
        self.bias_walk.rate_random_walk().map(|_| ())
    }

    /// The per-sample standard deviations at sample period `dt_s` (s, finite, > 0):
    /// white noise `sigma_n = N / sqrt(dt)` (equation 3.11) and random-walk step
    /// `sigma_b = K * sqrt(dt)` (equations 3.6 and 3.12 with K = BS / sqrt(tau)).
    ///
    /// # Example
    /// ```
    /// use quad_sensors::GyroConfig;
    /// // Table 3.3's roll sigma_n at 25 Hz: 0.00025 / sqrt(0.04) = 0.00125 rad/s.
    /// let roll = GyroConfig::thesis().axes[0].per_sample(0.04).unwrap();
    /// approx::assert_relative_eq!(roll.white_std_rad_s, 0.00125, max_relative = 1e-6);
    /// // sigma_b = BS * sqrt(dt / tau) = 0.00012 * sqrt(0.04 / 30) = 4.38e-6 rad/s.
    /// approx::assert_relative_eq!(roll.walk_step_std_rad_s, 4.3818e-6, max_relative = 1e-4);
    /// ```
    pub fn per_sample(&self, dt_s: f32) -> Result<GyroAxisPerSample, SensorError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SensorError::InvalidRate);
        }
        self.validate()?;
        let k = self.bias_walk.rate_random_walk()?;
        Ok(GyroAxisPerSample {
            white_std_rad_s: self.angle_random_walk_rad_sqrt_s / Float::sqrt(dt_s),
            walk_step_std_rad_s: k * Float::sqrt(dt_s),
        })
    }
}

/// Per-sample standard deviations of one axis at a given sample rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroAxisPerSample {
    /// sigma_n (rad/s): standard deviation of the white noise n of each sample.
    pub white_std_rad_s: f32,
    /// sigma_b (rad/s): standard deviation of each random-walk step of b_w.
    pub walk_step_std_rad_s: f32,
}

/// A three-axis rate gyro (body x, y, z: roll, pitch and yaw rate; right-handed, rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroConfig {
    /// Sample rate (Hz), finite, > 0.
    pub rate_hz: f32,
    /// Axes x (roll rate p), y (pitch rate q), z (yaw rate r).
    pub axes: [GyroAxis; 3],
}

impl GyroConfig {
    /// The AR.Drone gyros of Table 3.3 at the driver's 200 Hz: roll b_c = 8.83e-4 rad/s,
    /// ARW 0.00025 rad/sqrt(s), BS 0.00012 rad/s at 30 s; pitch b_c = -4.97e-5 rad/s drifting by
    /// -6.22e-5 rad/s per s, ARW 0.0003, BS 0.00023 at 3 s; yaw b_c = -5.67e-4, ARW 0.00018,
    /// BS 0.00013 at 3 s. (Table 3.3 quotes sigma_n and sigma_b for 25 Hz; at 200 Hz they
    /// follow from the same ARW and BS through [`GyroAxis::per_sample`].)
    pub fn thesis() -> Self {
        let axis = |b: f32, d: f32, arw: f32, bs: f32, tau: f32| GyroAxis {
            constant_bias_rad_s: b,
            bias_drift_rad_s2: d,
            angle_random_walk_rad_sqrt_s: arw,
            bias_walk: BiasWalk::BiasInstability {
                bias_instability_rad_s: bs,
                averaging_time_s: tau,
            },
        };
        Self {
            rate_hz: 200.0,
            axes: [
                axis(8.83e-4, 0.0, 0.00025, 0.00012, 30.0),
                axis(-4.97e-5, -6.22e-5, 0.0003, 0.00023, 3.0),
                axis(-5.67e-4, 0.0, 0.00018, 0.00013, 3.0),
            ],
        }
    }

    /// Checks the rate and every axis.
    pub fn validate(&self) -> Result<(), SensorError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(SensorError::InvalidRate);
        }
        self.axes.iter().try_for_each(GyroAxis::validate)
    }
}

/// The gyro model: samples equation 3.5 at its own rate.
///
/// # Example
/// ```
/// use quad_sensors::{Gyro, GyroConfig};
/// let mut gyro = Gyro::new(GyroConfig::thesis(), 1).unwrap();
/// let r = gyro.sample(0.0, [0.1, 0.0, 0.0]).unwrap().value().unwrap();
/// // True rate + bias + noise of a few mrad/s.
/// approx::assert_abs_diff_eq!(r[0], 0.1, epsilon = 0.02);
/// // Not due again until 5 ms later.
/// assert!(gyro.sample(0.001, [0.1, 0.0, 0.0]).unwrap().value().is_none());
/// ```
#[derive(Clone, Debug)]
pub struct Gyro {
    config: GyroConfig,
    per_sample: [GyroAxisPerSample; 3],
    clock: SampleClock,
    first_s: Option<f64>,
    last_index: u64,
    walk_rad_s: [f64; 3],
    rng: NoiseRng,
}

/// The linear bias drift `d * t` (rad/s). In f64, and exactly zero without drift: an f32 (or
/// even f64) elapsed time can overflow to infinity for absurd but finite sample times, and
/// `0 * inf` would be NaN on the axes that do not drift.
fn drift_rad_s(drift_rad_s2: f32, elapsed_s: f64) -> f32 {
    if drift_rad_s2 == 0.0 {
        0.0
    } else {
        (f64::from(drift_rad_s2) * elapsed_s) as f32
    }
}

/// PCG stream of the gyro (distinct per sensor kind).
const GYRO_STREAM: u64 = 0x6779_726f;

impl Gyro {
    /// A gyro with `config`, its noise drawn from `seed`.
    pub fn new(config: GyroConfig, seed: u64) -> Result<Self, SensorError> {
        config.validate()?;
        let dt = 1.0 / config.rate_hz;
        let mut per_sample = [GyroAxisPerSample {
            white_std_rad_s: 0.0,
            walk_step_std_rad_s: 0.0,
        }; 3];
        for (p, a) in per_sample.iter_mut().zip(config.axes.iter()) {
            *p = a.per_sample(dt)?;
        }
        Ok(Self {
            config,
            per_sample,
            clock: SampleClock::new(config.rate_hz)?,
            first_s: None,
            last_index: 0,
            walk_rad_s: [0.0; 3],
            rng: NoiseRng::new(seed, GYRO_STREAM),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GyroConfig {
        &self.config
    }

    /// The per-sample standard deviations in use, per axis.
    pub fn per_sample(&self) -> [GyroAxisPerSample; 3] {
        self.per_sample
    }

    /// The walking bias b_w per axis (rad/s) that the next reading carries (plus the steps of
    /// any due times skipped before it; see [`Gyro::sample`]).
    pub fn walking_bias_rad_s(&self) -> [f32; 3] {
        self.walk_rad_s.map(|w| w as f32)
    }

    /// Samples at time `t_s` (s) with the true body rates `true_rate_rad_s` (rad/s, body x, y,
    /// z). Returns the measured rates (rad/s) when a sample is due. The walking bias takes one
    /// step of `sigma_b` per sample period: after each returned sample, and, when the caller
    /// skipped due times (asked more slowly than the gyro's rate), the `j` skipped steps as
    /// one step of `sigma_b sqrt(j)` before the next reading, so the walk's variance grows
    /// with time (`K^2 t`) whatever the caller's rate. Errors (state unchanged) on non-finite
    /// input or time going backwards.
    ///
    /// # Example
    /// ```
    /// use quad_sensors::{Gyro, GyroConfig, Reading};
    /// let mut gyro = Gyro::new(GyroConfig::thesis(), 3).unwrap();
    /// assert!(matches!(gyro.sample(0.0, [0.0; 3]).unwrap(), Reading::Value(_)));
    /// assert_eq!(gyro.sample(0.002, [0.0; 3]).unwrap(), Reading::NotDue); // 200 Hz: next at 5 ms
    /// let r = gyro.sample(0.005, [0.0, 0.0, 1.0]).unwrap().value().unwrap();
    /// approx::assert_abs_diff_eq!(r[2], 1.0, epsilon = 0.02);
    /// ```
    pub fn sample(
        &mut self,
        t_s: f64,
        true_rate_rad_s: [f32; 3],
    ) -> Result<Reading<[f32; 3]>, SensorError> {
        if true_rate_rad_s.iter().any(|w| !w.is_finite()) {
            return Err(SensorError::NonFiniteInput);
        }
        if !self.clock.tick(t_s)? {
            return Ok(Reading::NotDue);
        }
        let t0 = *self.first_s.get_or_insert(t_s);
        let elapsed_s = t_s - t0;
        // Due times skipped since the previous reading: their walk steps, combined.
        let index = self.clock.last_index();
        let skipped = index.saturating_sub(self.last_index).saturating_sub(1);
        self.last_index = index;
        if skipped > 0 {
            let scale = Float::sqrt(skipped as f64);
            for i in 0..3 {
                self.walk_rad_s[i] += f64::from(self.per_sample[i].walk_step_std_rad_s)
                    * scale
                    * self.rng.standard_normal_f64();
            }
        }
        let mut out = [0.0f32; 3];
        for i in 0..3 {
            let axis = &self.config.axes[i];
            let ps = self.per_sample[i];
            let white = ps.white_std_rad_s * self.rng.standard_normal();
            out[i] = true_rate_rad_s[i]
                + axis.constant_bias_rad_s
                + drift_rad_s(axis.bias_drift_rad_s2, elapsed_s)
                + self.walk_rad_s[i] as f32
                + white;
            self.walk_rad_s[i] +=
                f64::from(ps.walk_step_std_rad_s) * self.rng.standard_normal_f64();
        }
        Ok(Reading::Value(out))
    }
}
