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
//! - `monte_carlo/thesis_batches_all_cores`: the thesis example's Monte Carlo batches
//!   (`monte_carlo_flights`: per seed a realistic 10 s hover and a circle lap, drag on,
//!   recording at 20 Hz) over 16 seeds on all cores; `..._one_thread` the same on one thread,
//!   to show how well the batches use the cores. Elements: scenario seconds of all the runs.
//! - `flight_controller/step`: one FlightController step on a realistic hover sample, ns.
//!
//! ```text
//! cargo bench -p quad-sim --bench closed_loop   # or: bash benches/closed_loop.sh (into docs/results.md)
//! ```
//!
//! For a profiler, `CLOSED_LOOP_PROFILE_RUNS=N` runs the windy circle lap N times and nothing
//! else (instruction counts then compare two builds run for run, whatever else the machine
//! does): `CLOSED_LOOP_PROFILE_RUNS=3 valgrind --tool=callgrind target/release/deps/closed_loop-*`.

use core::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group};
use quad_sim::control::{FlightConfig, FlightController, ImuSample, PositionFix, SetPoints};
use quad_sim::sim::{
    GlobalFilter, Scenario, SimConfig, TurbulenceConfig, monte_carlo_flights, simulate,
};

/// The configuration of the closed-loop benchmarks: realistic, recording off.
fn bench_config(seed: u64) -> SimConfig {
    let mut config = SimConfig::realistic(seed);
    config.record_rate_hz = 0.0;
    config
}

/// The circle lap in a 0.5 m/s constant wind with Dryden turbulence, drag on.
fn windy_circle() -> Scenario {
    let mut windy = bench_config(1);
    windy.wind.constant_m_s = [0.5, 0.0, 0.0];
    windy.wind.turbulence = Some(TurbulenceConfig {
        altitude_m: 1.0,
        wind_speed_20ft_m_s: 2.0,
        airspeed_m_s: 1.0,
        heading_rad: 0.0,
    });
    Scenario::circle(windy, GlobalFilter::LowPass, 0.0, 1.0)
}

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(20);
    let config = bench_config(1);
    let hover = Scenario::hover(config.clone(), 10.0);
    group.throughput(Throughput::Elements(hover.duration_s.round() as u64));
    group.bench_function("realistic_hover_10s", |b| {
        b.iter(|| simulate(black_box(&hover)).unwrap())
    });
    let circle = Scenario::circle(config, GlobalFilter::LowPass, 0.0, 1.0);
    group.throughput(Throughput::Elements(circle.duration_s.round() as u64));
    group.bench_function("realistic_circle_20s", |b| {
        b.iter(|| simulate(black_box(&circle)).unwrap())
    });
    let circle_wind = windy_circle();
    assert!(simulate(&circle_wind).unwrap().completed());
    group.throughput(Throughput::Elements(circle_wind.duration_s.round() as u64));
    group.bench_function("realistic_circle_20s_drag_wind", |b| {
        b.iter(|| simulate(black_box(&circle_wind)).unwrap())
    });
    group.finish();
}

/// Seeds per Monte Carlo iteration: enough that both threads stay busy to the end (work is
/// handed out one seed at a time).
const MONTE_CARLO_SEEDS: u64 = 16;

fn monte_carlo(c: &mut Criterion) {
    let seeds: Vec<u64> = (1..=MONTE_CARLO_SEEDS).collect();
    // The scenario time of one seed: the hover and the circle lap of the thesis' batches.
    let config = SimConfig::realistic(1);
    let per_seed_s = Scenario::hover(config.clone(), 10.0).duration_s
        + Scenario::circle(config, GlobalFilter::LowPass, 0.0, 1.0).duration_s;
    let mut group = c.benchmark_group("monte_carlo");
    group.sample_size(10);
    group.throughput(Throughput::Elements(
        (per_seed_s * MONTE_CARLO_SEEDS as f64).round() as u64,
    ));
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    for (name, n) in [
        ("thesis_batches_all_cores", threads),
        ("thesis_batches_one_thread", 1),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| monte_carlo_flights(black_box(&seeds), n))
        });
    }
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

criterion_group!(benches, closed_loop, monte_carlo, flight_controller);

/// Criterion's main, or with `CLOSED_LOOP_PROFILE_RUNS=N` in the environment a fixed workload
/// for a profiler or an instruction counter: the windy circle lap N times, nothing else (no
/// warm-up, no timing), so that two builds compare run for run.
fn main() {
    if let Some(runs) = std::env::var("CLOSED_LOOP_PROFILE_RUNS")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    {
        let circle_wind = windy_circle();
        for _ in 0..runs {
            assert!(simulate(black_box(&circle_wind)).unwrap().completed());
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
