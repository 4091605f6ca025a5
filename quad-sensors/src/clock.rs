//! When a reading is due.

use crate::error::SensorError;
use num_traits::Float;

/// What `sample` returns: nothing yet, no valid measurement, or a measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reading<T> {
    /// No reading is due at this time (the sensor's next sample time has not come).
    NotDue,
    /// A reading was due, but the true value lies outside the sensor's valid range (no echo
    /// beyond the altimeter's range, no Kinect fix outside the identified area).
    OutOfRange,
    /// A reading.
    Value(T),
}

impl<T> Reading<T> {
    /// The measurement, if any.
    pub fn value(self) -> Option<T> {
        match self {
            Self::Value(v) => Some(v),
            _ => None,
        }
    }

    /// True when a sample was due (a value or an out-of-range report).
    pub fn was_due(&self) -> bool {
        !matches!(self, Self::NotDue)
    }
}

/// A sample clock: readings are due at `t0 + k / rate_hz`, k = 0, 1, 2, ..., where `t0` is the
/// first time the sensor is sampled.
///
/// Times are f64 seconds so that an hour-long simulation keeps sub-microsecond resolution. A
/// due time counts as reached when the asked time is within 1e-6 of a period of it, so a
/// simulator stepping at exactly the sensor rate gets every sample despite rounding. When the
/// caller skips over several due times, one reading is returned and the clock moves to the next
/// due time after `t` (no burst of stale readings).
///
/// # Example
/// ```
/// use quad_sensors::SampleClock;
/// let mut clock = SampleClock::new(25.0).unwrap();
/// let due: Vec<bool> = (0..8).map(|k| clock.tick(k as f64 * 0.01).unwrap()).collect();
/// // 100 Hz asks, 25 Hz sensor: every fourth ask.
/// assert_eq!(due, [true, false, false, false, true, false, false, false]);
/// approx::assert_abs_diff_eq!(clock.period_s(), 0.04, epsilon = 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleClock {
    period_s: f64,
    t0_s: f64,
    next_index: u64,
    last_s: Option<f64>,
}

impl SampleClock {
    /// A clock for `rate_hz` samples per second (finite, positive).
    pub fn new(rate_hz: f32) -> Result<Self, SensorError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(SensorError::InvalidRate);
        }
        Ok(Self {
            period_s: 1.0 / f64::from(rate_hz),
            t0_s: 0.0,
            next_index: 0,
            last_s: None,
        })
    }

    /// The sample period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Index k of the due time `t0 + k / rate` taken by the last successful [`tick`]
    /// (0 for the first sample): consecutive readings whose indices differ by more than one
    /// had due times skipped between them.
    ///
    /// [`tick`]: SampleClock::tick
    pub(crate) fn last_index(&self) -> u64 {
        self.next_index.saturating_sub(1)
    }

    /// Whether a sample is due at `t_s` (s); advances the clock when it is. Errors (clock
    /// unchanged) when `t_s` is not finite or earlier than the previous call.
    pub fn tick(&mut self, t_s: f64) -> Result<bool, SensorError> {
        if !t_s.is_finite() {
            return Err(SensorError::NonFiniteInput);
        }
        let Some(last) = self.last_s else {
            self.t0_s = t_s;
            self.last_s = Some(t_s);
            self.next_index = 1;
            return Ok(true);
        };
        if t_s < last {
            return Err(SensorError::TimeWentBackwards);
        }
        self.last_s = Some(t_s);
        let due = self.t0_s + self.next_index as f64 * self.period_s;
        if t_s + 1e-6 * self.period_s < due {
            return Ok(false);
        }
        // Next due index strictly after t_s (skipped samples are dropped, not replayed).
        let k = Float::floor((t_s - self.t0_s) / self.period_s + 1e-6);
        // Saturating: a finite but astronomically late t (k beyond u64) must not overflow.
        self.next_index = (k as u64)
            .saturating_add(1)
            .max(self.next_index.saturating_add(1));
        Ok(true)
    }
}
