//! The C ABI through the exported functions: NULL for each pointer, NaN and infinity in each
//! field, dt of 0, negative and huge, set points out of range. Each gives the documented
//! status and output, and a rejected step leaves the controller as it was.

#![allow(unsafe_code, reason = "the tests call the C ABI")]

use core::ffi::CStr;
use core::ptr::{null, null_mut};

use quad_control::{FlightConfig, PWM_FULL_SCALE};
use quad_ffi::*;

/// A level drone on the ground with a fresh sonar reading, 5 ms after the previous sample.
fn level() -> QuadSample {
    QuadSample {
        dt_s: 0.005,
        ax_g: 0.0,
        ay_g: 0.0,
        az_g: 1.0,
        gx_rad_s: 0.0,
        gy_rad_s: 0.0,
        gz_rad_s: 0.0,
        h_cm: 30.0,
        h_meas: 1,
    }
}

fn level_si() -> QuadSampleSi {
    QuadSampleSi {
        dt_s: 0.005,
        az_m_s2: QUAD_G_M_S2,
        h_m: 0.3,
        h_meas: 1,
        ..QuadSampleSi::default()
    }
}

fn fly() -> QuadSetpoint {
    QuadSetpoint {
        height_cm: 80.0,
        ..QuadSetpoint::default()
    }
}

fn fly_si() -> QuadSetpointSi {
    QuadSetpointSi {
        height_m: 0.8,
        ..QuadSetpointSi::default()
    }
}

/// A controller created through the C API.
struct Handle(*mut QuadController);

impl Handle {
    fn new() -> Self {
        let mut config = QuadConfig::default();
        // SAFETY: valid out-pointer.
        assert_eq!(unsafe { quad_config_default(&mut config) }, QuadStatus::Ok);
        let mut p = null_mut();
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { quad_controller_new(&config, &mut p) },
            QuadStatus::Ok
        );
        assert!(!p.is_null());
        Self(p)
    }

    fn step(
        &self,
        s: &QuadSample,
        sp: &QuadSetpoint,
        fix: Option<&QuadPositionFix>,
    ) -> (QuadStatus, QuadOutput) {
        let mut out = QuadOutput::default();
        let fix = fix.map_or(null(), |f| f as *const QuadPositionFix);
        // SAFETY: live controller, valid pointers.
        let status = unsafe { quad_controller_step(self.0, s, sp, fix, &mut out) };
        (status, out)
    }

    fn step_si(&self, s: &QuadSampleSi, sp: &QuadSetpointSi) -> (QuadStatus, QuadOutput) {
        let mut out = QuadOutput::default();
        // SAFETY: live controller, valid pointers.
        let status = unsafe { quad_controller_step_si(self.0, s, sp, null(), &mut out) };
        (status, out)
    }

    /// A flying controller: take-off ramp under way (a rejection holds its last command as it
    /// was), motors running.
    fn flying() -> Self {
        let h = Self::new();
        for _ in 0..100 {
            let (status, _) = h.step(&level(), &fly(), None);
            assert_eq!(status, QuadStatus::Ok);
        }
        h
    }

    /// A copy of the whole controller.
    fn snapshot(&self) -> QuadController {
        // SAFETY: live controller.
        unsafe { (*self.0).clone() }
    }
}

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: created by quad_controller_new, freed once.
        unsafe { quad_controller_free(self.0) };
    }
}

/// The output the FlightController would hand back for a rejected sample now: the held one
/// with one more rejection counted.
fn held_after_rejection(before: &QuadOutput) -> QuadOutput {
    QuadOutput {
        rejected_in_row: before.rejected_in_row + 1,
        ..*before
    }
}

#[test]
fn null_config_pointers() {
    // SAFETY: NULL is allowed and checked.
    unsafe {
        assert_eq!(quad_config_default(null_mut()), QuadStatus::NullPointer);
        assert_eq!(quad_config_validate(null()), QuadStatus::NullPointer);
        let mut p = 0x10 as *mut QuadController;
        assert_eq!(quad_controller_new(null(), &mut p), QuadStatus::NullPointer);
        assert!(p.is_null(), "out is set to NULL on failure");
        let config = QuadConfig::default();
        assert_eq!(
            quad_controller_new(&config, null_mut()),
            QuadStatus::NullPointer
        );
        quad_controller_free(null_mut());
        assert_eq!(quad_controller_reset(null_mut()), QuadStatus::NullPointer);
        assert_eq!(quad_controller_kill(null_mut()), QuadStatus::NullPointer);
    }
}

#[test]
fn null_step_pointers() {
    let h = Handle::flying();
    let (_, before) = h.step(&level(), &fly(), None);
    let mut out = QuadOutput {
        rejected_in_row: 77,
        ..QuadOutput::default()
    };
    // SAFETY: NULL is allowed and checked; the rest is valid.
    unsafe {
        // NULL controller: motors off written.
        let status = quad_controller_step(null_mut(), &level(), &fly(), null(), &mut out);
        assert_eq!(status, QuadStatus::NullPointer);
        assert_eq!(out.pwm, [0; 4]);
        assert_eq!(out.mode, QuadMode::MotorsOff);
        let status = quad_controller_step_si(null_mut(), &level_si(), &fly_si(), null(), &mut out);
        assert_eq!(status, QuadStatus::NullPointer);
        assert_eq!(out.motor, [0.0; 4]);
        // NULL out: nothing computed (the controller is untouched).
        let snap = h.snapshot();
        assert_eq!(
            quad_controller_step(h.0, &level(), &fly(), null(), null_mut()),
            QuadStatus::NullPointer
        );
        assert_eq!(
            quad_controller_step_si(h.0, &level_si(), &fly_si(), null(), null_mut()),
            QuadStatus::NullPointer
        );
        assert_eq!(h.snapshot().flight_controller(), snap.flight_controller());
        // NULL sample or set point: a rejected sample, held command out.
        assert_eq!(
            quad_controller_step(h.0, null(), &fly(), null(), &mut out),
            QuadStatus::NullPointer
        );
        assert_eq!(out, held_after_rejection(&before));
        assert_eq!(
            quad_controller_step(h.0, &level(), null(), null(), &mut out),
            QuadStatus::NullPointer
        );
        assert_eq!(out.rejected_in_row, before.rejected_in_row + 2);
        assert_eq!(out.pwm, before.pwm);
        assert_eq!(
            quad_controller_step_si(h.0, null(), &fly_si(), null(), &mut out),
            QuadStatus::NullPointer
        );
        assert_eq!(
            quad_controller_step_si(h.0, &level_si(), null(), null(), &mut out),
            QuadStatus::NullPointer
        );
        assert_eq!(out.rejected_in_row, before.rejected_in_row + 4);
        assert_eq!(out.estimate, before.estimate);
        assert!(
            out.pwm.iter().all(|&p| p > 0),
            "motors keep running: {out:?}"
        );
    }
    // The next valid sample is accepted and resets the count.
    let (status, out) = h.step(&level(), &fly(), None);
    assert_eq!(status, QuadStatus::Ok);
    assert_eq!(out.rejected_in_row, 0);
}

/// Every float field of the AR.Drone 1 sample, by name, with a setter.
/// Sets one field of a struct.
type Setter<T> = fn(&mut T, f32);

fn sample_fields() -> Vec<(&'static str, Setter<QuadSample>)> {
    vec![
        ("ax_g", |s, v| s.ax_g = v),
        ("ay_g", |s, v| s.ay_g = v),
        ("az_g", |s, v| s.az_g = v),
        ("gx_rad_s", |s, v| s.gx_rad_s = v),
        ("gy_rad_s", |s, v| s.gy_rad_s = v),
        ("gz_rad_s", |s, v| s.gz_rad_s = v),
        ("h_cm", |s, v| s.h_cm = v),
    ]
}

const NON_FINITE: [f32; 3] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];

#[test]
fn non_finite_sample_field_is_rejected_and_changes_nothing() {
    for (name, set) in sample_fields() {
        for bad in NON_FINITE {
            let h = Handle::flying();
            let (_, before) = h.step(&level(), &fly(), None);
            let snap = h.snapshot();
            let mut s = level();
            set(&mut s, bad);
            let (status, out) = h.step(&s, &fly(), None);
            assert_eq!(status, QuadStatus::InvalidSample, "{name} = {bad}");
            assert_eq!(out, held_after_rejection(&before), "{name} = {bad}");
            // Only the rejected-sample counter moved: the same next sample gives the same
            // command from both.
            let twin = Handle::new();
            // SAFETY: both live; overwrite the twin with the pre-rejection state.
            unsafe { *twin.0 = snap };
            let (_, a) = h.step(&level(), &fly(), None);
            let (_, b) = twin.step(&level(), &fly(), None);
            assert_eq!(a, b, "{name} = {bad}: state changed by a rejected sample");
        }
    }
    // Also without a new height, h_cm must be finite.
    let h = Handle::flying();
    let s = QuadSample {
        h_meas: 0,
        h_cm: f32::NAN,
        ..level()
    };
    assert_eq!(h.step(&s, &fly(), None).0, QuadStatus::InvalidSample);
}

#[test]
fn non_finite_si_sample_field_is_rejected() {
    let setters: [Setter<QuadSampleSi>; 7] = [
        |s, v| s.ax_m_s2 = v,
        |s, v| s.ay_m_s2 = v,
        |s, v| s.az_m_s2 = v,
        |s, v| s.gx_rad_s = v,
        |s, v| s.gy_rad_s = v,
        |s, v| s.gz_rad_s = v,
        |s, v| s.h_m = v,
    ];
    for (i, set) in setters.iter().enumerate() {
        for bad in NON_FINITE {
            let h = Handle::flying();
            let (_, before) = h.step(&level(), &fly(), None);
            let mut s = level_si();
            set(&mut s, bad);
            let (status, out) = h.step_si(&s, &fly_si());
            assert_eq!(status, QuadStatus::InvalidSample, "field {i} = {bad}");
            assert_eq!(out, held_after_rejection(&before));
        }
    }
}

#[test]
fn dt_zero_negative_huge_and_non_finite_are_rejected() {
    let config = QuadConfig::default();
    let bad_dts = [
        0.0,
        -0.0,
        -0.005,
        -1e300,
        f64::from(config.dt_max_s) * 1.01,
        0.5,
        3600.0,
        1e300, // infinite as a float
        f64::from(config.dt_min_s) * 0.5,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for dt in bad_dts {
        let h = Handle::flying();
        let (_, before) = h.step(&level(), &fly(), None);
        let (status, out) = h.step(
            &QuadSample {
                dt_s: dt,
                ..level()
            },
            &fly(),
            None,
        );
        assert_eq!(status, QuadStatus::InvalidDt, "dt = {dt}");
        assert_eq!(out, held_after_rejection(&before), "dt = {dt}");
        let (status, _) = h.step_si(
            &QuadSampleSi {
                dt_s: dt,
                ..level_si()
            },
            &fly_si(),
        );
        assert_eq!(status, QuadStatus::InvalidDt, "SI dt = {dt}");
    }
    // The limits themselves are accepted.
    let h = Handle::flying();
    for dt in [config.dt_min_s, config.dt_max_s] {
        assert_eq!(
            h.step(
                &QuadSample {
                    dt_s: f64::from(dt),
                    ..level()
                },
                &fly(),
                None
            )
            .0,
            QuadStatus::Ok
        );
    }
}

#[test]
fn non_finite_setpoint_field_is_rejected() {
    let setters: [(&str, Setter<QuadSetpoint>); 6] = [
        ("pitch_rad", |s, v| s.pitch_rad = v),
        ("roll_rad", |s, v| s.roll_rad = v),
        ("yaw_rad", |s, v| s.yaw_rad = v),
        ("height_cm", |s, v| s.height_cm = v),
        ("x_target_m", |s, v| s.x_target_m = v),
        ("y_target_m", |s, v| s.y_target_m = v),
    ];
    for (name, set) in setters {
        for bad in NON_FINITE {
            for hold in [0, 1] {
                let h = Handle::flying();
                let (_, before) = h.step(&level(), &fly(), None);
                let mut sp = QuadSetpoint {
                    position_hold: hold,
                    ..fly()
                };
                set(&mut sp, bad);
                let (status, out) = h.step(&level(), &sp, None);
                assert_eq!(
                    status,
                    QuadStatus::InvalidSetpoint,
                    "{name} = {bad}, hold {hold}"
                );
                assert_eq!(out, held_after_rejection(&before), "{name} = {bad}");
            }
        }
    }
}

#[test]
fn non_finite_fix_is_dropped_and_the_sample_used() {
    for (i, bad) in NON_FINITE.iter().enumerate() {
        for field in 0..2 {
            let h = Handle::flying();
            let twin = Handle::flying();
            let mut fix = QuadPositionFix { x_m: 0.1, y_m: 0.2 };
            if field == 0 {
                fix.x_m = *bad
            } else {
                fix.y_m = *bad
            }
            let (status, out) = h.step(&level(), &fly(), Some(&fix));
            assert_eq!(status, QuadStatus::FixRejected, "case {i} field {field}");
            assert_eq!(out.rejected_in_row, 0);
            // Same as the sample without a fix.
            let (_, without) = twin.step(&level(), &fly(), None);
            assert_eq!(out, without);
            assert!(out.estimate.fix_age_s.is_infinite(), "no fix was taken");
        }
    }
    let h = Handle::flying();
    let (status, out) = h.step(
        &level(),
        &fly(),
        Some(&QuadPositionFix { x_m: 0.1, y_m: 0.2 }),
    );
    assert_eq!(status, QuadStatus::Ok);
    assert_eq!(out.estimate.fix_age_s, 0.0);
}

/// `quad_output.reference` is the FlightController's flown set points, field by field in SI:
/// zero with the motors off, the clamped set points and the height estimate during the take-off
/// ramp, held on a rejected step, zero again after a kill.
#[test]
fn output_reports_the_flown_references() {
    let config = QuadConfig::default();
    let h = Handle::new();
    let (_, off) = h.step(
        &level(),
        &QuadSetpoint {
            yaw_rad: 0.4,
            ..QuadSetpoint::default()
        },
        None,
    );
    assert_eq!(off.mode, QuadMode::MotorsOff);
    assert_eq!(off.reference, QuadReference::default());

    // Distinct values per field, the roll beyond the limit.
    let sp = QuadSetpoint {
        pitch_rad: 0.05,
        roll_rad: -0.5,
        yaw_rad: 0.4,
        height_cm: 80.0,
        ..QuadSetpoint::default()
    };
    let (status, out) = h.step(&level(), &sp, None);
    assert_eq!(status, QuadStatus::SetpointClamped);
    assert_eq!(out.mode, QuadMode::TakeOff);
    assert_eq!(
        out.reference,
        QuadReference {
            roll_rad: -config.max_tilt_rad,
            pitch_rad: 0.05,
            yaw_rad: 0.4,
            height_m: out.estimate.height_m,
        }
    );
    let r = h.snapshot().flight_controller().reference();
    assert_eq!(
        [r.roll_rad, r.pitch_rad, r.yaw_rad, r.height_m],
        [
            out.reference.roll_rad,
            out.reference.pitch_rad,
            out.reference.yaw_rad,
            out.reference.height_m
        ]
    );
    // Rejected: the held output, references included.
    let mut bad = level();
    bad.gx_rad_s = f32::NAN;
    let (status, held) = h.step(&bad, &sp, None);
    assert_eq!(status, QuadStatus::InvalidSample);
    assert_eq!(held.reference, out.reference);
    // SAFETY: live controller.
    assert_eq!(unsafe { quad_controller_kill(h.0) }, QuadStatus::Ok);
    let (_, off) = h.step(&level(), &QuadSetpoint::default(), None);
    assert_eq!(off.reference, QuadReference::default());
}

#[test]
fn out_of_range_setpoints_are_clamped_and_reported() {
    let config = QuadConfig::default();
    let tilt = config.max_tilt_rad;
    let cases: [(&str, QuadSetpoint, QuadSetpoint); 6] = [
        (
            "roll",
            QuadSetpoint {
                roll_rad: 0.5,
                ..fly()
            },
            QuadSetpoint {
                roll_rad: tilt,
                ..fly()
            },
        ),
        (
            "pitch",
            QuadSetpoint {
                pitch_rad: -0.5,
                ..fly()
            },
            QuadSetpoint {
                pitch_rad: -tilt,
                ..fly()
            },
        ),
        (
            "height high",
            QuadSetpoint {
                height_cm: 1000.0,
                ..fly()
            },
            QuadSetpoint {
                height_cm: config.height_max_m * 100.0,
                ..fly()
            },
        ),
        (
            "height low",
            QuadSetpoint {
                height_cm: 10.0,
                ..fly()
            },
            QuadSetpoint {
                height_cm: config.height_min_m * 100.0,
                ..fly()
            },
        ),
        (
            "height negative",
            QuadSetpoint {
                height_cm: -5.0,
                ..fly()
            },
            QuadSetpoint {
                height_cm: 0.0,
                ..fly()
            },
        ),
        (
            "huge roll",
            QuadSetpoint {
                roll_rad: f32::MAX,
                ..fly()
            },
            QuadSetpoint {
                roll_rad: tilt,
                ..fly()
            },
        ),
    ];
    for (name, out_of_range, at_limit) in cases {
        let a = Handle::flying();
        let b = Handle::flying();
        let mut outs = Vec::new();
        for _ in 0..20 {
            let (status, x) = a.step(&level(), &out_of_range, None);
            assert_eq!(status, QuadStatus::SetpointClamped, "{name}");
            let (status, y) = b.step(&level(), &at_limit, None);
            assert_eq!(status, QuadStatus::Ok, "{name} at the limit");
            outs.push((x, y));
        }
        for (x, y) in outs {
            assert_eq!(x, y, "{name}: clamping is not flying the limit");
        }
    }
    // Not clamped: a large absolute yaw (the error is wrapped), roll ignored under a hold.
    let h = Handle::flying();
    assert_eq!(
        h.step(
            &level(),
            &QuadSetpoint {
                yaw_rad: 100.0,
                ..fly()
            },
            None
        )
        .0,
        QuadStatus::Ok
    );
    let hold = QuadSetpoint {
        roll_rad: 0.5,
        position_hold: 1,
        ..fly()
    };
    assert_eq!(h.step(&level(), &hold, None).0, QuadStatus::Ok);
}

#[test]
fn motors_off_and_kill() {
    let h = Handle::new();
    // Height 0 on the ground: motors stay off.
    for _ in 0..10 {
        let (status, out) = h.step(&level(), &QuadSetpoint::default(), None);
        assert_eq!(status, QuadStatus::Ok);
        assert_eq!(
            (out.pwm, out.motor, out.mode),
            ([0; 4], [0.0; 4], QuadMode::MotorsOff)
        );
    }
    // A height set point starts the take-off at the spin-up command (about 0xff).
    let (_, out) = h.step(&level(), &fly(), None);
    assert_eq!(out.mode, QuadMode::TakeOff);
    assert!(
        out.pwm.iter().all(|&p| (250..=262).contains(&p)),
        "{:?}",
        out.pwm
    );
    // Kill: motors off at once.
    // SAFETY: live controller.
    assert_eq!(unsafe { quad_controller_kill(h.0) }, QuadStatus::Ok);
    let (_, out) = h.step(&level(), &QuadSetpoint::default(), None);
    assert_eq!((out.pwm, out.mode), ([0; 4], QuadMode::MotorsOff));
}

#[test]
fn reset_returns_to_new() {
    let h = Handle::flying();
    let fresh = Handle::new();
    // SAFETY: live controller.
    assert_eq!(unsafe { quad_controller_reset(h.0) }, QuadStatus::Ok);
    let s = QuadSample {
        gx_rad_s: 0.1,
        ..level()
    };
    for _ in 0..50 {
        assert_eq!(h.step(&s, &fly(), None), fresh.step(&s, &fly(), None));
    }
}

#[test]
fn failsafe_after_rejections_while_flying() {
    let config = QuadConfig::default();
    let h = Handle::flying();
    let (_, before) = h.step(&level(), &fly(), None);
    let bad = QuadSample {
        dt_s: 0.0,
        ..level()
    };
    let mut out = before;
    for i in 1..config.failsafe_after_rejected {
        out = h.step(&bad, &fly(), None).1;
        assert_eq!(out.pwm, before.pwm, "held command at rejection {i}");
    }
    let (status, out2) = h.step(&bad, &fly(), None);
    assert_eq!(status, QuadStatus::InvalidDt);
    assert_eq!(out2.mode, QuadMode::Failsafe);
    assert_eq!(out2.rejected_in_row, config.failsafe_after_rejected);
    assert_ne!(out2.pwm, out.pwm);
}

#[test]
fn config_validation() {
    let good = QuadConfig::default();
    // SAFETY: valid pointer.
    assert_eq!(unsafe { quad_config_validate(&good) }, QuadStatus::Ok);
    let bad: Vec<(&str, QuadConfig)> = vec![
        (
            "attitude_estimator",
            QuadConfig {
                attitude_estimator: 9,
                ..good
            },
        ),
        (
            "attitude_estimator negative",
            QuadConfig {
                attitude_estimator: -1,
                ..good
            },
        ),
        (
            "position_filter",
            QuadConfig {
                position_filter: 3,
                ..good
            },
        ),
        (
            "attitude_time_constant_s",
            QuadConfig {
                attitude_time_constant_s: -1.0,
                ..good
            },
        ),
        (
            "dt_min_s",
            QuadConfig {
                dt_min_s: 0.0,
                ..good
            },
        ),
        (
            "dt_max_s",
            QuadConfig {
                dt_max_s: f32::NAN,
                ..good
            },
        ),
        (
            "max_tilt_rad",
            QuadConfig {
                max_tilt_rad: f32::INFINITY,
                ..good
            },
        ),
        (
            "height range",
            QuadConfig {
                height_min_m: 2.0,
                height_max_m: 1.0,
                ..good
            },
        ),
        (
            "kp",
            QuadConfig {
                roll_gains: QuadPidGains {
                    kp: -1.0,
                    ..good.roll_gains
                },
                ..good
            },
        ),
        (
            "ki",
            QuadConfig {
                height_gains: QuadPidGains {
                    ki: f32::NAN,
                    ..good.height_gains
                },
                ..good
            },
        ),
        (
            "failsafe_after_rejected",
            QuadConfig {
                failsafe_after_rejected: 0,
                ..good
            },
        ),
        (
            "failsafe_thrust_fraction",
            QuadConfig {
                failsafe_thrust_fraction: 1.5,
                ..good
            },
        ),
    ];
    for (name, c) in bad {
        // SAFETY: valid pointers.
        unsafe {
            assert_eq!(
                quad_config_validate(&c),
                QuadStatus::InvalidConfig,
                "{name}"
            );
            let mut p = 0x10 as *mut QuadController;
            assert_eq!(
                quad_controller_new(&c, &mut p),
                QuadStatus::InvalidConfig,
                "{name}"
            );
            assert!(p.is_null());
        }
    }
}

#[test]
fn default_config_is_the_flight_controllers() {
    assert_eq!(
        QuadConfig::thesis().to_flight_config(),
        Ok(FlightConfig::ardrone())
    );
    let mut c = QuadConfig::default();
    // SAFETY: valid pointer.
    assert_eq!(unsafe { quad_config_default(&mut c) }, QuadStatus::Ok);
    assert_eq!(c, QuadConfig::thesis());
    assert_eq!(QUAD_PWM_MAX, PWM_FULL_SCALE);
}

#[test]
fn every_estimator_choice_flies() {
    let attitude = [
        QUAD_ATTITUDE_HIGH_PASS,
        QUAD_ATTITUDE_COMPLEMENTARY,
        QUAD_ATTITUDE_KALMAN,
        QUAD_ATTITUDE_DRIVER_KALMAN,
    ];
    let position = [
        QUAD_POSITION_LOW_PASS,
        QUAD_POSITION_COMPLEMENTARY,
        QUAD_POSITION_KALMAN,
    ];
    for a in attitude {
        for p in position {
            let c = QuadConfig {
                attitude_estimator: a,
                position_filter: p,
                ..QuadConfig::default()
            };
            let mut h = null_mut();
            // SAFETY: valid pointers.
            assert_eq!(
                unsafe { quad_controller_new(&c, &mut h) },
                QuadStatus::Ok,
                "{a} {p}"
            );
            let h = Handle(h);
            let fix = QuadPositionFix { x_m: 0.1, y_m: 0.0 };
            let sp = QuadSetpoint {
                position_hold: 1,
                ..fly()
            };
            for i in 0..300 {
                let (status, out) = h.step(
                    &QuadSample {
                        gx_rad_s: 0.01,
                        ..level()
                    },
                    &sp,
                    (i % 7 == 0).then_some(&fix),
                );
                assert_eq!(status, QuadStatus::Ok);
                assert!(out.pwm.iter().all(|&p| p > 0));
            }
            assert!(
                h.step(&level(), &sp, None).1.estimate.x_m > 0.0,
                "position filter {p} took the fixes"
            );
        }
    }
}

#[test]
fn si_step_equals_ardrone1_step() {
    // Same physical sample in both unit systems: a G that is exact in binary so the division
    // by 9.81 in the SI path lands on the same float.
    let a = Handle::flying();
    let b = Handle::flying();
    for i in 0..100 {
        let s1 = QuadSample {
            gx_rad_s: 0.02 * (i as f32).sin(),
            az_g: 1.0,
            h_cm: 50.0,
            ..level()
        };
        let s2 = QuadSampleSi {
            gx_rad_s: s1.gx_rad_s,
            az_m_s2: QUAD_G_M_S2,
            h_m: 0.5,
            ..level_si()
        };
        let (st1, o1) = a.step(&s1, &fly(), None);
        let (st2, o2) = b.step_si(&s2, &fly_si());
        assert_eq!((st1, o1), (st2, o2), "sample {i}");
    }
}

#[test]
fn status_strings_and_version() {
    for raw in -3..40 {
        let p = quad_status_str(raw);
        assert!(!p.is_null());
        // SAFETY: static NUL-terminated strings.
        let s = unsafe { CStr::from_ptr(p) }.to_str().unwrap();
        match QuadStatus::from_raw(raw) {
            Some(status) => assert_eq!(s, status.description()),
            None => assert_eq!(s, "unknown status"),
        }
    }
    assert_eq!(QuadStatus::from_raw(0), Some(QuadStatus::Ok));
    assert!(QuadStatus::FixRejected.is_applied());
    assert!(!QuadStatus::NullPointer.is_applied());
    // SAFETY: static NUL-terminated string.
    let v = unsafe { CStr::from_ptr(quad_version()) };
    assert_eq!(v.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
}

#[test]
fn struct_layouts_are_stable() {
    use core::mem::{align_of, offset_of, size_of};
    assert_eq!((size_of::<QuadSample>(), align_of::<QuadSample>()), (40, 8));
    assert_eq!(offset_of!(QuadSample, h_meas), 36);
    assert_eq!(size_of::<QuadSetpoint>(), 28);
    assert_eq!(size_of::<QuadPositionFix>(), 8);
    assert_eq!(size_of::<QuadMode>(), 4);
    assert_eq!(size_of::<QuadStatus>(), 4);
    assert_eq!(offset_of!(QuadOutput, pwm), 16);
    assert_eq!(offset_of!(QuadOutput, mode), 40);
    // The references were appended: every older field keeps its offset.
    assert_eq!(offset_of!(QuadOutput, estimate), 48);
    assert_eq!(
        (size_of::<QuadReference>(), align_of::<QuadReference>()),
        (16, 4)
    );
    assert_eq!(offset_of!(QuadOutput, reference), 100);
    // The fault bits were appended after them.
    assert_eq!(offset_of!(QuadOutput, faults), 116);
    assert_eq!(
        (size_of::<QuadOutput>(), align_of::<QuadOutput>()),
        (120, 4)
    );
}

/// In closed-loop flight a rejected sample holds the last command levelled: all four motors at
/// the root mean square of its speeds (the same total thrust, no torque), for a bad `dt` and a
/// NULL sample alike, and the same level at every later rejection, with the estimates and
/// references unchanged. (`Handle::flying` is in the take-off ramp, which holds its last
/// command as it was: `failsafe_after_rejections_while_flying`.) Tolerance as quad-control's
/// `flight` test: the f32 root of a mean of four f32 squares is within about one f32 epsilon.
#[test]
fn a_rejection_in_flight_holds_the_last_command_levelled() {
    let h = Handle::new();
    let mut out = QuadOutput::default();
    for _ in 0..300 {
        out = h.step(&level(), &fly(), None).1;
    }
    assert_eq!(out.mode, QuadMode::Flying);
    // A roll and yaw request against the level samples: the command carries torque.
    let turn = QuadSetpoint {
        roll_rad: 0.1,
        yaw_rad: 0.3,
        ..fly()
    };
    let (_, before) = h.step(&level(), &turn, None);
    let w = before.motor_speed_rad_s;
    let spread =
        w.iter().copied().fold(f32::MIN, f32::max) - w.iter().copied().fold(f32::MAX, f32::min);
    assert!(spread > 10.0, "{w:?}");

    let bad = QuadSample {
        dt_s: 0.0,
        ..level()
    };
    let (status, held) = h.step(&bad, &turn, None);
    assert_eq!(status, QuadStatus::InvalidDt);
    assert_eq!(held.mode, QuadMode::Flying);
    let v = held.motor_speed_rad_s;
    assert!(v.iter().all(|&x| x == v[0]), "{v:?}");
    assert!(held.pwm.iter().all(|&p| p == held.pwm[0]), "{:?}", held.pwm);
    let squares = |w: [f32; 4]| w.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>();
    approx::assert_relative_eq!(
        f64::from(v[0]),
        (squares(w) / 4.0).sqrt(),
        max_relative = 2.0 * f64::from(f32::EPSILON)
    );
    assert_eq!(
        (held.estimate, held.reference, held.rejected_in_row),
        (before.estimate, before.reference, 1)
    );
    let mut again = QuadOutput::default();
    // SAFETY: live controller; NULL sample is allowed.
    let status = unsafe { quad_controller_step(h.0, null(), &turn, null(), &mut again) };
    assert_eq!(status, QuadStatus::NullPointer);
    assert_eq!(again, held_after_rejection(&held));
}

/// Issue 13, defect 4: a NULL sample or set point is a rejected sample like any other: the
/// held command, counted toward the failsafe, which then takes over (the documented rule of
/// `QUAD_STATUS_NULL_POINTER` for the step).
#[test]
fn null_sample_counts_toward_the_failsafe() {
    let config = QuadConfig::default();
    let h = Handle::flying();
    let (_, before) = h.step(&level(), &fly(), None);
    let mut out = QuadOutput::default();
    for i in 1..=config.failsafe_after_rejected {
        // SAFETY: live controller; NULL sample is allowed.
        let status = unsafe { quad_controller_step(h.0, null(), &fly(), null(), &mut out) };
        assert_eq!(status, QuadStatus::NullPointer);
        assert_eq!(out.rejected_in_row, i);
        if i < config.failsafe_after_rejected {
            assert_eq!(out.pwm, before.pwm, "held command at rejection {i}");
        }
    }
    assert_eq!(out.mode, QuadMode::Failsafe);
}

/// The driver's threaded wrapper sends `(int)(m * 511)`: for every count, the fraction the
/// output gives truncates back to exactly that count, whether the product is a float or a
/// double, and it is within one float step of `count / 511`.
#[test]
fn motor_fraction_truncates_to_the_pwm_count() {
    let mut moved = 0;
    for p in 0..=QUAD_PWM_MAX {
        let m = fraction_of_pwm(p);
        assert!((0.0..=1.0).contains(&m), "{p}: {m}");
        assert_eq!((m * 511.0) as u16, p, "float product of {p}");
        assert_eq!((f64::from(m) * 511.0) as u16, p, "double product of {p}");
        assert_eq!((m * 511.0).round() as u16, p, "rounded product of {p}");
        let nearest = f32::from(p) / 511.0;
        assert!(
            m.to_bits() - nearest.to_bits() <= 1,
            "{p}: {m} vs {nearest}"
        );
        moved += usize::from(m != nearest);
    }
    // The nearest float lies below count / 511 for many counts: the adjustment is needed.
    assert!(moved > 100, "only {moved} counts needed the step up");
    // And the step output uses it.
    let h = Handle::flying();
    let (_, out) = h.step(&level(), &fly(), None);
    for (m, p) in out.motor.iter().zip(out.pwm) {
        assert_eq!(m.to_bits(), fraction_of_pwm(p).to_bits());
    }
}

/// Caller storage: `quad_controller_init` with enough aligned bytes behaves as `new`; too
/// small, misaligned or NULL storage is refused without writing; `free` on it does nothing.
#[test]
fn controller_in_caller_storage() {
    let size = quad_controller_size();
    let align = quad_controller_align();
    assert!(align.is_power_of_two() && align <= 8);
    assert_eq!(size, core::mem::size_of::<QuadController>());
    // u64 words: aligned to 8 on every target.
    let mut storage = vec![0u64; size / 8 + 2];
    let config = QuadConfig::default();
    let base = storage.as_mut_ptr().cast::<core::ffi::c_void>();
    let mut ctl = 0x10 as *mut QuadController;
    // SAFETY: valid pointers; the sizes are what is passed.
    unsafe {
        assert_eq!(
            quad_controller_init(base, size - 1, &config, &mut ctl),
            QuadStatus::InvalidStorage
        );
        assert!(ctl.is_null());
        if align > 1 {
            let odd = base.cast::<u8>().add(1).cast();
            assert_eq!(
                quad_controller_init(odd, size, &config, &mut ctl),
                QuadStatus::InvalidStorage
            );
        }
        assert_eq!(
            quad_controller_init(null_mut(), size, &config, &mut ctl),
            QuadStatus::NullPointer
        );
        assert_eq!(
            quad_controller_init(base, size, null(), &mut ctl),
            QuadStatus::NullPointer
        );
        assert_eq!(
            quad_controller_init(base, size, &config, null_mut()),
            QuadStatus::NullPointer
        );
        assert!(
            storage.iter().all(|&w| w == 0),
            "refused calls wrote the storage"
        );
        let mut bad = config;
        bad.dt_min_s = f32::NAN;
        assert_eq!(
            quad_controller_init(base, size, &bad, &mut ctl),
            QuadStatus::InvalidConfig
        );
        assert_eq!(
            quad_controller_init(base, size, &config, &mut ctl),
            QuadStatus::Ok
        );
        assert_eq!(ctl.cast(), base);
        // The same steps as a heap controller.
        let heap = Handle::new();
        let mut a = QuadOutput::default();
        for _ in 0..100 {
            let (sa, b) = heap.step(&level(), &fly(), None);
            let st = quad_controller_step(ctl, &level(), &fly(), null(), &mut a);
            assert_eq!((st, a), (sa, b));
        }
        // Not the allocator's: free must leave it alone (a free() of it would crash here).
        quad_controller_free(ctl);
    }
    drop(storage);
}

/// The integrator bands and error limits that `quad_pid_gains`' doc states are the
/// FlightController's.
#[test]
fn documented_integrator_bands_are_the_flight_controllers() {
    let f = FlightConfig::ardrone();
    let l = &f.local;
    assert_eq!((l.height.integral_band, l.height.error_limit), (0.05, 1.0));
    assert_eq!((l.roll.integral_band, l.roll.error_limit), (0.03, 0.6));
    assert_eq!((l.pitch.integral_band, l.pitch.error_limit), (0.03, 0.6));
    assert_eq!((l.yaw.integral_band, l.yaw.error_limit), (0.05, 0.6));
    assert_eq!(
        (f.global.x.integral_band, f.global.x.error_limit),
        (0.1, 2.0)
    );
    assert_eq!(
        (f.global.y.integral_band, f.global.y.error_limit),
        (0.1, 2.0)
    );
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/include/quad.h"))
        .expect("header");
    for row in [
        "| height | 0.05 m | 1 m |",
        "| roll, pitch | 0.03 rad | 0.6 rad |",
        "| yaw | 0.05 rad | 0.6 rad |",
        "| x, y (position hold) | 0.1 m | 2 m |",
    ] {
        assert!(doc.contains(row), "header lacks {row}");
    }
}

/// Issue 20: the innovation gates reach the C output. A sonar spike to 600 cm on the ground sets
/// `QUAD_FAULT_HEIGHT_REFUSED` and leaves the height estimate; a fix 0.3 m off the last one
/// gives `QUAD_STATUS_FIX_REJECTED` with `QUAD_FAULT_FIX_REFUSED`; a clean step has no bit.
#[test]
fn the_gates_set_their_fault_bits() {
    let h = Handle::new();
    let off = QuadSetpoint::default();
    let fix = QuadPositionFix { x_m: 1.0, y_m: 2.0 };
    for _ in 0..20 {
        let (status, out) = h.step(&level(), &off, Some(&fix));
        assert_eq!(status, QuadStatus::Ok);
        assert_eq!(out.faults, 0);
    }
    let spike = QuadSample {
        h_cm: 600.0,
        ..level()
    };
    let (status, out) = h.step(&spike, &off, None);
    assert_eq!(status, QuadStatus::Ok);
    assert_eq!(out.faults, QUAD_FAULT_HEIGHT_REFUSED);
    assert!(
        (out.estimate.height_m - 0.3).abs() < 1e-3,
        "{:?}",
        out.estimate
    );
    let outlier = QuadPositionFix { x_m: 1.3, y_m: 2.0 };
    let (status, out) = h.step(&level(), &off, Some(&outlier));
    assert_eq!(status, QuadStatus::FixRejected);
    assert_eq!(out.faults, QUAD_FAULT_FIX_REFUSED);
    assert!((out.estimate.x_m - 1.0).abs() < 1e-3, "{:?}", out.estimate);
    // The bits are distinct.
    let all = [
        QUAD_FAULT_HEIGHT_REFUSED,
        QUAD_FAULT_FIX_REFUSED,
        QUAD_FAULT_HEIGHT_STALE,
        QUAD_FAULT_POSITION_STALE,
        QUAD_FAULT_MOTOR,
        QUAD_FAULT_DESCENDING,
    ];
    assert_eq!(all.iter().fold(0, |a, b| a | b).count_ones(), 6);
}

/// `quad_controller_track`: a NULL pointer or a non-finite field is refused and stores
/// nothing; a reference given before a step with `position_hold` in flight is flown by that
/// step's global loop exactly as quad-control's `FlightController::track` flies it, and only
/// by that step.
#[test]
fn track_gives_the_next_step_a_moving_reference() {
    let reference = QuadTrajectorySample {
        x_m: 0.1,
        y_m: -0.1,
        vx_m_s: 0.5,
        vy_m_s: 0.2,
        ax_m_s2: 0.3,
        ay_m_s2: -0.1,
    };
    // SAFETY: NULL pointers are the point; the handle is live.
    unsafe {
        assert_eq!(
            quad_controller_track(null_mut(), &reference),
            QuadStatus::NullPointer
        );
    }
    let h = Handle::new();
    // SAFETY: live controller, NULL reference.
    assert_eq!(
        unsafe { quad_controller_track(h.0, null()) },
        QuadStatus::NullPointer
    );
    for bad in [
        QuadTrajectorySample {
            vx_m_s: f32::NAN,
            ..reference
        },
        QuadTrajectorySample {
            ay_m_s2: f32::INFINITY,
            ..reference
        },
    ] {
        let before = h.snapshot();
        // SAFETY: live controller, valid pointer.
        assert_eq!(
            unsafe { quad_controller_track(h.0, &bad) },
            QuadStatus::InvalidSetpoint
        );
        assert_eq!(
            h.snapshot().flight_controller(),
            before.flight_controller(),
            "{bad:?}"
        );
    }

    // In flight with a position hold: the take-off ramp done.
    let hold = QuadSetpoint {
        position_hold: 1,
        ..fly()
    };
    for _ in 0..400 {
        let (status, _) = h.step(&level(), &hold, None);
        assert!(status.is_applied(), "{status:?}");
    }
    let fix = QuadPositionFix { x_m: 0.0, y_m: 0.0 };
    let (_, flying) = h.step(&level(), &hold, Some(&fix));
    assert_eq!(flying.mode, QuadMode::Flying);

    // The same step with and without the reference, from the same state, and beside it the
    // Rust controller given the same reference.
    let before = h.snapshot();
    let mut rust = *before.flight_controller();
    // SAFETY: live controller, valid pointer.
    assert_eq!(
        unsafe { quad_controller_track(h.0, &reference) },
        QuadStatus::Ok
    );
    let (status, tracked) = h.step(&level(), &hold, Some(&fix));
    assert_eq!(status, QuadStatus::Ok);
    rust.track(&quad_control::TrajectorySample {
        position_m: [0.1, -0.1, 0.0],
        velocity_m_s: [0.5, 0.2, 0.0],
        acceleration_m_s2: [0.3, -0.1, 0.0],
        ..Default::default()
    })
    .unwrap();
    let sp = quad_control::SetPoints {
        height_m: 0.8,
        position_m: Some([0.0, 0.0]),
        ..Default::default()
    };
    let expected = rust
        .step(
            &level().into(),
            &sp,
            Some(&quad_control::PositionFix { x_m: 0.0, y_m: 0.0 }),
        )
        .unwrap();
    assert_eq!(tracked.reference.roll_rad, expected.reference.roll_rad);
    assert_eq!(tracked.reference.pitch_rad, expected.reference.pitch_rad);

    let twin = Handle::new();
    // SAFETY: `twin` is live and takes a copy of the same state.
    unsafe { *twin.0 = before };
    let (_, held) = twin.step(&level(), &hold, Some(&fix));
    assert_ne!(
        (tracked.reference.roll_rad, tracked.reference.pitch_rad),
        (held.reference.roll_rad, held.reference.pitch_rad),
        "the feed-forward changes the tilt reference"
    );
    // Consumed: the next steps of both are the cascade's again, from their own states.
    let (_, next) = h.step(&level(), &hold, Some(&fix));
    let mut rust_next = rust;
    let expected_next = rust_next
        .step(
            &level().into(),
            &sp,
            Some(&quad_control::PositionFix { x_m: 0.0, y_m: 0.0 }),
        )
        .unwrap();
    assert_eq!(next.reference.roll_rad, expected_next.reference.roll_rad);
}
