//! Cost of one step of each estimator (the firmware runs the local ones at 200 Hz).
//! Run: `cargo bench -p quad-estimators`.

use core::hint::black_box;
use criterion::{Criterion, criterion_group, criterion_main};
use quad_estimators::*;

fn benches(c: &mut Criterion) {
    let dt = 0.005_f32;
    let mut hp = HighPassGyroIntegrator::with_sample_period(0.5, dt).unwrap();
    c.bench_function("high_pass_step", |b| {
        b.iter(|| hp.step(black_box(0.01)).unwrap())
    });
    let mut cf = ComplementaryFilter::with_sample_period(0.5, dt).unwrap();
    c.bench_function("complementary_step", |b| {
        b.iter(|| cf.step(black_box(0.01), black_box(0.1)).unwrap())
    });
    let mut cv = ComplementaryFilter::new(0.5).unwrap();
    c.bench_function("complementary_update_per_call_dt", |b| {
        b.iter(|| {
            cv.update(black_box(0.01), black_box(0.1), black_box(0.0051))
                .unwrap()
        })
    });
    let mut kf = AngleBiasKalman::with_sample_period(AngleBiasKalmanConfig::default(), dt).unwrap();
    c.bench_function("angle_bias_kalman_step", |b| {
        b.iter(|| kf.step(black_box(0.01), black_box(0.1)).unwrap())
    });
    let mut ad = ArDroneKalman::new(ArDroneKalmanConfig::default()).unwrap();
    c.bench_function("ardrone_kalman_update", |b| {
        b.iter(|| ad.update(black_box(0.01), black_box(0.1), dt).unwrap())
    });
    c.bench_function("accel_tilt", |b| {
        b.iter(|| {
            AccelTilt::from_accel(black_box(0.05), black_box(-0.02), black_box(0.99)).unwrap()
        })
    });
    let mut rd = RegressionDerivative::<3>::new(0.04).unwrap();
    c.bench_function("regression_derivative_n3", |b| {
        b.iter(|| rd.update(black_box(0.8)).unwrap())
    });
    let mut pk =
        PositionKalman::with_sample_period(PositionKalmanConfig::default(), 1.0 / 30.0).unwrap();
    c.bench_function("position_kalman_step", |b| {
        b.iter(|| pk.step(black_box(2.0), black_box(0.1)).unwrap())
    });
    let mut pc = PositionComplementaryFilter::with_sample_period(
        PositionComplementaryConfig::default(),
        1.0 / 30.0,
    )
    .unwrap();
    c.bench_function("position_complementary_step", |b| {
        b.iter(|| pc.step(black_box(2.0), black_box(0.1)).unwrap())
    });
}

criterion_group!(estimators, benches);
criterion_main!(estimators);
