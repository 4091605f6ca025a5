//! FlightController in closed loop with the quad-dynamics plant and ideal sensors derived from
//! the true state (gyro = body rates, accelerometer = specific force, altimeter = height at
//! 25 Hz), on the ground at first: take-off, hover, position hold at a yaw, landing, failsafe.

use quad_control::{
    AttitudeEstimator, FlightConfig, FlightController, FlightError, FlightMode, GlobalController,
    ImuSample, LocalSetpoint, PositionFix, SetPoints, TiltReference,
};
use quad_dynamics::{ArDrone, Model, MotorMap};

mod common;
use common::{DT, G, Sim, run};

/// Each attitude estimator, with the parameters the tests fly.
fn every_attitude_estimator() -> [AttitudeEstimator; 4] {
    [
        AttitudeEstimator::HighPass {
            time_constant_s: 2.0,
        },
        AttitudeEstimator::Complementary {
            time_constant_s: 0.5,
        },
        AttitudeEstimator::Kalman(Default::default()),
        AttitudeEstimator::DriverKalman(Default::default()),
    ]
}

/// A controller on the ground with `attitude_estimator`, and set points that take off to 1 m
/// and hold a position.
fn holding_a_position(attitude_estimator: AttitudeEstimator) -> (FlightController, Sim, SetPoints) {
    let config = {
        let mut c = FlightConfig::ardrone();
        c.attitude_estimator = attitude_estimator;
        c
    };
    let sp = SetPoints {
        height_m: 1.0,
        position_m: Some([0.2, -0.1]),
        ..SetPoints::default()
    };
    (FlightController::new(config).unwrap(), Sim::on_ground(), sp)
}

#[test]
fn takes_off_hovers_and_lands() {
    let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    let mut sim = Sim::on_ground();
    let off = run(&mut fc, &mut sim, &SetPoints::default(), 0.5);
    assert_eq!(off.mode, FlightMode::MotorsOff);
    assert_eq!(off.motor_pwm, [0; 4]);

    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    let out = run(&mut fc, &mut sim, &sp, 0.5);
    assert_eq!(out.mode, FlightMode::TakeOff);
    let out = run(&mut fc, &mut sim, &sp, 6.0);
    assert_eq!(out.mode, FlightMode::Flying);
    let z = sim.state.position_m.z;
    println!("after take-off: z = {z:.3} m, pwm {:?}", out.motor_pwm);
    assert!((z - 1.0).abs() < 0.02, "height {z}");
    for p in out.motor_pwm {
        assert!((300..=340).contains(&p), "hover pwm {p}");
    }

    let land = SetPoints {
        height_m: 0.0,
        ..SetPoints::default()
    };
    let out = run(&mut fc, &mut sim, &land, 1.0);
    assert_eq!(out.mode, FlightMode::Landing);
    let out = run(&mut fc, &mut sim, &land, 6.0);
    assert_eq!(out.mode, FlightMode::MotorsOff);
    assert_eq!(out.motor_pwm, [0; 4]);
    assert!(sim.state.position_m.z < 0.3);
}

#[test]
fn holds_a_position_at_any_yaw() {
    let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    let mut sim = Sim::on_ground();
    let yaw = 2.0f32; // about 115 degrees: the heading-frame rotation matters
    let climb = SetPoints {
        height_m: 1.0,
        yaw_rad: yaw,
        ..SetPoints::default()
    };
    run(&mut fc, &mut sim, &climb, 6.0);
    let go = SetPoints {
        position_m: Some([1.0, -0.5]),
        ..climb
    };
    let out = run(&mut fc, &mut sim, &go, 8.0);
    let p = sim.state.position_m;
    println!(
        "position hold at yaw {yaw}: ({:.3}, {:.3}, {:.3}) m",
        p.x, p.y, p.z
    );
    // Within 1 cm after 8 s.
    assert!(
        (p.x - 1.0).abs() < 0.01 && (p.y + 0.5).abs() < 0.01,
        "position {p:?}"
    );
    assert!((out.estimate.yaw_rad - yaw).abs() < 0.02);
    // And at rest: over the next 4 s (three periods of the oscillation a 2.5 rad/s loop keeps
    // on the low-pass position filter at 25 Hz fixes: 3 cm, 3 degrees, 1.3 s) the position
    // stays within 1 cm and moves by less than 5 mm, the tilt stays below half a degree.
    let (mut worst, mut tilt) = (0.0f64, 0.0f64);
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for _ in 0..800 {
        run(&mut fc, &mut sim, &go, DT);
        let p = sim.state.position_m;
        worst = worst.max((p.x - 1.0).hypot(p.y + 0.5));
        for (i, v) in [p.x, p.y].into_iter().enumerate() {
            lo[i] = lo[i].min(v);
            hi[i] = hi[i].max(v);
        }
        let e = sim.state.euler();
        tilt = tilt.max(e.roll.abs().max(e.pitch.abs()));
    }
    let swing = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    println!(
        "position hold, 8 to 12 s: largest error {:.2} cm, swing {:.2} cm, largest tilt {:.2} deg",
        worst * 100.0,
        swing * 100.0,
        tilt.to_degrees()
    );
    assert!(worst < 0.01, "error {worst} m");
    assert!(swing < 0.005, "swing {swing} m");
    assert!(tilt < 0.5f64.to_radians(), "tilt {tilt} rad");
}

/// With a position set point the step reports the global loop's tilt references as the roll
/// and pitch it flew: bit for bit those of a second `GlobalController` fed with the reported
/// position and yaw estimates at each fix (held between fixes, zero before the first fix after
/// the set point came, even though the user's ignored roll and pitch are not zero).
#[test]
fn reports_the_global_loops_tilt_reference_with_a_position_set_point() {
    let config = FlightConfig::ardrone();
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    let yaw = 2.0f32;
    let climb = SetPoints {
        height_m: 1.0,
        yaw_rad: yaw,
        ..SetPoints::default()
    };
    run(&mut fc, &mut sim, &climb, 6.0);
    // A user tilt the global loop overrides, flown for a few samples first, and the switch
    // placed right after a fix so that the first samples with the position set point have
    // none.
    let tilted = SetPoints {
        roll_rad: 0.05,
        pitch_rad: -0.04,
        ..climb
    };
    let out = run(&mut fc, &mut sim, &tilted, 0.05);
    assert_eq!(
        (out.reference.roll_rad, out.reference.pitch_rad),
        (0.05, -0.04)
    );
    while sim.k % 8 != 5 {
        run(&mut fc, &mut sim, &tilted, DT);
    }
    let target = [1.0f32, -0.5];
    let go = SetPoints {
        position_m: Some(target),
        ..tilted
    };
    let mut mirror = GlobalController::new(config.global).unwrap();
    let mut expected = TiltReference::default();
    let (mut fixes, mut largest) = (0, 0.0f32);
    for k in 0..(3.0 / DT) as usize {
        let before = fc.output();
        let fix = sim.fix();
        let out = fc.step(&sim.sense(), &go, fix.as_ref()).unwrap();
        sim.advance(&out);
        assert_eq!(out.mode, FlightMode::Flying);
        if fix.is_some() && before.mode == FlightMode::Flying {
            let dt_fix = (before.estimate.fix_age_s + DT as f32).min(1.0);
            expected = mirror
                .update(
                    target[0],
                    target[1],
                    &out.estimate.position,
                    out.estimate.yaw_rad,
                    dt_fix,
                )
                .unwrap();
            fixes += 1;
        }
        if fixes == 0 {
            assert_eq!(expected, TiltReference::default(), "sample {k}");
        }
        assert_eq!(
            (out.reference.roll_rad, out.reference.pitch_rad),
            (expected.roll_rad, expected.pitch_rad),
            "sample {k}, {fixes} fixes"
        );
        assert_eq!(out.reference.yaw_rad, yaw);
        assert_eq!(out.reference, fc.reference());
        largest = largest.max(expected.roll_rad.abs().max(expected.pitch_rad.abs()));
    }
    println!(
        "position set point 1.1 m away: largest tilt reference {largest:.4} rad, {fixes} fixes"
    );
    assert!(fixes > 70, "{fixes} fixes in 3 s at 25 Hz");
    // Away from the target the loop tilts (here to its limit), never beyond it.
    let limit = config.global.max_tilt_rad;
    assert!(
        largest > 0.5 * limit,
        "largest tilt reference {largest} rad"
    );
    assert!(largest <= limit, "largest tilt reference {largest} rad");

    // The position set point dropped: the user's set points again, clamped.
    let back = SetPoints {
        roll_rad: 0.5,
        pitch_rad: -0.01,
        ..climb
    };
    let out = fc.step(&sim.sense(), &back, None).unwrap();
    assert_eq!(out.reference.roll_rad, config.max_tilt_setpoint_rad);
    assert_eq!(out.reference.pitch_rad, -0.01);
}

/// Without a position set point the step reports the user's roll and pitch clamped to the tilt
/// limit; the height reference is the estimate during take-off, then slews at the climb and
/// descent rates; motors off report zero.
#[test]
fn reports_the_clamped_user_set_points_and_the_slewed_height_reference() {
    let config = FlightConfig::ardrone();
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    let off = run(
        &mut fc,
        &mut sim,
        &SetPoints {
            yaw_rad: 0.7,
            ..SetPoints::default()
        },
        0.1,
    );
    assert_eq!(off.mode, FlightMode::MotorsOff);
    assert_eq!(off.reference, LocalSetpoint::default());

    // Take-off: the height PID is held at the estimate; a position set point gives level.
    let sp = SetPoints {
        height_m: 1.0,
        yaw_rad: 0.3,
        position_m: Some([0.0, 0.0]),
        ..SetPoints::default()
    };
    let mut takeoff_samples = 0;
    for _ in 0..(6.0 / DT) as usize {
        let fix = sim.fix();
        let out = fc.step(&sim.sense(), &sp, fix.as_ref()).unwrap();
        sim.advance(&out);
        if out.mode == FlightMode::TakeOff {
            takeoff_samples += 1;
            assert_eq!(out.reference.height_m, out.estimate.height_m);
            assert_eq!(
                (out.reference.roll_rad, out.reference.pitch_rad),
                (0.0, 0.0)
            );
            assert_eq!(out.reference.yaw_rad, 0.3);
        }
    }
    assert!(
        takeoff_samples > 150,
        "{takeoff_samples} samples of take-off"
    );
    assert_eq!(fc.mode(), FlightMode::Flying);

    // Clamped user set points (roll beyond the 12 degree limit, pitch beyond its negative).
    let lim = config.max_tilt_setpoint_rad;
    let tilt = SetPoints {
        height_m: 1.0,
        roll_rad: 0.5,
        pitch_rad: -0.3,
        yaw_rad: -0.2,
        position_m: None,
    };
    let out = run(&mut fc, &mut sim, &tilt, DT);
    assert_eq!(out.reference.roll_rad, lim);
    assert_eq!(out.reference.pitch_rad, -lim);
    assert_eq!(out.reference.yaw_rad, -0.2);
    let inside = SetPoints {
        roll_rad: 0.02,
        pitch_rad: -0.03,
        ..tilt
    };
    let out = run(&mut fc, &mut sim, &inside, DT);
    assert_eq!(
        (out.reference.roll_rad, out.reference.pitch_rad),
        (0.02, -0.03)
    );
    let out = run(
        &mut fc,
        &mut sim,
        &SetPoints {
            yaw_rad: 0.0,
            ..inside
        },
        2.0,
    );
    approx::assert_relative_eq!(out.reference.height_m, 1.0, epsilon = 1e-5);

    // A height step up: the reference climbs at climb_rate_m_s, then holds the set point.
    let up = SetPoints {
        height_m: 2.0,
        ..SetPoints::default()
    };
    let mut prev = out.reference.height_m;
    let climb_step = config.climb_rate_m_s * DT as f32;
    for k in 0..(2.5 / DT) as usize {
        let out = run(&mut fc, &mut sim, &up, DT);
        let h = out.reference.height_m;
        let expected = (prev + climb_step).min(2.0);
        approx::assert_relative_eq!(h, expected, epsilon = 1e-5);
        if k == 100 {
            // 0.5 s after the step: 0.25 m up, whatever the plant has done yet.
            assert!(
                (h - 1.0 - 101.0 * climb_step).abs() < 1e-4,
                "height reference {h}"
            );
        }
        prev = h;
    }
    assert_eq!(prev, 2.0);

    // Landing: down at descent_rate_m_s toward 0, then motors off and all zero.
    let land = SetPoints::default();
    let out = run(&mut fc, &mut sim, &land, 1.0);
    assert_eq!(out.mode, FlightMode::Landing);
    let expected = 2.0 - 200.0 * config.descent_rate_m_s * DT as f32;
    assert!(
        (out.reference.height_m - expected).abs() < 1e-4,
        "{}",
        out.reference.height_m
    );
    let out = run(&mut fc, &mut sim, &land, 10.0);
    assert_eq!(out.mode, FlightMode::MotorsOff);
    assert_eq!(out.reference, LocalSetpoint::default());
}

/// A tilt bias is integrated away: a gyro bias of 0.5 degree/s on roll and pitch leaves the
/// high-pass attitude estimate 1 degree off on each axis (tau 2 s times the bias), which the
/// position loop's proportional term alone would hold 8 cm off the set point (`g tan(1 deg)
/// sqrt(2) / kp`). The position integrator (active within 0.1 m) takes it out.
#[test]
fn the_position_integrator_removes_a_tilt_bias() {
    let hold = |config: FlightConfig| {
        let mut fc = FlightController::new(config).unwrap();
        let mut sim = Sim::on_ground();
        sim.gyro_bias_rad_s = 0.5f64.to_radians();
        let sp = SetPoints {
            height_m: 1.0,
            position_m: Some([0.0, 0.0]),
            ..SetPoints::default()
        };
        let mut at = Vec::new();
        for _ in 0..6 {
            run(&mut fc, &mut sim, &sp, 5.0);
            let p = sim.state.position_m;
            at.push(p.x.hypot(p.y));
        }
        at
    };
    let with = hold(FlightConfig::ardrone());
    let mut without = FlightConfig::ardrone();
    without.global.x.ki = 0.0;
    without.global.y.ki = 0.0;
    let without = hold(without);
    println!("tilt bias, error every 5 s: integrator {with:.3?} m, none {without:.3?} m");
    let kp = f64::from(FlightConfig::ardrone().global.x.kp);
    let offset = G * 1f64.to_radians().tan() * 2f64.sqrt() / kp;
    assert!(
        (without[5] - offset).abs() < 0.1 * offset,
        "{without:?} vs {offset}"
    );
    assert!(with[3] < 0.02 && with[5] < 0.01, "{with:?}");
}

/// The hold of a rejected sample in closed-loop flight: `held` is four equal speeds at the root
/// mean square of the last command `last`, so the thrust (which goes with the speed squared) is
/// kept and the torque is zero. Tolerance: the f32 root of a mean of four f32 squares is within
/// about one f32 epsilon of the exact one (half an ulp per square, per sum and for the root);
/// two allow for it, and the squares' sum then within twice that.
fn assert_levelled(held: [f32; 4], last: [f32; 4], label: &str) {
    assert!(
        held.iter().all(|&w| w == held[0]),
        "{label}: four equal speeds, {held:?}"
    );
    let squares = |w: [f32; 4]| w.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>();
    let eps = f64::from(f32::EPSILON);
    approx::assert_relative_eq!(
        f64::from(held[0]),
        (squares(last) / 4.0).sqrt(),
        max_relative = 2.0 * eps
    );
    approx::assert_relative_eq!(squares(held), squares(last), max_relative = 4.0 * eps);
}

/// `true` if the four speeds differ by more than `rad_s`: a command with torque in it.
fn spread_over(w: [f32; 4], rad_s: f32) -> bool {
    let max = w.iter().copied().fold(f32::MIN, f32::max);
    let min = w.iter().copied().fold(f32::MAX, f32::min);
    max - min > rad_s
}

#[test]
fn rejected_samples_level_the_last_command_then_failsafe_then_off() {
    let config = FlightConfig::ardrone();
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    run(&mut fc, &mut sim, &sp, 6.0);
    // Caught in a roll and yaw manoeuvre, so that the last command carries torque.
    let sp = SetPoints {
        roll_rad: 0.1,
        yaw_rad: 0.5,
        ..sp
    };
    let flying = run(&mut fc, &mut sim, &sp, 0.05);
    assert_eq!(flying.mode, FlightMode::Flying);
    assert!(
        spread_over(flying.motor_speed_rad_s, 10.0),
        "{:?}",
        flying.motor_speed_rad_s
    );
    let before = fc;

    let mut bad = sim.sense();
    bad.gyro_rad_s[1] = f32::NAN;
    let mut level = None;
    for k in 1..config.failsafe_after_rejected {
        let r = fc.step(&bad, &sp, None).unwrap_err();
        assert_eq!(r.error, FlightError::NonFiniteSample);
        assert_eq!(r.output.mode, FlightMode::Flying);
        assert_levelled(
            r.output.motor_speed_rad_s,
            flying.motor_speed_rad_s,
            &format!("rejection {k}"),
        );
        // Every later rejection holds the same level, to the bit.
        let w = *level.get_or_insert(r.output.motor_speed_rad_s);
        assert_eq!(r.output.motor_speed_rad_s, w, "rejection {k}");
        assert_eq!(r.output, fc.output(), "the level is the command last sent");
        assert_eq!(r.output.rejected_in_a_row, k);
        assert_eq!(r.output.estimate, flying.estimate);
        assert_eq!(
            r.output.reference, flying.reference,
            "the last flown set points"
        );
    }
    // Nothing but the counter and the held command changed: a valid sample now gives exactly
    // what it gives the controller that never saw the rejected ones.
    let good = sim.sense();
    let (mut a, mut b) = (fc, before);
    assert_eq!(
        a.step(&good, &sp, None).unwrap(),
        b.step(&good, &sp, None).unwrap()
    );
    assert_eq!(
        a, b,
        "the held level leaves no trace after an accepted sample"
    );

    let r = fc.step(&bad, &sp, None).unwrap_err();
    assert_eq!(r.output.mode, FlightMode::Failsafe);
    // The open-loop descent flies no set point: the last flown ones are reported.
    assert_eq!(r.output.reference, flying.reference);
    let w = r.output.motor_speed_rad_s;
    assert!(w.iter().all(|&x| x == w[0]), "level descent command");
    assert!(w[0] < flying.motor_speed_rad_s.iter().copied().fold(0.0, f32::max));
    // Valid data again during the failsafe: a closed-loop landing, even with a positive set
    // point, and no new take-off until the set point has been <= 0.
    let mut recover = fc;
    let mut recover_sim = Sim {
        model: Model::new(ArDrone::thesis()).unwrap(),
        ..sim
    };
    let o = run(&mut recover, &mut recover_sim, &sp, 0.1);
    assert_eq!(o.mode, FlightMode::Landing);
    let o = run(&mut recover, &mut recover_sim, &sp, 8.0);
    assert_eq!(o.mode, FlightMode::MotorsOff, "landed and stays off");
    let o = run(&mut recover, &mut recover_sim, &SetPoints::default(), 0.1);
    assert_eq!(o.mode, FlightMode::MotorsOff);
    let o = run(&mut recover, &mut recover_sim, &sp, 0.1);
    assert_eq!(o.mode, FlightMode::TakeOff, "re-armed by a zero set point");

    let steps = (config.failsafe_descent_s / config.nominal_dt_s).ceil() as usize + 1;
    let mut last = r.output;
    for _ in 0..steps {
        last = fc.step(&bad, &sp, None).unwrap_err().output;
    }
    assert_eq!(last.mode, FlightMode::MotorsOff);
    assert_eq!(last.motor_pwm, [0; 4]);
    assert_eq!(
        last.reference,
        LocalSetpoint::default(),
        "motors off: no set point"
    );
    // Valid data after the failsafe ran out: still off until the set point has been <= 0.
    let o = fc.step(&sim.sense(), &sp, None).unwrap();
    assert_eq!(o.mode, FlightMode::MotorsOff);
}

/// The level hold is closed-loop flight's: a rejected sample while landing levels the last
/// command too, one during the take-off ramp holds it as it was (the ramp flies its thrust
/// open loop and starts on the ground; the rule is for closed-loop flight), and with the
/// motors off the output stays zero.
#[test]
fn the_level_hold_is_for_closed_loop_flight_only() {
    let config = FlightConfig::ardrone();
    let bad_dt = |sim: &Sim| ImuSample {
        dt_s: 0.0,
        ..sim.sense()
    };
    // Motors off.
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    run(&mut fc, &mut sim, &SetPoints::default(), 0.1);
    let r = fc
        .step(&bad_dt(&sim), &SetPoints::default(), None)
        .unwrap_err();
    assert_eq!(r.error, FlightError::DtOutOfRange);
    assert_eq!(
        (r.output.mode, r.output.motor_speed_rad_s),
        (FlightMode::MotorsOff, [0.0; 4])
    );
    // The take-off ramp with a roll set point: its last command, torque and all.
    let sp = SetPoints {
        height_m: 1.0,
        roll_rad: 0.1,
        ..SetPoints::default()
    };
    let ramp = run(&mut fc, &mut sim, &sp, 0.3);
    assert_eq!(ramp.mode, FlightMode::TakeOff);
    assert!(
        spread_over(ramp.motor_speed_rad_s, 10.0),
        "{:?}",
        ramp.motor_speed_rad_s
    );
    let r = fc.step(&bad_dt(&sim), &sp, None).unwrap_err();
    assert_eq!(r.output.mode, FlightMode::TakeOff);
    assert_eq!(r.output.motor_speed_rad_s, ramp.motor_speed_rad_s);
    // Landing, caught in a yaw turn: levelled.
    let climb = SetPoints {
        roll_rad: 0.0,
        ..sp
    };
    run(&mut fc, &mut sim, &climb, 6.0);
    let land = SetPoints {
        height_m: 0.0,
        yaw_rad: 0.5,
        ..SetPoints::default()
    };
    let landing = run(&mut fc, &mut sim, &land, 0.05);
    assert_eq!(landing.mode, FlightMode::Landing);
    assert!(
        spread_over(landing.motor_speed_rad_s, 10.0),
        "{:?}",
        landing.motor_speed_rad_s
    );
    let r = fc.reject_sample();
    assert_eq!(r.mode, FlightMode::Landing);
    assert_levelled(r.motor_speed_rad_s, landing.motor_speed_rad_s, "landing");
}

/// The hand-over from the take-off ramp to the height loop does not jump the motors.
#[test]
fn takeoff_hands_over_without_a_jump() {
    let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
    let mut sim = Sim::on_ground();
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    let mut prev = fc.step(&sim.sense(), &sp, None).unwrap();
    sim.advance(&prev);
    let mut largest_step = 0.0f32;
    let mut switched = false;
    for _ in 0..400 {
        let out = fc.step(&sim.sense(), &sp, None).unwrap();
        sim.advance(&out);
        let jump = (0..4)
            .map(|i| (out.motor_speed_rad_s[i] - prev.motor_speed_rad_s[i]).abs())
            .fold(0.0, f32::max);
        if prev.mode == FlightMode::TakeOff && out.mode == FlightMode::Flying {
            switched = true;
            println!("hand-over step: {jump:.2} rad/s");
            // The ramp itself moves 3054 - 2578 = 476 rad/s in 200 steps: 2.4 rad/s per step.
            assert!(jump < 5.0, "jump at hand-over {jump} rad/s");
        }
        largest_step = largest_step.max(jump);
        prev = out;
    }
    assert!(switched);
    println!("largest step during take-off: {largest_step:.2} rad/s");
}

/// The same take-off and hover with the physical allocation instead of the rotor-speed mixing.
#[test]
fn physical_allocation_takes_off_and_hovers() {
    let local = quad_control::LocalConfig::design_physical(
        &ArDrone::thesis(),
        &quad_control::LocalDesign::default(),
    )
    .unwrap();
    let mut fc = FlightController::new({
        let mut c = FlightConfig::ardrone();
        c.local = local;
        c
    })
    .unwrap();
    let mut sim = Sim::on_ground();
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    let out = run(&mut fc, &mut sim, &sp, 7.0);
    assert_eq!(out.mode, FlightMode::Flying);
    let z = sim.state.position_m.z;
    assert!((z - 1.0).abs() < 0.02, "height {z}");
    for p in out.motor_pwm {
        assert!((300..=340).contains(&p), "hover pwm {p}");
    }
}

/// `a` and `b` give the same output for the next sample and are then equal: whatever `a` went
/// through (rejections) left no trace but the rejected-sample counter, which an accepted
/// sample clears.
fn same_from_here(
    mut a: FlightController,
    mut b: FlightController,
    sample: &ImuSample,
    sp: &SetPoints,
    fix: Option<PositionFix>,
    label: AttitudeEstimator,
) {
    assert_eq!(
        a.step(sample, sp, fix.as_ref()).unwrap(),
        b.step(sample, sp, fix.as_ref()).unwrap(),
        "{label:?}"
    );
    assert_eq!(a, b, "{label:?}");
}

/// Every attitude estimator: a rejected sample of each kind (NaN accelerometer, dt out of range,
/// height beyond the sensor, infinite set point) changes nothing but the rejected-sample counter
/// and the held command, so the next valid sample gives exactly what it gives a controller that
/// never saw it, and the rejected output is the last valid command levelled.
#[test]
fn a_rejected_sample_changes_nothing_for_every_estimator() {
    for attitude_estimator in every_attitude_estimator() {
        let (mut fc, mut sim, sp) = holding_a_position(attitude_estimator);
        let last = run(&mut fc, &mut sim, &sp, 3.0);
        assert_eq!(last.mode, FlightMode::Flying);
        let good = sim.sense();
        let mut bads = [good; 3];
        bads[0].accel_g[0] = f32::NAN;
        bads[1].dt_s = 0.5;
        bads[2].height_m = Some(1e3);
        let before = fc;
        for (k, bad) in bads.iter().enumerate() {
            let r = fc.step(bad, &sp, sim.fix().as_ref()).unwrap_err();
            assert_levelled(
                r.output.motor_speed_rad_s,
                last.motor_speed_rad_s,
                &format!("{attitude_estimator:?} {k}"),
            );
            assert_eq!(r.output.estimate, last.estimate);
            assert_eq!(r.output.rejected_in_a_row, k as u32 + 1);
        }
        let bad_sp = SetPoints {
            yaw_rad: f32::INFINITY,
            ..sp
        };
        let r = fc.step(&good, &bad_sp, None).unwrap_err();
        assert_eq!(r.error, FlightError::NonFiniteSetPoint);
        // The position set point is checked too (when there is one).
        for position_m in [[f32::NAN, 0.0], [0.0, f32::NEG_INFINITY]] {
            let bad_sp = SetPoints {
                position_m: Some(position_m),
                ..sp
            };
            let r = fc.step(&good, &bad_sp, sim.fix().as_ref()).unwrap_err();
            assert_eq!(r.error, FlightError::NonFiniteSetPoint, "{position_m:?}");
        }
        same_from_here(fc, before, &good, &sp, sim.fix(), attitude_estimator);
    }
}

/// Defect 1 of issue 13: a finite but absurd fix (3.4e38 m) is refused alone. The step
/// succeeds with `fix_rejected`, the attitude and height update as they do without a fix (the
/// controller ends exactly as one that got no fix), no filter sees the fix, and the next
/// plausible fixes are used again. `MAX_FIX_M` is the edge: a fix on it is used, one past it
/// refused.
#[test]
fn an_absurd_fix_is_refused_alone_and_the_sample_still_updates_attitude_and_height() {
    for attitude_estimator in every_attitude_estimator() {
        let (mut fc, mut sim, sp) = holding_a_position(attitude_estimator);
        run(&mut fc, &mut sim, &sp, 3.0);
        let mut good = sim.sense();
        // A rotating drone, so that the attitude update changes both angles, and a new height,
        // so that the regression window takes a sample.
        good.gyro_rad_s = [0.3, -0.2, 0.1];
        good.height_m = Some(sim.state.position_m.z as f32 + 0.05);
        let before = fc;
        for far in [3.4e38, -3.4e38, quad_control::MAX_POSITION_FIX_M * 1.001] {
            for fix in [
                PositionFix { x_m: far, y_m: 0.0 },
                PositionFix { x_m: 0.0, y_m: far },
            ] {
                let mut fc = before;
                let out = fc.step(&good, &sp, Some(&fix)).unwrap();
                assert!(out.fix_rejected, "{attitude_estimator:?} {fix:?}");
                assert_ne!(out.estimate.roll_rad, before.estimate().roll_rad);
                assert_eq!(
                    out.estimate.height_m,
                    good.height_m.unwrap(),
                    "the height is used"
                );
                let mut reference = before;
                assert_eq!(out, {
                    let mut o = reference.step(&good, &sp, None).unwrap();
                    o.fix_rejected = true;
                    o
                });
                assert_eq!(fc, reference, "{attitude_estimator:?}: as without a fix");
            }
        }
        // Afterwards plausible fixes are used (the position estimate follows them), up to the
        // edge of the range.
        let mut fc = before;
        let _ = fc.step(
            &good,
            &sp,
            Some(&PositionFix {
                x_m: 3.4e38,
                y_m: 0.0,
            }),
        );
        sim.advance(&fc.output());
        let o = run(&mut fc, &mut sim, &sp, 1.0);
        assert!(!o.fix_rejected);
        assert!(o.estimate.fix_age_s < 0.05);
        let truth = [sim.state.position_m.x as f32, sim.state.position_m.y as f32];
        assert!(
            (o.estimate.position.x_m - truth[0]).abs() < 0.05,
            "{:?}",
            o.estimate
        );
        assert!(
            (o.estimate.position.y_m - truth[1]).abs() < 0.05,
            "{:?}",
            o.estimate
        );
        let edge = PositionFix {
            x_m: quad_control::MAX_POSITION_FIX_M,
            y_m: -quad_control::MAX_POSITION_FIX_M,
        };
        // The innovation gate applies only while the last fix is younger than
        // `fix_timeout_s`: past it, the edge is taken as it is.
        for _ in 0..120 {
            let o = fc.step(&sim.sense(), &sp, None).unwrap();
            sim.advance(&o);
        }
        let o = fc.step(&sim.sense(), &sp, Some(&edge)).unwrap();
        assert!(!o.fix_rejected, "the edge of the range is plausible");
        assert_eq!(o.estimate.fix_age_s, 0.0);
    }
}

/// `reset` brings back the state of `new` (for the filters without learned calibration: the
/// high-pass and complementary attitude filters), caches included: the attitude's sines and
/// cosines, the position estimate, the global loop.
#[test]
fn reset_is_new_again() {
    for attitude_estimator in [
        AttitudeEstimator::HighPass {
            time_constant_s: 2.0,
        },
        AttitudeEstimator::Complementary {
            time_constant_s: 0.5,
        },
    ] {
        let config = {
            let mut c = FlightConfig::ardrone();
            c.attitude_estimator = attitude_estimator;
            c
        };
        let mut fc = FlightController::new(config).unwrap();
        let mut sim = Sim::on_ground();
        let sp = SetPoints {
            height_m: 1.0,
            position_m: Some([0.4, -0.3]),
            ..SetPoints::default()
        };
        run(&mut fc, &mut sim, &sp, 3.0);
        let est = fc.estimate();
        assert!(est.roll_rad != 0.0 && est.position.x_m != 0.0, "{est:?}");
        fc.reset();
        let fresh = FlightController::new(config).unwrap();
        assert_eq!(fc, fresh, "{attitude_estimator:?}");
        // And so the next step too (the Euler rates use the cached sines and cosines).
        let mut tilted = sim.sense();
        tilted.gyro_rad_s = [0.3, -0.2, 0.1];
        let (mut a, mut b) = (fc, fresh);
        assert_eq!(
            a.step(&tilted, &sp, sim.fix().as_ref()),
            b.step(&tilted, &sp, sim.fix().as_ref())
        );
    }
}

/// Every scalar of the configuration is checked under its own name.
#[test]
fn invalid_flight_configs_are_named() {
    let bad = |c: FlightConfig| FlightController::new(c).unwrap_err();
    let base = FlightConfig::ardrone();
    assert_eq!(
        bad({
            let mut c = base;
            c.fix_timeout_s = 0.0;
            c
        }),
        FlightError::InvalidConfig {
            field: "fix_timeout_s"
        }
    );
    assert_eq!(
        bad({
            let mut c = base;
            c.failsafe_descent_s = f32::NAN;
            c
        }),
        FlightError::InvalidConfig {
            field: "failsafe_descent_s"
        }
    );
    assert_eq!(
        bad({
            let mut c = base;
            c.dt_max_s = 1e-5;
            c
        }),
        FlightError::InvalidConfig { field: "dt_max_s" }
    );
    // A motor map whose command range reaches outside the 9-bit PWM range 0..511: the step's
    // one clamp per motor keeps the counts in the map's range, which must be the PWM's too (a
    // map from -200 would have made a negative count, and a wrapped u16 of it).
    let map = |command_min: f32, command_max: f32| {
        let mut c = base;
        c.motor_map = MotorMap {
            command_min,
            command_max,
            ..MotorMap::thesis()
        };
        c
    };
    for (lo, hi) in [(-200.0, 300.0), (56.0, 600.0), (-1.0, 512.0)] {
        assert_eq!(
            bad(map(lo, hi)),
            FlightError::InvalidConfig { field: "motor_map" },
            "{lo}..{hi}"
        );
    }
    assert!(FlightController::new(map(0.0, 511.0)).is_ok());
}

/// The PWM counts lie in the motor map's command range (which lies in 0..511), and the top of
/// it is reached at full speed: a drone climbing flat out (its altimeter stuck at 0.5 m under a
/// 6 m set point) with the thesis map, with maps that end at 300 and start at 0, and with a map
/// whose top speed (30,000 RPM) lies below the mixer's limit (40,690 RPM: the counts are
/// clamped to the map's top).
#[test]
fn pwm_counts_stay_in_the_maps_range_and_reach_its_top() {
    let thesis = MotorMap::thesis();
    for (command_min, command_max, motor_rpm_at_max) in [
        (56.0, 511.0, thesis.motor_rpm_at_max),
        (0.0, 300.0, thesis.motor_rpm_at_max),
        (0.0, 511.0, thesis.motor_rpm_at_max),
        (56.0, 300.0, 30_000.0),
    ] {
        let mut config = FlightConfig::ardrone();
        config.motor_map = MotorMap {
            command_min,
            command_max,
            motor_rpm_at_max,
            ..thesis
        };
        let mut fc = FlightController::new(config).unwrap();
        let mut sim = Sim::on_ground();
        let sp = SetPoints {
            height_m: 6.0,
            ..SetPoints::default()
        };
        let mut top = 0;
        for k in 0..2000 {
            let mut sample = sim.sense();
            if k >= 1200 {
                sample.height_m = Some(0.5);
            }
            let out = fc.step(&sample, &sp, None).unwrap();
            for (&pwm, &fraction) in out.motor_pwm.iter().zip(&out.motor_fraction) {
                assert!(
                    f32::from(pwm) <= command_max,
                    "{command_min}..{command_max}: pwm {pwm}"
                );
                assert!((0.0..=1.0).contains(&fraction));
                assert!((fraction * 511.0 - f32::from(pwm)).abs() <= 0.5);
                top = top.max(pwm);
            }
            sim.advance(&out);
        }
        assert_eq!(f32::from(top), command_max, "{command_min}..{command_max}");
    }
}

/// Defect 2 of issue 13: after a failsafe, `kill` clears the latch, so the next positive height
/// set point takes off (without `kill`, the landed controller waits for a set point `<= 0`:
/// `rejected_samples_level_the_last_command_then_failsafe_then_off`).
#[test]
fn kill_after_a_failsafe_allows_a_new_takeoff() {
    let config = FlightConfig::ardrone();
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    for recovered in [false, true] {
        let mut fc = FlightController::new(config).unwrap();
        let mut sim = Sim::on_ground();
        run(&mut fc, &mut sim, &sp, 6.0);
        let mut bad = sim.sense();
        bad.dt_s = f32::NAN;
        for _ in 0..config.failsafe_after_rejected {
            let _ = fc.step(&bad, &sp, None);
        }
        assert_eq!(fc.mode(), FlightMode::Failsafe);
        if recovered {
            // A valid sample: the uninterruptible landing.
            let o = fc.step(&sim.sense(), &sp, None).unwrap();
            assert_eq!(o.mode, FlightMode::Landing);
        }
        fc.kill();
        assert_eq!(fc.mode(), FlightMode::MotorsOff);
        let o = fc.step(&sim.sense(), &sp, None).unwrap();
        assert_eq!(o.mode, FlightMode::TakeOff, "recovered: {recovered}");
        // A take-off still needs a positive set point.
        fc.kill();
        let o = fc.step(&sim.sense(), &SetPoints::default(), None).unwrap();
        assert_eq!(o.mode, FlightMode::MotorsOff);
    }
}

/// Defect 3 of issue 13: every numeric field has a physical range, the error names the field,
/// and the filter parameters are checked whichever filter is selected.
#[test]
fn configurations_that_cannot_fly_are_refused_by_name() {
    type Edit = fn(&mut FlightConfig);
    let cases: [(Edit, &str); 14] = [
        (|c| c.nominal_dt_s = 5.0, "nominal_dt_s"),
        (|c| c.nominal_dt_s = 1e-5, "nominal_dt_s"),
        (|c| c.dt_max_s = 5.0, "dt_max_s"),
        (|c| c.height_period_s = 3.4e38, "height_period_s"),
        (|c| c.takeoff_ramp_s = 3.4e38, "takeoff_ramp_s"),
        (|c| c.climb_rate_m_s = 1e3, "climb_rate_m_s"),
        (|c| c.descent_rate_m_s = f32::INFINITY, "descent_rate_m_s"),
        (|c| c.height_max_m = 100.0, "height_max_m"),
        (|c| c.landing_cutoff_m = 50.0, "landing_cutoff_m"),
        (|c| c.failsafe_descent_s = 3.4e38, "failsafe_descent_s"),
        (
            |c| c.failsafe_after_rejected = u32::MAX,
            "failsafe_after_rejected",
        ),
        (|c| c.fix_timeout_s = 3.4e38, "fix_timeout_s"),
        (
            |c| {
                c.attitude_estimator = AttitudeEstimator::HighPass {
                    time_constant_s: 3.4e38,
                }
            },
            "attitude_estimator.time_constant_s",
        ),
        (
            |c| {
                c.position_filter = quad_control::PositionFilterKind::LowPass {
                    position_time_constant_s: 0.05,
                    velocity_time_constant_s: 3.4e38,
                }
            },
            "position_filter.velocity_time_constant_s",
        ),
    ];
    for (edit, field) in cases {
        let mut c = FlightConfig::ardrone();
        edit(&mut c);
        assert_eq!(
            c.validate(),
            Err(FlightError::InvalidConfig { field }),
            "{field}"
        );
        assert_eq!(
            FlightController::new(c).unwrap_err(),
            FlightError::InvalidConfig { field }
        );
    }
    // A Kalman filter's own parameters are checked by `validate` too, not only by `new`.
    let mut c = FlightConfig::ardrone();
    let k = quad_control::AngleBiasKalmanConfig {
        measurement_std_rad: f32::NAN,
        ..Default::default()
    };
    c.attitude_estimator = AttitudeEstimator::Kalman(k);
    assert!(matches!(c.validate(), Err(FlightError::Estimator(_))));
    // The ranges' ends are valid.
    let mut c = FlightConfig::ardrone();
    c.nominal_dt_s = c.dt_max_s;
    c.attitude_estimator = AttitudeEstimator::Complementary {
        time_constant_s: 1e4,
    };
    assert!(FlightController::new(c).is_ok());
}

/// Defect 4 of issue 13: a new height outside the altimeter's range `[0, MAX_HEIGHT_M]` is
/// refused by name (0 and the ground band below 0.26 m are accepted: the real sonar reads
/// there on the ground); a sample without a new height carries none to check.
#[test]
fn heights_outside_the_altimeters_range_are_refused() {
    // The range check alone: the innovation gate wide open (it would refuse the jumps between
    // these test heights).
    let mut c = FlightConfig::ardrone();
    c.height_gate_m = quad_control::MAX_HEIGHT_M;
    let mut fc = FlightController::new(c).unwrap();
    let sample = |h: Option<f32>| ImuSample {
        accel_g: [0.0, 0.0, 1.0],
        height_m: h,
        dt_s: 0.005,
        ..ImuSample::default()
    };
    let sp = SetPoints::default();
    for h in [-1e-6, -50.0, quad_control::MAX_HEIGHT_M + 0.01, 3.4e38] {
        let r = fc.step(&sample(Some(h)), &sp, None).unwrap_err();
        assert_eq!(r.error, FlightError::HeightOutOfRange, "{h}");
    }
    let r = fc.step(&sample(Some(f32::NAN)), &sp, None).unwrap_err();
    assert_eq!(r.error, FlightError::NonFiniteSample);
    for h in [0.0, 0.1, 0.26, quad_control::MAX_HEIGHT_M] {
        let o = fc.step(&sample(Some(h)), &sp, None).unwrap();
        assert_eq!(o.estimate.height_m, h);
    }
    let o = fc.step(&sample(None), &sp, None).unwrap();
    assert_eq!(o.estimate.height_m, quad_control::MAX_HEIGHT_M, "held");
}

/// `FlightOutput::setpoint_clamped` reports a clamped height or tilt set point.
#[test]
fn clamped_set_points_are_reported() {
    let config = FlightConfig::ardrone();
    let mut fc = FlightController::new(config).unwrap();
    let s = ImuSample {
        accel_g: [0.0, 0.0, 1.0],
        height_m: Some(0.3),
        dt_s: 0.005,
        ..ImuSample::default()
    };
    let lim = config.max_tilt_setpoint_rad;
    let sp = |height_m: f32, roll_rad: f32, pitch_rad: f32, position: bool| SetPoints {
        height_m,
        roll_rad,
        pitch_rad,
        position_m: position.then_some([0.0, 0.0]),
        ..SetPoints::default()
    };
    for (p, clamped) in [
        (sp(1.0, 0.0, 0.0, false), false),
        (sp(0.0, 0.0, 0.0, false), false),
        // A negative height is flown as 0 (motors off), as the C ABI has always reported it.
        (sp(-1.0, 0.0, 0.0, false), true),
        (sp(config.height_max_m, lim, -lim, false), false),
        (sp(config.height_max_m + 0.1, 0.0, 0.0, false), true),
        (sp(config.height_min_m - 0.1, 0.0, 0.0, false), true),
        (sp(1.0, lim * 1.01, 0.0, false), true),
        (sp(1.0, 0.0, -lim * 1.01, false), true),
        // With a position set point the user's tilt is not flown, so not clamped.
        (sp(1.0, 1.0, 1.0, true), false),
    ] {
        let o = fc.step(&s, &p, None).unwrap();
        assert_eq!(o.setpoint_clamped, clamped, "{p:?}");
    }
}

/// `reject_sample` counts a sample that never arrived exactly as a rejected one: the same
/// outputs, the same failsafe, step by step.
#[test]
fn reject_sample_counts_like_a_rejected_sample() {
    let config = FlightConfig::ardrone();
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    let sp = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    run(&mut fc, &mut sim, &sp, 6.0);
    let (mut a, mut b) = (fc, fc);
    let mut bad = sim.sense();
    bad.dt_s = f32::NAN;
    let steps = config.failsafe_after_rejected as usize
        + (config.failsafe_descent_s / config.nominal_dt_s) as usize
        + 5;
    let mut modes = Vec::new();
    for _ in 0..steps {
        let oa = a.reject_sample();
        let ob = b.step(&bad, &sp, None).unwrap_err().output;
        assert_eq!(oa, ob);
        modes.push(oa.mode);
    }
    assert_eq!(a, b);
    assert!(modes.contains(&FlightMode::Failsafe));
    assert_eq!(modes.last(), Some(&FlightMode::MotorsOff));
}
