//! Kalman filter on camera position and velocity (thesis 4.35 to 4.37; section 4.4.3).

use crate::PositionVelocity;
use crate::error::{
    EstimatorError, check_acceleration, check_dt, check_meas, check_non_negative,
    check_position_fix, check_positive, check_result,
};
use num_traits::Float;

/// Linear model of one camera axis: `reading = scale * position + offset_m` (+ noise).
///
/// This is the thesis' Kinect model as its identification (3.10) actually fits it: for X,
/// `X = P - 0.1153 P + 0.297`, i.e. scale `1 - 0.1153`, offset 0.297 m. (Equations 3.4 and 4.36
/// write `p + alpha o`, which is not what 3.10 fits; see the errata.)
///
/// # Example
/// ```
/// use quad_estimators::CameraAxis;
/// let x = CameraAxis::KINECT_X;
/// approx::assert_relative_eq!(x.true_position(x.reading(2.5)), 2.5, max_relative = 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraAxis {
    /// Scale factor (dimensionless), finite, `|scale| >= 1e-3`.
    pub scale: f32,
    /// Offset, m, finite.
    pub offset_m: f32,
}

impl Default for CameraAxis {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl CameraAxis {
    /// A perfect camera.
    pub const IDENTITY: Self = Self {
        scale: 1.0,
        offset_m: 0.0,
    };
    /// The thesis' Kinect X fit (3.10), valid for readings 1.641 m to 3.936 m.
    pub const KINECT_X: Self = Self {
        scale: 1.0 - 0.1153,
        offset_m: 0.297,
    };
    /// The thesis' Kinect Y fit (3.10), valid for readings 2.009 m to 3.837 m.
    pub const KINECT_Y: Self = Self {
        scale: 1.0 + 0.3637,
        offset_m: -1.1203,
    };

    /// Checks the ranges.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] (`scale` or `offset_m`).
    pub fn validate(&self) -> Result<(), EstimatorError> {
        if !(self.scale.is_finite() && Float::abs(self.scale) >= 1e-3) {
            return Err(EstimatorError::InvalidParameter { name: "scale" });
        }
        if !self.offset_m.is_finite() {
            return Err(EstimatorError::InvalidParameter { name: "offset_m" });
        }
        Ok(())
    }

    /// The noise-free reading of a true position (m).
    pub fn reading(&self, position_m: f32) -> f32 {
        self.scale * position_m + self.offset_m
    }

    /// The true position (m) of a reading, inverting the model.
    pub fn true_position(&self, reading_m: f32) -> f32 {
        (reading_m - self.offset_m) / self.scale
    }
}

/// Whether [`PositionKalman::update`] keeps the gain while the covariance stays at its fixed
/// point. Not on the soft-float ABI (the AR.Drones' armel targets: the AR.Drone 1's firmware is
/// short of code space, not of time): there the full update always runs, with the same results.
const STEADY_GAIN: bool = !cfg!(target_abi = "eabi");

/// Configuration of [`PositionKalman`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionKalmanConfig {
    /// Standard deviation of the acceleration disturbance `sigma_a`, m/s², >= 0 (4.37).
    pub accel_noise_std_m_s2: f32,
    /// Standard deviation of the camera reading `sigma_z`, m, > 0 (4.37; the thesis' Kinect:
    /// 0.025 m on X, 0.007 m on Y).
    pub measurement_std_m: f32,
    /// The camera's scale and offset on this axis.
    pub camera: CameraAxis,
    /// Initial position standard deviation, m, >= 0.
    pub initial_position_std_m: f32,
    /// Initial velocity standard deviation, m/s, >= 0.
    pub initial_velocity_std_m_s: f32,
}

impl Default for PositionKalmanConfig {
    /// `sigma_a = 1 m/s²`, `sigma_z = 0.025 m`, identity camera, initial stds 10 m and 1 m/s.
    fn default() -> Self {
        Self {
            accel_noise_std_m_s2: 1.0,
            measurement_std_m: 0.025,
            camera: CameraAxis::IDENTITY,
            initial_position_std_m: 10.0,
            initial_velocity_std_m_s: 1.0,
        }
    }
}

impl PositionKalmanConfig {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        check_non_negative(self.accel_noise_std_m_s2, "accel_noise_std_m_s2")?;
        check_positive(self.measurement_std_m, "measurement_std_m")?;
        self.camera.validate()?;
        check_non_negative(self.initial_position_std_m, "initial_position_std_m")?;
        check_non_negative(self.initial_velocity_std_m_s, "initial_velocity_std_m_s")?;
        Ok(())
    }

    /// `Q = sigma_a² [[dt⁴/4, dt³/2], [dt³/2, dt²]]` (4.37) as `[Q00, Q01, Q11]` (m², m²/s,
    /// m²/s²), for step `dt_s` in s: acceleration white and constant over each step.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::PositionKalmanConfig;
    /// let c = PositionKalmanConfig { accel_noise_std_m_s2: 2.0, ..Default::default() };
    /// let [q00, q01, q11] = c.process_noise(0.1);
    /// approx::assert_relative_eq!(q00, 4.0 * 1e-4 / 4.0, max_relative = 1e-5);
    /// approx::assert_relative_eq!(q01, 4.0 * 1e-3 / 2.0, max_relative = 1e-5);
    /// approx::assert_relative_eq!(q11, 4.0 * 1e-2, max_relative = 1e-5);
    /// ```
    pub fn process_noise(&self, dt_s: f32) -> [f32; 3] {
        let s2 = self.accel_noise_std_m_s2 * self.accel_noise_std_m_s2;
        let g0 = 0.5 * dt_s * dt_s;
        let g1 = dt_s;
        [s2 * g0 * g0, s2 * g0 * g1, s2 * g1 * g1]
    }
}

/// Kalman filter on one earth axis with state `(P, V)` (m, m/s), acceleration input `a`
/// (m/s², earth frame, same axis) and the camera reading as measurement (4.35 to 4.37):
///
/// - predict: `x = F x + B a`, `F = [[1, dt], [0, 1]]`, `B = [dt²/2, dt]^T`, `P = F P F^T + Q`;
/// - update: `z = scale P + offset + v` (the camera model, [`CameraAxis`]), so
///   `H = [scale, 0]`, `y = z - offset - H x`, `S = H P H^T + R`, `K = P H^T / S`; Joseph form.
///
/// The state is the true position, not the camera's biased reading.
///
/// - Large `dt`: the prediction is the model's for any `dt` (variance grows as `dt⁴`), so
///   after a dropped run of fixes the next reading dominates; a step that would overflow is
///   refused ([`EstimatorError::NonFiniteResult`]) and nothing changes.
///
/// # Example
/// ```
/// use quad_estimators::{CameraAxis, PositionKalman, PositionKalmanConfig};
/// let cfg = PositionKalmanConfig { camera: CameraAxis::KINECT_X, ..Default::default() };
/// let mut kf = PositionKalman::with_sample_period(cfg, 1.0 / 30.0).unwrap();
/// for _ in 0..300 {
///     kf.step(CameraAxis::KINECT_X.reading(2.0), 0.0).unwrap();
/// }
/// approx::assert_relative_eq!(kf.estimate().position_m, 2.0, max_relative = 1e-4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionKalman {
    config: PositionKalmanConfig,
    r: f32,
    period_s: f32,
    q_fixed: [f32; 3],
    pos: f32,
    vel: f32,
    p00: f32,
    p01: f32,
    p11: f32,
    /// The gain `[k0, k1]` while the covariance is at its fixed point for `period_s`: a
    /// fixed-period update leaves it as it is, bit for bit, so only the estimate needs
    /// computing (the covariance of a Kalman filter does not depend on the readings).
    steady_gain: Option<[f32; 2]>,
}

impl PositionKalman {
    /// At position 0, velocity 0 and the configured initial covariance, per-call `dt`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] from [`PositionKalmanConfig::validate`].
    pub fn new(config: PositionKalmanConfig) -> Result<Self, EstimatorError> {
        config.validate()?;
        let sp = config.initial_position_std_m;
        let sv = config.initial_velocity_std_m_s;
        Ok(Self {
            config,
            r: config.measurement_std_m * config.measurement_std_m,
            period_s: 0.0,
            q_fixed: [0.0; 3],
            pos: 0.0,
            vel: 0.0,
            p00: sp * sp,
            p01: 0.0,
            p11: sv * sv,
            steady_gain: None,
        })
    }

    /// As [`new`](Self::new), with `Q` precomputed for `sample_period_s`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`].
    pub fn with_sample_period(
        config: PositionKalmanConfig,
        sample_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        let mut f = Self::new(config)?;
        check_positive(sample_period_s, "sample_period_s")?;
        f.period_s = sample_period_s;
        f.q_fixed = config.process_noise(sample_period_s);
        Ok(f)
    }

    /// The configuration.
    pub fn config(&self) -> &PositionKalmanConfig {
        &self.config
    }

    /// The estimate (true position, velocity).
    pub fn estimate(&self) -> PositionVelocity {
        PositionVelocity {
            position_m: self.pos,
            velocity_m_s: self.vel,
        }
    }

    /// Covariance `[[P_pp, P_pv], [P_vp, P_vv]]` (m², m²/s, m²/s²); symmetric.
    pub fn covariance(&self) -> [[f32; 2]; 2] {
        [[self.p00, self.p01], [self.p01, self.p11]]
    }

    /// Sets the estimate and the covariance diagonal (stds), correlation zero.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::InvalidParameter`];
    /// nothing changes on error.
    pub fn reset(
        &mut self,
        estimate: PositionVelocity,
        position_std_m: f32,
        velocity_std_m_s: f32,
    ) -> Result<(), EstimatorError> {
        check_meas(estimate.position_m)?;
        check_meas(estimate.velocity_m_s)?;
        check_non_negative(position_std_m, "position_std_m")?;
        check_non_negative(velocity_std_m_s, "velocity_std_m_s")?;
        self.pos = estimate.position_m;
        self.vel = estimate.velocity_m_s;
        self.p00 = position_std_m * position_std_m;
        self.p01 = 0.0;
        self.p11 = velocity_std_m_s * velocity_std_m_s;
        self.steady_gain = None;
        Ok(())
    }

    /// Predict only (no camera fix) with acceleration `accel_m_s2` over `dt_s`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteInput`], [`EstimatorError::InvalidTimeStep`],
    /// [`EstimatorError::NonFiniteResult`]; nothing changes on error.
    pub fn predict(
        &mut self,
        accel_m_s2: f32,
        dt_s: f32,
    ) -> Result<PositionVelocity, EstimatorError> {
        check_acceleration(accel_m_s2)?;
        check_dt(dt_s)?;
        let next = self.predicted(accel_m_s2, dt_s);
        check_result(&next)?;
        self.store(next);
        Ok(self.estimate())
    }

    /// Measurement update with the camera reading `reading_m` (m, the camera's own, biased,
    /// value).
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::MeasurementOutOfRange`] for
    /// a reading beyond [`MAX_POSITION_FIX_M`](crate::MAX_POSITION_FIX_M),
    /// [`EstimatorError::NonFiniteResult`]; nothing changes on error.
    pub fn correct(&mut self, reading_m: f32) -> Result<PositionVelocity, EstimatorError> {
        check_position_fix(reading_m)?;
        let (next, _) = self.corrected(self.state(), reading_m);
        check_result(&next)?;
        self.store(next);
        Ok(self.estimate())
    }

    /// Predict then correct. All or nothing.
    ///
    /// # Errors
    /// As [`predict`](Self::predict) and [`correct`](Self::correct).
    pub fn update(
        &mut self,
        reading_m: f32,
        accel_m_s2: f32,
        dt_s: f32,
    ) -> Result<PositionVelocity, EstimatorError> {
        // Every check before anything is stored, in the order of `predict` then `correct`; the
        // intermediate state stays in registers (no copy of the filter to commit).
        check_position_fix(reading_m)?;
        check_acceleration(accel_m_s2)?;
        check_dt(dt_s)?;
        if STEADY_GAIN
            && dt_s == self.period_s
            && let Some(gain) = self.steady_gain
        {
            return self.update_steady(reading_m, accel_m_s2, dt_s, gain);
        }
        let before = self.state();
        let predicted = self.predicted(accel_m_s2, dt_s);
        check_result(&predicted)?;
        let (next, gain) = self.corrected(predicted, reading_m);
        check_result(&next)?;
        self.store(next);
        // The covariance unchanged bit for bit (as integers: no float compare, and no array
        // compare, which becomes a `bcmp` call the firmware does not link).
        let differ = |a: f32, b: f32| a.to_bits() ^ b.to_bits();
        let changed =
            differ(next[2], before[2]) | differ(next[3], before[3]) | differ(next[4], before[4]);
        if STEADY_GAIN && dt_s == self.period_s && changed == 0 {
            self.steady_gain = Some(gain);
        }
        Ok(self.estimate())
    }

    /// [`update`](Self::update) (inputs checked) at the fixed period with the covariance at
    /// its fixed point: the estimate of [`PositionKalman::predicted`] and
    /// [`PositionKalman::corrected`], the same operations, with the covariance and `gain` as
    /// they stay.
    fn update_steady(
        &mut self,
        reading_m: f32,
        accel_m_s2: f32,
        dt_s: f32,
        [k0, k1]: [f32; 2],
    ) -> Result<PositionVelocity, EstimatorError> {
        let [pos0, vel0] = self.moved(accel_m_s2, dt_s);
        let [pos, vel] = self.innovated([pos0, vel0], [k0, k1], reading_m);
        check_result(&[pos0, vel0, pos, vel])?;
        self.pos = pos;
        self.vel = vel;
        Ok(self.estimate())
    }

    /// `[pos, vel, p00, p01, p11]` as stored.
    fn state(&self) -> [f32; 5] {
        [self.pos, self.vel, self.p00, self.p01, self.p11]
    }

    /// Stores a state; a covariance set any other way than by a fixed-period update at its
    /// fixed point ends the steady gain (`update` sets it again when it holds).
    fn store(&mut self, [pos, vel, p00, p01, p11]: [f32; 5]) {
        self.steady_gain = None;
        self.pos = pos;
        self.vel = vel;
        self.p00 = p00;
        self.p01 = p01;
        self.p11 = p11;
    }

    /// The state (as [`PositionKalman::state`]) predicted over `dt_s` with `accel_m_s2`
    /// (both checked), not stored.
    fn predicted(&self, accel_m_s2: f32, dt_s: f32) -> [f32; 5] {
        let [q0, q1, q2] = if dt_s == self.period_s {
            self.q_fixed
        } else {
            self.config.process_noise(dt_s)
        };
        let [pos, vel] = self.moved(accel_m_s2, dt_s);
        let p00 = self.p00 + 2.0 * dt_s * self.p01 + dt_s * dt_s * self.p11 + q0;
        let p01 = self.p01 + dt_s * self.p11 + q1;
        let p11 = self.p11 + q2;
        [pos, vel, p00, p01, p11]
    }

    /// The estimate moved over `dt_s` with `accel_m_s2`: the prediction's position and
    /// velocity.
    fn moved(&self, accel_m_s2: f32, dt_s: f32) -> [f32; 2] {
        [
            self.pos + dt_s * self.vel + 0.5 * dt_s * dt_s * accel_m_s2,
            self.vel + dt_s * accel_m_s2,
        ]
    }

    /// The estimate `[pos, vel]` corrected by the camera reading `reading_m` with the gain
    /// `[k0, k1]`.
    fn innovated(&self, [pos, vel]: [f32; 2], [k0, k1]: [f32; 2], reading_m: f32) -> [f32; 2] {
        let h = self.config.camera.scale;
        let y = reading_m - self.config.camera.offset_m - h * pos;
        [pos + k0 * y, vel + k1 * y]
    }

    /// `state` corrected by the camera reading `reading_m` (checked), not stored, and the gain
    /// `[k0, k1]` it used.
    fn corrected(&self, state: [f32; 5], reading_m: f32) -> ([f32; 5], [f32; 2]) {
        let [pos0, vel0, p00_0, p01_0, p11_0] = state;
        let h = self.config.camera.scale;
        let s = h * h * p00_0 + self.r;
        let k0 = h * p00_0 / s;
        let k1 = h * p01_0 / s;
        let [pos, vel] = self.innovated([pos0, vel0], [k0, k1], reading_m);
        // Joseph: A = I - K H = [[1 - k0 h, 0], [-k1 h, 1]].
        let a00 = 1.0 - k0 * h;
        let a10 = -k1 * h;
        let r = self.r;
        let p00 = a00 * a00 * p00_0 + k0 * k0 * r;
        let p01 = a00 * (a10 * p00_0 + p01_0) + k0 * k1 * r;
        let p11 = a10 * a10 * p00_0 + 2.0 * a10 * p01_0 + p11_0 + k1 * k1 * r;
        ([pos, vel, p00, p01, p11], [k0, k1])
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] without a fixed period.
    pub fn step(
        &mut self,
        reading_m: f32,
        accel_m_s2: f32,
    ) -> Result<PositionVelocity, EstimatorError> {
        self.update(reading_m, accel_m_s2, self.period_s)
    }

    /// Kalman gain `[K_p, K_v] = P H^T / (H P H^T + R)` from the current `P`: after
    /// [`predict`](Self::predict) it is the gain the next [`correct`](Self::correct) uses.
    pub fn gain(&self) -> [f32; 2] {
        let h = self.config.camera.scale;
        let s = h * h * self.p00 + self.r;
        [h * self.p00 / s, h * self.p01 / s]
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    /// The update as it was written before it kept its intermediate state in registers: on a
    /// copy of the filter, `predict` then `correct`, each with the formulas inline, the copy
    /// kept only if both succeed. The reference the in-place update must equal bit for bit.
    fn reference_update(f: &PositionKalman, z: f32, a: f32, dt: f32) -> Option<PositionKalman> {
        check_position_fix(z).ok()?;
        check_acceleration(a).ok()?;
        check_dt(dt).ok()?;
        let mut n = *f;
        let [q0, q1, q2] = if dt == n.period_s {
            n.q_fixed
        } else {
            n.config.process_noise(dt)
        };
        let pos = n.pos + dt * n.vel + 0.5 * dt * dt * a;
        let vel = n.vel + dt * a;
        let p00 = n.p00 + 2.0 * dt * n.p01 + dt * dt * n.p11 + q0;
        let p01 = n.p01 + dt * n.p11 + q1;
        let p11 = n.p11 + q2;
        check_result(&[pos, vel, p00, p01, p11]).ok()?;
        (n.pos, n.vel, n.p00, n.p01, n.p11) = (pos, vel, p00, p01, p11);
        let h = n.config.camera.scale;
        let y = z - n.config.camera.offset_m - h * n.pos;
        let s = h * h * n.p00 + n.r;
        let k0 = h * n.p00 / s;
        let k1 = h * n.p01 / s;
        let pos = n.pos + k0 * y;
        let vel = n.vel + k1 * y;
        let a00 = 1.0 - k0 * h;
        let a10 = -k1 * h;
        let r = n.r;
        let p00 = a00 * a00 * n.p00 + k0 * k0 * r;
        let p01 = a00 * (a10 * n.p00 + n.p01) + k0 * k1 * r;
        let p11 = a10 * a10 * n.p00 + 2.0 * a10 * n.p01 + n.p11 + k1 * k1 * r;
        check_result(&[pos, vel, p00, p01, p11]).ok()?;
        (n.pos, n.vel, n.p00, n.p01, n.p11) = (pos, vel, p00, p01, p11);
        Some(n)
    }

    const EDGES: &[f32] = &[
        0.0,
        -0.0,
        f32::NAN,
        f32::INFINITY,
        -f32::INFINITY,
        f32::MAX,
        1e-38,
        2e4,
        -3e4,
    ];

    /// A sample: mostly plausible values, sometimes edges (NaN, infinities, huge, tiny or zero
    /// dt, beyond the fix and acceleration ranges).
    fn value(plausible: f32) -> impl Strategy<Value = f32> {
        prop_oneof![
            8 => (-1.0f32..1.0).prop_map(move |u| plausible * u),
            1 => prop::sample::select(EDGES),
        ]
    }

    /// Long enough at the fixed period for the covariance to reach its fixed point (then the
    /// update keeps the gain and computes only the estimate): the same as the reference bit
    /// for bit all the way, through readings and accelerations that vary, a refused sample
    /// and a step at another dt (which leaves the fixed point until it is reached again).
    #[test]
    fn the_steady_gain_is_the_full_update() {
        let config = PositionKalmanConfig::default();
        let mut f = PositionKalman::with_sample_period(config, 0.005).unwrap();
        let mut steady_steps = 0;
        for k in 0..4000 {
            // A saw-tooth reading and acceleration, with a small jump now and then.
            let z = 0.3 * ((k % 200) as f32 / 200.0 - 0.5) + if k % 7 == 0 { 0.01 } else { 0.0 };
            let a = (k % 90) as f32 / 45.0 - 1.0;
            let dt = match k {
                1500 => 0.02,
                2500 => f32::NAN,
                _ => 0.005,
            };
            if f.steady_gain.is_some() && dt == 0.005 {
                steady_steps += 1;
            }
            let expected = reference_update(&f, z, a, dt);
            let before = f.state();
            let got = f.update(z, a, dt);
            match expected {
                Some(n) => {
                    assert!(got.is_ok(), "step {k}");
                    assert_eq!(
                        f.state().map(f32::to_bits),
                        n.state().map(f32::to_bits),
                        "step {k}"
                    );
                }
                None => {
                    assert!(got.is_err(), "step {k}");
                    assert_eq!(
                        f.state().map(f32::to_bits),
                        before.map(f32::to_bits),
                        "step {k}"
                    );
                }
            }
        }
        assert!(
            steady_steps > 2000,
            "{steady_steps} steps on the steady gain"
        );
    }

    proptest! {
        /// `update` equals the reference bit for bit on every sample it takes, and changes no
        /// bit of the filter on every sample it refuses (as the reference refuses it).
        #[test]
        fn update_in_place_is_the_copy_and_commit_update(
            fixed_period in prop::bool::ANY,
            samples in prop::collection::vec(
                (value(5.0), value(20.0), prop_oneof![4 => Just(0.005f32), 1 => value(0.1)]),
                1..60,
            ),
        ) {
            let config = PositionKalmanConfig::default();
            let mut f = if fixed_period {
                PositionKalman::with_sample_period(config, 0.005).unwrap()
            } else {
                PositionKalman::new(config).unwrap()
            };
            for (z, a, dt) in samples {
                let expected = reference_update(&f, z, a, dt);
                let before = f;
                let got = f.update(z, a, dt);
                match expected {
                    Some(n) => {
                        prop_assert!(got.is_ok());
                        prop_assert_eq!(f.state().map(f32::to_bits), n.state().map(f32::to_bits));
                    }
                    None => {
                        prop_assert!(got.is_err());
                        prop_assert_eq!(f.state().map(f32::to_bits), before.state().map(f32::to_bits));
                    }
                }
            }
        }
    }
}
