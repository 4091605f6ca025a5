//! Stages 2 and 3: the rotor drag coefficients from the accelerometer's x and y axes, and the
//! flapping moment coefficient from the gyro (method in the module doc of [`super`]).

use core::ops::Range;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use quad_dynamics::{Allocation, EulerAngles};

use super::motor::MotorFit;
use super::regression::SharedSlope;
use super::{IdentConfig, IdentError, IdentSample, ParameterEstimate};

/// Stage 2's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DragFit {
    /// `mu_x`, `mu_y`, N s^2 / (rad m).
    pub(super) mu: [ParameterEstimate; 2],
    /// Residual standard deviation of the x and y fits, pooled, m/s^2.
    pub(super) residual_m_s2: f64,
    /// Windows used.
    pub(super) windows: usize,
}

/// A gap between two samples longer than this many median sample periods (a driver that
/// stalled or recalibrated) ends a kinematic window: the velocity is not carried across it.
const GAP_PERIODS: f64 = 10.0;

/// Consecutive windows of about `window_s` from `start`, each ending early at a gap in time
/// (see [`GAP_PERIODS`]); a last piece shorter than half a window joins the one before it
/// unless a gap separates them.
fn windows(samples: &[IdentSample], start: usize, window_s: f64) -> Vec<Range<usize>> {
    let mut steps: Vec<f64> = samples
        .windows(2)
        .map(|p| p[1].time_s - p[0].time_s)
        .collect();
    steps.sort_by(f64::total_cmp);
    let max_gap_s = GAP_PERIODS * steps.get(steps.len() / 2).copied().unwrap_or(f64::INFINITY);
    // `gap_after[k]`: a gap follows sample k.
    let gap_after =
        |k: usize| k + 1 < samples.len() && samples[k + 1].time_s - samples[k].time_s > max_gap_s;
    let mut out: Vec<(Range<usize>, bool)> = Vec::new();
    let mut a = start;
    while a < samples.len() {
        let t_end = samples[a].time_s + window_s;
        let mut b = a + samples[a..].partition_point(|s| s.time_s < t_end);
        b = b.max(a + 1);
        let gap = (a..b).find(|&k| gap_after(k));
        if let Some(k) = gap {
            b = k + 1;
        }
        // The flag: this window ends at a gap, so nothing joins it from behind.
        out.push((a..b, gap.is_some()));
        a = b;
    }
    if out.len() > 1
        && let Some((last, _)) = out.last()
        && samples[last.end - 1].time_s - samples[last.start].time_s < 0.5 * window_s
        && !out[out.len() - 2].1
    {
        let (last, _) = out.pop().unwrap_or_default();
        if let Some((prev, _)) = out.last_mut() {
            prev.end = last.end;
        }
    }
    out.into_iter().map(|(r, _)| r).collect()
}

/// Body-to-earth rotations over a window: the logged attitude at its first sample, then the
/// gyro (mean of the two ends of each interval).
fn attitude_track(samples: &[IdentSample], range: &Range<usize>) -> Vec<Matrix3<f64>> {
    let [r, p, y] = samples[range.start].attitude_rad;
    let mut q: UnitQuaternion<f64> = EulerAngles::new(r, p, y).to_quaternion();
    let mut out = Vec::with_capacity(range.len());
    out.push(*q.to_rotation_matrix().matrix());
    for k in range.start + 1..range.end {
        let h = samples[k].time_s - samples[k - 1].time_s;
        let w0 = Vector3::from(samples[k - 1].gyro_rad_s);
        let w1 = Vector3::from(samples[k].gyro_rad_s);
        q *= UnitQuaternion::from_scaled_axis((w0 + w1) * (0.5 * h));
        out.push(*q.to_rotation_matrix().matrix());
    }
    out
}

/// Nuisance columns per window and axis in stage 2: the accelerometer offset, and the
/// velocity's constant, ramp and parabola in the earth frame (the start velocity; an offset of
/// the anchoring attitude or an accelerometer bias; a gyro bias, which tilts the propagated
/// attitude linearly in time), each seen through the body axis and scaled by `S`.
const NUISANCE: usize = 10;

/// Stage 2.
pub(super) fn fit_rotor_drag(
    samples: &[IdentSample],
    start: usize,
    speeds: &[[f64; 4]],
    config: &IdentConfig,
) -> Result<DragFit, IdentError> {
    let g = config.vehicle.gravity_m_s2;
    let m = config.vehicle.mass_kg;
    let mut fits = [SharedSlope::default(); 2];
    let wins = windows(samples, start, config.window_s);
    for range in &wins {
        let rot = attitude_track(samples, range);
        let n = range.len();
        let t0 = samples[range.start].time_s;
        // V: the earth-frame velocity change since the window start, trapezoidal.
        let mut v = Vector3::zeros();
        let mut prev_a: Option<Vector3<f64>> = None;
        let mut vel = Vec::with_capacity(n);
        for (i, k) in range.clone().enumerate() {
            let a = rot[i] * Vector3::from(samples[k].accel_m_s2) - Vector3::new(0.0, 0.0, g);
            if let Some(pa) = prev_a {
                v += (pa + a) * (0.5 * (samples[k].time_s - samples[k - 1].time_s));
            }
            prev_a = Some(a);
            vel.push(v);
        }
        for (axis, fit) in fits.iter_mut().enumerate() {
            let mut z = Vec::with_capacity(n);
            let mut y = Vec::with_capacity(n);
            let mut nuisance: Vec<Vec<f64>> =
                (0..NUISANCE).map(|_| Vec::with_capacity(n)).collect();
            for (i, k) in range.clone().enumerate() {
                let s: f64 = speeds[k].iter().sum();
                let col = rot[i].column(axis);
                let dt = samples[k].time_s - t0;
                z.push(-s * col.dot(&vel[i]));
                y.push(samples[k].accel_m_s2[axis]);
                nuisance[0].push(1.0);
                for j in 0..3 {
                    nuisance[1 + j].push(s * col[j]);
                    nuisance[4 + j].push(s * col[j] * dt);
                    nuisance[7 + j].push(s * col[j] * dt * dt);
                }
            }
            fit.add_block(&z, &y, &nuisance);
        }
    }
    let mut mu = [ParameterEstimate {
        value: 0.0,
        std_error: 0.0,
    }; 2];
    let mut res2 = 0.0;
    for axis in 0..2 {
        let (c, se, s) = fits[axis]
            .solve()
            .ok_or(IdentError::NotExcited(if axis == 0 {
                "the rotor drag along body x (fly pitch steps)"
            } else {
                "the rotor drag along body y (fly roll steps)"
            }))?;
        mu[axis] = ParameterEstimate {
            value: c * m,
            std_error: se * m,
        };
        res2 += s * s / 2.0;
    }
    Ok(DragFit {
        mu,
        residual_m_s2: res2.sqrt(),
        windows: wins.len(),
    })
}

/// `integral of omega^2` over an interval of `h` s on which the speed relaxes from `w` toward
/// the held command `c` with time constant `tau`: with `d = w - c`,
/// `c^2 h + 2 c d tau (1 - e^(-h/tau)) + d^2 tau / 2 (1 - e^(-2h/tau))`.
fn speed_square_integral(w: f64, c: f64, tau: f64, h: f64) -> f64 {
    let d = w - c;
    let e1 = -(-h / tau).exp_m1();
    let e2 = -(-2.0 * h / tau).exp_m1();
    c * c * h + 2.0 * c * d * tau * e1 + d * d * 0.5 * tau * e2
}

/// Stage 3.
pub(super) fn fit_flapping(
    samples: &[IdentSample],
    start: usize,
    speeds: &[[f64; 4]],
    motor: &MotorFit,
    drag: &DragFit,
    config: &IdentConfig,
) -> Result<ParameterEstimate, IdentError> {
    let p = &config.vehicle;
    let m = p.mass_kg;
    let inertia = p.inertia_kg_m2;
    let allocation = Allocation::new(
        motor.thrust_coefficient.value,
        p.motor_drag_coefficient(),
        p.arm_length_m,
    )
    .map_err(|_| IdentError::NotExcited("the thrust (k_T must be positive)"))?;
    let mat = allocation.matrix();
    let c = [drag.mu[0].value / m, drag.mu[1].value / m];
    // The drag moment is seen through the rotor drag (S v_b = -f / c): without a positive rotor
    // drag on both axes there is nothing to divide by.
    if !c.iter().all(|c| c.is_finite() && *c > 0.0) {
        return Err(IdentError::NotExcited(
            "the flapping moment (the log shows no positive rotor drag on both axes)",
        ));
    }
    let mut fit = SharedSlope::default();
    for range in windows(samples, start, config.window_s) {
        let n = range.len();
        let t0 = samples[range.start].time_s;
        let w0 = samples[range.start].gyro_rad_s;
        // Left side: I (omega - omega_w) - integral(gyroscopic + rotor torque); regressor:
        // the integral of the drag moment per unit k_m, from the accelerometer.
        let mut lhs = [Vec::with_capacity(n), Vec::with_capacity(n)];
        let mut reg = [Vec::with_capacity(n), Vec::with_capacity(n)];
        let mut torque_int = [0.0f64; 2];
        let mut force_int = [0.0f64; 2];
        let gyro_terms = |w: [f64; 3]| {
            [
                (inertia.y - inertia.z) * w[1] * w[2],
                (inertia.z - inertia.x) * w[0] * w[2],
            ]
        };
        for k in range.clone() {
            if k > range.start {
                let j = k - 1;
                let h = samples[k].time_s - samples[j].time_s;
                let mut sq = [0.0; 4];
                for (i, s) in sq.iter_mut().enumerate() {
                    *s = speed_square_integral(
                        speeds[j][i],
                        samples[j].motor_command_rad_s[i],
                        motor.tau_s,
                        h,
                    );
                }
                let (g0, g1) = (
                    gyro_terms(samples[j].gyro_rad_s),
                    gyro_terms(samples[k].gyro_rad_s),
                );
                for axis in 0..2 {
                    let rotor: f64 = (0..4).map(|i| mat[(1 + axis, i)] * sq[i]).sum();
                    torque_int[axis] += rotor + 0.5 * (g0[axis] + g1[axis]) * h;
                    force_int[axis] +=
                        0.5 * (samples[j].accel_m_s2[axis] + samples[k].accel_m_s2[axis]) * h;
                }
            }
            let w = samples[k].gyro_rad_s;
            lhs[0].push(inertia.x * (w[0] - w0[0]) - torque_int[0]);
            lhs[1].push(inertia.y * (w[1] - w0[1]) - torque_int[1]);
            // M_x = k_m S v_by = -(k_m / c_y) f_y;  M_y = -k_m S v_bx = (k_m / c_x) f_x.
            reg[0].push(-force_int[1] / c[1]);
            reg[1].push(force_int[0] / c[0]);
        }
        let t: Vec<f64> = range.clone().map(|k| samples[k].time_s - t0).collect();
        for axis in 0..2 {
            fit.add_block(&reg[axis], &lhs[axis], &[vec![1.0; n], t.clone()]);
        }
    }
    let (km, se, _) = fit.solve().ok_or(IdentError::NotExcited(
        "the flapping moment (fly roll and pitch steps)",
    ))?;
    // The regressor is divided by mu / m: its relative error carries into k_m (the two axes'
    // shares averaged), added in quadrature to the regression's own error.
    let rel_mu = 0.5 * (drag.mu[0].relative_std_error() + drag.mu[1].relative_std_error());
    Ok(ParameterEstimate {
        value: km,
        std_error: se.hypot(km.abs() * rel_mu),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_end_at_gaps() {
        let mut samples: Vec<IdentSample> = (0..3000)
            .map(|k| IdentSample {
                time_s: f64::from(k) * 0.005,
                ..IdentSample::default()
            })
            .collect();
        // A 2 s stall after sample 1000 (t = 5 s).
        for s in &mut samples[1001..] {
            s.time_s += 2.0;
        }
        let w = windows(&samples, 0, 10.0);
        assert_eq!(w, vec![0..1001, 1001..3000]);
        // Without the gap: one 15 s window (the 5 s rest joins it).
        let even: Vec<IdentSample> = (0..3000)
            .map(|k| IdentSample {
                time_s: f64::from(k) * 0.005,
                ..IdentSample::default()
            })
            .collect();
        assert_eq!(windows(&even, 0, 10.0), vec![0..3000]);
    }

    #[test]
    fn speed_square_integral_matches_quadrature() {
        let (w, c, tau, h) = (2800.0, 3100.0, 0.03, 0.005);
        let n = 100_000;
        let dt = h / f64::from(n);
        let numeric: f64 = (0..n)
            .map(|i| {
                let t = (f64::from(i) + 0.5) * dt;
                let v = c + (w - c) * (-t / tau).exp();
                v * v * dt
            })
            .sum();
        approx::assert_relative_eq!(
            speed_square_integral(w, c, tau, h),
            numeric,
            max_relative = 1e-9
        );
    }
}
