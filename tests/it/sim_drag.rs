//! Drag and wind in the closed loop: zero drag is the drag-free run bit for bit; drag and wind
//! reach the accelerometer; scenario files take them; turbulence is seeded.

use quad_dynamics::AirResistance;
use quad_sim::sim::{
    AirResistanceConfig, ConfigError, Drag, GustConfig, Models, Run, Scenario, SimConfig,
    TurbulenceConfig, WindConfig, simulate, simulate_with,
};

/// A realistic 15 degree roll step (take-off pre-roll included): the drone picks up speed, so
/// every drag term would act.
fn roll_step(drag: Drag) -> Scenario {
    let mut config = SimConfig::realistic(3);
    config.drag = drag;
    Scenario::attitude_step("roll", 15_f64.to_radians(), 1.0, 1.5, config)
}

fn same_samples(a: &Run, b: &Run) -> bool {
    a.samples.len() == b.samples.len()
        && a.samples.iter().zip(&b.samples).all(|(x, y)| {
            x.values()
                .iter()
                .zip(y.values())
                .all(|(p, q)| p.to_bits() == q.to_bits())
        })
}

/// Drag coefficients of zero give the drag-free trajectory bit for bit (every recorded number,
/// compared by its bits), whichever way the zero is asked for; and the drag does change it.
#[test]
fn zero_drag_is_the_drag_free_run_bit_for_bit() {
    let off = simulate(&roll_step(Drag::Off)).unwrap();
    let zero = AirResistanceConfig::from_air_resistance(&AirResistance::none());
    let custom_zero = simulate(&roll_step(Drag::Custom(zero))).unwrap();
    let models = Models {
        air_resistance: AirResistance::none(),
        ..Models::experiments()
    };
    let auto_zero = simulate_with(&roll_step(Drag::Auto), &models).unwrap();
    assert!(off.completed() && !off.samples.is_empty());
    assert!(same_samples(&off, &custom_zero));
    assert!(same_samples(&off, &auto_zero));
    let with_drag = simulate(&roll_step(Drag::Auto)).unwrap();
    assert!(!same_samples(&off, &with_drag));
}

/// Hovering in place in a steady 2 m/s wind toward earth +x: the drone holds its point by
/// leaning into the wind (negative pitch), and the accelerometer reads the rotor drag along body
/// x, `mu S w / m` with `S` the summed rotor speed (about 0.93 m/s^2), which it would not without
/// drag (zero: the thrust has no body-x part). Mean over the last 5 s of 15 s; the reading's
/// noise (0.03 G per sample, 1000 samples) averages to 0.01 m/s^2, the pitch's slow sway a
/// little more; 10 % is several times both.
#[test]
fn drag_and_wind_reach_the_accelerometer() {
    let mut config = SimConfig::realistic(5);
    config.wind.constant_m_s = [2.0, 0.0, 0.0];
    let mut s = Scenario::hover(config, 15.0);
    s.config.record_rate_hz = 200.0;
    let run = simulate(&s).unwrap();
    assert!(run.completed(), "{:?}", run.outcome);
    let tail: Vec<_> = run.samples.iter().filter(|x| x.t_s >= 10.0).collect();
    let n = tail.len() as f64;
    let accel_x = tail.iter().map(|x| x.accel_m_s2[0]).sum::<f64>() / n;
    let pitch = tail.iter().map(|x| x.euler_rad[1]).sum::<f64>() / n;
    let rotor_sum = tail
        .iter()
        .map(|x| x.rotor_rad_s.iter().sum::<f64>())
        .sum::<f64>()
        / n;
    let air = AirResistance::ar_drone_estimate();
    let mass = quad_dynamics::ArDrone::thesis().mass_kg;
    let expect = air.rotor_drag_x_n_s2_per_m_rad * rotor_sum * 2.0 / mass;
    assert!(
        (accel_x - expect).abs() < 0.1 * expect,
        "accelerometer x {accel_x:.3} m/s^2, rotor drag {expect:.3} m/s^2"
    );
    // Leaning into the wind: the thrust's earth -x part balances the drag, tan(pitch) = -drag/W.
    assert!(
        pitch < -2_f64.to_radians(),
        "pitch {:.2} deg",
        pitch.to_degrees()
    );
    let x0 = run.scenario.initial_position_m[0];
    let drift = tail
        .iter()
        .map(|x| (x.position_m[0] - x0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 0.3, "held within {drift:.2} m of its point");
}

/// Scenario files take the drag switch and the wind, and a bad value names its field.
#[test]
fn scenario_files_take_drag_and_wind() {
    let mut s = Scenario::hover(SimConfig::realistic(1), 2.0);
    s.config.drag = Drag::Off;
    s.config.wind = WindConfig {
        constant_m_s: [0.5, -0.5, 0.0],
        gust: Some(GustConfig {
            start_s: 1.0,
            duration_s: 0.5,
            peak_m_s: [0.0, 2.0, 0.0],
        }),
        turbulence: Some(TurbulenceConfig {
            altitude_m: 1.0,
            wind_speed_20ft_m_s: 3.0,
            airspeed_m_s: 1.0,
            heading_rad: 0.0,
        }),
        ..WindConfig::default()
    };
    let json = s.to_json();
    assert!(json.contains("\"drag\": \"off\""), "{json}");
    assert_eq!(Scenario::from_json(&json).unwrap(), s);
    let bad = json.replace("\"airspeed_m_s\": 1.0", "\"airspeed_m_s\": 0.0");
    match Scenario::from_json(&bad) {
        Err(ConfigError::NonPhysical { field, .. }) => {
            assert_eq!(field, "config.wind.turbulence.airspeed_m_s")
        }
        other => panic!("{other:?}"),
    }
    // A file without the new keys flies the defaults: drag by mode, still air.
    let old = json.replace("\"drag\": \"off\",", "").replace(
        &json[json.find("\"wind\"").unwrap()..json.find("\"body_drag\"").unwrap()],
        "",
    );
    let parsed = Scenario::from_json(&old).unwrap();
    assert_eq!(parsed.config.drag, Drag::Auto);
    assert!(parsed.config.wind.is_still());
}

/// Turbulence is seeded: the same seed flies the same gusts, another seed others.
#[test]
fn turbulence_is_seeded() {
    let fly = |seed: u64| {
        let mut config = SimConfig::realistic(seed);
        config.wind.turbulence = Some(TurbulenceConfig {
            altitude_m: 1.0,
            wind_speed_20ft_m_s: 5.0,
            airspeed_m_s: 2.0,
            heading_rad: 0.3,
        });
        let mut s = Scenario::hover(config, 3.0);
        s.config.record_rate_hz = 50.0;
        simulate(&s).unwrap()
    };
    let (a, b, c) = (fly(11), fly(11), fly(12));
    assert!(same_samples(&a, &b));
    assert!(!same_samples(&a, &c));
}

fn row(out: &quad_sim::sim::ExperimentOutput, exp: &str, metric: &str) -> f64 {
    out.rows
        .iter()
        .find(|r| r.experiment == exp && r.metric == metric)
        .and_then(|r| r.value)
        .unwrap_or_else(|| panic!("no row {exp} {metric}"))
}

/// 5.3.2, the sign of the thesis' deficit: in the realistic 15 degree roll and pitch steps the
/// drone's own estimate (what the thesis plotted) falls short of the reference with drag, by
/// more than without (the flapping moment resists the speed the tilt builds). The size is not
/// the thesis' 3 to 4 degrees with the estimated coefficients (the summary rows say so), and
/// the true angle exceeds the reference in both runs (the high-pass estimate decays).
#[test]
fn drag_gives_the_estimate_a_deficit_at_speed() {
    let out = quad_sim::sim::drag_attitude_deficit(1).unwrap();
    for name in ["roll", "pitch"] {
        let with = row(&out, &format!("drag_{name}_step"), "estimate_deficit");
        let without = row(&out, &format!("drag_free_{name}_step"), "estimate_deficit");
        assert!(
            with > 0.5 && with > without + 0.5,
            "{name}: {with:.2} vs {without:.2} deg"
        );
        let truth = row(&out, &format!("drag_{name}_step"), "true_deficit");
        assert!(truth < 0.0, "{name}: true deficit {truth:.2} deg");
        // Drag slows the drone the tilt accelerates.
        let v_with = row(&out, &format!("drag_{name}_step"), "speed_at_end_of_hold");
        let v_without = row(
            &out,
            &format!("drag_free_{name}_step"),
            "speed_at_end_of_hold",
        );
        assert!(
            v_with < v_without,
            "{name}: {v_with:.2} vs {v_without:.2} m/s"
        );
    }
}

/// 5.4: point to point with drag lags the drag-free simulation (same seed, same noise).
#[test]
fn point_to_point_with_drag_lags_the_drag_free_run() {
    let out = quad_sim::sim::drag_point_to_point(1).unwrap();
    let lag = row(&out, "drag_point_to_point", "path_lag_behind_drag_free");
    assert!(lag >= 0.02, "lag {lag} s");
}

/// 5.3.1: after the roll step's transient, the complementary and Kalman estimates trend up
/// toward the truth with drag, and down toward the accelerometer's zero without.
#[test]
fn filters_return_toward_the_truth_only_with_drag() {
    let out = quad_sim::sim::filters_roll_step(1).unwrap();
    for f in ["complementary", "kalman"] {
        let with = row(&out, "filters_roll_step_drag", &format!("{f}_steady_trend"));
        let without = row(&out, "filters_roll_step", &format!("{f}_steady_trend"));
        assert!(
            with > 0.2 && without < -0.2,
            "{f}: {with:.2} vs {without:.2} deg/s"
        );
    }
}
