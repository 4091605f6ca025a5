//! Each discrete filter is the bilinear transform of its continuous transfer function.
//!
//! Method (first principles, independent of the filters' algebra): the frequency response of
//! an LTI discrete filter is the DTFT of its impulse response, `H_d(e^{j w}) = Σ h_k e^{-j w k}`;
//! the bilinear transform maps `z = e^{j w}` to `s = (2/T) (z - 1)/(z + 1) = j (2/T) tan(w/2)`,
//! so `H_d(e^{j w})` must equal `H_c(j (2/T) tan(w/2))` at every `w`. Each filter's impulse
//! response is measured through its public API and compared with the continuous transfer
//! function of the thesis' block diagram. The first-order filters' coefficients are also read
//! off the impulse response and compared with the analytic `a = (2 tau - T)/(2 tau + T)`,
//! `b = T/(2 tau + T)`.
//!
//! Tolerance: the impulse response is computed in f32 (relative rounding 6e-8 per step, a few
//! operations per step, errors decaying with the pole), so the DTFT is accurate to about
//! 1e-6 of `Σ |h_k|`; 2e-5 of `Σ |h_k|` leaves margin yet is far below the differences a wrong
//! coefficient makes (the thesis' own 4.9 form misses by > 1e-2 at high frequency, see
//! `thesis_4_9_form_is_not_the_bilinear_transform`).

use approx::assert_relative_eq;
use quad_estimators::*;

#[derive(Clone, Copy, Debug)]
struct C(f64, f64);
impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
    fn re(x: f64) -> C {
        C(x, 0.0)
    }
}

/// DTFT of `h` at `w` rad/sample.
fn dtft(h: &[f64], w: f64) -> C {
    h.iter().enumerate().fold(C(0.0, 0.0), |acc, (k, &hk)| {
        let ph = -w * k as f64;
        acc.add(C(hk * ph.cos(), hk * ph.sin()))
    })
}

/// `s` that the bilinear transform assigns to `z = e^{j w}`.
fn s_of(w: f64, t: f64) -> C {
    C(0.0, 2.0 / t * (w / 2.0).tan())
}

const FREQS: [f64; 7] = [0.003, 0.03, 0.1, 0.5, 1.0, 2.0, 3.0];

fn check_response(h: &[f64], t: f64, hc: impl Fn(C) -> C, what: &str) {
    let l1: f64 = h.iter().map(|x| x.abs()).sum();
    for w in FREQS {
        let d = dtft(h, w);
        let c = hc(s_of(w, t));
        let err = d.sub(c).abs();
        assert!(
            err <= 2e-5 * l1,
            "{what}: w = {w}: discrete {d:?} vs bilinear of continuous {c:?} (err {err}, l1 {l1})"
        );
    }
}

/// Cases: (tau, T) with tau / T from 0.6 to 40 (beyond, the impulse response needs more
/// samples than a debug test should run; the algebra does not depend on the ratio).
const CASES: [(f32, f32); 5] = [
    (0.1, 0.005),
    (0.5, 0.04),
    (2.0, 0.05),
    (0.03, 0.05),
    (1.0, 1.0 / 30.0),
];

fn len_for(tau: f32, t: f32) -> usize {
    // The pole a = (2 tau - T)/(2 tau + T) ~ exp(-T/tau): 40 tau/T samples decay it below 1e-17.
    (40.0 * tau / t) as usize + 50
}

#[test]
fn low_pass_is_bilinear_of_first_order_lag() {
    for (tau, t) in CASES {
        let mut f = LowPass::new(tau).unwrap();
        f.reset(0.0).unwrap();
        let h: Vec<f64> = (0..len_for(tau, t))
            .map(|k| f.update(if k == 0 { 1.0 } else { 0.0 }, t).unwrap() as f64)
            .collect();
        let (tau, t) = (tau as f64, t as f64);
        check_response(
            &h,
            t,
            |s| C::re(1.0).div(C::re(tau).mul(s).add(C::re(1.0))),
            "LowPass",
        );
        // Coefficients: h0 = b, h1 = b (1 + a), h2 = a h1. The filter computes relative to
        // its input (exact DC), so the impulse response carries absolute rounding of a few
        // eps of the unit impulse: 1e-6 absolute.
        let a = (2.0 * tau - t) / (2.0 * tau + t);
        let b = t / (2.0 * tau + t);
        assert_relative_eq!(h[0], b, epsilon = 1e-6);
        assert_relative_eq!(h[1], b * (1.0 + a), epsilon = 1e-6);
        assert_relative_eq!(h[2], a * h[1], epsilon = 1e-6);
    }
}

#[test]
fn high_pass_integrator_is_bilinear_of_tau_over_tau_s_plus_one() {
    for (tau, t) in CASES {
        let mut f = HighPassGyroIntegrator::new(tau).unwrap();
        f.update(0.0, t).unwrap(); // zero previous rate
        let h: Vec<f64> = (0..len_for(tau, t))
            .map(|k| f.update(if k == 0 { 1.0 } else { 0.0 }, t).unwrap() as f64)
            .collect();
        let (tau, t) = (tau as f64, t as f64);
        check_response(
            &h,
            t,
            |s| C::re(tau).div(C::re(tau).mul(s).add(C::re(1.0))),
            "HighPassGyroIntegrator",
        );
        let a = (2.0 * tau - t) / (2.0 * tau + t);
        assert_relative_eq!(h[0], tau * t / (2.0 * tau + t), max_relative = 1e-6);
        assert_relative_eq!(h[2] / h[1], a, epsilon = 1e-6);
    }
}

#[test]
fn complementary_is_bilinear_of_both_paths() {
    for (tau, t) in CASES {
        let n = len_for(tau, t);
        // Accelerometer path: 1 / (tau s + 1).
        let mut f = ComplementaryFilter::new(tau).unwrap();
        f.reset(0.0).unwrap();
        f.update(0.0, 0.0, t).unwrap();
        let ha: Vec<f64> = (0..n)
            .map(|k| f.update(0.0, if k == 0 { 1.0 } else { 0.0 }, t).unwrap() as f64)
            .collect();
        // Gyro path: tau / (tau s + 1).
        let mut f = ComplementaryFilter::new(tau).unwrap();
        f.reset(0.0).unwrap();
        f.update(0.0, 0.0, t).unwrap();
        let hg: Vec<f64> = (0..n)
            .map(|k| f.update(if k == 0 { 1.0 } else { 0.0 }, 0.0, t).unwrap() as f64)
            .collect();
        let (tau, t) = (tau as f64, t as f64);
        check_response(
            &ha,
            t,
            |s| C::re(1.0).div(C::re(tau).mul(s).add(C::re(1.0))),
            "Complementary (accel)",
        );
        check_response(
            &hg,
            t,
            |s| C::re(tau).div(C::re(tau).mul(s).add(C::re(1.0))),
            "Complementary (gyro)",
        );
        // The two paths sum to the identity on the angle: gyro path = tau * accel path.
        for (g, a) in hg.iter().zip(&ha) {
            assert_relative_eq!(*g, tau * a, epsilon = 1e-6, max_relative = 1e-5);
        }
    }
}

#[test]
fn low_pass_derivative_is_bilinear_of_s_over_tau_s_plus_one() {
    for (tau, t) in CASES {
        let mut f = LowPassDerivative::new(tau).unwrap();
        f.reset(0.0, 0.0).unwrap();
        let h: Vec<f64> = (0..len_for(tau, t))
            .map(|k| f.update(if k == 0 { 1.0 } else { 0.0 }, t).unwrap() as f64)
            .collect();
        let (tau, t) = (tau as f64, t as f64);
        check_response(
            &h,
            t,
            |s| s.div(C::re(tau).mul(s).add(C::re(1.0))),
            "LowPassDerivative",
        );
        // 4.29: V_0 = (2T/(2 tau + T)) * (1 - 0)/T.
        assert_relative_eq!(h[0], 2.0 / (2.0 * tau + t), max_relative = 1e-6);
    }
}

#[test]
fn position_complementary_is_bilinear_of_all_four_paths() {
    for (tau, zeta, t) in [
        (0.5_f32, 1.0_f32, 1.0_f32 / 30.0),
        (0.2, 0.7, 0.01),
        (1.0, 1.5, 0.05),
    ] {
        let cfg = PositionComplementaryConfig {
            time_constant_s: tau,
            damping_ratio: zeta,
        };
        let n = len_for(tau, t) * 2;
        let run = |dz: f32, da: f32| -> (Vec<f64>, Vec<f64>) {
            let mut f = PositionComplementaryFilter::new(cfg).unwrap();
            f.reset(PositionVelocity::default()).unwrap();
            let (mut p, mut v) = (Vec::new(), Vec::new());
            for k in 0..n {
                let (z, a) = if k == 0 { (dz, da) } else { (0.0, 0.0) };
                let e = f.update(z, a, t).unwrap();
                p.push(e.position_m as f64);
                v.push(e.velocity_m_s as f64);
            }
            (p, v)
        };
        let (pz, vz) = run(1.0, 0.0);
        let (pa, va) = run(0.0, 1.0);
        let [k1, k2] = cfg.gains().map(f64::from);
        let t = t as f64;
        let den = move |s: C| s.mul(s).add(C::re(k1).mul(s)).add(C::re(k2));
        check_response(
            &pz,
            t,
            |s| C::re(k1).mul(s).add(C::re(k2)).div(den(s)),
            "camera -> position",
        );
        check_response(
            &pa,
            t,
            |s| C::re(1.0).div(den(s)),
            "acceleration -> position",
        );
        check_response(
            &vz,
            t,
            |s| C::re(k2).mul(s).div(den(s)),
            "camera -> velocity",
        );
        check_response(
            &va,
            t,
            |s| s.add(C::re(k1)).div(den(s)),
            "acceleration -> velocity",
        );
    }
}

/// Erratum: the thesis' 4.9 (`Theta_k = a Theta_{k-1} + 2 tau b g_k`) keeps the DC gain but is
/// not the bilinear transform of 4.7: its response differs from `tau/(tau s + 1)` at high
/// frequency, while ours matches (test above).
#[test]
fn thesis_4_9_form_is_not_the_bilinear_transform() {
    let (tau, t) = (0.5_f64, 0.04_f64);
    let a = (2.0 * tau - t) / (2.0 * tau + t);
    let b = t / (2.0 * tau + t);
    // Impulse response of 4.9: h_k = 2 tau b a^k.
    let h: Vec<f64> = (0..2000).map(|k| 2.0 * tau * b * a.powi(k)).collect();
    let w = 2.0;
    let d = dtft(&h, w);
    let c = C::re(tau).div(C::re(tau).mul(s_of(w, t)).add(C::re(1.0)));
    assert!(d.sub(c).abs() > 1e-2, "4.9 would be the bilinear transform");
    // Same DC gain tau.
    assert_relative_eq!(dtft(&h, 0.0).0, tau, max_relative = 1e-9);
}

#[test]
fn low_pass_has_unit_dc_gain() {
    for (tau, t) in CASES {
        let mut f = LowPass::with_sample_period(tau, t).unwrap();
        f.reset(0.0).unwrap();
        let mut y = 0.0;
        for _ in 0..len_for(tau, t) {
            y = f.step(-3.25).unwrap();
        }
        // Exact fixed point: y = a y + 2 b u with a + 2 b = 1 (to f32 rounding).
        assert_relative_eq!(y, -3.25, max_relative = 1e-5);
    }
}

/// Documented large-dt behaviour: `T` is clamped to `2 tau`, so the pole never turns
/// negative; the output of a low-pass after a long gap is the mean of the last two inputs.
#[test]
fn large_dt_does_not_ring() {
    let mut f = LowPass::new(0.1).unwrap();
    f.reset(0.0).unwrap();
    let y = f.update(1.0, 1e6).unwrap();
    assert_relative_eq!(y, 0.5, max_relative = 1e-6);
    let y = f.update(1.0, 1e6).unwrap();
    assert_relative_eq!(y, 1.0, max_relative = 1e-6);
    // High-pass integrator: settles at tau * mean rate, same sign, no sign flip.
    let mut g = HighPassGyroIntegrator::new(0.5).unwrap();
    g.update(0.2, 0.005).unwrap();
    let a = g.update(0.2, 1e3).unwrap();
    assert_relative_eq!(a, 0.5 * 0.2, max_relative = 1e-5);
    // Alpha complementary: alpha clamps to 1 (the accelerometer angle).
    let mut c = AlphaComplementaryFilter::new(0.5).unwrap();
    c.reset(0.3).unwrap();
    assert_relative_eq!(c.update(0.0, -0.1, 60.0).unwrap(), -0.1);
    // Second-order complementary: a gap of 2 tau or more restarts at the fix, with the mean
    // velocity across the gap.
    let mut p = PositionComplementaryFilter::new(PositionComplementaryConfig::default()).unwrap();
    p.reset(PositionVelocity {
        position_m: 0.0,
        velocity_m_s: 0.0,
    })
    .unwrap();
    let e = p.update(2.0, 0.0, 100.0).unwrap();
    assert_relative_eq!(e.position_m, 2.0);
    assert_relative_eq!(e.velocity_m_s, 0.02, max_relative = 1e-6);
    let e = p.update(2.0, 0.0, 100.0).unwrap();
    assert_relative_eq!(e.position_m, 2.0);
    assert_relative_eq!(e.velocity_m_s, 0.0);
}

/// Erratum (4.27, 4.28): `alpha_1 = (2 tau_1 - T)/(2 tau_1 + T)` is the discrete pole (the
/// impulse response decays by exactly that factor per sample), it lies in `[0, 1)` only for
/// `T <= 2 tau_1` and turns negative beyond (the thesis says it "has to be within [0, 1]"), and
/// `alpha_1 = 1` would be an infinite time constant, so `from_alpha` refuses it.
#[test]
fn low_pass_alpha_is_the_discrete_pole() {
    let (tau, t) = (0.2_f32, 0.05_f32);
    let alpha = (2.0 * tau - t) / (2.0 * tau + t);
    let mut f = LowPass::from_alpha(alpha, t).unwrap();
    assert_relative_eq!(f.time_constant_s(), tau, max_relative = 1e-5);
    f.reset(0.0).unwrap();
    let h: Vec<f32> = (0..6)
        .map(|k| f.update(if k == 0 { 1.0 } else { 0.0 }, t).unwrap())
        .collect();
    for k in 1..5 {
        // Absolute 1e-6: rounding of a unit impulse response (see the coefficient checks).
        assert_relative_eq!(h[k + 1], alpha * h[k], epsilon = 1e-6);
    }
    // T > 2 tau_1: the thesis' alpha_1 is negative, outside its stated range.
    let t_long = 3.0 * tau;
    assert!((2.0 * tau - t_long) / (2.0 * tau + t_long) < 0.0);
    assert!(LowPass::from_alpha(-0.2, t).is_err());
    assert_eq!(
        LowPass::from_alpha(1.0, t),
        Err(EstimatorError::InvalidParameter { name: "alpha" })
    );
}
