//! The AR.Drone driver's own flight log (`YYYYMMDDHHMMSS_navlog.csv`, written by its ground
//! station from one UDP line per control step), read as it is and converted to SI at this edge.
//!
//! Header and units (`/work/shared/reference/ardrone-driver-interface.md`, "Its flight log"):
//!
//! | column | unit in the file | in [`NavlogSample`] |
//! |---|---|---|
//! | `tsrec` | s since recording started | `record_time_s`, s |
//! | `seq` | step counter | `seq` |
//! | `ts` | navboard time, s | `time_s`, s (strictly increasing) |
//! | `ax,ay,az` | G (x front, y left, z top; level reads `az = +1`) | `accel_m_s2`, m/s^2 (1 G = 9.81 m/s^2) |
//! | `gx,gy,gz` | deg/s (roll right +, pitch nose-down +, yaw left +) | `gyro_rad_s`, rad/s |
//! | `hv` | cm/s (the driver's vertical speed) | `vertical_speed_m_s`, m/s |
//! | `height_setpoint`, `height_actual` | cm | `height_setpoint_m`, `height_m`, m |
//! | `throttle` | motor fraction 0..1 | `throttle` |
//! | `pitch_*`, `roll_*`, `yaw_*` `_setpoint`/`_actual` | degrees (actual = the driver's estimate) | `setpoint_rad`, `estimate_rad` `[roll, pitch, yaw]`, rad |
//! | `*_throttle_adj` | motor fraction (PID outputs) | `adjustment` `[roll, pitch, yaw]` |
//!
//! The four motor commands are not in the file: they follow from `throttle` and the three
//! adjustments through the driver's mixing (motors 0..3 = front-left, front-right, rear-right,
//! rear-left):
//!
//! ```text
//! m0 = T + roll - pitch + yaw      m1 = T - roll - pitch - yaw
//! m2 = T - roll + pitch + yaw      m3 = T + roll + pitch - yaw
//! ```
//! each clamped to `0..=1` as the motor board's 9-bit PWM (`pwm = m * 511`) clamps it.
//! [`mix`] and [`unmix`] are the map and its exact inverse.

use std::io::{self, BufRead, Write};
use std::path::Path;

use super::csv::{
    CsvError, Lines, check_time_increasing, finite_cells, group, open_named, read_header,
    row_fields, split_header,
};
use super::{FlightLog, FlightSample};

/// The driver's navlog header, in its order.
pub const NAVLOG_COLUMNS: [&str; 22] = [
    "tsrec",
    "seq",
    "ts",
    "ax",
    "ay",
    "az",
    "gx",
    "gy",
    "gz",
    "hv",
    "height_setpoint",
    "height_actual",
    "throttle",
    "pitch_setpoint",
    "pitch_actual",
    "pitch_throttle_adj",
    "roll_setpoint",
    "roll_actual",
    "roll_throttle_adj",
    "yaw_setpoint",
    "yaw_actual",
    "yaw_throttle_adj",
];

/// 1 G in m/s^2, the driver's value (`quad_dynamics::GRAVITY_M_S2`, 9.81 exactly in f64).
const G_M_S2: f64 = quad_dynamics::GRAVITY_M_S2;
/// Metres per centimetre.
const M_PER_CM: f64 = 0.01;

/// One line of a driver navlog, in SI units (see the module doc for the file's units).
///
/// Angles are `[roll, pitch, yaw]` in the family's convention, which is the driver's: roll
/// right side down +, pitch nose down +, yaw counter-clockwise seen from above +.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavlogSample {
    /// `tsrec`: time since the recording started, s.
    pub record_time_s: f64,
    /// `seq`: the driver's step counter.
    pub seq: f64,
    /// `ts`: navboard time, s (strictly increasing along a log).
    pub time_s: f64,
    /// `ax, ay, az` as specific force in the body frame, m/s^2 (level and still: `(0, 0, 9.81)`).
    pub accel_m_s2: [f64; 3],
    /// `gx, gy, gz`: body rates p, q, r, rad/s.
    pub gyro_rad_s: [f64; 3],
    /// `hv`: the driver's vertical speed estimate, m/s (up +).
    pub vertical_speed_m_s: f64,
    /// `height_setpoint`, m.
    pub height_setpoint_m: f64,
    /// `height_actual`: the driver's height (its sonar height), m.
    pub height_m: f64,
    /// `throttle`: the collective motor fraction, 0..1.
    pub throttle: f64,
    /// `roll_setpoint, pitch_setpoint, yaw_setpoint`, rad.
    pub setpoint_rad: [f64; 3],
    /// `roll_actual, pitch_actual, yaw_actual`: the driver's own attitude estimate, rad.
    pub estimate_rad: [f64; 3],
    /// `roll_throttle_adj, pitch_throttle_adj, yaw_throttle_adj`: the attitude PIDs' outputs,
    /// motor fractions.
    pub adjustment: [f64; 3],
}

impl NavlogSample {
    /// The four motor commands as fractions `0..=1` (motors 0..3 = front-left, front-right,
    /// rear-right, rear-left), through the driver's mixing ([`mix`]).
    ///
    /// # Example
    /// ```
    /// use quad_sim::replay::NavlogSample;
    /// let s = NavlogSample { throttle: 0.6, adjustment: [0.01, 0.0, 0.0], ..Default::default() };
    /// // Positive roll adjustment: more thrust on the left motors (0 and 3).
    /// assert_eq!(s.motor_commands(), [0.61, 0.59, 0.59, 0.61]);
    /// ```
    pub fn motor_commands(&self) -> [f64; 4] {
        mix(self.throttle, self.adjustment)
    }
}

/// The driver's mixing: throttle `T` and the `[roll, pitch, yaw]` adjustments to four motor
/// fractions, each clamped to `0..=1` (see the module doc for the equations).
///
/// # Example
/// ```
/// use quad_sim::replay::{mix, unmix};
/// let m = mix(0.62, [0.02, -0.01, 0.005]);
/// let (t, adj) = unmix(m);
/// approx::assert_abs_diff_eq!(t, 0.62, epsilon = 1e-15);
/// approx::assert_abs_diff_eq!(adj[1], -0.01, epsilon = 1e-15);
/// ```
pub fn mix(throttle: f64, [roll, pitch, yaw]: [f64; 3]) -> [f64; 4] {
    [
        throttle + roll - pitch + yaw,
        throttle - roll - pitch - yaw,
        throttle - roll + pitch + yaw,
        throttle + roll + pitch - yaw,
    ]
    .map(|m| m.clamp(0.0, 1.0))
}

/// The inverse of the (unclamped) mixing: four motor fractions to throttle and the
/// `[roll, pitch, yaw]` adjustments. The mixing matrix has orthogonal rows of norm 2, so its
/// inverse is its transpose over 4.
pub fn unmix([m0, m1, m2, m3]: [f64; 4]) -> (f64, [f64; 3]) {
    (
        (m0 + m1 + m2 + m3) / 4.0,
        [
            (m0 - m1 - m2 + m3) / 4.0,
            (-m0 - m1 + m2 + m3) / 4.0,
            (m0 - m1 + m2 - m3) / 4.0,
        ],
    )
}

/// A driver navlog: its samples in SI units, time strictly increasing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Navlog {
    /// A short label (the file name without extension when read from a file).
    pub name: String,
    /// The samples.
    pub samples: Vec<NavlogSample>,
}

impl Navlog {
    /// The log as a replay [`FlightLog`]: time `ts`, position `(0, 0, height_actual)` (the
    /// navlog carries no horizontal position, so the replay shows the drone in place), the
    /// driver's attitude estimate, the height set point as the reference and the mixed motor
    /// commands.
    pub fn to_flight_log(&self, name: &str) -> FlightLog {
        let mut log = FlightLog::new(name);
        log.samples = self
            .samples
            .iter()
            .map(|s| {
                let mut f = FlightSample::new(s.time_s, [0.0, 0.0, s.height_m], s.estimate_rad);
                f.reference_m = Some([0.0, 0.0, s.height_setpoint_m]);
                f.motor_commands = Some(s.motor_commands());
                f
            })
            .collect();
        log
    }
}

/// True when a header carries every column of the driver's navlog.
pub(crate) fn is_navlog_header(header: &[&str]) -> bool {
    NAVLOG_COLUMNS.iter().all(|c| header.contains(c))
}

/// Reads the data rows of a navlog whose header (at `header_row`) is already split.
pub(crate) fn read_navlog_rows<R: BufRead>(
    header_row: usize,
    header: &[&str],
    lines: Lines<R>,
) -> Result<Navlog, CsvError> {
    let cols = group(header_row, header, NAVLOG_COLUMNS, true)?.unwrap_or([0; 22]);
    let mut log = Navlog::default();
    for (index, line) in lines {
        let line = line?;
        let row = index + 1;
        let Some(fields) = row_fields(row, &line, header.len())? else {
            continue;
        };
        let v = finite_cells(row, cols, NAVLOG_COLUMNS, &fields)?;
        if !(0.0..=1.0).contains(&v[12]) {
            return Err(CsvError::ValueOutOfRange {
                row,
                column: "throttle",
                value: v[12],
                range: "0..=1",
            });
        }
        check_time_increasing(row, "ts", log.samples.last().map(|p| p.time_s), v[2])?;
        let deg = |x: f64| x.to_radians();
        log.samples.push(NavlogSample {
            record_time_s: v[0],
            seq: v[1],
            time_s: v[2],
            accel_m_s2: [v[3] * G_M_S2, v[4] * G_M_S2, v[5] * G_M_S2],
            gyro_rad_s: [deg(v[6]), deg(v[7]), deg(v[8])],
            vertical_speed_m_s: v[9] * M_PER_CM,
            height_setpoint_m: v[10] * M_PER_CM,
            height_m: v[11] * M_PER_CM,
            throttle: v[12],
            setpoint_rad: [deg(v[16]), deg(v[13]), deg(v[19])],
            estimate_rad: [deg(v[17]), deg(v[14]), deg(v[20])],
            adjustment: [v[18], v[15], v[21]],
        });
    }
    if log.samples.is_empty() {
        return Err(CsvError::NoSamples);
    }
    Ok(log)
}

/// Reads a driver navlog (`tsrec,seq,ts,ax,...,yaw_throttle_adj`, units in the module doc) and
/// converts it to SI. Columns may come in any order and extra columns are ignored; `#` comment
/// lines and blank lines are skipped. [`crate::replay::read_csv`] also accepts this format
/// (it converts to a [`FlightLog`]), so the replay plays a navlog as it is.
///
/// # Errors
/// A [`CsvError`] naming the row (1-based line number) and column of the first problem: a
/// missing column, an empty, non-numeric or non-finite cell, a throttle outside `0..=1`, `ts`
/// not increasing strictly.
///
/// # Example
/// ```
/// use quad_sim::replay::{CsvError, read_navlog};
/// let header = "tsrec,seq,ts,ax,ay,az,gx,gy,gz,hv,height_setpoint,height_actual,throttle,\
///               pitch_setpoint,pitch_actual,pitch_throttle_adj,roll_setpoint,roll_actual,\
///               roll_throttle_adj,yaw_setpoint,yaw_actual,yaw_throttle_adj";
/// let text = format!("{header}\n0.000,1,10.000,0,0,1,0,5.7,0,0,100,98,0.66,2,1,0.01,0,0,0,0,0,0\n");
/// let log = read_navlog(text.as_bytes(), "flight").unwrap();
/// let s = &log.samples[0];
/// approx::assert_relative_eq!(s.accel_m_s2[2], 9.81);
/// approx::assert_relative_eq!(s.gyro_rad_s[1], 5.7f64.to_radians());
/// approx::assert_relative_eq!(s.height_m, 0.98);
/// approx::assert_relative_eq!(s.estimate_rad[1], 1f64.to_radians());
///
/// let bad = format!("{header}\n0.000,1,10.000,0,0,x,0,0,0,0,100,98,0.66,0,0,0,0,0,0,0,0,0\n");
/// let err = read_navlog(bad.as_bytes(), "bad").unwrap_err();
/// assert!(matches!(err, CsvError::BadNumber { row: 2, column: "az", .. }));
/// ```
pub fn read_navlog<R: BufRead>(reader: R, name: &str) -> Result<Navlog, CsvError> {
    let mut lines = reader.lines().enumerate();
    let (header_row, header_line) = read_header(&mut lines)?;
    let header = split_header(header_row, &header_line)?;
    if let Some(column) = NAVLOG_COLUMNS.iter().find(|c| !header.contains(c)) {
        return Err(CsvError::MissingColumn {
            row: header_row,
            column,
        });
    }
    let mut log = read_navlog_rows(header_row, &header, lines)?;
    log.name = name.to_owned();
    Ok(log)
}

/// Reads a driver navlog file (see [`read_navlog`]); the name is the file name without
/// extension.
///
/// # Errors
/// As [`read_navlog`], plus [`CsvError::Io`].
pub fn read_navlog_file(path: impl AsRef<Path>) -> Result<Navlog, CsvError> {
    let (file, name) = open_named(path.as_ref(), "navlog")?;
    read_navlog(file, &name)
}

/// Writes a navlog in the driver's format and units (the header of [`NAVLOG_COLUMNS`]; `tsrec`
/// with 3 decimals as the ground station writes it, every other number in Rust's shortest
/// round-trip form of the unit converted value).
///
/// # Errors
/// [`CsvError::Io`].
///
/// # Example
/// ```
/// use quad_sim::replay::{Navlog, NavlogSample, read_navlog, write_navlog};
/// let s = NavlogSample { time_s: 1.0, throttle: 0.6, height_m: 1.0, ..Default::default() };
/// let log = Navlog { name: "n".into(), samples: vec![s] };
/// let mut text = Vec::new();
/// write_navlog(&log, &mut text).unwrap();
/// let back = read_navlog(&text[..], "n").unwrap();
/// approx::assert_relative_eq!(back.samples[0].height_m, 1.0);
/// ```
pub fn write_navlog<W: Write>(log: &Navlog, writer: W) -> Result<(), CsvError> {
    let mut out = io::BufWriter::new(writer);
    writeln!(out, "{}", NAVLOG_COLUMNS.join(","))?;
    for s in &log.samples {
        let deg = |x: f64| x.to_degrees();
        let [r, p, y] = s.setpoint_rad;
        let [ra, pa, ya] = s.estimate_rad;
        let [radj, padj, yadj] = s.adjustment;
        let g = s.accel_m_s2.map(|a| a / G_M_S2);
        let w = s.gyro_rad_s.map(deg);
        let cm = |m: f64| m / M_PER_CM;
        writeln!(
            out,
            "{:.3},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.record_time_s,
            s.seq,
            s.time_s,
            g[0],
            g[1],
            g[2],
            w[0],
            w[1],
            w[2],
            cm(s.vertical_speed_m_s),
            cm(s.height_setpoint_m),
            cm(s.height_m),
            s.throttle,
            deg(p),
            deg(pa),
            padj,
            deg(r),
            deg(ra),
            radj,
            deg(y),
            deg(ya),
            yadj
        )?;
    }
    out.flush()?;
    Ok(())
}
