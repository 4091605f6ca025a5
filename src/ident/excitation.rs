//! The documented excitation for the identification: attitude PRBS and height steps.

use crate::sim::{LocalFilter, LocalStep, MetricsWindow, Reference, Scenario, SimConfig};

/// Roll and pitch set points of the excitation: +-6 degrees, rad.
pub const EXCITATION_TILT_RAD: f64 = 6.0 * core::f64::consts::PI / 180.0;
/// Height set points of the excitation: 1.0 m +- this, m.
pub const EXCITATION_HEIGHT_STEP_M: f64 = 0.3;

/// The excursion limit of the excitation flight, m (see [`excitation_scenario`]).
pub const EXCITATION_MAX_EXCURSION_M: f64 = 500.0;

/// A flight that excites every identified parameter, flown on the local loop (no camera):
///
/// - roll and pitch set points, each an independent pseudo-random binary sequence switching
///   between `+-EXCITATION_TILT_RAD` (6 degrees) after holds drawn uniformly from 0.5 to 2.5 s
///   (around the drag time constant `m / (mu S)`, about 2 s, so the velocity both builds and
///   reverses); the sign alternates at each switch and each + and - pair shares its hold, so
///   the tilt averages to zero over each pair and the drone stays within some metres of its
///   start instead of drifting away;
/// - the height set point stepping between 0.7 and 1.3 m every 4 s (the thrust, for `k_T`);
/// - yaw held at 0 (the kinematic windows of the identification assume little yaw rate);
/// - the horizontal excursion limit raised to [`EXCITATION_MAX_EXCURSION_M`] (no position
///   loop: the drone wanders).
///
/// The motor commands the controller sends in response carry the fast content that shows
/// the motor lag. Recorded at the controller rate (one sample per control step, as a driver
/// log). `seed` draws the sequence (and is the run's sensor seed).
///
/// # Example
/// ```
/// use quad_sim::ident::excitation_scenario;
/// use quad_sim::sim::{Reference, SimConfig};
/// let s = excitation_scenario(SimConfig::realistic(1), 60.0, 1);
/// s.validate().unwrap();
/// let Reference::Local { steps } = &s.reference else { panic!("a local reference") };
/// assert!(steps.iter().all(|p| p.roll_rad.abs() <= 0.105 && p.pitch_rad.abs() <= 0.105));
/// assert!(steps.len() > 40);
/// ```
pub fn excitation_scenario(mut config: SimConfig, duration_s: f64, seed: u64) -> Scenario {
    let mut state = seed ^ 0x9e37_79b9_7f4a_7c15;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let sign = |u: f64| if u < 0.5 { -1.0 } else { 1.0 };
    // Switching times of each channel, then the merged step list.
    let mut events: Vec<(f64, usize, f64)> = Vec::new();
    for channel in 0..2 {
        let mut t = 1.0 + 0.5 * channel as f64;
        let mut level = sign(uniform());
        let mut hold = 0.0;
        for k in 0.. {
            if t >= duration_s {
                break;
            }
            events.push((t, channel, level * EXCITATION_TILT_RAD));
            level = -level;
            // One hold for each +- pair: the tilt averages to zero over the pair.
            if k % 2 == 0 {
                hold = 0.5 + 2.0 * uniform();
            }
            t += hold;
        }
    }
    let mut t = 4.0;
    let mut up = true;
    while t < duration_s {
        let dh = if up { 1.0 } else { -1.0 } * EXCITATION_HEIGHT_STEP_M;
        events.push((t, 2, 1.0 + dh));
        up = !up;
        t += 4.0;
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut current = LocalStep {
        at_s: 0.0,
        height_m: 1.0,
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: 0.0,
    };
    let mut steps = vec![current];
    for (at_s, channel, value) in events {
        current.at_s = at_s;
        match channel {
            0 => current.roll_rad = value,
            1 => current.pitch_rad = value,
            _ => current.height_m = value,
        }
        // Two channels switching at the same instant make one step.
        if steps.last().is_some_and(|s| s.at_s == at_s) {
            steps.pop();
        }
        steps.push(current);
    }
    config.record_rate_hz = config.controller_rate_hz;
    // The local loop holds no position, and a small tilt offset of the fed-back attitude
    // estimate makes the drone drift at a few tenths of a metre per second: in a minute it can
    // pass the default 50 m excursion limit of an indoor experiment. This flight is in open
    // air.
    config.limits.max_excursion_m = config
        .limits
        .max_excursion_m
        .max(EXCITATION_MAX_EXCURSION_M);
    config.seed = seed;
    Scenario {
        name: "identification_excitation".into(),
        duration_s,
        initial_position_m: [0.0, 0.0, 1.0],
        initial_yaw_rad: 0.0,
        reference: Reference::Local { steps },
        local_filter: LocalFilter::Complementary,
        global_filter: crate::sim::GlobalFilter::LowPass,
        metrics: MetricsWindow { from_s: 0.0 },
        config,
    }
}
