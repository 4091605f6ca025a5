//! Issue 20's acceptance on the simulator: faults injected in the realistic loop
//! (`SimConfig::faults`, quad_sim::sim::FaultKind) against the same flight without them (the same
//! seed, so the same sensor noise), each with its claim.

use quad_sim::sim::{
    Fault, FaultKind, GlobalFilter, Models, Run, Scenario, SimConfig, circle_metrics, simulate,
    simulate_with,
};

const SEED: u64 = 3;

fn hover(faults: Vec<Fault>) -> Run {
    hover_with(faults, &Models::experiments())
}

fn hover_with(faults: Vec<Fault>, models: &Models) -> Run {
    let mut c = SimConfig::realistic(SEED);
    c.faults = faults;
    let run = simulate_with(&Scenario::hover(c, 10.0), models).unwrap();
    assert!(run.completed(), "{:?}", run.outcome);
    run
}

fn fault(from_s: f64, duration_s: f64, kind: FaultKind) -> Fault {
    Fault {
        from_s,
        duration_s,
        kind,
    }
}

/// The largest `|f(faulty) - f(clean)|` from `from_s` to `to_s`, sample by sample.
fn worst_difference(
    faulty: &Run,
    clean: &Run,
    from_s: f64,
    to_s: f64,
    f: impl Fn(&quad_sim::sim::Sample) -> f64,
) -> f64 {
    faulty
        .samples
        .iter()
        .zip(&clean.samples)
        .filter(|(s, _)| s.t_s >= from_s && s.t_s <= to_s)
        .map(|(a, b)| {
            assert_eq!(a.t_s, b.t_s);
            (f(a) - f(b)).abs()
        })
        .fold(0.0, f64::max)
}

/// One sonar spike at the 6 m ceiling in hover (the one reading in a 40 ms window) changes the
/// height estimate by less than 5 cm (the gate stands the prediction in for it), and the vertical
/// speed keeps updating after it. Without the gate the estimate jumps by 5 m and the vertical
/// speed by tens of m/s.
#[test]
fn one_sonar_spike_at_6_m_moves_the_height_estimate_less_than_5_cm() {
    let clean = hover(vec![]);
    let spiked = hover(vec![fault(
        5.0,
        0.04,
        FaultKind::SonarSpike { height_m: 6.0 },
    )]);
    let est = worst_difference(&spiked, &clean, 4.9, 7.0, |s| s.est_position_m[2]);
    let truth = worst_difference(&spiked, &clean, 4.9, 7.0, |s| s.position_m[2]);
    eprintln!(
        "sonar spike: height estimate {est:.4} m, true height {truth:.4} m off the clean run"
    );
    assert!(est < 0.05, "{est}");
    let mut speeds: Vec<f64> = spiked
        .samples
        .iter()
        .filter(|s| s.t_s > 5.04 && s.t_s < 5.6)
        .map(|s| s.est_velocity_m_s[2])
        .collect();
    speeds.dedup();
    assert!(speeds.len() >= 10, "the vertical speed updates: {speeds:?}");
    // The spike reaches the controller: with the gate wide open the estimate jumps to it.
    let mut open = Models::experiments();
    open.flight.height_gate_m = quad_sim::control::MAX_HEIGHT_M;
    let spike = vec![fault(5.0, 0.04, FaultKind::SonarSpike { height_m: 6.0 })];
    let ungated = worst_difference(&hover_with(spike, &open), &clean, 4.9, 5.2, |s| {
        s.est_position_m[2]
    });
    assert!(ungated > 4.0, "{ungated}");
}

/// A 1 s sonar dropout in hover costs less than 5 cm of height: the height goes stale after
/// 0.5 s and the hover thrust is held.
#[test]
fn a_1_s_sonar_dropout_in_hover_costs_less_than_5_cm() {
    let clean = hover(vec![]);
    let dropped = hover(vec![fault(5.0, 1.0, FaultKind::SonarDropout)]);
    let cost = worst_difference(&dropped, &clean, 5.0, 9.0, |s| s.position_m[2]);
    eprintln!("1 s sonar dropout: {cost:.4} m of height");
    assert!(cost < 0.05, "{cost}");
    // The dropout reached the controller: no new height, the estimate frozen through it.
    let (_, held) = dropped.series(5.05, |s| s.est_position_m[2]);
    let held: Vec<f64> = held.into_iter().take(90).collect();
    assert!(held.iter().all(|h| *h == held[0]), "{held:?}");
}

/// Camera outliers 0.3 m off at 1 % of the fixes leave the circle within the thesis' 10 %
/// (the gate refuses them), for three seeds.
#[test]
fn camera_outliers_of_0_3_m_at_1_percent_keep_the_circle_within_10_percent() {
    for seed in [1, 2, 3] {
        let mut c = SimConfig::realistic(seed);
        c.faults = vec![fault(
            -100.0,
            1e5,
            FaultKind::CameraOutliers {
                offset_m: 0.3,
                probability: 0.01,
            },
        )];
        let run = simulate(&Scenario::circle(c, GlobalFilter::LowPass, 0.0, 1.0)).unwrap();
        assert!(run.completed(), "{:?}", run.outcome);
        let (radial, _) = circle_metrics(&run).unwrap();
        eprintln!("seed {seed}: circle radial error {radial:.2} % with 1 % outliers of 0.3 m");
        assert!(radial <= 10.0, "seed {seed}: {radial} %");
    }
}

/// Total loss of one motor in hover at 1 m: the controller detects it (20 degrees of attitude
/// error with the mixer limited, for 0.05 s) and stops the motors below `motor_fault_cutoff_m`
/// (1 m) within 0.5 s, and there is no tilt beyond 90 degrees above 1 m. What the dynamics
/// allow: the identified drone tilts about 80 degrees within 0.2 s of the loss, so the motors
/// stop at a tilt near 50 degrees and the body keeps its roll rate as it falls (the run ends on
/// the simulator's 80 degree divergence limit, below 1 m); a detector waiting 0.25 s stopped
/// nothing before that limit.
#[test]
fn a_lost_motor_in_hover_stops_the_motors_without_a_flip_above_1_m() {
    let mut c = SimConfig::realistic(SEED);
    c.faults = vec![fault(
        5.0,
        1e5,
        FaultKind::MotorWeak {
            motor: 0,
            thrust_fraction: 0.0,
        },
    )];
    let run = simulate(&Scenario::hover(c, 10.0)).unwrap();
    let after: Vec<_> = run.samples.iter().filter(|s| s.t_s >= 5.0).collect();
    let off = after
        .iter()
        .find(|s| s.rotor_rad_s.iter().all(|w| *w == 0.0))
        .map(|s| s.t_s);
    let flip_high = after.iter().any(|s| {
        (s.euler_rad[0].abs() > core::f64::consts::FRAC_PI_2
            || s.euler_rad[1].abs() > core::f64::consts::FRAC_PI_2)
            && s.position_m[2] > 1.0
    });
    let worst_tilt = after
        .iter()
        .take_while(|s| Some(s.t_s) <= off)
        .map(|s| s.euler_rad[0].abs().max(s.euler_rad[1].abs()).to_degrees())
        .fold(0.0, f64::max);
    eprintln!("lost motor: motors off at {off:?} s, tilt up to {worst_tilt:.1} deg before");
    let off = off.expect("the motors stop");
    assert!(off < 5.5, "{off}");
    assert!(!flip_high);
}
