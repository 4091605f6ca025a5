//! Our attitude and vertical-speed filters run on a log's sensors, beside the estimates the
//! log itself holds (a driver navlog's `roll_actual`, `pitch_actual`, `hv`).

use core::fmt;

use quad_estimators::{
    AccelTilt, AngleBiasKalman, AngleEstimator, AngleFilter, ArDroneKalman, ArDroneKalmanConfig,
    ComplementaryFilter, EstimatorError, RegressionDerivative,
};

use crate::replay::Navlog;
use crate::sim::BankConfig;

/// The filters compared, in the order of [`EstimatorComparison::roll_rms_rad`].
pub const COMPARED_FILTERS: [&str; 3] = ["complementary", "kalman", "driver_kalman"];

/// Root-mean-square differences between our filters and the log's own estimates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorComparison {
    /// Roll: RMS of (our filter - the log's roll), rad, per filter of [`COMPARED_FILTERS`].
    pub roll_rms_rad: [f64; 3],
    /// Pitch: RMS of (our filter - the log's pitch), rad, per filter.
    pub pitch_rms_rad: [f64; 3],
    /// Vertical speed: RMS of (our 3-point regression over the logged heights - the log's
    /// `hv`), m/s.
    pub vertical_speed_rms_m_s: f64,
    /// Samples compared (after the warm-up).
    pub samples: usize,
}

impl fmt::Display for EstimatorComparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let deg = |r: f64| r.to_degrees();
        for (i, name) in COMPARED_FILTERS.iter().enumerate() {
            writeln!(
                f,
                "  {name:<14} roll {:6.3} deg   pitch {:6.3} deg",
                deg(self.roll_rms_rad[i]),
                deg(self.pitch_rms_rad[i])
            )?;
        }
        write!(
            f,
            "  vertical speed (3-point regression) {:.4} m/s   ({} samples)",
            self.vertical_speed_rms_m_s, self.samples
        )
    }
}

/// Runs the complementary filter and the Kalman filter (tuned as the simulator's filter bank,
/// `bank`) and the driver-compatible Kalman filter ([`ArDroneKalmanConfig::default`], the
/// driver's published values) on the navlog's gyro and accelerometer, and the driver's
/// vertical speed (3-point regression at 25 Hz over each new height) on its heights; returns
/// the RMS differences to the log's `roll_actual`, `pitch_actual` and `hv` after `warmup_s`.
///
/// The gyro's body rates feed the filters as the driver feeds them (no Euler-rate
/// conversion). On the driver's own log the driver-compatible filter should come closest, as
/// that is the filter the driver ran; on a simulated log the `*_actual` columns are the
/// simulated controller's estimates.
///
/// # Errors
/// [`EstimatorError`] when a filter refuses its tuning or a sample (a sample period that is
/// not positive, a non-finite value).
pub fn compare_estimators(
    log: &Navlog,
    bank: &BankConfig,
    warmup_s: f64,
) -> Result<EstimatorComparison, EstimatorError> {
    let s = &log.samples;
    let period = if s.len() > 1 {
        ((s[s.len() - 1].time_s - s[0].time_s) / (s.len() - 1) as f64) as f32
    } else {
        0.005
    };
    let filters = || -> Result<[AngleFilter; 3], EstimatorError> {
        Ok([
            AngleFilter::Complementary(ComplementaryFilter::with_sample_period(
                bank.complementary_tau_s,
                period,
            )?),
            AngleFilter::Kalman(AngleBiasKalman::with_sample_period(bank.kalman, period)?),
            AngleFilter::ArDrone(ArDroneKalman::new(ArDroneKalmanConfig::default())?),
        ])
    };
    let mut axes = [filters()?, filters()?];
    let mut vz = RegressionDerivative::<3>::new(1.0 / 25.0)?;
    let mut vz_est = 0.0f64;
    let (mut sum_r, mut sum_p, mut sum_v) = ([0.0; 3], [0.0; 3], 0.0);
    let mut n = 0usize;
    let t0 = s.first().map_or(0.0, |x| x.time_s);
    for (k, x) in s.iter().enumerate() {
        let dt = if k == 0 {
            period
        } else {
            (x.time_s - s[k - 1].time_s) as f32
        };
        let a = x.accel_m_s2.map(|v| v as f32);
        let tilt = AccelTilt::from_accel(a[0], a[1], a[2])?;
        let [p, q, _] = x.gyro_rad_s.map(|v| v as f32);
        let mut est = [[0.0f64; 3]; 2];
        for (axis, (rate, angle)) in [(p, tilt.roll_rad), (q, tilt.pitch_rad)]
            .into_iter()
            .enumerate()
        {
            for (i, f) in axes[axis].iter_mut().enumerate() {
                est[axis][i] = f64::from(f.update_angle(rate, angle, dt)?);
            }
        }
        // A new sonar height is one that differs from the previous sample's (the navlog has
        // no `h_meas` flag; the driver repeats the old height between sonar readings).
        let new_height = k == 0 || x.height_m != s[k - 1].height_m;
        if new_height && let Some(d) = vz.update(x.height_m as f32)? {
            vz_est = f64::from(d);
        }
        if x.time_s - t0 >= warmup_s {
            for i in 0..3 {
                sum_r[i] += (est[0][i] - x.estimate_rad[0]).powi(2);
                sum_p[i] += (est[1][i] - x.estimate_rad[1]).powi(2);
            }
            sum_v += (vz_est - x.vertical_speed_m_s).powi(2);
            n += 1;
        }
    }
    let rms = |sum: f64| {
        if n > 0 {
            (sum / n as f64).sqrt()
        } else {
            f64::NAN
        }
    };
    Ok(EstimatorComparison {
        roll_rms_rad: sum_r.map(rms),
        pitch_rms_rad: sum_p.map(rms),
        vertical_speed_rms_m_s: rms(sum_v),
        samples: n,
    })
}
