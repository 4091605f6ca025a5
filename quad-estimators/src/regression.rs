//! Linear-regression derivative over a moving window (thesis 4.5, 4.6; section 4.2.1).

use crate::error::{EstimatorError, check_dt, check_meas, check_positive};

/// Slope of the least-squares line through the last `N` samples, in units per second, for
/// uniformly spaced samples (the AR.Drone driver's vertical speed: `N = 3` sonar heights at
/// 25 Hz).
///
/// With the samples of the window at `x_i = 0, 1, ..., n - 1` (oldest first, `n = min(count, N)`),
/// the least-squares slope of `y = k x + b` (4.5) is (4.6)
///
/// `k = (n Σ x_i y_i - Σ x_i Σ y_i) / (n Σ x_i² - (Σ x_i)²)` (per sample),
///
/// and the derivative is `k / T` with `T` the sample period in seconds (the thesis' pseudo-code
/// multiplies by `T`; see the errata). The estimate is the slope at the window's centre, so it
/// lags the newest sample by `(N - 1) T / 2`.
///
/// - Units: whatever unit `y` has, per second (m in, m/s out).
/// - Work per sample: O(1) (running sums; an exact re-summation over the window is built
///   alongside and replaces the running sums every `N` samples, so rounding never drifts).
/// - Until two samples have arrived the slope is undefined and [`update`](Self::update)
///   returns `Ok(None)`; with `2 <= count < N` the fit uses the samples available.
/// - `N >= 2` is checked at compile time.
/// - Missing samples: there is nothing to predict; skip the update. This variant assumes the
///   samples it is given are one period apart, so when samples can be dropped (or `dt`
///   jitters) use [`TimedRegressionDerivative`].
/// - Size: `4 N + 44` bytes on 64-bit targets, rounded up to a multiple of 8 (`4 N + 32` on
///   32-bit; `usize` indices).
///
/// # Example
/// ```
/// use quad_estimators::RegressionDerivative;
/// // Driver setting: 3 sonar heights at 25 Hz; a climb at 0.5 m/s.
/// let mut d = RegressionDerivative::<3>::new(0.04).unwrap();
/// let mut v = None;
/// for k in 0..10 {
///     v = d.update(1.0 + 0.5 * 0.04 * k as f32).unwrap();
/// }
/// approx::assert_relative_eq!(v.unwrap(), 0.5, max_relative = 1e-4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegressionDerivative<const N: usize> {
    sample_period_s: f32,
    buf: [f32; N],
    /// Index where the next sample is written (the oldest sample once the window is full).
    head: usize,
    /// Samples in the window, `<= N`.
    count: usize,
    /// Running `Σ y` and `Σ x y` over the window, `x = 0..count` oldest first.
    sum_y: f32,
    sum_xy: f32,
    /// Exact sums of the samples of the current cycle of `N` arrivals.
    fresh_y: f32,
    fresh_xy: f32,
    fresh_n: usize,
}

impl<const N: usize> RegressionDerivative<N> {
    const WINDOW_OK: () = assert!(N >= 2, "the regression window needs N >= 2 samples");

    /// A derivative estimator for samples `sample_period_s` seconds apart (> 0, finite).
    ///
    /// # Errors
    /// [`EstimatorError::InvalidParameter`] (`sample_period_s`) if the period is not finite
    /// and positive.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::RegressionDerivative;
    /// assert!(RegressionDerivative::<3>::new(0.04).is_ok());
    /// assert!(RegressionDerivative::<3>::new(0.0).is_err());
    /// # approx::assert_relative_eq!(RegressionDerivative::<3>::new(0.04).unwrap().sample_period_s(), 0.04);
    /// ```
    pub fn new(sample_period_s: f32) -> Result<Self, EstimatorError> {
        let () = Self::WINDOW_OK;
        check_positive(sample_period_s, "sample_period_s")?;
        Ok(Self {
            sample_period_s,
            buf: [0.0; N],
            head: 0,
            count: 0,
            sum_y: 0.0,
            sum_xy: 0.0,
            fresh_y: 0.0,
            fresh_xy: 0.0,
            fresh_n: 0,
        })
    }

    /// The sample period in seconds.
    pub fn sample_period_s(&self) -> f32 {
        self.sample_period_s
    }

    /// Empties the window (as after [`new`](Self::new)).
    pub fn reset(&mut self) {
        *self = Self {
            sample_period_s: self.sample_period_s,
            ..Self::new_unchecked()
        };
    }

    /// Fills the window with samples lying on the line of value `value` (its newest sample) and
    /// slope `derivative_per_s`, so the next updates continue from that estimate without a
    /// start-up transient.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] if either argument is not finite (or the
    /// extrapolated window overflows); the estimator is then unchanged.
    pub fn reset_to(&mut self, value: f32, derivative_per_s: f32) -> Result<(), EstimatorError> {
        check_meas(value)?;
        check_meas(derivative_per_s)?;
        let mut next = *self;
        next.reset();
        let step = derivative_per_s * self.sample_period_s;
        for i in 0..N {
            let y = value - step * (N - 1 - i) as f32;
            check_meas(y)?;
            next.push(y);
        }
        *self = next;
        Ok(())
    }

    fn new_unchecked() -> Self {
        Self {
            sample_period_s: 1.0,
            buf: [0.0; N],
            head: 0,
            count: 0,
            sum_y: 0.0,
            sum_xy: 0.0,
            fresh_y: 0.0,
            fresh_xy: 0.0,
            fresh_n: 0,
        }
    }

    /// Samples in the window (`0..=N`).
    pub fn len(&self) -> usize {
        self.count
    }

    /// `true` before the first sample.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    fn push(&mut self, y: f32) {
        // `head < N` always (it only ever advances modulo N); `get_mut` instead of indexing
        // keeps the step free of a bounds-check panic path (firmware links no panic code).
        let Some(slot) = self.buf.get_mut(self.head) else {
            return;
        };
        if self.count < N {
            self.sum_xy += self.count as f32 * y;
            self.sum_y += y;
            self.count += 1;
        } else {
            let old = *slot;
            // Shifting every x down by one: Σ x y loses Σ y of the kept samples.
            self.sum_xy = self.sum_xy - (self.sum_y - old) + (N - 1) as f32 * y;
            self.sum_y = self.sum_y - old + y;
        }
        *slot = y;
        self.head = (self.head + 1) % N;
        self.fresh_xy += self.fresh_n as f32 * y;
        self.fresh_y += y;
        self.fresh_n += 1;
        if self.fresh_n == N {
            // The window now holds exactly this cycle's samples at x = 0..N.
            self.sum_y = self.fresh_y;
            self.sum_xy = self.fresh_xy;
            self.fresh_y = 0.0;
            self.fresh_xy = 0.0;
            self.fresh_n = 0;
        }
    }

    /// The current derivative estimate in units per second, `None` with fewer than two samples.
    pub fn derivative(&self) -> Option<f32> {
        match self.count {
            0 | 1 => None,
            // A full window (every sample but the first N - 1): the same expression with the
            // sample count a constant, so that its sums of x fold away.
            n if n == N => Some(self.slope(N)),
            n => Some(self.slope(n)),
        }
    }

    /// The least-squares slope of the `n >= 2` samples in the window, per second.
    #[inline(always)]
    fn slope(&self, n: usize) -> f32 {
        let nf = n as f32;
        let sum_x = nf * (nf - 1.0) / 2.0;
        // Σ (x - x̄)² = n (n² - 1) / 12 for x = 0..n.
        let sxx_c = nf * (nf * nf - 1.0) / 12.0;
        let sxy_c = self.sum_xy - sum_x * self.sum_y / nf;
        sxy_c / sxx_c / self.sample_period_s
    }

    /// Adds sample `y` and returns the derivative (units of `y` per second), `None` until two
    /// samples have arrived.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] if `y` is not finite;
    /// [`EstimatorError::NonFiniteResult`] if the sums or the derivative overflow. The window is
    /// then unchanged: a refused sample does not enter it. So a window holding a sample of
    /// extreme magnitude (accepted while it was alone, when there is no slope yet) refuses every
    /// later sample whose slope with it overflows, until [`reset`](Self::reset) or
    /// [`reset_to`](Self::reset_to) (test `a_window_holding_an_extreme_sample_refuses_until_reset`).
    /// Physical signals are far from that: heights of 1e3 m at a period of 1e-30 s still fit.
    // Always inlined: a flight step calls it on some samples only, and as a call it made the
    // caller save registers around it on every sample (4 instructions of the x86-64 step).
    #[inline(always)]
    pub fn update(&mut self, y: f32) -> Result<Option<f32>, EstimatorError> {
        check_meas(y)?;
        // In place, with a copy to undo: the copy reads the window as it was (long since
        // written), and only the rare failure reads it back. (Updating a copy and copying it
        // back would load the fields just stored, in wider pieces than they were stored in.)
        let before = *self;
        self.push(y);
        let d = self.derivative();
        if !(self.sum_y.is_finite() && self.sum_xy.is_finite() && d.is_none_or(f32::is_finite)) {
            *self = before;
            return Err(EstimatorError::NonFiniteResult);
        }
        Ok(d)
    }
}

/// Largest ratio `Σ x² / Σ (x - x̄)²` of the timed regression's running sums (with the square of
/// a sample that has just left them in place of `Σ x²` when larger) before they are re-summed
/// exactly relative to the newest sample: the relative rounding of the centred sum
/// `Σ x² - (Σ x)² / n` is about `f32::EPSILON` times this ratio, so 1000 keeps it near 1e-4.
/// Uniform sampling stays below 30 (times at most `2 N` periods from the base, spread over
/// `N`), so the exact re-summation runs only after a gap (a large `dt`) or extreme jitter.
const REBASE_RATIO: f32 = 1000.0;

/// A step longer than this many times the timed regression's window span is a gap: the window
/// is re-summed relative to the new sample (O(N), once per gap). Uniform sampling has steps
/// of at most the span (`N >= 2`), so only a gap or jitter by a factor 4 triggers it.
const GAP_FACTOR: f32 = 4.0;

/// Slope of the least-squares line through the last `N` samples against their timestamps,
/// in units per second: the variant of [`RegressionDerivative`] for jittery sampling.
///
/// Each sample comes with `dt`, the seconds since the previous sample; the fit regresses `y`
/// on the accumulated sample times `x_i` (4.6 with real abscissae):
///
/// `k = (Σ x_i y_i - Σ x_i Σ y_i / n) / (Σ x_i² - (Σ x_i)² / n)`,
///
/// which does not depend on the time origin. Times are kept relative to a base that moves
/// forward every `N` samples, so `f32` precision does not decay over long runs, and exact sums
/// replace the running ones every `N` samples (O(1) work per sample, no drift). When the times
/// drift far from that base compared with their spread (after a long gap), the window is
/// re-summed once relative to its newest sample (O(N)), so the fit stays exact.
///
/// - Very large `dt` (a dropped run of samples) is valid: the fit then spans the gap and
///   returns the mean slope across it; the window forgets the gap after `N - 1` more samples
///   and is then exact on the new samples again.
/// - `N >= 2` is checked at compile time. Size: `8 N + 64` bytes on 64-bit targets, `8 N + 52` on 32-bit.
///
/// # Example
/// ```
/// use quad_estimators::TimedRegressionDerivative;
/// let mut d = TimedRegressionDerivative::<4>::new();
/// let (mut t, mut v) = (0.0_f32, None);
/// for dt in [0.04, 0.035, 0.047, 0.04, 0.038, 0.05] {
///     t += dt;
///     v = d.update(2.0 - 0.3 * t, dt).unwrap();
/// }
/// approx::assert_relative_eq!(v.unwrap(), -0.3, max_relative = 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedRegressionDerivative<const N: usize> {
    xs: [f32; N],
    ys: [f32; N],
    head: usize,
    count: usize,
    /// Running sums; x relative to the running base.
    sx: f32,
    sy: f32,
    sxx: f32,
    sxy: f32,
    /// Time of the newest sample relative to the running base.
    t_run: f32,
    /// Exact sums of this cycle's samples; x relative to the cycle's first sample.
    fx: f32,
    fy: f32,
    fxx: f32,
    fxy: f32,
    t_fresh: f32,
    fresh_n: usize,
}

impl<const N: usize> Default for TimedRegressionDerivative<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> TimedRegressionDerivative<N> {
    const WINDOW_OK: () = assert!(N >= 2, "the regression window needs N >= 2 samples");

    /// An empty estimator.
    pub fn new() -> Self {
        let () = Self::WINDOW_OK;
        Self {
            xs: [0.0; N],
            ys: [0.0; N],
            head: 0,
            count: 0,
            sx: 0.0,
            sy: 0.0,
            sxx: 0.0,
            sxy: 0.0,
            t_run: 0.0,
            fx: 0.0,
            fy: 0.0,
            fxx: 0.0,
            fxy: 0.0,
            t_fresh: 0.0,
            fresh_n: 0,
        }
    }

    /// Empties the window.
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Time from the oldest to the newest sample of the window, s (0 with one sample). The
    /// newest `fresh_n` samples hold times relative to the cycle's base, older ones relative to
    /// the running base; the newest sample is at `t_fresh` and `t_run` in those frames.
    fn span(&self) -> f32 {
        if self.count == 0 {
            return 0.0;
        }
        let oldest = (self.head + N - self.count) % N;
        if self.count - 1 < self.fresh_n {
            self.t_fresh - self.xs[oldest]
        } else {
            self.t_run - self.xs[oldest]
        }
    }

    /// Re-expresses every time of the window relative to the newest sample and replaces the
    /// running sums by exact ones (O(N); only after a gap, see [`REBASE_RATIO`]). The newest
    /// `fresh_n` samples hold times relative to the cycle's base, the older ones relative to
    /// the running base; both are made relative to the newest sample in their own frame, so
    /// the closely spaced recent samples keep their precision. The cycle restarts empty, as
    /// just after an adoption.
    fn rebase(&mut self) {
        let newest = (self.head + N - 1) % N;
        let (run_new, fresh_new) = (self.t_run, self.t_fresh);
        let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
        for age in 0..self.count {
            let i = (newest + N - age) % N;
            let x = if age < self.fresh_n {
                self.xs[i] - fresh_new
            } else {
                self.xs[i] - run_new
            };
            let y = self.ys[i];
            self.xs[i] = x;
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
        }
        self.sx = sx;
        self.sy = sy;
        self.sxx = sxx;
        self.sxy = sxy;
        self.t_run = 0.0;
        self.fx = 0.0;
        self.fy = 0.0;
        self.fxx = 0.0;
        self.fxy = 0.0;
        self.t_fresh = 0.0;
        self.fresh_n = 0;
    }

    /// Fills the window with `N` samples `sample_period_s` apart on the line of value `value`
    /// (its newest sample) and slope `derivative_per_s` (units per second), so the next
    /// updates continue from that estimate without a start-up transient.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] if `value` or `derivative_per_s` is not finite
    /// (or the extrapolated window overflows), [`EstimatorError::InvalidTimeStep`] for a
    /// `sample_period_s` that is not finite and > 0, [`EstimatorError::NonFiniteResult`] if
    /// the period is too small to separate the times in `f32`. The estimator is then unchanged.
    ///
    /// # Example
    /// ```
    /// use quad_estimators::TimedRegressionDerivative;
    /// let mut d = TimedRegressionDerivative::<3>::new();
    /// d.reset_to(1.0, 0.5, 0.04).unwrap();
    /// approx::assert_relative_eq!(d.derivative().unwrap(), 0.5, max_relative = 1e-4);
    /// let v = d.update(1.0 + 0.5 * 0.05, 0.05).unwrap().unwrap();
    /// approx::assert_relative_eq!(v, 0.5, max_relative = 1e-4);
    /// ```
    pub fn reset_to(
        &mut self,
        value: f32,
        derivative_per_s: f32,
        sample_period_s: f32,
    ) -> Result<(), EstimatorError> {
        check_meas(value)?;
        check_meas(derivative_per_s)?;
        check_dt(sample_period_s)?;
        let mut next = Self::new();
        let step = derivative_per_s * sample_period_s;
        for i in 0..N {
            let y = value - step * (N - 1 - i) as f32;
            check_meas(y)?;
            next.update(y, sample_period_s)?;
        }
        *self = next;
        Ok(())
    }

    /// Samples in the window (`0..=N`).
    pub fn len(&self) -> usize {
        self.count
    }

    /// `true` before the first sample.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The current derivative estimate in units per second, `None` with fewer than two samples.
    pub fn derivative(&self) -> Option<f32> {
        if self.count < 2 {
            return None;
        }
        let n = self.count as f32;
        let den = self.sxx - self.sx * self.sx / n;
        let num = self.sxy - self.sx * self.sy / n;
        Some(num / den)
    }

    /// Adds sample `y` taken `dt_s` seconds after the previous one (for the first sample after
    /// [`new`](Self::new)/[`reset`](Self::reset) `dt_s` is checked but otherwise unused) and
    /// returns the derivative, `None` until two samples have arrived.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite `y`,
    /// [`EstimatorError::InvalidTimeStep`] for `dt_s <= 0` or non-finite,
    /// [`EstimatorError::NonFiniteResult`] if the fit degenerates (a `dt_s` too small to
    /// separate the times in `f32`, or overflow). The estimator is then unchanged.
    pub fn update(&mut self, y: f32, dt_s: f32) -> Result<Option<f32>, EstimatorError> {
        check_meas(y)?;
        check_dt(dt_s)?;
        let mut n = *self;
        // A step much longer than the window's span (a gap): re-sum relative to this sample
        // right after adding it, before later small steps are added to a large time and lose
        // their precision.
        let gap = n.count >= 1 && dt_s > GAP_FACTOR * n.span();
        let x_run = if n.count == 0 { 0.0 } else { n.t_run + dt_s };
        let x_fresh = if n.fresh_n == 0 {
            0.0
        } else {
            n.t_fresh + dt_s
        };
        // The largest squared time that leaves the sums in this step: its rounding stays in them.
        let mut removed_sq = 0.0_f32;
        if n.count == N {
            // The oldest sample belongs to the previous cycle: stored relative to the running base.
            let (xo, yo) = (n.xs[n.head], n.ys[n.head]);
            removed_sq = xo * xo;
            n.sx -= xo;
            n.sy -= yo;
            n.sxx -= xo * xo;
            n.sxy -= xo * yo;
        } else {
            n.count += 1;
        }
        n.sx += x_run;
        n.sy += y;
        n.sxx += x_run * x_run;
        n.sxy += x_run * y;
        n.t_run = x_run;
        n.xs[n.head] = x_fresh;
        n.ys[n.head] = y;
        n.head = (n.head + 1) % N;
        n.fx += x_fresh;
        n.fy += y;
        n.fxx += x_fresh * x_fresh;
        n.fxy += x_fresh * y;
        n.t_fresh = x_fresh;
        n.fresh_n += 1;
        if n.fresh_n == N {
            // The window holds exactly this cycle's samples: adopt the exact sums and base.
            n.sx = n.fx;
            n.sy = n.fy;
            n.sxx = n.fxx;
            n.sxy = n.fxy;
            n.t_run = n.t_fresh;
            n.fx = 0.0;
            n.fy = 0.0;
            n.fxx = 0.0;
            n.fxy = 0.0;
            n.t_fresh = 0.0;
            n.fresh_n = 0;
        }
        let magnitude = n.sxx.max(removed_sq);
        let centred = n.sxx - n.sx * n.sx / n.count as f32;
        let cancels = centred.is_nan() || magnitude > REBASE_RATIO * centred;
        if gap || (n.count >= 2 && cancels) {
            // After a gap, when the times sit far from the running base compared with their
            // spread, or when a far sample has just left the sums (its rounding stays in
            // them), the centred sums would cancel catastrophically: re-sum exactly.
            n.rebase();
        }
        let d = n.derivative();
        let sums_ok = [n.sx, n.sy, n.sxx, n.sxy, n.t_run, n.t_fresh]
            .iter()
            .all(|v| v.is_finite());
        if !sums_ok || !d.is_none_or(f32::is_finite) {
            return Err(EstimatorError::NonFiniteResult);
        }
        *self = n;
        Ok(d)
    }
}
