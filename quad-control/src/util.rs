//! Small numeric helpers shared by the modules.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

/// Largest magnitude of a single term inside the controllers: f32::MAX / 8, so that a sum of up
/// to eight bounded terms stays finite.
pub(crate) const BIG: f32 = f32::MAX / 8.0;

/// `x` clamped to `[-BIG, BIG]`; NaN maps to 0 (callers only pass values computed from finite
/// numbers, where NaN can only come from `0 * inf` or `inf - inf` of an overflow).
pub(crate) fn bounded(x: f32) -> f32 {
    if x.is_nan() { 0.0 } else { x.clamp(-BIG, BIG) }
}

/// `true` if every value is finite. `v * 0` is a zero for finite `v` and NaN for an infinity
/// or NaN, so the sum of them is zero exactly when every value is finite: two arithmetic
/// instructions per value and one compare, no branch per value.
#[inline(always)]
pub(crate) fn all_finite(values: &[f32]) -> bool {
    values.iter().fold(0.0f32, |acc, v| acc + v * 0.0) == 0.0
}

/// `x` wrapped to (-pi, pi] (finite `x`; exact for |x| < 2 pi up to one rounding).
pub(crate) fn wrap_pi(x: f32) -> f32 {
    use core::f32::consts::{PI, TAU};
    if x > -PI && x <= PI {
        return x;
    }
    let mut r = x % TAU;
    if r > PI {
        r -= TAU;
    } else if r <= -PI {
        r += TAU;
    }
    r
}

/// Larger of two values, for values known not to be NaN (plain compare; `f32::max` also handles
/// NaN, which costs a few instructions per call on the hot path).
#[inline(always)]
pub(crate) fn max_f(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// Smaller of two values, for values known not to be NaN.
#[inline(always)]
pub(crate) fn min_f(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// `x` clamped to `[lo, hi]` (`lo <= hi`, no NaN): plain compares, no assertion.
#[inline(always)]
pub(crate) fn clamp_f(x: f32, lo: f32, hi: f32) -> f32 {
    min_f(max_f(x, lo), hi)
}
