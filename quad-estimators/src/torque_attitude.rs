//! Roll and pitch from the input torque (thesis chapter 7: "Local Kalman Filter and
//! Complementary Filter could have been used not based on accelerometers readings, but on the
//! net angular acceleration from input torque and air resistance torque"), corrected by the
//! gyro and, weakly, by the accelerometer.
//!
//! The gyro-and-accelerometer filters of chapter 4 integrate the gyro's noise and correct it
//! toward the accelerometer's tilt, which on a quadrotor is wrong whenever drag acts (the
//! accelerometer reads the drag, not the tilt: section 4.2 and Leishman et al. 2014). Here the
//! angular acceleration the motors and the air produce, `(tau_motors + tau_air) / J`, which
//! the caller computes from the commanded rotor speeds and its identified torque model, drives
//! the prediction; the gyro corrects the rate and the accelerometer only the slow drift.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use crate::error::{EstimatorError, check_dt, check_input, check_meas};
use crate::kalman::Kalman;

/// Largest modelled angular acceleration accepted, rad/s^2 (far beyond any motor torque of a
/// small quadrotor).
const MAX_ANGULAR_ACCELERATION_RAD_S2: f32 = 1.0e4;
/// Largest gyro rate and accelerometer angle accepted (rad/s, rad): the flight controller's
/// gyro limit, and angles beyond which the small-angle model means nothing.
const MAX_RATE_RAD_S: f32 = 100.0;
const MAX_ANGLE_RAD: f32 = 1.6;

/// Noise numbers of the torque-model attitude filters (SI, per body axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueAttitudeConfig {
    /// Gyro white noise per sample, rad/s, in (0, 10].
    pub gyro_noise_std_rad_s: f32,
    /// Error of the accelerometer's tilt as an angle measurement, rad, in (0, 10]: large,
    /// because drag and manoeuvres tilt the specific force away from the vertical.
    pub accel_angle_noise_std_rad: f32,
    /// Error of the modelled angular acceleration (unmodelled torque, motor lag), as white
    /// noise of density rad/s^2 per sqrt(Hz), in [0, 1e3].
    pub angular_acceleration_std: f32,
    /// Gyro-bias random walk, rad/s per sqrt(s), in [0, 10].
    pub gyro_bias_process_std: f32,
    /// Accelerometer white noise per axis, m/s^2, in (0, 100]: for the drag reading
    /// ([`TorqueAttitudeSample::drag`]).
    pub accel_noise_std_m_s2: f32,
    /// What the air-velocity model misses (gusts), m/s per sqrt(s), in [0, 100].
    pub air_velocity_process_std: f32,
    /// Initial standard deviations of the angle (rad), the rate (rad/s), the gyro bias
    /// (rad/s) and the air velocity (m/s), [0, 10].
    pub initial_std: [f32; 4],
}

impl Default for TorqueAttitudeConfig {
    /// The gyro's 0.005 rad/s per sample (quad-sensors' thesis gyro at 200 Hz is of this
    /// order); the accelerometer's angle trusted to 1 rad only, because a quadrotor's
    /// accelerometer does not see a held tilt (its specific force stays along body z: 4.2 and
    /// the errata), so it may only remove a slow drift; the model to 0.3 rad/s^2 per sqrt(Hz);
    /// a slowly wandering gyro bias of up to 0.1 rad/s to begin with.
    fn default() -> Self {
        Self {
            gyro_noise_std_rad_s: 0.005,
            accel_angle_noise_std_rad: 1.0,
            angular_acceleration_std: 0.3,
            gyro_bias_process_std: 0.001,
            accel_noise_std_m_s2: 0.04,
            air_velocity_process_std: 0.1,
            initial_std: [0.1, 0.1, 0.1, 1.0],
        }
    }
}

impl TorqueAttitudeConfig {
    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        let within = |x: f32, lo_open: bool, hi: f32, name| {
            let lo_ok = if lo_open { x > 0.0 } else { x >= 0.0 };
            if x.is_finite() && lo_ok && x <= hi {
                Ok(())
            } else {
                Err(EstimatorError::InvalidParameter { name })
            }
        };
        within(
            self.gyro_noise_std_rad_s,
            true,
            10.0,
            "gyro_noise_std_rad_s",
        )?;
        within(
            self.accel_angle_noise_std_rad,
            true,
            10.0,
            "accel_angle_noise_std_rad",
        )?;
        within(
            self.angular_acceleration_std,
            false,
            1e3,
            "angular_acceleration_std",
        )?;
        within(
            self.gyro_bias_process_std,
            false,
            10.0,
            "gyro_bias_process_std",
        )?;
        within(
            self.accel_noise_std_m_s2,
            true,
            100.0,
            "accel_noise_std_m_s2",
        )?;
        within(
            self.air_velocity_process_std,
            false,
            100.0,
            "air_velocity_process_std",
        )?;
        for s in self.initial_std {
            within(s, false, 10.0, "initial_std")?;
        }
        Ok(())
    }
}

/// One sample for the torque-model attitude filters, roll and pitch axes (body x, y).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TorqueAttitudeSample {
    /// Modelled angular acceleration about body x and y, rad/s^2:
    /// `(tau_motors + tau_air) / J` from the commanded rotor speeds.
    pub angular_acceleration_rad_s2: [f32; 2],
    /// Gyro roll and pitch rates, rad/s.
    pub gyro_rad_s: [f32; 2],
    /// The accelerometer's roll and pitch (e.g. [`AccelTilt`](crate::AccelTilt)), rad, when it
    /// has one (`None` in free fall).
    pub accel_angle_rad: Option<[f32; 2]>,
    /// The accelerometer as a drag sensor, for [`TorqueAttitudeKalman`] (the complementary
    /// form ignores it): when given, the filter carries the air velocity along each axis,
    /// driven by the tilt's share of gravity and measured by the drag.
    pub drag: Option<DragReading>,
    /// Time since the previous sample, s.
    pub dt_s: f32,
}

/// The accelerometer's body x and y (specific force, m/s^2) and the drag rate
/// `k = (mu / m) sum(omega_i)` (1/s, in [0, 100]) of the same sample: `a = -k v_air`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DragReading {
    /// Specific force along body x and y, m/s^2.
    pub accel_xy_m_s2: [f32; 2],
    /// Drag rate, 1/s.
    pub drag_rate_per_s: f32,
}

fn check(s: &TorqueAttitudeSample) -> Result<(), EstimatorError> {
    check_dt(s.dt_s)?;
    for a in s.angular_acceleration_rad_s2 {
        check_input(a)?;
        if a.abs() > MAX_ANGULAR_ACCELERATION_RAD_S2 {
            return Err(EstimatorError::InputOutOfRange);
        }
    }
    for w in s.gyro_rad_s {
        check_meas(w)?;
        if w.abs() > MAX_RATE_RAD_S {
            return Err(EstimatorError::MeasurementOutOfRange);
        }
    }
    for a in s.accel_angle_rad.into_iter().flatten() {
        check_meas(a)?;
        if a.abs() > MAX_ANGLE_RAD {
            return Err(EstimatorError::MeasurementOutOfRange);
        }
    }
    if let Some(d) = s.drag {
        for a in d.accel_xy_m_s2 {
            check_meas(a)?;
            if a.abs() > crate::MAX_ACCELERATION_M_S2 {
                return Err(EstimatorError::MeasurementOutOfRange);
            }
        }
        check_input(d.drag_rate_per_s)?;
        if !(0.0..=100.0).contains(&d.drag_rate_per_s) {
            return Err(EstimatorError::InputOutOfRange);
        }
    }
    Ok(())
}

/// Roll and pitch with their rates and the gyro's bias from the input torque, and, with the
/// accelerometer's drag reading, the air velocity that ties them to the accelerometer: one
/// Kalman filter per axis, state `[angle, rate, gyro bias, air velocity]`,
///
/// ```text
/// angle+ = angle + dt rate + dt^2/2 alpha,   rate+ = rate + dt alpha   (alpha modelled)
/// bias+  = bias (random walk)
/// vel+   = exp(-k dt) vel + (1 - exp(-k dt)) / k * (+-g angle)   (pitch: +g, roll: -g;
///          held, a random walk, on a sample without the drag reading, which gives k)
/// Q = s^2 [[dt^3/3, dt^2/2], [dt^2/2, dt]] (white angular-acceleration error of density s),
///     and the bias' and the velocity's random walks
/// gyro = rate + bias + noise
/// accelerometer (drag) = -k vel + noise      (DragReading: x for pitch, y for roll)
/// accelerometer angle = angle + noise        (optional, weak)
/// ```
///
/// The accelerometer of a quadrotor does not see a held tilt (its specific force stays along
/// body z); what it does see is the drag of the velocity the tilt builds up (Leishman et al.
/// 2014), so the drag reading is what fixes the angle here, through the small-angle
/// velocity dynamics; the tilt angle of 4.10, 4.11 may still be given, weakly.
///
/// The torque model is what makes the bias observable at high rate: the gyro's departure from
/// the modelled rate is the bias (the gyro-and-accelerometer Kalman filter of 4.16 can only
/// learn it through the slow, manoeuvre-corrupted accelerometer angle).
///
/// Small-angle, per axis: the body rate about x (y) is taken as the roll (pitch) rate, and the
/// axes are not coupled. The covariance is symmetric by construction and bounded.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_estimators::{TorqueAttitudeConfig, TorqueAttitudeKalman, TorqueAttitudeSample};
/// let mut f = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default()).unwrap();
/// // A constant roll acceleration of 1 rad/s^2 for 0.5 s, the gyro agreeing.
/// for k in 1..=100 {
///     let t = k as f32 * 0.005;
///     f.update(&TorqueAttitudeSample { angular_acceleration_rad_s2: [1.0, 0.0],
///         gyro_rad_s: [t, 0.0], dt_s: 0.005, ..Default::default() }).unwrap();
/// }
/// assert_relative_eq!(f.angles_rad()[0], 0.5 * 0.5 * 0.5, max_relative = 0.02);
/// assert_relative_eq!(f.rates_rad_s()[0], 0.5, max_relative = 0.02);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueAttitudeKalman {
    config: TorqueAttitudeConfig,
    axes: [Kalman<4>; 2],
}

impl TorqueAttitudeKalman {
    /// Level, at rest.
    ///
    /// # Errors
    /// As [`TorqueAttitudeConfig::validate`].
    pub fn new(config: TorqueAttitudeConfig) -> Result<Self, EstimatorError> {
        config.validate()?;
        Ok(Self {
            config,
            axes: [Kalman::new([0.0; 4], config.initial_std); 2],
        })
    }

    /// Roll and pitch, rad.
    pub fn angles_rad(&self) -> [f32; 2] {
        [self.axes[0].x[0], self.axes[1].x[0]]
    }

    /// Roll and pitch rates, rad/s.
    pub fn rates_rad_s(&self) -> [f32; 2] {
        [self.axes[0].x[1], self.axes[1].x[1]]
    }

    /// The gyro bias estimates (roll, pitch), rad/s.
    pub fn gyro_bias_rad_s(&self) -> [f32; 2] {
        [self.axes[0].x[2], self.axes[1].x[2]]
    }

    /// The air velocity the drag reading gives along body y and x (the roll and the pitch
    /// axis' own), m/s; held on samples without [`TorqueAttitudeSample::drag`] (zero if none
    /// has come).
    pub fn air_velocity_m_s(&self) -> [f32; 2] {
        [self.axes[0].x[3], self.axes[1].x[3]]
    }

    /// Covariance of each axis' `[angle, rate, gyro bias, air velocity]`.
    pub fn covariance(&self) -> [[[f32; 4]; 4]; 2] {
        [self.axes[0].covariance(), self.axes[1].covariance()]
    }

    /// One sample: prediction by the modelled angular acceleration, correction by the gyro and
    /// (when given) the accelerometer's angle. Returns roll and pitch, rad.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidTimeStep`]; [`EstimatorError::NonFiniteInput`] /
    /// [`EstimatorError::InputOutOfRange`] for an angular acceleration beyond 1e4 rad/s^2;
    /// [`EstimatorError::NonFiniteMeasurement`] / [`EstimatorError::MeasurementOutOfRange`]
    /// for a gyro rate beyond 100 rad/s or an angle beyond 1.6 rad;
    /// [`EstimatorError::NonFiniteResult`]. Nothing changes on error.
    pub fn update(&mut self, s: &TorqueAttitudeSample) -> Result<[f32; 2], EstimatorError> {
        check(s)?;
        let c = &self.config;
        let dt = s.dt_s;
        let s2 = c.angular_acceleration_std * c.angular_acceleration_std;
        let b2 = c.gyro_bias_process_std * c.gyro_bias_process_std;
        let v2 = c.air_velocity_process_std * c.air_velocity_process_std;
        let q = [
            [s2 * dt * dt * dt / 3.0, s2 * dt * dt / 2.0, 0.0, 0.0],
            [s2 * dt * dt / 2.0, s2 * dt, 0.0, 0.0],
            [0.0, 0.0, b2 * dt, 0.0],
            [0.0, 0.0, 0.0, v2 * dt],
        ];
        let r_gyro = c.gyro_noise_std_rad_s * c.gyro_noise_std_rad_s;
        let r_accel = c.accel_angle_noise_std_rad * c.accel_angle_noise_std_rad;
        let r_drag = c.accel_noise_std_m_s2 * c.accel_noise_std_m_s2;
        let k = s.drag.map_or(0.0, |d| d.drag_rate_per_s);
        // exp(-k dt) and its integral, as the drag velocity filter's.
        let decay = (-k * dt).exp();
        let gain = if k * dt > 1e-6 { (1.0 - decay) / k } else { dt };
        let g = crate::GRAVITY_M_S2;
        let mut next = self.axes;
        for (axis, kf) in next.iter_mut().enumerate() {
            let alpha = s.angular_acceleration_rad_s2[axis];
            // The tilt's share of gravity along the axis' velocity (small angle): a roll
            // accelerates toward body -y, a pitch toward body +x.
            let tilt_gain = if axis == 0 { -g * gain } else { g * gain };
            let with_drag = [
                (0, 0, 1.0),
                (0, 1, dt),
                (1, 1, 1.0),
                (2, 2, 1.0),
                (3, 0, tilt_gain),
                (3, 3, decay),
            ];
            // Without the drag reading there is no drag rate to model the velocity with (an
            // undamped integral of the tilt's gravity would run away): it is held, a random
            // walk, and stays apart from the attitude states.
            let held = [
                (0, 0, 1.0),
                (0, 1, dt),
                (1, 1, 1.0),
                (2, 2, 1.0),
                (3, 3, 1.0),
            ];
            let u = [0.5 * dt * dt * alpha, dt * alpha, 0.0, 0.0];
            // One call per transition, so that each inlines with its entries known.
            if s.drag.is_some() {
                kf.predict(&with_drag, u, q)?;
            } else {
                kf.predict(&held, u, q)?;
            }
            kf.correct(s.gyro_rad_s[axis], &[(1, 1.0), (2, 1.0)], r_gyro)?;
            if let Some(d) = s.drag {
                // Roll's velocity is body y, pitch's body x.
                let a = d.accel_xy_m_s2[1 - axis];
                kf.correct(a, &[(3, -k)], r_drag)?;
            }
            if let Some(a) = s.accel_angle_rad {
                kf.correct(a[axis], &[(0, 1.0)], r_accel)?;
            }
            kf.settle();
        }
        self.axes = next;
        Ok(self.angles_rad())
    }
}

/// The complementary (fixed-gain) form of [`TorqueAttitudeKalman`]. Per axis and sample,
///
/// ```text
/// angle <- angle + dt rate + dt^2/2 alpha;   rate <- rate + dt alpha     (the model)
/// rate  <- rate + g_w (gyro - bias - rate)                               (the gyro)
/// e = accel angle - angle
/// angle <- angle + (dt / tau_angle) e;   bias <- bias - dt e / (tau_angle tau_bias)
/// ```
///
/// with `g_w = dt / (tau_rate + dt)`: the rate follows the model at high frequency and the
/// unbiased gyro below `1 / tau_rate`; the angle integrates it and is pulled toward the
/// accelerometer, and the bias is the integral of that pull (a persistently low angle means
/// the rate, and so the gyro bias, is misjudged). Linearised, the angle and bias errors
/// obey `e' = -e / tau_angle - beta`, `beta' = e / (tau_angle tau_bias)`: natural frequency
/// `1 / sqrt(tau_angle tau_bias)`, damping `sqrt(tau_bias / tau_angle) / 2` (critically damped
/// at `tau_bias = 4 tau_angle`).
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_estimators::{TorqueAttitudeComplementary, TorqueAttitudeSample};
/// let mut f = TorqueAttitudeComplementary::new(0.02, 1.0, 4.0).unwrap();
/// // Held at 0.1 rad of roll, at rest: the accelerometer's angle wins in the long run.
/// for _ in 0..20_000 {
///     f.update(&TorqueAttitudeSample { accel_angle_rad: Some([0.1, 0.0]), dt_s: 0.005,
///         ..TorqueAttitudeSample::default() }).unwrap();
/// }
/// assert_relative_eq!(f.angles_rad()[0], 0.1, max_relative = 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueAttitudeComplementary {
    rate_time_constant_s: f32,
    angle_time_constant_s: f32,
    bias_time_constant_s: f32,
    angle: [f32; 2],
    rate: [f32; 2],
    bias: [f32; 2],
}

impl TorqueAttitudeComplementary {
    /// Level, at rest, no bias; `rate_time_constant_s` (how long the model alone carries the
    /// rate), `angle_time_constant_s` (how slowly the accelerometer corrects the angle) and
    /// `bias_time_constant_s` (the bias integrator's, see above), each in (0, 1e3] s.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the time constant.
    pub fn new(
        rate_time_constant_s: f32,
        angle_time_constant_s: f32,
        bias_time_constant_s: f32,
    ) -> Result<Self, EstimatorError> {
        let ok = |t: f32| t.is_finite() && t > 0.0 && t <= 1e3;
        if !ok(rate_time_constant_s) {
            return Err(EstimatorError::InvalidParameter {
                name: "rate_time_constant_s",
            });
        }
        if !ok(angle_time_constant_s) {
            return Err(EstimatorError::InvalidParameter {
                name: "angle_time_constant_s",
            });
        }
        if !ok(bias_time_constant_s) {
            return Err(EstimatorError::InvalidParameter {
                name: "bias_time_constant_s",
            });
        }
        Ok(Self {
            rate_time_constant_s,
            angle_time_constant_s,
            bias_time_constant_s,
            angle: [0.0; 2],
            rate: [0.0; 2],
            bias: [0.0; 2],
        })
    }

    /// Roll and pitch, rad.
    pub fn angles_rad(&self) -> [f32; 2] {
        self.angle
    }

    /// Roll and pitch rates, rad/s.
    pub fn rates_rad_s(&self) -> [f32; 2] {
        self.rate
    }

    /// The gyro bias estimates (roll, pitch), rad/s.
    pub fn gyro_bias_rad_s(&self) -> [f32; 2] {
        self.bias
    }

    /// One sample; returns roll and pitch, rad.
    ///
    /// # Errors
    /// As [`TorqueAttitudeKalman::update`]. Nothing changes on error.
    pub fn update(&mut self, s: &TorqueAttitudeSample) -> Result<[f32; 2], EstimatorError> {
        check(s)?;
        let dt = s.dt_s;
        let g_w = dt / (self.rate_time_constant_s + dt);
        let tau_a = self.angle_time_constant_s;
        let (g_a, g_b) = (dt / tau_a, dt / (tau_a * self.bias_time_constant_s));
        let (mut angle, mut rate, mut bias) = (self.angle, self.rate, self.bias);
        for axis in 0..2 {
            let alpha = s.angular_acceleration_rad_s2[axis];
            let mut a = angle[axis] + dt * rate[axis] + 0.5 * dt * dt * alpha;
            let w = rate[axis] + dt * alpha;
            let w = w + g_w * (s.gyro_rad_s[axis] - bias[axis] - w);
            let mut b = bias[axis];
            if let Some(acc) = s.accel_angle_rad {
                // A step longer than tau_angle would overshoot: at most the whole error.
                let e = acc[axis] - a;
                a += g_a.min(1.0) * e;
                b -= g_b * e;
            }
            angle[axis] = a;
            rate[axis] = w;
            bias[axis] = b;
        }
        // Bounded inputs, but a huge dt times a huge acceleration can still overflow.
        if !angle
            .iter()
            .chain(&rate)
            .chain(&bias)
            .all(|v| v.is_finite())
        {
            return Err(EstimatorError::NonFiniteResult);
        }
        self.angle = angle;
        self.rate = rate;
        self.bias = bias;
        Ok(angle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_pcg::Pcg64;

    /// A roll axis flown at 1 kHz in f64: a torque program of steps (the local loop's kind of
    /// input), the gyro with 0.005 rad/s of noise and a 0.02 rad/s bias, and an accelerometer
    /// angle that is wrong by up to 0.1 rad whenever the axis accelerates (what drag and
    /// manoeuvres do to it). Returns the RMS angle errors of the torque-model Kalman filter,
    /// its complementary form, and a plain gyro-and-accelerometer complementary filter
    /// (0.5 s, the thesis' kind).
    fn roll_axis(seed: u64) -> (f64, f64, f64) {
        let mut rng = Pcg64::seed_from_u64(seed);
        let gyro_noise = Normal::new(0.0, 0.005).unwrap();
        let mut kalman = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default()).unwrap();
        let mut comp = TorqueAttitudeComplementary::new(0.02, 1.0, 4.0).unwrap();
        let mut plain = 0.0f64;
        let (mut angle, mut rate) = (0.0f64, 0.0f64);
        let mut sq = [0.0f64; 3];
        let mut n = 0;
        for i in 0..30_000 {
            let t = i as f64 / 1000.0;
            // +-4 rad/s^2 pulses every second: rolls of a few tenths of a radian.
            let phase = t % 2.0;
            let alpha = match phase {
                p if p < 0.2 || (1.2..1.4).contains(&p) => 4.0,
                p if p < 0.4 || (1.0..1.2).contains(&p) => -4.0,
                _ => -2.0 * rate - 4.0 * angle,
            };
            rate += alpha * 0.001;
            angle += rate * 0.001;
            if i % 5 == 4 {
                let gyro = rate + 0.02 + gyro_noise.sample(&mut rng);
                let accel = angle + 0.1 * (alpha / 4.0).clamp(-1.0, 1.0);
                let s = TorqueAttitudeSample {
                    angular_acceleration_rad_s2: [alpha as f32, 0.0],
                    gyro_rad_s: [gyro as f32, 0.0],
                    accel_angle_rad: Some([accel as f32, 0.0]),
                    drag: None,
                    dt_s: 0.005,
                };
                let k = kalman.update(&s).unwrap()[0];
                let c = comp.update(&s).unwrap()[0];
                let a = 0.5 / (0.5 + 0.005);
                plain = a * (plain + gyro * 0.005) + (1.0 - a) * accel;
                if t > 5.0 {
                    sq[0] += (f64::from(k) - angle).powi(2);
                    sq[1] += (f64::from(c) - angle).powi(2);
                    sq[2] += (plain - angle).powi(2);
                    n += 1;
                }
            }
        }
        let rms = |s: f64| (s / f64::from(n)).sqrt();
        (rms(sq[0]), rms(sq[1]), rms(sq[2]))
    }

    /// With the torque model, the angle error is well below the gyro-and-accelerometer
    /// filter's (issue 17 asks for 30 % below in the simulator; this synthetic axis shows the
    /// mechanism: the plain filter follows the accelerometer's manoeuvre error and the gyro
    /// bias, the model-based ones do not).
    #[test]
    fn the_torque_model_beats_the_gyro_and_accelerometer_filter() {
        for seed in 0..3 {
            let (kalman, comp, plain) = roll_axis(seed);
            assert!(kalman < 0.7 * plain, "seed {seed}: {kalman} vs {plain}");
            assert!(comp < 0.7 * plain, "seed {seed}: {comp} vs {plain}");
        }
    }

    /// Without the drag reading the air velocity is held: held at a tilt it stays zero (it
    /// ran away as an undamped integral of the tilt's gravity before), and the attitude
    /// states, which it never feeds, are unchanged by whatever the velocity does; a drag
    /// reading then moves it.
    #[test]
    fn without_the_drag_reading_the_air_velocity_is_held() {
        let mut f = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default()).unwrap();
        let tilted = TorqueAttitudeSample {
            accel_angle_rad: Some([0.1, -0.05]),
            dt_s: 0.005,
            ..TorqueAttitudeSample::default()
        };
        for _ in 0..400 {
            f.update(&tilted).unwrap();
        }
        assert_eq!(f.air_velocity_m_s(), [0.0, 0.0]);
        assert!(f.angles_rad()[0] > 0.05, "{:?}", f.angles_rad());
        // The attitude block is the same whatever the velocity state holds.
        let mut g = f;
        for axis in &mut g.axes {
            axis.x[3] = 3.0;
        }
        for _ in 0..50 {
            assert_eq!(f.update(&tilted).unwrap(), g.update(&tilted).unwrap());
        }
        assert_eq!(g.air_velocity_m_s(), [3.0, 3.0]);
        let with_drag = TorqueAttitudeSample {
            drag: Some(DragReading {
                accel_xy_m_s2: [0.2, -0.1],
                drag_rate_per_s: 0.46,
            }),
            ..tilted
        };
        f.update(&with_drag).unwrap();
        assert!(f.air_velocity_m_s().iter().all(|v| *v != 0.0));
    }

    #[test]
    fn refuses_bad_samples_and_leaves_state() {
        let mut k = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default()).unwrap();
        let mut c = TorqueAttitudeComplementary::new(0.02, 1.0, 4.0).unwrap();
        let good = TorqueAttitudeSample {
            angular_acceleration_rad_s2: [1.0, -1.0],
            gyro_rad_s: [0.1, 0.0],
            accel_angle_rad: Some([0.01, 0.0]),
            drag: None,
            dt_s: 0.005,
        };
        k.update(&good).unwrap();
        c.update(&good).unwrap();
        let (kb, cb) = (k, c);
        for bad in [
            TorqueAttitudeSample { dt_s: -1.0, ..good },
            TorqueAttitudeSample {
                gyro_rad_s: [f32::NAN, 0.0],
                ..good
            },
            TorqueAttitudeSample {
                accel_angle_rad: Some([2.0, 0.0]),
                ..good
            },
            TorqueAttitudeSample {
                angular_acceleration_rad_s2: [1e6, 0.0],
                ..good
            },
        ] {
            assert!(k.update(&bad).is_err());
            assert!(c.update(&bad).is_err());
            assert_eq!((k, c), (kb, cb));
        }
        assert_eq!(
            TorqueAttitudeComplementary::new(0.0, 1.0, 1.0),
            Err(EstimatorError::InvalidParameter {
                name: "rate_time_constant_s"
            })
        );
    }
}
