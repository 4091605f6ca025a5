//! Least-squares line fits and the chapter 3 identifications built on them.

use core::fmt;
use num_traits::Float;

/// Why a fit could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FitError {
    /// The x and y slices differ in length.
    LengthMismatch,
    /// Fewer points than the fit needs.
    TooFewPoints {
        /// Points needed.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// A value is NaN or infinite.
    NonFinite {
        /// Its index.
        index: usize,
    },
    /// All x values are equal: the slope is undetermined.
    DegenerateX,
    /// A standard deviation given for pooling is negative.
    NegativeStdDev {
        /// Its index.
        index: usize,
    },
    /// The values are finite but so large that the sums behind the fit overflow.
    Overflow,
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::LengthMismatch => f.write_str("x and y must have the same length"),
            Self::TooFewPoints { needed, got } => {
                write!(f, "fit needs at least {needed} points, got {got}")
            }
            Self::NonFinite { index } => write!(f, "value {index} is not finite"),
            Self::DegenerateX => f.write_str("all x values are equal: slope undetermined"),
            Self::NegativeStdDev { index } => write!(f, "standard deviation {index} is negative"),
            Self::Overflow => f.write_str("values too large: the sums behind the fit overflow"),
        }
    }
}

impl core::error::Error for FitError {}

/// An ordinary least-squares line `y = slope * x + intercept`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Slope (unit of y per unit of x).
    pub slope: f64,
    /// Intercept (unit of y).
    pub intercept: f64,
    /// Standard error of the slope: `s / sqrt(Sxx)`.
    pub slope_std_error: f64,
    /// Standard error of the intercept: `s * sqrt(1/n + mean(x)^2 / Sxx)`.
    pub intercept_std_error: f64,
    /// Coefficient of determination `1 - SSE / Syy` (1 when y is constant and fitted exactly).
    pub r_squared: f64,
    /// Residual standard deviation `s = sqrt(SSE / (n - 2))`.
    pub residual_std: f64,
    /// Number of points.
    pub points: usize,
}

impl LineFit {
    /// The fitted value at `x`.
    pub fn predict(&self, x: f64) -> f64 {
        self.slope * x + self.intercept
    }
}

fn check_pairs(x: &[f64], y: &[f64], needed: usize) -> Result<(), FitError> {
    if x.len() != y.len() {
        return Err(FitError::LengthMismatch);
    }
    if x.len() < needed {
        return Err(FitError::TooFewPoints {
            needed,
            got: x.len(),
        });
    }
    if let Some(index) = x
        .iter()
        .zip(y)
        .position(|(a, b)| !(a.is_finite() && b.is_finite()))
    {
        return Err(FitError::NonFinite { index });
    }
    Ok(())
}

/// Fits `y = slope * x + intercept` by ordinary least squares (at least 3 points, so that the
/// standard errors exist).
///
/// `slope = Sxy / Sxx`, `intercept = mean(y) - slope * mean(x)` with centred sums
/// `Sxx = sum (x - mean x)^2`, `Sxy = sum (x - mean x)(y - mean y)` (two passes, so the fit
/// is accurate for data far from the origin).
///
/// # Errors
/// [`FitError::LengthMismatch`], [`FitError::TooFewPoints`] (fewer than 3),
/// [`FitError::NonFinite`], [`FitError::DegenerateX`] (all x equal, or spread only at their
/// rounding level), [`FitError::Overflow`] (finite values whose sums overflow). Never a NaN.
///
/// # Example
/// ```
/// let fit = quad_sensors::fit_line(&[0.0, 1.0, 2.0, 3.0], &[1.0, 3.0, 5.0, 7.0]).unwrap();
/// approx::assert_abs_diff_eq!(fit.slope, 2.0, epsilon = 1e-12);
/// approx::assert_abs_diff_eq!(fit.intercept, 1.0, epsilon = 1e-12);
/// approx::assert_abs_diff_eq!(fit.r_squared, 1.0, epsilon = 1e-12);
/// approx::assert_abs_diff_eq!(fit.slope_std_error, 0.0, epsilon = 1e-12);
/// ```
pub fn fit_line(x: &[f64], y: &[f64]) -> Result<LineFit, FitError> {
    check_pairs(x, y, 3)?;
    // All x equal (exactly): no slope. Tested directly, because the centred sum of squares of
    // equal values is not exactly zero when their mean rounds (x = 0.1, 0.1, 0.1).
    if x.iter().all(|&v| v == x[0]) {
        return Err(FitError::DegenerateX);
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    if !(mx.is_finite() && my.is_finite()) {
        return Err(FitError::Overflow);
    }
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if !(sxx.is_finite() && sxy.is_finite() && syy.is_finite()) {
        return Err(FitError::Overflow);
    }
    // A spread of x at the rounding level of the x values themselves (a few ulp of the
    // largest |x|) carries no slope information either.
    let x_scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let ulp_spread = 4.0 * f64::EPSILON * x_scale;
    if sxx <= n * ulp_spread * ulp_spread {
        return Err(FitError::DegenerateX);
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| {
            let r = b - (slope * a + intercept);
            r * r
        })
        .sum();
    let s = Float::sqrt(sse / (n - 2.0));
    if !(slope.is_finite() && intercept.is_finite() && s.is_finite()) {
        return Err(FitError::Overflow);
    }
    let r_squared = if syy > 0.0 {
        (1.0 - sse / syy).clamp(0.0, 1.0)
    } else {
        1.0
    };
    Ok(LineFit {
        slope,
        intercept,
        slope_std_error: s / Float::sqrt(sxx),
        intercept_std_error: s * Float::sqrt(1.0 / n + mx * mx / sxx),
        r_squared,
        residual_std: s,
        points: x.len(),
    })
}

/// Motor command to rotor speed (thesis 3.2.3, Figure 3.3): `speed = gain * command + start`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorSpeedFit {
    /// Speed per command count (rad/s per count).
    pub rad_s_per_count: f64,
    /// The line's intercept, the start speed (rad/s).
    pub start_speed_rad_s: f64,
    /// The underlying fit.
    pub line: LineFit,
}

/// Fits rotor speed (rad/s) against motor command (0..511 counts).
///
/// # Example
/// ```
/// let cmd = [56.0, 200.0, 350.0, 511.0];
/// let speed: Vec<f64> = cmd.iter().map(|c| 6.0 * c + 1000.0).collect();
/// let f = quad_sensors::fit_motor_speed(&cmd, &speed).unwrap();
/// approx::assert_relative_eq!(f.rad_s_per_count, 6.0, max_relative = 1e-12);
/// approx::assert_relative_eq!(f.start_speed_rad_s, 1000.0, max_relative = 1e-12);
/// ```
pub fn fit_motor_speed(commands: &[f64], speeds_rad_s: &[f64]) -> Result<MotorSpeedFit, FitError> {
    let line = fit_line(commands, speeds_rad_s)?;
    Ok(MotorSpeedFit {
        rad_s_per_count: line.slope,
        start_speed_rad_s: line.intercept,
        line,
    })
}

/// Thrust coefficient from hover masses (thesis 3.2.3, Figure 3.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustFit {
    /// k_T (N s^2 / rad^2): total thrust `m g = k_T * sum_i Omega_i^2`.
    pub thrust_coefficient_n_s2: f64,
    /// The fit of weight (N) against the speed-square sum (rad^2/s^2); its intercept should be
    /// near zero.
    pub line: LineFit,
}

/// Fits the hover weight `m g` (N, `g = quad_dynamics::GRAVITY_M_S2` = 9.81 m/s^2) of each hover mass (kg) against the sum
/// of the four rotor speeds squared (rad^2/s^2) at hover: the slope is the thrust coefficient.
///
/// # Example
/// ```
/// let k = 8.2e-6; // N s^2 / rad^2
/// let sums = [5.0e5, 5.3e5, 5.6e5];
/// let masses: Vec<f64> = sums.iter().map(|s| k * s / 9.81).collect();
/// let f = quad_sensors::fit_thrust_coefficient(&masses, &sums).unwrap();
/// approx::assert_relative_eq!(f.thrust_coefficient_n_s2, k, max_relative = 1e-9);
/// ```
pub fn fit_thrust_coefficient(
    hover_masses_kg: &[f64],
    speed_sq_sums_rad2_s2: &[f64],
) -> Result<ThrustFit, FitError> {
    // Fit mass against the speed-square sum, then scale by g: the same line as weight
    // against the sum, without a buffer for the weights.
    let line = fit_line(speed_sq_sums_rad2_s2, hover_masses_kg)?;
    let g = quad_dynamics::GRAVITY_M_S2;
    let line = LineFit {
        slope: line.slope * g,
        intercept: line.intercept * g,
        slope_std_error: line.slope_std_error * g,
        intercept_std_error: line.intercept_std_error * g,
        residual_std: line.residual_std * g,
        ..line
    };
    Ok(ThrustFit {
        thrust_coefficient_n_s2: line.slope,
        line,
    })
}

/// Drag (yaw torque) coefficient from the yaw-torque balance (thesis 3.2.3, Figure 3.6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragFit {
    /// k_D (N m s^2 / rad^2): yaw torque `= k_D * (O1^2 + O3^2 - O2^2 - O4^2)`.
    pub drag_coefficient_n_m_s2: f64,
    /// The fit of torque (N m) against the net speed square (rad^2/s^2).
    pub line: LineFit,
}

/// Fits the applied yaw torque (N m) against the net rotor speed square (rad^2/s^2).
///
/// # Example
/// ```
/// let net = [1.0e4, 2.0e4, 3.0e4];
/// let torque: Vec<f64> = net.iter().map(|s| 2.2e-7 * s).collect();
/// let f = quad_sensors::fit_drag_coefficient(&torque, &net).unwrap();
/// approx::assert_relative_eq!(f.drag_coefficient_n_m_s2, 2.2e-7, max_relative = 1e-9);
/// ```
pub fn fit_drag_coefficient(
    yaw_torques_n_m: &[f64],
    net_speed_sq_rad2_s2: &[f64],
) -> Result<DragFit, FitError> {
    let line = fit_line(net_speed_sq_rad2_s2, yaw_torques_n_m)?;
    Ok(DragFit {
        drag_coefficient_n_m_s2: line.slope,
        line,
    })
}

/// A sensor's scale and offset: `measured = scale * true + offset` (equations 3.10 and 3.13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleOffsetFit {
    /// Scale (dimensionless). The thesis writes it as 1 + alpha.
    pub scale: f64,
    /// Offset (unit of the values).
    pub offset: f64,
    /// The underlying fit.
    pub line: LineFit,
}

/// Fits scale and offset from pairs of true and measured values (same unit).
///
/// # Example
/// ```
/// // Table 3.5 from the threshold up reproduces equation 3.13: a = 1.2256 h - 0.0441.
/// let h = [0.26, 0.4, 0.6, 0.8, 1.0];
/// let a = [0.2650, 0.4544, 0.7014, 0.9261, 1.1826];
/// let f = quad_sensors::fit_scale_offset(&h, &a).unwrap();
/// approx::assert_abs_diff_eq!(f.scale, 1.2256, epsilon = 5e-5);
/// approx::assert_abs_diff_eq!(f.offset, -0.0441, epsilon = 5e-5);
/// ```
pub fn fit_scale_offset(true_values: &[f64], measured: &[f64]) -> Result<ScaleOffsetFit, FitError> {
    let line = fit_line(true_values, measured)?;
    Ok(ScaleOffsetFit {
        scale: line.slope,
        offset: line.intercept,
        line,
    })
}

/// Mean and sample standard deviation of repeated readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseStats {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation `sqrt(sum (x - mean)^2 / (n - 1))`.
    pub std_dev: f64,
    /// Number of readings.
    pub count: usize,
}

/// Mean and sample standard deviation (n - 1 denominator) of at least 2 readings.
///
/// # Example
/// ```
/// let s = quad_sensors::noise_stats(&[1.0, 2.0, 3.0, 4.0]).unwrap();
/// approx::assert_abs_diff_eq!(s.mean, 2.5, epsilon = 1e-12);
/// approx::assert_abs_diff_eq!(s.std_dev, (5.0f64 / 3.0).sqrt(), epsilon = 1e-12);
/// ```
pub fn noise_stats(readings: &[f64]) -> Result<NoiseStats, FitError> {
    if readings.len() < 2 {
        return Err(FitError::TooFewPoints {
            needed: 2,
            got: readings.len(),
        });
    }
    if let Some(index) = readings.iter().position(|r| !r.is_finite()) {
        return Err(FitError::NonFinite { index });
    }
    let n = readings.len() as f64;
    let mean = readings.iter().sum::<f64>() / n;
    let ss: f64 = readings.iter().map(|r| (r - mean) * (r - mean)).sum();
    let std_dev = Float::sqrt(ss / (n - 1.0));
    if !(mean.is_finite() && std_dev.is_finite()) {
        return Err(FitError::Overflow);
    }
    Ok(NoiseStats {
        mean,
        std_dev,
        count: readings.len(),
    })
}

/// Pools standard deviations of equally sized groups: `sqrt(mean(sigma_i^2))`, the standard
/// deviation of the pooled noise. (The thesis averages the sigmas themselves, which
/// underestimates the pooled noise when they differ; both are reported in the errata.)
///
/// # Example
/// ```
/// let s = quad_sensors::pooled_std_dev(&[0.3, 0.4]).unwrap();
/// approx::assert_abs_diff_eq!(s, (0.125f64).sqrt(), epsilon = 1e-12);
/// ```
pub fn pooled_std_dev(std_devs: &[f64]) -> Result<f64, FitError> {
    if std_devs.is_empty() {
        return Err(FitError::TooFewPoints { needed: 1, got: 0 });
    }
    for (index, s) in std_devs.iter().enumerate() {
        if !s.is_finite() {
            return Err(FitError::NonFinite { index });
        }
        if *s < 0.0 {
            return Err(FitError::NegativeStdDev { index });
        }
    }
    let mean_var = std_devs.iter().map(|s| s * s).sum::<f64>() / std_devs.len() as f64;
    if !mean_var.is_finite() {
        return Err(FitError::Overflow);
    }
    Ok(Float::sqrt(mean_var))
}
