//! The two-state linear Kalman filter shared by the drag-aided filters: a signal and a slowly
//! varying offset (a velocity and an accelerometer bias; a position and the wind).

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use crate::error::{EstimatorError, check_result};

/// Largest variance kept, in the state's units squared: a filter left without measurements for
/// a long time stops growing its covariance here, so it stays finite and a later measurement is
/// taken almost whole, as it would be from any very large variance.
pub(crate) const MAX_VARIANCE: f32 = 1.0e6;

/// State `x = [x0, x1]` with the model
///
/// ```text
/// x0+ = f00 x0 + f01 x1 + u,   x1+ = x1            (x1 a random walk)
/// z   = h0 x0 + h1 x1 + noise (variance r)
/// ```
///
/// and the covariance stored as its three distinct entries, so it is symmetric by
/// construction. Every update keeps it positive semi-definite and bounded: the variances are
/// limited to [`MAX_VARIANCE`] and the covariance to `sqrt(p00 p11)` (Cauchy-Schwarz), and the
/// correction uses the Joseph form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Kalman2 {
    pub(crate) x: [f32; 2],
    p00: f32,
    p01: f32,
    p11: f32,
}

impl Kalman2 {
    /// At `x` with independent standard deviations `std`.
    pub(crate) fn new(x: [f32; 2], std: [f32; 2]) -> Self {
        let mut k = Self {
            x,
            p00: std[0] * std[0],
            p01: 0.0,
            p11: std[1] * std[1],
        };
        k.bound();
        k
    }

    /// `[[p00, p01], [p01, p11]]`.
    pub(crate) fn covariance(&self) -> [[f32; 2]; 2] {
        [[self.p00, self.p01], [self.p01, self.p11]]
    }

    fn bound(&mut self) {
        self.p00 = self.p00.clamp(0.0, MAX_VARIANCE);
        self.p11 = self.p11.clamp(0.0, MAX_VARIANCE);
        let c = (self.p00 * self.p11).sqrt();
        self.p01 = self.p01.clamp(-c, c);
    }

    /// The prediction, with process noise variances `q` added to the diagonal. All or
    /// nothing: a non-finite result changes nothing.
    pub(crate) fn predict(
        &mut self,
        f00: f32,
        f01: f32,
        u: f32,
        q: [f32; 2],
    ) -> Result<(), EstimatorError> {
        let x0 = f00 * self.x[0] + f01 * self.x[1] + u;
        // P+ = F P F^T + Q with F = [[f00, f01], [0, 1]].
        let p00 = f00 * f00 * self.p00 + 2.0 * f00 * f01 * self.p01 + f01 * f01 * self.p11 + q[0];
        let p01 = f00 * self.p01 + f01 * self.p11;
        let p11 = self.p11 + q[1];
        check_result(&[x0, p00, p01, p11])?;
        self.x[0] = x0;
        (self.p00, self.p01, self.p11) = (p00, p01, p11);
        self.bound();
        Ok(())
    }

    /// The innovation `z - h x` and its variance `h P h^T + r`.
    pub(crate) fn innovation(&self, z: f32, h: [f32; 2], r: f32) -> (f32, f32) {
        let y = z - h[0] * self.x[0] - h[1] * self.x[1];
        let s = h[0] * h[0] * self.p00 + 2.0 * h[0] * h[1] * self.p01 + h[1] * h[1] * self.p11 + r;
        (y, s)
    }

    /// The correction with measurement `z` of variance `r` (> 0). All or nothing.
    pub(crate) fn correct(&mut self, z: f32, h: [f32; 2], r: f32) -> Result<(), EstimatorError> {
        let (y, s) = self.innovation(z, h, r);
        // K = P h^T / s.
        let ph0 = self.p00 * h[0] + self.p01 * h[1];
        let ph1 = self.p01 * h[0] + self.p11 * h[1];
        let (k0, k1) = (ph0 / s, ph1 / s);
        let x = [self.x[0] + k0 * y, self.x[1] + k1 * y];
        // Joseph: P+ = A P A^T + r K K^T with A = I - K h.
        let (a00, a01, a10, a11) = (1.0 - k0 * h[0], -k0 * h[1], -k1 * h[0], 1.0 - k1 * h[1]);
        let (p00, p01, p11) = (self.p00, self.p01, self.p11);
        let ap00 = a00 * p00 + a01 * p01;
        let ap01 = a00 * p01 + a01 * p11;
        let ap10 = a10 * p00 + a11 * p01;
        let ap11 = a10 * p01 + a11 * p11;
        let n00 = ap00 * a00 + ap01 * a01 + r * k0 * k0;
        let n01 = ap00 * a10 + ap01 * a11 + r * k0 * k1;
        let n11 = ap10 * a10 + ap11 * a11 + r * k1 * k1;
        check_result(&[x[0], x[1], n00, n01, n11])?;
        self.x = x;
        (self.p00, self.p01, self.p11) = (n00, n01, n11);
        self.bound();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Whatever sequence of finite predictions and corrections, the covariance stays
        /// positive semi-definite (non-negative variances, |p01| <= sqrt(p00 p11)), bounded,
        /// finite, and symmetric (stored once).
        #[test]
        fn covariance_stays_psd_and_bounded(
            steps in prop::collection::vec(
                (0.0f32..1.0, -1.0f32..1.0, 0.0f32..1.0, prop::array::uniform2(-10.0f32..10.0),
                 1e-6f32..10.0, -100.0f32..100.0, any::<bool>()),
                1..200),
        ) {
            let mut k = Kalman2::new([0.0; 2], [1.0, 1.0]);
            for (f00, f01, q, h, r, z, correct) in steps {
                if correct {
                    let _ = k.correct(z, h, r);
                } else {
                    let _ = k.predict(f00, f01, 0.0, [q, q]);
                }
                let [[p00, p01], [p10, p11]] = k.covariance();
                prop_assert_eq!(p01, p10);
                prop_assert!(p00 >= 0.0 && p11 >= 0.0);
                prop_assert!(p00 <= MAX_VARIANCE && p11 <= MAX_VARIANCE);
                prop_assert!(p01.abs() <= (p00 * p11).sqrt() * (1.0 + 1e-6) + 1e-30);
                prop_assert!(k.x.iter().all(|v| v.is_finite()));
            }
        }
    }

    /// A scalar check against the textbook: a random walk measured directly, one step, gives
    /// `K = P / (P + r)`.
    #[test]
    fn textbook_scalar_gain() {
        let mut k = Kalman2::new([0.0, 0.0], [2.0, 0.0]);
        k.correct(1.0, [1.0, 0.0], 4.0).unwrap();
        // P = 4, r = 4: half the innovation, variance halved.
        approx::assert_relative_eq!(k.x[0], 0.5);
        approx::assert_relative_eq!(k.covariance()[0][0], 2.0);
    }
}
