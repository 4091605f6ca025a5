//! What a run records, and the per-run CSV writer.

use std::io::{self, Write};
use std::path::Path;

use serde::Serialize;

use super::divergence::Divergence;
use super::scenario::Scenario;

/// One recorded instant of a run. Earth frame z up, body x forward, y left, z up; SI units;
/// angles in rad. Values not available in a mode (camera before its first fix) are NaN.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// True earth position (x, y, z), m.
    pub position_m: [f64; 3],
    /// True earth velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// True roll, pitch, yaw, rad.
    pub euler_rad: [f64; 3],
    /// True body rates p, q, r, rad/s.
    pub body_rate_rad_s: [f64; 3],
    /// Reference: earth x, y (NaN without the global loop), height, m.
    pub ref_position_m: [f64; 3],
    /// Reference roll, pitch (with a position reference: the global loop's tilt references, as
    /// the local loop flew them, in every mode), yaw, rad.
    pub ref_euler_rad: [f64; 3],
    /// Fed-back estimate of earth x, y (NaN without the global loop) and height, m.
    pub est_position_m: [f64; 3],
    /// Fed-back estimate of earth x, y velocity and vertical speed, m/s.
    pub est_velocity_m_s: [f64; 3],
    /// Fed-back estimate of roll, pitch, yaw, rad.
    pub est_euler_rad: [f64; 3],
    /// Filter bank, roll per local filter in the order of [`super::LocalFilter::ALL`], rad.
    pub bank_roll_rad: [f64; 4],
    /// Filter bank, pitch per local filter, rad.
    pub bank_pitch_rad: [f64; 4],
    /// Filter bank, earth x per global filter in the order of [`super::GlobalFilter::ALL`], m.
    pub bank_x_m: [f64; 3],
    /// Filter bank, earth y per global filter, m.
    pub bank_y_m: [f64; 3],
    /// Last gyro reading p, q, r, rad/s.
    pub gyro_rad_s: [f64; 3],
    /// Last accelerometer reading (specific force, body frame), m/s^2.
    pub accel_m_s2: [f64; 3],
    /// Last sonar height, m (calibrated), NaN when out of range.
    pub sonar_m: f64,
    /// Last camera fix x, y (calibrated), m, NaN before the first fix.
    pub camera_m: [f64; 2],
    /// Number of camera fixes delivered to the global loop so far (a change between two
    /// samples marks a new fix).
    pub camera_fixes: u64,
    /// Rotor speeds, rad/s, motors 0..3 = front-left, front-right, rear-right, rear-left.
    pub rotor_rad_s: [f64; 4],
    /// Commanded motor speeds, rad/s, motors 0..3 (what the controller sent at this sample;
    /// equal to `rotor_rad_s` without a motor lag).
    pub motor_command_rad_s: [f64; 4],
}

/// The CSV header, in the order of [`Sample::values`].
pub fn csv_columns() -> Vec<String> {
    let mut c: Vec<String> = vec!["t_s".into()];
    let xyz = |p: &str, u: &str| ["x", "y", "z"].map(|a| format!("{p}{a}_{u}"));
    let rpy = |p: &str, u: &str| ["roll", "pitch", "yaw"].map(|a| format!("{p}{a}_{u}"));
    c.extend(xyz("", "m"));
    c.extend(xyz("v", "m_s"));
    c.extend(rpy("", "rad"));
    c.extend(["p_rad_s", "q_rad_s", "r_rad_s"].map(String::from));
    c.extend(xyz("ref_", "m"));
    c.extend(rpy("ref_", "rad"));
    c.extend(xyz("est_", "m"));
    c.extend(xyz("est_v", "m_s"));
    c.extend(rpy("est_", "rad"));
    for axis in ["roll", "pitch"] {
        for f in super::LocalFilter::ALL {
            c.push(format!("{}_{axis}_rad", f.name()));
        }
    }
    for axis in ["x", "y"] {
        for f in super::GlobalFilter::ALL {
            c.push(format!("global_{}_{axis}_m", f.name()));
        }
    }
    c.extend(["gyro_p_rad_s", "gyro_q_rad_s", "gyro_r_rad_s"].map(String::from));
    c.extend(["accel_x_m_s2", "accel_y_m_s2", "accel_z_m_s2"].map(String::from));
    c.push("sonar_m".into());
    c.extend(["camera_x_m", "camera_y_m", "camera_fixes"].map(String::from));
    c.extend((0..4).map(|i| format!("rotor{i}_rad_s")));
    c.extend((0..4).map(|i| format!("motor{i}_cmd_rad_s")));
    c
}

impl Sample {
    /// All values in the order of [`csv_columns`].
    pub fn values(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(64);
        v.push(self.t_s);
        for a in [
            self.position_m,
            self.velocity_m_s,
            self.euler_rad,
            self.body_rate_rad_s,
            self.ref_position_m,
            self.ref_euler_rad,
            self.est_position_m,
            self.est_velocity_m_s,
            self.est_euler_rad,
        ] {
            v.extend(a);
        }
        v.extend(self.bank_roll_rad);
        v.extend(self.bank_pitch_rad);
        v.extend(self.bank_x_m);
        v.extend(self.bank_y_m);
        v.extend(self.gyro_rad_s);
        v.extend(self.accel_m_s2);
        v.push(self.sonar_m);
        v.extend(self.camera_m);
        v.push(self.camera_fixes as f64);
        v.extend(self.rotor_rad_s);
        v.extend(self.motor_command_rad_s);
        v
    }
}

/// The layout of a run's CSV ([`Run::write_csv_format`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum CsvFormat {
    /// Every recorded value in SI units, the columns of [`csv_columns`].
    #[default]
    Simulator,
    /// The AR.Drone driver's `navlog.csv` ([`crate::replay::write_navlog`]): what the driver
    /// would have logged on this flight, so a simulated and a real flight go through the same
    /// tools ([`Run::to_navlog`] says which value fills which column).
    DriverNavlog,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The run reached its duration.
    Completed,
    /// The run stopped early; the recorded samples end before the divergence (none holds a
    /// NaN).
    Diverged(Divergence),
}

/// A finished run: the scenario, the recorded samples, how it ended, and the filters' last
/// internal values that the summary needs.
#[derive(Debug, Clone)]
pub struct Run {
    /// The scenario that was flown.
    pub scenario: Scenario,
    /// Recorded samples at the scenario's record rate.
    pub samples: Vec<Sample>,
    /// Completed or diverged.
    pub outcome: Outcome,
    /// Simulated time reached, s.
    pub end_time_s: f64,
}

impl Run {
    /// True when the run completed.
    pub fn completed(&self) -> bool {
        matches!(self.outcome, Outcome::Completed)
    }

    /// One column of the samples (by accessor), from scenario time `from_s` (s) on: the
    /// sample times (s) and the values (in the accessor's unit).
    pub fn series(&self, from_s: f64, f: impl Fn(&Sample) -> f64) -> (Vec<f64>, Vec<f64>) {
        self.samples
            .iter()
            .filter(|s| s.t_s >= from_s)
            .map(|s| (s.t_s, f(s)))
            .unzip()
    }

    /// Write the samples as CSV (header row, then one row per sample; full f64 precision via
    /// Rust's shortest round-trip formatting, NaN written as `NaN`).
    pub fn write_csv(&self, out: &mut impl Write) -> io::Result<()> {
        writeln!(out, "{}", csv_columns().join(","))?;
        let mut line = String::with_capacity(1024);
        for s in &self.samples {
            line.clear();
            for (i, v) in s.values().iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                line.push_str(&v.to_string());
            }
            writeln!(out, "{line}")?;
        }
        Ok(())
    }

    /// Write the samples as CSV in the given layout ([`CsvFormat::Simulator`] is
    /// [`Run::write_csv`]).
    ///
    /// # Errors
    /// The writer's I/O error.
    ///
    /// # Example
    /// ```
    /// use quad_sim::replay::read_navlog;
    /// use quad_sim::sim::{CsvFormat, Scenario, SimConfig, simulate};
    /// let run = simulate(&Scenario::hover(SimConfig::perfect(), 0.5)).unwrap();
    /// let mut text = Vec::new();
    /// run.write_csv_format(&mut text, CsvFormat::DriverNavlog).unwrap();
    /// let log = read_navlog(&text[..], "hover").unwrap();
    /// assert_eq!(log.samples.len(), run.samples.len());
    /// approx::assert_relative_eq!(log.samples[0].accel_m_s2[2], 9.81, max_relative = 1e-6);
    /// ```
    pub fn write_csv_format(&self, out: &mut impl Write, format: CsvFormat) -> io::Result<()> {
        match format {
            CsvFormat::Simulator => self.write_csv(out),
            CsvFormat::DriverNavlog => {
                crate::replay::write_navlog(&self.to_navlog(), out).map_err(|e| match e {
                    crate::replay::CsvError::Io(e) => e,
                    other => io::Error::other(other.to_string()),
                })
            }
        }
    }

    /// The run as the driver's navlog would have logged it: `ts` the scenario time, `tsrec`
    /// the time since the first sample, `seq` the sample index; the last gyro and
    /// accelerometer readings; the fed-back estimates as the `*_actual` columns (height,
    /// vertical speed, roll, pitch, yaw); the references as the set points; and the commanded
    /// motor speeds through the thesis' motor map as motor fractions (`command / 511`), split
    /// into throttle and adjustments by the inverse of the driver's mixing
    /// ([`crate::replay::unmix`]). A non-finite value (a sonar height out of range) is written
    /// as 0.
    pub fn to_navlog(&self) -> crate::replay::Navlog {
        let map = quad_dynamics::MotorMap::<f64>::thesis();
        let t0 = self.samples.first().map_or(0.0, |s| s.t_s);
        let fin = |v: f64| if v.is_finite() { v } else { 0.0 };
        let samples = self
            .samples
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let fractions = s.motor_command_rad_s.map(|w| {
                    map.saturating_command_from_motor_speed_rad_s(w)
                        .map_or(0.0, |(c, _)| c)
                        .clamp(0.0, 511.0)
                        / 511.0
                });
                let (throttle, adjustment) = crate::replay::unmix(fractions);
                crate::replay::NavlogSample {
                    record_time_s: s.t_s - t0,
                    seq: k as f64,
                    time_s: s.t_s,
                    accel_m_s2: s.accel_m_s2,
                    gyro_rad_s: s.gyro_rad_s,
                    vertical_speed_m_s: fin(s.est_velocity_m_s[2]),
                    height_setpoint_m: fin(s.ref_position_m[2]),
                    height_m: fin(s.est_position_m[2]),
                    throttle: throttle.clamp(0.0, 1.0),
                    setpoint_rad: s.ref_euler_rad.map(fin),
                    estimate_rad: s.est_euler_rad.map(fin),
                    adjustment,
                }
            })
            .collect();
        crate::replay::Navlog {
            name: self.scenario.name.clone(),
            samples,
        }
    }

    /// The run as a replay flight log ([`crate::replay::FlightLog`]) named `name`: time, true
    /// position and attitude, the reference position (when the run has a position reference;
    /// the height reference otherwise at the start point), the camera fixes as they arrive,
    /// and the motor commands as fractions of full scale (through the thesis' motor map).
    ///
    /// # Errors
    /// [`crate::replay::LogError`] when the run has no sample (a run that diverged at once).
    ///
    /// # Example
    /// ```
    /// use quad_sim::sim::{Scenario, SimConfig, simulate};
    /// let run = simulate(&Scenario::hover(SimConfig::perfect(), 1.0)).unwrap();
    /// let log = run.to_flight_log("hover").unwrap();
    /// assert_eq!(log.samples.len(), run.samples.len());
    /// approx::assert_relative_eq!(log.samples[0].position_m[2], 1.0, epsilon = 1e-9);
    /// ```
    pub fn to_flight_log(
        &self,
        name: &str,
    ) -> Result<crate::replay::FlightLog, crate::replay::LogError> {
        let map = quad_dynamics::MotorMap::<f64>::thesis();
        let mut log = crate::replay::FlightLog::new(name);
        let mut fixes = 0;
        let start = self.scenario.initial_position_m;
        for s in &self.samples {
            let mut f = crate::replay::FlightSample::new(s.t_s, s.position_m, s.euler_rad);
            let r = s.ref_position_m;
            f.reference_m = Some(if r[0].is_finite() && r[1].is_finite() {
                r
            } else {
                [start[0], start[1], r[2]]
            })
            .filter(|r| r.iter().all(|v| v.is_finite()));
            if s.camera_fixes != fixes && s.camera_m.iter().all(|v| v.is_finite()) {
                f.camera_fix_m = Some([s.camera_m[0], s.camera_m[1], s.position_m[2]]);
            }
            fixes = s.camera_fixes;
            let mut m = [0.0; 4];
            for (k, w) in s.rotor_rad_s.iter().enumerate() {
                m[k] = if *w > 0.0 {
                    map.saturating_command_from_motor_speed_rad_s(*w)
                        .map_or(0.0, |(c, _)| c)
                        .clamp(0.0, 511.0)
                        / 511.0
                } else {
                    0.0
                };
            }
            f.motor_commands = Some(m);
            log.push(f)?;
        }
        log.validate()?;
        Ok(log)
    }

    /// Write the CSV to `path` (parent directories are created).
    pub fn write_csv_file(&self, path: &Path) -> io::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let mut f = io::BufWriter::new(std::fs::File::create(path)?);
        self.write_csv(&mut f)?;
        f.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_values_have_the_same_length() {
        assert_eq!(csv_columns().len(), Sample::default().values().len());
        let cols = csv_columns();
        let mut sorted = cols.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), cols.len(), "duplicate column names");
    }

    #[test]
    fn csv_round_trips_values() {
        let s = Sample {
            t_s: 0.005,
            position_m: [2.8, 2.9, 1.0],
            euler_rad: [0.1, -0.2, 0.3],
            sonar_m: 1.234_567_890_123,
            ..Sample::default()
        };
        let run = Run {
            scenario: super::super::Scenario::height_steps(super::super::SimConfig::perfect()),
            samples: vec![s, s],
            outcome: Outcome::Completed,
            end_time_s: 0.01,
        };
        let mut buf = Vec::new();
        run.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        let cols: Vec<&str> = lines[0].split(',').collect();
        let vals: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
        let i = cols.iter().position(|c| *c == "sonar_m").unwrap();
        assert_eq!(vals[i], 1.234_567_890_123);
        let j = cols.iter().position(|c| *c == "pitch_rad").unwrap();
        assert_eq!(vals[j], -0.2);
    }
}
