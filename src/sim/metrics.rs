//! Response metrics: step response (rise time, overshoot, settling time, steady-state error),
//! RMS tracking error, circle radial error, filter angle error and drift.

use core::fmt;

use serde::Serialize;

/// Why a metric could not be computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MetricsError {
    /// The series are empty, of different lengths, or the window holds no sample.
    NoSamples,
    /// The step has zero size (start value equals target).
    ZeroStep,
    /// A value is NaN or infinite.
    NonFinite,
    /// A parameter (band, radius, time) is not positive or not finite.
    BadParameter,
}

impl fmt::Display for MetricsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NoSamples => "no samples in the window (or series of different lengths)",
            Self::ZeroStep => "the step has zero size",
            Self::NonFinite => "a sample is NaN or infinite",
            Self::BadParameter => "a band, radius or time is not positive and finite",
        })
    }
}

impl core::error::Error for MetricsError {}

/// Metrics of one step response `y(t)` from `y0` to `target`, taken at `t_step`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Time from 10 % to 90 % of the step, s (`None` if 90 % is never reached).
    pub rise_time_s: Option<f64>,
    /// Largest excursion past the target, as % of the step size (0 when none).
    pub overshoot_pct: f64,
    /// Time after the step from which `|y - target| <= band` holds to the end of the window, s
    /// (`None` if the response is outside the band at the end).
    pub settling_time_s: Option<f64>,
    /// Mean of `target - y` over the last 10 % of the window (at least one sample), in the
    /// unit of `y`.
    pub steady_state_error: f64,
}

fn check_series(t: &[f64], y: &[f64]) -> Result<(), MetricsError> {
    if t.is_empty() || t.len() != y.len() {
        return Err(MetricsError::NoSamples);
    }
    if t.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(MetricsError::NonFinite);
    }
    Ok(())
}

/// Step metrics of `y(t)` over the window `t_step <= t <= t_end` for a step from `y0` to
/// `target`, with settling band `band` (same unit as `y`).
///
/// Rise time: first crossings of `y0 + 0.1 d` and `y0 + 0.9 d`, `d = target - y0`, linearly
/// interpolated between samples. Overshoot: `max((y - target) sign(d)) / |d| * 100`, at least 0.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_sim::sim::step_metrics;
/// // First-order response y = 1 - exp(-t/tau), tau = 0.2 s: rise time tau ln 9.
/// let tau = 0.2;
/// let t: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-3).collect();
/// let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
/// let m = step_metrics(&t, &y, 0.0, 3.0, 0.0, 1.0, 0.02).unwrap();
/// assert_relative_eq!(m.rise_time_s.unwrap(), tau * 9f64.ln(), epsilon = 1e-4);
/// assert_relative_eq!(m.settling_time_s.unwrap(), tau * 50f64.ln(), epsilon = 1e-3);
/// assert_eq!(m.overshoot_pct, 0.0);
/// ```
pub fn step_metrics(
    t: &[f64],
    y: &[f64],
    t_step: f64,
    t_end: f64,
    y0: f64,
    target: f64,
    band: f64,
) -> Result<StepMetrics, MetricsError> {
    check_series(t, y)?;
    if !(band.is_finite() && band > 0.0 && t_step.is_finite() && t_end.is_finite()) {
        return Err(MetricsError::BadParameter);
    }
    let d = target - y0;
    if d == 0.0 || !d.is_finite() {
        return Err(MetricsError::ZeroStep);
    }
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= t_step && t[i] <= t_end)
        .collect();
    if idx.is_empty() {
        return Err(MetricsError::NoSamples);
    }
    // Progress along the step, 0 at y0 and 1 at the target.
    let frac = |i: usize| (y[i] - y0) / d;
    let crossing = |level: f64| -> Option<f64> {
        let mut prev: Option<usize> = None;
        for &i in &idx {
            if frac(i) >= level {
                return Some(match prev {
                    Some(j) if frac(j) < level => {
                        let a = (level - frac(j)) / (frac(i) - frac(j));
                        t[j] + a * (t[i] - t[j])
                    }
                    _ => t[i],
                });
            }
            prev = Some(i);
        }
        None
    };
    let rise_time_s = match (crossing(0.1), crossing(0.9)) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let overshoot_pct = idx
        .iter()
        .map(|&i| (frac(i) - 1.0) * 100.0)
        .fold(0.0_f64, f64::max);
    let last_out = idx.iter().rev().find(|&&i| (y[i] - target).abs() > band);
    let settling_time_s = match last_out {
        None => Some(0.0),
        Some(&i) if i == *idx.last().unwrap_or(&i) => None,
        Some(&i) => {
            // Interpolate the exit from the band between sample i (out) and i + 1 (in).
            let j = i + 1;
            let (ei, ej) = ((y[i] - target).abs(), (y[j] - target).abs());
            let a = if ei > ej {
                (ei - band) / (ei - ej)
            } else {
                1.0
            };
            Some(t[i] + a * (t[j] - t[i]) - t_step)
        }
    };
    let tail = (idx.len() / 10).max(1);
    let steady_state_error = idx[idx.len() - tail..]
        .iter()
        .map(|&i| target - y[i])
        .sum::<f64>()
        / tail as f64;
    Ok(StepMetrics {
        rise_time_s,
        overshoot_pct,
        settling_time_s,
        steady_state_error,
    })
}

/// Root mean square of `e`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// assert_relative_eq!(quad_sim::sim::rms(&[3.0, -4.0]).unwrap(), (12.5f64).sqrt());
/// ```
pub fn rms(e: &[f64]) -> Result<f64, MetricsError> {
    if e.is_empty() {
        return Err(MetricsError::NoSamples);
    }
    if e.iter().any(|v| !v.is_finite()) {
        return Err(MetricsError::NonFinite);
    }
    Ok((e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt())
}

/// RMS distance between two planar paths sampled at the same instants, m.
pub fn rms_tracking_error(
    x: &[f64],
    y: &[f64],
    x_ref: &[f64],
    y_ref: &[f64],
) -> Result<f64, MetricsError> {
    let n = x.len();
    if n == 0 || y.len() != n || x_ref.len() != n || y_ref.len() != n {
        return Err(MetricsError::NoSamples);
    }
    let d: Vec<f64> = (0..n)
        .map(|i| (x[i] - x_ref[i]).hypot(y[i] - y_ref[i]))
        .collect();
    rms(&d)
}

/// RMS radial error of a circle flight as a percentage of the radius:
/// `100 / R * sqrt(mean((|p - c| - R)^2))`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_sim::sim::circle_radial_error_pct;
/// // A circle flown 2 % too wide everywhere has a 2 % RMS radial error.
/// let (x, y): (Vec<f64>, Vec<f64>) = (0..100)
///     .map(|k| { let a = k as f64 * 0.0628; (1.0 + 0.612 * a.cos(), 2.0 + 0.612 * a.sin()) })
///     .unzip();
/// let e = circle_radial_error_pct(&x, &y, [1.0, 2.0], 0.6).unwrap();
/// assert_relative_eq!(e, 2.0, epsilon = 1e-9);
/// ```
pub fn circle_radial_error_pct(
    x: &[f64],
    y: &[f64],
    center_m: [f64; 2],
    radius_m: f64,
) -> Result<f64, MetricsError> {
    if !(radius_m.is_finite() && radius_m > 0.0) {
        return Err(MetricsError::BadParameter);
    }
    if x.is_empty() || x.len() != y.len() {
        return Err(MetricsError::NoSamples);
    }
    let e: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(x, y)| (x - center_m[0]).hypot(y - center_m[1]) - radius_m)
        .collect();
    Ok(rms(&e)? / radius_m * 100.0)
}

/// Error of an angle estimate against the true angle over a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AngleErrorMetrics {
    /// RMS of `estimate - truth`, rad.
    pub rms_rad: f64,
    /// Largest `|estimate - truth|`, rad.
    pub max_abs_rad: f64,
    /// Drift: mean error over the last second minus mean error over the first second, rad.
    pub drift_rad: f64,
    /// Mean error over the last second, rad.
    pub final_error_rad: f64,
}

/// Angle error metrics of `estimate(t)` against `truth(t)`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_sim::sim::angle_error_metrics;
/// // An estimate drifting at 1 mrad/s over 10 s: the means of the first and last second are
/// // 0.5 and 9.5 mrad, so the drift is 9 mrad.
/// let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
/// let truth = vec![0.0; t.len()];
/// let est: Vec<f64> = t.iter().map(|t| 1e-3 * t).collect();
/// let m = angle_error_metrics(&t, &est, &truth).unwrap();
/// assert_relative_eq!(m.drift_rad, 9e-3, epsilon = 2e-5);
/// assert_relative_eq!(m.max_abs_rad, 1e-2, epsilon = 1e-12);
/// ```
pub fn angle_error_metrics(
    t: &[f64],
    estimate: &[f64],
    truth: &[f64],
) -> Result<AngleErrorMetrics, MetricsError> {
    check_series(t, estimate)?;
    check_series(t, truth)?;
    let e: Vec<f64> = estimate.iter().zip(truth).map(|(a, b)| a - b).collect();
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let mean_where = |pred: &dyn Fn(f64) -> bool| {
        let sel: Vec<f64> = t
            .iter()
            .zip(&e)
            .filter(|(t, _)| pred(**t))
            .map(|(_, e)| *e)
            .collect();
        if sel.is_empty() {
            0.0
        } else {
            sel.iter().sum::<f64>() / sel.len() as f64
        }
    };
    let first = mean_where(&|t| t <= t0 + 1.0);
    let last = mean_where(&|t| t >= t1 - 1.0);
    Ok(AngleErrorMetrics {
        rms_rad: rms(&e)?,
        max_abs_rad: e.iter().fold(0.0, |m, v| v.abs().max(m)),
        drift_rad: last - first,
        final_error_rad: last,
    })
}

/// Median and worst of a set of values; `worst` is the largest unless `larger_is_worse` is
/// false. NaNs are ignored; `None` when no value is left.
pub fn median_and_worst(values: &[f64], larger_is_worse: bool) -> Option<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    let worst = if larger_is_worse { v[n - 1] } else { v[0] };
    Some((median, worst))
}

/// The value that at least `fraction` (in `(0, 1]`) of the runs are no worse than, by the
/// nearest-rank rule: of `n` values sorted best first, the `ceil(fraction * n)`-th. `fraction`
/// 1 is the worst, 0.5 the lower median. NaNs are ignored; `None` when no value is left or
/// `fraction` is outside `(0, 1]`.
pub fn no_worse_than_fraction(values: &[f64], larger_is_worse: bool, fraction: f64) -> Option<f64> {
    if !(fraction > 0.0 && fraction <= 1.0) {
        return None;
    }
    let mut v: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    if !larger_is_worse {
        v.reverse();
    }
    // The rank is at least 1 and at most n for a fraction in (0, 1].
    let rank = (fraction * v.len() as f64).ceil() as usize;
    Some(v[rank.clamp(1, v.len()) - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn nearest_rank_fractions() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(no_worse_than_fraction(&v, true, 0.99), Some(99.0));
        assert_eq!(no_worse_than_fraction(&v, true, 1.0), Some(100.0));
        assert_eq!(no_worse_than_fraction(&v, true, 0.5), Some(50.0));
        assert_eq!(no_worse_than_fraction(&v, false, 0.99), Some(2.0));
        // 1000 runs: the 990th best; the ten worst lie beyond it.
        let w: Vec<f64> = (1..=1000).map(f64::from).collect();
        assert_eq!(no_worse_than_fraction(&w, true, 0.99), Some(990.0));
        assert_eq!(
            no_worse_than_fraction(&[f64::NAN, 3.0], true, 0.99),
            Some(3.0)
        );
        assert_eq!(no_worse_than_fraction(&[], true, 0.99), None);
        assert_eq!(no_worse_than_fraction(&v, true, 0.0), None);
        assert_eq!(no_worse_than_fraction(&v, true, 1.5), None);
    }

    #[test]
    fn overshoot_matches_second_order_formula() {
        // Mp = exp(-zeta pi / sqrt(1 - zeta^2)); zeta = 0.5 gives 16.3 %.
        let t: Vec<f64> = (0..=20_000).map(|k| f64::from(k) * 1e-3).collect();
        let zeta: f64 = 0.5;
        let wn = 4.0;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let y: Vec<f64> = t
            .iter()
            .map(|t| {
                1.0 - (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
            })
            .collect();
        let m = step_metrics(&t, &y, 0.0, 20.0, 0.0, 1.0, 0.02).unwrap();
        let mp = (-zeta * core::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp() * 100.0;
        // Sampling at 1 ms resolves the peak to 1e-5 of the step.
        assert_relative_eq!(m.overshoot_pct, mp, epsilon = 1e-3);
        // The response stays inside its decay envelope exp(-zeta wn t) / sqrt(1 - zeta^2),
        // which enters the 2 % band at ln(1 / (0.02 sqrt(1 - zeta^2))) / (zeta wn) = 2.03 s;
        // the last band exit is before that but after the second peak (t = 2 pi / wd = 1.8 s).
        let envelope = (1.0 / (0.02 * (1.0 - zeta * zeta).sqrt())).ln() / (zeta * wn);
        let ts = m.settling_time_s.unwrap();
        assert!(ts > 1.6 && ts <= envelope, "{ts} vs {envelope}");
        assert!(m.steady_state_error.abs() < 1e-6);
    }

    #[test]
    fn downward_step_and_never_settling() {
        let t: Vec<f64> = (0..=100).map(|k| f64::from(k) * 0.01).collect();
        // Goes from 1.5 down to 0.9 linearly and stays: target 0.8 never reached within 2 cm.
        let y: Vec<f64> = t.iter().map(|t| (1.5 - 0.6 * t * 2.0).max(0.9)).collect();
        let m = step_metrics(&t, &y, 0.0, 1.0, 1.5, 0.8, 0.02).unwrap();
        assert_eq!(m.settling_time_s, None);
        assert_relative_eq!(m.steady_state_error, -0.1, epsilon = 1e-9);
        assert_eq!(m.rise_time_s, None); // 90 % of 0.7 m down is 0.87 m, never reached
    }

    #[test]
    fn bad_input_is_an_error_not_a_number() {
        assert_eq!(rms(&[]), Err(MetricsError::NoSamples));
        assert_eq!(rms(&[f64::NAN]), Err(MetricsError::NonFinite));
        assert_eq!(
            step_metrics(&[0.0], &[0.0], 0.0, 1.0, 1.0, 1.0, 0.1),
            Err(MetricsError::ZeroStep)
        );
        assert_eq!(
            circle_radial_error_pct(&[1.0], &[1.0], [0.0, 0.0], 0.0),
            Err(MetricsError::BadParameter)
        );
    }

    #[test]
    fn median_and_worst_of_odd_and_even_sets() {
        assert_eq!(median_and_worst(&[3.0, 1.0, 2.0], true), Some((2.0, 3.0)));
        assert_eq!(
            median_and_worst(&[4.0, 1.0, f64::NAN, 2.0, 3.0], false),
            Some((2.5, 1.0))
        );
        assert_eq!(median_and_worst(&[], true), None);
    }
}
