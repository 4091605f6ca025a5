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
/// or NaN, so the sum of them is zero exactly when every value is finite: arithmetic and one
/// compare, no branch per value.
#[inline(always)]
pub(crate) fn all_finite(values: &[f32]) -> bool {
    let mut acc = 0.0f32;
    for v in values {
        acc += v * 0.0;
    }
    acc == 0.0
}

/// Larger of two values, for values known not to be NaN (plain compare; `f32::max` also handles
/// NaN, which these callers never pass).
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

/// `x` clamped to `[lo, hi]` exactly as `f32::clamp` does (NaN `x` stays NaN), without its
/// run-time assertion `lo <= hi` (a panic path): for bounds the caller has validated
/// (`lo <= hi`, neither NaN), the same result.
#[inline(always)]
pub(crate) fn clamp_ordered(x: f32, lo: f32, hi: f32) -> f32 {
    // `f32::clamp`'s two compares (NaN fails both and stays).
    let x = if lo > x { lo } else { x };
    if hi < x { hi } else { x }
}

/// `a[0] b[0] + a[1] b[1] + a[2] b[2] + a[3] b[3]`, summed left to right (the order, and so the
/// result, of `a.iter().zip(b).map(|(a, b)| a * b).sum()`), without the iterator adapters that
/// a size-optimised build leaves as calls.
#[inline(always)]
pub(crate) fn dot4(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let ([a0, a1, a2, a3], [b0, b1, b2, b3]) = (a, b);
    a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3
}

/// `[f(a[0]), f(a[1]), f(a[2]), f(a[3])]` without indexing (and without `core::array::from_fn`,
/// whose closure keeps a bounds check and so a panic path when it is not inlined).
#[inline(always)]
pub(crate) fn map4<T: Copy>(a: [T; 4], f: impl Fn(T) -> f32) -> [f32; 4] {
    let [a0, a1, a2, a3] = a;
    [f(a0), f(a1), f(a2), f(a3)]
}

/// The pairs `(a[i], b[i])`, without indexing.
#[inline(always)]
pub(crate) fn zip4<A: Copy, B: Copy>(a: [A; 4], b: [B; 4]) -> [(A, B); 4] {
    let ([a0, a1, a2, a3], [b0, b1, b2, b3]) = (a, b);
    [(a0, b0), (a1, b1), (a2, b2), (a3, b3)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn clamp_ordered_is_f32_clamp(
            xb in any::<u32>(),
            lo in -1.0e6f32..1.0e6,
            width in 0.0f32..1.0e6,
        ) {
            let x = f32::from_bits(xb);
            let hi = lo + width;
            let (ours, core_clamp) = (clamp_ordered(x, lo, hi), x.clamp(lo, hi));
            prop_assert!(
                ours.to_bits() == core_clamp.to_bits() || (ours.is_nan() && core_clamp.is_nan())
            );
        }
    }

    #[test]
    fn map4_and_zip4_keep_the_motor_order() {
        let a = [1.0f32, 2.0, 3.0, 4.0];
        assert_eq!(map4(a, |v| 10.0 * v), [10.0, 20.0, 30.0, 40.0]);
        assert_eq!(
            map4(zip4(a, [0.5f32, 0.25, 0.125, 0.0625]), |(x, y)| x * y),
            [0.5, 0.5, 0.375, 0.25]
        );
    }
}
