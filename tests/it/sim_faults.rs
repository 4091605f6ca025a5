//! Issue 20's acceptance on the simulator: single faults injected in the realistic loop
//! (`SimConfig::faults`) against the same flight without them (the same seed, so the same
//! sensor noise), each with its claim (quad_sim::sim's fault experiments, rows `fault_*` of the
//! thesis summary).

use quad_sim::sim::{camera_outliers_circle_pct, lost_motor, sonar_dropout, sonar_spike};

const SEED: u64 = 3;

/// One sonar spike at the 6 m ceiling in hover (the one reading in a 40 ms window) changes the
/// height estimate by less than 5 cm (the gate stands the prediction in for it), and the
/// vertical speed keeps updating after it. With the gate wide open the estimate jumps by more
/// than 4 m: the spike reached the controller.
#[test]
fn one_sonar_spike_at_6_m_moves_the_height_estimate_less_than_5_cm() {
    let s = sonar_spike(SEED).unwrap();
    eprintln!("sonar spike: {s:?}");
    assert!(s.estimate_change_m < 0.05, "{s:?}");
    assert!(s.speed_updates >= 10, "{s:?}");
    assert!(s.ungated_change_m > 4.0, "{s:?}");
}

/// A 1 s sonar dropout in hover costs less than 5 cm of height: the height goes stale after
/// 0.5 s and the hover thrust is held (without the hold, the height loop flies on the frozen
/// estimate: 5.6 cm). The height estimate stands still through it: the dropout reached the
/// controller.
#[test]
fn a_1_s_sonar_dropout_in_hover_costs_less_than_5_cm() {
    let (cost, frozen) = sonar_dropout(SEED, 1.0).unwrap();
    eprintln!("1 s sonar dropout: {cost:.4} m of height");
    assert!(cost < 0.05, "{cost}");
    assert!(frozen);
}

/// Camera outliers 0.3 m off at 1 % of the fixes leave the circle within the thesis' 10 %
/// (the gate refuses them), for three seeds.
#[test]
fn camera_outliers_of_0_3_m_at_1_percent_keep_the_circle_within_10_percent() {
    for seed in [1, 2, 3] {
        let radial = camera_outliers_circle_pct(seed, 0.3, 0.01).unwrap();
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
    let lost = lost_motor(SEED).unwrap();
    eprintln!("lost motor: {lost:?}");
    let off = lost.motors_off_after_s.expect("the motors stop");
    assert!(off < 0.5, "{off}");
    assert!(!lost.flip_above_1_m);
}

/// Random faults of the catalogue (sensors and navboard) in 40 realistic hover and 40 circle
/// flights: none diverges, and in the median flight the position error is back within twice
/// its fault-free value 3 s after the fault. Not every flight is: a burst of lost navboard
/// samples (or of samples reporting a wrong `dt`) corrupts the gyro's integral, and the
/// high-pass attitude estimate carries that offset for about its 2 s time constant (hover seed
/// 5006: 20 samples lost, 2.1 times the fault-free error after 3 s). The summary's
/// `fault_monte_carlo_*` rows run 1000 seeds and claim the worst flight too (which fails in
/// hover).
#[test]
fn random_faults_do_not_diverge_and_the_position_error_recovers_within_3_s() {
    let seeds: Vec<u64> = (0..40).map(|k| 5000 + k).collect();
    let (hover, circle) = quad_sim::sim::fault_monte_carlo(&seeds);
    for (name, mc) in [("hover", &hover), ("circle", &circle)] {
        eprintln!("{name}: {:?} diverged {:?}", mc.stats, mc.diverged);
        assert!(mc.diverged.is_empty(), "{name}: {:?}", mc.diverged);
        let median = mc.stats["recovery_ratio"].median;
        assert!(median <= 2.0, "{name}: median recovery ratio {median}");
    }
}
