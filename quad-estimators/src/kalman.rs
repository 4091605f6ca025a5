//! The small linear Kalman filter shared by the model-based filters: two states (a velocity and
//! an accelerometer bias; a position and the wind) or three (an angle, its rate and the gyro
//! bias).
#![allow(
    clippy::needless_range_loop,
    reason = "matrix products read best as the index sums they are"
)]

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use crate::error::EstimatorError;

/// Largest variance kept, in the state's units squared: a filter left without measurements for
/// a long time stops growing its covariance here, so it stays finite and a later measurement is
/// taken almost whole, as it would be from any very large variance.
pub(crate) const MAX_VARIANCE: f32 = 1.0e6;

/// State `x` of `N` entries with the model
///
/// ```text
/// x+ = F x + u            (F, input u, process noise covariance Q)
/// z  = h . x + noise      (variance r)
/// ```
///
/// `F` and `h` are given by their nonzero entries: the model-based filters' transitions and
/// measurements are sparse (an angle measured alone, a velocity that only decays), and a zero
/// entry costs a dense product as much as any other, since `0 * x` is not `0` for every `x`
/// and so stays in the arithmetic; a listed literal `1` the compiler folds away once the
/// update is inlined into the filter.
///
/// Every prediction and correction keeps the covariance exactly symmetric (the upper triangle
/// is computed and mirrored). [`Kalman::settle`], which a filter calls once per sample after
/// its prediction and corrections, bounds it: variances limited to [`MAX_VARIANCE`], each
/// covariance to `sqrt(p_ii p_jj)`, as Cauchy-Schwarz requires of a covariance. The correction
/// is `P - (P h^T)(P h^T)^T / s`, the Joseph form's value at the optimal gain; rounding may
/// push it slightly off positive semi-definite, which the bounds answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Kalman<const N: usize> {
    pub(crate) x: [f32; N],
    p: [[f32; N]; N],
}

/// A nonzero entry `(row, column, value)` of a transition matrix `F`.
pub(crate) type Entry = (usize, usize, f32);

/// A nonzero entry `(index, value)` of a measurement row `h`.
pub(crate) type HEntry = (usize, f32);

impl<const N: usize> Kalman<N> {
    /// At `x` with independent standard deviations `std`.
    pub(crate) fn new(x: [f32; N], std: [f32; N]) -> Self {
        let mut p = [[0.0; N]; N];
        for i in 0..N {
            p[i][i] = std[i] * std[i];
        }
        let mut k = Self { x, p };
        k.settle();
        k
    }

    /// The covariance (symmetric).
    pub(crate) fn covariance(&self) -> [[f32; N]; N] {
        self.p
    }

    /// Bounds the covariance (symmetric already): once per sample, after the prediction and
    /// the corrections.
    pub(crate) fn settle(&mut self) {
        for i in 0..N {
            self.p[i][i] = self.p[i][i].clamp(0.0, MAX_VARIANCE);
        }
        for i in 0..N {
            for j in 0..i {
                let v = cauchy_schwarz(self.p[i][j], self.p[i][i] * self.p[j][j]);
                self.p[i][j] = v;
                self.p[j][i] = v;
            }
        }
    }

    /// Stores `x` and `p`, whose upper triangle is mirrored into the lower, if every entry is
    /// finite (all or nothing).
    fn commit(&mut self, x: [f32; N], mut p: [[f32; N]; N]) -> Result<(), EstimatorError> {
        for i in 0..N {
            for j in 0..i {
                p[i][j] = p[j][i];
            }
        }
        // One pass without an early exit, so that it vectorises; NaN or infinity anywhere
        // makes the product non-finite.
        let finite = x
            .iter()
            .chain(p.iter().flatten())
            .fold(true, |ok, v| ok & v.is_finite());
        if !finite {
            return Err(EstimatorError::NonFiniteResult);
        }
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// The prediction `x+ = F x + u`, `P+ = F P F^T + Q` (`F` by its nonzero entries, `q`
    /// symmetric positive semi-definite). All or nothing: a non-finite result changes nothing.
    #[inline(always)]
    pub(crate) fn predict(
        &mut self,
        f: &[Entry],
        u: [f32; N],
        q: [[f32; N]; N],
    ) -> Result<(), EstimatorError> {
        let mut x = u;
        let mut fp = [[0.0; N]; N];
        for &(i, k, v) in f {
            x[i] += v * self.x[k];
            for j in 0..N {
                fp[i][j] += v * self.p[k][j];
            }
        }
        let mut p = q;
        for &(j, k, v) in f {
            for i in 0..=j {
                p[i][j] += fp[i][k] * v;
            }
        }
        self.commit(x, p)
    }

    /// `P h^T`, the innovation `z - h x` and its variance `h P h^T + r`.
    #[inline(always)]
    fn innovation(&self, z: f32, h: &[HEntry], r: f32) -> ([f32; N], f32, f32) {
        let mut ph = [0.0; N];
        let mut y = z;
        for &(j, v) in h {
            y -= v * self.x[j];
            for i in 0..N {
                ph[i] += self.p[i][j] * v;
            }
        }
        let mut s = r;
        for &(j, v) in h {
            s += v * ph[j];
        }
        (ph, y, s)
    }

    /// The correction with measurement `z` of variance `r` (> 0), `h` by its nonzero entries.
    /// All or nothing.
    #[inline(always)]
    pub(crate) fn correct(&mut self, z: f32, h: &[HEntry], r: f32) -> Result<(), EstimatorError> {
        let (ph, y, s) = self.innovation(z, h, r);
        // K = P h^T / s; x+ = x + K y; P+ = P - K (P h^T)^T.
        let mut x = self.x;
        let mut p = self.p;
        for i in 0..N {
            let k = ph[i] / s;
            x[i] += k * y;
            for j in i..N {
                p[i][j] -= k * ph[j];
            }
        }
        self.commit(x, p)
    }
}

/// The two-state filter of the drag and wind filters in closed form, with transitions
/// `F = [[a, b], [0, 1]]` and any measurement row `h`: the same filter as `Kalman<2>` with
/// those entries, with less arithmetic (the covariance is stored as its three distinct
/// entries, and no product of a structural zero is formed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Kalman2 {
    pub(crate) x: [f32; 2],
    /// `[p00, p01, p11]`.
    p: [f32; 3],
}

impl Kalman2 {
    /// At `x` with independent standard deviations `std`.
    pub(crate) fn new(x: [f32; 2], std: [f32; 2]) -> Self {
        let mut k = Self {
            x,
            p: [std[0] * std[0], 0.0, std[1] * std[1]],
        };
        k.p = bound2(k.p);
        k
    }

    /// The covariance (symmetric).
    pub(crate) fn covariance(&self) -> [[f32; 2]; 2] {
        let [p00, p01, p11] = self.p;
        [[p00, p01], [p01, p11]]
    }

    /// Stores `x` and `p` if every entry is finite (all or nothing), then bounds `p`.
    fn commit(&mut self, x: [f32; 2], p: [f32; 3]) -> Result<(), EstimatorError> {
        let finite = x.iter().chain(&p).fold(true, |ok, v| ok & v.is_finite());
        if !finite {
            return Err(EstimatorError::NonFiniteResult);
        }
        self.x = x;
        self.p = bound2(p);
        Ok(())
    }

    /// The prediction with `F = [[a, b], [0, 1]]`, input `u` and a diagonal process noise
    /// `q` (each >= 0). All or nothing.
    pub(crate) fn predict(
        &mut self,
        [a, b]: [f32; 2],
        u: [f32; 2],
        q: [f32; 2],
    ) -> Result<(), EstimatorError> {
        let [x0, x1] = self.x;
        let [p00, p01, p11] = self.p;
        // The first row of F P, then (F P) F^T.
        let (f00, f01) = (a * p00 + b * p01, a * p01 + b * p11);
        self.commit(
            [a * x0 + b * x1 + u[0], x1 + u[1]],
            [a * f00 + b * f01 + q[0], f01, p11 + q[1]],
        )
    }

    /// The correction with measurement `z` of variance `r` (> 0) and row `h`. All or nothing.
    pub(crate) fn correct(
        &mut self,
        z: f32,
        [h0, h1]: [f32; 2],
        r: f32,
    ) -> Result<(), EstimatorError> {
        let [x0, x1] = self.x;
        let [p00, p01, p11] = self.p;
        let (ph0, ph1) = (p00 * h0 + p01 * h1, p01 * h0 + p11 * h1);
        let s = h0 * ph0 + h1 * ph1 + r;
        let y = z - (h0 * x0 + h1 * x1);
        let (k0, k1) = (ph0 / s, ph1 / s);
        self.commit(
            [x0 + k0 * y, x1 + k1 * y],
            [p00 - k0 * ph0, p01 - k0 * ph1, p11 - k1 * ph1],
        )
    }
}

/// The bounds of [`Kalman`] on a two-state covariance `[p00, p01, p11]`; for two states they
/// make it positive semi-definite.
fn bound2([p00, p01, p11]: [f32; 3]) -> [f32; 3] {
    let (p00, p11) = (p00.clamp(0.0, MAX_VARIANCE), p11.clamp(0.0, MAX_VARIANCE));
    [p00, cauchy_schwarz(p01, p00 * p11), p11]
}

/// The covariance `v` of two variables whose variances multiply to `limit`, within
/// `sqrt(limit)` as Cauchy-Schwarz requires; compared squared, so the root is taken only when
/// the bound binds.
fn cauchy_schwarz(v: f32, limit: f32) -> f32 {
    if v * v > limit {
        limit.sqrt().copysign(v)
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn check_covariance<const N: usize>(k: &Kalman<N>) -> Result<(), TestCaseError> {
        let p = k.covariance();
        for i in 0..N {
            prop_assert!(p[i][i] >= 0.0 && p[i][i] <= MAX_VARIANCE);
            for j in 0..N {
                prop_assert_eq!(p[i][j], p[j][i]);
                prop_assert!(p[i][j].abs() <= (p[i][i] * p[j][j]).sqrt() * (1.0 + 1e-6) + 1e-30);
            }
        }
        prop_assert!(k.x.iter().all(|v| v.is_finite()));
        Ok(())
    }

    /// Every entry of a dense `F`, zeros included (a listed zero is as good as a missing one).
    fn entries3(f: [[f32; 3]; 3]) -> [Entry; 9] {
        core::array::from_fn(|n| (n / 3, n % 3, f[n / 3][n % 3]))
    }

    fn hentries3(h: [f32; 3]) -> [HEntry; 3] {
        core::array::from_fn(|n| (n, h[n]))
    }

    /// The textbook filter in f64, dense and in the Joseph form, without bounds: what the
    /// sparse f32 filter computes, up to its rounding.
    #[derive(Clone, Copy)]
    struct Dense {
        x: [f64; 3],
        p: [[f64; 3]; 3],
    }

    impl Dense {
        fn predict(&mut self, f: [[f32; 3]; 3], u: [f32; 3], q: [[f32; 3]; 3]) {
            let f = f.map(|r| r.map(f64::from));
            let mut x = u.map(f64::from);
            let mut p = q.map(|r| r.map(f64::from));
            for i in 0..3 {
                for k in 0..3 {
                    x[i] += f[i][k] * self.x[k];
                    for j in 0..3 {
                        for m in 0..3 {
                            p[i][j] += f[i][k] * self.p[k][m] * f[j][m];
                        }
                    }
                }
            }
            (self.x, self.p) = (x, p);
        }

        fn correct(&mut self, z: f32, h: [f32; 3], r: f32) {
            let (h, r) = (h.map(f64::from), f64::from(r));
            let ph: [f64; 3] = core::array::from_fn(|i| (0..3).map(|j| self.p[i][j] * h[j]).sum());
            let s = r + (0..3).map(|j| h[j] * ph[j]).sum::<f64>();
            let y = f64::from(z) - (0..3).map(|j| h[j] * self.x[j]).sum::<f64>();
            let k = ph.map(|v| v / s);
            let a: [[f64; 3]; 3] = core::array::from_fn(|i| {
                core::array::from_fn(|j| f64::from(u8::from(i == j)) - k[i] * h[j])
            });
            let mut p = [[0.0; 3]; 3];
            for i in 0..3 {
                self.x[i] += k[i] * y;
                for j in 0..3 {
                    p[i][j] = r * k[i] * k[j];
                    for m in 0..3 {
                        for n in 0..3 {
                            p[i][j] += a[i][m] * self.p[m][n] * a[j][n];
                        }
                    }
                }
            }
            self.p = p;
        }
    }

    proptest! {
        /// Whatever sequence of finite predictions and corrections, each settled as a filter
        /// settles its sample, the covariance stays symmetric, with non-negative bounded
        /// variances and covariances within `sqrt(p_ii p_jj)`, and the state finite.
        #[test]
        fn covariance_stays_symmetric_and_bounded(
            steps in prop::collection::vec(
                (prop::array::uniform9(-1.5f32..1.5), 0.0f32..1.0,
                 prop::array::uniform3(-10.0f32..10.0), 1e-6f32..10.0, -100.0f32..100.0,
                 any::<bool>()),
                1..200),
        ) {
            let mut k2 = Kalman::<2>::new([0.0; 2], [1.0, 1.0]);
            let mut k3 = Kalman::<3>::new([0.0; 3], [1.0, 1.0, 1.0]);
            for (f, q, h, r, z, correct) in steps {
                if correct {
                    let _ = k2.correct(z, &[(0, h[0]), (1, h[1])], r);
                    let _ = k3.correct(z, &hentries3(h), r);
                } else {
                    let f2 = [(0, 0, f[0]), (0, 1, f[1]), (1, 0, f[3]), (1, 1, f[4])];
                    let f3 = [[f[0], f[1], f[2]], [f[3], f[4], f[5]], [f[6], f[7], f[8]]];
                    let _ = k2.predict(&f2, [0.0; 2], [[q, 0.0], [0.0, q]]);
                    let _ = k3.predict(
                        &entries3(f3), [0.0; 3], [[q, 0.0, 0.0], [0.0, q, 0.0], [0.0, 0.0, q]]);
                }
                k2.settle();
                k3.settle();
                check_covariance(&k2)?;
                check_covariance(&k3)?;
            }
        }

        /// Against the dense Joseph-form filter in f64, on well-conditioned models (transitions
        /// near the identity, process noise and measurement variances not far below the
        /// covariance): state and covariance agree to a relative 1e-4 of their scale over a
        /// hundred steps, f32 rounding compounded. Sparse entries, the `1` entries and the
        /// simplified correction are all exercised.
        #[test]
        fn agrees_with_the_dense_joseph_filter_in_f64(
            steps in prop::collection::vec(
                (prop::array::uniform9(-0.1f32..0.1), 0.01f32..0.1,
                 prop::array::uniform3(-1.0f32..1.0), 0.05f32..1.0, -2.0f32..2.0,
                 any::<bool>()),
                1..100),
        ) {
            let mut k = Kalman::<3>::new([0.0; 3], [1.0, 0.5, 0.2]);
            let mut d = Dense { x: [0.0; 3], p: [[0.0; 3]; 3] };
            d.p = k.covariance().map(|r| r.map(f64::from));
            for (f, q, h, r, z, correct) in steps {
                if correct {
                    k.correct(z, &hentries3(h), r).unwrap();
                    d.correct(z, h, r);
                } else {
                    // The identity plus a small coupling; the diagonal's ones as the filters
                    // give them, listed alone.
                    let f3 = [[1.0, f[1], f[2]], [f[3], 1.0, f[5]], [f[6], f[7], 1.0 + f[8]]];
                    let q3 = [[q, 0.0, 0.0], [0.0, q, 0.0], [0.0, 0.0, q]];
                    let u = [f[0], f[4], 0.0];
                    k.predict(&entries3(f3), u, q3).unwrap();
                    d.predict(f3, u, q3);
                }
                k.settle();
            }
            let scale = d.p.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..3 {
                let xs = d.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                prop_assert!((f64::from(k.x[i]) - d.x[i]).abs() <= 1e-4 * xs,
                    "x[{}]: {} against {}", i, k.x[i], d.x[i]);
                for j in 0..3 {
                    let e = (f64::from(k.covariance()[i][j]) - d.p[i][j]).abs();
                    prop_assert!(e <= 1e-4 * scale, "p[{}][{}]: {} against {}",
                        i, j, k.covariance()[i][j], d.p[i][j]);
                }
            }
        }
    }

    proptest! {
        /// The closed-form two-state filter is the general one with the same entries: state
        /// and covariance agree to a relative 1e-5 of their scale over a hundred steps (the
        /// two differ only in the order of their roundings), and its covariance keeps the
        /// same bounds.
        #[test]
        fn the_closed_form_two_state_filter_is_the_general_one(
            steps in prop::collection::vec(
                (0.5f32..1.0, 0.0f32..0.05, prop::array::uniform2(-1.0f32..1.0),
                 prop::array::uniform2(0.0f32..0.1), prop::array::uniform2(-1.0f32..1.0),
                 0.05f32..1.0, -2.0f32..2.0, any::<bool>()),
                1..100),
        ) {
            let mut g = Kalman::<2>::new([0.1, -0.2], [1.0, 0.3]);
            let mut c = Kalman2::new([0.1, -0.2], [1.0, 0.3]);
            for (a, b, u, q, h, r, z, correct) in steps {
                if correct {
                    g.correct(z, &[(0, h[0]), (1, h[1])], r).unwrap();
                    c.correct(z, h, r).unwrap();
                } else {
                    g.predict(&[(0, 0, a), (0, 1, b), (1, 1, 1.0)], u, [[q[0], 0.0], [0.0, q[1]]])
                        .unwrap();
                    c.predict([a, b], u, q).unwrap();
                }
                g.settle();
                let pc = c.covariance();
                for i in 0..2 {
                    prop_assert!(pc[i][i] >= 0.0 && pc[i][i] <= MAX_VARIANCE);
                }
                prop_assert!(pc[0][1].abs() <= (pc[0][0] * pc[1][1]).sqrt() * (1.0 + 1e-6) + 1e-30);
            }
            let (pg, pc) = (g.covariance(), c.covariance());
            let scale = pg.iter().flatten().fold(1.0f32, |m, v| m.max(v.abs()));
            let xs = g.x.iter().fold(1.0f32, |m, v| m.max(v.abs()));
            for i in 0..2 {
                prop_assert!((g.x[i] - c.x[i]).abs() <= 1e-5 * xs, "x[{}]: {} {}", i, g.x[i], c.x[i]);
                for j in 0..2 {
                    prop_assert!((pg[i][j] - pc[i][j]).abs() <= 1e-5 * scale,
                        "p[{}][{}]: {} {}", i, j, pg[i][j], pc[i][j]);
                }
            }
        }
    }

    /// A scalar check against the textbook: a random walk measured directly, one step, gives
    /// `K = P / (P + r)`.
    #[test]
    fn textbook_scalar_gain() {
        let mut k = Kalman::<2>::new([0.0, 0.0], [2.0, 0.0]);
        k.correct(1.0, &[(0, 1.0)], 4.0).unwrap();
        let mut k2 = Kalman2::new([0.0, 0.0], [2.0, 0.0]);
        k2.correct(1.0, [1.0, 0.0], 4.0).unwrap();
        // P = 4, r = 4: half the innovation, variance halved.
        for (x, p) in [
            (k.x[0], k.covariance()[0][0]),
            (k2.x[0], k2.covariance()[0][0]),
        ] {
            approx::assert_relative_eq!(x, 0.5);
            approx::assert_relative_eq!(p, 2.0);
        }
    }
}
