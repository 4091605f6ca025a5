//! A driver for counting the instructions of `FlightController::step` with callgrind, the
//! counterpart of `benches/reference_step.c` (same samples, same set points, no position fix).
//!
//! ```text
//! cargo build --release -p quad-control --example step_count
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/step_count high_pass 10000
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/step_count high_pass 20000
//! ```
//!
//! Instructions per step = (total of the second run - total of the first) / 10000. The first
//! argument is `high_pass`, `complementary`, `kalman` or `driver_kalman`; the wall time per
//! step of the counted loop goes to standard error, as the C reference prints its own.
use core::hint::black_box;

use quad_control::{AttitudeEstimator, FlightConfig, FlightController, ImuSample, SetPoints};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "high_pass".into());
    let n: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let attitude_estimator = match name.as_str() {
        "complementary" => AttitudeEstimator::Complementary {
            time_constant_s: 0.5,
        },
        "kalman" => AttitudeEstimator::Kalman(Default::default()),
        "driver_kalman" => AttitudeEstimator::DriverKalman(Default::default()),
        _ => AttitudeEstimator::HighPass {
            time_constant_s: 2.0,
        },
    };
    let config = {
        let mut c = FlightConfig::ardrone();
        c.attitude_estimator = attitude_estimator;
        c
    };
    let mut fc = FlightController::new(config).expect("valid configuration");
    let samples: [ImuSample; 64] = core::array::from_fn(|k| {
        let t = k as f32 * 0.005;
        ImuSample {
            gyro_rad_s: [0.01 * (3.0 * t).sin(), -0.02 * (2.0 * t).cos(), 0.003],
            accel_g: [0.01, -0.005, 1.0],
            height_m: (k % 8 == 0).then_some(1.0),
            dt_s: 0.005,
        }
    });
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    // Take off and reach the flying mode outside the counted difference (same in both runs).
    for k in 0..400 {
        let _ = fc.step(&samples[k % 64], &sp, None);
    }
    let mut sum = 0u32;
    let start = std::time::Instant::now();
    for k in 0..n as usize {
        // The output is read where the step wrote it (as the C reference reads its `out`).
        if let Ok(out) = &fc.step(black_box(&samples[k % 64]), black_box(&sp), None) {
            sum = sum.wrapping_add(u32::from(out.motor_pwm[0]));
            black_box(out);
        }
    }
    // The wall time of the counted loop, as the C reference prints its own.
    let ns = start.elapsed().as_secs_f64() * 1e9 / f64::from(n.max(1));
    eprintln!("{ns:.1} ns/step");
    println!("{name}: {:?} sum {sum}", fc.mode());
}
