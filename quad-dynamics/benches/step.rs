//! Cost of one RK4 step and one derivative evaluation of the AR.Drone model.
//! Run with `cargo bench -p quad-dynamics`.

use core::hint::black_box;
use criterion::{Criterion, criterion_group, criterion_main};
use quad_dynamics::{ArDrone, Input, Model};

fn bench(c: &mut Criterion) {
    let model = Model::new(ArDrone::thesis()).expect("thesis parameters are valid");
    let w = model.hover_state().motor_speed_rad_s[0];
    let input = Input::MotorSpeedRadS([w, w, 1.01 * w, 1.01 * w]);
    let state = model.hover_state();
    c.bench_function("rk4_step", |b| {
        b.iter(|| model.step(black_box(&state), black_box(&input), black_box(1e-3)))
    });
    c.bench_function("derivative", |b| {
        b.iter(|| model.derivative(black_box(&state), black_box(&input)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
