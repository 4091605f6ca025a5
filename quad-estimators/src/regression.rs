//! Linear-regression derivative over a moving window (thesis 4.5, 4.6; section 4.2.1).

use crate::error::{EstimatorError, check_dt, check_meas, check_positive};

/// Largest magnitude of a sample the regressions accept (units of the sample; for the sonar's
/// heights, m): a million metres is far beyond any altimeter, and with it the window's sums of
/// products stay many orders of magnitude inside f32, so no slope of plausible samples can
/// overflow and no accepted sample can wedge the window. A larger sample is refused with
/// [`EstimatorError::MeasurementOutOfRange`] and changes nothing.
pub const REGRESSION_MAX_ABS_SAMPLE: f32 = 1.0e6;

/// Largest ratio `Σ u² / Σ (u - ū)²` of the window's sums (u the times relative to the origin;
/// with the square of a sample that has just left them in place of `Σ u²` when larger) before
/// they are re-summed exactly: the relative rounding of the centred sum is about
/// `f32::EPSILON` times this ratio. Uniform sampling stays below 8 (the origin lies in the
/// window, at worst at one end, and the sample leaving is at most one period beyond it), so
/// the early re-summation runs only after a gap (a large `dt`) or extreme jitter.
const REBASE_RATIO: f32 = 64.0;

/// A step longer than this many times the window's span is a gap: the window is re-summed
/// right after it. Uniform sampling has steps of at most the span (`N >= 2`).
const GAP_FACTOR: f32 = 4.0;

/// The window and its sums, shared by both regressions: samples `(x, y)` with `x` the time (or
/// the sample index) relative to an origin inside the window, and the sums of `u = x`,
/// `v = y - y0` over the window, `(0, y0)` being the newest sample at the last re-summation.
///
/// Centred on a sample of the window, the sums hold differences of nearby samples (exact in
/// f32 when the samples are within a factor 2 of each other) instead of the samples
/// themselves, so the slope `Σ(u - ū)(v - v̄) / Σ(u - ū)²` does not cancel away the samples'
/// magnitude (the former uncentred `Σ x y - Σ x Σ y / n` did: 3.6e-4 relative on a sonar
/// ramp). A sample enters and leaves the sums in O(1); once every `N` samples (and after a gap)
/// the origin moves to the newest sample and the sums are re-summed exactly from the window,
/// so the origin stays inside the window, rounding does not accumulate and a sample that has
/// left the window leaves no trace in them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window<const N: usize> {
    xs: [f32; N],
    ys: [f32; N],
    /// Index where the next sample is written (the oldest sample once the window is full);
    /// `N <= u16::MAX` is checked at compile time.
    head: u16,
    /// Samples in the window, `<= N`.
    count: u16,
    /// Samples since the last exact re-summation.
    since_resum: u16,
    /// The origin of the sums' values: the newest sample at the last re-summation (whose time
    /// is the origin of `xs`).
    y0: f32,
    su: f32,
    sv: f32,
    suu: f32,
    suv: f32,
}

impl<const N: usize> Window<N> {
    const EMPTY: Self = Self {
        xs: [0.0; N],
        ys: [0.0; N],
        head: 0,
        count: 0,
        since_resum: 0,
        y0: 0.0,
        su: 0.0,
        sv: 0.0,
        suu: 0.0,
        suv: 0.0,
    };

    /// Samples in the window.
    fn len(&self) -> usize {
        usize::from(self.count)
    }

    /// The newest sample `(x, y)` (zeros in an empty window).
    fn newest(&self) -> (f32, f32) {
        let i = (usize::from(self.head) + N - 1) % N;
        match (self.xs.get(i), self.ys.get(i)) {
            (Some(&x), Some(&y)) if self.count > 0 => (x, y),
            _ => (0.0, 0.0),
        }
    }

    /// Time from the oldest to the newest sample (0 with fewer than two samples).
    fn span(&self) -> f32 {
        let oldest = (usize::from(self.head) + N - self.len()) % N;
        match self.xs.get(oldest) {
            Some(x) if self.count >= 2 => self.newest().0 - x,
            _ => 0.0,
        }
    }

    /// `Σ (u - ū)²` and `Σ (u - ū)(v - v̄)` (zero with fewer than two samples).
    fn centred(&self) -> (f32, f32) {
        let n = self.count as f32;
        if self.count < 2 {
            return (0.0, 0.0);
        }
        (
            self.suu - self.su * self.su / n,
            self.suv - self.su * self.sv / n,
        )
    }

    /// Adds `(x_newest + dx, y)`, dropping the oldest sample of a full window.
    fn push(&mut self, y: f32, dx: f32) {
        let gap = self.count >= 1 && dx > GAP_FACTOR * self.span();
        let x = if self.count == 0 {
            self.y0 = y;
            0.0
        } else {
            self.newest().0 + dx
        };
        let mut removed_sq = 0.0_f32;
        let head = usize::from(self.head);
        if self.len() == N {
            if let (Some(&uo), Some(&yo)) = (self.xs.get(head), self.ys.get(head)) {
                let vo = yo - self.y0;
                removed_sq = uo * uo;
                self.su -= uo;
                self.sv -= vo;
                self.suu -= uo * uo;
                self.suv -= uo * vo;
            }
        } else {
            self.count += 1;
        }
        let (u, v) = (x, y - self.y0);
        self.su += u;
        self.sv += v;
        self.suu += u * u;
        self.suv += u * v;
        // `head < N` always (it only ever advances modulo N); `get_mut` instead of indexing
        // keeps the step free of a bounds-check panic path.
        if let (Some(xs), Some(ys)) = (self.xs.get_mut(head), self.ys.get_mut(head)) {
            *xs = x;
            *ys = y;
        }
        // `< N <= u16::MAX`: the conversion is exact.
        self.head = ((head + 1) % N) as u16;
        self.since_resum += 1;
        let (den, _) = self.centred();
        let magnitude = self.suu.max(removed_sq);
        // (A NaN centred sum counts as cancelling.)
        let cancels = self.count >= 2 && (den.is_nan() || magnitude > REBASE_RATIO * den);
        if usize::from(self.since_resum) >= N || gap || cancels {
            self.resum();
        }
    }

    /// Moves the origin to the newest sample (its time 0, its value `y0`) and re-sums exactly
    /// (O(N), once every N samples and after a gap).
    fn resum(&mut self) {
        let (x0, y0) = self.newest();
        let (mut su, mut sv, mut suu, mut suv) = (0.0, 0.0, 0.0, 0.0);
        // While filling, the samples are at 0..count; once full, everywhere.
        let count = self.len();
        for (x, &y) in self.xs.iter_mut().zip(&self.ys).take(count) {
            *x -= x0;
            let (u, v) = (*x, y - y0);
            su += u;
            sv += v;
            suu += u * u;
            suv += u * v;
        }
        self.y0 = y0;
        (self.su, self.sv, self.suu, self.suv) = (su, sv, suu, suv);
        self.since_resum = 0;
    }

    /// `true` if every sum is finite.
    fn sums_finite(&self) -> bool {
        [self.su, self.sv, self.suu, self.suv, self.newest().0]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// `Ok(())` for a finite sample within [`REGRESSION_MAX_ABS_SAMPLE`].
fn check_sample(y: f32) -> Result<(), EstimatorError> {
    check_meas(y)?;
    if y.abs() <= REGRESSION_MAX_ABS_SAMPLE {
        Ok(())
    } else {
        Err(EstimatorError::MeasurementOutOfRange)
    }
}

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
/// - Accuracy: the sums are centred on the newest sample (the samples' magnitude does not
///   cancel), so the slope is the least-squares slope of the window's f32 samples to a few
///   f32 roundings of the slope itself, whatever the samples' offset.
/// - Work per sample: O(1) (the sums are shifted to each new sample), plus one exact
///   re-summation over the window every `N` samples (so rounding never accumulates, and a
///   sample that has left the window leaves no trace).
/// - Plausible input: `|y| <=` [`REGRESSION_MAX_ABS_SAMPLE`]; beyond it a sample is refused.
/// - Until two samples have arrived the slope is undefined and [`update`](Self::update)
///   returns `Ok(None)`; with `2 <= count < N` the fit uses the samples available.
/// - `2 <= N <= 65535` is checked at compile time.
/// - Missing samples: there is nothing to predict; skip the update. This variant assumes the
///   samples it is given are one period apart, so when samples can be dropped (or `dt`
///   jitters) use [`TimedRegressionDerivative`].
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
    /// The window, at x = the sample index.
    window: Window<N>,
}

impl<const N: usize> RegressionDerivative<N> {
    const WINDOW_OK: () = assert!(
        N >= 2 && N <= u16::MAX as usize,
        "the regression window needs 2 <= N <= 65535 samples"
    );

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
            window: Window::EMPTY,
        })
    }

    /// The sample period in seconds.
    pub fn sample_period_s(&self) -> f32 {
        self.sample_period_s
    }

    /// Empties the window (as after [`new`](Self::new)).
    pub fn reset(&mut self) {
        self.window = Window::EMPTY;
    }

    /// Fills the window with samples lying on the line of value `value` (its newest sample) and
    /// slope `derivative_per_s`, so the next updates continue from that estimate without a
    /// start-up transient.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] if either argument is not finite,
    /// [`EstimatorError::MeasurementOutOfRange`] if a sample of the line lies beyond
    /// [`REGRESSION_MAX_ABS_SAMPLE`]; the estimator is then unchanged.
    pub fn reset_to(&mut self, value: f32, derivative_per_s: f32) -> Result<(), EstimatorError> {
        check_meas(value)?;
        check_meas(derivative_per_s)?;
        let mut window = Window::EMPTY;
        let step = derivative_per_s * self.sample_period_s;
        for i in 0..N {
            let y = value - step * (N - 1 - i) as f32;
            check_sample(y)?;
            window.push(y, 1.0);
        }
        self.window = window;
        Ok(())
    }

    /// Samples in the window (`0..=N`).
    pub fn len(&self) -> usize {
        self.window.len()
    }

    /// `true` before the first sample.
    pub fn is_empty(&self) -> bool {
        self.window.count == 0
    }

    /// The current derivative estimate in units per second, `None` with fewer than two samples.
    pub fn derivative(&self) -> Option<f32> {
        let n = self.window.len();
        if n < 2 {
            return None;
        }
        let nf = n as f32;
        // Σ (x - x̄)² = n (n² - 1) / 12 for x = 0..n, exactly (the indices are integers).
        let sxx_c = nf * (nf * nf - 1.0) / 12.0;
        let (_, sxy_c) = self.window.centred();
        Some(sxy_c / sxx_c / self.sample_period_s)
    }

    /// Adds sample `y` and returns the derivative (units of `y` per second), `None` until two
    /// samples have arrived.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] if `y` is not finite,
    /// [`EstimatorError::MeasurementOutOfRange`] if `|y|` exceeds
    /// [`REGRESSION_MAX_ABS_SAMPLE`]; [`EstimatorError::NonFiniteResult`] if the derivative
    /// overflows (only for sample periods near the smallest positive floats). The window is
    /// then unchanged. Within the plausible range the sums cannot overflow, so no accepted
    /// sample makes the window refuse later ones, and an extreme accepted sample is forgotten
    /// once it has left the window.
    pub fn update(&mut self, y: f32) -> Result<Option<f32>, EstimatorError> {
        check_sample(y)?;
        let mut next = *self;
        next.window.push(y, 1.0);
        let d = next.derivative();
        if !(next.window.sums_finite() && d.is_none_or(f32::is_finite)) {
            return Err(EstimatorError::NonFiniteResult);
        }
        *self = next;
        Ok(d)
    }
}

/// Slope of the least-squares line through the last `N` samples against their timestamps,
/// in units per second: the variant of [`RegressionDerivative`] for jittery sampling.
///
/// Each sample comes with `dt`, the seconds since the previous sample; the fit regresses `y`
/// on the accumulated sample times `x_i` (4.6 with real abscissae):
///
/// `k = (Σ x_i y_i - Σ x_i Σ y_i / n) / (Σ x_i² - (Σ x_i)² / n)`,
///
/// which does not depend on the time origin. The sums are centred on the newest sample (times
/// and samples alike), shifted in O(1) per sample and re-summed exactly every `N` samples and
/// after a gap, so `f32` precision does not decay over long runs and the samples' magnitude
/// does not cancel away (as for [`RegressionDerivative`]).
///
/// - Very large `dt` (a dropped run of samples) is valid: the fit then spans the gap and
///   returns the mean slope across it; the window forgets the gap after `N - 1` more samples
///   and is then exact on the new samples again.
/// - `2 <= N <= 65535` is checked at compile time.
/// - Plausible input: `|y| <=` [`REGRESSION_MAX_ABS_SAMPLE`]; beyond it a sample is refused.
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
    /// The window, at x = the sample times.
    window: Window<N>,
}

impl<const N: usize> Default for TimedRegressionDerivative<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> TimedRegressionDerivative<N> {
    const WINDOW_OK: () = assert!(
        N >= 2 && N <= u16::MAX as usize,
        "the regression window needs 2 <= N <= 65535 samples"
    );

    /// An empty estimator.
    pub fn new() -> Self {
        let () = Self::WINDOW_OK;
        Self {
            window: Window::EMPTY,
        }
    }

    /// Empties the window.
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Fills the window with `N` samples `sample_period_s` apart on the line of value `value`
    /// (its newest sample) and slope `derivative_per_s` (units per second), so the next
    /// updates continue from that estimate without a start-up transient.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] if `value` or `derivative_per_s` is not finite,
    /// [`EstimatorError::MeasurementOutOfRange`] if a sample of the line lies beyond
    /// [`REGRESSION_MAX_ABS_SAMPLE`], [`EstimatorError::InvalidTimeStep`] for a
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
            check_sample(y)?;
            next.update(y, sample_period_s)?;
        }
        *self = next;
        Ok(())
    }

    /// Samples in the window (`0..=N`).
    pub fn len(&self) -> usize {
        self.window.len()
    }

    /// `true` before the first sample.
    pub fn is_empty(&self) -> bool {
        self.window.count == 0
    }

    /// The current derivative estimate in units per second, `None` with fewer than two samples.
    pub fn derivative(&self) -> Option<f32> {
        if self.window.count < 2 {
            return None;
        }
        let (den, num) = self.window.centred();
        Some(num / den)
    }

    /// Adds sample `y` taken `dt_s` seconds after the previous one (for the first sample after
    /// [`new`](Self::new)/[`reset`](Self::reset) `dt_s` is checked but otherwise unused) and
    /// returns the derivative, `None` until two samples have arrived.
    ///
    /// # Errors
    /// [`EstimatorError::NonFiniteMeasurement`] for a non-finite `y`,
    /// [`EstimatorError::MeasurementOutOfRange`] for `|y|` beyond
    /// [`REGRESSION_MAX_ABS_SAMPLE`], [`EstimatorError::InvalidTimeStep`] for `dt_s <= 0` or
    /// non-finite, [`EstimatorError::NonFiniteResult`] if the fit degenerates (a `dt_s` too
    /// small to separate the times in `f32`, or overflow). The estimator is then unchanged.
    pub fn update(&mut self, y: f32, dt_s: f32) -> Result<Option<f32>, EstimatorError> {
        check_sample(y)?;
        check_dt(dt_s)?;
        let mut next = *self;
        next.window.push(y, dt_s);
        let d = next.derivative();
        if !(next.window.sums_finite() && d.is_none_or(f32::is_finite)) {
            return Err(EstimatorError::NonFiniteResult);
        }
        *self = next;
        Ok(d)
    }
}
