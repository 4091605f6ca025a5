//! The AR.Drone's hover point from the thesis parameters, then a short open-loop manoeuvre:
//! speed up the rear motors to pitch nose down, reverse the differential to stop the rotation,
//! and coast forward at constant tilt. Run with `cargo run -p quad-dynamics --example hover`.

use quad_dynamics::{ArDrone, Input, Model, rpm_from_rad_s};

fn main() -> Result<(), Box<dyn core::error::Error>> {
    let params = ArDrone::thesis();
    let hover = params.hover()?;
    println!("AR.Drone (thesis parameters), hover point");
    println!("  mass                 {:.4} kg", params.mass_kg);
    println!("  thrust per rotor     {:.4} N", hover.thrust_per_rotor_n);
    println!(
        "  motor speed          {:.1} rad/s = {:.0} RPM",
        hover.motor_speed_rad_s, hover.motor_speed_rpm
    );
    println!(
        "  propeller speed      {:.1} rad/s = {:.0} RPM",
        hover.propeller_speed_rad_s, hover.propeller_speed_rpm
    );
    println!(
        "  motor command        {:.1} (0x{:03x}) of 56..511",
        hover.command,
        hover.command.round() as u32
    );

    let model = Model::new(params)?;
    let w = hover.motor_speed_rad_s;
    // Rear motors (2, 3) 1 % faster: positive pitch torque (nose down); then the reverse for as
    // long to stop the rotation; then all at hover speed.
    let pitch_down = Input::MotorSpeedRadS([w, w, w * 1.01, w * 1.01]);
    let pitch_stop = Input::MotorSpeedRadS([w * 1.01, w * 1.01, w, w]);
    let coast = Input::MotorSpeedRadS([w; 4]);
    let dt = 1e-3; // s
    let phase = |t: f64| {
        if t < 0.2 {
            &pitch_down
        } else if t < 0.4 {
            &pitch_stop
        } else {
            &coast
        }
    };

    println!("\nOpen-loop manoeuvre (RK4, dt = 1 ms)");
    println!(
        "  {:>5} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9}",
        "t [s]", "x [m]", "z [m]", "vx [m/s]", "vz [m/s]", "roll[°]", "pitch[°]", "rear RPM"
    );
    let mut s = model.hover_state();
    let steps = 1000;
    for k in 0..=steps {
        let t = k as f64 * dt;
        if k % 100 == 0 {
            let e = s.euler();
            let v = s.velocity_earth_m_s();
            println!(
                "  {:>5.2} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>8.3} {:>8.3} {:>9.0}",
                t,
                s.position_m.x,
                s.position_m.z,
                v.x,
                v.z,
                e.roll.to_degrees(),
                e.pitch.to_degrees(),
                rpm_from_rad_s(s.motor_speed_rad_s[2]),
            );
        }
        if k < steps {
            // A bad input or a diverged state is reported as an error, never propagated.
            s = model.step(&s, phase(t), dt)?;
        }
    }
    println!("\nThe tilted thrust no longer carries the full weight: the drone sinks as it");
    println!("speeds forward (open loop; the thesis' controller adds 1/sqrt(cos phi cos theta)).");
    Ok(())
}
