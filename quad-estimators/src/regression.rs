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

/// The window's sums of `u = x` and `v = y - y0` (see [`Window`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sums {
    su: f32,
    sv: f32,
    suu: f32,
    suv: f32,
}

impl Sums {
    const ZERO: Self = Self {
        su: 0.0,
        sv: 0.0,
        suu: 0.0,
        suv: 0.0,
    };

    /// `Σ (u - ū)²` and `Σ (u - ū)(v - v̄)` over `count` samples (zero with fewer than two).
    fn centred(&self, count: u16) -> (f32, f32) {
        let n = count as f32;
        if count < 2 {
            return (0.0, 0.0);
        }
        (
            self.suu - self.su * self.su / n,
            self.suv - self.su * self.sv / n,
        )
    }
}

/// What adding one sample does to a [`Window`], worked out without changing it (so that
/// an update can refuse a sample whose result would not be finite before anything is
/// written; see [`Window::plan`]).
#[derive(Clone, Copy)]
struct Step {
    /// The new sample, at the window's current origin.
    x: f32,
    y: f32,
    /// The origin of the sums' values once the sample is in (set by the first sample).
    y0: f32,
    /// Samples in the window once the sample is in.
    count: u16,
    /// `true` if the window is re-summed right after the sample (the origin then moves to it).
    resum: bool,
    /// The sums the window ends with: shifted by the sample, or re-summed exactly (`resum`).
    sums: Sums,
}

impl Step {
    /// `true` if every sum the window would end with, and its newest time, is finite (the
    /// newest time is `x`, or `x - x` after a re-summation: finite alike).
    fn sums_finite(&self) -> bool {
        let s = self.sums;
        [s.su, s.sv, s.suu, s.suv, self.x]
            .iter()
            .all(|v| v.is_finite())
    }
}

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
///
/// A sample is added in two parts: [`plan`](Self::plan) works out every value the window
/// would end with, reading only, and [`commit`](Self::commit) writes them. An update checks
/// the plan in between, so a refused sample leaves the window untouched without a copy of it
/// to fall back on.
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
    sums: Sums,
}

impl<const N: usize> Window<N> {
    const EMPTY: Self = Self {
        xs: [0.0; N],
        ys: [0.0; N],
        head: 0,
        count: 0,
        since_resum: 0,
        y0: 0.0,
        sums: Sums::ZERO,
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

    /// What adding `(x_newest + dx, y)` (dropping the oldest sample of a full window) leads
    /// to; the window is not changed.
    ///
    /// The arithmetic is that of adding the sample and then, once every `N` samples, after a
    /// gap or when the centred sum cancels, moving the origin to the new sample and
    /// re-summing the window exactly, operation for operation, so [`commit`](Self::commit)
    /// leaves the window as adding the sample in place would, bit for bit.
    fn plan(&self, y: f32, dx: f32) -> Step {
        let gap = self.count >= 1 && dx > GAP_FACTOR * self.span();
        let (x, y0) = if self.count == 0 {
            (0.0, y)
        } else {
            (self.newest().0 + dx, self.y0)
        };
        let mut sums = self.sums;
        let mut count = self.count;
        let mut removed_sq = 0.0_f32;
        let head = usize::from(self.head);
        if self.len() == N {
            if let (Some(&uo), Some(&yo)) = (self.xs.get(head), self.ys.get(head)) {
                let vo = yo - y0;
                removed_sq = uo * uo;
                sums.su -= uo;
                sums.sv -= vo;
                sums.suu -= uo * uo;
                sums.suv -= uo * vo;
            }
        } else {
            count += 1;
        }
        let (u, v) = (x, y - y0);
        sums.su += u;
        sums.sv += v;
        sums.suu += u * u;
        sums.suv += u * v;
        let (den, _) = sums.centred(count);
        let magnitude = sums.suu.max(removed_sq);
        // (A NaN centred sum counts as cancelling.)
        let cancels = count >= 2 && (den.is_nan() || magnitude > REBASE_RATIO * den);
        let resum = usize::from(self.since_resum) + 1 >= N || gap || cancels;
        let sums = if resum {
            self.resummed(x, y, count)
        } else {
            sums
        };
        Step {
            x,
            y,
            y0,
            count,
            resum,
            sums,
        }
    }

    /// The exact sums over the window with `(x, y)` written at `head` and `count` samples,
    /// about the origin `(x, y)` (O(N)): what re-summing it after adding the sample gives.
    fn resummed(&self, x: f32, y: f32, count: u16) -> Sums {
        let head = usize::from(self.head);
        let mut s = Sums::ZERO;
        // While filling, the samples are at 0..count; once full, everywhere.
        for (i, (&xi, &yi)) in self
            .xs
            .iter()
            .zip(&self.ys)
            .take(usize::from(count))
            .enumerate()
        {
            let (xi, yi) = if i == head { (x, y) } else { (xi, yi) };
            let (u, v) = (xi - x, yi - y);
            s.su += u;
            s.sv += v;
            s.suu += u * u;
            s.suv += u * v;
        }
        s
    }

    /// Writes what [`plan`](Self::plan) worked out (from this same window).
    fn commit(&mut self, step: &Step) {
        let head = usize::from(self.head);
        // `head < N` always (it only ever advances modulo N); `get_mut` instead of indexing
        // keeps the step free of a bounds-check panic path.
        if let (Some(xs), Some(ys)) = (self.xs.get_mut(head), self.ys.get_mut(head)) {
            *xs = step.x;
            *ys = step.y;
        }
        // `< N <= u16::MAX`: the conversion is exact.
        self.head = ((head + 1) % N) as u16;
        self.count = step.count;
        self.sums = step.sums;
        if step.resum {
            // The origin moves to the new sample: its time 0, its value `y0`.
            for x in self.xs.iter_mut().take(usize::from(step.count)) {
                *x -= step.x;
            }
            self.y0 = step.y;
            self.since_resum = 0;
        } else {
            self.y0 = step.y0;
            self.since_resum += 1;
        }
    }

    /// Adds `(x_newest + dx, y)`, dropping the oldest sample of a full window.
    fn push(&mut self, y: f32, dx: f32) {
        let step = self.plan(y, dx);
        self.commit(&step);
    }

    /// Adds `(x_newest + dx, y)` if the window's sums and `slope(count, sums)` of the window
    /// with it are finite, and returns that slope; otherwise
    /// [`EstimatorError::NonFiniteResult`] and the window is unchanged.
    fn try_push(
        &mut self,
        y: f32,
        dx: f32,
        slope: impl FnOnce(u16, &Sums) -> Option<f32>,
    ) -> Result<Option<f32>, EstimatorError> {
        let step = self.plan(y, dx);
        let d = slope(step.count, &step.sums);
        if !(step.sums_finite() && d.is_none_or(f32::is_finite)) {
            return Err(EstimatorError::NonFiniteResult);
        }
        self.commit(&step);
        Ok(d)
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
        Self::slope(self.window.count, &self.window.sums, self.sample_period_s)
    }

    /// The derivative of a window of `count` samples with sums `sums`.
    fn slope(count: u16, sums: &Sums, sample_period_s: f32) -> Option<f32> {
        if count < 2 {
            return None;
        }
        let nf = count as f32;
        // Σ (x - x̄)² = n (n² - 1) / 12 for x = 0..n, exactly (the indices are integers).
        let sxx_c = nf * (nf * nf - 1.0) / 12.0;
        let (_, sxy_c) = sums.centred(count);
        Some(sxy_c / sxx_c / sample_period_s)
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
        let period = self.sample_period_s;
        // Checked before anything is written (no copy of the window to commit).
        self.window
            .try_push(y, 1.0, |count, sums| Self::slope(count, sums, period))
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
        Self::slope(self.window.count, &self.window.sums)
    }

    /// The derivative of a window of `count` samples with sums `sums`.
    fn slope(count: u16, sums: &Sums) -> Option<f32> {
        if count < 2 {
            return None;
        }
        let (den, num) = sums.centred(count);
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
        // Checked before anything is written (no copy of the window to commit).
        self.window.try_push(y, dt_s, Self::slope)
    }
}

#[cfg(test)]
mod tests {
    //! The update checks a sample before writing it: these tests hold it to the former
    //! algorithm (add the sample to a copy of the window, check, keep the copy), kept here as
    //! the reference, bit for bit, and check that a refused sample changes no bit.

    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    fn cfg() -> Config {
        Config {
            cases: 256,
            rng_seed: RngSeed::Fixed(0x7e61),
            failure_persistence: None,
            ..Config::default()
        }
    }

    /// Every bit of a window.
    fn bits<const N: usize>(w: &Window<N>) -> ([u32; N], [u32; N], [u16; 3], [u32; 5]) {
        let s = w.sums;
        (
            w.xs.map(f32::to_bits),
            w.ys.map(f32::to_bits),
            [w.head, w.count, w.since_resum],
            [w.y0, s.su, s.sv, s.suu, s.suv].map(f32::to_bits),
        )
    }

    fn result_bits(r: Result<Option<f32>, EstimatorError>) -> Result<Option<u32>, EstimatorError> {
        r.map(|d| d.map(f32::to_bits))
    }

    /// The former in-place addition of a sample.
    fn reference_push<const N: usize>(w: &mut Window<N>, y: f32, dx: f32) {
        let gap = w.count >= 1 && dx > GAP_FACTOR * w.span();
        let x = if w.count == 0 {
            w.y0 = y;
            0.0
        } else {
            w.newest().0 + dx
        };
        let mut removed_sq = 0.0_f32;
        let head = usize::from(w.head);
        if w.len() == N {
            let (uo, yo) = (w.xs[head], w.ys[head]);
            let vo = yo - w.y0;
            removed_sq = uo * uo;
            w.sums.su -= uo;
            w.sums.sv -= vo;
            w.sums.suu -= uo * uo;
            w.sums.suv -= uo * vo;
        } else {
            w.count += 1;
        }
        let (u, v) = (x, y - w.y0);
        w.sums.su += u;
        w.sums.sv += v;
        w.sums.suu += u * u;
        w.sums.suv += u * v;
        w.xs[head] = x;
        w.ys[head] = y;
        w.head = ((head + 1) % N) as u16;
        w.since_resum += 1;
        let (den, _) = w.sums.centred(w.count);
        let magnitude = w.sums.suu.max(removed_sq);
        let cancels = w.count >= 2 && (den.is_nan() || magnitude > REBASE_RATIO * den);
        if usize::from(w.since_resum) >= N || gap || cancels {
            let (x0, y0) = w.newest();
            let mut s = Sums::ZERO;
            let count = w.len();
            for (x, &y) in w.xs.iter_mut().zip(&w.ys).take(count) {
                *x -= x0;
                let (u, v) = (*x, y - y0);
                s.su += u;
                s.sv += v;
                s.suu += u * u;
                s.suv += u * v;
            }
            w.y0 = y0;
            w.sums = s;
            w.since_resum = 0;
        }
    }

    fn reference_finite<const N: usize>(w: &Window<N>) -> bool {
        let s = w.sums;
        [s.su, s.sv, s.suu, s.suv, w.newest().0]
            .iter()
            .all(|v| v.is_finite())
    }

    fn reference_update<const N: usize>(
        d: &mut RegressionDerivative<N>,
        y: f32,
    ) -> Result<Option<f32>, EstimatorError> {
        check_sample(y)?;
        let mut next = *d;
        reference_push(&mut next.window, y, 1.0);
        let v = next.derivative();
        if !(reference_finite(&next.window) && v.is_none_or(f32::is_finite)) {
            return Err(EstimatorError::NonFiniteResult);
        }
        *d = next;
        Ok(v)
    }

    fn reference_update_timed<const N: usize>(
        d: &mut TimedRegressionDerivative<N>,
        y: f32,
        dt: f32,
    ) -> Result<Option<f32>, EstimatorError> {
        check_sample(y)?;
        check_dt(dt)?;
        let mut next = *d;
        reference_push(&mut next.window, y, dt);
        let v = next.derivative();
        if !(reference_finite(&next.window) && v.is_none_or(f32::is_finite)) {
            return Err(EstimatorError::NonFiniteResult);
        }
        *d = next;
        Ok(v)
    }

    /// Samples: ordinary, offset (cancellation), extreme but accepted, refused.
    fn sample() -> impl Strategy<Value = f32> {
        prop_oneof![
            4 => -10.0_f32..10.0,
            2 => 100.0_f32..100.001,
            1 => -1.0e6_f32..1.0e6,
            1 => Just(REGRESSION_MAX_ABS_SAMPLE),
            1 => Just(2.0e6_f32),
            1 => Just(f32::NAN),
        ]
    }

    /// Steps: jittered, gaps, steps too small to separate the times, overflowing, invalid.
    fn step() -> impl Strategy<Value = f32> {
        prop_oneof![
            4 => 0.03_f32..0.05,
            1 => 1.0e-6_f32..1.0e3,
            1 => Just(1.0e-30_f32),
            1 => Just(1.0e30_f32),
            1 => Just(f32::MAX),
            1 => Just(0.0_f32),
        ]
    }

    /// Sample periods: ordinary, and small enough for the derivative to overflow.
    fn period() -> impl Strategy<Value = f32> {
        prop_oneof![Just(0.04_f32), Just(1.0e-38_f32), 1.0e-6_f32..1.0]
    }

    /// Runs both estimators of window `N` over `ops`, each beside its reference: the same
    /// results and windows bit for bit; a refused sample changes no bit.
    fn same_as_reference<const N: usize>(
        period: f32,
        ops: &[(f32, f32)],
    ) -> Result<(), TestCaseError> {
        let mut u = RegressionDerivative::<N>::new(period).unwrap();
        let mut ur = u;
        let mut t = TimedRegressionDerivative::<N>::new();
        let mut tr = t;
        for &(y, dt) in ops {
            let before = bits(&u.window);
            let r = u.update(y);
            if r.is_err() {
                prop_assert_eq!(bits(&u.window), before, "refused {} changed the window", y);
            }
            prop_assert_eq!(result_bits(r), result_bits(reference_update(&mut ur, y)));
            prop_assert_eq!(bits(&u.window), bits(&ur.window));

            let before = bits(&t.window);
            let r = t.update(y, dt);
            if r.is_err() {
                prop_assert_eq!(
                    bits(&t.window),
                    before,
                    "refused ({}, {}) changed the window",
                    y,
                    dt
                );
            }
            prop_assert_eq!(
                result_bits(r),
                result_bits(reference_update_timed(&mut tr, y, dt))
            );
            prop_assert_eq!(bits(&t.window), bits(&tr.window));
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(cfg())]

        #[test]
        fn updates_match_the_copying_reference_bit_for_bit(
            period in period(),
            ops in prop::collection::vec((sample(), step()), 1..120),
        ) {
            same_as_reference::<2>(period, &ops)?;
            same_as_reference::<3>(period, &ops)?;
            same_as_reference::<5>(period, &ops)?;
            same_as_reference::<16>(period, &ops)?;
        }
    }

    /// The errors found after the sample is worked in (a time or a derivative that overflows)
    /// leave every bit as it was, at each phase of the re-summation cycle, filling or full.
    #[test]
    fn a_non_finite_result_changes_no_bit() {
        let mut refused = [0_usize; 2];
        // Each length of run puts the overflowing sample at another phase.
        for len in 0..8_usize {
            let mut t = TimedRegressionDerivative::<3>::new();
            let mut u = RegressionDerivative::<3>::new(1.0e-38).unwrap();
            for k in 0..len {
                t.update(k as f32, 0.04).unwrap();
                // Level samples: the derivative stays 0 at the smallest period.
                u.update(1.0).unwrap();
            }
            let before = bits(&t.window);
            // The new sample's time overflows (after the first sample, which has none).
            let r = t.update(0.5, f32::MAX);
            if len >= 1 {
                assert_eq!(r, Err(EstimatorError::NonFiniteResult), "len {len}");
                assert_eq!(bits(&t.window), before, "len {len}");
                refused[0] += 1;
            }
            let before = bits(&u.window);
            // A step of 10 over 1e-38 s overflows the derivative.
            let r = u.update(11.0);
            if len >= 1 {
                assert_eq!(r, Err(EstimatorError::NonFiniteResult), "len {len}");
                assert_eq!(bits(&u.window), before, "len {len}");
                refused[1] += 1;
            }
        }
        assert_eq!(refused, [7, 7]);
    }
}
