use core::f64::consts::PI;

use super::*;

fn thesis_scenarios() -> Vec<Scenario> {
    let p = SimConfig::perfect;
    let mut v = vec![
        Scenario::height_steps(p()),
        Scenario::attitude_step("roll", 0.26, 1.0, 1.0, p()),
        Scenario::filters_at_rest(3),
        Scenario::filters_roll_step(3, true),
        Scenario::hover(p(), 10.0),
    ];
    for f in GlobalFilter::ALL {
        v.push(Scenario::point_to_point(p(), f));
        v.push(Scenario::circle(p(), f, 0.0, 1.0));
        v.push(Scenario::circle(p(), f, PI / 4.0, 1.0));
    }
    v
}

#[test]
fn thesis_scenarios_are_valid_and_round_trip_through_json() {
    for s in thesis_scenarios() {
        assert_eq!(s.validate(), Ok(()), "{}", s.name);
        let back = Scenario::from_json(&s.to_json()).unwrap();
        assert_eq!(back, s);
    }
}

#[test]
fn circle_stays_inside_the_camera_area() {
    let s = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0);
    for k in 0..=400 {
        let p = s
            .reference
            .setpoint(f64::from(k) * 0.05)
            .position_m
            .unwrap();
        assert!(p[0] > CAMERA_X_RANGE_M[0] && p[0] < CAMERA_X_RANGE_M[1]);
        assert!(p[1] > CAMERA_Y_RANGE_M[0] && p[1] < CAMERA_Y_RANGE_M[1]);
    }
}

#[test]
fn circle_velocity_is_the_derivative_of_position() {
    let s = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0);
    let h = 1e-5;
    for t in [1.5, 4.0, 13.3] {
        let a = s.reference.setpoint(t - h).position_m.unwrap();
        let b = s.reference.setpoint(t + h).position_m.unwrap();
        let v = s.reference.setpoint(t).velocity_m_s.unwrap();
        for i in 0..2 {
            approx::assert_relative_eq!((b[i] - a[i]) / (2.0 * h), v[i], epsilon = 1e-6);
        }
    }
}

#[test]
fn bad_scenario_values_name_their_field() {
    let mut s = Scenario::circle(SimConfig::perfect(), GlobalFilter::LowPass, 0.0, 1.0);
    if let Reference::Circle { radius_m, .. } = &mut s.reference {
        *radius_m = -0.6;
    }
    let e = s.validate().unwrap_err();
    assert!(e.to_string().contains("reference.circle.radius_m"), "{e}");

    let mut s = Scenario::height_steps(SimConfig::perfect());
    if let Reference::Local { steps } = &mut s.reference {
        steps[2].at_s = 0.5; // out of order
    }
    let e = s.validate().unwrap_err();
    assert!(
        e.to_string().contains("reference.local.steps[2].at_s"),
        "{e}"
    );

    let mut s = Scenario::height_steps(SimConfig::perfect());
    s.config.camera_rate_hz = f64::NAN;
    let e = s.validate().unwrap_err();
    assert!(e.to_string().contains("config.camera_rate_hz"), "{e}");

    let json = s.to_json().replace("\"duration_s\"", "\"duration\"");
    let e = Scenario::from_json(&json).unwrap_err();
    assert!(e.to_string().contains("duration"), "{e}");
}
