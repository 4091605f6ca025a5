//! The Rust side of python/tests: runs the crates directly and writes their results as JSON
//! (`reference PATH`), so that pytest compares the bindings with numbers Rust computed at test
//! time, never with numbers typed in. Each part writes its inputs too, where the test feeds
//! them to the binding.
//!
//! `reference --bench DIR` instead times the estimators' Rust loops over the samples in
//! `DIR/{rate,accel,fix,dt}.f64` (raw little-endian f64, written by python/benches/bench.py), so
//! that the bench can set the bindings' array runs beside the crates' own loops on the same data.
//!
//! f32 values are written as f64 (exact), f64 values with serde_json's shortest round-trip
//! formatting (exact), so any difference pytest finds is the bindings', not the transport's.

use quad_sim::control::{FlightConfig, FlightController, ImuSample, SetPoints};
use quad_sim::dynamics::{ArDrone, Input, Model};
use quad_sim::estimators::{
    AlphaComplementaryFilter, AngleBiasKalman, AngleBiasKalmanConfig, ArDroneKalman,
    ArDroneKalmanConfig, ComplementaryFilter, DragSample, DragVelocityConfig, DragVelocityFilter,
    EstimatorError, HighPassGyroIntegrator, LowPass, LowPassDerivative, LowPassPositionFilter,
    PositionComplementaryConfig, PositionComplementaryFilter, PositionKalman, PositionKalmanConfig,
    RegressionDerivative, TimedRegressionDerivative, TorqueAttitudeComplementary,
    TorqueAttitudeConfig, TorqueAttitudeKalman, TorqueAttitudeSample, WindPositionConfig,
    WindPositionFilter,
};
use quad_sim::sensors::{AllanDeviation, Gyro, GyroConfig, NoiseRng, TauGrid, identify_gyro_noise};
use serde_json::{Value, json};

/// Gyro samples of the thesis' gyro (seed 7, at rest, 5 min at 200 Hz), their Allan
/// deviation on a 10-per-decade grid, and the noise terms identified from it.
fn allan() -> Value {
    let config = GyroConfig::thesis();
    let mut gyro = Gyro::new(config, 7).expect("the thesis gyro is valid");
    let n = 60_000;
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 / f64::from(config.rate_hz);
        let r = gyro
            .sample(t, [0.0; 3])
            .expect("finite input, increasing time");
        samples.push(r.value().expect("due at every sample").map(f64::from));
    }
    let roll: Vec<f64> = samples.iter().map(|s| s[0]).collect();
    let curve = AllanDeviation::compute_alloc(
        &roll,
        f64::from(config.rate_hz),
        TauGrid::Decade {
            points_per_decade: 10,
        },
    )
    .expect("a valid record");
    let noise = identify_gyro_noise(&curve).expect("a valid curve");
    let term = |e: quad_sim::sensors::NoiseEstimate| {
        e.term()
            .map(|t| json!({"value": t.value, "tau_min_s": t.tau_min_s, "tau_max_s": t.tau_max_s}))
    };
    json!({
        "seed": 7,
        "rate_hz": config.rate_hz,
        "samples": samples,
        "tau_s": curve.points().iter().map(|p| p.tau_s).collect::<Vec<_>>(),
        "deviation": curve.points().iter().map(|p| p.deviation).collect::<Vec<_>>(),
        "noise": {
            "angle_random_walk": term(noise.angle_random_walk),
            "bias_instability": term(noise.bias_instability),
            "rate_random_walk": term(noise.rate_random_walk),
            "rate_ramp": term(noise.rate_ramp),
            "minimum_deviation": noise.minimum.deviation,
        },
    })
}

/// A roll step seen by a biased, noisy gyro and a noisy accelerometer angle at 200 Hz, every
/// fourth accelerometer angle missing (NaN: predict only), through the angle filters.
fn estimators() -> Value {
    let dt = 0.005_f32;
    let n = 4000;
    let mut rng = NoiseRng::new(11, 0);
    let (mut rate, mut accel) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        let t = k as f32 * dt;
        let true_rate = if (5.0..5.5).contains(&t) { 0.5 } else { 0.0 };
        let angle = if t >= 5.5 {
            0.25
        } else if t >= 5.0 {
            0.5 * (t - 5.0)
        } else {
            0.0
        };
        rate.push(true_rate + 0.02 + 0.01 * rng.standard_normal());
        accel.push(if k % 4 == 3 {
            f32::NAN
        } else {
            angle + 0.05 * rng.standard_normal()
        });
    }
    let mut kalman =
        AngleBiasKalman::with_sample_period(AngleBiasKalmanConfig::default(), dt).expect("valid");
    let mut driver =
        ArDroneKalman::with_sample_period(ArDroneKalmanConfig::default(), dt).expect("valid");
    let mut high_pass = HighPassGyroIntegrator::with_sample_period(2.0, dt).expect("valid");
    let (mut k_angle, mut k_bias, mut d_angle, mut hp) = (vec![], vec![], vec![], vec![]);
    for (&w, &a) in rate.iter().zip(&accel) {
        let (ka, da) = if a.is_nan() {
            (kalman.predict(w, dt), driver.predict(w, dt))
        } else {
            (kalman.step(w, a), driver.step(w, a))
        };
        k_angle.push(f64::from(ka.expect("plausible input")));
        k_bias.push(f64::from(kalman.bias_rad_s()));
        d_angle.push(f64::from(da.expect("plausible input")));
        hp.push(f64::from(high_pass.step(w).expect("plausible input")));
    }
    // Position: a fix at 25 Hz (every 8th sample) of a 1 m/s ramp, the acceleration noisy.
    let mut pk =
        PositionKalman::with_sample_period(PositionKalmanConfig::default(), dt).expect("valid");
    let (mut fixes, mut acc, mut pos, mut vel) = (vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let z = if k % 8 == 0 {
            k as f32 * dt + 0.02 * rng.standard_normal()
        } else {
            f32::NAN
        };
        let u = 0.3 * rng.standard_normal();
        let e = if z.is_nan() {
            pk.predict(u, dt)
        } else {
            pk.step(z, u)
        }
        .expect("plausible input");
        fixes.push(f64::from(z));
        acc.push(f64::from(u));
        pos.push(f64::from(e.position_m));
        vel.push(f64::from(e.velocity_m_s));
    }
    // Vertical speed: regression over 3 sonar heights at 25 Hz.
    let mut reg = RegressionDerivative::<3>::new(0.04).expect("valid");
    let heights: Vec<f32> = (0..200)
        .map(|k| 0.8 + 0.01 * k as f32 + 0.002 * rng.standard_normal())
        .collect();
    let vz: Vec<f64> = heights
        .iter()
        .map(|&h| {
            reg.update(h)
                .expect("plausible")
                .map_or(f64::NAN, f64::from)
        })
        .collect();
    let f = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<_>>();
    json!({
        "dt_s": dt,
        "rate_rad_s": f(&rate),
        "accel_angle_rad": f(&accel),
        "kalman_angle_rad": k_angle,
        "kalman_bias_rad_s": k_bias,
        "driver_kalman_angle_rad": d_angle,
        "high_pass_angle_rad": hp,
        "position_fix_m": fixes,
        "position_accel_m_s2": acc,
        "position_kalman_m": pos,
        "position_kalman_m_s": vel,
        "heights_m": f(&heights),
        "regression_m_s": vz,
    })
}

/// The FlightController taking off to 1 m on a level, still drone's readings (gyro and
/// accelerometer noise from a seeded generator, a height every 8th sample).
fn flight() -> Value {
    let mut fc =
        FlightController::new(FlightConfig::ardrone()).expect("the AR.Drone defaults are valid");
    let mut rng = NoiseRng::new(3, 1);
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    let (mut inputs, mut outputs) = (vec![], vec![]);
    for k in 0..1000 {
        let gyro = [0.0f32; 3].map(|_| 0.002 * rng.standard_normal());
        let accel = [0.0, 0.0, 1.0f32].map(|a| a + 0.004 * rng.standard_normal());
        let height = (k % 8 == 0).then(|| 0.27 + (k as f32 / 1000.0) * 0.7);
        let sample = ImuSample {
            gyro_rad_s: gyro,
            accel_g: accel,
            height_m: height,
            dt_s: 0.005,
        };
        let out = fc.step(&sample, &sp, None).expect("a plausible sample");
        inputs.push(json!({
            "gyro_rad_s": gyro.map(f64::from),
            "accel_g": accel.map(f64::from),
            "height_m": height.map(f64::from),
        }));
        outputs.push(json!({
            "motor_fraction": out.motor_fraction.map(f64::from),
            "motor_pwm": out.motor_pwm,
            "roll_rad": f64::from(out.estimate.roll_rad),
            "vertical_speed_m_s": f64::from(out.estimate.vertical_speed_m_s),
        }));
    }
    json!({"height_setpoint_m": 1.0, "dt_s": 0.005, "inputs": inputs, "outputs": outputs})
}

/// The plant from its hover state at 1 m, the motor speeds stepped off hover (a yaw and a
/// roll torque), 500 RK4 steps of 1 ms.
fn plant() -> Value {
    let model = Model::new(ArDrone::thesis()).expect("the thesis parameters are valid");
    let mut state = model.hover_state();
    state.position_m.z = 1.0;
    let hover = state.motor_speed_rad_s[0];
    let (mut commands, mut position, mut euler) = (vec![], vec![], vec![]);
    for k in 0..500 {
        let d = if k < 250 { 20.0 } else { -20.0 };
        let c = [hover + d, hover - d, hover + d, hover - 0.5 * d];
        state = model
            .step(&state, &Input::MotorSpeedRadS(c), 1e-3)
            .expect("a plausible step");
        let e = state.euler();
        commands.push(c);
        position.push(<[f64; 3]>::from(state.position_m));
        euler.push([e.roll, e.pitch, e.yaw]);
    }
    json!({"dt_s": 1e-3, "hover_position_m": [0.0, 0.0, 1.0], "motor_speed_rad_s": commands, "position_m": position, "euler_rad": euler})
}

/// The thesis circle experiment (figure 5.16, seed 1): its summary rows as summary.json has
/// them, and the perfect yaw-0 run's true x, y.
fn circle() -> Value {
    let out = quad_sim::sim::circle(1).expect("the circle experiment runs");
    let summary = quad_sim::sim::Summary {
        rows: out.rows.clone(),
    };
    let summary: Value = serde_json::from_str(&summary.to_json()).expect("valid JSON");
    let run = &out.runs[0];
    json!({
        "seed": 1,
        "summary": summary,
        "first_run": run.scenario.name,
        "first_run_x_m": run.samples.iter().map(|s| s.position_m[0]).collect::<Vec<_>>(),
        "first_run_y_m": run.samples.iter().map(|s| s.position_m[1]).collect::<Vec<_>>(),
    })
}

/// Raw little-endian f64 samples.
fn read_f64(path: &std::path::Path) -> std::io::Result<Vec<f32>> {
    let bytes = std::fs::read(path)?;
    Ok(bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])) as f32)
        .collect())
}

/// The best of five runs of `f` over the samples, ms.
fn best_ms(mut f: impl FnMut() -> Result<f32, EstimatorError>) -> Result<f64, EstimatorError> {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = std::time::Instant::now();
        std::hint::black_box(f()?);
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(best)
}

/// The estimators' own loops over the bench's samples (the cases of python/benches/bench.py,
/// each result stored as the bindings store it), ms.
fn bench(dir: &std::path::Path) -> Result<Value, Box<dyn std::error::Error>> {
    let (rate, accel, fix, jittered_dt) = (
        read_f64(&dir.join("rate.f64"))?,
        read_f64(&dir.join("accel.f64"))?,
        read_f64(&dir.join("fix.f64"))?,
        read_f64(&dir.join("dt.f64"))?,
    );
    let dt = 0.005;
    let mut out = vec![0.0f64; rate.len()];
    let mut out2 = vec![0.0f64; rate.len()];
    let mut t = serde_json::Map::new();
    let mut k = AngleBiasKalman::with_sample_period(AngleBiasKalmanConfig::default(), dt)?;
    t.insert(
        "AngleBiasKalman".into(),
        json!(best_ms(|| {
            for i in 0..rate.len() {
                out[i] = f64::from(k.step(rate[i], accel[i])?);
                out2[i] = f64::from(k.bias_rad_s());
            }
            std::hint::black_box((&out, &out2));
            Ok(k.angle_rad())
        })?),
    );
    let mut d = ArDroneKalman::with_sample_period(ArDroneKalmanConfig::default(), dt)?;
    t.insert(
        "ArDroneKalman".into(),
        json!(best_ms(|| {
            for i in 0..rate.len() {
                out[i] = f64::from(d.step(rate[i], accel[i])?);
                out2[i] = f64::from(d.bias_rad_s());
            }
            std::hint::black_box((&out, &out2));
            Ok(d.angle_rad())
        })?),
    );
    let mut c = ComplementaryFilter::with_sample_period(0.5, dt)?;
    t.insert(
        "ComplementaryFilter".into(),
        json!(best_ms(|| {
            for i in 0..rate.len() {
                out[i] = f64::from(c.step(rate[i], accel[i])?);
            }
            std::hint::black_box(&out);
            Ok(c.angle_rad())
        })?),
    );
    let mut a = AlphaComplementaryFilter::with_sample_period(0.5, dt)?;
    t.insert(
        "AlphaComplementaryFilter".into(),
        json!(best_ms(|| {
            for i in 0..rate.len() {
                out[i] = f64::from(a.step(rate[i], accel[i])?);
            }
            std::hint::black_box(&out);
            Ok(a.angle_rad())
        })?),
    );
    let mut h = HighPassGyroIntegrator::with_sample_period(2.0, dt)?;
    t.insert(
        "HighPassGyroIntegrator".into(),
        json!(best_ms(|| {
            for i in 0..rate.len() {
                out[i] = f64::from(h.step(rate[i])?);
            }
            std::hint::black_box(&out);
            Ok(h.angle_rad())
        })?),
    );
    let mut p = PositionKalman::with_sample_period(PositionKalmanConfig::default(), dt)?;
    t.insert(
        "PositionKalman".into(),
        json!(best_ms(|| {
            for i in 0..fix.len() {
                let e = p.step(fix[i], accel[i])?;
                (out[i], out2[i]) = (f64::from(e.position_m), f64::from(e.velocity_m_s));
            }
            std::hint::black_box((&out, &out2));
            Ok(p.estimate().position_m)
        })?),
    );
    let mut pc = PositionComplementaryFilter::with_sample_period(
        PositionComplementaryConfig::default(),
        dt,
    )?;
    t.insert(
        "PositionComplementaryFilter".into(),
        json!(best_ms(|| {
            for i in 0..fix.len() {
                let e = pc.step(fix[i], accel[i])?;
                (out[i], out2[i]) = (f64::from(e.position_m), f64::from(e.velocity_m_s));
            }
            std::hint::black_box((&out, &out2));
            Ok(pc.estimate().position_m)
        })?),
    );
    let mut lp = LowPass::with_sample_period(0.1, dt)?;
    t.insert(
        "LowPass".into(),
        json!(best_ms(|| {
            for i in 0..fix.len() {
                out[i] = f64::from(lp.step(fix[i])?);
            }
            std::hint::black_box(&out);
            Ok(lp.output())
        })?),
    );
    let mut ld = LowPassDerivative::with_sample_period(0.1, dt)?;
    t.insert(
        "LowPassDerivative".into(),
        json!(best_ms(|| {
            for i in 0..fix.len() {
                out[i] = f64::from(ld.step(fix[i])?);
            }
            std::hint::black_box(&out);
            Ok(ld.output())
        })?),
    );
    let mut l = LowPassPositionFilter::with_sample_period(0.05, 0.1, dt)?;
    t.insert(
        "LowPassPositionFilter".into(),
        json!(best_ms(|| {
            for i in 0..fix.len() {
                let e = l.step(fix[i])?;
                (out[i], out2[i]) = (f64::from(e.position_m), f64::from(e.velocity_m_s));
            }
            std::hint::black_box((&out, &out2));
            Ok(l.estimate().position_m)
        })?),
    );
    let mut r = RegressionDerivative::<3>::new(0.04)?;
    t.insert(
        "RegressionDerivative".into(),
        json!(best_ms(|| {
            for i in 0..fix.len() {
                out[i] = r.update(fix[i])?.map_or(f64::NAN, f64::from);
            }
            std::hint::black_box(&out);
            Ok(out[0] as f32)
        })?),
    );
    let mut w = TimedRegressionDerivative::<3>::new();
    t.insert(
        "TimedRegressionDerivative".into(),
        json!(best_ms(|| {
            for i in 0..fix.len() {
                out[i] = w
                    .update(fix[i], jittered_dt[i])?
                    .map_or(f64::NAN, f64::from);
            }
            std::hint::black_box(&out);
            Ok(out[0] as f32)
        })?),
    );
    model_loops(&rate, &accel, &fix, &mut t)?;
    Ok(Value::Object(t))
}

/// The model-based estimators' loops (issue 17) over the bench's model samples, which
/// python/benches/bench.py builds from the same columns: accelerometer `(a, -a, 9.81 + a)`,
/// angles `0.05 (rate, -rate)`, body rates `(rate, -rate, rate)`, no vertical speed, the hover's
/// rotor-speed sum; fixes `(fix, -fix)` but none on every sixth sample from the second; the torque
/// filters take the angles as their angular acceleration, gyro and accelerometer angle.
fn model_loops(
    rate: &[f32],
    accel: &[f32],
    fix: &[f32],
    t: &mut serde_json::Map<String, Value>,
) -> Result<(), EstimatorError> {
    let dt = 0.005;
    let n = rate.len();
    let angles: Vec<[f32; 2]> = rate.iter().map(|&r| [0.05 * r, -(0.05 * r)]).collect();
    let mut out = vec![[0.0f64; 2]; n];
    let mut out2 = vec![[0.0f64; 2]; n];
    let pair = |[x, y]: [f32; 2]| [f64::from(x), f64::from(y)];
    let mut d = DragVelocityFilter::new(DragVelocityConfig::default())?;
    t.insert(
        "DragVelocityFilter".into(),
        json!(best_ms(|| {
            for i in 0..n {
                let s = DragSample {
                    accel_m_s2: [accel[i], -accel[i], 9.81 + accel[i]],
                    roll_pitch_rad: angles[i],
                    body_rate_rad_s: [rate[i], -rate[i], rate[i]],
                    vertical_speed_m_s: 0.0,
                    rotor_speed_sum_rad_s: 4.0 * 3054.4,
                    dt_s: dt,
                };
                out[i] = pair(d.update(&s)?);
            }
            std::hint::black_box(&out);
            Ok(d.air_velocity_body_m_s()[0])
        })?),
    );
    let mut w = WindPositionFilter::new(WindPositionConfig::default())?;
    t.insert(
        "WindPositionFilter".into(),
        json!(best_ms(|| {
            for i in 0..n {
                let mut p = w.predict(angles[i], dt)?;
                if i % 6 != 1 {
                    p = w.correct([fix[i], -fix[i]])?;
                }
                (out[i], out2[i]) = (pair(p), pair(w.wind_m_s()));
            }
            std::hint::black_box((&out, &out2));
            Ok(w.position_m()[0])
        })?),
    );
    let torque = |a: [f32; 2]| TorqueAttitudeSample {
        angular_acceleration_rad_s2: a,
        gyro_rad_s: a,
        accel_angle_rad: Some(a),
        drag: None,
        dt_s: dt,
    };
    let mut k = TorqueAttitudeKalman::new(TorqueAttitudeConfig::default())?;
    t.insert(
        "TorqueAttitudeKalman".into(),
        json!(best_ms(|| {
            for i in 0..n {
                out[i] = pair(k.update(&torque(angles[i]))?);
            }
            std::hint::black_box(&out);
            Ok(k.angles_rad()[0])
        })?),
    );
    let mut c = TorqueAttitudeComplementary::new(0.02, 1.0, 4.0)?;
    t.insert(
        "TorqueAttitudeComplementary".into(),
        json!(best_ms(|| {
            for i in 0..n {
                out[i] = pair(c.update(&torque(angles[i]))?);
            }
            std::hint::black_box(&out);
            Ok(c.angles_rad()[0])
        })?),
    );
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let (Some("--bench"), Some(dir)) = (args.get(1).map(String::as_str), args.get(2)) {
        match bench(std::path::Path::new(dir)) {
            Ok(v) => println!("{v}"),
            Err(e) => {
                eprintln!("bench: {e}");
                std::process::exit(1);
            }
        }
        return;
    }
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: quad-sim-python-reference OUT.json | --bench DIR");
        std::process::exit(2);
    };
    let all = json!({
        "allan": allan(),
        "estimators": estimators(),
        "flight": flight(),
        "plant": plant(),
        "circle": circle(),
    });
    if let Err(e) = std::fs::write(&path, all.to_string()) {
        eprintln!("{path}: {e}");
        std::process::exit(1);
    }
}
