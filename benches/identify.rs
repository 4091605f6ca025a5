//! Speed of the identification from a flight log (issue 16): `identify` on the 60 s excitation
//! flight (`quad_sim::ident::excitation_scenario`, realistic simulator, one sample per 5 ms
//! control step), the log read from the driver's navlog format first (outside the timing).
//!
//! ```text
//! cargo bench -p quad-sim --bench identify   # or: bash benches/identify.sh (into docs/results.md)
//! ```

use core::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use quad_sim::ident::{IdentConfig, excitation_scenario, identify, read_ident_csv};
use quad_sim::sim::{CsvFormat, Models, SimConfig, simulate_with};

fn identification(c: &mut Criterion) {
    let mut models = Models::experiments();
    models.vehicle.motor_time_constant_s = Some(0.03);
    let run = simulate_with(
        &excitation_scenario(SimConfig::realistic(1), 60.0, 1),
        &models,
    )
    .expect("the excitation flight runs");
    let mut text = Vec::new();
    run.write_csv_format(&mut text, CsvFormat::DriverNavlog)
        .expect("writing to memory");
    let samples = read_ident_csv(&text[..]).expect("the navlog reads back");
    let config = IdentConfig::default();
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    group.bench_function("excitation_60s", |b| {
        b.iter(|| identify(black_box(&samples), &config).expect("identifiable"))
    });
    group.bench_function("read_navlog_60s", |b| {
        b.iter(|| read_ident_csv(black_box(&text[..])).expect("reads"))
    });
    group.finish();
}

criterion_group!(benches, identification);
criterion_main!(benches);
