//! The multi-rate loop (figure 5.8): rates, latency, seeding, perfect hover, the accelerometer
//! model, bad input and divergence reports, and the replay conversion.

use approx::assert_abs_diff_eq;
use quad_sim::sim::{
    ConfigError, DivergenceReason, GlobalFilter, Models, Outcome, Reference, Scenario, SimConfig,
    SimError, csv_columns, simulate, simulate_with,
};

fn hover(config: SimConfig, duration_s: f64) -> Scenario {
    let mut s = Scenario::hover(config, duration_s);
    s.config.record_rate_hz = 1000.0;
    s
}

/// Perfect hover is an equilibrium: the drone stays at its point to 1 micrometre over 5 s.
/// The controller is f32: its hover speed (3054.4 rad/s) is rounded to 2.4e-4 rad/s, a thrust
/// error of 1.6e-7 relative that the height loop holds to about 1e-7 m. Anything that
/// perturbs the loop - a wrong sign, a rate, a sensor in the feedback - moves it by
/// millimetres.
#[test]
fn perfect_hover_stays_put() {
    let run = simulate(&hover(SimConfig::perfect(), 5.0)).unwrap();
    assert!(run.completed());
    let [x0, y0, z0] = run.scenario.initial_position_m;
    let worst = run.samples.iter().fold(0.0_f64, |m, s| {
        m.max((s.position_m[0] - x0).abs())
            .max((s.position_m[1] - y0).abs())
            .max((s.position_m[2] - z0).abs())
    });
    assert!(worst < 1e-6, "worst hover deviation {worst:e} m");
    assert_eq!(run.samples.len(), 5000);
}

/// Sensors at their own rates: over 10 s the camera delivers 300 fixes (30 Hz), the sonar
/// changes at 25 Hz, the gyro at 200 Hz (seen at the 1 kHz record rate).
#[test]
fn sensors_run_at_their_rates() {
    let run = simulate(&hover(SimConfig::realistic(7), 10.0)).unwrap();
    assert!(run.completed(), "{:?}", run.outcome);
    let s = &run.samples;
    let fixes = s.last().unwrap().camera_fixes - s.first().unwrap().camera_fixes;
    assert!((299..=301).contains(&fixes), "{fixes} fixes in 10 s");
    let changes = |f: &dyn Fn(&quad_sim::sim::Sample) -> f64| {
        s.windows(2).filter(|w| f(&w[0]) != f(&w[1])).count()
    };
    let sonar = changes(&|x| x.sonar_m);
    assert!(
        (248..=251).contains(&sonar),
        "{sonar} sonar readings in 10 s"
    );
    let gyro = changes(&|x| x.gyro_rad_s[0]);
    assert!(
        (1995..=2000).contains(&gyro),
        "{gyro} gyro readings in 10 s"
    );
}

/// A camera latency delays each fix: with 100 ms latency the first fix arrives 0.1 s later,
/// and the same realisation of the camera noise shows up shifted by 100 ms.
#[test]
fn camera_latency_delays_the_fixes() {
    let mut base = hover(SimConfig::realistic(9), 3.0);
    base.config.mode = quad_sim::sim::Mode::Observe; // same flight in both runs: true state fed back
    let mut late = base.clone();
    late.config.camera_latency_s = 0.1;
    let a = simulate(&base).unwrap();
    let b = simulate(&late).unwrap();
    // Sample k of `a` (1 ms apart) and sample k + 100 of `b` hold the same last fix.
    let mut compared = 0;
    for k in 500..2500 {
        let (fa, fb) = (a.samples[k].camera_m, b.samples[k + 100].camera_m);
        assert_eq!(fa, fb, "at t = {}", a.samples[k].t_s);
        compared += 1;
    }
    assert_eq!(compared, 2000);
}

/// Seeded: the same seed gives the same run bit for bit; another seed another run.
#[test]
fn runs_are_reproducible_from_their_seed() {
    let a = simulate(&hover(SimConfig::realistic(11), 2.0)).unwrap();
    let b = simulate(&hover(SimConfig::realistic(11), 2.0)).unwrap();
    let c = simulate(&hover(SimConfig::realistic(12), 2.0)).unwrap();
    // Compare bit patterns: unavailable values are NaN, and NaN != NaN.
    let bits = |r: &quad_sim::sim::Run| -> Vec<Vec<u64>> {
        r.samples
            .iter()
            .map(|s| s.values().iter().map(|v| v.to_bits()).collect())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}

/// The accelerometer reads specific force: hovering level it reads +g on body z; in a steady
/// drag-free 15 degree roll it reads no tilt at all (the thrust is the only force besides
/// gravity), which is what makes the accelerometer angle useless in a sustained manoeuvre.
#[test]
fn accelerometer_reads_specific_force_not_tilt() {
    let s = Scenario::filters_roll_step(2, false);
    let run = simulate(&s).unwrap();
    let at = |t: f64| run.samples.iter().find(|s| s.t_s >= t).unwrap();
    let level = at(4.0);
    // 0.004 G of noise and 1/256 G quantisation: 0.1 m/s^2 covers 2.5 sigma plus a count.
    assert_abs_diff_eq!(level.accel_m_s2[2], 9.81, epsilon = 0.1);
    let tilted = at(7.0);
    assert!(tilted.euler_rad[0].to_degrees() > 14.0);
    let f = tilted.accel_m_s2;
    assert_abs_diff_eq!(f[1], 0.0, epsilon = 0.1);
    // |f| = F / m = g / cos(15 deg) in the coordinated turn of a drone holding height.
    assert_abs_diff_eq!(f[2], 9.81 / 15_f64.to_radians().cos(), epsilon = 0.15);
}

/// Missing or non-physical values: a clear error naming the field.
#[test]
fn bad_scenarios_name_the_field() {
    let good = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0).to_json();
    let missing = good.replace("\"radius_m\"", "\"radius\"");
    let e = Scenario::from_json(&missing).unwrap_err();
    assert!(matches!(e, ConfigError::Parse { .. }));
    assert!(e.to_string().contains("radius"), "{e}");

    let negative = good.replace("\"period_s\": 20.0", "\"period_s\": -20.0");
    let e = Scenario::from_json(&negative).unwrap_err();
    assert!(e.to_string().contains("reference.circle.period_s"), "{e}");

    let mut s = Scenario::height_steps(SimConfig::perfect());
    s.config.plant_rate_hz = 500.0;
    match simulate(&s) {
        Err(SimError::Config(ConfigError::NonPhysical { field, value, .. })) => {
            assert_eq!(field, "config.plant_rate_hz");
            assert_eq!(value, 500.0);
        }
        other => panic!("{other:?}"),
    }
    let mut s = Scenario::height_steps(SimConfig::perfect());
    if let Reference::Local { steps } = &mut s.reference {
        steps[1].height_m = 0.1; // below the sonar's threshold
    }
    let e = simulate(&s).unwrap_err();
    assert!(
        e.to_string().contains("reference.local.steps[1].height_m"),
        "{e}"
    );

    // The models are configuration too: a NaN pre-roll is refused by name, not read as 0 s.
    let mut models = Models::experiments();
    models.preroll_s = f64::NAN;
    match simulate_with(&hover(SimConfig::realistic(1), 1.0), &models) {
        Err(SimError::Config(ConfigError::NonPhysical { field, .. })) => {
            assert_eq!(field, "models.preroll_s");
        }
        other => panic!("{other:?}"),
    }
}

/// A diverging run stops with a report of when and why; every recorded state is finite (no
/// NaN-filled CSV).
#[test]
fn divergence_stops_with_a_report() {
    let mut models = Models::experiments();
    // A motor lag of 0.3 s that the 12 rad/s attitude loop was not designed for: the loop
    // oscillates with growing amplitude until the drone rolls over.
    models.vehicle.motor_time_constant_s = Some(0.3);
    let s = Scenario::attitude_step("roll", 10_f64.to_radians(), 0.5, 2.0, SimConfig::perfect());
    let run = simulate_with(&s, &models).unwrap();
    let Outcome::Diverged(d) = &run.outcome else {
        panic!("did not diverge: {:?}", run.outcome)
    };
    assert!(d.time_s > 0.0 && d.time_s < s.duration_s, "{d}");
    assert!(
        matches!(
            d.reason,
            DivergenceReason::LimitExceeded | DivergenceReason::NonFinite
        ),
        "{d}"
    );
    assert!(!d.state.is_empty());
    assert!(d.to_string().contains(d.state));
    assert!(!run.samples.is_empty());
    for s in &run.samples {
        for v in s
            .position_m
            .iter()
            .chain(&s.velocity_m_s)
            .chain(&s.euler_rad)
            .chain(&s.body_rate_rad_s)
        {
            assert!(v.is_finite(), "NaN state recorded at t = {}", s.t_s);
        }
        assert!(s.t_s <= d.time_s);
    }
    let mut csv = Vec::new();
    run.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(text.lines().count(), run.samples.len() + 1);
    assert_eq!(
        text.lines().next().unwrap().split(',').count(),
        csv_columns().len()
    );
}

/// The replay engineer's flight log: same samples, true pose, camera fixes where they arrived.
#[test]
fn run_converts_to_a_flight_log() {
    let mut s = Scenario::circle(SimConfig::realistic(4), GlobalFilter::LowPass, 0.0, 0.25);
    s.config.record_rate_hz = 100.0;
    let run = simulate(&s).unwrap();
    let log = run.to_flight_log("circle").unwrap();
    assert_eq!(log.samples.len(), run.samples.len());
    let fixes = log
        .samples
        .iter()
        .filter(|f| f.camera_fix_m.is_some())
        .count();
    // 30 fixes per second recorded at 100 Hz: about 30 of every 100 samples carry one.
    let expected = run.end_time_s * 30.0;
    assert!(
        (fixes as f64 - expected).abs() <= 3.0,
        "{fixes} vs {expected}"
    );
    for (f, r) in log.samples.iter().zip(&run.samples) {
        assert_eq!(f.position_m, r.position_m);
        assert_eq!(f.attitude_rad, r.euler_rad);
        let m = f.motor_commands.unwrap();
        // Hover is about 318 of 511 counts.
        assert!(m.iter().all(|c| (0.45..0.8).contains(c)), "{m:?}");
    }
}

/// With a position reference the recorded roll and pitch references are what the local loop
/// flew, in both modes: the realistic run records the FlightController's reported tilt
/// references (they were NaN before the step reported them). Flying 0.5 m along +x at yaw 0 the
/// loop pitches nose down (positive) toward the new point, within the tilt limit.
#[test]
fn recorded_tilt_references_are_the_flown_ones_with_a_position_reference() {
    for config in [SimConfig::perfect(), SimConfig::realistic(5)] {
        let mut s = Scenario::point_to_point(config, GlobalFilter::LowPass);
        s.duration_s = 4.0;
        let run = simulate(&s).unwrap();
        assert!(run.completed(), "{:?}", run.outcome);
        let limit = Models::experiments().flight.global.max_tilt_rad;
        let mut largest_pitch = 0.0f64;
        for x in &run.samples {
            let [roll, pitch, _] = x.ref_euler_rad;
            assert!(roll.is_finite() && pitch.is_finite(), "t = {} s", x.t_s);
            assert!(
                roll.abs().max(pitch.abs()) <= f64::from(limit),
                "t = {} s",
                x.t_s
            );
            if x.t_s > 2.0 {
                largest_pitch = largest_pitch.max(pitch);
            }
        }
        println!(
            "{:?}: largest pitch reference after the step {largest_pitch:.4} rad",
            s.config.mode
        );
        assert!(largest_pitch > 0.02, "{largest_pitch} rad");
    }
}
