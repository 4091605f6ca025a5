//! The driver's navlog.csv: read as it is (units converted at the edge, bad rows named by row
//! and column), written by the simulator, replayed, identified from, and compared with our
//! filters.

use proptest::prelude::*;
use quad_sim::dynamics::MotorMap;
use quad_sim::ident::{
    IdentConfig, IdentError, compare_estimators, identify, read_ident_csv, samples_from_navlog,
};
use quad_sim::replay::{
    CsvError, NAVLOG_COLUMNS, Navlog, NavlogSample, mix, read_csv, read_navlog, unmix, write_navlog,
};
use quad_sim::sim::{BankConfig, CsvFormat, Run, Scenario, SimConfig, simulate};

use super::ident::synthetic_flight;

fn header() -> String {
    NAVLOG_COLUMNS.join(",")
}

/// A navlog line with the driver's units: level, 1 G up, 5.73 deg/s of pitch rate, 98 cm.
const ROW: &str =
    "0.005,2,100.005,0.01,-0.02,1.0,0,5.73,0,-1.5,100,98,0.66,2,1.5,0.01,-3,-2.5,0.02,10,9,-0.005";

#[test]
fn units_are_converted_at_the_edge() {
    let text = format!("{}\n{ROW}\n", header());
    let log = read_navlog(text.as_bytes(), "n").unwrap();
    let s = &log.samples[0];
    let g = 9.81;
    approx::assert_relative_eq!(s.time_s, 100.005);
    approx::assert_relative_eq!(s.record_time_s, 0.005);
    approx::assert_relative_eq!(s.accel_m_s2[0], 0.01 * g);
    approx::assert_relative_eq!(s.accel_m_s2[1], -0.02 * g);
    approx::assert_relative_eq!(s.accel_m_s2[2], g);
    approx::assert_relative_eq!(s.gyro_rad_s[1], 5.73f64.to_radians());
    approx::assert_relative_eq!(s.vertical_speed_m_s, -0.015);
    approx::assert_relative_eq!(s.height_setpoint_m, 1.0);
    approx::assert_relative_eq!(s.height_m, 0.98);
    // [roll, pitch, yaw] from the file's pitch, roll, yaw column order.
    approx::assert_relative_eq!(s.setpoint_rad[0], (-3f64).to_radians());
    approx::assert_relative_eq!(s.setpoint_rad[1], 2f64.to_radians());
    approx::assert_relative_eq!(s.estimate_rad[0], (-2.5f64).to_radians());
    approx::assert_relative_eq!(s.estimate_rad[1], 1.5f64.to_radians());
    approx::assert_relative_eq!(s.estimate_rad[2], 9f64.to_radians());
    assert_eq!(s.adjustment, [0.02, 0.01, -0.005]);
    // m0 = T + roll - pitch + yaw, ... (the driver's mixing).
    let m = s.motor_commands();
    approx::assert_relative_eq!(m[0], 0.66 + 0.02 - 0.01 - 0.005);
    approx::assert_relative_eq!(m[1], 0.66 - 0.02 - 0.01 + 0.005);
    approx::assert_relative_eq!(m[2], 0.66 - 0.02 + 0.01 - 0.005);
    approx::assert_relative_eq!(m[3], 0.66 + 0.02 + 0.01 + 0.005);
}

#[test]
fn bad_rows_name_the_row_and_the_column() {
    let cases: [(String, usize, &str); 5] = [
        (ROW.replace(",5.73,", ",abc,"), 3, "gy"),
        (ROW.replace(",98,", ",inf,"), 3, "height_actual"),
        (ROW.replace(",0.66,", ",1.5,"), 3, "throttle"),
        (ROW.replace(",0.66,", ",,"), 3, "throttle"),
        (ROW.replacen("100.005", "99", 1), 3, "ts"),
    ];
    for (bad, row, column) in cases {
        // Row 1 is a comment, row 2 the header, row 3 a good line, row 4 the bad one (or, for
        // the time check, a line whose `ts` goes back).
        let text = format!("# a comment\n{}\n{ROW}\n{bad}\n", header());
        let err = read_navlog(text.as_bytes(), "bad").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.starts_with(&format!("row {}, column `{column}`", row + 1)),
            "{msg}"
        );
    }
    let short = format!("{}\n0,1,2\n", header());
    assert!(matches!(
        read_navlog(short.as_bytes(), "short").unwrap_err(),
        CsvError::FieldCount { row: 2, .. }
    ));
    let missing = header().replace(",hv,", ",hv2,");
    let err = read_navlog(format!("{missing}\n").as_bytes(), "m").unwrap_err();
    assert!(matches!(
        err,
        CsvError::MissingColumn {
            row: 1,
            column: "hv"
        }
    ));
}

#[test]
fn the_replay_reads_a_navlog_as_it_is() {
    let text = format!(
        "{}\n{ROW}\n{}\n",
        header(),
        ROW.replacen("100.005", "100.010", 1)
    );
    let log = read_csv(text.as_bytes(), "navlog").unwrap();
    assert_eq!(log.samples.len(), 2);
    let s = &log.samples[1];
    approx::assert_relative_eq!(s.time_s, 100.010);
    approx::assert_relative_eq!(s.position_m[2], 0.98);
    approx::assert_relative_eq!(s.attitude_rad[1], 1.5f64.to_radians());
    assert!(s.motor_commands.is_some());
    log.validate().unwrap();
}

proptest! {
    /// Mixing and unmixing are inverses while no motor saturates.
    #[test]
    fn unmix_inverts_mix(t in 0.3f64..0.7, r in -0.1f64..0.1, p in -0.1f64..0.1, y in -0.05f64..0.05) {
        let (t2, adj) = unmix(mix(t, [r, p, y]));
        prop_assert!((t2 - t).abs() < 1e-14);
        for (a, b) in adj.iter().zip([r, p, y]) {
            prop_assert!((a - b).abs() < 1e-14);
        }
    }
}

/// Flies a scenario and writes its driver navlog.
fn flown_navlog(scenario: &Scenario) -> (Run, Vec<u8>) {
    let run = simulate(scenario).unwrap();
    let mut text = Vec::new();
    run.write_csv_format(&mut text, CsvFormat::DriverNavlog)
        .unwrap();
    (run, text)
}

#[test]
fn the_simulator_writes_a_navlog_the_tools_read() {
    let (run, text) = flown_navlog(&Scenario::attitude_step(
        "roll",
        0.2,
        1.0,
        1.0,
        SimConfig::realistic(3),
    ));
    let first = String::from_utf8_lossy(&text)
        .lines()
        .next()
        .unwrap()
        .to_owned();
    assert_eq!(first, header());
    let log = read_navlog(&text[..], "sim").unwrap();
    assert_eq!(log.samples.len(), run.samples.len());
    let map = MotorMap::<f64>::thesis();
    for (s, r) in log.samples.iter().zip(&run.samples) {
        // The gyro in deg/s and back; the accelerometer in G and back.
        approx::assert_relative_eq!(s.gyro_rad_s[0], r.gyro_rad_s[0], epsilon = 1e-12);
        approx::assert_relative_eq!(s.accel_m_s2[2], r.accel_m_s2[2], max_relative = 1e-12);
        approx::assert_relative_eq!(s.estimate_rad[0], r.est_euler_rad[0], epsilon = 1e-12);
        // The motor commands through the motor map, the inverse mixing and the driver's
        // mixing come back to the simulator's commands.
        for (m, w) in s.motor_commands().iter().zip(r.motor_command_rad_s) {
            let (cmd, _) = map.saturating_command_from_motor_speed_rad_s(w).unwrap();
            approx::assert_abs_diff_eq!(m * 511.0, cmd, epsilon = 1e-9);
        }
    }
    // The replay and the identification's reader take the same file.
    assert_eq!(
        read_csv(&text[..], "sim").unwrap().samples.len(),
        log.samples.len()
    );
    assert_eq!(read_ident_csv(&text[..]).unwrap().len(), log.samples.len());
    // And so does the simulator's own CSV.
    let mut own = Vec::new();
    run.write_csv(&mut own).unwrap();
    let from_own = read_ident_csv(&own[..]).unwrap();
    let from_nav = read_ident_csv(&text[..]).unwrap();
    approx::assert_relative_eq!(
        from_own[50].motor_command_rad_s[1],
        from_nav[50].motor_command_rad_s[1],
        max_relative = 1e-9
    );
}

/// A synthetic flight as the driver would log it: commands through the motor map into motor
/// fractions, split by the inverse mixing.
fn navlog_of(samples: &[quad_sim::ident::IdentSample]) -> Navlog {
    let map = MotorMap::<f64>::thesis();
    Navlog {
        name: "synthetic".into(),
        samples: samples
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let f = s
                    .motor_command_rad_s
                    .map(|w| map.saturating_command_from_motor_speed_rad_s(w).unwrap().0 / 511.0);
                let (throttle, adjustment) = unmix(f);
                NavlogSample {
                    record_time_s: s.time_s,
                    seq: k as f64,
                    time_s: s.time_s,
                    accel_m_s2: s.accel_m_s2,
                    gyro_rad_s: s.gyro_rad_s,
                    throttle,
                    adjustment,
                    estimate_rad: s.attitude_rad,
                    height_m: 1.0,
                    ..NavlogSample::default()
                }
            })
            .collect(),
    }
}

#[test]
fn identification_reads_the_navlog_format() {
    let samples = synthetic_flight(60.0, true, 4);
    let mut text = Vec::new();
    write_navlog(&navlog_of(&samples), &mut text).unwrap();
    let back = read_ident_csv(&text[..]).unwrap();
    let direct = identify(&samples, &IdentConfig::default()).unwrap();
    let via_file = identify(&back, &IdentConfig::default()).unwrap();
    // The file carries every value in shortest round-trip form: the same fit to rounding.
    approx::assert_relative_eq!(
        via_file.rotor_drag_x_n_s2_per_m_rad.value,
        direct.rotor_drag_x_n_s2_per_m_rad.value,
        max_relative = 1e-6
    );
    approx::assert_relative_eq!(
        via_file.motor_time_constant_s.value,
        direct.motor_time_constant_s.value,
        max_relative = 1e-6
    );
    let nav = read_navlog(&text[..], "n").unwrap();
    assert_eq!(samples_from_navlog(&nav).len(), samples.len());
}

#[test]
fn estimator_comparison_on_a_navlog() {
    let (_, text) = flown_navlog(&Scenario::attitude_step(
        "pitch",
        0.15,
        2.0,
        3.0,
        SimConfig::realistic(5),
    ));
    let log = read_navlog(&text[..], "sim").unwrap();
    let cmp = compare_estimators(&log, &BankConfig::default(), 1.0).unwrap();
    println!("{cmp}");
    assert!(cmp.samples > 100);
    // The run's controller flew the high-pass gyro filter (the thesis' default), which the
    // accelerometer does not correct; during the pitch step the accelerometer reads the tilt
    // only as the drag builds with the speed, so the accelerometer-aided filters part from it
    // by up to the step itself (0.15 rad) on pitch, and by much less on roll.
    for rms in cmp.roll_rms_rad.iter().chain(&cmp.pitch_rms_rad) {
        assert!(rms.is_finite() && *rms < 0.15, "{cmp}");
    }
    assert!(cmp.roll_rms_rad.iter().all(|r| *r < 0.02), "{cmp}");
    // Compared with a log whose estimates are our complementary filter's own, that filter's
    // difference vanishes and the others' do not.
    let mut own = log.clone();
    let cfg = BankConfig::default();
    let mut f = [quad_sim::estimators::ComplementaryFilter::with_sample_period(
        cfg.complementary_tau_s,
        0.005,
    )
    .unwrap(); 2];
    for (k, s) in own.samples.iter_mut().enumerate() {
        let dt = if k == 0 {
            0.005
        } else {
            (s.time_s - log.samples[k - 1].time_s) as f32
        };
        let a = s.accel_m_s2.map(|v| v as f32);
        let t = quad_sim::estimators::AccelTilt::from_accel(a[0], a[1], a[2]).unwrap();
        s.estimate_rad[0] = f64::from(f[0].update(s.gyro_rad_s[0] as f32, t.roll_rad, dt).unwrap());
        s.estimate_rad[1] = f64::from(
            f[1].update(s.gyro_rad_s[1] as f32, t.pitch_rad, dt)
                .unwrap(),
        );
    }
    let cmp = compare_estimators(&own, &cfg, 1.0).unwrap();
    assert!(
        cmp.roll_rms_rad[0] < 1e-6 && cmp.pitch_rms_rad[0] < 1e-6,
        "{cmp}"
    );
    assert!(cmp.pitch_rms_rad[2] > 1e-4, "{cmp}");
}

#[test]
fn vertical_speed_comparison_reproduces_the_driver_regression() {
    // The simulated controller estimates the vertical speed as the driver does (3-point
    // regression over the sonar heights at 25 Hz), and logs its height as the sonar's: our
    // regression over the logged heights gives its `hv` back, through height steps.
    let (_, text) = flown_navlog(&Scenario::height_steps(SimConfig::realistic(7)));
    let log = read_navlog(&text[..], "steps").unwrap();
    let peak = log
        .samples
        .iter()
        .fold(0.0f64, |m, s| m.max(s.vertical_speed_m_s.abs()));
    assert!(peak > 0.2, "the steps move the drone: {peak} m/s");
    let cmp = compare_estimators(&log, &BankConfig::default(), 1.0).unwrap();
    // f32 arithmetic on both sides, and the log's heights in shortest round-trip form.
    assert!(cmp.vertical_speed_rms_m_s < 1e-3 * peak, "{cmp}");
}

#[test]
fn identification_refuses_what_it_cannot_fit() {
    let samples = synthetic_flight(20.0, false, 6);
    let config = IdentConfig::default();
    assert!(matches!(
        identify(&samples[..20], &config),
        Err(IdentError::TooFewSamples { .. })
    ));
    let mut nan = samples.clone();
    nan[100].gyro_rad_s[1] = f64::NAN;
    assert_eq!(
        identify(&nan, &config),
        Err(IdentError::NonFinite { sample: 100 })
    );
    let mut back = samples.clone();
    back[200].time_s = back[199].time_s;
    assert_eq!(
        identify(&back, &config),
        Err(IdentError::NonMonotonicTime { sample: 200 })
    );
    let bad = IdentConfig {
        tau_range_s: (0.5, 0.1),
        ..config
    };
    assert_eq!(
        identify(&samples, &bad),
        Err(IdentError::Config("tau_range_s"))
    );
    // A hover with constant commands excites nothing.
    let mut still = samples.clone();
    for s in &mut still {
        s.motor_command_rad_s = [3054.4; 4];
        s.accel_m_s2 = [0.0, 0.0, 9.81];
        s.gyro_rad_s = [0.0; 3];
        s.attitude_rad = [0.0; 3];
    }
    assert!(matches!(
        identify(&still, &config),
        Err(IdentError::NotExcited(_))
    ));
}
