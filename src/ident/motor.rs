//! Stage 1: the motor time constant and the thrust coefficient from the accelerometer's z axis.

use nalgebra::Matrix3;

use super::{IdentError, IdentSample, ParameterEstimate};

/// The motor stage's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct MotorFit {
    /// `k_T`, N s^2/rad^2 (motor shaft).
    pub(super) thrust_coefficient: ParameterEstimate,
    /// `tau`, s.
    pub(super) time_constant: ParameterEstimate,
    /// `tau` as found, s (the value the later stages use).
    pub(super) tau_s: f64,
    /// Accelerometer z offset, m/s^2.
    pub(super) accel_z_bias_m_s2: f64,
    /// Residual standard deviation, m/s^2.
    pub(super) residual_m_s2: f64,
}

/// The motor speeds at each sample time under a first-order lag of time constant `tau_s`,
/// each command held from its sample to the next (exact discretisation); the lag starts at
/// the first command.
pub(super) fn lagged_speeds(samples: &[IdentSample], tau_s: f64) -> Vec<[f64; 4]> {
    let mut out = Vec::with_capacity(samples.len());
    let Some(first) = samples.first() else {
        return out;
    };
    let mut w = first.motor_command_rad_s;
    out.push(w);
    for pair in samples.windows(2) {
        let h = pair[1].time_s - pair[0].time_s;
        let a = (-h / tau_s).exp();
        let c = pair[0].motor_command_rad_s;
        for i in 0..4 {
            w[i] = c[i] + (w[i] - c[i]) * a;
        }
        out.push(w);
    }
    out
}

/// `sum_i omega_i^2` at each sample from `start` on.
fn speed_square_sums(samples: &[IdentSample], start: usize, tau_s: f64) -> Vec<f64> {
    lagged_speeds(samples, tau_s)[start..]
        .iter()
        .map(|w| w.iter().map(|v| v * v).sum())
        .collect()
}

/// Least squares `a_z = slope x + intercept`; `(slope, intercept, sse)`.
fn line(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let fit = quad_sensors::fit_line(x, y).ok()?;
    let sse = fit.residual_std * fit.residual_std * (x.len() as f64 - 2.0);
    Some((fit.slope, fit.intercept, sse))
}

/// Stage 1 (see the module doc of [`super`]).
pub(super) fn fit_motor(
    samples: &[IdentSample],
    start: usize,
    mass_kg: f64,
    (lo, hi): (f64, f64),
) -> Result<MotorFit, IdentError> {
    let az: Vec<f64> = samples[start..].iter().map(|s| s.accel_m_s2[2]).collect();
    let not_excited = IdentError::NotExcited("the thrust (vary the throttle)");
    let sse = |log_tau: f64| {
        line(&speed_square_sums(samples, start, log_tau.exp()), &az).map_or(f64::INFINITY, |l| l.2)
    };
    // A coarse grid in log(tau) (the residual can have shallow side minima where a lag of
    // whole samples fits), then golden section around the best grid point.
    let (a, b) = (lo.ln(), hi.ln());
    let grid = 32;
    let step = (b - a) / f64::from(grid);
    let best = (0..=grid)
        .map(|k| a + step * f64::from(k))
        .map(|x| (x, sse(x)))
        .min_by(|p, q| p.1.total_cmp(&q.1))
        .ok_or(not_excited.clone())?;
    if !best.1.is_finite() {
        return Err(not_excited);
    }
    let (mut x0, mut x1) = ((best.0 - step).max(a), (best.0 + step).min(b));
    let r = 0.5 * (5.0f64.sqrt() - 1.0);
    let (mut c, mut d) = (x1 - r * (x1 - x0), x0 + r * (x1 - x0));
    let (mut fc, mut fd) = (sse(c), sse(d));
    for _ in 0..60 {
        if fc < fd {
            x1 = d;
            d = c;
            fd = fc;
            c = x1 - r * (x1 - x0);
            fc = sse(c);
        } else {
            x0 = c;
            c = d;
            fc = fd;
            d = x0 + r * (x1 - x0);
            fd = sse(d);
        }
    }
    let tau = (0.5 * (x0 + x1)).exp();
    let x = speed_square_sums(samples, start, tau);
    let (slope, intercept, sse_best) = line(&x, &az).ok_or(not_excited)?;
    // Gauss-Newton covariance over (slope, intercept, tau): the tau column by central
    // differences of the model `slope * x(tau)`.
    let dtau = 1.0e-3 * tau;
    let xp = speed_square_sums(samples, start, tau + dtau);
    let xm = speed_square_sums(samples, start, tau - dtau);
    let mut jtj = Matrix3::<f64>::zeros();
    for k in 0..x.len() {
        let row = [x[k], 1.0, slope * (xp[k] - xm[k]) / (2.0 * dtau)];
        for i in 0..3 {
            for j in 0..3 {
                jtj[(i, j)] += row[i] * row[j];
            }
        }
    }
    let n = x.len() as f64;
    let s2 = sse_best / (n - 3.0);
    let cov = jtj.try_inverse().map(|m| m * s2);
    let se = |i: usize| cov.map_or(f64::INFINITY, |c| c[(i, i)].max(0.0).sqrt());
    Ok(MotorFit {
        thrust_coefficient: ParameterEstimate {
            value: slope * mass_kg,
            std_error: se(0) * mass_kg,
        },
        time_constant: ParameterEstimate {
            value: tau,
            std_error: se(2),
        },
        tau_s: tau,
        accel_z_bias_m_s2: intercept,
        residual_m_s2: s2.sqrt(),
    })
}
