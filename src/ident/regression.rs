//! Least squares with per-block nuisance columns (Frisch-Waugh-Lovell): one shared coefficient,
//! each block's own nuisance columns projected out before the shared slope is fitted.

use nalgebra::DMatrix;

/// Accumulates `y = beta z + N_b gamma_b + e` over blocks `b`, each with its own nuisance
/// matrix `N_b`; `beta` and its standard error are those of the full least-squares fit.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct SharedSlope {
    szz: f64,
    szy: f64,
    syy: f64,
    rows: usize,
    nuisance_rank: usize,
}

impl SharedSlope {
    /// Adds one block: `z`, `y` (same length) and the nuisance columns, each of that length.
    pub(super) fn add_block(&mut self, z: &[f64], y: &[f64], nuisance: &[Vec<f64>]) {
        let n = z.len();
        if n == 0 {
            return;
        }
        let p = nuisance.len();
        // Columns scaled to unit norm, so that the rank tolerance below is relative to each
        // column and not to the largest one's unit.
        let mut a = DMatrix::<f64>::zeros(n, p);
        for (j, col) in nuisance.iter().enumerate() {
            let norm = col.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 0.0 {
                for (i, v) in col.iter().enumerate() {
                    a[(i, j)] = v / norm;
                }
            }
        }
        let (z_res, y_res, rank) = if p == 0 {
            (z.to_vec(), y.to_vec(), 0)
        } else {
            let svd = a.svd(true, false);
            // A nuisance direction below this (relative) singular value is numerically absent
            // (a column that is zero in this block, or a copy of another).
            let tol = 1.0e-9 * svd.singular_values.max().max(f64::MIN_POSITIVE);
            let Some(u) = svd.u else {
                return;
            };
            let keep: Vec<usize> = (0..svd.singular_values.len())
                .filter(|&j| svd.singular_values[j] > tol)
                .collect();
            let project = |v: &[f64]| {
                let mut r = v.to_vec();
                for &j in &keep {
                    let c = u.column(j);
                    let dot: f64 = c.iter().zip(v).map(|(a, b)| a * b).sum();
                    for (ri, ci) in r.iter_mut().zip(c.iter()) {
                        *ri -= dot * ci;
                    }
                }
                r
            };
            (project(z), project(y), keep.len())
        };
        for (a, b) in z_res.iter().zip(&y_res) {
            self.szz += a * a;
            self.szy += a * b;
            self.syy += b * b;
        }
        self.rows += n;
        self.nuisance_rank += rank;
    }

    /// `(beta, standard error of beta, residual standard deviation)`, or `None` when the shared
    /// regressor vanishes once the nuisance is removed, or no degree of freedom is left.
    pub(super) fn solve(&self) -> Option<(f64, f64, f64)> {
        let dof = self.rows.checked_sub(self.nuisance_rank + 1)?;
        // The regressor's remaining energy must be above rounding level (and not NaN).
        let excited = self.szz > 1.0e-12 * self.syy.max(f64::MIN_POSITIVE);
        if dof == 0 || !excited {
            return None;
        }
        let beta = self.szy / self.szz;
        let sse = (self.syy - beta * self.szy).max(0.0);
        let s2 = sse / dof as f64;
        Some((beta, (s2 / self.szz).sqrt(), s2.sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_survives_block_offsets_and_ramps() {
        // y = 2 z + block offset + block ramp: the shared slope is exact.
        let mut fit = SharedSlope::default();
        for b in 0..3 {
            let t: Vec<f64> = (0..50).map(|k| f64::from(k) * 0.1).collect();
            let z: Vec<f64> = t.iter().map(|t| (3.0 * t).sin() + f64::from(b)).collect();
            let y: Vec<f64> = z
                .iter()
                .zip(&t)
                .map(|(z, t)| 2.0 * z + 5.0 * f64::from(b) - 0.3 * t)
                .collect();
            fit.add_block(&z, &y, &[vec![1.0; 50], t.clone()]);
        }
        let (beta, se, s) = fit.solve().unwrap();
        approx::assert_abs_diff_eq!(beta, 2.0, epsilon = 1e-10);
        // Exact data: the residual is the rounding left by `syy - beta szy` (values near 10).
        assert!(se < 1e-7 && s < 1e-6, "se {se}, s {s}");
    }

    proptest::proptest! {
        /// Frisch-Waugh-Lovell: the shared slope and its standard error equal those of the
        /// full least-squares fit with every block's nuisance columns in one design matrix.
        #[test]
        fn equals_the_full_least_squares_fit(
            data in proptest::collection::vec(-1.0f64..1.0, 3 * 30 * 4),
        ) {
            let (blocks, rows, p) = (3usize, 30usize, 2usize);
            let at = |b: usize, i: usize, c: usize| data[((b * rows) + i) * 4 + c];
            let mut fit = SharedSlope::default();
            let n = blocks * rows;
            let mut design = DMatrix::<f64>::zeros(n, 1 + blocks * p);
            let mut y_all = nalgebra::DVector::<f64>::zeros(n);
            for b in 0..blocks {
                let z: Vec<f64> = (0..rows).map(|i| at(b, i, 0)).collect();
                let nuis: Vec<Vec<f64>> = (0..p).map(|j| (0..rows).map(|i| at(b, i, 1 + j)).collect()).collect();
                let y: Vec<f64> = (0..rows).map(|i| 0.7 * z[i] - 0.2 * nuis[0][i] + at(b, i, 3)).collect();
                for i in 0..rows {
                    let r = b * rows + i;
                    design[(r, 0)] = z[i];
                    for j in 0..p {
                        design[(r, 1 + b * p + j)] = nuis[j][i];
                    }
                    y_all[r] = y[i];
                }
                fit.add_block(&z, &y, &nuis);
            }
            let (beta, se, _) = fit.solve().unwrap();
            let xtx = design.transpose() * &design;
            let inv = xtx.try_inverse().unwrap();
            let coef = &inv * design.transpose() * &y_all;
            let resid = &y_all - &design * &coef;
            let s2 = resid.norm_squared() / (n - design.ncols()) as f64;
            proptest::prop_assert!((beta - coef[0]).abs() < 1e-9 * (1.0 + coef[0].abs()));
            let se_full = (s2 * inv[(0, 0)]).sqrt();
            proptest::prop_assert!((se - se_full).abs() < 1e-6 * se_full);
        }
    }

    #[test]
    fn standard_error_matches_the_textbook_line() {
        // One block with an intercept column is the straight-line fit: the same slope error
        // as quad-sensors' fit_line.
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|x| 0.5 * x + 1.0 + if (*x as i64) % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let mut fit = SharedSlope::default();
        fit.add_block(&x, &y, &[vec![1.0; 20]]);
        let (beta, se, _) = fit.solve().unwrap();
        let line = quad_sensors::fit_line(&x, &y).unwrap();
        approx::assert_relative_eq!(beta, line.slope, max_relative = 1e-10);
        approx::assert_relative_eq!(se, line.slope_std_error, max_relative = 1e-8);
    }
}
