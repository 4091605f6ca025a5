//! Property tests of the mixers: limits always hold, feasible demands are reproduced exactly,
//! infeasible ones keep the priority order, and the RPM-domain mixing inverts exactly.

use approx::assert_relative_eq;
use proptest::prelude::*;
use quad_control::{ChannelCommand, MotorLimits, PhysicalAllocator, RpmMixer, mix_rpm, unmix_rpm};
use quad_dynamics::Allocation;

/// Any finite f32, from subnormal to f32::MAX, both signs.
fn finite() -> impl Strategy<Value = f32> {
    any::<f32>().prop_filter("finite", |x| x.is_finite())
}

fn any_demand() -> impl Strategy<Value = ChannelCommand> {
    (finite(), finite(), finite(), finite()).prop_map(|(thrust, roll, pitch, yaw)| ChannelCommand {
        thrust,
        roll,
        pitch,
        yaw,
    })
}

/// Demands of the size a controller produces (rotor speeds up to 10^4 rad/s).
fn moderate_demand() -> impl Strategy<Value = ChannelCommand> {
    (
        0.0f32..6000.0,
        -3000.0f32..3000.0,
        -3000.0f32..3000.0,
        -3000.0f32..3000.0,
    )
        .prop_map(|(thrust, roll, pitch, yaw)| ChannelCommand {
            thrust,
            roll,
            pitch,
            yaw,
        })
}

fn limits() -> impl Strategy<Value = MotorLimits> {
    (0.0f32..2000.0, 10.0f32..4000.0).prop_map(|(min, span)| MotorLimits {
        min,
        max: min + span,
    })
}

fn spread(v: &[f32; 4]) -> f32 {
    v.iter().fold(f32::MIN, |a, &b| a.max(b)) - v.iter().fold(f32::MAX, |a, &b| a.min(b))
}

/// The per-motor roll/pitch and yaw parts of eq. 4.4.
fn parts(c: &ChannelCommand) -> ([f32; 4], [f32; 4]) {
    let rp = mix_rpm(&ChannelCommand {
        thrust: 0.0,
        yaw: 0.0,
        ..*c
    });
    let y = mix_rpm(&ChannelCommand {
        thrust: 0.0,
        roll: 0.0,
        pitch: 0.0,
        yaw: c.yaw,
    });
    (rp, y)
}

/// Tolerance for f32 round trips through the mixer: a few ulps of the largest magnitude involved
/// (each channel is a sum of four terms, each rounded once).
fn tol(scale: f32) -> f32 {
    1e-5 * scale.max(1.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn rpm_mixer_outputs_are_always_within_limits(d in any_demand(), l in limits()) {
        let out = RpmMixer::new(l).unwrap().mix(&d).unwrap();
        for m in out.motors {
            prop_assert!(m >= l.min && m <= l.max, "{m} outside {l:?} for {d:?}");
        }
        prop_assert!(out.achieved.thrust.is_finite() && out.achieved.roll.is_finite());
    }

    #[test]
    fn rpm_mixing_then_inverse_is_identity(d in moderate_demand()) {
        let back = unmix_rpm(&mix_rpm(&d));
        let s = d.thrust.abs() + d.roll.abs() + d.pitch.abs() + d.yaw.abs();
        prop_assert!((back.thrust - d.thrust).abs() <= tol(s));
        prop_assert!((back.roll - d.roll).abs() <= tol(s));
        prop_assert!((back.pitch - d.pitch).abs() <= tol(s));
        prop_assert!((back.yaw - d.yaw).abs() <= tol(s));
    }

    #[test]
    fn inverse_then_rpm_mixing_is_identity(m in prop::array::uniform4(0.0f32..5000.0)) {
        let back = mix_rpm(&unmix_rpm(&m));
        for i in 0..4 {
            prop_assert!((back[i] - m[i]).abs() <= tol(5000.0));
        }
    }

    /// Every demand whose motors fit the limits: generate the motors, take their channels.
    #[test]
    fn feasible_demands_are_reproduced(l in limits(), u in prop::array::uniform4(0.0f32..=1.0)) {
        let motors = u.map(|u| l.min + u * (l.max - l.min));
        let demand = unmix_rpm(&motors);
        let out = RpmMixer::new(l).unwrap().mix(&demand).unwrap();
        for i in 0..4 {
            prop_assert!((out.motors[i] - motors[i]).abs() <= tol(l.max), "{:?} vs {motors:?}", out.motors);
        }
        prop_assert!((out.achieved.thrust - demand.thrust).abs() <= tol(l.max));
        prop_assert!((out.achieved.roll - demand.roll).abs() <= tol(l.max));
        prop_assert!((out.achieved.pitch - demand.pitch).abs() <= tol(l.max));
        prop_assert!((out.achieved.yaw - demand.yaw).abs() <= tol(l.max));
    }

    /// Priority: roll/pitch that fit alone are never cut for yaw or thrust; yaw that fits with
    /// them is never cut for thrust; what is cut keeps its direction and never grows.
    #[test]
    fn infeasible_demands_keep_the_priority_order(d in moderate_demand(), l in limits()) {
        let out = RpmMixer::new(l).unwrap().mix(&d).unwrap();
        let a = out.achieved;
        let range = l.max - l.min;
        let (rp, y) = parts(&d);
        let t = tol(l.max + d.roll.abs() + d.pitch.abs() + d.yaw.abs());
        if spread(&rp) <= range * (1.0 - 1e-5) {
            prop_assert!((a.roll - d.roll).abs() <= t && (a.pitch - d.pitch).abs() <= t,
                "roll/pitch fit alone but were cut: {a:?} for {d:?}");
            let both: [f32; 4] = core::array::from_fn(|i| rp[i] + y[i]);
            if spread(&both) <= range * (1.0 - 1e-5) {
                prop_assert!((a.yaw - d.yaw).abs() <= t, "yaw fit but was cut: {a:?} for {d:?}");
            }
        }
        // What is cut is cut no more than needed: a cut of roll/pitch or of yaw uses the whole
        // range (the motor spread reaches max - min), and a cut of thrust puts a motor on the
        // limit in that direction (the achieved thrust is the closest feasible one). A mixer
        // that dropped yaw or centred the thrust whenever the demand is infeasible fails here.
        let m = out.motors;
        let top = m.iter().copied().fold(f32::MIN, f32::max);
        let bottom = m.iter().copied().fold(f32::MAX, f32::min);
        let rp_cut = (a.roll - d.roll).abs() > t || (a.pitch - d.pitch).abs() > t;
        if rp_cut || (a.yaw - d.yaw).abs() > t {
            prop_assert!(top - bottom >= range - t, "cut but range unused: {m:?} for {d:?}");
        }
        if a.thrust < d.thrust - t {
            prop_assert!(top >= l.max - t, "thrust cut but no motor at max: {m:?}");
        }
        if a.thrust > d.thrust + t {
            prop_assert!(bottom <= l.min + t, "thrust raised but no motor at min: {m:?}");
        }
        // Direction of the tilt demand kept, magnitudes never grow, yaw keeps its sign.
        prop_assert!((a.roll * d.pitch - a.pitch * d.roll).abs() <= t * (d.roll.abs() + d.pitch.abs()));
        prop_assert!(a.roll.abs() <= d.roll.abs() + t && a.pitch.abs() <= d.pitch.abs() + t);
        prop_assert!(a.yaw.abs() <= d.yaw.abs() + t && a.yaw * d.yaw >= -t);
    }

    #[test]
    fn physical_allocation_is_within_limits_and_exact_when_feasible(
        d in any_demand(),
        u in prop::array::uniform4(0.0f32..=1.0),
    ) {
        let alloc = Allocation::new(1.1317e-7_f32, 3.0039e-9, 0.2).unwrap();
        let l = MotorLimits { min: 1566.6, max: 4261.0 };
        let a = PhysicalAllocator::new(alloc, l).unwrap();
        let out = a.allocate(&d).unwrap();
        for m in out.motors {
            prop_assert!(m >= l.min && m <= l.max);
        }
        // Feasible: a wrench made by speeds within the limits comes back.
        let speeds = u.map(|u| l.min + u * (l.max - l.min));
        let w = alloc.wrench_from_speed(&speeds);
        let demand = ChannelCommand { thrust: w.thrust_n, roll: w.torque_n_m.x, pitch: w.torque_n_m.y, yaw: w.torque_n_m.z };
        let out = a.allocate(&demand).unwrap();
        for i in 0..4 {
            // Squared speeds near 1.8e7 carry f32 rounding of ~2 rad^2/s^2 per term.
            prop_assert!((out.motors[i] - speeds[i]).abs() <= 0.05, "{:?} vs {speeds:?}", out.motors);
        }
    }
}

#[test]
fn thrust_is_cut_before_attitude() {
    let mixer = RpmMixer::new(MotorLimits {
        min: 1500.0,
        max: 4200.0,
    })
    .unwrap();
    let d = ChannelCommand {
        thrust: 4200.0,
        roll: 300.0,
        pitch: -200.0,
        yaw: 100.0,
    };
    let out = mixer.mix(&d).unwrap();
    assert_relative_eq!(out.achieved.roll, 300.0, max_relative = 1e-5);
    assert_relative_eq!(out.achieved.pitch, -200.0, max_relative = 1e-5);
    assert_relative_eq!(out.achieved.yaw, 100.0, max_relative = 1e-5);
    assert!(out.achieved.thrust < 4200.0);
    assert_eq!(out.limits.thrust, quad_control::Limit::Upper);
}

#[test]
fn yaw_is_cut_before_roll_and_pitch() {
    let mixer = RpmMixer::new(MotorLimits {
        min: 1500.0,
        max: 4200.0,
    })
    .unwrap();
    // Roll alone spreads the motors by 2 * 1500 / sqrt(2) = 2121 of the 2700 available.
    let d = ChannelCommand {
        thrust: 2850.0,
        roll: 1500.0,
        pitch: 0.0,
        yaw: 1000.0,
    };
    let out = mixer.mix(&d).unwrap();
    assert_relative_eq!(out.achieved.roll, 1500.0, max_relative = 1e-5);
    assert!(out.achieved.yaw > 0.0 && out.achieved.yaw < 1000.0);
    assert_eq!(out.limits.yaw, quad_control::Limit::Upper);
    assert_eq!(out.limits.roll, quad_control::Limit::Free);
}

/// A geometry whose wrench at the top speed would overflow f32 is refused: the achieved
/// wrench the allocator reports back to the PIDs must be finite for every allowed speed.
/// (With `b = 1e10`, the top speed 1e15 rad/s gives `4 b max^2 = 4e40`: infinite in f32.)
#[test]
fn a_geometry_whose_wrench_can_overflow_is_refused() {
    let extreme = Allocation::new(1e10_f32, 1e9, 1.0).unwrap();
    let limits = MotorLimits {
        min: 9e14,
        max: 1e15,
    };
    assert_eq!(
        PhysicalAllocator::new(extreme, limits).unwrap_err(),
        quad_control::MixError::InvalidGeometry
    );
    // The identified AR.Drone geometry at its limits is well inside.
    let ardrone = Allocation::new(1.1317e-7_f32, 3.0039e-9, 0.2).unwrap();
    let l = MotorLimits {
        min: 1566.6,
        max: 4261.0,
    };
    let a = PhysicalAllocator::new(ardrone, l).unwrap();
    let out = a
        .allocate(&ChannelCommand {
            thrust: 1e30,
            roll: -1e30,
            pitch: 1e30,
            yaw: 1e30,
        })
        .unwrap();
    let w = out.achieved;
    assert!(
        [w.thrust, w.roll, w.pitch, w.yaw]
            .iter()
            .all(|v| v.is_finite())
    );
}
