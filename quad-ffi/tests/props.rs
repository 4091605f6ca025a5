//! Property: any sequence of finite samples and set points, through the exported step, yields
//! motor commands within 0..1 and 0..511, never NaN, PWM the rounded fraction, and estimates
//! that are never NaN, references that are always finite.

#![allow(unsafe_code, reason = "the tests call the C ABI")]

use core::ptr::null_mut;

use proptest::prelude::*;
use quad_ffi::*;

/// Finite floats of every magnitude (normal, subnormal, zero, both signs), and a share of
/// plausible flight values so that the controller also flies.
fn finite() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -5.0f32..5.0,
        1 => prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO,
    ]
}

#[derive(Debug, Clone)]
struct Step {
    sample: QuadSample,
    setpoint: QuadSetpoint,
    fix: Option<QuadPositionFix>,
}

fn step() -> impl Strategy<Value = Step> {
    let dt = prop_oneof![4 => 0.001f64..0.02, 1 => -1.0f64..1.0, 1 => prop::num::f64::ANY];
    let sample = (
        dt,
        [finite(), finite(), finite(), finite(), finite(), finite()],
        0.0f32..800.0,
        any::<bool>(),
    )
        .prop_map(|(dt_s, [ax, ay, az, gx, gy, gz], h_cm, new)| QuadSample {
            dt_s,
            ax_g: ax * 0.2,
            ay_g: ay * 0.2,
            az_g: 1.0 + az * 0.2,
            gx_rad_s: gx,
            gy_rad_s: gy,
            gz_rad_s: gz,
            h_cm,
            h_meas: i32::from(new),
        });
    let setpoint = (
        finite(),
        finite(),
        finite(),
        prop_oneof![0.0f32..700.0, finite()],
        any::<bool>(),
        finite(),
        finite(),
    )
        .prop_map(|(p, r, y, h, hold, xt, yt)| QuadSetpoint {
            pitch_rad: p * 0.1,
            roll_rad: r * 0.1,
            yaw_rad: y,
            height_cm: h,
            position_hold: i32::from(hold),
            x_target_m: xt,
            y_target_m: yt,
        });
    let fix = prop::option::weighted(
        0.15,
        (finite(), finite()).prop_map(|(x_m, y_m)| QuadPositionFix { x_m, y_m }),
    );
    (sample, setpoint, fix).prop_map(|(sample, setpoint, fix)| Step {
        sample,
        setpoint,
        fix,
    })
}

fn check(out: &QuadOutput) -> Result<(), TestCaseError> {
    for (m, p) in out.motor.iter().zip(out.pwm) {
        prop_assert!((0.0..=1.0).contains(m), "motor {} outside 0..1", m);
        prop_assert!(p <= 511, "PWM {} above 511", p);
        prop_assert_eq!(
            p,
            (m * 511.0).round() as u16,
            "PWM is not the rounded fraction"
        );
    }
    let e = &out.estimate;
    let values = [
        e.roll_rad,
        e.pitch_rad,
        e.yaw_rad,
        e.body_rate_rad_s[0],
        e.body_rate_rad_s[1],
        e.body_rate_rad_s[2],
        e.height_m,
        e.vertical_speed_m_s,
        e.x_m,
        e.y_m,
        e.vx_m_s,
        e.vy_m_s,
    ];
    prop_assert!(
        values.iter().all(|v| v.is_finite()),
        "non-finite estimate {:?}",
        e
    );
    prop_assert!(!e.fix_age_s.is_nan());
    let r = &out.reference;
    prop_assert!(
        [r.roll_rad, r.pitch_rad, r.yaw_rad, r.height_m]
            .iter()
            .all(|v| v.is_finite()),
        "non-finite reference {:?}",
        r
    );
    prop_assert!(
        out.motor_speed_rad_s
            .iter()
            .all(|w| w.is_finite() && *w >= 0.0)
    );
    Ok(())
}

proptest! {
    // Sequences of up to 300 samples (1.5 s of flight); 48 cases keep the debug run short.
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn finite_sequences_give_commands_in_range(steps in prop::collection::vec(step(), 1..300)) {
        let config = QuadConfig::default();
        let mut ctl = null_mut();
        // SAFETY: valid pointers.
        prop_assert_eq!(unsafe { quad_controller_new(&config, &mut ctl) }, QuadStatus::Ok);
        let mut result = Ok(());
        for s in &steps {
            let mut out = QuadOutput::default();
            let fix = s.fix.as_ref().map_or(core::ptr::null(), |f| f as *const QuadPositionFix);
            // SAFETY: live controller and valid pointers.
            let status = unsafe { quad_controller_step(ctl, &s.sample, &s.setpoint, fix, &mut out) };
            if status == QuadStatus::Internal {
                result = Err(TestCaseError::fail(format!("panic caught for {s:?}")));
                break;
            }
            if let Err(e) = check(&out) {
                result = Err(e);
                break;
            }
        }
        // SAFETY: created above, freed once.
        unsafe { quad_controller_free(ctl) };
        result?;
    }
}
