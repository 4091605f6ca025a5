//! Cost of one step of each estimator (the firmware runs the local ones at 200 Hz), the
//! model-based ones of chapter 7 included. Run: `bash quad-estimators/benches/estimators.sh`
//! (writes docs/results.md, section `estimator-steps`), or `cargo bench -p quad-estimators`.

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
    model_based(c);
}

/// The model-based estimators, on a sample of a hover with a little rotation, so that every
/// term of their models is exercised.
fn model_based(c: &mut Criterion) {
    let dt = 0.005_f32;
    let mut dv = DragVelocityFilter::new(DragVelocityConfig::default()).unwrap();
    let drag = DragSample {
        accel_m_s2: [-0.1, 0.05, 9.81],
        roll_pitch_rad: [0.02, 0.03],
        body_rate_rad_s: [0.01, -0.02, 0.005],
        vertical_speed_m_s: 0.01,
        rotor_speed_sum_rad_s: 4.0 * 3054.4,
        dt_s: dt,
    };
    c.bench_function("drag_velocity_update", |b| {
        b.iter(|| dv.update(black_box(&drag)).unwrap())
    });
    let mut wp = WindPositionFilter::new(WindPositionConfig::default()).unwrap();
    c.bench_function("wind_position_predict_and_correct", |b| {
        b.iter(|| {
            wp.predict(black_box([0.2, -0.1]), dt).unwrap();
            wp.correct(black_box([0.001, 0.0])).unwrap()
        })
    });
    let torque = TorqueAttitudeSample {
        angular_acceleration_rad_s2: [0.5, -0.2],
        gyro_rad_s: [0.01, -0.005],
        accel_angle_rad: Some([0.02, 0.03]),
        drag: Some(DragReading {
            accel_xy_m_s2: [0.05, -0.1],
            drag_rate_per_s: 0.46,
        }),
        dt_s: dt,
    };
    let mut tk = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default()).unwrap();
    c.bench_function("torque_attitude_kalman_update_with_drag", |b| {
        b.iter(|| tk.update(black_box(&torque)).unwrap())
    });
    let plain = TorqueAttitudeSample {
        drag: None,
        ..torque
    };
    let mut tp = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default()).unwrap();
    c.bench_function("torque_attitude_kalman_update", |b| {
        b.iter(|| tp.update(black_box(&plain)).unwrap())
    });
    let mut tc = TorqueAttitudeComplementary::new(0.02, 1.0, 4.0).unwrap();
    c.bench_function("torque_attitude_complementary_update", |b| {
        b.iter(|| tc.update(black_box(&plain)).unwrap())
    });
}

criterion_group!(estimators, benches);
criterion_main!(estimators);
