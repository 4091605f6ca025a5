//! Reading a flight log for the identification: the driver's navlog or the simulator's CSV.

use std::io::{self, BufRead};
use std::path::Path;

use super::IdentSample;
use crate::replay::{
    CsvError, check_time_increasing, finite_cells, group, is_navlog_header, read_header,
    read_navlog_rows, row_fields, split_header,
};

/// The simulator's columns the identification reads ([`crate::sim::csv_columns`]), in the
/// order of [`IdentSample`]'s fields: time; gyro; accelerometer; the controller's attitude
/// estimate (what a driver log holds); the commanded motor speeds.
pub const SIM_IDENT_COLUMNS: [&str; 14] = [
    "t_s",
    "accel_x_m_s2",
    "accel_y_m_s2",
    "accel_z_m_s2",
    "gyro_p_rad_s",
    "gyro_q_rad_s",
    "gyro_r_rad_s",
    "est_roll_rad",
    "est_pitch_rad",
    "est_yaw_rad",
    "motor0_cmd_rad_s",
    "motor1_cmd_rad_s",
    "motor2_cmd_rad_s",
    "motor3_cmd_rad_s",
];

/// Reads the samples of a flight log from CSV text: the AR.Drone driver's `navlog.csv` as it is
/// (recognised by its header; converted as [`crate::replay::read_navlog`] and
/// [`super::samples_from_navlog`] say), or the simulator's run CSV
/// ([`crate::sim::Run::write_csv`]; the columns of [`SIM_IDENT_COLUMNS`], others ignored).
///
/// # Errors
/// A [`CsvError`] naming the row (1-based line number) and column of the first problem: a
/// missing column, an empty, non-numeric or non-finite cell, time not increasing strictly (and
/// for a navlog, a throttle outside `0..=1`).
///
/// # Example
/// ```
/// use quad_sim::ident::read_ident_csv;
/// use quad_sim::replay::CsvError;
/// use quad_sim::sim::{Scenario, SimConfig, simulate};
/// let run = simulate(&Scenario::hover(SimConfig::perfect(), 0.2)).unwrap();
/// let mut text = Vec::new();
/// run.write_csv(&mut text).unwrap();
/// let samples = read_ident_csv(&text[..]).unwrap();
/// assert_eq!(samples.len(), run.samples.len());
///
/// let bad = "t_s,accel_x_m_s2\n0,0\n";
/// let err = read_ident_csv(bad.as_bytes()).unwrap_err();
/// assert!(matches!(err, CsvError::MissingColumn { row: 1, column: "accel_y_m_s2" }));
/// ```
pub fn read_ident_csv<R: BufRead>(reader: R) -> Result<Vec<IdentSample>, CsvError> {
    let mut lines = reader.lines().enumerate();
    let (header_row, header_line) = read_header(&mut lines)?;
    let header = split_header(header_row, &header_line)?;
    if is_navlog_header(&header) {
        let log = read_navlog_rows(header_row, &header, lines)?;
        return Ok(super::samples_from_navlog(&log));
    }
    let cols = group(header_row, &header, SIM_IDENT_COLUMNS, true)?.unwrap_or([0; 14]);
    let mut out: Vec<IdentSample> = Vec::new();
    for (index, line) in lines {
        let line = line?;
        let row = index + 1;
        let Some(fields) = row_fields(row, &line, header.len())? else {
            continue;
        };
        let v = finite_cells(row, cols, SIM_IDENT_COLUMNS, &fields)?;
        check_time_increasing(row, "t_s", out.last().map(|p| p.time_s), v[0])?;
        out.push(IdentSample {
            time_s: v[0],
            accel_m_s2: [v[1], v[2], v[3]],
            gyro_rad_s: [v[4], v[5], v[6]],
            attitude_rad: [v[7], v[8], v[9]],
            motor_command_rad_s: [v[10], v[11], v[12], v[13]],
        });
    }
    if out.is_empty() {
        return Err(CsvError::NoSamples);
    }
    Ok(out)
}

/// Reads a flight log file for the identification (see [`read_ident_csv`]).
///
/// # Errors
/// As [`read_ident_csv`], plus [`CsvError::Io`].
pub fn read_ident_csv_file(path: impl AsRef<Path>) -> Result<Vec<IdentSample>, CsvError> {
    read_ident_csv(io::BufReader::new(std::fs::File::open(path)?))
}
