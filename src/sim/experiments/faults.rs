//! Issue 20's fault experiments: single faults injected in the realistic loop
//! ([`crate::sim::SimConfig::faults`]) against the same flight without them (the same seed, so
//! the same sensor noise), with the claims as summary rows (experiment ids `fault_*`).

use super::monte_carlo::monte_carlo_rows;
use super::{ExperimentOutput, circle_metrics};
use crate::control::MAX_HEIGHT_M;
use crate::sim::engine::{Models, SimError, simulate_with};
use crate::sim::faults::{Fault, FaultKind};
use crate::sim::monte_carlo::{MonteCarlo, monte_carlo};
use crate::sim::record::{Run, Sample};
use crate::sim::scenario::{GlobalFilter, Scenario};
use crate::sim::summary::{Claim, SummaryRow};
use crate::sim::{Divergence, SimConfig};

/// When the faults start in the 10 s hover, s of scenario time (the hover has settled).
const FAULT_AT_S: f64 = 5.0;

/// What one sonar spike at 6 m did ([`sonar_spike`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpikeEffect {
    /// Largest change of the height estimate against the clean flight, m.
    pub estimate_change_m: f64,
    /// Distinct vertical speed estimates in the 0.55 s after the spike (it keeps updating).
    pub speed_updates: usize,
    /// The same change with the gate wide open (`height_gate_m = MAX_HEIGHT_M`), m: shows the
    /// spike reached the controller.
    pub ungated_change_m: f64,
}

/// What the loss of one motor did in hover at 1 m ([`lost_motor`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LostMotorEffect {
    /// Time from the loss to all motors commanded off, s (`None`: never, within the run).
    pub motors_off_after_s: Option<f64>,
    /// Largest tilt (roll or pitch) up to the motors going off, degrees.
    pub tilt_at_off_deg: f64,
    /// A tilt beyond 90 degrees at a height above 1 m.
    pub flip_above_1_m: bool,
}

fn fault(from_s: f64, duration_s: f64, kind: FaultKind) -> Fault {
    Fault {
        from_s,
        duration_s,
        kind,
    }
}

/// The 10 s realistic hover at 1 m with `faults` (diverged runs are returned too).
fn hover(seed: u64, faults: Vec<Fault>, models: &Models) -> Result<Run, SimError> {
    let mut c = SimConfig::realistic(seed);
    c.faults = faults;
    simulate_with(&Scenario::hover(c, 10.0), models)
}

fn completed(run: Run) -> Result<Run, SimError> {
    match &run.outcome {
        crate::sim::Outcome::Completed => Ok(run),
        crate::sim::Outcome::Diverged(d) => Err(SimError::Diverged {
            scenario: run.scenario.name.clone(),
            report: d.clone(),
        }),
    }
}

/// The largest `|f(faulty) - f(clean)|` from `from_s` to `to_s`, sample by sample.
fn worst_difference(
    faulty: &Run,
    clean: &Run,
    from_s: f64,
    to_s: f64,
    f: impl Fn(&Sample) -> f64,
) -> f64 {
    faulty
        .samples
        .iter()
        .zip(&clean.samples)
        .filter(|(s, _)| s.t_s >= from_s && s.t_s <= to_s)
        .map(|(a, b)| (f(a) - f(b)).abs())
        .fold(0.0, f64::max)
}

/// One sonar reading at the 6 m ceiling (a 40 ms window holds one) in the hover.
///
/// # Errors
/// A run that could not be set up or diverged.
pub fn sonar_spike(seed: u64) -> Result<SpikeEffect, SimError> {
    let models = Models::experiments();
    let spike = || {
        vec![fault(
            FAULT_AT_S,
            0.04,
            FaultKind::SonarSpike { height_m: 6.0 },
        )]
    };
    let clean = completed(hover(seed, vec![], &models)?)?;
    let spiked = completed(hover(seed, spike(), &models)?)?;
    let (from, to) = (FAULT_AT_S - 0.1, FAULT_AT_S + 2.0);
    let estimate_change_m = worst_difference(&spiked, &clean, from, to, |s| s.est_position_m[2]);
    let mut speeds: Vec<f64> = spiked
        .samples
        .iter()
        .filter(|s| s.t_s > FAULT_AT_S + 0.04 && s.t_s < FAULT_AT_S + 0.6)
        .map(|s| s.est_velocity_m_s[2])
        .collect();
    speeds.dedup();
    let mut open = models.clone();
    open.flight.height_gate_m = MAX_HEIGHT_M;
    let ungated = hover(seed, spike(), &open)?;
    Ok(SpikeEffect {
        estimate_change_m,
        speed_updates: speeds.len(),
        ungated_change_m: worst_difference(&ungated, &clean, from, FAULT_AT_S + 0.2, |s| {
            s.est_position_m[2]
        }),
    })
}

/// A sonar dropout of `duration_s` in the hover: the largest change of the true height against
/// the clean flight (m), and whether the height estimate stood still through the dropout (the
/// dropout reached the controller).
///
/// # Errors
/// A run that could not be set up or diverged.
pub fn sonar_dropout(seed: u64, duration_s: f64) -> Result<(f64, bool), SimError> {
    let models = Models::experiments();
    let clean = completed(hover(seed, vec![], &models)?)?;
    let dropped = completed(hover(
        seed,
        vec![fault(FAULT_AT_S, duration_s, FaultKind::SonarDropout)],
        &models,
    )?)?;
    let cost = worst_difference(&dropped, &clean, FAULT_AT_S, FAULT_AT_S + 4.0, |s| {
        s.position_m[2]
    });
    let (_, held) = dropped.series(FAULT_AT_S + 0.05, |s| s.est_position_m[2]);
    let inside = ((duration_s - 0.1) * 100.0).max(1.0) as usize;
    let frozen = held.iter().take(inside).all(|h| Some(h) == held.first());
    Ok((cost, frozen))
}

/// The realistic 0.6 m circle (one lap) with camera outliers of `offset_m` at `probability` of
/// the fixes: its RMS radial error, % of the radius.
///
/// # Errors
/// A run that could not be set up or diverged.
pub fn camera_outliers_circle_pct(
    seed: u64,
    offset_m: f64,
    probability: f64,
) -> Result<f64, SimError> {
    let mut c = SimConfig::realistic(seed);
    c.faults = vec![fault(
        -1e3,
        1e5,
        FaultKind::CameraOutliers {
            offset_m,
            probability,
        },
    )];
    let run = completed(simulate_with(
        &Scenario::circle(c, GlobalFilter::LowPass, 0.0, 1.0),
        &Models::experiments(),
    )?)?;
    Ok(circle_metrics(&run).map_or(f64::NAN, |(radial, _)| radial))
}

/// The hover with `motor` at `thrust_fraction` of its thrust from 5 s on.
fn motor_fault_hover(
    seed: u64,
    motor: usize,
    thrust_fraction: f64,
    models: &Models,
) -> Result<Run, SimError> {
    let kind = FaultKind::MotorWeak {
        motor,
        thrust_fraction,
    };
    hover(seed, vec![fault(FAULT_AT_S, 1e5, kind)], models)
}

/// The experiments' models with the attitude integrators that carry a rotor's torque deficit
/// (`LocalConfig::design_with_attitude_integrators`, integrator pole at 0.3 of the attitude
/// loops' natural frequency) in the FlightController.
///
/// # Errors
/// The design refused the vehicle.
fn attitude_integrator_models() -> Result<Models, SimError> {
    let mut models = Models::experiments();
    models.flight.local = quad_control::LocalConfig::design_with_attitude_integrators(
        &quad_dynamics::ArDrone::thesis(),
        &quad_control::LocalDesign::default(),
        0.3,
    )
    .map_err(|e| SimError::Setup {
        part: "quad-control",
        message: e.to_string(),
    })?;
    Ok(models)
}

/// One motor at `thrust_fraction` of its thrust from 5 s in the hover at 1 m: the largest
/// distance from the hover point (m) over the 5 s after, and the run's divergence if any,
/// with the experiments' models.
///
/// # Errors
/// A run that could not be set up.
pub fn weak_motor(seed: u64, thrust_fraction: f64) -> Result<(f64, Option<Divergence>), SimError> {
    weak_motor_with(seed, thrust_fraction, &Models::experiments())
}

/// [`weak_motor`] with `models` (such as [`attitude_integrator_models`]).
///
/// # Errors
/// A run that could not be set up.
fn weak_motor_with(
    seed: u64,
    thrust_fraction: f64,
    models: &Models,
) -> Result<(f64, Option<Divergence>), SimError> {
    let run = motor_fault_hover(seed, 1, thrust_fraction, models)?;
    let start = run.samples.iter().find(|s| s.t_s >= FAULT_AT_S);
    let worst = start.map_or(f64::NAN, |s0| {
        run.samples
            .iter()
            .filter(|s| s.t_s >= FAULT_AT_S)
            .map(|s| {
                let d: f64 = (0..3)
                    .map(|i| (s.position_m[i] - s0.position_m[i]).powi(2))
                    .sum();
                d.sqrt()
            })
            .fold(0.0, f64::max)
    });
    let diverged = match run.outcome {
        crate::sim::Outcome::Diverged(d) => Some(d),
        crate::sim::Outcome::Completed => None,
    };
    Ok((worst, diverged))
}

/// Total loss of motor 0 at 5 s in the hover at 1 m.
///
/// # Errors
/// A run that could not be set up.
pub fn lost_motor(seed: u64) -> Result<LostMotorEffect, SimError> {
    let run = motor_fault_hover(seed, 0, 0.0, &Models::experiments())?;
    let after: Vec<&Sample> = run.samples.iter().filter(|s| s.t_s >= FAULT_AT_S).collect();
    let off = after
        .iter()
        .find(|s| s.rotor_rad_s.iter().all(|w| *w == 0.0))
        .map(|s| s.t_s);
    let tilt = |s: &Sample| s.euler_rad[0].abs().max(s.euler_rad[1].abs());
    Ok(LostMotorEffect {
        motors_off_after_s: off.map(|t| t - FAULT_AT_S),
        tilt_at_off_deg: after
            .iter()
            .take_while(|s| off.is_none_or(|t| s.t_s <= t))
            .map(|s| tilt(s).to_degrees())
            .fold(0.0, f64::max),
        flip_above_1_m: after
            .iter()
            .any(|s| tilt(s) > core::f64::consts::FRAC_PI_2 && s.position_m[2] > 1.0),
    })
}

/// The fault experiments' summary rows (seed `seed`): the claims where the model
/// reaches them. The 30 % weak motor twice: with the default gains without a claim (not
/// handled: quad-control's README, "Faults"), and with `attitude_integrator_models` with the
/// issue's claim (within 0.3 m).
///
/// # Errors
/// A run that could not be set up or diverged where the claim needs it to complete.
pub fn fault_flights(seed: u64) -> Result<ExperimentOutput, SimError> {
    let mut out = ExperimentOutput::default();
    let spike = sonar_spike(seed)?;
    let (dropout_cost, _) = sonar_dropout(seed, 1.0)?;
    let radial = camera_outliers_circle_pct(seed, 0.3, 0.01)?;
    let (weak_worst, weak_diverged) = weak_motor(seed, 0.7)?;
    if let Some(d) = weak_diverged {
        out.notes.push(format!("fault_motor_weak_30pct: {d}"));
    }
    let integrating = attitude_integrator_models()?;
    let (held_worst, held_diverged) = weak_motor_with(seed, 0.7, &integrating)?;
    if let Some(d) = held_diverged {
        out.notes.push(format!(
            "fault_motor_weak_30pct (attitude integrators): {d}"
        ));
    }
    let lost = lost_motor(seed)?;
    let flip = f64::from(u8::from(lost.flip_above_1_m));
    let rows: [(&str, &str, f64, &str, Option<Claim>); 10] = [
        (
            "fault_sonar_spike_6m",
            "height_estimate_change",
            spike.estimate_change_m,
            "m",
            Some(Claim::at_most(0.05)),
        ),
        (
            "fault_sonar_spike_6m",
            "vertical_speed_updates_0.55s",
            spike.speed_updates as f64,
            "values",
            Some(Claim::at_least(10.0)),
        ),
        (
            "fault_sonar_spike_6m",
            "height_estimate_change_without_gate",
            spike.ungated_change_m,
            "m",
            None,
        ),
        (
            "fault_sonar_dropout_1s",
            "height_cost",
            dropout_cost,
            "m",
            Some(Claim::at_most(0.05)),
        ),
        (
            "fault_camera_outliers_0.3m_1pct",
            "circle_rms_radial_error",
            radial,
            "%",
            Some(Claim::at_most(10.0)),
        ),
        (
            "fault_motor_weak_30pct",
            "largest_position_error_5s",
            weak_worst,
            "m",
            None,
        ),
        (
            "fault_motor_weak_30pct",
            "largest_position_error_5s_attitude_integrators",
            held_worst,
            "m",
            Some(Claim::at_most(0.3)),
        ),
        (
            "fault_motor_lost",
            "motors_off_after",
            lost.motors_off_after_s.unwrap_or(f64::NAN),
            "s",
            Some(Claim::at_most(0.5)),
        ),
        (
            "fault_motor_lost",
            "tilt_at_motors_off",
            lost.tilt_at_off_deg,
            "deg",
            None,
        ),
        (
            "fault_motor_lost",
            "flip_above_1m",
            flip,
            "flips",
            Some(Claim::at_most(0.0)),
        ),
    ];
    for (id, metric, value, unit, claim) in rows {
        let row = SummaryRow::new(id, "realistic, fault injected", metric, value, unit);
        out.rows.push(match claim {
            Some(c) => row.with_claim(c),
            None => row,
        });
    }
    Ok(out)
}

/// The random fault of Monte Carlo seed `seed`: a kind of the catalogue drawn uniformly (the
/// sensor and navboard faults: the motor faults are the single experiments above), at a
/// random time in `[from_s, to_s)`, with the magnitudes.
pub fn random_fault(seed: u64, from_s: f64, to_s: f64) -> Fault {
    // Its own stream of the seed: independent of the sensors' noise.
    let mut u = crate::sim::faults::Uniform(seed ^ 0x5eed_fa17);
    let mut next = move || u.next();
    let at = from_s + (to_s - from_s) * next();
    let sign = if next() < 0.5 { -1.0 } else { 1.0 };
    let (duration_s, kind) = match (next() * 12.0) as u32 {
        0 => (1.0, FaultKind::SonarDropout),
        1 => (0.04, FaultKind::SonarSpike { height_m: 6.0 }),
        2 => (0.04, FaultKind::SonarSpike { height_m: 0.26 }),
        3 => (1.0, FaultKind::SonarStuck),
        4 => (
            0.005,
            FaultKind::GyroSpike {
                rate_rad_s: [5.0 * sign, 0.0, 0.0],
            },
        ),
        5 => (2.0, FaultKind::GyroSaturation),
        6 => (2.0, FaultKind::AccelClip),
        7 => (2.0, FaultKind::AccelVibration { std_g: 0.2 }),
        8 => (
            3.0,
            FaultKind::CameraOutliers {
                offset_m: 0.3,
                probability: 0.05,
            },
        ),
        9 => (1.0, FaultKind::CameraOutage),
        10 => (3.0, FaultKind::CameraJitter { max_s: 0.1 }),
        // Lost samples in a burst shorter than the failsafe's 40, or dt of 0 or 50 ms.
        _ => {
            if next() < 0.5 {
                (0.1, FaultKind::NavboardLost)
            } else {
                let dt_s = if next() < 0.5 { 0.0 } else { 0.05 };
                (0.05, FaultKind::NavboardDt { dt_s })
            }
        }
    };
    fault(at, duration_s, kind)
}

/// The RMS of the horizontal position error (true against reference) from `from_s` on, m.
fn rms_position_error(run: &Run, from_s: f64) -> f64 {
    let e: Vec<f64> = run
        .samples
        .iter()
        .filter(|s| s.t_s >= from_s)
        .map(|s| {
            (s.position_m[0] - s.ref_position_m[0]).hypot(s.position_m[1] - s.ref_position_m[1])
        })
        .collect();
    crate::sim::rms(&e).unwrap_or(f64::NAN)
}

/// One Monte Carlo flight with a random fault (`circle`: one lap of the 0.6 m circle, the fault
/// in 6..12 s; else a 15 s hover, the fault in 3..6 s): the RMS position error from 3 s after
/// the fault's end to the end of the flight (at least 3 s), over the fault-free value: the same
/// flight's without the fault over its metrics window (`recovery_ratio`; the claim: at most
/// 2).
fn fault_flight(seed: u64, circle: bool) -> Result<Vec<(&'static str, f64, bool)>, Divergence> {
    let make = |faults: Vec<Fault>| {
        let mut c = SimConfig::realistic(seed);
        c.record_rate_hz = 50.0;
        c.faults = faults;
        if circle {
            Scenario::circle(c, GlobalFilter::LowPass, 0.0, 1.0)
        } else {
            Scenario::hover(c, 15.0)
        }
    };
    let (from, to) = if circle { (6.0, 12.0) } else { (3.0, 6.0) };
    let f = random_fault(seed, from, to);
    let recovered_from = f.from_s + f.duration_s + 3.0;
    let models = Models::experiments();
    let run = |faults| -> Result<Run, Divergence> {
        let run = simulate_with(&make(faults), &models).map_err(|e| match e {
            SimError::Diverged { report, .. } => report,
            other => Divergence {
                time_s: 0.0,
                state: "setup",
                value: f64::NAN,
                limit: f64::NAN,
                reason: crate::sim::DivergenceReason::StepRefused,
                detail: other.to_string(),
            },
        })?;
        match run.outcome {
            crate::sim::Outcome::Completed => Ok(run),
            crate::sim::Outcome::Diverged(d) => Err(d),
        }
    };
    let clean = run(vec![])?;
    let faulty = run(vec![f])?;
    let fault_free = rms_position_error(&clean, clean.scenario.metrics.from_s);
    let ratio = rms_position_error(&faulty, recovered_from) / fault_free;
    Ok(vec![("recovery_ratio", ratio, true)])
}

/// The Monte Carlo of random faults over `seeds` (hover and circle), on all cores.
pub fn fault_monte_carlo(seeds: &[u64]) -> (MonteCarlo, MonteCarlo) {
    (
        monte_carlo(seeds, 0, |s| fault_flight(s, false)),
        monte_carlo(seeds, 0, |s| fault_flight(s, true)),
    )
}

/// The summary rows of [`fault_monte_carlo`]: runs, divergences (claim 0), the recovery ratio's
/// median, 99th percentile and worst (claim: the worst at most 2); each divergence, with its
/// fault's kind, goes to `progress`.
pub fn fault_monte_carlo_rows(seeds: &[u64], mut progress: impl FnMut(&str)) -> Vec<SummaryRow> {
    let (hover, circle) = fault_monte_carlo(seeds);
    for (seed, d) in hover.diverged.iter().chain(&circle.diverged) {
        let f = random_fault(*seed, 0.0, 1.0);
        progress(&format!("  seed {seed} ({:?}): {d}", f.kind));
    }
    let mut rows = Vec::new();
    for (name, mc) in [
        ("fault_monte_carlo_hover", &hover),
        ("fault_monte_carlo_circle", &circle),
    ] {
        for row in monte_carlo_rows(name, mc) {
            rows.push(if row.metric == "recovery_ratio_worst" {
                row.with_claim(Claim::at_most(2.0))
            } else {
                row
            });
        }
    }
    rows
}
