//! Horizontal velocity from rotor drag (thesis chapter 7; Leishman, Macdonald, Beard, McLain,
//! "Quadrotors and accelerometers", IEEE Control Systems 2014; Bristeau, Callou, Vissiere,
//! Petit, IFAC 2011), and the wind with the position when camera fixes come.
//!
//! A quadrotor's accelerometer does not see its tilt (the thesis' 4.2 assumes it does): it
//! measures the specific force, which along body x and y is only the rotor drag,
//! `a_x = -k u`, `a_y = -k v`, with `k = (mu / m) sum(omega_i)` and `(u, v)` the body-frame
//! velocity relative to the air. So the accelerometer's x and y measure the air-relative
//! velocity directly, with no integration to drift.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use crate::error::{
    EstimatorError, check_acceleration, check_dt, check_input, check_position_fix, check_positive,
};
use crate::kalman::Kalman2;
use crate::position_complementary::GRAVITY_M_S2;

/// Largest rotor-speed sum accepted, rad/s (four rotors far beyond any motor's top speed).
const MAX_ROTOR_SPEED_SUM_RAD_S: f32 = 1.0e5;
/// Largest body rate accepted, rad/s (the flight controller's gyro limit).
const MAX_BODY_RATE_RAD_S: f32 = 100.0;
/// Largest tilt accepted, rad: the body z must point up for the vertical speed to give `w`.
const MAX_TILT_RAD: f32 = 1.4;

/// Noise and model numbers of a [`DragVelocityFilter`] (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragVelocityConfig {
    /// `mu / m`: the drag rate per rad/s of summed rotor speed, 1/s per rad/s, in (0, 1e-2].
    /// Default: 0.2 N s/m of drag at the AR.Drone's hover (0.4305 kg, four rotors at
    /// 3054.4 rad/s), quad-dynamics' `AirResistance::ar_drone_estimate`; identify your own
    /// with quad-sim's `ident` from a flight log.
    pub drag_per_rotor_speed: f32,
    /// Accelerometer white noise per axis, m/s^2, in (0, 100].
    pub accel_noise_std_m_s2: f32,
    /// Velocity random walk the model misses (gusts, model error), m/s per sqrt(s), [0, 100].
    pub velocity_process_std: f32,
    /// Accelerometer-bias random walk, m/s^2 per sqrt(s), in [0, 100].
    pub bias_process_std: f32,
    /// Initial standard deviations of the velocity (m/s) and the bias (m/s^2), [0, 1e3].
    pub initial_std: [f32; 2],
}

impl Default for DragVelocityConfig {
    fn default() -> Self {
        Self {
            drag_per_rotor_speed: 0.2 / 0.4305 / (4.0 * 3054.4),
            // 0.004 G: the accelerometer model's white noise (quad-sensors).
            accel_noise_std_m_s2: 0.004 * GRAVITY_M_S2,
            // The drag reading measures the velocity directly; the model's share (the tilt's
            // gravity) is only as good as the attitude estimate, so it is trusted little.
            velocity_process_std: 1.0,
            // A calibrated accelerometer (the AR.Drone's flat trim on the ground): its bias
            // is learned slowly. A faster bias would also take up a steady air speed whenever
            // the attitude estimate is off (a steady wind seen by a high-pass attitude
            // estimate, which decays under a held tilt), and the drag reading would be lost.
            bias_process_std: 0.0005,
            initial_std: [1.0, 0.05],
        }
    }
}

impl DragVelocityConfig {
    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        let within = |x: f32, lo: f32, hi: f32, open: bool, name| {
            let ok = x.is_finite() && x <= hi && if open { x > lo } else { x >= lo };
            if ok {
                Ok(())
            } else {
                Err(EstimatorError::InvalidParameter { name })
            }
        };
        within(
            self.drag_per_rotor_speed,
            0.0,
            1e-2,
            true,
            "drag_per_rotor_speed",
        )?;
        within(
            self.accel_noise_std_m_s2,
            0.0,
            100.0,
            true,
            "accel_noise_std_m_s2",
        )?;
        within(
            self.velocity_process_std,
            0.0,
            100.0,
            false,
            "velocity_process_std",
        )?;
        within(self.bias_process_std, 0.0, 100.0, false, "bias_process_std")?;
        for s in self.initial_std {
            within(s, 0.0, 1e3, false, "initial_std")?;
        }
        Ok(())
    }
}

/// One sample for the [`DragVelocityFilter`] (SI; body x forward, y left, z up; ZYX angles).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DragSample {
    /// Accelerometer (specific force), body frame, m/s^2 (level at rest: `[0, 0, 9.81]`).
    pub accel_m_s2: [f32; 3],
    /// Roll and pitch, rad (from the attitude filter), each within 1.4 rad.
    pub roll_pitch_rad: [f32; 2],
    /// Body rates p, q, r, rad/s.
    pub body_rate_rad_s: [f32; 3],
    /// Earth-frame vertical speed, m/s (from the height filter).
    pub vertical_speed_m_s: f32,
    /// Sum of the four rotor speeds, rad/s: of the command in force while the accelerometer
    /// sampled (the last one sent), not of one computed from this sample, which the rotors turn
    /// at only afterwards; a sample early, each command change enters the drag reading `k u`
    /// and, in a steady air speed, the bias state.
    pub rotor_speed_sum_rad_s: f32,
    /// Time since the previous sample, s.
    pub dt_s: f32,
}

/// The air-relative horizontal velocity in the body frame from the accelerometer's drag
/// reading, and the accelerometer's x and y bias: one two-state Kalman filter per body axis.
///
/// Model per axis (x shown; y alike with `-g cos(theta) sin(phi)` and `p w - r u`):
///
/// ```text
/// u' = -k u + g sin(theta) + (r v - q w)       k = (mu / m) sum(omega_i)
/// b' = 0 (random walk)
/// a_x = -k u + b + noise                       (the accelerometer, specific force)
/// ```
///
/// from `V' = a_spec + R^T g - Omega x V` in the body frame, z up (positive pitch is nose
/// down: gravity pushes forward). The prediction is exact for a constant `k` and inputs over
/// the step (`exp(-k dt)`); the cross-axis terms use the previous estimate and `w`, the body z
/// velocity that gives the measured vertical speed. The bias state also takes up a steady
/// error of the attitude estimate, which looks the same to the accelerometer.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_estimators::{DragSample, DragVelocityConfig, DragVelocityFilter};
/// let config = DragVelocityConfig::default();
/// let mut f = DragVelocityFilter::new(config).unwrap();
/// // Cruising forward at 1 m/s through still air at hover thrust: the pitch whose gravity
/// // share balances the drag, and the accelerometer reads the drag alone.
/// let sum = 4.0 * 3054.4;
/// let k = config.drag_per_rotor_speed * sum;
/// let pitch = (k * 1.0 / 9.81).asin();
/// let s = DragSample { accel_m_s2: [-k * 1.0, 0.0, 9.81], roll_pitch_rad: [0.0, pitch],
///                      rotor_speed_sum_rad_s: sum, dt_s: 0.005, ..DragSample::default() };
/// for _ in 0..400 {
///     f.update(&s).unwrap();
/// }
/// assert_relative_eq!(f.air_velocity_body_m_s()[0], 1.0, epsilon = 0.05);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragVelocityFilter {
    config: DragVelocityConfig,
    axes: [Kalman2; 2],
}

impl DragVelocityFilter {
    /// At rest, no bias, the configured initial uncertainty.
    ///
    /// # Errors
    /// As [`DragVelocityConfig::validate`].
    pub fn new(config: DragVelocityConfig) -> Result<Self, EstimatorError> {
        config.validate()?;
        let axis = Kalman2::new([0.0; 2], config.initial_std);
        Ok(Self {
            config,
            axes: [axis; 2],
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DragVelocityConfig {
        &self.config
    }

    /// Body-frame air-relative velocity `(u, v)`, m/s.
    pub fn air_velocity_body_m_s(&self) -> [f32; 2] {
        [self.axes[0].x[0], self.axes[1].x[0]]
    }

    /// The accelerometer bias estimate, body x and y, m/s^2.
    pub fn accel_bias_m_s2(&self) -> [f32; 2] {
        [self.axes[0].x[1], self.axes[1].x[1]]
    }

    /// Covariance of each axis' `[velocity, bias]`, symmetric and bounded.
    pub fn covariance(&self) -> [[[f32; 2]; 2]; 2] {
        [self.axes[0].covariance(), self.axes[1].covariance()]
    }

    /// The air-relative velocity in the earth frame (x, y), m/s, at yaw `yaw_rad` and the
    /// sample's roll, pitch and vertical speed: the body velocity `(u, v, w)` rotated by
    /// `R(roll, pitch, yaw)`, with `w` the body z velocity that gives the vertical speed.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`] or [`EstimatorError::InputOutOfRange`] for the angles
    /// or vertical speed.
    pub fn air_velocity_earth_m_s(
        &self,
        roll_pitch_rad: [f32; 2],
        yaw_rad: f32,
        vertical_speed_m_s: f32,
    ) -> Result<[f32; 2], EstimatorError> {
        check_attitude(roll_pitch_rad)?;
        check_input(yaw_rad)?;
        check_acceleration(vertical_speed_m_s)?;
        let [u, v] = self.air_velocity_body_m_s();
        let r = rotation(roll_pitch_rad, yaw_rad);
        let w = body_vertical(r[2], u, v, vertical_speed_m_s);
        Ok([
            r[0][0] * u + r[0][1] * v + r[0][2] * w,
            r[1][0] * u + r[1][1] * v + r[1][2] * w,
        ])
    }

    /// One sample: prediction over `dt_s` and the correction with the accelerometer's x and y.
    /// Returns the body-frame air-relative velocity, m/s.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidTimeStep`]; [`EstimatorError::NonFiniteInput`] /
    /// [`EstimatorError::InputOutOfRange`] for an angle beyond 1.4 rad, a body rate beyond
    /// 100 rad/s, a vertical speed or acceleration beyond
    /// [`MAX_ACCELERATION_M_S2`](crate::MAX_ACCELERATION_M_S2), a rotor-speed sum outside
    /// `[0, 1e5]` rad/s; [`EstimatorError::NonFiniteResult`]. Nothing changes on error.
    pub fn update(&mut self, s: &DragSample) -> Result<[f32; 2], EstimatorError> {
        check_dt(s.dt_s)?;
        check_attitude(s.roll_pitch_rad)?;
        for &a in &s.accel_m_s2 {
            check_acceleration(a)?;
        }
        check_acceleration(s.vertical_speed_m_s)?;
        for &w in &s.body_rate_rad_s {
            check_input(w)?;
            if w.abs() > MAX_BODY_RATE_RAD_S {
                return Err(EstimatorError::InputOutOfRange);
            }
        }
        check_input(s.rotor_speed_sum_rad_s)?;
        if !(0.0..=MAX_ROTOR_SPEED_SUM_RAD_S).contains(&s.rotor_speed_sum_rad_s) {
            return Err(EstimatorError::InputOutOfRange);
        }
        let c = &self.config;
        let k = c.drag_per_rotor_speed * s.rotor_speed_sum_rad_s;
        let [phi, theta] = s.roll_pitch_rad;
        let [p, q, r] = s.body_rate_rad_s;
        let [u, v] = self.air_velocity_body_m_s();
        // The earth z row of the rotation, which alone gives `w` (yaw does not enter it).
        let (sf, cf) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let up = [-st, ct * sf, ct * cf];
        let w = body_vertical(up, u, v, s.vertical_speed_m_s);
        let g = GRAVITY_M_S2;
        let forcing = [g * st + (r * v - q * w), -g * ct * sf + (p * w - r * u)];
        let dt = s.dt_s;
        // exp(-k dt) and its integral (1 - exp(-k dt)) / k, the latter -> dt as k -> 0.
        let decay = (-k * dt).exp();
        let gain = if k * dt > 1e-6 { (1.0 - decay) / k } else { dt };
        let q_noise = [
            c.velocity_process_std * c.velocity_process_std * dt,
            c.bias_process_std * c.bias_process_std * dt,
        ];
        let noise = c.accel_noise_std_m_s2 * c.accel_noise_std_m_s2;
        let mut next = self.axes;
        for (axis, kf) in next.iter_mut().enumerate() {
            kf.predict([decay, 0.0], [gain * forcing[axis], 0.0], q_noise)?;
            kf.correct(s.accel_m_s2[axis], [-k, 1.0], noise)?;
        }
        self.axes = next;
        Ok(self.air_velocity_body_m_s())
    }
}

/// `|angle| <= 1.4 rad`, finite.
fn check_attitude(angles: [f32; 2]) -> Result<(), EstimatorError> {
    for a in angles {
        check_input(a)?;
        if a.abs() > MAX_TILT_RAD {
            return Err(EstimatorError::InputOutOfRange);
        }
    }
    Ok(())
}

/// Rows of `R = Rz(yaw) Ry(pitch) Rx(roll)` (body to earth, as quad-dynamics'
/// `EulerAngles::rotation_matrix`).
fn rotation([phi, theta]: [f32; 2], psi: f32) -> [[f32; 3]; 3] {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

/// The body z velocity `w` that, with `(u, v)`, gives the earth vertical speed `vz`
/// (`vz = R[2] . (u, v, w)`, `up` the rotation's row `R[2]`;
/// `R[2][2] = cos(theta) cos(phi) >= cos(1.4)^2 > 0`).
fn body_vertical(up: [f32; 3], u: f32, v: f32, vz: f32) -> f32 {
    (vz - up[0] * u - up[1] * v) / up[2]
}

/// Noise numbers of a [`WindPositionFilter`] (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindPositionConfig {
    /// Camera fix noise, m, in (0, 100] (the Kinect's measured 0.026 m: thesis Table 3.2).
    pub fix_noise_std_m: f32,
    /// The error of the air-velocity input, as a random walk of the position, m per sqrt(s),
    /// in [0, 100].
    pub position_process_std: f32,
    /// Wind random walk, m/s per sqrt(s), in [0, 100].
    pub wind_process_std: f32,
    /// Initial standard deviations of the position (m) and the wind (m/s), [0, 1e3].
    pub initial_std: [f32; 2],
}

impl Default for WindPositionConfig {
    fn default() -> Self {
        Self {
            fix_noise_std_m: 0.026,
            position_process_std: 0.05,
            wind_process_std: 0.02,
            initial_std: [1.0, 2.0],
        }
    }
}

/// Earth-frame horizontal position and wind: the ground velocity is the air-relative velocity
/// (from a [`DragVelocityFilter`], which drag alone can see) plus the wind, and the camera
/// fixes the position. One two-state Kalman filter per earth axis:
///
/// ```text
/// x' = v_air + w_x,   w_x' = 0 (random walk),   fix = x + noise
/// ```
///
/// Between fixes the position runs on the air velocity and the held wind; through a camera
/// outage the ground velocity stays `v_air + w`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_estimators::{WindPositionConfig, WindPositionFilter};
/// let mut f = WindPositionFilter::new(WindPositionConfig::default()).unwrap();
/// // Hovering still in the air, drifting with a 2 m/s wind along x: fixes at 30 Hz show it.
/// for k in 1..=600 {
///     let t = k as f32 / 30.0;
///     f.predict([0.0, 0.0], 1.0 / 30.0).unwrap();
///     f.correct([2.0 * t, 0.0]).unwrap();
/// }
/// assert_relative_eq!(f.wind_m_s()[0], 2.0, epsilon = 0.05);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindPositionFilter {
    config: WindPositionConfig,
    axes: [Kalman2; 2],
}

impl WindPositionFilter {
    /// At the origin, no wind, the configured initial uncertainty.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the field out of range.
    pub fn new(config: WindPositionConfig) -> Result<Self, EstimatorError> {
        let within = |x: f32, hi: f32, name| {
            if x.is_finite() && (0.0..=hi).contains(&x) {
                Ok(())
            } else {
                Err(EstimatorError::InvalidParameter { name })
            }
        };
        check_positive(config.fix_noise_std_m, "fix_noise_std_m")?;
        within(config.fix_noise_std_m, 100.0, "fix_noise_std_m")?;
        within(config.position_process_std, 100.0, "position_process_std")?;
        within(config.wind_process_std, 100.0, "wind_process_std")?;
        for s in config.initial_std {
            within(s, 1e3, "initial_std")?;
        }
        let axis = Kalman2::new([0.0; 2], config.initial_std);
        Ok(Self {
            config,
            axes: [axis; 2],
        })
    }

    /// Position (earth x, y), m.
    pub fn position_m(&self) -> [f32; 2] {
        [self.axes[0].x[0], self.axes[1].x[0]]
    }

    /// Wind (earth x, y), m/s.
    pub fn wind_m_s(&self) -> [f32; 2] {
        [self.axes[0].x[1], self.axes[1].x[1]]
    }

    /// Ground velocity from an air-relative velocity: `v_air + wind`, m/s.
    pub fn ground_velocity_m_s(&self, air_velocity_m_s: [f32; 2]) -> [f32; 2] {
        let w = self.wind_m_s();
        [air_velocity_m_s[0] + w[0], air_velocity_m_s[1] + w[1]]
    }

    /// Covariance of each axis' `[position, wind]`, symmetric and bounded.
    pub fn covariance(&self) -> [[[f32; 2]; 2]; 2] {
        [self.axes[0].covariance(), self.axes[1].covariance()]
    }

    /// Prediction over `dt_s` with the earth-frame air-relative velocity (m/s).
    ///
    /// # Errors
    /// [`EstimatorError::InvalidTimeStep`], [`EstimatorError::NonFiniteInput`],
    /// [`EstimatorError::InputOutOfRange`] (a velocity beyond
    /// [`MAX_ACCELERATION_M_S2`](crate::MAX_ACCELERATION_M_S2) in m/s),
    /// [`EstimatorError::NonFiniteResult`]; nothing changes on error.
    pub fn predict(
        &mut self,
        air_velocity_m_s: [f32; 2],
        dt_s: f32,
    ) -> Result<[f32; 2], EstimatorError> {
        check_dt(dt_s)?;
        for &v in &air_velocity_m_s {
            check_acceleration(v)?;
        }
        let c = &self.config;
        let q = [
            c.position_process_std * c.position_process_std * dt_s,
            c.wind_process_std * c.wind_process_std * dt_s,
        ];
        let mut next = self.axes;
        for (axis, kf) in next.iter_mut().enumerate() {
            kf.predict([1.0, dt_s], [air_velocity_m_s[axis] * dt_s, 0.0], q)?;
        }
        self.axes = next;
        Ok(self.position_m())
    }

    /// Correction with a camera fix (earth x, y), m.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::MeasurementOutOfRange`]
    /// (beyond [`MAX_POSITION_FIX_M`](crate::MAX_POSITION_FIX_M)),
    /// [`EstimatorError::NonFiniteResult`]; nothing changes on error.
    pub fn correct(&mut self, fix_m: [f32; 2]) -> Result<[f32; 2], EstimatorError> {
        for &z in &fix_m {
            check_position_fix(z)?;
        }
        let r = self.config.fix_noise_std_m * self.config.fix_noise_std_m;
        let mut next = self.axes;
        for (axis, kf) in next.iter_mut().enumerate() {
            kf.correct(fix_m[axis], [1.0, 0.0], r)?;
        }
        self.axes = next;
        Ok(self.position_m())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_pcg::Pcg64;

    /// The contract model flown at 1 kHz in f64 (body frame, level-ish manoeuvres, still air),
    /// the filter fed at 200 Hz with the accelerometer's drag reading plus 0.004 G of noise and
    /// a constant bias; returns the velocity RMS error over the last `tail_s` and the final
    /// bias estimate error.
    fn fly(seconds: f64, bias: [f32; 2], seed: u64) -> (f32, f32, [f32; 2]) {
        // The bias learned as fast as a correct attitude allows (the default assumes a
        // calibrated accelerometer and learns it slowly, see its docs).
        let config = DragVelocityConfig {
            bias_process_std: 0.002,
            initial_std: [1.0, 0.3],
            ..DragVelocityConfig::default()
        };
        let mut f = DragVelocityFilter::new(config).unwrap();
        let mut rng = Pcg64::seed_from_u64(seed);
        let noise = Normal::new(0.0, f64::from(config.accel_noise_std_m_s2)).unwrap();
        let sum = 4.0 * 3054.4f64;
        let k = f64::from(config.drag_per_rotor_speed) * sum;
        let g = f64::from(GRAVITY_M_S2);
        let (mut u, mut v) = (0.0f64, 0.0f64);
        let (mut sq, mut n, mut sq_first, mut n_first) = (0.0f64, 0, 0.0f64, 0);
        let steps = (seconds * 1000.0) as usize;
        for i in 0..steps {
            let t = i as f64 / 1000.0;
            // Pitch and roll manoeuvres of a few degrees: speeds up to about 1 m/s.
            let theta = 0.04 * (0.3 * t).sin() + 0.02 * (0.11 * t).sin();
            let phi = -0.035 * (0.23 * t + 1.0).sin();
            u += (-k * u + g * theta.sin()) * 0.001;
            v += (-k * v - g * theta.cos() * phi.sin()) * 0.001;
            if i % 5 == 4 {
                let a = [
                    (-k * u + noise.sample(&mut rng)) as f32 + bias[0],
                    (-k * v + noise.sample(&mut rng)) as f32 + bias[1],
                ];
                let est = f
                    .update(&DragSample {
                        accel_m_s2: [a[0], a[1], 9.81],
                        roll_pitch_rad: [phi as f32, theta as f32],
                        rotor_speed_sum_rad_s: sum as f32,
                        dt_s: 0.005,
                        ..DragSample::default()
                    })
                    .unwrap();
                let e2 = (f64::from(est[0]) - u).powi(2) + (f64::from(est[1]) - v).powi(2);
                if t > 10.0 && t <= 20.0 {
                    sq_first += e2;
                    n_first += 1;
                }
                if t > seconds - 10.0 {
                    sq += e2;
                    n += 1;
                }
            }
        }
        let b = f.accel_bias_m_s2();
        (
            (sq_first / f64::from(n_first)).sqrt() as f32,
            (sq / f64::from(n)).sqrt() as f32,
            [b[0] - bias[0], b[1] - bias[1]],
        )
    }

    /// Without any position fix, the drag reading keeps the velocity: RMS error under
    /// 0.15 m/s (issue 17's bound) and not growing (the last 10 s no worse than 1.2 times
    /// an early stretch); the bias is found within 0.01 m/s^2.
    #[test]
    fn velocity_without_fixes_stays_bounded_and_finds_the_bias() {
        for seed in 0..4 {
            let (early, late, bias_error) = fly(120.0, [0.05, -0.03], seed);
            assert!(late < 0.15, "seed {seed}: {late} m/s");
            // Growth is read above the filter's noise floor (a few cm/s here, where two
            // 10 s stretches differ by chance by more than 20 %).
            assert!(
                late <= 1.2 * early.max(0.05),
                "seed {seed}: {early} then {late}"
            );
            for e in bias_error {
                assert!(e.abs() < 0.01, "seed {seed}: bias error {e}");
            }
        }
    }

    #[test]
    fn refuses_bad_input_and_leaves_state() {
        let mut f = DragVelocityFilter::new(DragVelocityConfig::default()).unwrap();
        let good = DragSample {
            accel_m_s2: [0.1, 0.0, 9.81],
            rotor_speed_sum_rad_s: 12000.0,
            dt_s: 0.005,
            ..DragSample::default()
        };
        f.update(&good).unwrap();
        let before = f;
        for bad in [
            DragSample { dt_s: 0.0, ..good },
            DragSample {
                roll_pitch_rad: [1.5, 0.0],
                ..good
            },
            DragSample {
                accel_m_s2: [f32::NAN, 0.0, 9.81],
                ..good
            },
            DragSample {
                rotor_speed_sum_rad_s: -1.0,
                ..good
            },
            DragSample {
                body_rate_rad_s: [0.0, 1e3, 0.0],
                ..good
            },
        ] {
            assert!(f.update(&bad).is_err());
            assert_eq!(f, before);
        }
        let c = DragVelocityConfig {
            drag_per_rotor_speed: 0.0,
            ..DragVelocityConfig::default()
        };
        assert_eq!(
            DragVelocityFilter::new(c),
            Err(EstimatorError::InvalidParameter {
                name: "drag_per_rotor_speed"
            })
        );
    }

    /// The earth-frame air velocity is the body velocity rotated: level, yaw 90 degrees,
    /// forward flight is earth +y.
    #[test]
    fn earth_velocity_rotates_by_yaw() {
        let mut f = DragVelocityFilter::new(DragVelocityConfig::default()).unwrap();
        f.axes[0].x[0] = 1.0;
        let v = f
            .air_velocity_earth_m_s([0.0, 0.0], core::f32::consts::FRAC_PI_2, 0.0)
            .unwrap();
        approx::assert_relative_eq!(v[0], 0.0, epsilon = 1e-6);
        approx::assert_relative_eq!(v[1], 1.0, epsilon = 1e-6);
    }

    /// Issue 17's wind claim on its own: fixes at 30 Hz with the Kinect's 0.026 m noise, an
    /// air-velocity input with 0.05 m/s of noise, a constant 2 m/s wind: within 0.2 m/s in
    /// 20 s (in fact within a few cm/s); then 3 s without fixes drifts under 0.3 m.
    #[test]
    fn wind_from_fixes_then_through_an_outage() {
        let mut f = WindPositionFilter::new(WindPositionConfig::default()).unwrap();
        let mut rng = Pcg64::seed_from_u64(7);
        let fix_noise = Normal::new(0.0f32, 0.026).unwrap();
        let air_noise = Normal::new(0.0f32, 0.05).unwrap();
        let wind = [2.0f32, -0.5];
        let air = |t: f32| [0.5 * (0.4 * t).sin(), 0.3 * (0.25 * t).cos()];
        let dt = 0.005;
        let mut truth = [0.0f32; 2];
        for k in 1..=(20.0 / dt) as usize {
            let t = k as f32 * dt;
            let a = air(t);
            for i in 0..2 {
                truth[i] += (a[i] + wind[i]) * dt;
            }
            let measured = [
                a[0] + air_noise.sample(&mut rng),
                a[1] + air_noise.sample(&mut rng),
            ];
            f.predict(measured, dt).unwrap();
            if k % 7 == 0 {
                // Nearest 200 Hz sample to 30 Hz.
                let fix = [
                    truth[0] + fix_noise.sample(&mut rng),
                    truth[1] + fix_noise.sample(&mut rng),
                ];
                f.correct(fix).unwrap();
            }
        }
        let w = f.wind_m_s();
        assert!(
            (w[0] - wind[0]).abs() < 0.2 && (w[1] - wind[1]).abs() < 0.2,
            "{w:?}"
        );
        for k in 1..=(3.0 / dt) as usize {
            let a = air(20.0 + k as f32 * dt);
            for i in 0..2 {
                truth[i] += (a[i] + wind[i]) * dt;
            }
            f.predict(a, dt).unwrap();
        }
        let p = f.position_m();
        let drift = (p[0] - truth[0]).hypot(p[1] - truth[1]);
        assert!(drift < 0.3, "drift {drift} m");
    }
}
