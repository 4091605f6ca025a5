//! Bilinear (Tustin) coefficients shared by the first-order filters.

/// Coefficients of the bilinear transform of `1 / (tau s + 1)` at step `T`:
/// `y_k = a y_{k-1} + b (u_k + u_{k-1})` with `a = (2 tau - T) / (2 tau + T)`,
/// `b = T / (2 tau + T)` (so `a + 2 b = 1`, unit DC gain).
///
/// Steps longer than `2 tau` are clamped to `2 tau` (where `a = 0`): the discrete pole then
/// stays in `[0, 1)` for any step, as the continuous filter's `exp(-T / tau)` does, instead of
/// turning negative and ringing (the bilinear pole tends to -1 as `T` grows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FirstOrder {
    pub(crate) a: f32,
    pub(crate) b: f32,
}

impl FirstOrder {
    pub(crate) fn new(tau: f32, dt: f32) -> Self {
        let t = dt.min(2.0 * tau);
        let d = 2.0 * tau + t;
        Self {
            a: (2.0 * tau - t) / d,
            b: t / d,
        }
    }
}

/// Coefficients precomputed for a fixed sample period (period 0: none, so `step` is refused
/// by the `dt > 0` check and `update` never matches it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cached<C> {
    pub(crate) period_s: f32,
    pub(crate) coeffs: C,
}
