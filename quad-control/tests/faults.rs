//! The fault handling of the FlightController (issue 20), each path in closed loop with the
//! quad-dynamics plant and ideal sensors, the fault injected into the sample (or into a motor):
//! the innovation gates of the altimeter and the camera and their re-acquisition, the stale
//! height and position, the motor that cannot deliver, a weak motor, a wrong `dt`.

use quad_control::{
    FlightConfig, FlightController, FlightError, FlightMode, FlightOutput, LocalConfig,
    LocalDesign, PositionFix, SetPoints,
};

mod common;
use common::{DT, Sim, run};

/// Steps of `seconds`.
fn steps(seconds: f64) -> usize {
    (seconds / DT).round() as usize
}

/// A controller and its plant hovering at `height_m` (above the origin with `hold`), after 8 s.
fn hovering(height_m: f32, hold: bool) -> (FlightController, Sim, SetPoints) {
    let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    let mut sim = Sim::on_ground();
    let sp = SetPoints {
        height_m,
        position_m: hold.then_some([0.0, 0.0]),
        ..SetPoints::default()
    };
    let out = run(&mut fc, &mut sim, &sp, 8.0);
    assert_eq!(out.mode, FlightMode::Flying);
    assert_eq!(out.faults, Default::default(), "no fault in a clean hover");
    (fc, sim, sp)
}

/// One step with the sample's new height replaced (`Some`) or dropped (`None` for `drop`).
fn step_with_height(
    fc: &mut FlightController,
    sim: &mut Sim,
    sp: &SetPoints,
    height: impl Fn(f32) -> Option<f32>,
) -> FlightOutput {
    let mut s = sim.sense();
    s.height_m = s.height_m.and_then(&height);
    let fix = sim.fix();
    let out = fc.step(&s, sp, fix.as_ref()).unwrap();
    sim.advance(&out);
    out
}

/// One sonar spike at its 6 m ceiling (and one at its 0.26 m floor) in a hover at 1 m moves the
/// height estimate by less than 5 cm (here: by the prediction's step, under a millimetre), and
/// the vertical speed keeps updating on the next heights. Without the gate the estimate jumps
/// to the spike (5 m) and the vertical speed with it.
#[test]
fn a_sonar_spike_barely_moves_the_height_and_the_vertical_speed_keeps_updating() {
    for spike in [6.0_f32, 0.26] {
        let (mut fc, mut sim, sp) = hovering(1.0, false);
        // Up to the next new height.
        while sim.sense().height_m.is_none() {
            let _ = step_with_height(&mut fc, &mut sim, &sp, Some);
        }
        let before = fc.estimate();
        let out = step_with_height(&mut fc, &mut sim, &sp, |_| Some(spike));
        assert!(out.faults.height_refused, "spike {spike}");
        let moved = (out.estimate.height_m - before.height_m).abs();
        assert!(moved < 0.05, "spike {spike}: the estimate moved {moved} m");
        assert!(out.estimate.vertical_speed_m_s.abs() < 0.05);
        // The following heights are accepted and the vertical speed follows them.
        let mut speeds = Vec::new();
        for _ in 0..steps(0.5) {
            let out = step_with_height(&mut fc, &mut sim, &sp, Some);
            assert!(!out.faults.height_refused);
            speeds.push(out.estimate.vertical_speed_m_s);
            let truth = sim.state.position_m.z as f32;
            assert!((out.estimate.height_m - truth).abs() < 0.05);
        }
        speeds.dedup();
        assert!(speeds.len() >= 10, "the vertical speed updates: {speeds:?}");
        assert!(speeds.iter().all(|v| v.abs() < 0.05), "{speeds:?}");
    }
}

/// A real step of the sonar (flying over a 0.7 m table) is refused 4 times, then taken as the
/// new height on the 5th reading (`height_reacquire_readings`), and the drone climbs to hold
/// 1 m above the table; a scatter of spikes (each far from the one before) is never taken.
#[test]
fn a_real_step_of_the_sonar_is_reacquired_and_a_scatter_of_spikes_is_not() {
    let (mut fc, mut sim, sp) = hovering(1.0, false);
    let table = 0.7_f32;
    let mut refused = 0;
    let mut accepted_at = None;
    for k in 0..steps(4.0) {
        let out = step_with_height(&mut fc, &mut sim, &sp, |h| Some(h - table));
        if sim.k % 8 == 1 && accepted_at.is_none() {
            // (the step just taken carried a height)
            if out.faults.height_refused {
                refused += 1;
            } else {
                accepted_at = Some(k);
                let reading = sim.state.position_m.z as f32 - table;
                assert!((out.estimate.height_m - reading).abs() < 0.01, "{out:?}");
            }
        }
    }
    assert_eq!(refused, 4, "refused until the 5th consistent reading");
    assert!(accepted_at.is_some());
    let above_table = sim.state.position_m.z as f32 - table;
    assert!((above_table - 1.0).abs() < 0.05, "{above_table}");

    // Spikes alternating between the ceiling and the floor: never consistent, never taken.
    let (mut fc, mut sim, sp) = hovering(1.0, false);
    let mut n = 0;
    for _ in 0..steps(1.0) {
        let spike = if n % 2 == 0 { 6.0 } else { 0.26 };
        let out = step_with_height(&mut fc, &mut sim, &sp, |_| Some(spike));
        if sim.k % 8 == 1 {
            n += 1;
            assert!(out.faults.height_refused);
            assert!((out.estimate.height_m - 1.0).abs() < 0.05, "{out:?}");
        }
    }
    assert!(n >= 20);
}

/// Camera outliers 0.3 m off are refused (no filter sees them: the position estimate does not
/// move), and a lasting offset of 0.5 m (the camera moved) is taken after 5 consistent fixes.
#[test]
fn camera_outliers_are_refused_and_a_lasting_offset_is_reacquired() {
    let (mut fc, mut sim, sp) = hovering(1.0, true);
    let mut outliers = 0;
    for k in 0..steps(2.0) {
        let mut fix = sim.fix();
        let outlier = fix.is_some() && k % 40 == 4;
        if let (Some(f), true) = (fix.as_mut(), outlier) {
            f.x_m += 0.3;
            f.y_m -= 0.3 * (k % 80 == 4) as u8 as f32;
        }
        let before = fc.estimate();
        let out = fc.step(&sim.sense(), &sp, fix.as_ref()).unwrap();
        sim.advance(&out);
        if outlier {
            outliers += 1;
            assert!(out.fix_rejected && out.faults.fix_refused);
            assert_eq!(out.estimate.position, before.position, "no filter saw it");
        } else {
            assert!(!out.faults.fix_refused);
        }
    }
    assert!(outliers >= 4);
    let p = fc.estimate().position;
    assert!(p.x_m.abs() < 0.01 && p.y_m.abs() < 0.01, "{p:?}");

    let mut refused = 0;
    for _ in 0..steps(1.0) {
        let fix = sim.fix().map(|f| PositionFix {
            x_m: f.x_m + 0.5,
            ..f
        });
        let out = fc.step(&sim.sense(), &sp, fix.as_ref()).unwrap();
        sim.advance(&out);
        refused += usize::from(out.faults.fix_refused);
    }
    assert_eq!(refused, 4, "refused until the 5th consistent fix");
    // Taken: the estimate follows the offset camera (and the drone moves to hold it).
    let p = fc.estimate().position;
    let seen = sim.state.position_m.x as f32 + 0.5;
    assert!((p.x_m - seen).abs() < 0.05, "{p:?} against {seen}");
}

/// A 1 s sonar dropout in a hover: the height goes stale after `height_timeout_s` (0.5 s), the
/// thrust is held at hover, the drone keeps its height within 5 cm, and closed-loop flight
/// resumes when the sonar comes back. A dropout that lasts: after `stale_hold_s` more the
/// descent (`descending`, a latched landing at the failsafe thrust), then motors off after
/// `failsafe_descent_s`, lower than it started.
#[test]
fn a_stale_height_holds_the_hover_thrust_then_descends() {
    let (mut fc, mut sim, sp) = hovering(1.0, false);
    let hover = fc.output().motor_speed_rad_s;
    let mut stale = 0;
    // Once the height is stale the set point asks for a climb: on the frozen height the height
    // loop would climb away; the held thrust does not.
    let climb = SetPoints {
        height_m: 1.5,
        ..sp
    };
    for k in 0..steps(1.0) {
        let now = if k as f64 * DT > 0.5 { &climb } else { &sp };
        let out = step_with_height(&mut fc, &mut sim, now, |_| None);
        let z = sim.state.position_m.z;
        assert!((z - 1.0).abs() < 0.02, "{z}");
        assert_eq!(out.mode, FlightMode::Flying);
        if k as f64 * DT > 0.51 {
            assert!(out.faults.height_stale, "{k}");
            stale += 1;
            // Level at hover: the held thrust is the hover speed on every motor.
            for (w, h) in out.motor_speed_rad_s.iter().zip(hover) {
                assert!((w - h).abs() < 0.01 * h, "{w} against {h}");
            }
        }
        assert!(!out.faults.descending);
    }
    assert!(stale > 50);
    let out = run(&mut fc, &mut sim, &sp, 3.0);
    assert_eq!(out.faults, Default::default());
    assert_eq!(out.mode, FlightMode::Flying);
    assert!((sim.state.position_m.z - 1.0).abs() < 0.02);

    let mut modes = Vec::new();
    let descent = 0.9_f32.sqrt() * hover[0];
    for _ in 0..steps(6.0) {
        let out = step_with_height(&mut fc, &mut sim, &sp, |_| None);
        if out.faults.descending {
            // Open loop on thrust: the failsafe fraction of hover (level: on every motor).
            let mean = out.motor_speed_rad_s.iter().sum::<f32>() / 4.0;
            assert!(
                (mean - descent).abs() < 0.01 * descent,
                "{mean} against {descent}"
            );
        }
        if modes.last() != Some(&(out.mode, out.faults.descending)) {
            modes.push((out.mode, out.faults.descending));
        }
    }
    assert_eq!(
        modes,
        [
            (FlightMode::Flying, false),
            (FlightMode::Landing, true),
            (FlightMode::MotorsOff, false)
        ]
    );
    assert!(sim.state.position_m.z < 0.5, "{}", sim.state.position_m.z);
}

/// A position hold whose fixes stop: level after `fix_timeout_s` (`position_stale`), and after
/// `stale_hold_s` more a closed-loop landing that a positive set point does not interrupt,
/// down to motors off.
#[test]
fn a_lost_position_holds_level_then_lands() {
    let (mut fc, mut sim, sp) = hovering(1.0, true);
    let mut seen = Vec::new();
    for _ in 0..steps(8.0) {
        let out = fc.step(&sim.sense(), &sp, None).unwrap();
        sim.advance(&out);
        let f = out.faults;
        let state = (out.mode, f.position_stale, f.descending);
        if seen.last() != Some(&state) {
            seen.push(state);
        }
        if out.mode == FlightMode::Flying && f.position_stale {
            assert_eq!([out.reference.roll_rad, out.reference.pitch_rad], [0.0; 2]);
        }
    }
    assert_eq!(
        seen,
        [
            (FlightMode::Flying, false, false),
            (FlightMode::Flying, true, false),
            (FlightMode::Landing, true, true),
            (FlightMode::MotorsOff, false, false)
        ]
    );
}

/// A motor lost in flight: the attitude error with the mixer saturated is detected
/// (`motor_fault`) within half a second, and the motors stop at once below
/// `motor_fault_cutoff_m` (here at 0.8 m), rather than flying on with a failing motor.
#[test]
fn a_lost_motor_is_detected_and_stops_the_motors_near_the_ground() {
    let (mut fc, mut sim, sp) = hovering(0.8, true);
    sim.motor_speed_gain[0] = 0.0;
    let mut detected_at = None;
    for k in 0..steps(2.0) {
        let out = run(&mut fc, &mut sim, &sp, DT);
        if out.faults.motor_fault && detected_at.is_none() {
            detected_at = Some(k as f64 * DT);
            assert_eq!(out.mode, FlightMode::MotorsOff, "below the cut-off");
            assert_eq!(out.motor_pwm, [0; 4]);
        }
    }
    let t = detected_at.expect("the lost motor is detected");
    assert!(t < 0.5, "detected after {t} s");
    // Latched: no take-off before the height set point has been <= 0.
    assert_eq!(run(&mut fc, &mut sim, &sp, 0.5).mode, FlightMode::MotorsOff);
}

/// The roll estimate's error against the plant after a burst of 10 samples that report 50 ms
/// while they come every 5 ms, in a hover turning toward a 0.1 rad roll set point, with
/// `config`; and whether every sample of the burst was refused.
fn roll_error_after_a_burst_of_50_ms_samples(config: FlightConfig) -> (f32, bool) {
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    run(&mut fc, &mut sim, &sp, 8.0);
    let roll = SetPoints {
        roll_rad: 0.1,
        ..sp
    };
    run(&mut fc, &mut sim, &roll, 0.05);
    let mut refused = true;
    for _ in 0..10 {
        let mut s = sim.sense();
        s.dt_s = 0.05;
        let out = match fc.step(&s, &roll, None) {
            Ok(out) => {
                refused = false;
                out
            }
            Err(r) => {
                assert_eq!(r.error, FlightError::DtOutOfRange);
                r.output
            }
        };
        sim.advance(&out);
    }
    let out = run(&mut fc, &mut sim, &roll, DT);
    let truth = sim.state.euler().roll as f32;
    ((out.estimate.roll_rad - truth).abs(), refused)
}

/// Samples reporting 50 ms while they come every 5 ms (the navboard fault of issue 20) are
/// refused by the default `dt_max_s` (20 ms), so the gyro is not integrated over time that did
/// not pass: the roll estimate misses only the burst's own rotation. Accepted (the former
/// 100 ms limit), each sample's rotation is counted ten times, and the high-pass estimate
/// carries that error for its 2 s time constant.
#[test]
fn samples_reporting_50_ms_are_refused_and_do_not_corrupt_the_attitude() {
    let (error, refused) = roll_error_after_a_burst_of_50_ms_samples(FlightConfig::ardrone());
    assert!(refused, "the default dt_max_s refuses 50 ms");
    let mut accepting = FlightConfig::ardrone();
    accepting.dt_max_s = 0.1;
    let (accepted_error, refused) = roll_error_after_a_burst_of_50_ms_samples(accepting);
    assert!(!refused);
    eprintln!("roll estimate error: refused {error} rad, accepted {accepted_error} rad");
    assert!(error < 0.05, "{error}");
    assert!(
        accepted_error > 3.0 * error,
        "{accepted_error} against {error}"
    );
}

/// The largest horizontal distance from the hold point in the 5 s after motor 1 drops to 70 %
/// of its thrust, in a position hold at 1 m with `local` (ideal sensors, fixes at 25 Hz).
fn drift_with_a_30_percent_weak_motor(local: LocalConfig) -> f64 {
    let mut config = FlightConfig::ardrone();
    config.local = local;
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    let sp = SetPoints {
        height_m: 1.0,
        position_m: Some([0.0, 0.0]),
        ..SetPoints::default()
    };
    run(&mut fc, &mut sim, &sp, 8.0);
    sim.motor_speed_gain[1] = 0.7_f64.sqrt();
    let mut worst = 0.0_f64;
    for _ in 0..steps(5.0) {
        let out = run(&mut fc, &mut sim, &sp, DT);
        assert_eq!(out.mode, FlightMode::Flying);
        assert!(!out.faults.motor_fault, "a weak motor is no lost motor");
        let p = sim.state.position_m;
        worst = worst.max(p.x.hypot(p.y));
    }
    worst
}

/// A motor 30 % weak: with `LocalConfig::design_with_attitude_integrators` the attitude
/// integrators take over the torque it lacks and the drone holds its position within 0.3 m;
/// with the default gains (integrators only within 0.03 rad of the reference) the torque stays
/// with the proportional terms, the high-pass estimate forgets the held error and the drone
/// turns and flies off.
#[test]
fn a_30_percent_weak_motor_is_held_within_0_3_m_by_the_attitude_integrators() {
    let v = quad_dynamics::ArDrone::thesis();
    let integrating =
        LocalConfig::design_with_attitude_integrators(&v, &LocalDesign::default(), 0.3).unwrap();
    let held = drift_with_a_30_percent_weak_motor(integrating);
    let default = drift_with_a_30_percent_weak_motor(LocalConfig::ardrone());
    eprintln!("30 % weak motor: {held:.3} m with the attitude integrators, {default:.3} m without");
    assert!(held < 0.3, "{held}");
    assert!(default > 1.0, "{default}");
}
