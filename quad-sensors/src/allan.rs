//! Overlapping Allan deviation in O(N) per averaging time, from cumulative sums.

use core::fmt;
use num_traits::Float;

/// Largest number of points an [`AllanDeviation`] holds (fixed capacity, no heap).
pub const MAX_ALLAN_POINTS: usize = 128;

/// Which averaging times (as averaging factors m, tau = m / rate) to evaluate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TauGrid<'a> {
    /// m = 1, 2, 4, 8, ... up to half the record.
    Octave,
    /// `points_per_decade` (1 to 20) log-spaced factors per decade, m = round(10^(k / n)),
    /// duplicates removed, up to half the record.
    Decade {
        /// Points per decade, 1..=20.
        points_per_decade: u32,
    },
    /// The given averaging factors: each >= 1, strictly increasing, at most half the record.
    Custom(&'a [usize]),
}

/// One point of an Allan deviation curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AllanPoint {
    /// Averaging time tau = m / rate (s).
    pub tau_s: f64,
    /// Averaging factor m (samples per cluster).
    pub averaging_factor: usize,
    /// Overlapping Allan deviation sigma(tau), in the unit of the samples.
    pub deviation: f64,
    /// Number of overlapping clusters (second differences) behind the point: N - 2m + 1.
    pub clusters: usize,
}

impl AllanPoint {
    /// The Allan variance sigma^2(tau).
    pub fn variance(&self) -> f64 {
        self.deviation * self.deviation
    }
}

/// Why the Allan deviation could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum AllanError {
    /// Fewer than 2 samples (no averaging time fits in the record).
    TooFewSamples {
        /// Samples given.
        len: usize,
    },
    /// A sample is NaN or infinite.
    NonFiniteSample {
        /// Its index.
        index: usize,
    },
    /// The sample rate is not finite and positive.
    InvalidRate,
    /// The scratch buffer is shorter than N + 1.
    ScratchTooSmall {
        /// Length needed.
        needed: usize,
    },
    /// A grid factor exceeds half the record (no complete pair of clusters).
    TauBeyondHalfRecord {
        /// The offending factor.
        averaging_factor: usize,
        /// The largest allowed factor, N / 2.
        max: usize,
    },
    /// A custom grid is empty, has a zero factor or is not strictly increasing, or
    /// `points_per_decade` is outside 1..=20.
    InvalidGrid,
    /// The grid has more than [`MAX_ALLAN_POINTS`] points.
    TooManyPoints,
    /// The fit behind a noise identification failed (too few usable points).
    TooFewPoints,
    /// The samples are finite but so large that their sum overflows.
    Overflow,
}

impl fmt::Display for AllanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewSamples { len } => {
                write!(f, "Allan deviation needs at least 2 samples, got {len}")
            }
            Self::NonFiniteSample { index } => write!(f, "sample {index} is not finite"),
            Self::InvalidRate => f.write_str("sample rate must be finite and positive"),
            Self::ScratchTooSmall { needed } => {
                write!(f, "scratch buffer must hold at least {needed} values")
            }
            Self::TauBeyondHalfRecord {
                averaging_factor,
                max,
            } => {
                write!(
                    f,
                    "averaging factor {averaging_factor} is beyond half the record (max {max})"
                )
            }
            Self::InvalidGrid => {
                f.write_str("tau grid must be non-empty, >= 1 and strictly increasing")
            }
            Self::TooManyPoints => write!(f, "tau grid has more than {MAX_ALLAN_POINTS} points"),
            Self::TooFewPoints => f.write_str("too few Allan points for the noise fit"),
            Self::Overflow => f.write_str("samples too large: their sum overflows"),
        }
    }
}

impl core::error::Error for AllanError {}

/// An overlapping Allan deviation curve (fixed capacity, no heap).
///
/// With samples y_0..y_{N-1} at rate f (Hz), dt = 1/f, the phase is the cumulative sum
/// `x_k = dt * sum_{i<k} (y_i - mean(y))`, k = 0..N (kept in the caller's scratch buffer of
/// at least N + 1 values), and for each averaging factor m
/// (tau = m dt)
///
/// `sigma^2(tau) = 1 / (2 tau^2 (N - 2m + 1)) * sum_{j=0}^{N-2m} (x_{j+2m} - 2 x_{j+m} + x_j)^2`
///
/// (IEEE Std 952, overlapping estimator; the mean is removed first, which leaves sigma
/// unchanged and keeps the cumulative sums small). One pass of N - 2m + 1 terms per tau; the
/// inner loop runs over 8 independent accumulators so the compiler vectorises it.
///
/// # Example
/// ```
/// use quad_sensors::{AllanDeviation, TauGrid};
/// // Alternating +1/-1: every m = 1 cluster pair differs by 2, so sigma(dt) = sqrt(4/2).
/// let y: Vec<f64> = (0..100).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
/// let mut scratch = vec![0.0; y.len() + 1];
/// let adev = AllanDeviation::compute(&y, 10.0, TauGrid::Octave, &mut scratch).unwrap();
/// let p = adev.points()[0];
/// approx::assert_relative_eq!(p.tau_s, 0.1);
/// approx::assert_relative_eq!(p.deviation, 2f64.sqrt(), max_relative = 1e-12);
/// assert_eq!(p.clusters, 99);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AllanDeviation {
    points: [AllanPoint; MAX_ALLAN_POINTS],
    len: usize,
    sample_rate_hz: f64,
    samples: usize,
}

const EMPTY: AllanPoint = AllanPoint {
    tau_s: 0.0,
    averaging_factor: 0,
    deviation: 0.0,
    clusters: 0,
};

impl AllanDeviation {
    /// Computes the curve of `samples` (any unit, e.g. rad/s) taken at `sample_rate_hz` on
    /// `grid`, using `scratch` (length >= N + 1) for the cumulative sums.
    ///
    /// # Errors
    /// [`AllanError::InvalidRate`], [`AllanError::TooFewSamples`] (N < 2),
    /// [`AllanError::ScratchTooSmall`], the grid errors ([`AllanError::InvalidGrid`],
    /// [`AllanError::TauBeyondHalfRecord`], [`AllanError::TooManyPoints`]),
    /// [`AllanError::NonFiniteSample`], and [`AllanError::Overflow`] when finite samples are
    /// so large that a sum overflows. No point is ever NaN or infinite.
    pub fn compute(
        samples: &[f64],
        sample_rate_hz: f64,
        grid: TauGrid<'_>,
        scratch: &mut [f64],
    ) -> Result<Self, AllanError> {
        let n = samples.len();
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(AllanError::InvalidRate);
        }
        if n < 2 {
            return Err(AllanError::TooFewSamples { len: n });
        }
        if scratch.len() < n + 1 {
            return Err(AllanError::ScratchTooSmall { needed: n + 1 });
        }
        let mut out = Self {
            points: [EMPTY; MAX_ALLAN_POINTS],
            len: 0,
            sample_rate_hz,
            samples: n,
        };
        let max_m = n / 2;
        // Grid first (validated completely before any work).
        let mut factors = [0usize; MAX_ALLAN_POINTS];
        let count = fill_grid(grid, max_m, &mut factors)?;

        // Phase in sample units (dt factored out): x_k = sum_{i<k} (y_i - mean).
        // A NaN or infinity makes the sum non-finite; only then look for it (saves a pass).
        let total = lane_sum(samples);
        if !total.is_finite() {
            let index = samples.iter().position(|y| !y.is_finite());
            return Err(
                index.map_or(AllanError::Overflow, |index| AllanError::NonFiniteSample {
                    index,
                }),
            );
        }
        let mean = total / n as f64;
        let x = &mut scratch[..=n];
        prefix_sum_centred(samples, mean, x);
        let mut sums = [0.0f64; MAX_ALLAN_POINTS];
        sum_sq_second_differences(x, &factors[..count], &mut sums[..count]);
        let dt = 1.0 / sample_rate_hz;
        for (&m, &s) in factors[..count].iter().zip(&sums[..count]) {
            let clusters = n - 2 * m + 1;
            let avar = s / (2.0 * (m as f64) * (m as f64) * clusters as f64);
            // Finite samples whose phase or second differences overflow (e.g. +-1e308
            // alternating: the mean is finite, 2 x_k is not): report, never return inf/NaN.
            if !avar.is_finite() {
                return Err(AllanError::Overflow);
            }
            out.points[out.len] = AllanPoint {
                tau_s: m as f64 * dt,
                averaging_factor: m,
                deviation: Float::sqrt(avar),
                clusters,
            };
            out.len += 1;
        }
        Ok(out)
    }

    /// As [`compute`](Self::compute), allocating the scratch buffer.
    #[cfg(feature = "alloc")]
    pub fn compute_alloc(
        samples: &[f64],
        sample_rate_hz: f64,
        grid: TauGrid<'_>,
    ) -> Result<Self, AllanError> {
        let mut scratch = alloc::vec![0.0; samples.len() + 1];
        Self::compute(samples, sample_rate_hz, grid, &mut scratch)
    }

    /// The points, in increasing tau.
    pub fn points(&self) -> &[AllanPoint] {
        &self.points[..self.len]
    }

    /// The sample rate the curve was computed for (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The number of samples behind the curve.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The point of smallest deviation (the thesis' "lowest point", its BS at tau; for a
    /// true bias instability B this floor is 0.664 B, see [`crate::FLICKER_FLOOR_FACTOR`]).
    ///
    /// # Example
    /// ```
    /// use quad_sensors::{AllanDeviation, TauGrid};
    /// // A ramp y = k: the Allan deviation grows as tau / sqrt(2) (per unit slope), so the
    /// // smallest point is the first, m = 1.
    /// let y: Vec<f64> = (0..64).map(f64::from).collect();
    /// let a = AllanDeviation::compute_alloc(&y, 1.0, TauGrid::Octave).unwrap();
    /// assert_eq!(a.minimum().averaging_factor, 1);
    /// approx::assert_relative_eq!(a.minimum().deviation, 0.5f64.sqrt(), max_relative = 1e-12);
    /// ```
    pub fn minimum(&self) -> AllanPoint {
        let mut best = self.points[0];
        for p in self.points() {
            if p.deviation < best.deviation {
                best = *p;
            }
        }
        best
    }
}

/// Writes the grid's factors into `out`, returns how many.
fn fill_grid(
    grid: TauGrid<'_>,
    max_m: usize,
    out: &mut [usize; MAX_ALLAN_POINTS],
) -> Result<usize, AllanError> {
    let mut count = 0;
    let mut push = |m: usize, count: &mut usize| -> Result<(), AllanError> {
        if *count == MAX_ALLAN_POINTS {
            return Err(AllanError::TooManyPoints);
        }
        out[*count] = m;
        *count += 1;
        Ok(())
    };
    match grid {
        TauGrid::Octave => {
            let mut m = 1usize;
            while m <= max_m {
                push(m, &mut count)?;
                m *= 2;
            }
        }
        TauGrid::Decade { points_per_decade } => {
            if !(1..=20).contains(&points_per_decade) {
                return Err(AllanError::InvalidGrid);
            }
            let mut last = 0usize;
            let mut k = 0i32;
            loop {
                let m = Float::round(Float::powf(
                    10.0f64,
                    f64::from(k) / f64::from(points_per_decade),
                )) as usize;
                if m > max_m {
                    break;
                }
                if m > last {
                    push(m, &mut count)?;
                    last = m;
                }
                k += 1;
            }
        }
        TauGrid::Custom(factors) => {
            if factors.is_empty() {
                return Err(AllanError::InvalidGrid);
            }
            if factors.len() > MAX_ALLAN_POINTS {
                return Err(AllanError::TooManyPoints);
            }
            let mut last = 0usize;
            for &m in factors {
                if m <= last {
                    return Err(AllanError::InvalidGrid);
                }
                if m > max_m {
                    return Err(AllanError::TauBeyondHalfRecord {
                        averaging_factor: m,
                        max: max_m,
                    });
                }
                push(m, &mut count)?;
                last = m;
            }
        }
    }
    Ok(count)
}

const LANES: usize = 8;

/// Sum over 8 independent lanes (vectorisable; fixed order, so deterministic).
fn lane_sum(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let chunks = v.chunks_exact(LANES);
    let tail: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for l in 0..LANES {
            acc[l] += c[l];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// `x[0] = 0`, `x[k] = sum_{i<k} (y[i] - mean)`, computed as four interleaved running sums over
/// four quarters of the record (four independent dependency chains), then stitched.
fn prefix_sum_centred(y: &[f64], mean: f64, x: &mut [f64]) {
    const CHAINS: usize = 4;
    let n = y.len();
    let q = n / CHAINS;
    x[0] = 0.0;
    let mut acc = [0.0f64; CHAINS];
    for i in 0..q {
        for (c, a) in acc.iter_mut().enumerate() {
            *a += y[c * q + i] - mean;
            x[c * q + i + 1] = *a;
        }
    }
    // The last chain also takes the remainder.
    let mut a = acc[CHAINS - 1];
    for i in CHAINS * q..n {
        a += y[i] - mean;
        x[i + 1] = a;
    }
    // Stitch: quarter c starts from the total of the quarters before it.
    for c in 1..CHAINS {
        let offset = x[c * q];
        let end = if c == CHAINS - 1 { n } else { (c + 1) * q };
        for v in &mut x[c * q + 1..=end] {
            *v += offset;
        }
    }
}

/// Block length (samples) of the sweep: the `a` block stays in L1 while every factor uses it.
const BLOCK: usize = 1024;

/// For every factor m: `sums[i] = sum_{j=0}^{len-1-2m} (x[j+2m] - 2 x[j+m] + x[j])^2`.
///
/// One sweep over x in blocks; each block serves every m, so the windows `x[j + m]`,
/// `x[j + 2m]` of nearby factors are still in cache when the next factor needs them (an
/// octave grid's `x[j + 2m]` is the next factor's `x[j + m]`). Per block and factor, the
/// inner loop runs over 8 independent accumulators so the compiler vectorises it.
fn sum_sq_second_differences(x: &[f64], factors: &[usize], sums: &mut [f64]) {
    let mut acc = [[0.0f64; LANES]; MAX_ALLAN_POINTS];
    let mut tail = [0.0f64; MAX_ALLAN_POINTS];
    let len = x.len();
    let mut start = 0;
    while start < len {
        let mut any = false;
        for (i, &m) in factors.iter().enumerate() {
            let terms = len - 2 * m;
            if start >= terms {
                continue;
            }
            any = true;
            let end = (start + BLOCK).min(terms);
            let a = &x[start..end];
            let b = &x[start + m..end + m];
            let c = &x[start + 2 * m..end + 2 * m];
            let (a8, b8, c8) = (
                a.chunks_exact(LANES),
                b.chunks_exact(LANES),
                c.chunks_exact(LANES),
            );
            let (ar, br, cr) = (a8.remainder(), b8.remainder(), c8.remainder());
            let lanes = &mut acc[i];
            for ((ca, cb), cc) in a8.zip(b8).zip(c8) {
                for l in 0..LANES {
                    let d = (cc[l] + ca[l]) - 2.0 * cb[l];
                    lanes[l] += d * d;
                }
            }
            for ((xa, xb), xc) in ar.iter().zip(br).zip(cr) {
                let d = (xc + xa) - 2.0 * xb;
                tail[i] += d * d;
            }
        }
        if !any {
            break;
        }
        start += BLOCK;
    }
    for (i, s) in sums.iter_mut().enumerate() {
        *s = acc[i].iter().sum::<f64>() + tail[i];
    }
}
