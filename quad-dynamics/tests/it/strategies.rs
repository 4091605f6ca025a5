//! Property-test strategies and configuration shared by the modules of this test binary.

use core::f64::consts::PI;
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quad_dynamics::{EulerAngles, Input, State};

/// Fixed seed (reproducible CI), no regression files written into the tree.
pub(crate) fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_2012),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

pub(crate) fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-range..range, -range..range, -range..range).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

/// A state anywhere in the flight envelope (and beyond): any attitude, speeds up to 10 m/s,
/// rates up to 10 rad/s.
pub(crate) fn any_state() -> impl Strategy<Value = State> {
    (
        vec3(10.0),
        vec3(10.0),
        (-PI..PI, -1.5..1.5f64, -PI..PI),
        vec3(10.0),
        [
            0.0..4000.0f64,
            0.0..4000.0f64,
            0.0..4000.0f64,
            0.0..4000.0f64,
        ],
    )
        .prop_map(|(pos, vel, (r, p, y), rate, motors)| State {
            position_m: pos,
            velocity_body_m_s: vel,
            attitude: EulerAngles::new(r, p, y).to_quaternion(),
            angular_velocity_body_rad_s: rate,
            motor_speed_rad_s: motors,
        })
}

pub(crate) fn motor_input() -> impl Strategy<Value = Input> {
    [
        0.0..4261.0f64,
        0.0..4261.0f64,
        0.0..4261.0f64,
        0.0..4261.0f64,
    ]
    .prop_map(Input::MotorSpeedRadS)
}
