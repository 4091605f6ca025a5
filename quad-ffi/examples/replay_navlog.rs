//! Checks the C driver loop against Rust: replays `examples/c/navlog.csv` through quad-control's
//! `FlightController` directly (no C API) and compares, sample by sample, with what
//! `examples/c/driver_loop` printed for the same log through `libquad_ffi.a`:
//!
//! ```text
//! examples/c/driver_loop examples/c/navlog.csv > driver_loop.out
//! cargo run --release -p quad-ffi --example replay_navlog -- examples/c/navlog.csv driver_loop.out
//! ```
//!
//! Mode and PWM counts must be equal and the 0..1 fractions equal bit for bit (the C program
//! prints them with `%.9g`, which round-trips a float) to `quad_ffi::fraction_of_pwm` of the
//! Rust PWM counts (the C output's fraction is the count's, so that the driver's `m * 511`
//! truncation sends exactly the count). The status is compared by class
//! (applied below 16, rejected from 16) and exactly where the log provokes one (a dropped fix,
//! a bad dt, a NaN sample). Build it in the same cargo invocation as the library the C program
//! links (`cargo build --release -p quad-ffi --lib --example replay_navlog`), so that both use
//! the same float functions. Exits non-zero on the first difference.

use std::process::ExitCode;

use quad_control::{
    FlightConfig, FlightController, FlightError, FlightMode, ImuSample, PositionFix, SetPoints,
};

/// One sample's result: index, status, mode, PWM counts, fraction bit patterns.
#[derive(Debug, PartialEq)]
struct Line {
    index: usize,
    status: i32,
    mode: i32,
    pwm: [u16; 4],
    motor_bits: [u32; 4],
}

fn mode_code(m: FlightMode) -> i32 {
    match m {
        FlightMode::MotorsOff => 0,
        FlightMode::TakeOff => 1,
        FlightMode::Flying => 2,
        FlightMode::Landing => 3,
        FlightMode::Failsafe => 4,
        _ => 255,
    }
}

/// The log through the FlightController with the C API's documented conversions (cm / 100,
/// dt as float). The flag says whether the status is exact (else only its class is known).
fn reference(log: &str) -> Result<Vec<(Line, bool)>, String> {
    let mut fc = FlightController::new(FlightConfig::ardrone()).map_err(|e| e.to_string())?;
    let mut lines = Vec::new();
    for row in log
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('t'))
    {
        let v: Vec<&str> = row.split(',').collect();
        if v.len() != 20 {
            return Err(format!("row with {} fields: {row}", v.len()));
        }
        let f = |i: usize| {
            v[i].parse::<f32>()
                .map_err(|e| format!("field {i} of {row}: {e}"))
        };
        let dt_s = v[1]
            .parse::<f64>()
            .map_err(|e| format!("dt of {row}: {e}"))? as f32;
        let sample = ImuSample {
            accel_g: [f(2)?, f(3)?, f(4)?],
            gyro_rad_s: [f(5)?, f(6)?, f(7)?],
            height_m: (f(9)? != 0.0).then_some(f(8)? / 100.0),
            dt_s,
        };
        let setpoints = SetPoints {
            pitch_rad: f(10)?,
            roll_rad: f(11)?,
            yaw_rad: f(12)?,
            height_m: f(13)? / 100.0,
            position_m: if f(14)? != 0.0 {
                Some([f(15)?, f(16)?])
            } else {
                None
            },
        };
        let fix = if f(17)? != 0.0 {
            Some(PositionFix {
                x_m: f(18)?,
                y_m: f(19)?,
            })
        } else {
            None
        };
        let (status, out, exact) = match fc.step(&sample, &setpoints, fix.as_ref()) {
            Ok(out) if out.fix_rejected => (2, out, true),
            Ok(out) => (0, out, false),
            Err(r) => match r.error {
                FlightError::DtOutOfRange => (19, r.output, true),
                FlightError::NonFiniteSample => (18, r.output, true),
                _ => (16, r.output, false),
            },
        };
        lines.push((
            Line {
                index: lines.len(),
                status,
                mode: mode_code(out.mode),
                pwm: out.motor_pwm,
                motor_bits: out
                    .motor_pwm
                    .map(|p| quad_ffi::fraction_of_pwm(p).to_bits()),
            },
            exact,
        ));
    }
    Ok(lines)
}

/// The driver loop's sample lines.
fn parse_c_output(text: &str) -> Result<Vec<Line>, String> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            if f.len() != 11 {
                return Err(format!("line with {} fields: {l}", f.len()));
            }
            let int = |i: usize| {
                f[i].parse::<i64>()
                    .map_err(|e| format!("field {i} of {l}: {e}"))
            };
            let bits = |i: usize| {
                f[i].parse::<f32>()
                    .map(f32::to_bits)
                    .map_err(|e| format!("field {i} of {l}: {e}"))
            };
            Ok(Line {
                index: usize::try_from(int(0)?).map_err(|e| e.to_string())?,
                status: int(1)? as i32,
                mode: int(2)? as i32,
                pwm: [
                    int(3)? as u16,
                    int(4)? as u16,
                    int(5)? as u16,
                    int(6)? as u16,
                ],
                motor_bits: [bits(7)?, bits(8)?, bits(9)?, bits(10)?],
            })
        })
        .collect()
}

fn run(log_path: &str, c_path: &str) -> Result<usize, String> {
    let log = std::fs::read_to_string(log_path).map_err(|e| format!("{log_path}: {e}"))?;
    let c_text = std::fs::read_to_string(c_path).map_err(|e| format!("{c_path}: {e}"))?;
    let rust = reference(&log)?;
    let c = parse_c_output(&c_text)?;
    if c.len() != rust.len() {
        return Err(format!(
            "C printed {} samples, the log has {}",
            c.len(),
            rust.len()
        ));
    }
    for (c, (r, exact)) in c.iter().zip(&rust) {
        let same = (c.index, c.mode, c.pwm, c.motor_bits) == (r.index, r.mode, r.pwm, r.motor_bits)
            && if *exact {
                c.status == r.status
            } else {
                (c.status >= 16) == (r.status >= 16)
            };
        if !same {
            return Err(format!("sample {}: C {c:?}, Rust {r:?}", r.index));
        }
    }
    Ok(rust.len())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let [_, log, c_out] = args.as_slice() else {
        eprintln!("usage: replay_navlog NAVLOG.csv DRIVER_LOOP_OUTPUT");
        return ExitCode::from(2);
    };
    match run(log, c_out) {
        Ok(n) => {
            println!(
                "driver loop equals the Rust FlightController: {n} samples, modes, PWM and fractions bit for bit"
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("replay_navlog: MISMATCH: {e}");
            ExitCode::FAILURE
        }
    }
}
