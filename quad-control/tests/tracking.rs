//! `FlightController::track`: a moving reference flown with feed-forward by the flight
//! controller's global loop, in closed loop with the quad-dynamics plant and ideal sensors.

use quad_control::{
    Circle, FlightConfig, FlightController, FlightError, FlightMode, GlobalController, SetPoints,
    TiltReference, Trajectory, TrajectorySample,
};

mod common;
use common::{DT, Sim, run};

/// In flight with a position set point, every fix runs the global loop's
/// [`GlobalController::track`] on the reference given with that step (a mirror of the loop on
/// the same estimates gives the same tilt reference, bit for bit); the reference is consumed
/// by its step, so a step without one holds the set point as the thesis' cascade does; and a
/// non-finite reference is refused whole, changing nothing.
#[test]
fn the_global_loop_tracks_the_reference_of_each_step() {
    let config = FlightConfig::ardrone();
    let mut fc = FlightController::new(config).unwrap();
    let mut sim = Sim::on_ground();
    let climb = SetPoints {
        height_m: 1.0,
        ..SetPoints::default()
    };
    run(&mut fc, &mut sim, &climb, 6.0);
    let circle = Circle::new([0.0, 0.0, 1.0], 0.5, 6.0, 0.0, 0.0).unwrap();
    let start = circle.sample(0.0).unwrap().position_m;
    let go = SetPoints {
        position_m: Some([start[0], start[1]]),
        ..climb
    };
    let mut mirror = GlobalController::new(config.global).unwrap();
    let mut expected = TiltReference::default();
    let mut fixes = 0;
    for k in 0..(3.0 / DT) as usize {
        let before = fc.output();
        let reference = circle.sample(k as f32 * DT as f32).unwrap();
        fc.track(&reference).unwrap();
        let fix = sim.fix();
        let out = fc.step(&sim.sense(), &go, fix.as_ref()).unwrap();
        sim.advance(&out);
        assert_eq!(out.mode, FlightMode::Flying);
        if fix.is_some() && before.mode == FlightMode::Flying {
            let dt_fix = (before.estimate.fix_age_s + DT as f32).min(1.0);
            expected = mirror
                .track(
                    &reference,
                    &out.estimate.position,
                    out.estimate.yaw_rad,
                    dt_fix,
                )
                .unwrap();
            fixes += 1;
        }
        assert_eq!(
            (out.reference.roll_rad, out.reference.pitch_rad),
            (expected.roll_rad, expected.pitch_rad),
            "sample {k}, {fixes} fixes"
        );
    }
    assert!(fixes > 70, "{fixes} fixes in 3 s at 25 Hz");

    // Consumed: the next fix without a reference holds `go.position_m` (GlobalController::update).
    while sim.fix().is_none() {
        let out = fc.step(&sim.sense(), &go, None).unwrap();
        sim.advance(&out);
    }
    let before = fc.output();
    let fix = sim.fix();
    let out = fc.step(&sim.sense(), &go, fix.as_ref()).unwrap();
    let dt_fix = (before.estimate.fix_age_s + DT as f32).min(1.0);
    let [x, y] = go.position_m.unwrap();
    let held = mirror
        .update(x, y, &out.estimate.position, out.estimate.yaw_rad, dt_fix)
        .unwrap();
    assert_eq!(
        (out.reference.roll_rad, out.reference.pitch_rad),
        (held.roll_rad, held.pitch_rad)
    );

    // Refused whole: nothing is stored, the controller is as it was.
    let kept = fc;
    let bad = TrajectorySample {
        acceleration_m_s2: [0.0, f32::INFINITY, 0.0],
        ..TrajectorySample::default()
    };
    assert_eq!(fc.track(&bad), Err(FlightError::NonFiniteSetPoint));
    assert_eq!(fc, kept);
}

/// The point of the feed-forward: the 0.5 m circle at about 0.5 m/s, flown as a moving
/// position set point (the thesis' way: the cascade sees only where the reference is) lags
/// it; given with its velocity and acceleration through `track`, the RMS tracking error over
/// the second lap is at most half as large.
#[test]
fn feed_forward_halves_the_circles_tracking_error() {
    let circle = Circle::new([0.0, 0.0, 1.0], 0.5, 6.0, 0.0, 0.0).unwrap();
    let rms = |feed_forward: bool| {
        let mut fc = FlightController::new(FlightConfig::ardrone()).unwrap();
        let mut sim = Sim::on_ground();
        let start = circle.sample(0.0).unwrap().position_m;
        sim.state.position_m.x = f64::from(start[0]);
        sim.state.position_m.y = f64::from(start[1]);
        let hold = SetPoints {
            height_m: 1.0,
            position_m: Some([start[0], start[1]]),
            ..SetPoints::default()
        };
        run(&mut fc, &mut sim, &hold, 6.0);
        let (mut sq, mut n) = (0.0f64, 0usize);
        for k in 0..(12.0 / DT) as usize {
            let t = k as f32 * DT as f32;
            let r = circle.sample(t).unwrap();
            if feed_forward {
                fc.track(&r).unwrap();
            }
            let sp = SetPoints {
                position_m: Some([r.position_m[0], r.position_m[1]]),
                ..hold
            };
            let fix = sim.fix();
            let out = fc.step(&sim.sense(), &sp, fix.as_ref()).unwrap();
            sim.advance(&out);
            if t >= 6.0 {
                let p = sim.state.position_m;
                sq += (p.x - f64::from(r.position_m[0])).powi(2)
                    + (p.y - f64::from(r.position_m[1])).powi(2);
                n += 1;
            }
        }
        (sq / n as f64).sqrt()
    };
    let (cascade, with_ff) = (rms(false), rms(true));
    println!("circle RMS tracking error: cascade {cascade:.4} m, with feed-forward {with_ff:.4} m");
    assert!(with_ff <= 0.5 * cascade, "{with_ff} vs {cascade}");
}
