//! Reading and writing a [`FlightLog`] as CSV.
//!
//! The format is documented on [`read_csv`].

use core::fmt;
use std::io::{self, BufRead, Write};
use std::path::Path;

use super::log::{ATTITUDE, CAMERA, MOTORS, POSITION, REFERENCE, TIME, check_sample};
use super::{FlightLog, FlightSample, LogError};

/// Why a CSV flight log could not be read or written.
#[derive(Debug)]
#[non_exhaustive]
pub enum CsvError {
    /// Reading or writing failed.
    Io(io::Error),
    /// The file has no header line.
    NoHeader,
    /// A required column, or one column of an optional group that is partly present, is missing.
    MissingColumn {
        /// 1-based line number of the header (after any `#` comment lines).
        row: usize,
        /// The missing column's name.
        column: &'static str,
    },
    /// A column name appears twice in the header.
    DuplicateColumn {
        /// 1-based line number of the header.
        row: usize,
        /// The repeated name.
        column: String,
    },
    /// A row has a different number of cells than the header.
    FieldCount {
        /// 1-based line number.
        row: usize,
        /// Cells in the header.
        expected: usize,
        /// Cells in this row.
        found: usize,
    },
    /// A required cell is empty, or an optional group is only partly filled.
    EmptyCell {
        /// 1-based line number.
        row: usize,
        /// Column name.
        column: &'static str,
    },
    /// A cell is not a number.
    BadNumber {
        /// 1-based line number.
        row: usize,
        /// Column name.
        column: &'static str,
        /// The cell's text.
        text: String,
    },
    /// A cell is NaN or infinite.
    NonFinite {
        /// 1-based line number.
        row: usize,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// `time_s` does not increase strictly from the previous row.
    NonMonotonicTime {
        /// 1-based line number.
        row: usize,
        /// Time on the previous data row, s.
        previous_s: f64,
        /// Time on this row, s.
        time_s: f64,
    },
    /// A motor command is outside `0.0..=1.0`.
    OutOfRange {
        /// 1-based line number.
        row: usize,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// A value is outside the range its column allows (a driver navlog's throttle outside
    /// `0..=1`, for example).
    ValueOutOfRange {
        /// 1-based line number.
        row: usize,
        /// Column name.
        column: &'static str,
        /// The value, in the column's own unit.
        value: f64,
        /// The allowed range, as text (`"0..=1"`).
        range: &'static str,
    },
    /// A time column (a driver navlog's `ts`) does not increase strictly from the previous row.
    TimeNotIncreasing {
        /// 1-based line number.
        row: usize,
        /// Column name.
        column: &'static str,
        /// Time on the previous data row, s.
        previous_s: f64,
        /// Time on this row, s.
        time_s: f64,
    },
    /// The header is there but no data row follows.
    NoSamples,
    /// The log given to the writer is not valid.
    InvalidLog(LogError),
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "flight log I/O error: {e}"),
            Self::NoHeader => write!(f, "the flight log CSV is empty: no header line"),
            Self::MissingColumn { row, column } => {
                write!(f, "header (row {row}): missing column `{column}`")
            }
            Self::DuplicateColumn { row, column } => {
                write!(f, "header (row {row}): column `{column}` appears twice")
            }
            Self::FieldCount {
                row,
                expected,
                found,
            } => write!(
                f,
                "row {row}: {found} cells, but the header has {expected} columns"
            ),
            Self::EmptyCell { row, column } => {
                write!(f, "row {row}, column `{column}`: empty cell")
            }
            Self::BadNumber { row, column, text } => {
                write!(f, "row {row}, column `{column}`: `{text}` is not a number")
            }
            Self::NonFinite { row, column, value } => {
                write!(
                    f,
                    "row {row}, column `{column}`: value {value} is not finite"
                )
            }
            Self::NonMonotonicTime {
                row,
                previous_s,
                time_s,
            } => write!(
                f,
                "row {row}, column `time_s`: time {time_s} s does not come after the previous \
                 row's {previous_s} s (time must increase strictly)"
            ),
            Self::OutOfRange { row, column, value } => write!(
                f,
                "row {row}, column `{column}`: motor command {value} is outside 0..=1"
            ),
            Self::ValueOutOfRange {
                row,
                column,
                value,
                range,
            } => write!(
                f,
                "row {row}, column `{column}`: value {value} is outside {range}"
            ),
            Self::TimeNotIncreasing {
                row,
                column,
                previous_s,
                time_s,
            } => write!(
                f,
                "row {row}, column `{column}`: time {time_s} s does not come after the previous \
                 row's {previous_s} s (time must increase strictly)"
            ),
            Self::NoSamples => write!(f, "the flight log CSV has a header but no data rows"),
            Self::InvalidLog(e) => write!(f, "invalid flight log: {e}"),
        }
    }
}

impl core::error::Error for CsvError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Io(e) => Some(e),
            Self::InvalidLog(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for CsvError {
    fn from(e: io::Error) -> Self {
        Self::Io(e)
    }
}

/// Column indices of an optional group of `N` columns, if present.
pub(crate) fn group<const N: usize>(
    row: usize,
    header: &[&str],
    names: [&'static str; N],
    required: bool,
) -> Result<Option<[usize; N]>, CsvError> {
    let found: [Option<usize>; N] =
        core::array::from_fn(|i| header.iter().position(|h| *h == names[i]));
    if found.iter().all(Option::is_none) && !required {
        return Ok(None);
    }
    let mut out = [0; N];
    for i in 0..N {
        out[i] = found[i].ok_or(CsvError::MissingColumn {
            row,
            column: names[i],
        })?;
    }
    Ok(Some(out))
}

/// Parses one cell; `Ok(None)` for an empty cell.
pub(crate) fn cell(row: usize, column: &'static str, text: &str) -> Result<Option<f64>, CsvError> {
    if text.is_empty() {
        return Ok(None);
    }
    text.parse::<f64>()
        .map(Some)
        .map_err(|_| CsvError::BadNumber {
            row,
            column,
            text: text.to_owned(),
        })
}

/// Reads a group of `N` cells: all filled, all empty (`None`, allowed only if `optional`).
pub(crate) fn cells<const N: usize>(
    row: usize,
    cols: [usize; N],
    names: [&'static str; N],
    fields: &[&str],
    optional: bool,
) -> Result<Option<[f64; N]>, CsvError> {
    let mut values = [None; N];
    for i in 0..N {
        values[i] = cell(row, names[i], fields[cols[i]])?;
    }
    if optional && values.iter().all(Option::is_none) {
        return Ok(None);
    }
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = values[i].ok_or(CsvError::EmptyCell {
            row,
            column: names[i],
        })?;
    }
    Ok(Some(out))
}

/// The cells of `names` (at `cols`) in one row as finite numbers: every cell required.
pub(crate) fn finite_cells<const N: usize>(
    row: usize,
    cols: [usize; N],
    names: [&'static str; N],
    fields: &[&str],
) -> Result<[f64; N], CsvError> {
    let v = cells(row, cols, names, fields, false)?.unwrap_or([0.0; N]);
    for (value, column) in v.iter().zip(names) {
        if !value.is_finite() {
            return Err(CsvError::NonFinite {
                row,
                column,
                value: *value,
            });
        }
    }
    Ok(v)
}

/// Refuses a time `time_s` (column `column`) that does not come after `previous_s`.
pub(crate) fn check_time_increasing(
    row: usize,
    column: &'static str,
    previous_s: Option<f64>,
    time_s: f64,
) -> Result<(), CsvError> {
    match previous_s {
        Some(previous_s) if time_s <= previous_s => Err(CsvError::TimeNotIncreasing {
            row,
            column,
            previous_s,
            time_s,
        }),
        _ => Ok(()),
    }
}

/// The lines of a CSV text, numbered from 0.
pub(crate) type Lines<R> = core::iter::Enumerate<io::Lines<R>>;

/// Skips an optional block of `#` comment lines (and blank lines) and returns the header line
/// with its 1-based row number. A UTF-8 byte-order mark at the start is dropped.
pub(crate) fn read_header<R: BufRead>(lines: &mut Lines<R>) -> Result<(usize, String), CsvError> {
    loop {
        match lines.next() {
            None => return Err(CsvError::NoHeader),
            Some((index, line)) => {
                let line = line?;
                // A UTF-8 byte-order mark (spreadsheet exports write one) is not part of the text.
                let line = if index == 0 {
                    line.trim_start_matches('\u{feff}').to_owned()
                } else {
                    line
                };
                let t = line.trim();
                if !t.is_empty() && !t.starts_with('#') {
                    return Ok((index + 1, line));
                }
            }
        }
    }
}

/// Splits a header line into trimmed column names, refusing a name that appears twice.
pub(crate) fn split_header(row: usize, line: &str) -> Result<Vec<&str>, CsvError> {
    let header: Vec<&str> = line.split(',').map(str::trim).collect();
    for (i, h) in header.iter().enumerate() {
        if header[..i].contains(h) {
            return Err(CsvError::DuplicateColumn {
                row,
                column: (*h).to_owned(),
            });
        }
    }
    Ok(header)
}

/// The cells of one data row (`None` for a blank or `#` comment line), checked against the
/// header's width.
pub(crate) fn row_fields(
    row: usize,
    line: &str,
    width: usize,
) -> Result<Option<Vec<&str>>, CsvError> {
    let t = line.trim();
    if t.is_empty() || t.starts_with('#') {
        return Ok(None);
    }
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    if fields.len() != width {
        return Err(CsvError::FieldCount {
            row,
            expected: width,
            found: fields.len(),
        });
    }
    Ok(Some(fields))
}

/// Reads a flight log from CSV text; `name` becomes the legend label.
///
/// The format: an optional block of `#` comment lines, a header line of column names, then one
/// line per sample, comma separated, numbers in SI units as the column names say.
///
/// | columns | required | meaning |
/// |---|---|---|
/// | `time_s` | yes | time, s, strictly increasing |
/// | `x_m,y_m,z_m` | yes | position, earth frame (z up), m |
/// | `roll_rad,pitch_rad,yaw_rad` | yes | ZYX Euler angles (thesis eq. 2.6), rad |
/// | `ref_x_m,ref_y_m,ref_z_m` | no | reference position, m; cells may be empty |
/// | `cam_x_m,cam_y_m,cam_z_m` | no | camera fix, m; empty cells = no fix at this sample |
/// | `motor0..motor3` | no | motor commands 0..=1 (front-left, front-right, rear-right, rear-left) |
///
/// Columns may come in any order; unknown columns are ignored (a log may carry estimates or
/// raw sensor values alongside). An optional group is all-or-nothing: a header with `ref_x_m`
/// but no `ref_z_m` is an error, and so is a row with some but not all cells of a group filled.
/// Errors name the row (the 1-based line number in the file, as an editor shows it) and the column.
/// A UTF-8 byte-order mark at the start of the text (spreadsheet exports write one) is skipped.
///
/// A file with the AR.Drone driver's navlog header (`tsrec,seq,ts,ax,...`; see
/// [`read_navlog`](crate::replay::read_navlog)) is read as a navlog and converted: time `ts`,
/// position `(0, 0, height_actual)`, the driver's attitude estimate, the height set point as
/// the reference, and the motor commands from its mixing.
///
/// # Errors
/// A [`CsvError`] naming the row (1-based line number) and column of the first problem:
/// missing columns, empty or non-numeric cells, non-finite values, time that does not increase
/// strictly, motor commands outside `0..=1`.
///
/// # Example
/// ```
/// use quad_sim::replay::{read_csv, CsvError};
/// let text = "time_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n\
///             0.0,0,0,1,0,0,0\n\
///             0.1,0.1,0,1,0,0.05,0\n";
/// let log = read_csv(text.as_bytes(), "demo").unwrap();
/// assert_eq!(log.samples.len(), 2);
/// assert_eq!(log.samples[1].attitude_rad[1], 0.05);
///
/// let bad = "time_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0.2,0,0,1,0,0,0\n0.1,0,0,1,0,0,0\n";
/// let err = read_csv(bad.as_bytes(), "bad").unwrap_err();
/// assert!(matches!(err, CsvError::NonMonotonicTime { row: 3, .. }));
/// assert!(err.to_string().starts_with("row 3, column `time_s`"));
/// ```
pub fn read_csv<R: BufRead>(reader: R, name: &str) -> Result<FlightLog, CsvError> {
    let mut lines = reader.lines().enumerate();
    let (header_row, header_line) = read_header(&mut lines)?;
    let header: Vec<&str> = split_header(header_row, &header_line)?;
    if super::navlog::is_navlog_header(&header) {
        let nav = super::navlog::read_navlog_rows(header_row, &header, lines)?;
        return Ok(nav.to_flight_log(name));
    }
    let hr = header_row;
    let time = group(hr, &header, [TIME], true)?.unwrap_or_default();
    let pos = group(hr, &header, POSITION, true)?.unwrap_or_default();
    let att = group(hr, &header, ATTITUDE, true)?.unwrap_or_default();
    let reference = group(hr, &header, REFERENCE, false)?;
    let camera = group(hr, &header, CAMERA, false)?;
    let motors = group(hr, &header, MOTORS, false)?;

    let mut log = FlightLog::new(name);
    for (index, line) in lines {
        let line = line?;
        let row = index + 1;
        let Some(fields) = row_fields(row, &line, header.len())? else {
            continue;
        };
        let req =
            |cols, names| cells(row, cols, names, &fields, false).map(Option::unwrap_or_default);
        let [time_s] = req(time, [TIME])?;
        let sample = FlightSample {
            time_s,
            position_m: cells(row, pos, POSITION, &fields, false)?.unwrap_or_default(),
            attitude_rad: cells(row, att, ATTITUDE, &fields, false)?.unwrap_or_default(),
            reference_m: match reference {
                Some(c) => cells(row, c, REFERENCE, &fields, true)?,
                None => None,
            },
            camera_fix_m: match camera {
                Some(c) => cells(row, c, CAMERA, &fields, true)?,
                None => None,
            },
            motor_commands: match motors {
                Some(c) => cells(row, c, MOTORS, &fields, true)?,
                None => None,
            },
        };
        check_sample(log.samples.len(), &sample, log.samples.last()).map_err(|e| match e {
            LogError::NonFinite { field, value, .. } => CsvError::NonFinite {
                row,
                column: field,
                value,
            },
            LogError::NonMonotonicTime {
                previous_s, time_s, ..
            } => CsvError::NonMonotonicTime {
                row,
                previous_s,
                time_s,
            },
            LogError::MotorCommandOutOfRange { field, value, .. } => CsvError::OutOfRange {
                row,
                column: field,
                value,
            },
            other => CsvError::InvalidLog(other),
        })?;
        log.samples.push(sample);
    }
    if log.samples.is_empty() {
        return Err(CsvError::NoSamples);
    }
    Ok(log)
}

/// Reads a flight log from a CSV file; the legend label is the file name without extension.
///
/// # Errors
/// As [`read_csv`], plus [`CsvError::Io`] when the file cannot be opened.
pub fn read_csv_file(path: impl AsRef<Path>) -> Result<FlightLog, CsvError> {
    let (file, name) = open_named(path.as_ref(), "flight")?;
    read_csv(file, &name)
}

/// Opens a log file for reading, with its name: the file name without extension (`default`
/// when it has none).
pub(crate) fn open_named(
    path: &Path,
    default: &str,
) -> Result<(io::BufReader<std::fs::File>, String), CsvError> {
    let file = std::fs::File::open(path)?;
    let name = path
        .file_stem()
        .map_or_else(|| default.to_owned(), |s| s.to_string_lossy().into_owned());
    Ok((io::BufReader::new(file), name))
}

/// Writes a flight log as CSV (format on [`read_csv`]). An optional column group is
/// written when any sample has it; numbers are written in Rust's shortest round-trip form, so
/// [`read_csv`] gives back exactly the same values.
///
/// # Errors
/// [`CsvError::InvalidLog`] when [`FlightLog::validate`] fails (nothing is written then), or
/// [`CsvError::Io`].
///
/// # Example
/// ```
/// use quad_sim::replay::{read_csv, write_csv, FlightLog, FlightSample};
/// let mut log = FlightLog::new("demo");
/// let mut s = FlightSample::new(0.0, [0.0, 0.0, 1.0], [0.0; 3]);
/// s.motor_commands = Some([0.5, 0.5, 0.5, 0.5]);
/// log.push(s).unwrap();
/// let mut text = Vec::new();
/// write_csv(&log, &mut text).unwrap();
/// assert_eq!(read_csv(&text[..], "demo").unwrap(), log);
/// ```
pub fn write_csv<W: Write>(log: &FlightLog, mut writer: W) -> Result<(), CsvError> {
    log.validate().map_err(CsvError::InvalidLog)?;
    let has_ref = log.samples.iter().any(|s| s.reference_m.is_some());
    let has_cam = log.samples.iter().any(|s| s.camera_fix_m.is_some());
    let has_mot = log.samples.iter().any(|s| s.motor_commands.is_some());
    let mut header: Vec<&str> = vec![TIME];
    header.extend(POSITION);
    header.extend(ATTITUDE);
    if has_ref {
        header.extend(REFERENCE);
    }
    if has_cam {
        header.extend(CAMERA);
    }
    if has_mot {
        header.extend(MOTORS);
    }
    let mut out = io::BufWriter::new(&mut writer);
    writeln!(out, "{}", header.join(","))?;
    let mut line = String::new();
    for s in &log.samples {
        use core::fmt::Write as _;
        line.clear();
        let mut put = |v: Option<f64>| {
            if !line.is_empty() {
                line.push(',');
            }
            if let Some(v) = v {
                // Writing into a String cannot fail.
                let _ = write!(line, "{v}");
            }
        };
        put(Some(s.time_s));
        s.position_m.iter().for_each(|v| put(Some(*v)));
        s.attitude_rad.iter().for_each(|v| put(Some(*v)));
        if has_ref {
            (0..3).for_each(|i| put(s.reference_m.map(|r| r[i])));
        }
        if has_cam {
            (0..3).for_each(|i| put(s.camera_fix_m.map(|r| r[i])));
        }
        if has_mot {
            (0..4).for_each(|i| put(s.motor_commands.map(|r| r[i])));
        }
        writeln!(out, "{line}")?;
    }
    out.flush()?;
    Ok(())
}

/// Writes a flight log to a CSV file (see [`write_csv`]), creating parent directories.
///
/// # Errors
/// As [`write_csv`].
pub fn write_csv_file(log: &FlightLog, path: impl AsRef<Path>) -> Result<(), CsvError> {
    log.validate().map_err(CsvError::InvalidLog)?;
    let path = path.as_ref();
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)?;
    }
    write_csv(log, std::fs::File::create(path)?)
}
