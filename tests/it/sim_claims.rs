//! The thesis' claims of chapter 5, as numbers (issue 7).
//!
//! Every claim is checked on the simulator's own output; the tolerances are the thesis' (or
//! the issue's) and each test says why it can fail.

use quad_sim::sim::{
    GlobalFilter, LocalFilter, Mode, Scenario, SimConfig, circle_metrics, direct_integration_drift,
    filter_metrics, local_step_metrics, simulate, thesis_gyro_pitch,
};

fn circle(config: SimConfig, yaw_deg: f64) -> f64 {
    let s = Scenario::circle(config, GlobalFilter::LowPass, yaw_deg.to_radians(), 1.0);
    let run = simulate(&s).unwrap();
    assert!(run.completed(), "{:?}", run.outcome);
    circle_metrics(&run).unwrap().0
}

/// Perfect mode (true state fed back) tracks the 0.6 m, 20 s circle with an RMS radial error
/// of at most 2 % of the radius, at yaw 0 and at a constant yaw of 45 degrees (the shipped
/// gains: 1.3 %). Fails when the position loop's gain at the circle frequency is off by more
/// than 2 % (for example a position integral active on the whole circle, which adds
/// `ki kd / kp^2`: 14 % with the former `0.1 wn^3` within 0.2 m at 1.5 rad/s), or when the yaw
/// rotation of the position error is wrong.
#[test]
fn perfect_circle_radial_error_at_most_2_percent() {
    for yaw in [0.0, 45.0] {
        let e = circle(SimConfig::perfect(), yaw);
        assert!(e <= 2.0, "yaw {yaw}: {e:.3} % of the radius");
    }
}

/// Realistic mode, with the Kinect noise of equation 3.10 (sigma 0.025 m on x, 0.007 m on y),
/// the identified scale and offset, and the low-pass global filter the thesis flew: within the
/// thesis' 10 % (section 5.3.3).
///
/// And the loop must be the realistic one: the perfect loop flies this circle at 1.3 %, the
/// realistic one at 4.2 % and 4.7 % for these seeds (median 3.5 % over 1000 seeds). A
/// "realistic" mode that fed the controller the true state would pass the 10 % bound and fails
/// the lower bound of 1.5 %. (Ideal sensors through the FlightController's filters give 2.4 %:
/// the filters' lag alone; the sensor models are checked in tests/it/sim_loop.rs.)
#[test]
fn realistic_circle_radial_error_within_10_percent() {
    for (seed, yaw) in [(1, 0.0), (2, 45.0)] {
        let e = circle(SimConfig::realistic(seed), yaw);
        eprintln!("seed {seed}, yaw {yaw}: {e:.3} % of the radius");
        assert!(e <= 10.0, "seed {seed}, yaw {yaw}: {e:.3} % of the radius");
        assert!(
            e >= 1.5,
            "seed {seed}, yaw {yaw}: {e:.3} %, as good as the perfect loop"
        );
    }
}

/// Height steps (1 to 1.5 m, down to 0.8 m, up to 1.2 m) settle within 2 s in a 2 cm band,
/// perfect and realistic (sonar model of 3.13, calibrated, linear-regression vertical speed).
#[test]
fn height_steps_settle_within_2_s_and_2_cm() {
    for config in [SimConfig::perfect(), SimConfig::realistic(3)] {
        let mode = config.mode;
        let run = simulate(&Scenario::height_steps(config)).unwrap();
        assert!(run.completed(), "{:?}", run.outcome);
        let steps = local_step_metrics(&run, 3, 0.02);
        assert_eq!(steps.len(), 3);
        for (at, target, m) in steps {
            let m = m.unwrap();
            let ts = m.settling_time_s.unwrap_or(f64::INFINITY);
            assert!(
                ts <= 2.0,
                "{mode:?} step at {at} s to {target} m: settles in {ts:.3} s"
            );
            assert!(m.steady_state_error.abs() <= 0.02, "{mode:?}: {m:?}");
        }
    }
}

/// At rest for three minutes with the thesis' gyro model (pitch bias `-4.97e-5 - 6.22e-5 t`
/// rad/s, table 3.3): the plain integral drifts as the model says, and the complementary and
/// Kalman filters stay within 0.5 degrees.
///
/// The drift prediction is `b0 T + b1 T^2 / 2 = -1.017 rad` with a standard deviation from the
/// angle and rate random walks of `sqrt(ARW^2 T + K^2 T^3 / 3) = 0.185 rad`; over 6 seeds the
/// mean must lie within 3 standard deviations of the mean (0.23 rad), which a gyro model
/// without its linear bias term (drift -0.009 rad) or with it doubled misses by far.
#[test]
fn filters_at_rest_drift_as_the_gyro_model_says() {
    let (b0, b1, arw, k) = thesis_gyro_pitch();
    let seeds = [1_u64, 2, 3, 4, 5, 6];
    let mut finals = Vec::new();
    let mut t_end = 0.0;
    for seed in seeds {
        let run = simulate(&Scenario::filters_at_rest(seed)).unwrap();
        assert!(run.completed());
        t_end = run.end_time_s;
        let m = filter_metrics(&run, 1, 0.0, run.end_time_s);
        let get = |f: LocalFilter| m.iter().find(|(g, _)| *g == f).unwrap().1.unwrap();
        finals.push(get(LocalFilter::DirectIntegration).final_error_rad);
        // From 1 s on: in the first second the complementary and Kalman filters start from
        // the first accelerometer angle, which carries up to two counts (1/256 G each) of
        // quantisation and noise, 0.45 deg; the claim is about drift.
        let after = filter_metrics(&run, 1, 1.0, run.end_time_s);
        for f in [LocalFilter::Complementary, LocalFilter::Kalman] {
            let a = after.iter().find(|(g, _)| *g == f).unwrap().1.unwrap();
            let max = a.max_abs_rad.to_degrees();
            assert!(max <= 0.5, "seed {seed}, {f:?}: {max:.3} deg");
        }
        // The high-pass integrator settles at tau b(t) (2 s times up to 0.011 rad/s): it
        // reduces the drift by a factor of about 50 but does not remove it (figure 5.9).
        let hp = get(LocalFilter::HighPass).max_abs_rad.to_degrees();
        assert!(hp > 0.5 && hp < 3.0, "seed {seed}: high-pass {hp:.3} deg");
    }
    assert!((t_end - 180.0_f64).abs() < 1e-9);
    let (mean, sd) = direct_integration_drift(t_end, b0, b1, arw, k);
    let n = finals.len() as f64;
    let m = finals.iter().sum::<f64>() / n;
    assert!(
        (m - mean).abs() <= 3.0 * sd / n.sqrt(),
        "mean drift {m:.4} rad, model {mean:.4} +- {sd:.4} rad"
    );
    for d in &finals {
        assert!((d - mean).abs() <= 4.0 * sd, "{d} vs {mean} +- {sd}");
    }
    // The spread across seeds comes from the bias random walk (K^2 T^3 / 3 dominates): it must
    // be of the model's size. A "walking bias" drawn afresh each sample, as Appendix C's
    // Gyro() does, never walks and gives a spread of about 0.004 rad (the ARW alone). With 6
    // seeds a sample standard deviation below sd / 4 has a probability of about 0.2 %.
    let spread = (finals.iter().map(|d| (d - m) * (d - m)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(
        spread > sd / 4.0,
        "spread {spread:.4} rad vs model {sd:.4} rad"
    );
}

/// Figure 5.10 with a correct accelerometer model: during the roll step the accelerometer
/// sees (almost) no tilt, so the complementary and Kalman filters under-read the angle in the
/// transient (4.5 s to 5 s) by several degrees, with and without the plant's rotor drag, while
/// the gyro-only estimates follow. Without drag they keep sinking toward the accelerometer's
/// zero; with drag the accelerometer starts to read the tilt as the speed builds and they
/// recover.
#[test]
fn roll_step_transient_under_reading() {
    let mut late = Vec::new();
    for drag in [false, true] {
        let s = Scenario::filters_roll_step(5, drag);
        assert_eq!(s.config.mode, Mode::Observe);
        let run = simulate(&s).unwrap();
        assert!(run.completed());
        let transient = filter_metrics(&run, 0, 4.7, 5.0);
        let end = filter_metrics(&run, 0, 7.0, 7.5);
        let get =
            |m: &[(
                LocalFilter,
                Result<quad_sim::sim::AngleErrorMetrics, quad_sim::sim::MetricsError>,
            )],
             f: LocalFilter| m.iter().find(|(g, _)| *g == f).unwrap().1.unwrap();
        for f in [LocalFilter::Complementary, LocalFilter::Kalman] {
            // Estimate minus truth, mean over 4.7 s to 5 s: below -3 degrees.
            let under = get(&transient, f).final_error_rad.to_degrees();
            assert!(under < -3.0, "drag {drag}, {f:?}: {under:.2} deg");
        }
        let direct = get(&transient, LocalFilter::DirectIntegration)
            .max_abs_rad
            .to_degrees();
        assert!(
            direct < 1.0,
            "direct integral off by {direct:.2} deg in 0.5 s"
        );
        late.push(
            get(&end, LocalFilter::Complementary)
                .final_error_rad
                .to_degrees(),
        );
        // The accelerometer's own roll, atan2(a_y, a_z), at 5 s: far below the true 15 deg.
        let at5 = run.samples.iter().find(|s| s.t_s >= 5.0).unwrap();
        let acc_roll = at5.accel_m_s2[1].atan2(at5.accel_m_s2[2]).to_degrees();
        assert!(
            acc_roll.abs() < 5.0,
            "drag {drag}: accelerometer roll {acc_roll:.2} deg"
        );
    }
    // Without drag the complementary filter ends near 0 (error about -15 deg); with drag it
    // has recovered a good part of the angle.
    assert!(late[0] < -12.0, "{late:?}");
    assert!(late[1] > late[0] + 5.0, "{late:?}");
}

/// Equations 4.33 and 4.34 give the acceleration along the drone's heading (forward, left);
/// the global filters integrate earth-frame x and y. At yaw 0 they coincide; at a constant yaw
/// of 45 degrees the acceleration must be rotated by the yaw first. The filter bank observes
/// a realistic point-to-point flight at yaw 45 degrees (flown on the low-pass filter, 0.5 m
/// steps): with the rotation the complementary and Kalman position estimates stay close to the
/// truth through the steps; without it (4.33 and 4.34 as printed) their largest error is
/// larger (in closed loop, flying on them, the error feeds back: see the summary of
/// `cargo run --release --example thesis`). The flight is only the filters' excitation: it is
/// flown with a stiff 2.5 rad/s position loop without integral (`kp = 6.25`, `kd = 4.5`), so
/// that the steps ask for up to 3 m/s^2 (the shipped 1.75 rad/s asks for 1.5 m/s^2, and the
/// Kalman filter's error then grows by only 7 % without the rotation).
#[test]
fn global_filter_acceleration_needs_the_yaw_rotation() {
    let errors = |rotate: bool| -> [f64; 2] {
        let mut models = quad_sim::sim::Models::experiments();
        models.bank.rotate_acceleration_by_yaw = rotate;
        for p in [&mut models.flight.global.x, &mut models.flight.global.y] {
            (p.kp, p.kd, p.ki) = (6.25, 4.5, 0.0);
        }
        let mut s = Scenario::point_to_point(SimConfig::realistic(8), GlobalFilter::LowPass);
        if let quad_sim::sim::Reference::Waypoints { yaw_rad, .. } = &mut s.reference {
            *yaw_rad = 45_f64.to_radians();
        }
        let run = quad_sim::sim::simulate_with(&s, &models).unwrap();
        assert!(run.completed());
        [1, 2].map(|k| {
            run.samples
                .iter()
                .map(|p| (p.bank_x_m[k] - p.position_m[0]).hypot(p.bank_y_m[k] - p.position_m[1]))
                .fold(0.0, f64::max)
        })
    };
    let good = errors(true);
    let printed = errors(false);
    eprintln!("largest error at yaw 45: rotated {good:?}, as printed {printed:?}");
    // Complementary: 6 cm with the rotation, 16 cm without (seed 8). The Kalman filter trusts
    // the camera more (its gain follows sigma_z = 2.5 cm): 5.1 cm and 6.2 cm.
    assert!(printed[0] > 2.0 * good[0], "{printed:?} vs {good:?}");
    assert!(printed[1] > 1.1 * good[1], "{printed:?} vs {good:?}");
}

/// The FlightController's own position filters run in the earth frame, so it must rotate the
/// heading-frame acceleration of 4.33/4.34 by the yaw before it feeds them (see
/// docs/errata.md). Flying the realistic circle on the complementary and on the Kalman filter,
/// the radial error at yaw 45 degrees stays close to the one at yaw 0 (without the rotation
/// the complementary circle diverged and the Kalman one reached 23 % of the radius, against
/// 10 % and 4 % at yaw 0, seed 1).
#[test]
fn flight_controller_position_filters_work_at_any_yaw() {
    for filter in [GlobalFilter::Complementary, GlobalFilter::Kalman] {
        let radial = |yaw_deg: f64| {
            let s = Scenario::circle(SimConfig::realistic(1), filter, yaw_deg.to_radians(), 1.0);
            let run = quad_sim::sim::simulate(&s).unwrap();
            assert!(run.completed(), "{filter:?} at yaw {yaw_deg} diverged");
            circle_metrics(&run).unwrap().0
        };
        let (at_0, at_45) = (radial(0.0), radial(45.0));
        eprintln!("{filter:?}: {at_0:.2} % at yaw 0, {at_45:.2} % at yaw 45");
        // Yaw changes only which noise samples fall where: allow 30 % plus one point.
        assert!(
            at_45 < 1.3 * at_0 + 1.0,
            "{filter:?}: {at_45} % at 45 vs {at_0} % at 0"
        );
    }
}
