//! Makes `examples/c/navlog.csv`, the navboard log the C driver-loop example replays:
//!
//! ```text
//! cargo run --release -p quad-ffi --example make_navlog > examples/c/navlog.csv
//! ```
//!
//! A closed-loop flight of the thesis' AR.Drone (quad-dynamics' rigid-body model, RK4) flown by
//! quad-control's `FlightController` with its AR.Drone defaults, sampled as the AR.Drone 1
//! driver sees it: gyro in rad/s, accelerometer in G, sonar height in cm with a new reading
//! every 8th sample (25 Hz), dt jittering around 5 ms, and a camera position fix every 7th
//! sample (about 29 Hz). The script: motors off, take-off to 60 cm, a 5 degree roll step, a
//! 20 degree pitch request (clamped to 12), three corrupted samples (dt 0, a NaN gyro, a 0.5 s
//! gap), a NaN camera fix, a position hold at x = 0.2 m, then landing (height set point 0).
//!
//! Each row holds exactly what the controller received (floats printed in their shortest
//! round-trip form), so replaying the log reproduces the flight's commands bit for bit.
//! Deterministic: the sensor noise comes from a fixed-seed generator.

use core::fmt::Write as _;

use quad_control::{FlightConfig, FlightController, ImuSample, PositionFix, SetPoints};
use quad_dynamics::{ArDrone, Input, Model, State};

/// Samples in the log (6 s at 200 Hz).
const SAMPLES: usize = 1200;
/// The driver's G.
const G: f64 = 9.81;

/// A small deterministic generator (64-bit LCG, upper bits) for sensor noise in [-1, 1].
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// The set points of the script at time `t` (s) and whether a position hold is on.
fn script(t: f64) -> SetPoints {
    let mut sp = SetPoints::default();
    if (0.1..4.4).contains(&t) {
        sp.height_m = 0.6;
    }
    if (2.4..2.8).contains(&t) {
        sp.roll_rad = 5.0f32.to_radians();
    }
    if (2.8..3.0).contains(&t) {
        sp.pitch_rad = 20.0f32.to_radians();
    }
    if (3.3..4.4).contains(&t) {
        sp.position_m = Some([0.2, 0.0]);
    }
    sp
}

fn main() -> Result<(), Box<dyn core::error::Error>> {
    let params = ArDrone::thesis();
    let model = Model::new(params)?;
    let mut fc = FlightController::new(FlightConfig::ardrone())?;
    let mut state = State::default();
    let mut noise = Noise(0x005e_ed0f_ad0e);
    let mut command = [0.0f64; 4];
    let mut sonar_cm = 0.0f32;
    let mut t = 0.0f64;
    let mut csv = String::new();
    writeln!(
        csv,
        "# navboard log for examples/c/driver_loop.c (AR.Drone 1 driver units)"
    )?;
    writeln!(
        csv,
        "# made by: cargo run --release -p quad-ffi --example make_navlog > examples/c/navlog.csv"
    )?;
    writeln!(
        csv,
        "t_s,dt_s,ax_g,ay_g,az_g,gx_rad_s,gy_rad_s,gz_rad_s,h_cm,h_meas,sp_pitch_rad,sp_roll_rad,\
         sp_yaw_rad,sp_height_cm,sp_position_hold,sp_x_target_m,sp_y_target_m,fix,fix_x_m,fix_y_m"
    )?;
    for i in 0..SAMPLES {
        // The plant moves with the true period; the driver measures it.
        let true_dt = 0.005 + 0.0002 * noise.next();
        let input = Input::MotorSpeedRadS(command);
        let on_ground = state.position_m.z <= 0.0;
        let force = if on_ground {
            // Resting on the ground: the normal force balances gravity.
            let mut f = model.specific_force_body(&state, &input);
            f.x = 0.0;
            f.y = 0.0;
            f.z = G;
            f
        } else {
            model.specific_force_body(&state, &input)
        };
        state = model.step(&state, &input, true_dt)?;
        if state.position_m.z < 0.0 {
            // Ground contact: stop on the ground, level, heading kept at zero.
            let (x, y) = (state.position_m.x, state.position_m.y);
            let speeds = state.motor_speed_rad_s;
            state = State::default();
            state.position_m.x = x;
            state.position_m.y = y;
            state.motor_speed_rad_s = speeds;
        }
        t += true_dt;

        let new_height = i % 8 == 0;
        if new_height {
            sonar_cm = ((state.position_m.z * 100.0).max(0.0) + 0.3 * noise.next()) as f32;
        }
        let w = state.angular_velocity_body_rad_s;
        let mut sample = ImuSample {
            gyro_rad_s: [
                (w.x + 0.002 * noise.next()) as f32,
                (w.y + 0.002 * noise.next()) as f32,
                (w.z + 0.002 * noise.next()) as f32,
            ],
            accel_g: [
                (force.x / G + 0.005 * noise.next()) as f32,
                (force.y / G + 0.005 * noise.next()) as f32,
                (force.z / G + 0.005 * noise.next()) as f32,
            ],
            height_m: new_height.then_some(sonar_cm / 100.0),
            dt_s: true_dt as f32,
        };
        let mut dt_s = true_dt;
        // Corrupted samples, as a real link produces them.
        match i {
            620 => dt_s = 0.0,
            621 => sample.gyro_rad_s[1] = f32::NAN,
            622 => dt_s = 0.5,
            _ => {}
        }
        sample.dt_s = dt_s as f32;
        let sp = script(t);
        let fix = (i % 7 == 0).then(|| {
            if i == 700 {
                PositionFix {
                    x_m: f32::NAN,
                    y_m: 0.0,
                }
            } else {
                PositionFix {
                    x_m: (state.position_m.x + 0.01 * noise.next()) as f32,
                    y_m: (state.position_m.y + 0.01 * noise.next()) as f32,
                }
            }
        });

        // The controller sees exactly the logged values (h in cm / 100, as the C API converts).
        let h_cm = sonar_cm;
        sample.height_m = new_height.then_some(h_cm / 100.0);
        let height_cm = sp.height_m * 100.0;
        let sp_c = SetPoints {
            height_m: height_cm / 100.0,
            ..sp
        };
        let out = match fc.step(&sample, &sp_c, fix.as_ref()) {
            Ok(out) => out,
            Err(rejected) => rejected.output,
        };
        command = out.motor_speed_rad_s.map(f64::from);

        let [ax, ay, az] = sample.accel_g;
        let [gx, gy, gz] = sample.gyro_rad_s;
        let [xt, yt] = sp.position_m.unwrap_or([0.0, 0.0]);
        let (fx, fy) = fix.map_or((0.0, 0.0), |f| (f.x_m, f.y_m));
        writeln!(
            csv,
            "{t},{dt_s},{ax},{ay},{az},{gx},{gy},{gz},{h_cm},{},{},{},{},{height_cm},{},{xt},{yt},{},{fx},{fy}",
            u8::from(new_height),
            sp.pitch_rad,
            sp.roll_rad,
            sp.yaw_rad,
            u8::from(sp.position_m.is_some()),
            u8::from(fix.is_some()),
        )?;
    }
    print!("{csv}");
    Ok(())
}
