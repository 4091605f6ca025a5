//! Criterion benchmark of one `FlightController::step` in flight, for each attitude estimator
//! (the low-pass position filter, a fix every 8th sample as at 25 Hz, as in the thesis).
//!
//! Run: `bash quad-control/benches/step.sh` (writes the figures to docs/results.md), or
//! `cargo bench -p quad-control --bench step`.
use core::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use quad_control::{
    AttitudeEstimator, FlightConfig, FlightController, FlightMode, ImuSample, PositionFix,
    SetPoints,
};

fn flying(attitude_estimator: AttitudeEstimator) -> FlightController {
    let config = {
        let mut c = FlightConfig::ardrone();
        c.attitude_estimator = attitude_estimator;
        c
    };
    let mut fc = FlightController::new(config).unwrap();
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    for k in 0..400u32 {
        let s = sample(k);
        let _ = fc.step(&s, &sp, None);
    }
    assert_eq!(fc.mode(), FlightMode::Flying);
    fc
}

fn sample(k: u32) -> ImuSample {
    // Small, varying readings so that no branch is constant-folded away.
    let t = k as f32 * 0.005;
    ImuSample {
        gyro_rad_s: [0.01 * (3.0 * t).sin(), -0.02 * (2.0 * t).cos(), 0.003],
        accel_g: [0.01, -0.005, 1.0],
        height_m: (k.is_multiple_of(8)).then_some(1.0 + 0.01 * (0.5 * t).sin()),
        dt_s: 0.005,
    }
}

fn bench(c: &mut Criterion) {
    let estimators = [
        (
            "high_pass",
            AttitudeEstimator::HighPass {
                time_constant_s: 2.0,
            },
        ),
        (
            "complementary",
            AttitudeEstimator::Complementary {
                time_constant_s: 0.5,
            },
        ),
        ("kalman", AttitudeEstimator::Kalman(Default::default())),
        (
            "driver_kalman",
            AttitudeEstimator::DriverKalman(Default::default()),
        ),
    ];
    let samples: [ImuSample; 8] = core::array::from_fn(|k| sample(k as u32));
    let fix = PositionFix {
        x_m: 0.02,
        y_m: -0.01,
    };
    let sp = SetPoints {
        height_m: 1.0,
        position_m: Some([0.0, 0.0]),
        ..SetPoints::default()
    };
    let mut group = c.benchmark_group("flight_controller_step");
    for (name, est) in estimators {
        let mut fc = flying(est);
        let mut k = 0usize;
        group.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % 8;
                let f = (k == 4).then_some(&fix);
                let r = fc.step(black_box(&samples[k]), black_box(&sp), f);
                black_box(&r);
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
