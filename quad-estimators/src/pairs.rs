//! The roll/pitch pair and the two-axis (earth x, y) position filter: two per-axis filters
//! updated together, all or nothing.

use crate::error::EstimatorError;
use crate::{
    AccelTilt, AngleBiasKalman, AngleEstimator, ArDroneKalman, ComplementaryFilter,
    HighPassGyroIntegrator, LowPassPositionFilter, PositionComplementaryFilter, PositionKalman,
    PositionVelocity,
};

/// The roll and pitch filters (thesis 4.2; one filter per axis), of the kind chosen at run
/// time, updated together: a sample either updates both axes or neither.
///
/// Each axis' next state is computed as a value from the current one; both are validated
/// (inputs and results, by the filter's own checks) before either is stored, so a refused
/// sample leaves both filters exactly as they were and no undo copy is kept.
///
/// # Example
/// ```
/// use quad_estimators::{AttitudePair, ComplementaryFilter, EstimatorError};
/// let f = ComplementaryFilter::with_sample_period(0.5, 0.005).unwrap();
/// let mut pair = AttitudePair::Complementary([f; 2]);
/// // Level, at rest: 1 G up.
/// let [roll, pitch] = pair.update([0.0, 0.0], [0.0, 0.0, 1.0], 0.005).unwrap();
/// assert_eq!((roll, pitch), (0.0, 0.0));
/// // A NaN pitch rate: refused, and the roll filter is untouched as well.
/// let before = pair;
/// assert_eq!(pair.update([0.1, f32::NAN], [0.0, 0.0, 1.0], 0.005), Err(EstimatorError::NonFiniteInput));
/// assert_eq!(pair, before);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AttitudePair {
    /// [`HighPassGyroIntegrator`] per axis (4.7-4.9): uses no accelerometer.
    HighPass([HighPassGyroIntegrator; 2]),
    /// [`ComplementaryFilter`] per axis (4.12, 4.13).
    Complementary([ComplementaryFilter; 2]),
    /// [`AngleBiasKalman`] per axis (4.16-4.24).
    Kalman([AngleBiasKalman; 2]),
    /// [`ArDroneKalman`] per axis (the driver's recurrences).
    ArDrone([ArDroneKalman; 2]),
}

/// Both axes' next states from the current ones, or the first axis' error.
fn next_pair<F: AngleEstimator + Copy>(
    [roll, pitch]: [F; 2],
    [roll_rate, pitch_rate]: [f32; 2],
    tilt: Option<AccelTilt>,
    dt_s: f32,
) -> Result<[F; 2], EstimatorError> {
    let next = |mut f: F, rate: f32, accel_angle: Option<f32>| {
        match accel_angle {
            Some(a) => f.update_angle(rate, a, dt_s)?,
            None => f.predict_angle(rate, dt_s)?,
        };
        Ok::<F, EstimatorError>(f)
    };
    Ok([
        next(roll, roll_rate, tilt.map(|t| t.roll_rad))?,
        next(pitch, pitch_rate, tilt.map(|t| t.pitch_rad))?,
    ])
}

impl AttitudePair {
    /// Roll and pitch, rad.
    pub fn angles_rad(&self) -> [f32; 2] {
        fn of<F: AngleEstimator>([r, p]: &[F; 2]) -> [f32; 2] {
            [r.angle_rad(), p.angle_rad()]
        }
        match self {
            Self::HighPass(f) => of(f),
            Self::Complementary(f) => of(f),
            Self::Kalman(f) => of(f),
            Self::ArDrone(f) => of(f),
        }
    }

    /// One sample: Euler rates `[roll_rate, pitch_rate]` in rad/s (equation 2.8, e.g. from
    /// `quad_dynamics::RollPitchTrig::euler_rates`), the accelerometer's `[ax, ay, az]` in G,
    /// `dt_s` in s; returns `[roll, pitch]` in rad.
    ///
    /// The high-pass integrator uses no accelerometer (its tilt is not computed); the others
    /// take the tilt of 4.10/4.11 ([`AccelTilt::from_accel`]) and predict on the gyro alone
    /// when it has none (zero specific force in free fall: no gravity direction).
    ///
    /// # Errors
    /// The error of the first axis that refuses the sample (roll first); both filters are
    /// then unchanged.
    pub fn update(
        &mut self,
        rates_rad_s: [f32; 2],
        accel_g: [f32; 3],
        dt_s: f32,
    ) -> Result<[f32; 2], EstimatorError> {
        let tilt = || AccelTilt::from_accel(accel_g[0], accel_g[1], accel_g[2]).ok();
        // Only the active variant's filters are copied in and stored back, not the whole enum.
        match self {
            Self::HighPass(f) => *f = next_pair(*f, rates_rad_s, None, dt_s)?,
            Self::Complementary(f) => *f = next_pair(*f, rates_rad_s, tilt(), dt_s)?,
            Self::Kalman(f) => *f = next_pair(*f, rates_rad_s, tilt(), dt_s)?,
            Self::ArDrone(f) => *f = next_pair(*f, rates_rad_s, tilt(), dt_s)?,
        }
        Ok(self.angles_rad())
    }

    /// Both angles back to zero: the high-pass integrator and the Kalman filters at angle 0
    /// (the Kalman filters keep their bias and covariance); the complementary filters as new,
    /// so the next update starts at the accelerometer's angle.
    pub fn reset_angles(&mut self) {
        fn zero<F: AngleEstimator>(f: &mut [F; 2]) {
            for f in f {
                // 0 is finite: the reset cannot fail.
                let _ = f.reset_angle(0.0);
            }
        }
        match self {
            Self::HighPass(f) => zero(f),
            Self::Complementary(f) => f.iter_mut().for_each(ComplementaryFilter::clear),
            Self::Kalman(f) => zero(f),
            Self::ArDrone(f) => zero(f),
        }
    }
}

/// The horizontal position filter: one filter per earth axis (x, y) of the kind chosen at run
/// time (thesis 4.4), updated together at each camera fix: both axes or neither.
///
/// Fixes beyond [`MAX_POSITION_FIX_M`](crate::MAX_POSITION_FIX_M) and accelerations beyond
/// [`MAX_ACCELERATION_M_S2`](crate::MAX_ACCELERATION_M_S2) are refused by each axis' filter at
/// its edge, before anything is stored.
///
/// # Example
/// ```
/// use quad_estimators::{EstimatorError, LowPassPositionFilter, PositionPair};
/// let mut xy = PositionPair::LowPass([LowPassPositionFilter::new(0.1, 0.3).unwrap(); 2]);
/// xy.update([2.0, 3.0], [0.0, 0.0], 1.0 / 30.0).unwrap();
/// let before = xy;
/// // An absurd fix on y: refused, and x is untouched as well.
/// assert_eq!(xy.update([2.1, 3.4e38], [0.0, 0.0], 1.0 / 30.0), Err(EstimatorError::MeasurementOutOfRange));
/// assert_eq!(xy, before);
/// assert_eq!(xy.estimate()[1].position_m, 3.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PositionPair {
    /// [`LowPassPositionFilter`] per axis (4.27-4.30): uses no acceleration.
    LowPass([LowPassPositionFilter; 2]),
    /// [`PositionComplementaryFilter`] per axis (4.31-4.34).
    Complementary([PositionComplementaryFilter; 2]),
    /// [`PositionKalman`] per axis (4.35-4.37).
    Kalman([PositionKalman; 2]),
}

impl PositionPair {
    /// One camera fix `[x, y]` (m, earth frame; for the Kalman filter the camera's readings),
    /// with the horizontal acceleration `[a_x, a_y]` (m/s², earth frame; unused by the
    /// low-pass) and the time since the previous fix `dt_s` (s).
    ///
    /// # Errors
    /// The error of the first axis that refuses the fix (x first); both filters are then
    /// unchanged.
    pub fn update(
        &mut self,
        fix_m: [f32; 2],
        accel_m_s2: [f32; 2],
        dt_s: f32,
    ) -> Result<[PositionVelocity; 2], EstimatorError> {
        let [zx, zy] = fix_m;
        let [ax, ay] = accel_m_s2;
        let next = match *self {
            Self::LowPass([mut x, mut y]) => {
                x.update(zx, dt_s)?;
                y.update(zy, dt_s)?;
                Self::LowPass([x, y])
            }
            Self::Complementary([mut x, mut y]) => {
                x.update(zx, ax, dt_s)?;
                y.update(zy, ay, dt_s)?;
                Self::Complementary([x, y])
            }
            Self::Kalman([mut x, mut y]) => {
                x.update(zx, ax, dt_s)?;
                y.update(zy, ay, dt_s)?;
                Self::Kalman([x, y])
            }
        };
        *self = next;
        Ok(self.estimate())
    }

    /// The estimates of x and y.
    pub fn estimate(&self) -> [PositionVelocity; 2] {
        match self {
            Self::LowPass([x, y]) => [x.estimate(), y.estimate()],
            Self::Complementary([x, y]) => [x.estimate(), y.estimate()],
            Self::Kalman([x, y]) => [x.estimate(), y.estimate()],
        }
    }

    /// Back to the state of a new filter: no fix seen (the first fix after a reset starts the
    /// filters, rather than being differenced against a position of zero); the Kalman filter at
    /// zero with its configured initial uncertainty.
    pub fn reset(&mut self) {
        match self {
            Self::LowPass(f) => f.iter_mut().for_each(LowPassPositionFilter::clear),
            Self::Complementary(f) => f.iter_mut().for_each(PositionComplementaryFilter::clear),
            Self::Kalman(f) => f.iter_mut().for_each(|f| {
                let c = *f.config();
                // Zero and the validated configuration's deviations: the reset cannot fail.
                let _ = f.reset(
                    PositionVelocity::default(),
                    c.initial_position_std_m,
                    c.initial_velocity_std_m_s,
                );
            }),
        }
    }
}
