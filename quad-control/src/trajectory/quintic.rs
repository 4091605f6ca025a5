//! One quintic between two end states: the minimum-jerk curve.

/// Position, velocity and acceleration of one coordinate at one end of a segment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct EndState {
    pub(super) p: f32,
    pub(super) v: f32,
    pub(super) a: f32,
}

/// `p(s) = d0 + d1 s + ... + d5 s^5` in the normalised time `s = tau / T` of a segment of
/// duration `T`: the quintic meeting both end states, which is the curve of least integrated
/// squared jerk between them (Flash and Hogan 1985: the Euler-Lagrange equation of
/// `int jerk^2` is `p^(6) = 0`).
///
/// With `h = p1 - p0` and velocities and accelerations scaled to the segment
/// (`V = v T`, `A = a T^2`), the six conditions `p(0) = p0, p'(0) = V0, p''(0) = A0` and the same
/// at `s = 1` give `d0 = p0, d1 = V0, d2 = A0 / 2` and
///
/// ```text
/// d3 =  10 h - 6 V0 - 4 V1 - 1.5 A0 + 0.5 A1
/// d4 = -15 h + 8 V0 + 7 V1 + 1.5 A0 -     A1
/// d5 =   6 h - 3 V0 - 3 V1 - 0.5 A0 + 0.5 A1
/// ```
///
/// (the tests check every end condition on random segments). Normalised time keeps the powers
/// of `s` in `[0, 1]`, so no power of a long duration loses precision.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Quintic {
    d: [f32; 6],
}

/// A quintic's value and its first three derivatives with respect to real time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Derivatives {
    pub(super) p: f32,
    pub(super) v: f32,
    pub(super) a: f32,
    pub(super) j: f32,
}

impl Quintic {
    /// The quintic from `start` to `end` over `duration_s` (finite, > 0).
    pub(super) fn between(start: EndState, end: EndState, duration_s: f32) -> Self {
        let t = duration_s;
        let h = end.p - start.p;
        let (v0, v1) = (start.v * t, end.v * t);
        let (a0, a1) = (start.a * t * t, end.a * t * t);
        Self {
            d: [
                start.p,
                v0,
                0.5 * a0,
                10.0 * h - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                -15.0 * h + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                6.0 * h - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1,
            ],
        }
    }

    /// Value and derivatives at normalised time `s` of a segment of `duration_s`: Horner's
    /// scheme on the polynomial and on each derivative, then `d/dt = (1/T) d/ds`.
    pub(super) fn at(&self, s: f32, duration_s: f32) -> Derivatives {
        let [d0, d1, d2, d3, d4, d5] = self.d;
        let p = d0 + s * (d1 + s * (d2 + s * (d3 + s * (d4 + s * d5))));
        let ps = d1 + s * (2.0 * d2 + s * (3.0 * d3 + s * (4.0 * d4 + s * 5.0 * d5)));
        let pss = 2.0 * d2 + s * (6.0 * d3 + s * (12.0 * d4 + s * 20.0 * d5));
        let psss = 6.0 * d3 + s * (24.0 * d4 + s * 60.0 * d5);
        let r = 1.0 / duration_s;
        Derivatives {
            p,
            v: ps * r,
            a: pss * r * r,
            j: psss * r * r * r,
        }
    }

    /// The sum of the coefficients' magnitudes: the scale of the rounding errors of
    /// [`Quintic::at`] in normalised time (tests).
    #[cfg(test)]
    pub(super) fn coefficient_sum(&self) -> f32 {
        self.d.iter().map(|d| d.abs()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn end() -> impl Strategy<Value = EndState> {
        (-10.0f32..10.0, -3.0f32..3.0, -5.0f32..5.0).prop_map(|(p, v, a)| EndState { p, v, a })
    }

    proptest! {
        /// Both ends meet their position, velocity and acceleration. Tolerance: in normalised
        /// time the value and its first two derivatives at `s = 1` are sums of the
        /// coefficients weighted by up to 1, 5 and 20, each rounded in f32 (6e-8 relative),
        /// so a few ulps of those weighted sums; a wrong coefficient formula misses by far more.
        #[test]
        fn meets_both_end_states(a in end(), b in end(), t in 0.05f32..20.0) {
            let q = Quintic::between(a, b, t);
            let tol = 1e-6 * (1.0 + q.coefficient_sum());
            for (s, e) in [(0.0, a), (1.0, b)] {
                let d = q.at(s, t);
                prop_assert!((d.p - e.p).abs() <= tol, "p {} vs {}", d.p, e.p);
                prop_assert!((d.v - e.v).abs() * t <= 5.0 * tol, "v {} vs {}", d.v, e.v);
                prop_assert!((d.a - e.a).abs() * t * t <= 20.0 * tol, "a {} vs {}", d.a, e.a);
            }
        }

        /// The derivatives are those of the position: central differences in f64 of the
        /// normalised polynomial agree with the returned velocity, acceleration and jerk.
        #[test]
        fn derivatives_are_the_positions(a in end(), b in end(), t in 0.2f32..10.0,
                                         s in 0.05f64..0.95) {
            let q = Quintic::between(a, b, t);
            let eval = |s: f64| q.d.iter().rev().fold(0.0f64, |acc, &c| acc * s + f64::from(c));
            let h = 1e-3;
            let tt = f64::from(t);
            let d = q.at(s as f32, t);
            let v = (eval(s + h) - eval(s - h)) / (2.0 * h) / tt;
            let acc = (eval(s + h) - 2.0 * eval(s) + eval(s - h)) / (h * h) / (tt * tt);
            let j = (eval(s + 2.0 * h) - 2.0 * eval(s + h) + 2.0 * eval(s - h) - eval(s - 2.0 * h))
                / (2.0 * h * h * h) / (tt * tt * tt);
            // Differences of f64 values of a polynomial with coefficients of at most a few
            // hundred: truncation O(h^2) times the next derivative, well under these.
            let scale = q.d.iter().map(|c| f64::from(c.abs())).sum::<f64>() + 1.0;
            prop_assert!((f64::from(d.v) - v).abs() * tt <= 1e-4 * scale);
            prop_assert!((f64::from(d.a) - acc).abs() * tt * tt <= 1e-3 * scale);
            prop_assert!((f64::from(d.j) - j).abs() * tt * tt * tt <= 2e-2 * scale);
        }
    }

    /// Rest to rest over a distance `h` in time `T`: the textbook minimum-jerk profile
    /// `h (10 s^3 - 15 s^4 + 6 s^5)`, peak speed `1.875 h / T` at mid-time.
    #[test]
    fn rest_to_rest_is_the_textbook_profile() {
        let q = Quintic::between(
            EndState::default(),
            EndState {
                p: 2.0,
                ..EndState::default()
            },
            4.0,
        );
        assert_eq!(q.d, [0.0, 0.0, 0.0, 20.0, -30.0, 12.0]);
        let mid = q.at(0.5, 4.0);
        assert_relative_eq!(mid.p, 1.0);
        assert_relative_eq!(mid.v, 1.875 * 2.0 / 4.0);
        assert_relative_eq!(mid.a, 0.0, epsilon = 1e-6);
    }
}
