//! Gyro noise terms from an Allan deviation curve: angle random walk, bias instability, rate
//! random walk and rate ramp (IEEE Std 952 slopes -1/2, 0, +1/2, +1).

use crate::allan::{AllanDeviation, AllanError, AllanPoint};
use num_traits::Float;

/// sqrt(2 ln 2 / pi) = 0.664: the flat floor of the Allan deviation of flicker (bias
/// instability) noise B is `0.664 B`, so B = floor / 0.664.
pub const FLICKER_FLOOR_FACTOR: f64 = 0.664_282_473_297_707_6;

/// One identified noise term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseTerm {
    /// The coefficient (units: see the field of [`GyroNoise`] that holds it).
    pub value: f64,
    /// Smallest averaging time (s) of the grid points where this term dominates the fit.
    pub tau_min_s: f64,
    /// Largest averaging time (s) of the grid points where this term dominates the fit.
    pub tau_max_s: f64,
}

/// A noise term, or the statement that the curve does not show it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseEstimate {
    /// Identified, with the tau range it came from.
    Identified(NoiseTerm),
    /// The curve has no region where this term dominates (for bias instability: no flat
    /// region), so no value is given.
    NotIdentifiable,
}

impl NoiseEstimate {
    /// The term, if identified.
    pub fn term(&self) -> Option<NoiseTerm> {
        match self {
            Self::Identified(t) => Some(*t),
            Self::NotIdentifiable => None,
        }
    }

    /// The value, if identified.
    pub fn value(&self) -> Option<f64> {
        self.term().map(|t| t.value)
    }
}

/// The noise terms of one gyro axis. Units follow the samples' unit u (rad/s for a gyro).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroNoise {
    /// Angle random walk N (u sqrt(s), rad/sqrt(s) for rad/s samples): the -1/2 line read at
    /// tau = 1 s. Per-sample white noise: N / sqrt(dt) (equation 3.11).
    pub angle_random_walk: NoiseEstimate,
    /// Bias instability B (u): the flat floor divided by 0.664.
    pub bias_instability: NoiseEstimate,
    /// Rate random walk K (u / sqrt(s)): the +1/2 line read at tau = 3 s.
    pub rate_random_walk: NoiseEstimate,
    /// Rate ramp R (u / s): the +1 line, sigma = R tau / sqrt(2) (a linearly drifting bias).
    pub rate_ramp: NoiseEstimate,
    /// The lowest point of the curve (the thesis' "BS at tau", Table 3.3).
    pub minimum: AllanPoint,
}

const TERMS: usize = 4;

/// Basis of the Allan variance: white, flicker, random walk, ramp.
fn basis(tau: f64) -> [f64; TERMS] {
    [1.0 / tau, 1.0, tau / 3.0, tau * tau / 2.0]
}

/// Identifies the noise terms of an Allan deviation curve.
///
/// The Allan variance of independent noises adds:
/// `sigma^2(tau) = N^2 / tau + (0.664 B)^2 + K^2 tau / 3 + R^2 tau^2 / 2`.
/// The coefficients are fitted jointly by least squares on the relative variance residual
/// `(sigma_hat^2 - model) / model`, each point weighted by its effective number of
/// independent clusters (clusters / m), with every coefficient constrained to be positive
/// (all subsets are tried; one reweighting pass). A fitted term that dominates the model at no
/// grid point is reported as [`NoiseEstimate::NotIdentifiable`] and the rest are refitted
/// without it; so white noise plus random walk gives no bias instability, whatever the noise
/// of the curve. Each identified term carries the tau range where it dominates.
///
/// Reading the coefficients off the model is the slope method of IEEE Std 952 (N at tau =
/// 1 s on the -1/2 line, K at tau = 3 s on the +1/2 line, B from the floor / 0.664) without its
/// bias: where two terms overlap, the joint fit separates them.
///
/// # Example
/// ```
/// use quad_sensors::{AllanDeviation, Gyro, GyroAxis, GyroConfig, BiasWalk, TauGrid, identify_gyro_noise};
/// let axis = GyroAxis {
///     constant_bias_rad_s: 0.01,
///     bias_drift_rad_s2: 0.0,
///     angle_random_walk_rad_sqrt_s: 0.002,
///     bias_walk: BiasWalk::None,
/// };
/// let mut gyro = Gyro::new(GyroConfig { rate_hz: 100.0, axes: [axis; 3] }, 11).unwrap();
/// let y: Vec<f64> = (0..20_000)
///     .map(|k| f64::from(gyro.sample(k as f64 / 100.0, [0.0; 3]).unwrap().value().unwrap()[0]))
///     .collect();
/// let adev = AllanDeviation::compute_alloc(&y, 100.0, TauGrid::Octave).unwrap();
/// let noise = identify_gyro_noise(&adev).unwrap();
/// approx::assert_relative_eq!(noise.angle_random_walk.value().unwrap(), 0.002, max_relative = 0.05);
/// assert!(noise.bias_instability.value().is_none());
/// ```
pub fn identify_gyro_noise(curve: &AllanDeviation) -> Result<GyroNoise, AllanError> {
    let mut pts = [(0.0f64, 0.0f64, 0.0f64); crate::allan::MAX_ALLAN_POINTS];
    let mut n = 0;
    for p in curve.points() {
        let s2 = p.variance();
        if s2 > 0.0 && s2.is_finite() {
            let edf = (p.clusters as f64 / p.averaging_factor as f64).max(1.0);
            pts[n] = (p.tau_s, s2, Float::sqrt(edf));
            n += 1;
        }
    }
    if n < 2 {
        return Err(AllanError::TooFewPoints);
    }
    let pts = &pts[..n];
    let mut allowed = [true; TERMS];
    let coeffs = loop {
        let Some(c) = best_fit(pts, allowed) else {
            return Err(AllanError::TooFewPoints);
        };
        let dom = dominance(pts, &c);
        let mut changed = false;
        for j in 0..TERMS {
            if c[j] > 0.0 && dom[j].is_none() {
                allowed[j] = false;
                changed = true;
            }
        }
        if !changed {
            break (c, dom);
        }
    };
    let (c, dom) = coeffs;
    let estimate = |j: usize, scale: f64| match dom[j] {
        Some((lo, hi)) if c[j] > 0.0 => NoiseEstimate::Identified(NoiseTerm {
            value: Float::sqrt(c[j]) / scale,
            tau_min_s: lo,
            tau_max_s: hi,
        }),
        _ => NoiseEstimate::NotIdentifiable,
    };
    Ok(GyroNoise {
        angle_random_walk: estimate(0, 1.0),
        bias_instability: estimate(1, FLICKER_FLOOR_FACTOR),
        rate_random_walk: estimate(2, 1.0),
        rate_ramp: estimate(3, 1.0),
        minimum: curve.minimum(),
    })
}

/// For each term, the tau range of the points where it is the largest of the fitted terms.
fn dominance(pts: &[(f64, f64, f64)], c: &[f64; TERMS]) -> [Option<(f64, f64)>; TERMS] {
    let mut dom = [None; TERMS];
    for &(tau, _, _) in pts {
        let f = basis(tau);
        let mut best = None;
        let mut best_v = 0.0;
        for j in 0..TERMS {
            let v = c[j] * f[j];
            if c[j] > 0.0 && v > best_v {
                best_v = v;
                best = Some(j);
            }
        }
        if let Some(j) = best {
            dom[j] = Some(match dom[j] {
                None => (tau, tau),
                Some((lo, hi)) => (f64::min(lo, tau), f64::max(hi, tau)),
            });
        }
    }
    dom
}

/// The positive-coefficient subset fit of least weighted residual, then one reweighting pass.
fn best_fit(pts: &[(f64, f64, f64)], allowed: [bool; TERMS]) -> Option<[f64; TERMS]> {
    let mut best: Option<([f64; TERMS], f64, u32)> = None;
    for mask in 1u32..(1 << TERMS) {
        if (0..TERMS).any(|j| mask & (1 << j) != 0 && !allowed[j])
            || mask.count_ones() as usize >= pts.len()
        {
            continue;
        }
        if let Some((c, sse)) = solve_subset(pts, mask, None)
            && best.is_none_or(|(_, b, _)| sse < b)
        {
            best = Some((c, sse, mask));
        }
    }
    let (c, _, mask) = best?;
    Some(solve_subset(pts, mask, Some(&c)).map_or(c, |(c2, _)| c2))
}

#[allow(
    clippy::needless_range_loop,
    reason = "Gaussian elimination reads clearest with indices"
)]
/// Weighted least squares of the relative residual on the terms in `mask`. The residual is
/// relative to the measured variance, or to the model `reference` when given. `None` when the
/// system is singular or a coefficient is not positive.
fn solve_subset(
    pts: &[(f64, f64, f64)],
    mask: u32,
    reference: Option<&[f64; TERMS]>,
) -> Option<([f64; TERMS], f64)> {
    let idx: [usize; TERMS] = core::array::from_fn(|j| j);
    let cols = |j: &&usize| mask & (1 << **j) != 0;
    let mut sel = [0usize; TERMS];
    let mut k = 0;
    for &j in idx.iter().filter(cols) {
        sel[k] = j;
        k += 1;
    }
    let sel = &sel[..k];
    let row = |&(tau, s2, w): &(f64, f64, f64)| -> ([f64; TERMS], f64) {
        let f = basis(tau);
        let d = match reference {
            Some(c) => (0..TERMS).map(|j| c[j] * f[j]).sum::<f64>(),
            None => s2,
        };
        let mut a = [0.0; TERMS];
        for (aj, &j) in a.iter_mut().zip(sel) {
            *aj = w * f[j] / d;
        }
        (a, w * s2 / d)
    };
    let mut g = [[0.0f64; TERMS]; TERMS];
    let mut h = [0.0f64; TERMS];
    for p in pts {
        let (a, b) = row(p);
        for r in 0..k {
            h[r] += a[r] * b;
            for s in 0..k {
                g[r][s] += a[r] * a[s];
            }
        }
    }
    // Column scaling, then Gaussian elimination with partial pivoting.
    let mut scale = [1.0f64; TERMS];
    for r in 0..k {
        if g[r][r].is_nan() || g[r][r] <= 0.0 {
            return None;
        }
        scale[r] = Float::sqrt(g[r][r]);
    }
    for r in 0..k {
        h[r] /= scale[r];
        for s in 0..k {
            g[r][s] /= scale[r] * scale[s];
        }
    }
    for col in 0..k {
        let piv = (col..k).max_by(|&a, &b| g[a][col].abs().total_cmp(&g[b][col].abs()))?;
        if g[piv][col].abs() < 1e-13 {
            return None;
        }
        g.swap(col, piv);
        h.swap(col, piv);
        for r in col + 1..k {
            let f = g[r][col] / g[col][col];
            for s in col..k {
                g[r][s] -= f * g[col][s];
            }
            h[r] -= f * h[col];
        }
    }
    let mut x = [0.0f64; TERMS];
    for r in (0..k).rev() {
        let mut v = h[r];
        for s in r + 1..k {
            v -= g[r][s] * x[s];
        }
        x[r] = v / g[r][r];
    }
    let mut c = [0.0f64; TERMS];
    for (r, &j) in sel.iter().enumerate() {
        let v = x[r] / scale[r];
        if !(v > 0.0 && v.is_finite()) {
            return None;
        }
        c[j] = v;
    }
    let sse = pts
        .iter()
        .map(|p| {
            let (a, b) = row(p);
            let fit: f64 = (0..k).map(|r| a[r] * c[sel[r]]).sum();
            (b - fit) * (b - fit)
        })
        .sum();
    Some((c, sse))
}
