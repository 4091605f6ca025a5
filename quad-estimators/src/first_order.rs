//! Bilinear (Tustin) coefficients shared by the first-order filters.

use crate::error::{EstimatorError, check_positive};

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

/// The part every fixed-period first-order filter shares: its time constant, validated once,
/// and the bilinear coefficients precomputed for an optional fixed sample period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FirstOrderCore {
    pub(crate) tau: f32,
    pub(crate) cached: Cached<FirstOrder>,
}

impl FirstOrderCore {
    /// Time constant `time_constant_s` (> 0, finite), no fixed period.
    pub(crate) fn new(time_constant_s: f32) -> Result<Self, EstimatorError> {
        check_positive(time_constant_s, "time_constant_s")?;
        Ok(Self {
            tau: time_constant_s,
            cached: Cached {
                period_s: 0.0,
                coeffs: FirstOrder { a: 0.0, b: 0.0 },
            },
        })
    }

    /// As [`FirstOrderCore::new`], with coefficients for `sample_period_s` (> 0, finite).
    pub(crate) fn with_sample_period(
        time_constant_s: f32,
        sample_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        let mut c = Self::new(time_constant_s)?;
        check_positive(sample_period_s, "sample_period_s")?;
        c.cached = Cached {
            period_s: sample_period_s,
            coeffs: FirstOrder::new(time_constant_s, sample_period_s),
        };
        Ok(c)
    }

    /// The thesis' tuning form (4.28, 4.30): the pole `alpha = (2 tau - T) / (2 tau + T)` in
    /// `[0, 1)` at the fixed period `T`, so `tau = T (1 + alpha) / (2 (1 - alpha))`.
    pub(crate) fn from_alpha(alpha: f32, sample_period_s: f32) -> Result<Self, EstimatorError> {
        if !(alpha.is_finite() && (0.0..1.0).contains(&alpha)) {
            return Err(EstimatorError::InvalidParameter { name: "alpha" });
        }
        check_positive(sample_period_s, "sample_period_s")?;
        Self::with_sample_period(
            sample_period_s * (1.0 + alpha) / (2.0 * (1.0 - alpha)),
            sample_period_s,
        )
    }

    /// The coefficients for step `dt` (the precomputed ones at the fixed period).
    pub(crate) fn coeffs(&self, dt: f32) -> FirstOrder {
        if dt == self.cached.period_s {
            self.cached.coeffs
        } else {
            FirstOrder::new(self.tau, dt)
        }
    }
}

/// The constructors and the time-constant accessor every [`FirstOrderCore`] filter has, written
/// once: `new` (per-call `dt`), `with_sample_period` (coefficients precomputed for a fixed
/// period) and `time_constant_s`; with `from_alpha` also the thesis' tuning form. The filter
/// provides `fn with_core(FirstOrderCore) -> Self`, its start state.
macro_rules! first_order_constructors {
    ($ty:ident) => {
        impl $ty {
            /// A filter with time constant `time_constant_s` (> 0, finite) for per-call `dt`.
            ///
            /// # Errors
            /// [`EstimatorError::InvalidParameter`] (`time_constant_s`).
            pub fn new(time_constant_s: f32) -> Result<Self, EstimatorError> {
                Ok(Self::with_core($crate::first_order::FirstOrderCore::new(
                    time_constant_s,
                )?))
            }

            /// As [`new`](Self::new), with coefficients precomputed for `sample_period_s`
            /// (> 0, finite), used by `step` (and by `update` when `dt` equals the period).
            ///
            /// # Errors
            /// [`EstimatorError::InvalidParameter`] (`time_constant_s`, `sample_period_s`).
            pub fn with_sample_period(
                time_constant_s: f32,
                sample_period_s: f32,
            ) -> Result<Self, EstimatorError> {
                Ok(Self::with_core(
                    $crate::first_order::FirstOrderCore::with_sample_period(
                        time_constant_s,
                        sample_period_s,
                    )?,
                ))
            }

            /// The time constant in seconds.
            pub fn time_constant_s(&self) -> f32 {
                self.core.tau
            }
        }
    };
    ($ty:ident, from_alpha) => {
        first_order_constructors!($ty);

        impl $ty {
            /// The thesis' tuning form (4.28 for the low-pass, 4.30 for its derivative): the
            /// pole `alpha = (2 tau - T) / (2 tau + T)` in `[0, 1)` at the fixed period `T`, so
            /// `tau = T (1 + alpha) / (2 (1 - alpha))`. Larger `alpha` filters more.
            ///
            /// # Errors
            /// [`EstimatorError::InvalidParameter`] (`alpha`, `sample_period_s`).
            pub fn from_alpha(alpha: f32, sample_period_s: f32) -> Result<Self, EstimatorError> {
                Ok(Self::with_core(
                    $crate::first_order::FirstOrderCore::from_alpha(alpha, sample_period_s)?,
                ))
            }
        }
    };
}
pub(crate) use first_order_constructors;
