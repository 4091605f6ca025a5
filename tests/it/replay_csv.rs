//! The flight log and its CSV form: round trips, interpolation, and bad input that must give a
//! clear error naming the row and the column.

use approx::assert_relative_eq;
use proptest::prelude::*;
use quad_sim::replay::{
    CsvError, FlightLog, FlightSample, LogError, ReplayOptions, html_string, read_csv,
    read_csv_file, write_csv,
};

const HEADER: &str = "time_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad";

fn read(text: &str) -> Result<FlightLog, CsvError> {
    read_csv(text.as_bytes(), "test")
}

/// A valid log: times from strictly positive steps, bounded values, optional parts at random.
fn arb_log() -> impl Strategy<Value = FlightLog> {
    let sample = (
        1e-6f64..10.0,
        prop::array::uniform3(-100.0f64..100.0),
        prop::array::uniform3(-10.0f64..10.0),
        prop::option::of(prop::array::uniform3(-100.0f64..100.0)),
        prop::option::of(prop::array::uniform3(-100.0f64..100.0)),
        prop::option::of(prop::array::uniform4(0.0f64..=1.0)),
    );
    (-1e3f64..1e3, prop::collection::vec(sample, 1..40)).prop_map(|(t0, parts)| {
        let mut log = FlightLog::new("arb");
        let mut t = t0;
        for (dt, p, a, r, c, m) in parts {
            t += dt;
            let mut s = FlightSample::new(t, p, a);
            s.reference_m = r;
            s.camera_fix_m = c;
            s.motor_commands = m;
            // Rounding can make t + dt == t for tiny dt at large t: skip such a sample.
            let _ = log.push(s);
        }
        log
    })
}

proptest! {
    #[test]
    fn csv_round_trip_is_exact(log in arb_log()) {
        let mut bytes = Vec::new();
        write_csv(&log, &mut bytes).unwrap();
        let back = read_csv(&bytes[..], "arb").unwrap();
        prop_assert_eq!(back, log);
    }

    #[test]
    fn state_at_a_sample_time_is_that_sample(log in arb_log(), pick in 0usize..40) {
        let s = log.samples[pick % log.samples.len()];
        let got = log.state_at(s.time_s).unwrap();
        // Exact at the sample itself (interpolation weight 0 or the sample is an end).
        prop_assert_eq!(got.position_m, s.position_m);
        prop_assert_eq!(got.reference_m, s.reference_m);
        prop_assert_eq!(got.motor_commands, s.motor_commands);
        for i in 0..3 {
            prop_assert_eq!(got.attitude_rad[i], s.attitude_rad[i]);
        }
    }

    #[test]
    fn state_between_samples_lies_between_them(log in arb_log(), w in 0.0f64..1.0) {
        prop_assume!(log.samples.len() >= 2);
        let (a, b) = (log.samples[0], log.samples[1]);
        let t = a.time_s + w * (b.time_s - a.time_s);
        let got = log.state_at(t).unwrap();
        for i in 0..3 {
            let (lo, hi) = (a.position_m[i].min(b.position_m[i]), a.position_m[i].max(b.position_m[i]));
            // 1e-9 m: rounding of the weight and of x + (y - x) w at magnitudes up to 100 m.
            prop_assert!(got.position_m[i] >= lo - 1e-9 && got.position_m[i] <= hi + 1e-9);
        }
    }
}

#[test]
fn reads_optional_groups_any_order_comments_crlf_and_extra_columns() {
    let text = "# logged by hand\r\n\
                yaw_rad,time_s,x_m,extra,y_m,z_m,roll_rad,pitch_rad,cam_x_m,cam_y_m,cam_z_m,motor0,motor1,motor2,motor3\r\n\
                0.1, 0.0, 1, 99, 2, 3, 0.01, 0.02, , , , 0.5, 0.5, 0.5, 0.5\r\n\
                \r\n\
                # a comment between rows\r\n\
                0.2, 0.5, 1, 99, 2, 3, 0.01, 0.02, 1.1, 2.1, 2.9, 0, 1, 0.25, 0.75\r\n";
    let log = read(text).unwrap();
    assert_eq!(log.samples.len(), 2);
    let s = log.samples[1];
    assert_eq!(s.time_s, 0.5);
    assert_eq!(s.position_m, [1.0, 2.0, 3.0]);
    assert_eq!(s.attitude_rad, [0.01, 0.02, 0.2]);
    assert_eq!(log.samples[0].camera_fix_m, None);
    assert_eq!(s.camera_fix_m, Some([1.1, 2.1, 2.9]));
    assert_eq!(s.motor_commands, Some([0.0, 1.0, 0.25, 0.75]));
    assert_eq!(s.reference_m, None);
}

#[test]
fn missing_required_columns_are_named() {
    for missing in [
        "time_s",
        "x_m",
        "y_m",
        "z_m",
        "roll_rad",
        "pitch_rad",
        "yaw_rad",
    ] {
        let header: Vec<&str> = HEADER.split(',').filter(|c| *c != missing).collect();
        let text = format!(
            "{}\n{}\n",
            header.join(","),
            vec!["0"; header.len()].join(",")
        );
        let err = read(&text).unwrap_err();
        assert!(
            matches!(err, CsvError::MissingColumn { row: 1, column } if column == missing),
            "{missing}: {err:?}"
        );
        assert_eq!(
            err.to_string(),
            format!("header (row 1): missing column `{missing}`")
        );
    }
    // The header's own line is named, after comment lines and a byte-order mark.
    let err = read(
        "\u{feff}# exported\n# by hand\ntime_s,x_m,y_m,roll_rad,pitch_rad,yaw_rad\n0,0,0,0,0,0\n",
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            CsvError::MissingColumn {
                row: 3,
                column: "z_m"
            }
        ),
        "{err:?}"
    );
    assert_eq!(err.to_string(), "header (row 3): missing column `z_m`");
    // A byte-order mark before the header itself is not part of the first column's name.
    let log = read(&format!("\u{feff}{HEADER}\n0,0,0,1,0,0,0\n")).unwrap();
    assert_eq!(log.samples[0].position_m, [0.0, 0.0, 1.0]);
}

#[test]
fn a_partial_optional_group_is_an_error() {
    let err = read(&format!("{HEADER},ref_x_m,ref_y_m\n0,0,0,0,0,0,0,1,1\n")).unwrap_err();
    assert!(
        matches!(
            err,
            CsvError::MissingColumn {
                row: 1,
                column: "ref_z_m"
            }
        ),
        "{err:?}"
    );
    let err = read(&format!(
        "{HEADER},motor0,motor1,motor3\n0,0,0,0,0,0,0,1,1,1\n"
    ))
    .unwrap_err();
    assert!(
        matches!(
            err,
            CsvError::MissingColumn {
                row: 1,
                column: "motor2"
            }
        ),
        "{err:?}"
    );
    // A row with part of a group filled names the empty cell.
    let err = read(&format!(
        "{HEADER},cam_x_m,cam_y_m,cam_z_m\n0,0,0,0,0,0,0,1,,1\n"
    ))
    .unwrap_err();
    assert!(
        matches!(
            err,
            CsvError::EmptyCell {
                row: 2,
                column: "cam_y_m"
            }
        ),
        "{err:?}"
    );
    assert_eq!(err.to_string(), "row 2, column `cam_y_m`: empty cell");
}

#[test]
fn non_monotonic_time_names_the_row() {
    // Equal time on line 4 (a comment on line 2 counts as a line).
    let text = format!("{HEADER}\n# comment\n0.0,0,0,0,0,0,0\n0.0,0,0,0,0,0,0\n");
    let err = read(&text).unwrap_err();
    assert!(
        matches!(err, CsvError::NonMonotonicTime { row: 4, previous_s, time_s } if previous_s == 0.0 && time_s == 0.0),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .starts_with("row 4, column `time_s`: time 0 s does not come after")
    );
    // Going backwards.
    let text = format!("{HEADER}\n0.0,0,0,0,0,0,0\n0.2,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n");
    assert!(matches!(
        read(&text).unwrap_err(),
        CsvError::NonMonotonicTime { row: 4, .. }
    ));
}

#[test]
fn non_finite_values_name_row_and_column() {
    for (cell, col, name) in [
        ("NaN", 2, "y_m"),
        ("inf", 0, "time_s"),
        ("-inf", 6, "yaw_rad"),
    ] {
        let mut fields = ["0"; 7];
        fields[col] = cell;
        let text = format!("{HEADER}\n0.5,0,0,0,0,0,0\n{}\n", fields.join(","));
        let err = read(&text).unwrap_err();
        assert!(
            matches!(err, CsvError::NonFinite { row: 3, column, value } if column == name && !value.is_finite()),
            "{cell}: {err:?}"
        );
        assert!(
            err.to_string()
                .starts_with(&format!("row 3, column `{name}`: value"))
        );
    }
    // In an optional column too.
    let err = read(&format!(
        "{HEADER},ref_x_m,ref_y_m,ref_z_m\n0,0,0,0,0,0,0,1,NaN,1\n"
    ))
    .unwrap_err();
    assert!(
        matches!(
            err,
            CsvError::NonFinite {
                row: 2,
                column: "ref_y_m",
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn other_bad_cells_and_shapes() {
    let err = read(&format!("{HEADER}\n0,0,zero,0,0,0,0\n")).unwrap_err();
    assert!(matches!(&err, CsvError::BadNumber { row: 2, column: "y_m", text } if text == "zero"));
    assert_eq!(
        err.to_string(),
        "row 2, column `y_m`: `zero` is not a number"
    );
    let err = read(&format!("{HEADER}\n0,0,0,0,0,0\n")).unwrap_err();
    assert!(matches!(
        err,
        CsvError::FieldCount {
            row: 2,
            expected: 7,
            found: 6
        }
    ));
    let err = read(&format!("{HEADER}\n0,0,,0,0,0,0\n")).unwrap_err();
    assert!(matches!(
        err,
        CsvError::EmptyCell {
            row: 2,
            column: "y_m"
        }
    ));
    let err = read(&format!(
        "{HEADER},motor0,motor1,motor2,motor3\n0,0,0,0,0,0,0,0.5,0.5,1.5,0.5\n"
    ))
    .unwrap_err();
    assert!(
        matches!(err, CsvError::OutOfRange { row: 2, column: "motor2", value } if value == 1.5)
    );
    assert_eq!(
        err.to_string(),
        "row 2, column `motor2`: motor command 1.5 is outside 0..=1"
    );
    assert!(
        matches!(read(&format!("# c\n{HEADER},x_m\n")).unwrap_err(), CsvError::DuplicateColumn { row: 2, column } if column == "x_m")
    );
    assert!(matches!(read("").unwrap_err(), CsvError::NoHeader));
    assert!(matches!(
        read("# only a comment\n\n").unwrap_err(),
        CsvError::NoHeader
    ));
    assert!(matches!(
        read(&format!("{HEADER}\n")).unwrap_err(),
        CsvError::NoSamples
    ));
}

#[test]
fn log_rules_in_memory() {
    let mut log = FlightLog::new("x");
    assert_eq!(log.validate(), Err(LogError::Empty));
    log.push(FlightSample::new(0.0, [0.0; 3], [0.0; 3]))
        .unwrap();
    let mut s = FlightSample::new(1.0, [0.0; 3], [0.0; 3]);
    s.motor_commands = Some([0.0, 0.0, -0.1, 0.0]);
    assert_eq!(
        log.push(s),
        Err(LogError::MotorCommandOutOfRange {
            sample: 1,
            field: "motor2",
            value: -0.1
        })
    );
    assert_eq!(log.samples.len(), 1, "a refused sample is not added");
    // The writer refuses an invalid log (fields are public, so it can be built).
    log.samples
        .push(FlightSample::new(-1.0, [0.0; 3], [0.0; 3]));
    let err = write_csv(&log, Vec::new()).unwrap_err();
    assert!(matches!(
        err,
        CsvError::InvalidLog(LogError::NonMonotonicTime { sample: 1, .. })
    ));
}

#[test]
fn state_at_holds_the_ends_and_turns_the_short_way() {
    let log = FlightLog {
        name: "yaw".into(),
        samples: vec![
            FlightSample::new(1.0, [0.0, 0.0, 1.0], [0.0, 0.0, -3.0]),
            FlightSample::new(2.0, [1.0, 0.0, 1.0], [0.0, 0.0, 3.0]),
        ],
    };
    assert_eq!(log.state_at(0.0).unwrap().position_m, [0.0, 0.0, 1.0]);
    assert_eq!(log.state_at(5.0).unwrap().position_m, [1.0, 0.0, 1.0]);
    assert_eq!(log.state_at(f64::NAN).unwrap().position_m, [0.0, 0.0, 1.0]);
    let mid = log.state_at(1.5).unwrap();
    assert_relative_eq!(mid.position_m[0], 0.5, epsilon = 1e-12);
    // -3 to 3 rad the short way is through -pi: halfway is -3 - (2 pi - 6) / 2.
    assert_relative_eq!(
        mid.attitude_rad[2],
        -3.0 - 0.5 * (2.0 * core::f64::consts::PI - 6.0),
        epsilon = 1e-12
    );
}

#[test]
fn committed_sample_log_is_small_and_complete() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/data/sample_flight.csv"
    );
    let size = std::fs::metadata(path).unwrap().len();
    assert!(size < 200_000, "sample log is {size} bytes");
    let log = read_csv_file(path).unwrap();
    assert_eq!(log.name, "sample_flight");
    assert!(log.samples.len() > 100);
    assert!(log.samples.iter().any(|s| s.camera_fix_m.is_some()));
    assert!(
        log.samples
            .iter()
            .all(|s| s.reference_m.is_some() && s.motor_commands.is_some())
    );
}

#[test]
fn names_cannot_break_out_of_the_page() {
    let mut log = FlightLog::new("a</script><script>alert(1)</script>&\"");
    log.push(FlightSample::new(0.0, [0.0; 3], [0.0; 3]))
        .unwrap();
    let options = ReplayOptions {
        title: "<b>title</b>".into(),
        ..ReplayOptions::default()
    };
    let html = html_string(&[&log], &options).unwrap();
    assert!(!html.contains("alert(1)</script>"));
    assert!(!html.contains("<b>title"));
    assert!(html.contains("&lt;b&gt;title&lt;/b&gt;"));
    // Exactly the three script elements of the page.
    assert_eq!(html.matches("</script>").count(), 3);
}

/// The page's inline data is valid JSON whatever finite values a log holds (huge ones included:
/// JSON has no `inf`), and it carries the samples at 1e-6 resolution.
#[test]
fn page_data_is_valid_json_for_any_finite_values() {
    let mut log = FlightLog::new("extremes");
    log.push(FlightSample::new(0.0, [1e305, -1e305, 1.0], [0.0; 3]))
        .unwrap();
    log.push(FlightSample::new(
        1.0,
        [0.1234567, 5e-7, 1.0],
        [-0.0, 0.0, 3.0],
    ))
    .unwrap();
    let options = ReplayOptions {
        // A fitted view of such a box is out of range; an explicit one is not.
        camera: Some(quad_sim::replay::OrbitCamera {
            target_m: [0.0, 0.0, 1.0],
            azimuth_rad: 0.0,
            elevation_rad: 0.5,
            distance_m: 5.0,
            fov_y_rad: 0.8,
        }),
        ..ReplayOptions::default()
    };
    let html = html_string(&[&log], &options).unwrap();
    let start = html.find("id=\"flight-data\">").unwrap() + "id=\"flight-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).expect("valid JSON");
    let p = &data["flights"][0]["p"];
    assert_eq!(p[0].as_f64(), Some(1e305));
    assert_eq!(p[1].as_f64(), Some(-1e305));
    assert_eq!(p[3].as_f64(), Some(0.123457));
    assert_eq!(p[4].as_f64(), Some(1e-6));
}
