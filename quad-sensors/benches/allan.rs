//! Overlapping Allan deviation, octave grid, one hour of 200 Hz samples (720,000).
//!
//! Run: `cargo bench -p quad-sensors --bench allan`.

use core::hint::black_box;
use criterion::{Criterion, criterion_group, criterion_main};
use quad_sensors::{AllanDeviation, Gyro, GyroConfig, TauGrid};

fn one_hour_of_gyro() -> Vec<f64> {
    let mut gyro = Gyro::new(GyroConfig::thesis(), 2012).expect("thesis preset is valid");
    (0..720_000)
        .map(|k| {
            let r = gyro
                .sample(k as f64 / 200.0, [0.0; 3])
                .expect("finite input")
                .value()
                .expect("due at 200 Hz");
            f64::from(r[1])
        })
        .collect()
}

fn bench_allan(c: &mut Criterion) {
    let y = one_hour_of_gyro();
    let mut scratch = vec![0.0; y.len() + 1];
    c.bench_function("allan_octave_720k", |b| {
        b.iter(|| {
            AllanDeviation::compute(black_box(&y), 200.0, TauGrid::Octave, &mut scratch)
                .expect("valid input")
        })
    });
    c.bench_function("allan_decade10_720k", |b| {
        b.iter(|| {
            AllanDeviation::compute(
                black_box(&y),
                200.0,
                TauGrid::Decade {
                    points_per_decade: 10,
                },
                &mut scratch,
            )
            .expect("valid input")
        })
    });
}

criterion_group!(benches, bench_allan);
criterion_main!(benches);
