//! The identified AR.Drone parameters, their validation and the hover point.

use approx::assert_relative_eq;
use nalgebra::Vector3;
use quad_dynamics::{ArDrone, MotorMapError, ParamsError};

#[test]
fn thesis_values_in_si_units() {
    let p = ArDrone::thesis();
    assert_eq!(p.mass_kg, 0.4305);
    assert_eq!(ArDrone::thesis_drone_2().mass_kg, 0.4365);
    assert_relative_eq!(
        p.inertia_kg_m2,
        Vector3::new(2.04016e-3, 1.56771e-3, 3.51779e-3),
        max_relative = 1e-12
    );
    // 9.14e-6 g/RPM^2 = 9.14e-9 kg * 9.81 m/s^2 / (2 pi / 60 rad/s)^2.
    let rpm = 2.0 * core::f64::consts::PI / 60.0;
    assert_relative_eq!(
        p.propeller_thrust_coefficient,
        9.14e-9 * 9.81 / (rpm * rpm),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        p.propeller_drag_coefficient,
        2.38e-9 / (rpm * rpm),
        max_relative = 1e-12
    );
    assert_eq!(p.arm_length_m, 0.20);
    assert_eq!(p.motor_time_constant_s, None);
    assert_eq!(p.linear_drag_n_s_m, None);
    p.validate().unwrap();
}

/// Equation 3.3 prints the inertia in "g cm^3". Only g cm^2 gives a physical body: radius of
/// gyration of a few cm for a 43 cm, 0.43 kg drone, and the triangle inequality. kg cm^2
/// would give radii of gyration of metres.
#[test]
fn inertia_unit_is_g_cm2() {
    let p = ArDrone::thesis();
    for i in p.inertia_kg_m2.iter() {
        let radius_of_gyration_m = (i / p.mass_kg).sqrt();
        assert!(
            (0.03..0.2).contains(&radius_of_gyration_m),
            "{radius_of_gyration_m}"
        );
        // Read as kg cm^2 (1e3 times larger): radius > 1.5 m, more than the drone's size.
        assert!((i * 1e3 / p.mass_kg).sqrt() > 1.5);
    }
    let i = p.inertia_kg_m2;
    assert!(i.x + i.y >= i.z && i.y + i.z >= i.x && i.z + i.x >= i.y);
}

#[test]
fn hover_point() {
    let p = ArDrone::thesis();
    let h = p.hover().unwrap();
    assert_relative_eq!(
        h.thrust_per_rotor_n,
        0.4305 * 9.81 / 4.0,
        max_relative = 1e-15
    );
    // Four rotors at the hover speed carry the weight (2.16).
    assert_relative_eq!(
        4.0 * p.motor_thrust_coefficient() * h.motor_speed_rad_s.powi(2),
        p.mass_kg * p.gravity_m_s2,
        max_relative = 1e-14
    );
    // Independent of g: 4 * 9.14e-6 g/RPM^2 * rpm_p^2 = 430.5 g.
    assert_relative_eq!(
        h.propeller_speed_rpm,
        (430.5_f64 / (4.0 * 9.14e-6)).sqrt(),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        h.motor_speed_rpm,
        h.propeller_speed_rpm * 68.0 / 8.0,
        max_relative = 1e-12
    );
    assert_relative_eq!(h.motor_speed_rpm, 29167.7, epsilon = 0.1);
    // Inside the identified map, and in the 0xff..0x1ff band chapter 4 flies in.
    assert_relative_eq!(h.command, 317.99, epsilon = 0.01);
    assert!((255.0..=511.0).contains(&h.command));
    let h2 = ArDrone::thesis_drone_2().hover().unwrap();
    assert!(h2.command > h.command);
}

#[test]
fn hover_out_of_range_is_reported() {
    let heavy = ArDrone {
        mass_kg: 2.0,
        ..ArDrone::thesis()
    };
    assert_eq!(heavy.hover(), Err(ParamsError::HoverOutOfRange));
}

#[test]
fn validation_rejects_every_bad_field() {
    let ok = ArDrone::thesis();
    type Case = (fn(&mut ArDrone), ParamsError);
    let cases: [Case; 14] = [
        (|p| p.mass_kg = -0.1, ParamsError::Mass),
        (|p| p.mass_kg = f64::NAN, ParamsError::Mass),
        (|p| p.inertia_kg_m2.y = 0.0, ParamsError::Inertia),
        (|p| p.inertia_kg_m2.z = f64::INFINITY, ParamsError::Inertia),
        (|p| p.inertia_kg_m2.z = 1.0, ParamsError::InertiaTriangle),
        (|p| p.gravity_m_s2 = -9.81, ParamsError::Gravity),
        (|p| p.arm_length_m = 0.0, ParamsError::ArmLength),
        (
            |p| p.propeller_thrust_coefficient = -1e-6,
            ParamsError::ThrustCoefficient,
        ),
        (
            |p| p.propeller_drag_coefficient = f64::NAN,
            ParamsError::DragCoefficient,
        ),
        (|p| p.gear.motor_teeth = 0.0, ParamsError::GearRatio),
        (
            |p| p.motor_map.command_min = 600.0,
            ParamsError::MotorMap(MotorMapError::InvalidMap),
        ),
        (
            |p| p.motor_time_constant_s = Some(0.0),
            ParamsError::MotorTimeConstant,
        ),
        (
            |p| p.linear_drag_n_s_m = Some(Vector3::new(0.1, -0.1, 0.1)),
            ParamsError::LinearDrag,
        ),
        (
            |p| p.linear_drag_n_s_m = Some(Vector3::new(0.1, f64::NAN, 0.1)),
            ParamsError::LinearDrag,
        ),
    ];
    for (break_it, expected) in cases {
        let mut p = ok;
        break_it(&mut p);
        assert_eq!(p.validate(), Err(expected));
        assert_eq!(quad_dynamics::Model::new(p).err(), Some(expected));
        assert!(p.hover().is_err());
        // Every error explains itself.
        assert!(!expected.to_string().is_empty());
    }
    // Options that are on and valid pass.
    let with_options = ArDrone {
        motor_time_constant_s: Some(0.05),
        linear_drag_n_s_m: Some(Vector3::new(0.1, 0.1, 0.2)),
        ..ok
    };
    with_options.validate().unwrap();
}
