//! The three-axis accelerometer: specific force in the body frame, bias, noise, range and
//! quantisation.

use crate::clock::{Reading, SampleClock};
use crate::error::{SensorError, finite, non_negative};
use crate::rng::NoiseRng;
use num_traits::Float;

/// One G (m/s^2) as the AR.Drone driver converts it (`1 G = 9.81 m/s^2`).
pub const ONE_G_M_S2: f32 = 9.81;

/// Accelerometer parameters. Axes are the body axes (x forward, y left, z up).
///
/// The instrument measures specific force `f = a - g_vec` in the body frame (m/s^2 or G):
/// level and at rest it reads `z = +1 G`; in free fall it reads 0.
/// Output: `y = clamp(quantise(f + b + n))` with bias b and white noise n (G).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerometerConfig {
    /// Sample rate (Hz), finite, > 0.
    pub rate_hz: f32,
    /// Bias per axis (G), finite.
    pub bias_g: [f32; 3],
    /// White-noise standard deviation per axis (G), finite, >= 0.
    pub noise_std_g: [f32; 3],
    /// Full-scale range (G): outputs saturate at +/- this value. `None`: no saturation.
    pub range_g: Option<f32>,
    /// Quantisation step (G per count). `None`: continuous output. With a range, the top code
    /// is `range - lsb` (two's complement converter: -2^(b-1) .. 2^(b-1) - 1 counts).
    pub lsb_g: Option<f32>,
}

impl AccelerometerConfig {
    /// The AR.Drone's 10-bit +/-2 G part at the driver's 200 Hz: lsb = 4 G / 1024 counts
    /// (0.0039 G), no bias, and white noise of 0.004 G per axis. The thesis identifies no
    /// accelerometer noise (section 3.3 does not use it); 0.004 G, about one count, is an
    /// assumption: identify your own with [`crate::noise_stats`].
    pub fn ardrone() -> Self {
        Self {
            rate_hz: 200.0,
            bias_g: [0.0; 3],
            noise_std_g: [0.004; 3],
            range_g: Some(2.0),
            lsb_g: Some(4.0 / 1024.0),
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(SensorError::InvalidRate);
        }
        self.bias_g.iter().try_for_each(|&b| finite(b, "bias_g"))?;
        self.noise_std_g
            .iter()
            .try_for_each(|&s| non_negative(s, "noise_std_g"))?;
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if self.range_g.is_some_and(|r| !positive(r)) {
            return Err(SensorError::InvalidParameter { name: "range_g" });
        }
        if self.lsb_g.is_some_and(|l| !positive(l)) {
            return Err(SensorError::InvalidParameter { name: "lsb_g" });
        }
        Ok(())
    }
}

/// A reading: specific force in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerometerReading {
    /// Specific force (G), body x, y, z.
    pub specific_force_g: [f32; 3],
}

impl AccelerometerReading {
    /// The same reading in m/s^2 (`G * ONE_G_M_S2`, [`ONE_G_M_S2`] = 9.81 m/s^2).
    ///
    /// # Example
    /// ```
    /// let r = quad_sensors::AccelerometerReading { specific_force_g: [0.0, -0.5, 1.0] };
    /// approx::assert_relative_eq!(r.specific_force_m_s2()[1], -4.905);
    /// approx::assert_relative_eq!(r.specific_force_m_s2()[2], 9.81);
    /// ```
    pub fn specific_force_m_s2(&self) -> [f32; 3] {
        self.specific_force_g.map(|g| g * ONE_G_M_S2)
    }
}

/// The accelerometer model.
///
/// # Example
/// ```
/// use quad_sensors::{Accelerometer, AccelerometerConfig, ONE_G_M_S2};
/// let mut acc = Accelerometer::new(AccelerometerConfig::ardrone(), 3).unwrap();
/// // Level, at rest: specific force is +g along body z.
/// let r = acc.sample(0.0, [0.0, 0.0, ONE_G_M_S2]).unwrap().value().unwrap();
/// approx::assert_abs_diff_eq!(r.specific_force_g[2], 1.0, epsilon = 0.03);
/// // Quantised to 1/256 G.
/// let counts = r.specific_force_g[2] * 256.0;
/// approx::assert_abs_diff_eq!(counts, counts.round(), epsilon = 1e-3);
/// ```
#[derive(Clone, Debug)]
pub struct Accelerometer {
    config: AccelerometerConfig,
    clock: SampleClock,
    rng: NoiseRng,
}

const ACCEL_STREAM: u64 = 0x0061_6363_656c;

impl Accelerometer {
    /// An accelerometer with `config`, its noise drawn from `seed`.
    pub fn new(config: AccelerometerConfig, seed: u64) -> Result<Self, SensorError> {
        config.validate()?;
        Ok(Self {
            config,
            clock: SampleClock::new(config.rate_hz)?,
            rng: NoiseRng::new(seed, ACCEL_STREAM),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &AccelerometerConfig {
        &self.config
    }

    /// Samples at `t_s` (s) with the true specific force in the body frame (m/s^2; see
    /// [`AccelerometerConfig`]). Errors (state unchanged) on non-finite input or time going
    /// backwards.
    pub fn sample(
        &mut self,
        t_s: f64,
        specific_force_body_m_s2: [f32; 3],
    ) -> Result<Reading<AccelerometerReading>, SensorError> {
        if specific_force_body_m_s2.iter().any(|f| !f.is_finite()) {
            return Err(SensorError::NonFiniteInput);
        }
        if !self.clock.tick(t_s)? {
            return Ok(Reading::NotDue);
        }
        let mut out = [0.0f32; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let n = self.config.noise_std_g[i] * self.rng.standard_normal();
            let mut y = specific_force_body_m_s2[i] / ONE_G_M_S2 + self.config.bias_g[i] + n;
            if let Some(r) = self.config.range_g {
                y = y.clamp(-r, r);
            }
            if let Some(l) = self.config.lsb_g {
                y = Float::round(y / l) * l;
                if let Some(r) = self.config.range_g {
                    y = y.min(r - l).max(-r);
                }
            }
            *o = y;
        }
        Ok(Reading::Value(AccelerometerReading {
            specific_force_g: out,
        }))
    }
}

/// The specific force in the body frame (m/s^2) from the earth-frame acceleration and the
/// attitude: `f_B = R^T (a_E - g_E)`, with `g_E = (0, 0, -g)` (earth z up, g =
/// [`quad_dynamics::GRAVITY_M_S2`]) and R the body-to-earth ZYX rotation of equation 2.6
/// ([`quad_dynamics::EulerAngles::rotation_matrix`]).
///
/// This is what the accelerometer measures: level at rest `(0, 0, +g)`; in free fall
/// (`a_E = g_E`) zero, whatever the attitude. Valid for any finite angles and accelerations.
///
/// # Example
/// ```
/// use quad_dynamics::EulerAngles;
/// use quad_sensors::specific_force_body;
/// let g = quad_dynamics::GRAVITY_M_S2;
/// // Hovering level: the instrument reads +g along body z.
/// let f = specific_force_body([0.0, 0.0, 0.0], &EulerAngles::new(0.0, 0.0, 0.0));
/// approx::assert_abs_diff_eq!(f[2], g, epsilon = 1e-12);
/// // Free fall, tilted: nothing.
/// let f = specific_force_body([0.0, 0.0, -g], &EulerAngles::new(0.4, -0.3, 1.0));
/// approx::assert_abs_diff_eq!(f[0], 0.0, epsilon = 1e-12);
/// approx::assert_abs_diff_eq!(f[2], 0.0, epsilon = 1e-12);
/// // At rest, pitched nose down (theta > 0): body x points below the horizon, so the
/// // upward reaction to gravity reads negative on it, f_x = -g sin(theta).
/// let f = specific_force_body([0.0, 0.0, 0.0], &EulerAngles::new(0.0, 0.2, 0.0));
/// approx::assert_abs_diff_eq!(f[0], -g * 0.2f64.sin(), epsilon = 1e-12);
/// ```
pub fn specific_force_body(
    accel_earth_m_s2: [f64; 3],
    attitude: &quad_dynamics::EulerAngles<f64>,
) -> [f64; 3] {
    let r = attitude.rotation_matrix();
    let v = [
        accel_earth_m_s2[0],
        accel_earth_m_s2[1],
        accel_earth_m_s2[2] + quad_dynamics::GRAVITY_M_S2,
    ];
    let mut f = [0.0f64; 3];
    for (i, fi) in f.iter_mut().enumerate() {
        // (R^T v)_i = sum_j R_ji v_j
        *fi = (0..3).map(|j| r[(j, i)] * v[j]).sum();
    }
    f
}
