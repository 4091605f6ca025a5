//! The flight-log type: what a replay shows, one sample per time step.

use core::fmt;

/// One sample of a flight, in the earth frame (z up, x forward at yaw 0) and SI units.
///
/// Required: time, position and attitude. Optional: the reference position the controller was
/// tracking, a camera (Kinect) position fix that arrived at this sample, and the four motor
/// commands. An optional value that is `None` is simply not drawn.
///
/// Attitude is the ZYX Euler triple `[roll phi, pitch theta, yaw psi]` of thesis equation 2.6:
/// the body-to-earth rotation is `R = Rz(psi) Ry(theta) Rx(phi)`. Positive pitch is nose down
/// (it accelerates the drone toward +x); positive roll lowers the right side (body -y); positive
/// yaw turns the nose to the left (counter-clockwise seen from above).
///
/// # Example
/// ```
/// use quad_sim::replay::FlightSample;
/// let s = FlightSample::new(0.5, [1.0, 0.0, 1.2], [0.0, 0.05, 0.0]);
/// assert_eq!(s.time_s, 0.5);
/// assert!(s.reference_m.is_none() && s.camera_fix_m.is_none() && s.motor_commands.is_none());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightSample {
    /// Time since the start of the flight, s. Strictly increasing along a log.
    pub time_s: f64,
    /// Position of the centre of mass `[x, y, z]` in the earth frame, m (z is height, up).
    pub position_m: [f64; 3],
    /// ZYX Euler angles `[roll, pitch, yaw]`, rad (any finite value; yaw need not be wrapped).
    pub attitude_rad: [f64; 3],
    /// Reference (commanded) position `[x, y, z]` in the earth frame, m, if the log has one.
    pub reference_m: Option<[f64; 3]>,
    /// A camera position fix `[x, y, z]` (earth frame, m) that arrived at this sample, if any.
    pub camera_fix_m: Option<[f64; 3]>,
    /// Motor commands as fractions of full command, `0.0..=1.0`, in motor order 0..3 =
    /// front-left, front-right, rear-right, rear-left, if the log has them.
    pub motor_commands: Option<[f64; 4]>,
}

impl FlightSample {
    /// A sample with time, position (m) and ZYX attitude (rad) only; the optional parts are `None`.
    ///
    /// # Example
    /// ```
    /// use quad_sim::replay::FlightSample;
    /// let mut s = FlightSample::new(0.0, [0.0; 3], [0.0; 3]);
    /// s.motor_commands = Some([0.5; 4]);
    /// assert_eq!(s.motor_commands, Some([0.5; 4]));
    /// ```
    pub fn new(time_s: f64, position_m: [f64; 3], attitude_rad: [f64; 3]) -> Self {
        Self {
            time_s,
            position_m,
            attitude_rad,
            reference_m: None,
            camera_fix_m: None,
            motor_commands: None,
        }
    }
}

/// A named flight: samples in strictly increasing time.
///
/// The fields are public so that a simulator can fill them directly; [`FlightLog::validate`]
/// (called by every reader and writer in this module) checks the rules: at least one sample,
/// every number finite, time strictly increasing, motor commands within `0.0..=1.0`.
///
/// # Example
/// ```
/// use quad_sim::replay::{FlightLog, FlightSample};
/// let mut log = FlightLog::new("hover");
/// log.push(FlightSample::new(0.0, [0.0, 0.0, 1.0], [0.0; 3])).unwrap();
/// log.push(FlightSample::new(0.1, [0.0, 0.0, 1.0], [0.0; 3])).unwrap();
/// // Time must increase: this sample is refused and the log is unchanged.
/// assert!(log.push(FlightSample::new(0.1, [0.0; 3], [0.0; 3])).is_err());
/// assert_eq!(log.samples.len(), 2);
/// assert_eq!(log.duration_s(), 0.1);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlightLog {
    /// A short label shown in the replay legend (e.g. "simulation", "experiment").
    pub name: String,
    /// The samples, time strictly increasing.
    pub samples: Vec<FlightSample>,
}

/// Why a [`FlightLog`] is not valid. `sample` is the 0-based index into `samples`, `field` is the
/// CSV column name of the offending value (see [`crate::replay::read_csv`]).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LogError {
    /// The log has no samples.
    Empty,
    /// A value is NaN or infinite.
    NonFinite {
        /// Index of the sample.
        sample: usize,
        /// CSV column name of the value.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// Time does not increase strictly from the previous sample.
    NonMonotonicTime {
        /// Index of the sample.
        sample: usize,
        /// Time of the previous sample, s.
        previous_s: f64,
        /// Time of this sample, s.
        time_s: f64,
    },
    /// A motor command is outside `0.0..=1.0`.
    MotorCommandOutOfRange {
        /// Index of the sample.
        sample: usize,
        /// CSV column name of the value (`motor0` .. `motor3`).
        field: &'static str,
        /// The value.
        value: f64,
    },
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "the flight log has no samples"),
            Self::NonFinite {
                sample,
                field,
                value,
            } => write!(f, "sample {sample}, `{field}`: value {value} is not finite"),
            Self::NonMonotonicTime {
                sample,
                previous_s,
                time_s,
            } => write!(
                f,
                "sample {sample}, `time_s`: time {time_s} s does not come after the previous \
                 sample's {previous_s} s (time must increase strictly)"
            ),
            Self::MotorCommandOutOfRange {
                sample,
                field,
                value,
            } => write!(
                f,
                "sample {sample}, `{field}`: motor command {value} is outside 0..=1"
            ),
        }
    }
}

impl core::error::Error for LogError {}

/// CSV column names, in the order the writer puts them. The first seven are required.
pub(crate) const TIME: &str = "time_s";
pub(crate) const POSITION: [&str; 3] = ["x_m", "y_m", "z_m"];
pub(crate) const ATTITUDE: [&str; 3] = ["roll_rad", "pitch_rad", "yaw_rad"];
pub(crate) const REFERENCE: [&str; 3] = ["ref_x_m", "ref_y_m", "ref_z_m"];
pub(crate) const CAMERA: [&str; 3] = ["cam_x_m", "cam_y_m", "cam_z_m"];
pub(crate) const MOTORS: [&str; 4] = ["motor0", "motor1", "motor2", "motor3"];

/// Checks one sample against its predecessor (if any); `index` is its position in the log.
pub(crate) fn check_sample(
    index: usize,
    sample: &FlightSample,
    previous: Option<&FlightSample>,
) -> Result<(), LogError> {
    let finite = |field: &'static str, value: f64| {
        if value.is_finite() {
            Ok(())
        } else {
            Err(LogError::NonFinite {
                sample: index,
                field,
                value,
            })
        }
    };
    finite(TIME, sample.time_s)?;
    for (name, v) in POSITION.iter().zip(sample.position_m) {
        finite(name, v)?;
    }
    for (name, v) in ATTITUDE.iter().zip(sample.attitude_rad) {
        finite(name, v)?;
    }
    if let Some(r) = sample.reference_m {
        for (name, v) in REFERENCE.iter().zip(r) {
            finite(name, v)?;
        }
    }
    if let Some(c) = sample.camera_fix_m {
        for (name, v) in CAMERA.iter().zip(c) {
            finite(name, v)?;
        }
    }
    if let Some(m) = sample.motor_commands {
        for (name, v) in MOTORS.iter().zip(m) {
            finite(name, v)?;
            if !(0.0..=1.0).contains(&v) {
                return Err(LogError::MotorCommandOutOfRange {
                    sample: index,
                    field: name,
                    value: v,
                });
            }
        }
    }
    if let Some(p) = previous
        && sample.time_s <= p.time_s
    {
        return Err(LogError::NonMonotonicTime {
            sample: index,
            previous_s: p.time_s,
            time_s: sample.time_s,
        });
    }
    Ok(())
}

impl FlightLog {
    /// An empty log with a legend label.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            samples: Vec::new(),
        }
    }

    /// Appends a sample after checking it (finite values, time after the last sample, motor
    /// commands in `0.0..=1.0`). On error the log is unchanged.
    pub fn push(&mut self, sample: FlightSample) -> Result<(), LogError> {
        check_sample(self.samples.len(), &sample, self.samples.last())?;
        self.samples.push(sample);
        Ok(())
    }

    /// Checks every sample (see [`FlightLog`] for the rules); the first problem found is returned.
    pub fn validate(&self) -> Result<(), LogError> {
        if self.samples.is_empty() {
            return Err(LogError::Empty);
        }
        let mut previous = None;
        for (i, s) in self.samples.iter().enumerate() {
            check_sample(i, s, previous)?;
            previous = Some(s);
        }
        Ok(())
    }

    /// Time of the first sample, s (0 for an empty log).
    pub fn start_s(&self) -> f64 {
        self.samples.first().map_or(0.0, |s| s.time_s)
    }

    /// Time of the last sample, s (0 for an empty log).
    pub fn end_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.time_s)
    }

    /// Last minus first sample time, s (0 for fewer than two samples).
    pub fn duration_s(&self) -> f64 {
        self.end_s() - self.start_s()
    }

    /// The state at time `t_s`, linearly interpolated between the two samples around it and held
    /// at the first/last sample outside the log's time span. Yaw, roll and pitch are interpolated
    /// along the shorter way round (so a yaw going from 3.1 to -3.1 rad does not spin through 0).
    /// A reference or motor command present at only one of the two samples is taken from the
    /// earlier one (so it is `None` from a sample without it up to the next sample).
    /// The camera fix of the result is always `None` (fixes are drawn as points, never
    /// interpolated). Returns `None` for an empty log.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_sim::replay::{FlightLog, FlightSample};
    /// let log = FlightLog {
    ///     name: "line".into(),
    ///     samples: vec![
    ///         FlightSample::new(0.0, [0.0, 0.0, 1.0], [0.0, 0.0, 3.0]),
    ///         FlightSample::new(2.0, [2.0, 0.0, 1.0], [0.0, 0.0, -3.0]),
    ///     ],
    /// };
    /// let s = log.state_at(0.5).unwrap();
    /// assert_relative_eq!(s.position_m[0], 0.5, epsilon = 1e-12);
    /// // Yaw goes the short way, through pi: 3.0 + 0.25 * (2 pi - 6).
    /// let expected = 3.0 + 0.25 * (2.0 * core::f64::consts::PI - 6.0);
    /// assert_relative_eq!(s.attitude_rad[2], expected, epsilon = 1e-12);
    /// ```
    pub fn state_at(&self, t_s: f64) -> Option<FlightSample> {
        let samples = &self.samples;
        let first = samples.first()?;
        let last = samples.last()?;
        if t_s.is_nan() || t_s <= first.time_s {
            return Some(FlightSample {
                camera_fix_m: None,
                ..*first
            });
        }
        if t_s >= last.time_s {
            return Some(FlightSample {
                camera_fix_m: None,
                ..*last
            });
        }
        // First index with time > t_s; it is >= 1 because t_s > first.time_s.
        let hi = samples.partition_point(|s| s.time_s <= t_s);
        let (a, b) = (&samples[hi - 1], &samples[hi]);
        let span = b.time_s - a.time_s;
        let w = if span > 0.0 {
            (t_s - a.time_s) / span
        } else {
            0.0
        };
        let lerp = |x: f64, y: f64| x + (y - x) * w;
        let lerp3 = |x: [f64; 3], y: [f64; 3]| core::array::from_fn(|i| lerp(x[i], y[i]));
        let angle = |x: f64, y: f64| {
            let tau = core::f64::consts::TAU;
            let d = (y - x).rem_euclid(tau);
            let d = if d > core::f64::consts::PI {
                d - tau
            } else {
                d
            };
            x + d * w
        };
        Some(FlightSample {
            time_s: t_s,
            position_m: lerp3(a.position_m, b.position_m),
            attitude_rad: core::array::from_fn(|i| angle(a.attitude_rad[i], b.attitude_rad[i])),
            reference_m: match (a.reference_m, b.reference_m) {
                (Some(x), Some(y)) => Some(lerp3(x, y)),
                (x, _) => x,
            },
            camera_fix_m: None,
            motor_commands: match (a.motor_commands, b.motor_commands) {
                (Some(x), Some(y)) => Some(core::array::from_fn(|i| lerp(x[i], y[i]))),
                (x, _) => x,
            },
        })
    }
}
