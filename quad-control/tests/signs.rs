//! Sign conventions checked against first principles with the quad-dynamics plant: what each
//! channel of the mixer does to the body, and which way a tilt pushes the drone.

use approx::assert_relative_eq;
use quad_control::{
    ChannelCommand, GlobalConfig, GlobalController, PositionEstimate, mix_rpm,
    tilt_compensation_speed,
};
use quad_dynamics::{ArDrone, EulerAngles, Input, Model, State};

fn model() -> Model {
    Model::new(ArDrone::thesis()).unwrap()
}

fn hover_speed() -> f64 {
    ArDrone::thesis().hover().unwrap().motor_speed_rad_s
}

/// Body angular acceleration and earth acceleration for a channel command at hover.
fn response(c: ChannelCommand, attitude: EulerAngles<f64>) -> ([f64; 3], [f64; 3]) {
    let m = model();
    let state = State {
        motor_speed_rad_s: [hover_speed(); 4],
        ..State::from_euler(attitude)
    };
    let w = mix_rpm(&c).map(f64::from);
    let d = m.derivative(&state, &Input::MotorSpeedRadS(w));
    let a = d.acceleration_earth_m_s2(&state);
    let wd = d.angular_acceleration_body_rad_s2;
    ([wd.x, wd.y, wd.z], [a.x, a.y, a.z])
}

fn at_hover(roll: f32, pitch: f32, yaw: f32) -> ChannelCommand {
    ChannelCommand {
        thrust: hover_speed() as f32,
        roll,
        pitch,
        yaw,
    }
}

/// Each channel of eq. 4.4 turns the body about its own axis, in the positive sense, and
/// nothing else (2.4's "basic movements"; the pitch case speeds up the rear motors 3 and 4,
/// not "1 and 4" as 2.4's text says).
#[test]
fn each_mixer_channel_turns_the_body_the_positive_way() {
    let level = EulerAngles::new(0.0, 0.0, 0.0);
    for axis in 0..3 {
        let mut c = at_hover(0.0, 0.0, 0.0);
        match axis {
            0 => c.roll = 50.0,
            1 => c.pitch = 50.0,
            _ => c.yaw = 50.0,
        }
        let (wd, _) = response(c, level);
        for (k, a) in wd.iter().enumerate() {
            if k == axis {
                assert!(*a > 0.1, "axis {axis}: {wd:?}");
            } else {
                assert!(
                    a.abs() < 1e-6 * wd[axis].abs().max(1.0),
                    "axis {axis}: {wd:?}"
                );
            }
        }
    }
    // Positive pitch: rear motors (2, 3) faster, front (0, 1) slower.
    let m = mix_rpm(&at_hover(0.0, 50.0, 0.0));
    assert!(m[2] > m[0] && m[3] > m[1] && m[0] == m[1] && m[2] == m[3]);
}

/// A positive roll (right side down) accelerates the drone toward earth -y (y left), a positive
/// pitch (nose down) toward +x: thesis 4.25 with positive gains would push the drone away from
/// its y set point, so the global controller commands `phi_ref = -(PID on y)`.
#[test]
fn positive_roll_accelerates_toward_minus_y() {
    let k = tilt_compensation_speed(0.1, 0.0, 1.0);
    let c = ChannelCommand {
        thrust: hover_speed() as f32 * k,
        roll: 0.0,
        pitch: 0.0,
        yaw: 0.0,
    };
    let (_, a) = response(c, EulerAngles::new(0.1, 0.0, 0.0));
    assert!(a[1] < -0.9, "roll +0.1 rad: {a:?}");
    // The tilt compensation holds the height: g tan(phi) sideways, nothing vertical.
    assert_relative_eq!(a[1], -9.81 * 0.1f64.tan(), max_relative = 1e-5);
    assert_relative_eq!(a[2], 0.0, epsilon = 1e-5);
    let (_, a) = response(c, EulerAngles::new(0.0, 0.1, 0.0));
    assert!(a[0] > 0.9, "pitch +0.1 rad: {a:?}");

    // And the global controller asks for the right tilt at yaw 0 ...
    let mut g = GlobalController::new(GlobalConfig::ardrone()).unwrap();
    let r = g
        .update(0.0, 0.5, &PositionEstimate::default(), 0.0, 0.04)
        .unwrap();
    assert!(r.roll_rad < -0.01, "target +y needs negative roll: {r:?}");
    assert_relative_eq!(r.pitch_rad, 0.0, epsilon = 1e-6);
    // ... and at yaw 180 degrees, where the body axes are reversed.
    let mut g = GlobalController::new(GlobalConfig::ardrone()).unwrap();
    let r = g
        .update(
            0.5,
            0.0,
            &PositionEstimate::default(),
            core::f32::consts::PI,
            0.04,
        )
        .unwrap();
    assert!(
        r.pitch_rad < -0.01,
        "target +x behind the drone needs nose up: {r:?}"
    );
}

/// The square root of 4.1: speeds scaled by `1/sqrt(cos phi cos theta)` give a vertical thrust
/// equal to the weight at any tilt (thrust goes with the speed squared, 2.16); the pseudo code's
/// `1/(cos theta cos psi)` (yaw instead of roll, no root) does not.
#[test]
fn tilt_compensation_restores_the_vertical_thrust() {
    for (roll, pitch, yaw) in [
        (0.2f64, 0.0f64, 0.0f64),
        (0.1, -0.25, 1.0),
        (0.3, 0.2, -2.0),
    ] {
        let k = tilt_compensation_speed(roll as f32, pitch as f32, 1.0);
        let c = ChannelCommand {
            thrust: hover_speed() as f32 * k,
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
        };
        let (_, a) = response(c, EulerAngles::new(roll, pitch, yaw));
        assert_relative_eq!(a[2], 0.0, epsilon = 1e-4);

        let pseudo = 1.0 / (pitch.cos() * yaw.cos());
        let c = ChannelCommand {
            thrust: (hover_speed() * pseudo) as f32,
            ..c
        };
        let (_, a) = response(c, EulerAngles::new(roll, pitch, yaw));
        assert!(
            a[2].abs() > 0.05,
            "the pseudo code's factor would hold height: {a:?}"
        );
    }
}
