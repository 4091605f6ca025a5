//! Complementary position/velocity filter with an acceleration input (thesis 4.31 to 4.34,
//! the realization of figure 4.11).

use crate::PositionVelocity;
use crate::error::{
    EstimatorError, check_acceleration, check_dt, check_meas, check_position_fix, check_positive,
    check_result,
};

/// Gravity used by [`horizontal_acceleration`], m/s² (the driver's 1 G).
pub const GRAVITY_M_S2: f32 = 9.81;

/// Earth-frame horizontal acceleration from tilt and accelerometer, small-angle form
/// (4.33, 4.34): `a_x = g theta + a_x_meas`, `a_y = -g phi + a_y_meas`.
///
/// Positive pitch (nose down) accelerates toward +x; positive roll (right side down) toward -y
/// (y left). The accelerometer components (body x forward, y left; m/s²) carry the drag the
/// thrust does not cancel (4.32). Valid for small angles (`tan theta ≈ theta`, `cos ≈ 1`).
/// Returns `[a_x, a_y]` in m/s².
///
/// # Example
/// ```
/// use quad_estimators::{horizontal_acceleration, GRAVITY_M_S2};
/// let [ax, ay] = horizontal_acceleration(0.1, 0.0, -0.2, 0.0);
/// approx::assert_relative_eq!(ax, 0.1 * GRAVITY_M_S2 - 0.2, max_relative = 1e-6);
/// approx::assert_relative_eq!(ay, 0.0);
/// ```
pub fn horizontal_acceleration(
    pitch_rad: f32,
    roll_rad: f32,
    accel_x_m_s2: f32,
    accel_y_m_s2: f32,
) -> [f32; 2] {
    [
        GRAVITY_M_S2 * pitch_rad + accel_x_m_s2,
        -GRAVITY_M_S2 * roll_rad + accel_y_m_s2,
    ]
}

/// Configuration of [`PositionComplementaryFilter`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionComplementaryConfig {
    /// Crossover time constant `tau = 1 / omega_n`, s, > 0: the camera is trusted below
    /// `omega_n`, the integrated acceleration above.
    pub time_constant_s: f32,
    /// Damping ratio `zeta` of the error dynamics, > 0 (1 = critically damped).
    pub damping_ratio: f32,
}

impl Default for PositionComplementaryConfig {
    /// `tau = 0.5 s`, `zeta = 1`.
    fn default() -> Self {
        Self {
            time_constant_s: 0.5,
            damping_ratio: 1.0,
        }
    }
}

impl PositionComplementaryConfig {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] naming the bad field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        check_positive(self.time_constant_s, "time_constant_s")?;
        check_positive(self.damping_ratio, "damping_ratio")?;
        Ok(())
    }

    /// Loop gains `[k1, k2] = [2 zeta omega_n, omega_n²]` (1/s, 1/s²), `omega_n = 1/tau`.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::PositionComplementaryConfig;
    /// let [k1, k2] = PositionComplementaryConfig { time_constant_s: 0.5, damping_ratio: 1.0 }.gains();
    /// approx::assert_relative_eq!(k1, 4.0);
    /// approx::assert_relative_eq!(k2, 4.0);
    /// ```
    pub fn gains(&self) -> [f32; 2] {
        let w = 1.0 / self.time_constant_s;
        [2.0 * self.damping_ratio * w, w * w]
    }
}

/// Tustin matrices `M = (I - A h)^-1 (I + A h)`, `N = (I - A h)^-1 B h`, `h = T / 2`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tustin {
    m: [[f32; 2]; 2],
    n: [[f32; 2]; 2],
}

impl Tustin {
    fn new(k: [f32; 2], tau: f32, dt: f32) -> Self {
        let [k1, k2] = k;
        let h = 0.5 * dt.min(2.0 * tau);
        let det = 1.0 + k1 * h + k2 * h * h;
        let m = [
            [(1.0 - k1 * h - k2 * h * h) / det, 2.0 * h / det],
            [-2.0 * k2 * h / det, (1.0 + k1 * h - k2 * h * h) / det],
        ];
        let n = [
            [(k1 + h * k2) * h / det, h * h / det],
            [k2 * h / det, (1.0 + k1 * h) * h / det],
        ];
        Self { m, n }
    }
}

/// Second-order complementary filter on one earth axis (the realization of figure 4.11):
///
/// `P' = V + k1 (z - P)`, `V' = a + k2 (z - P)`, `k1 = 2 zeta omega_n`, `k2 = omega_n²`,
///
/// so `P(s) = (k1 s + k2) / (s² + k1 s + k2) z(s) + s² / (s² + k1 s + k2) * a(s)/s²`: the camera
/// position `z` low-passed plus the double-integrated acceleration `a` high-passed, the two
/// weights summing to one (the idea of figure 4.10); the velocity likewise. Discretised
/// exactly by the bilinear transform (Tustin on the state space, which is the bilinear
/// transform of each transfer function):
/// `x_k = M x_{k-1} + N (u_k + u_{k-1})`, `u = (z, a)`.
///
/// - Units: `z` m (true position: correct the camera with
///   [`CameraAxis::true_position`](crate::CameraAxis::true_position) first), `a` m/s² (e.g.
///   [`horizontal_acceleration`]), output m and m/s.
/// - Constant `z`, zero `a`: converges to `z` exactly; a ramp with consistent `a = 0` is
///   tracked with zero steady-state error.
/// - The first update after [`new`](Self::new) starts at `(z, 0)`.
/// - Large `dt`: a step of `2 tau` or longer (a dropped run of fixes longer than the filter's
///   memory) restarts the filter at the new fix, with the mean velocity across the gap
///   (`(z - P_{k-1}) / dt`); the bilinear matrices would otherwise have poles near -1 and ring.
///
/// # Example
/// ```
/// use quad_estimators::{PositionComplementaryConfig, PositionComplementaryFilter};
/// let mut f = PositionComplementaryFilter::with_sample_period(PositionComplementaryConfig::default(), 1.0 / 30.0).unwrap();
/// let mut e = f.step(0.0, 0.0).unwrap();
/// for k in 1..300 {
///     let t = k as f32 / 30.0;
///     e = f.step(0.5 * t, 0.0).unwrap(); // 0.5 m/s ramp
/// }
/// approx::assert_relative_eq!(e.velocity_m_s, 0.5, max_relative = 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionComplementaryFilter {
    config: PositionComplementaryConfig,
    gains: [f32; 2],
    period_s: f32,
    fixed: Tustin,
    pos: f32,
    vel: f32,
    /// Previous inputs `(z, a)`; `None` before the first update.
    prev: Option<[f32; 2]>,
}

impl PositionComplementaryFilter {
    /// A filter for per-call `dt`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] from [`PositionComplementaryConfig::validate`].
    pub fn new(config: PositionComplementaryConfig) -> Result<Self, EstimatorError> {
        config.validate()?;
        Ok(Self {
            config,
            gains: config.gains(),
            period_s: 0.0,
            fixed: Tustin {
                m: [[0.0; 2]; 2],
                n: [[0.0; 2]; 2],
            },
            pos: 0.0,
            vel: 0.0,
            prev: None,
        })
    }

    /// As [`new`](Self::new), with the matrices precomputed for `sample_period_s`.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`].
    pub fn with_sample_period(
        config: PositionComplementaryConfig,
        sample_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        let mut f = Self::new(config)?;
        check_positive(sample_period_s, "sample_period_s")?;
        f.period_s = sample_period_s;
        f.fixed = Tustin::new(f.gains, config.time_constant_s, sample_period_s);
        Ok(f)
    }

    /// The configuration.
    pub fn config(&self) -> &PositionComplementaryConfig {
        &self.config
    }

    /// The estimate.
    pub fn estimate(&self) -> PositionVelocity {
        PositionVelocity {
            position_m: self.pos,
            velocity_m_s: self.vel,
        }
    }

    /// Sets the estimate; the next update uses the estimated position as the previous fix
    /// and zero as the previous acceleration.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite value; nothing changes.
    pub fn reset(&mut self, estimate: PositionVelocity) -> Result<(), EstimatorError> {
        check_meas(estimate.position_m)?;
        check_meas(estimate.velocity_m_s)?;
        self.pos = estimate.position_m;
        self.vel = estimate.velocity_m_s;
        self.prev = Some([estimate.position_m, 0.0]);
        Ok(())
    }

    /// Forgets the state, as [`new`](Self::new) left it (the configuration and any fixed
    /// sample period are kept): the next update starts at its fix. [`reset`](Self::reset)
    /// instead holds a given estimate, against which the next fix is differenced.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::{PositionComplementaryConfig, PositionComplementaryFilter};
    /// let fresh = PositionComplementaryFilter::new(PositionComplementaryConfig::default()).unwrap();
    /// let mut f = fresh;
    /// f.update(2.0, 0.1, 0.04).unwrap();
    /// f.clear();
    /// assert_eq!(f, fresh);
    /// ```
    pub fn clear(&mut self) {
        self.pos = 0.0;
        self.vel = 0.0;
        self.prev = None;
    }

    /// Fuses position `position_m` and acceleration `accel_m_s2` over `dt_s`.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`], [`EstimatorError::NonFiniteInput`],
    /// [`EstimatorError::MeasurementOutOfRange`] for a fix beyond
    /// [`MAX_POSITION_FIX_M`](crate::MAX_POSITION_FIX_M),
    /// [`EstimatorError::InputOutOfRange`] for an acceleration beyond
    /// [`MAX_ACCELERATION_M_S2`](crate::MAX_ACCELERATION_M_S2),
    /// [`EstimatorError::InvalidTimeStep`], [`EstimatorError::NonFiniteResult`]; nothing
    /// changes on error.
    pub fn update(
        &mut self,
        position_m: f32,
        accel_m_s2: f32,
        dt_s: f32,
    ) -> Result<PositionVelocity, EstimatorError> {
        check_position_fix(position_m)?;
        check_acceleration(accel_m_s2)?;
        check_dt(dt_s)?;
        let (pos, vel) = match self.prev {
            None => (position_m, self.vel),
            // A gap longer than the filter's memory: restart at the fix, with the mean
            // velocity across the gap.
            Some(_) if dt_s >= 2.0 * self.config.time_constant_s => {
                (position_m, (position_m - self.pos) / dt_s)
            }
            Some([zp, ap]) => {
                // The precomputed coefficients at the fixed period are read in place: a copy
                // of them went through the stack every sample and was read back before its
                // stores had completed.
                let computed;
                let t = if dt_s == self.period_s {
                    &self.fixed
                } else {
                    computed = Tustin::new(self.gains, self.config.time_constant_s, dt_s);
                    &computed
                };
                let (uz, ua) = (position_m + zp, accel_m_s2 + ap);
                (
                    t.m[0][0] * self.pos + t.m[0][1] * self.vel + t.n[0][0] * uz + t.n[0][1] * ua,
                    t.m[1][0] * self.pos + t.m[1][1] * self.vel + t.n[1][0] * uz + t.n[1][1] * ua,
                )
            }
        };
        check_result(&[pos, vel])?;
        self.pos = pos;
        self.vel = vel;
        self.prev = Some([position_m, accel_m_s2]);
        Ok(self.estimate())
    }

    /// [`update`](Self::update) at the fixed sample period.
    ///
    /// # Errors
    /// As `update`; [`EstimatorError::InvalidTimeStep`] without a fixed period.
    pub fn step(
        &mut self,
        position_m: f32,
        accel_m_s2: f32,
    ) -> Result<PositionVelocity, EstimatorError> {
        self.update(position_m, accel_m_s2, self.period_s)
    }

    /// No camera fix this sample: integrates the acceleration with zero innovation,
    /// `P += V dt + a dt²/2`, `V += a dt`; the stored previous position becomes the new
    /// estimate, so the next fix's innovation starts from it.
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
        let pos = self.pos + self.vel * dt_s + 0.5 * accel_m_s2 * dt_s * dt_s;
        let vel = self.vel + accel_m_s2 * dt_s;
        check_result(&[pos, vel])?;
        self.pos = pos;
        self.vel = vel;
        if self.prev.is_some() {
            self.prev = Some([pos, accel_m_s2]);
        }
        Ok(self.estimate())
    }
}
