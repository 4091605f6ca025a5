//! Drives the exported C step with arbitrary bytes: every float of the samples, set points,
//! position fixes (and, when the first byte says so, the configuration) is an arbitrary bit
//! pattern, so NaN, infinities, subnormals and huge values all occur. Asserts, after every
//! call: no crash, the documented status semantics, commands in 0..1 and 0..511 and never
//! NaN, finite estimates and references, and a rejected step hands back the held output: the
//! last one exactly, or in closed-loop flight levelled (four equal speeds at the root mean
//! square of the last ones).
#![no_main]
#![allow(unsafe_code, reason = "the fuzz target calls the C ABI")]

use libfuzzer_sys::fuzz_target;
use quad_ffi::{
    QuadConfig, QuadController, QuadMode, QuadOutput, QuadPositionFix, QuadSample, QuadSampleSi,
    QuadSetpoint, QuadSetpointSi, QuadStatus, quad_controller_free, quad_controller_kill,
    quad_controller_new, quad_controller_reset, quad_controller_step, quad_controller_step_si,
};

/// Reads fixed-size values from the fuzzer's bytes (zeros once they run out).
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        let n = N.min(self.0.len());
        out[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

fn check_output(out: &QuadOutput) {
    for (m, p) in out.motor.iter().zip(out.pwm) {
        assert!((0.0..=1.0).contains(m), "motor command {m} outside 0..1");
        assert!(p <= 511, "PWM {p} above 511");
        assert_eq!(p, (m * 511.0).round() as u16, "PWM is not round(m * 511)");
    }
    for w in out.motor_speed_rad_s {
        assert!(w.is_finite() && w >= 0.0, "motor speed {w}");
    }
    let e = &out.estimate;
    for v in [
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
    ] {
        assert!(v.is_finite(), "non-finite estimate {e:?}");
    }
    assert!(
        !e.fix_age_s.is_nan() && e.fix_age_s >= 0.0,
        "fix age {}",
        e.fix_age_s
    );
    let r = &out.reference;
    for v in [r.roll_rad, r.pitch_rad, r.yaw_rad, r.height_m] {
        assert!(v.is_finite(), "non-finite reference {r:?}");
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let mut config = QuadConfig::thesis();
    let choice = b.u8();
    if choice & 1 == 1 {
        config.dt_min_s = b.f32();
        config.dt_max_s = b.f32();
        config.max_tilt_rad = b.f32();
        config.height_min_m = b.f32();
        config.height_max_m = b.f32();
        config.roll_gains.kp = b.f32();
        config.height_gains.kd = b.f32();
    }
    config.attitude_estimator = i32::from(choice >> 1 & 3);
    config.position_filter = i32::from(choice >> 3 & 3);
    let mut ctl: *mut QuadController = core::ptr::null_mut();
    // SAFETY: valid pointers to a config and to the handle.
    let status = unsafe { quad_controller_new(&config, &mut ctl) };
    if config.validate().is_err() {
        assert_eq!(status, QuadStatus::InvalidConfig);
        assert!(ctl.is_null());
        return;
    }
    assert_eq!(status, QuadStatus::Ok);
    assert!(!ctl.is_null());

    // What a rejected step must hand back (the held output), known after the first step.
    let mut held: Option<QuadOutput> = None;
    while !b.is_empty() {
        let op = b.u8();
        let fix = QuadPositionFix {
            x_m: b.f32(),
            y_m: b.f32(),
        };
        let fix_ptr: *const QuadPositionFix = if op & 0x10 != 0 {
            &fix
        } else {
            core::ptr::null()
        };
        let mut out = QuadOutput::default();
        let status = match op % 16 {
            15 => {
                // SAFETY: live controller.
                assert_eq!(unsafe { quad_controller_reset(ctl) }, QuadStatus::Ok);
                held = None;
                continue;
            }
            14 => {
                // SAFETY: live controller.
                assert_eq!(unsafe { quad_controller_kill(ctl) }, QuadStatus::Ok);
                held = None;
                continue;
            }
            0..=6 => {
                let s = QuadSample {
                    dt_s: b.f64(),
                    ax_g: b.f32(),
                    ay_g: b.f32(),
                    az_g: b.f32(),
                    gx_rad_s: b.f32(),
                    gy_rad_s: b.f32(),
                    gz_rad_s: b.f32(),
                    h_cm: b.f32(),
                    h_meas: b.i32(),
                };
                let sp = QuadSetpoint {
                    pitch_rad: b.f32(),
                    roll_rad: b.f32(),
                    yaw_rad: b.f32(),
                    height_cm: b.f32(),
                    position_hold: i32::from(op & 0x20 != 0),
                    x_target_m: b.f32(),
                    y_target_m: b.f32(),
                };
                // SAFETY: every pointer is valid or NULL.
                unsafe { quad_controller_step(ctl, &s, &sp, fix_ptr, &mut out) }
            }
            _ => {
                let s = QuadSampleSi {
                    dt_s: b.f64(),
                    ax_m_s2: b.f32(),
                    ay_m_s2: b.f32(),
                    az_m_s2: b.f32(),
                    gx_rad_s: b.f32(),
                    gy_rad_s: b.f32(),
                    gz_rad_s: b.f32(),
                    h_m: b.f32(),
                    h_meas: b.i32(),
                };
                let sp = QuadSetpointSi {
                    pitch_rad: b.f32(),
                    roll_rad: b.f32(),
                    yaw_rad: b.f32(),
                    height_m: b.f32(),
                    position_hold: i32::from(op & 0x20 != 0),
                    x_target_m: b.f32(),
                    y_target_m: b.f32(),
                };
                // SAFETY: every pointer is valid or NULL.
                unsafe { quad_controller_step_si(ctl, &s, &sp, fix_ptr, &mut out) }
            }
        };
        assert_ne!(
            status,
            QuadStatus::Internal,
            "a panic was caught at the boundary"
        );
        check_output(&out);
        if status.is_applied() {
            assert_eq!(out.rejected_in_row, 0);
        } else if let Some(h) = held {
            // Rejected: estimates unchanged, one more rejection counted, and the held command
            // (levelled in closed-loop flight) unless the failsafe took over.
            assert_eq!(
                out.estimate, h.estimate,
                "a rejected step changed the estimates"
            );
            assert_eq!(out.rejected_in_row, h.rejected_in_row.saturating_add(1));
            let failsafe = matches!(out.mode, QuadMode::Failsafe)
                || (matches!(h.mode, QuadMode::Failsafe)
                    && matches!(out.mode, QuadMode::MotorsOff));
            if !failsafe && matches!(h.mode, QuadMode::Flying | QuadMode::Landing) {
                // The same thrust, no torque. Tolerance: the f32 root of a mean of four f32
                // squares is within about one f32 epsilon of the exact one.
                assert_eq!(out.mode, h.mode, "held mode");
                let w = out.motor_speed_rad_s;
                assert!(w.iter().all(|&x| x == w[0]), "levelled hold {w:?}");
                assert!(out.pwm.iter().all(|&p| p == out.pwm[0]), "levelled hold");
                let squares: f64 = h
                    .motor_speed_rad_s
                    .iter()
                    .map(|&x| f64::from(x).powi(2))
                    .sum();
                let rms = (squares / 4.0).sqrt();
                assert!(
                    (f64::from(w[0]) - rms).abs() <= 2.0 * f64::from(f32::EPSILON) * rms,
                    "levelled hold {} of {:?}",
                    w[0],
                    h.motor_speed_rad_s
                );
            } else if !failsafe {
                assert_eq!(
                    (out.motor, out.pwm, out.mode),
                    (h.motor, h.pwm, h.mode),
                    "held command"
                );
            }
        }
        held = Some(out);
    }
    // SAFETY: live controller, freed once.
    unsafe { quad_controller_free(ctl) };
});
