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

use crate::error::{EstimatorError, check_result};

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
/// Every update keeps the covariance symmetric (the mean of it and its transpose is stored),
/// bounded (variances limited to [`MAX_VARIANCE`], each covariance to
/// `sqrt(p_ii p_jj)`, as Cauchy-Schwarz requires of a covariance), and the correction uses the
/// Joseph form, which stays positive semi-definite in rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Kalman<const N: usize> {
    pub(crate) x: [f32; N],
    p: [[f32; N]; N],
}

/// The two-state filter.
pub(crate) type Kalman2 = Kalman<2>;

impl<const N: usize> Kalman<N> {
    /// At `x` with independent standard deviations `std`.
    pub(crate) fn new(x: [f32; N], std: [f32; N]) -> Self {
        let mut p = [[0.0; N]; N];
        for i in 0..N {
            p[i][i] = std[i] * std[i];
        }
        let mut k = Self { x, p };
        k.bound();
        k
    }

    /// The covariance (symmetric).
    pub(crate) fn covariance(&self) -> [[f32; N]; N] {
        self.p
    }

    fn bound(&mut self) {
        for i in 0..N {
            self.p[i][i] = self.p[i][i].clamp(0.0, MAX_VARIANCE);
        }
        for i in 0..N {
            for j in 0..i {
                let c = (self.p[i][i] * self.p[j][j]).sqrt();
                let v = (0.5 * (self.p[i][j] + self.p[j][i])).clamp(-c, c);
                self.p[i][j] = v;
                self.p[j][i] = v;
            }
        }
    }

    /// Stores `x` and `p` if every entry is finite (all or nothing), then bounds `p`.
    fn commit(&mut self, x: [f32; N], p: [[f32; N]; N]) -> Result<(), EstimatorError> {
        check_result(&x)?;
        for row in &p {
            check_result(row)?;
        }
        self.x = x;
        self.p = p;
        self.bound();
        Ok(())
    }

    /// The prediction `x+ = F x + u`, `P+ = F P F^T + Q` (`q` symmetric positive
    /// semi-definite). All or nothing: a non-finite result changes nothing.
    pub(crate) fn predict(
        &mut self,
        f: [[f32; N]; N],
        u: [f32; N],
        q: [[f32; N]; N],
    ) -> Result<(), EstimatorError> {
        let mut x = u;
        let mut fp = [[0.0; N]; N];
        for i in 0..N {
            for k in 0..N {
                x[i] += f[i][k] * self.x[k];
                for j in 0..N {
                    fp[i][j] += f[i][k] * self.p[k][j];
                }
            }
        }
        let mut p = q;
        for i in 0..N {
            for j in 0..N {
                for k in 0..N {
                    p[i][j] += fp[i][k] * f[j][k];
                }
            }
        }
        self.commit(x, p)
    }

    /// The innovation `z - h x` and its variance `h P h^T + r`.
    pub(crate) fn innovation(&self, z: f32, h: [f32; N], r: f32) -> (f32, f32) {
        let mut y = z;
        let mut s = r;
        for i in 0..N {
            y -= h[i] * self.x[i];
            for j in 0..N {
                s += h[i] * self.p[i][j] * h[j];
            }
        }
        (y, s)
    }

    /// The correction with measurement `z` of variance `r` (> 0). All or nothing.
    pub(crate) fn correct(&mut self, z: f32, h: [f32; N], r: f32) -> Result<(), EstimatorError> {
        let (y, s) = self.innovation(z, h, r);
        // K = P h^T / s; A = I - K h; P+ = A P A^T + r K K^T (Joseph).
        let mut k = [0.0; N];
        for i in 0..N {
            for j in 0..N {
                k[i] += self.p[i][j] * h[j];
            }
            k[i] /= s;
        }
        let mut x = self.x;
        let mut a = [[0.0; N]; N];
        for i in 0..N {
            x[i] += k[i] * y;
            for j in 0..N {
                a[i][j] = f32::from(u8::from(i == j)) - k[i] * h[j];
            }
        }
        let mut ap = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                for m in 0..N {
                    ap[i][j] += a[i][m] * self.p[m][j];
                }
            }
        }
        let mut p = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                p[i][j] = r * k[i] * k[j];
                for m in 0..N {
                    p[i][j] += ap[i][m] * a[j][m];
                }
            }
        }
        self.commit(x, p)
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

    proptest! {
        /// Whatever sequence of finite predictions and corrections, the covariance stays
        /// symmetric, with non-negative bounded variances and covariances within
        /// `sqrt(p_ii p_jj)`, and the state finite.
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
                    let _ = k2.correct(z, [h[0], h[1]], r);
                    let _ = k3.correct(z, h, r);
                } else {
                    let f2 = [[f[0], f[1]], [f[3], f[4]]];
                    let f3 = [[f[0], f[1], f[2]], [f[3], f[4], f[5]], [f[6], f[7], f[8]]];
                    let _ = k2.predict(f2, [0.0; 2], [[q, 0.0], [0.0, q]]);
                    let _ = k3.predict(f3, [0.0; 3], [[q, 0.0, 0.0], [0.0, q, 0.0], [0.0, 0.0, q]]);
                }
                check_covariance(&k2)?;
                check_covariance(&k3)?;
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
