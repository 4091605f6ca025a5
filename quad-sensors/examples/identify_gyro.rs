//! Identify a three-axis gyro's noise from a log, the way thesis section 3.4.2 does.
//!
//! Reads a CSV of `time_s,p_rad_s,q_rad_s,r_rad_s` (a header line, then one sample per line,
//! evenly spaced), prints per axis the constant bias, the linear bias drift, the angle random
//! walk, bias instability, rate random walk and rate ramp with the tau range each came from,
//! and writes a log-log Allan deviation plot with the fitted lines to
//! `$CARGO_TARGET_DIR/identify_gyro_allan.svg` (default `target/`).
//!
//! ```text
//! cargo run -p quad-sensors --example identify_gyro [-- path/to/log.csv]
//! ```
//!
//! Without an argument it reads `examples/data/gyro_sample.csv`: 60 s of the thesis' gyros
//! (`GyroConfig::thesis()`, 200 Hz, seed 2012), made by
//!
//! ```text
//! cargo run -p quad-sensors --example identify_gyro -- --generate quad-sensors/examples/data/gyro_sample.csv 60
//! ```

use core::error::Error;
use core::fmt::Write as _;
use plotters::prelude::*;
use quad_sensors::{
    AllanDeviation, FLICKER_FLOOR_FACTOR, Gyro, GyroConfig, GyroNoise, NoiseEstimate, TauGrid,
    fit_line, identify_gyro_noise,
};
use std::path::{Path, PathBuf};

const AXES: [&str; 3] = ["roll (p)", "pitch (q)", "yaw (r)"];

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--generate") {
        let path = args.get(1).ok_or("--generate needs a path")?;
        let seconds: f64 = args.get(2).map_or(Ok(60.0), |s| s.parse())?;
        return generate(Path::new(path), seconds);
    }
    let path = args.first().map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/gyro_sample.csv"),
        PathBuf::from,
    );
    let (t, rates) = read_csv(&path)?;
    let span = t[t.len() - 1] - t[0];
    if span.is_nan() || span <= 0.0 {
        return Err("time column must increase".into());
    }
    let rate_hz = (t.len() - 1) as f64 / span;
    println!(
        "{}: {} samples at {rate_hz:.2} Hz ({span:.1} s)",
        path.display(),
        t.len()
    );

    let mut curves = Vec::new();
    for (axis, y) in AXES.iter().zip(&rates) {
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let drift = fit_line(&t, y)?;
        let adev = AllanDeviation::compute_alloc(
            y,
            rate_hz,
            TauGrid::Decade {
                points_per_decade: 8,
            },
        )?;
        let noise = identify_gyro_noise(&adev)?;
        println!("\n{axis}");
        println!("  constant bias b_c    {mean:+.3e} rad/s");
        println!(
            "  linear drift         {:+.3e} rad/s per s (+/- {:.1e}), bias at t0 {:+.3e} rad/s",
            drift.slope, drift.slope_std_error, drift.intercept
        );
        print_term(
            "angle random walk N ",
            "rad/sqrt(s)",
            noise.angle_random_walk,
        );
        print_term("bias instability B  ", "rad/s", noise.bias_instability);
        print_term(
            "rate random walk K  ",
            "rad/s/sqrt(s)",
            noise.rate_random_walk,
        );
        print_term("rate ramp R         ", "rad/s^2", noise.rate_ramp);
        let m = noise.minimum;
        println!(
            "  minimum of the curve {:.3e} rad/s at tau = {:.3} s ({} clusters)",
            m.deviation, m.tau_s, m.clusters
        );
        if let Some(n) = noise.angle_random_walk.value() {
            println!(
                "  per-sample white noise sigma_n = N / sqrt(dt) = {:.3e} rad/s",
                n * rate_hz.sqrt()
            );
        }
        curves.push((adev, noise));
    }
    let dir = std::env::var_os("CARGO_TARGET_DIR").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"),
        PathBuf::from,
    );
    std::fs::create_dir_all(&dir)?;
    let svg = dir.join("identify_gyro_allan.svg");
    plot(&svg, &curves)?;
    println!("\nAllan deviation plot: {}", svg.display());
    Ok(())
}

fn print_term(name: &str, unit: &str, e: NoiseEstimate) {
    match e {
        NoiseEstimate::Identified(t) => {
            println!(
                "  {name} {:.3e} {unit}  (tau {:.3} .. {:.3} s)",
                t.value, t.tau_min_s, t.tau_max_s
            );
        }
        NoiseEstimate::NotIdentifiable => println!("  {name} not identifiable from this record"),
    }
}

/// Time stamps (s) and the three rate columns (rad/s).
type Log = (Vec<f64>, [Vec<f64>; 3]);

/// Reads `time, p, q, r` rows after one header line.
fn read_csv(path: &Path) -> Result<Log, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut t = Vec::new();
    let mut r: [Vec<f64>; 3] = Default::default();
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("line {}: {e}", i + 1))?;
        if v.len() != 4 {
            return Err(format!("line {}: expected 4 columns, got {}", i + 1, v.len()).into());
        }
        t.push(v[0]);
        for k in 0..3 {
            r[k].push(v[k + 1]);
        }
    }
    if t.len() < 16 {
        return Err("need at least 16 samples".into());
    }
    Ok((t, r))
}

/// Writes `seconds` of the thesis' gyros at rest (200 Hz, seed 2012).
fn generate(path: &Path, seconds: f64) -> Result<(), Box<dyn Error>> {
    let config = GyroConfig::thesis();
    let rate = f64::from(config.rate_hz);
    let mut gyro = Gyro::new(config, 2012)?;
    let mut out = String::from("time_s,p_rad_s,q_rad_s,r_rad_s\n");
    for k in 0..(seconds * rate).round() as usize {
        let t = k as f64 / rate;
        if let Some(g) = gyro.sample(t, [0.0; 3])?.value() {
            writeln!(out, "{t:.3},{:.5e},{:.5e},{:.5e}", g[0], g[1], g[2])?;
        }
    }
    std::fs::write(path, out)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The fitted Allan deviation of the identified terms at `tau`.
fn model(noise: &GyroNoise, tau: f64) -> f64 {
    let n = noise.angle_random_walk.value().unwrap_or(0.0);
    let b = noise.bias_instability.value().unwrap_or(0.0) * FLICKER_FLOOR_FACTOR;
    let k = noise.rate_random_walk.value().unwrap_or(0.0);
    let r = noise.rate_ramp.value().unwrap_or(0.0);
    (n * n / tau + b * b + k * k * tau / 3.0 + r * r * tau * tau / 2.0).sqrt()
}

fn plot(path: &Path, curves: &[(AllanDeviation, GyroNoise)]) -> Result<(), Box<dyn Error>> {
    let pts = curves.iter().flat_map(|(a, _)| a.points().iter());
    let (mut t0, mut t1, mut y0, mut y1) = (f64::MAX, 0.0f64, f64::MAX, 0.0f64);
    for p in pts {
        t0 = t0.min(p.tau_s);
        t1 = t1.max(p.tau_s);
        if p.deviation > 0.0 {
            y0 = y0.min(p.deviation);
            y1 = y1.max(p.deviation);
        }
    }
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Overlapping Allan deviation (points) and fitted noise model (lines)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (t0 * 0.8..t1 * 1.25).log_scale(),
            (y0 * 0.5..y1 * 2.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("averaging time tau [s]")
        .y_desc("Allan deviation [rad/s]")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    let colors = [RED, BLUE, GREEN];
    for ((axis, (adev, noise)), color) in AXES.iter().zip(curves).zip(colors) {
        chart
            .draw_series(
                adev.points()
                    .iter()
                    .map(|p| Circle::new((p.tau_s, p.deviation), 3, color.filled())),
            )?
            .label(*axis)
            .legend(move |(x, y)| Circle::new((x, y), 3, color.filled()));
        let line: Vec<(f64, f64)> = (0..=100)
            .map(|i| t0 * (t1 / t0).powf(f64::from(i) / 100.0))
            .map(|t| (t, model(noise, t)))
            .collect();
        chart.draw_series(LineSeries::new(line, color))?;
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()?;
    root.present()?;
    Ok(())
}
