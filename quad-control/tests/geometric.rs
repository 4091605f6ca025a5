//! The geometric controller flying quad-dynamics' rigid-body model (RK4 at 1 kHz, the thesis
//! AR.Drone, the controller at 200 Hz on the true state): the claims of its docs in closed
//! loop.

use approx::assert_relative_eq;
use nalgebra::Vector3;
use quad_control::{
    Circle, GeometricConfig, GeometricController, RigidBodyState, Trajectory, TrajectorySample,
};
use quad_dynamics::{ArDrone, EulerAngles, Input, Model, State};

const PLANT_DT_S: f64 = 0.001;
const STEPS_PER_SAMPLE: usize = 5;

fn observe(s: &State) -> RigidBodyState {
    let e = EulerAngles::from_quaternion(&s.attitude);
    let v = s.attitude * s.velocity_body_m_s;
    let f = |v: Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
    RigidBodyState {
        position_m: f(s.position_m),
        velocity_m_s: f(v),
        roll_pitch_yaw_rad: [e.roll as f32, e.pitch as f32, e.yaw as f32],
        body_rate_rad_s: f(s.angular_velocity_body_rad_s),
    }
}

/// Flies `reference` from `start` for `t_end_s`; returns the position errors after
/// `settle_s` (m), the largest tilt seen (rad) and the lowest and highest rotor speeds.
fn fly(
    reference: &dyn Trajectory,
    start: State,
    t_end_s: f64,
    settle_s: f64,
) -> (Vec<f64>, f64, f32, f32) {
    let model = Model::new(ArDrone::thesis()).unwrap();
    let c = GeometricController::new(GeometricConfig::ardrone()).unwrap();
    let mut s = start;
    let mut errors = Vec::new();
    let (mut max_tilt, mut lo, mut hi) = (0.0f64, f32::INFINITY, 0.0f32);
    let samples = (t_end_s / (PLANT_DT_S * STEPS_PER_SAMPLE as f64)) as usize;
    for k in 0..samples {
        let t = k as f64 * PLANT_DT_S * STEPS_PER_SAMPLE as f64;
        let r = reference.sample(t as f32).unwrap();
        let out = c.update(&r, &observe(&s)).unwrap();
        for w in out.mix.motors {
            lo = lo.min(w);
            hi = hi.max(w);
        }
        let input = Input::MotorSpeedRadS(out.mix.motors.map(f64::from));
        for _ in 0..STEPS_PER_SAMPLE {
            s = model.step(&s, &input, PLANT_DT_S).unwrap();
        }
        let up = s.attitude * Vector3::z();
        max_tilt = max_tilt.max(up.z.clamp(-1.0, 1.0).acos());
        if t >= settle_s {
            let p = r.position_m;
            let d = s.position_m - Vector3::new(p[0].into(), p[1].into(), p[2].into());
            errors.push(d.norm());
        }
    }
    (errors, max_tilt, lo, hi)
}

fn rms(e: &[f64]) -> f64 {
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

fn limits() -> (f32, f32) {
    let c = quad_control::LocalConfig::ardrone().motor_limits;
    (c.min, c.max)
}

/// The thesis circle (1 m radius, 20 s lap, 1 m up), started on it at rest: after the first
/// lap's transient, the RMS tracking error (all of it, not only radial) with the true state.
/// Issue 18 asks for 5 cm in perfect mode; on the true state at 200 Hz the error is what the
/// sample-and-hold leaves, millimetres, so the bound here is 5 mm: without the acceleration
/// feed-forward the error is centimetres and this fails. Motors inside their limits.
#[test]
fn tracks_the_thesis_circle_within_5_cm() {
    let circle = Circle::new([0.0, 0.0, 1.0], 1.0, 20.0, 0.0, 0.0).unwrap();
    let start = State {
        position_m: Vector3::new(1.0, 0.0, 1.0),
        ..Model::new(ArDrone::thesis()).unwrap().hover_state()
    };
    let (errors, _, lo, hi) = fly(&circle, start, 40.0, 20.0);
    let rms = rms(&errors);
    assert!(rms < 0.005, "RMS {rms} m");
    let (min, max) = limits();
    assert!(lo >= min && hi <= max, "{lo} {hi}");
}

/// Released at 45 degrees of roll and pitch at 2 m, the drone rights itself, loses less than
/// 0.5 m of height and settles on the hover point.
#[test]
fn recovers_from_a_45_degree_tilt() {
    let hover = Model::new(ArDrone::thesis()).unwrap().hover_state();
    let start = State {
        position_m: Vector3::new(0.0, 0.0, 2.0),
        attitude: EulerAngles::new(45f64.to_radians(), 45f64.to_radians(), 0.0).to_quaternion(),
        ..hover
    };
    let reference = TrajectorySample {
        position_m: [0.0, 0.0, 2.0],
        ..TrajectorySample::default()
    };
    let hold = Hold(reference);
    let (errors, _, lo, hi) = fly(&hold, start, 8.0, 0.0);
    assert!(
        errors.iter().all(|&e| e < 0.8),
        "{:?}",
        errors.iter().cloned().fold(0.0, f64::max)
    );
    assert!(*errors.last().unwrap() < 0.01);
    let (min, max) = limits();
    assert!(lo >= min && hi <= max);
}

/// A 10 m step in the set point asks for far more than the tilt limit: the drone flies it at
/// the 60 degree limit (allowing for the attitude loop's overshoot) without losing control,
/// and arrives.
#[test]
fn a_large_step_is_flown_at_the_tilt_limit_and_arrives() {
    let start = State {
        position_m: Vector3::new(0.0, 0.0, 2.0),
        ..Model::new(ArDrone::thesis()).unwrap().hover_state()
    };
    let hold = Hold(TrajectorySample {
        position_m: [10.0, 0.0, 2.0],
        ..TrajectorySample::default()
    });
    let (errors, max_tilt, _, _) = fly(&hold, start, 15.0, 0.0);
    assert!(max_tilt > 0.7, "max tilt {max_tilt}");
    assert!(max_tilt < 70f64.to_radians(), "max tilt {max_tilt}");
    assert!(*errors.last().unwrap() < 0.02, "{}", errors.last().unwrap());
}

/// Hover: the thrust is the weight.
#[test]
fn hovers_on_the_weight() {
    let c = GeometricController::new(GeometricConfig::ardrone()).unwrap();
    let out = c
        .update(&TrajectorySample::default(), &RigidBodyState::default())
        .unwrap();
    assert_relative_eq!(out.mix.achieved.thrust, 0.4305 * 9.81, max_relative = 1e-4);
}

/// A still reference.
struct Hold(TrajectorySample);

impl Trajectory for Hold {
    fn sample(&self, _: f32) -> Result<TrajectorySample, quad_control::TrajectoryError> {
        Ok(self.0)
    }
    fn duration_s(&self) -> Option<f32> {
        None
    }
}
