//! The C ABI under random bits: a seeded stress run of the exported functions (issue 13's
//! acceptance: 10^7 calls). Steps in both unit forms with every field drawn from random bits,
//! edge values (0, -0, infinities, NaN, the largest and smallest floats, the hard input limits
//! and one float past them) or plausible flight values; NULL pointers; moving references
//! (`quad_controller_track`); kills, resets, frees; configurations perturbed at and past every
//! field's edge. After every call: a known status,
//! motor commands in 0..1 and 0..511 whose `(int)(m * 511)` is the PWM, every estimate and
//! reference finite, and (every 64 calls, and after every configuration) that a valid sample is
//! accepted: no state a valid sample cannot recover from.
//!
//! ```text
//! cargo run --release -p quad-ffi --example stress -- [CALLS] [SEED]
//! ```
//! Defaults: 10^7 calls, seed 1. Recovery is checked with a valid sample alone and then with a
//! valid position fix (after an absurd fix too). Prints the count and the statuses seen; exits
//! non-zero on the first violation, naming the call and the seed.
#![allow(unsafe_code, reason = "the stress run calls the C ABI")]

use std::process::ExitCode;
use std::time::Instant;

use quad_ffi::*;

/// SplitMix64: a seeded, portable generator (no dependency).
struct Rng(u64);

impl Rng {
    fn u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.u64() % n
    }
    /// A float: 1/4 random bits, 1/4 an edge value, else `plausible` scaled by `scale`.
    fn f32(&mut self, plausible: f32, scale: f32) -> f32 {
        const EDGES: [f32; 16] = [
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
            100.0,
            100.000_01,
            -100.000_01,
            3.4e38,
            1.0,
            -1.0,
        ];
        match self.below(4) {
            0 => f32::from_bits(self.u64() as u32),
            1 => EDGES[self.below(EDGES.len() as u64) as usize],
            _ => plausible + scale * ((self.below(2001) as f32) / 1000.0 - 1.0),
        }
    }
    fn f64(&mut self) -> f64 {
        match self.below(4) {
            0 => f64::from_bits(self.u64()),
            1 => [
                0.0,
                -0.0,
                f64::NAN,
                f64::INFINITY,
                1e300,
                5.0,
                1e-4,
                0.1,
                0.100_000_1,
            ][self.below(9) as usize],
            _ => 0.005 + 0.002 * ((self.below(2001) as f64) / 1000.0 - 1.0),
        }
    }
}

/// A configuration: the default with up to four fields at or past an edge.
fn config(r: &mut Rng) -> QuadConfig {
    let mut c = QuadConfig::thesis();
    c.attitude_estimator = r.below(5) as i32;
    c.position_filter = r.below(4) as i32;
    for _ in 0..r.below(5) {
        let v = r.f32(1.0, 1.0);
        match r.below(36) {
            0 => c.attitude_time_constant_s = v,
            1 => c.position_time_constant_s = v,
            2 => c.velocity_time_constant_s = v,
            3 => c.height_gains.kp = v,
            4 => c.roll_gains.ki = v,
            5 => c.pitch_gains.kd = v,
            6 => c.yaw_gains.kp = v,
            7 => c.x_gains.ki = v,
            8 => c.y_gains.kd = v,
            9 => c.nominal_dt_s = v,
            10 => c.height_period_s = v,
            11 => c.dt_min_s = v,
            12 => c.dt_max_s = v,
            13 => c.max_tilt_rad = v,
            14 => c.height_min_m = v,
            15 => c.height_max_m = v,
            16 => c.spin_up_command = v * 255.0,
            17 => c.takeoff_ramp_s = v,
            18 => c.climb_rate_m_s = v,
            19 => c.descent_rate_m_s = v,
            20 => c.landing_cutoff_m = v,
            21 => c.failsafe_after_rejected = r.u64() as u32 % 100,
            22 => c.failsafe_thrust_fraction = v,
            23 => c.failsafe_descent_s = v,
            24 => c.fix_timeout_s = v,
            25 => c.height_gate_m = v,
            26 => c.height_reacquire_readings = r.u64() as u32 % 2000,
            27 => c.fix_gate_m = v,
            28 => c.fix_reacquire_fixes = r.u64() as u32 % 2000,
            29 => c.height_timeout_s = v,
            30 => c.stale_hold_s = v,
            31 => c.motor_fault_attitude_error_rad = v,
            32 => c.motor_fault_s = v,
            33 => c.motor_fault_cutoff_m = v,
            34 => c.attitude_estimator = r.u64() as i32,
            _ => c.position_filter = r.u64() as i32,
        }
    }
    c
}

fn check(out: &QuadOutput) -> Result<(), String> {
    for (m, p) in out.motor.iter().zip(out.pwm) {
        if !(0.0..=1.0).contains(m) || p > QUAD_PWM_MAX || (m * 511.0) as u16 != p {
            return Err(format!("motor {m} / pwm {p}"));
        }
        if (f64::from(*m) * 511.0) as u16 != p {
            return Err(format!(
                "motor {m} * 511 in double does not truncate to {p}"
            ));
        }
    }
    let e = &out.estimate;
    let finite = [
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
        out.reference.roll_rad,
        out.reference.pitch_rad,
        out.reference.yaw_rad,
        out.reference.height_m,
    ];
    if finite.iter().any(|v| !v.is_finite()) || e.fix_age_s.is_nan() || e.fix_age_s < 0.0 {
        return Err(format!("non-finite output {out:?}"));
    }
    if out
        .motor_speed_rad_s
        .iter()
        .any(|w| !w.is_finite() || *w < 0.0)
    {
        return Err(format!("motor speed {:?}", out.motor_speed_rad_s));
    }
    Ok(())
}

/// A valid sample for the controller's configuration `c` (level, fresh sonar, a fix, a `dt_s`
/// the configuration accepts) must be accepted whatever came before.
fn recovers(ctl: *mut QuadController, c: &QuadConfig) -> Result<(), String> {
    let dt = if (c.dt_min_s..=c.dt_max_s).contains(&c.nominal_dt_s) {
        c.nominal_dt_s
    } else {
        0.5 * (c.dt_min_s + c.dt_max_s)
    };
    let s = QuadSample {
        dt_s: f64::from(dt),
        az_g: 1.0,
        h_cm: 50.0,
        h_meas: 1,
        ..QuadSample::default()
    };
    let sp = QuadSetpoint {
        height_cm: 80.0,
        ..QuadSetpoint::default()
    };
    let fix = QuadPositionFix {
        x_m: 0.5,
        y_m: -0.5,
    };
    let mut out = QuadOutput::default();
    for with_fix in [false, true] {
        let f: *const QuadPositionFix = if with_fix { &fix } else { core::ptr::null() };
        // SAFETY: live controller, valid pointers.
        let status = unsafe { quad_controller_step(ctl, &s, &sp, f, &mut out) };
        if !status.is_applied() {
            return Err(format!(
                "a valid sample (fix: {with_fix}) was refused: {status:?}"
            ));
        }
        check(&out)?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let calls: u64 = args
        .get(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10_000_000);
    let seed: u64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1);
    let mut r = Rng(seed);
    let mut seen = [0u64; 32];
    let mut ctl: *mut QuadController = core::ptr::null_mut();
    let mut current = QuadConfig::thesis();
    let start = Instant::now();
    let fail = |i: u64, why: String| {
        eprintln!("stress: call {i} (seed {seed}): {why}");
        ExitCode::FAILURE
    };
    for i in 0..calls {
        if ctl.is_null() || r.below(20_000) == 0 {
            // SAFETY: NULL or a live controller of this loop, freed once.
            unsafe { quad_controller_free(ctl) };
            ctl = core::ptr::null_mut();
            let c = config(&mut r);
            // SAFETY: valid pointers.
            let status = unsafe { quad_controller_new(&c, &mut ctl) };
            seen[status as usize & 31] += 1;
            if status != QuadStatus::Ok {
                if !ctl.is_null() || c.validate().is_ok() {
                    return fail(i, format!("new: {status:?} for a config that validates"));
                }
                continue;
            }
            current = c;
            if let Err(e) = recovers(ctl, &current) {
                return fail(i, format!("fresh controller: {e}"));
            }
            continue;
        }
        let null = r.below(64) == 0;
        let fix = QuadPositionFix {
            x_m: r.f32(0.0, 3.0),
            y_m: r.f32(0.0, 3.0),
        };
        let fix_ptr: *const QuadPositionFix = if r.below(4) == 0 {
            &fix
        } else {
            core::ptr::null()
        };
        let mut out = QuadOutput::default();
        let status = match r.below(100) {
            0 => {
                // SAFETY: live controller.
                unsafe { quad_controller_kill(ctl) }
            }
            1 => {
                // SAFETY: live controller.
                unsafe { quad_controller_reset(ctl) }
            }
            2..=4 => {
                let reference = QuadTrajectorySample {
                    x_m: r.f32(0.0, 2.0),
                    y_m: r.f32(0.0, 2.0),
                    vx_m_s: r.f32(0.0, 2.0),
                    vy_m_s: r.f32(0.0, 2.0),
                    ax_m_s2: r.f32(0.0, 5.0),
                    ay_m_s2: r.f32(0.0, 5.0),
                };
                let p: *const QuadTrajectorySample =
                    if null { core::ptr::null() } else { &reference };
                // SAFETY: live controller; a valid pointer or NULL.
                unsafe { quad_controller_track(ctl, p) }
            }
            5..=50 => {
                let s = QuadSample {
                    dt_s: r.f64(),
                    ax_g: r.f32(0.0, 0.3),
                    ay_g: r.f32(0.0, 0.3),
                    az_g: r.f32(1.0, 0.3),
                    gx_rad_s: r.f32(0.0, 1.0),
                    gy_rad_s: r.f32(0.0, 1.0),
                    gz_rad_s: r.f32(0.0, 1.0),
                    h_cm: r.f32(80.0, 60.0),
                    h_meas: (r.below(8) == 0) as i32,
                };
                let sp = QuadSetpoint {
                    pitch_rad: r.f32(0.0, 0.3),
                    roll_rad: r.f32(0.0, 0.3),
                    yaw_rad: r.f32(0.0, 3.0),
                    height_cm: r.f32(80.0, 100.0),
                    position_hold: (r.below(4) == 0) as i32,
                    x_target_m: r.f32(0.0, 2.0),
                    y_target_m: r.f32(0.0, 2.0),
                };
                let sp_ptr: *const QuadSetpoint = if null && r.below(2) == 0 {
                    core::ptr::null()
                } else {
                    &sp
                };
                let s_ptr: *const QuadSample = if null && core::ptr::eq(sp_ptr, &sp) {
                    core::ptr::null()
                } else {
                    &s
                };
                // SAFETY: live controller; each pointer valid or NULL.
                unsafe { quad_controller_step(ctl, s_ptr, sp_ptr, fix_ptr, &mut out) }
            }
            _ => {
                let s = QuadSampleSi {
                    dt_s: r.f64(),
                    ax_m_s2: r.f32(0.0, 3.0),
                    ay_m_s2: r.f32(0.0, 3.0),
                    az_m_s2: r.f32(QUAD_G_M_S2, 3.0),
                    gx_rad_s: r.f32(0.0, 1.0),
                    gy_rad_s: r.f32(0.0, 1.0),
                    gz_rad_s: r.f32(0.0, 1.0),
                    h_m: r.f32(0.8, 0.6),
                    h_meas: (r.below(8) == 0) as i32,
                };
                let sp = QuadSetpointSi {
                    pitch_rad: r.f32(0.0, 0.3),
                    roll_rad: r.f32(0.0, 0.3),
                    yaw_rad: r.f32(0.0, 3.0),
                    height_m: r.f32(0.8, 1.0),
                    position_hold: (r.below(4) == 0) as i32,
                    x_target_m: r.f32(0.0, 2.0),
                    y_target_m: r.f32(0.0, 2.0),
                };
                let s_ptr: *const QuadSampleSi = if null { core::ptr::null() } else { &s };
                // SAFETY: live controller; each pointer valid or NULL.
                unsafe { quad_controller_step_si(ctl, s_ptr, &sp, fix_ptr, &mut out) }
            }
        };
        seen[status as usize & 31] += 1;
        if status == QuadStatus::Internal {
            return fail(i, "a panic was caught at the boundary".to_owned());
        }
        if let Err(e) = check(&out) {
            return fail(i, e);
        }
        if i % 64 == 0
            && let Err(e) = recovers(ctl, &current)
        {
            return fail(i, e);
        }
    }
    // SAFETY: live controller, freed once.
    unsafe { quad_controller_free(ctl) };
    let secs = start.elapsed().as_secs_f64();
    println!("stress: {calls} C-ABI calls, seed {seed}, {secs:.1} s, no violation");
    let names: Vec<String> = (0..32)
        .filter(|&v| seen[v] > 0)
        .map(|v| format!("{v}: {}", seen[v]))
        .collect();
    println!("stress: statuses seen (value: count): {}", names.join(", "));
    println!("FFI_STRESS_CALLS={calls} FFI_STRESS_SECONDS={secs:.1}");
    ExitCode::SUCCESS
}
