//! Speed of the realistic closed loop (issues 7 and 16).
//!
//! - `closed_loop/realistic_hover_10s`: one realistic run of 10 simulated seconds (after the
//!   8 s take-off pre-roll, which is run but not counted) on one thread, 1 kHz RK4 plant with
//!   the default drag, 200 Hz sensors and FlightController, 25 Hz sonar, 30 Hz camera,
//!   recording off. Throughput is reported in elements per second where one element is one
//!   second of the scenario's own time: scenario seconds per wall second.
//! - `closed_loop/realistic_circle_20s`: the same for one circle lap (21 s).
//! - `closed_loop/realistic_circle_20s_drag_wind`: the circle lap in a wind (a 0.5 m/s
//!   constant and Dryden turbulence), drag on: the case of issue 16.
//! - `flight_controller/step`: one FlightController step on a realistic hover sample, ns.
//!
//! ```text
//! cargo bench -p quad-sim --bench closed_loop   # or: bash benches/closed_loop.sh (into docs/results.md)
//! ```

use core::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quad_sim::control::{FlightConfig, FlightController, ImuSample, PositionFix, SetPoints};
use quad_sim::sim::{GlobalFilter, Scenario, SimConfig, TurbulenceConfig, simulate};

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(20);
    let mut config = SimConfig::realistic(1);
    config.record_rate_hz = 0.0;
    let hover = Scenario::hover(config.clone(), 10.0);
    group.throughput(Throughput::Elements(hover.duration_s.round() as u64));
    group.bench_function("realistic_hover_10s", |b| {
        b.iter(|| simulate(black_box(&hover)).unwrap())
    });
    let circle = Scenario::circle(config.clone(), GlobalFilter::LowPass, 0.0, 1.0);
    group.throughput(Throughput::Elements(circle.duration_s.round() as u64));
    group.bench_function("realistic_circle_20s", |b| {
        b.iter(|| simulate(black_box(&circle)).unwrap())
    });
    let mut windy = config;
    windy.wind.constant_m_s = [0.5, 0.0, 0.0];
    windy.wind.turbulence = Some(TurbulenceConfig {
        altitude_m: 1.0,
        wind_speed_20ft_m_s: 2.0,
        airspeed_m_s: 1.0,
        heading_rad: 0.0,
    });
    let circle_wind = Scenario::circle(windy, GlobalFilter::LowPass, 0.0, 1.0);
    assert!(simulate(&circle_wind).unwrap().completed());
    group.throughput(Throughput::Elements(circle_wind.duration_s.round() as u64));
    group.bench_function("realistic_circle_20s_drag_wind", |b| {
        b.iter(|| simulate(black_box(&circle_wind)).unwrap())
    });
    group.finish();
}

fn flight_controller(c: &mut Criterion) {
    let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    let sample = ImuSample {
        gyro_rad_s: [1e-3, -2e-3, 5e-4],
        accel_g: [0.01, -0.01, 1.0],
        height_m: Some(1.0),
        dt_s: 0.005,
    };
    let sp = SetPoints {
        height_m: 1.0,
        position_m: Some([2.8, 2.9]),
        ..SetPoints::default()
    };
    // Take off and fly, so the step measured is a closed-loop one.
    for _ in 0..2000 {
        let _ = fc.step(&sample, &sp, Some(&PositionFix { x_m: 2.8, y_m: 2.9 }));
    }
    let mut group = c.benchmark_group("flight_controller");
    group.bench_function("step", |b| {
        b.iter(|| {
            fc.step(black_box(&sample), black_box(&sp), None)
                .map(|o| o.motor_pwm)
                .is_ok()
        })
    });
    group.bench_function("step_with_fix", |b| {
        let fix = PositionFix {
            x_m: 2.81,
            y_m: 2.9,
        };
        b.iter(|| {
            fc.step(black_box(&sample), black_box(&sp), Some(black_box(&fix)))
                .map(|o| o.motor_pwm)
                .is_ok()
        })
    });
    group.finish();
}

criterion_group!(benches, closed_loop, flight_controller);
criterion_main!(benches);
