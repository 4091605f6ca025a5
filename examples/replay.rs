//! Flight replay (thesis chapter 6): writes a self-contained 3D HTML player and a GIF animation.
//!
//! ```text
//! cargo run --example replay                          # a synthetic flight and a lagging copy
//! cargo run --example replay -- log.csv [other.csv]   # one or two CSV logs, overlaid
//! cargo run --example replay -- --write-sample examples/data/sample_flight.csv
//! ```
//!
//! The last form regenerates the committed sample log: the synthetic flight, rounded to 0.1 mm,
//! 0.1 mrad and 1e-4 of full motor command, as a real log would be.
//!
//! Output: `replay/replay.html` (open it in any browser, offline) and `replay/replay.gif` in
//! Cargo's target directory (`target/`, or `$CARGO_TARGET_DIR` when that is set). The CSV format is described in `quad_sim::replay` (`read_csv`).

use quad_sim::replay::{
    FlightLog, FlightSample, GifOptions, ReplayOptions, read_csv_file, write_gif, write_html,
};

/// Standard gravity, m/s^2.
const G: f64 = 9.81;

/// A small deterministic noise source (xorshift64*), uniform in [-1, 1).
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        // 53 random bits -> [0, 1), exact in f64.
        2.0 * (bits as f64 / (1u64 << 53) as f64) - 1.0
    }
}

/// A synthetic flight: take-off to 1 m, then a circle of radius 1 m (period 8 s) while the
/// nose turns slowly, sampled at 50 Hz; the attitude is the one that produces the path's
/// acceleration (small-angle: pitch = a_forward / g, roll = -a_left / g, in the body-yaw frame).
/// The reference leads the flight by `lag_s`; camera fixes at 10 Hz carry +-2 cm noise.
fn synthetic(name: &str, lag_s: f64, seed: u64) -> FlightLog {
    let mut noise = Noise(seed);
    let mut log = FlightLog::new(name);
    let (radius, omega) = (1.0, core::f64::consts::TAU / 8.0);
    let pos = |t: f64| -> ([f64; 3], [f64; 3]) {
        // Height: smooth rise over the first 2 s.
        let rise = (t / 2.0).clamp(0.0, 1.0);
        let z = 1.0 * rise * rise * (3.0 - 2.0 * rise);
        let phase = omega * (t - 2.0).max(0.0);
        let p = [radius * phase.sin(), radius * (1.0 - phase.cos()), z];
        let a = if t > 2.0 {
            [
                -radius * omega * omega * phase.sin(),
                radius * omega * omega * phase.cos(),
                0.0,
            ]
        } else {
            [0.0; 3]
        };
        (p, a)
    };
    let dt = 0.02;
    for k in 0..=600 {
        let t = f64::from(k) * dt;
        let (p, a) = pos(t - lag_s);
        let yaw = 0.15 * (t - 2.0).max(0.0);
        // Acceleration in the yaw-rotated frame -> tilt.
        let (s, c) = yaw.sin_cos();
        let a_fwd = c * a[0] + s * a[1];
        let a_left = -s * a[0] + c * a[1];
        let att = [-a_left / G, a_fwd / G, yaw];
        let mut sample = FlightSample::new(t, p, att);
        sample.reference_m = Some(pos(t).0);
        if k % 5 == 0 {
            sample.camera_fix_m = Some(core::array::from_fn(|i| p[i] + 0.02 * noise.next()));
        }
        // Hover near 0.55; front/rear and left/right differences tilt the drone (thesis eq. 2.18).
        let (roll, pitch) = (att[0], att[1]);
        let hover = if t < 0.2 { 0.3 } else { 0.55 };
        sample.motor_commands = Some([
            (hover - 2.0 * pitch + 2.0 * roll).clamp(0.0, 1.0),
            (hover - 2.0 * pitch - 2.0 * roll).clamp(0.0, 1.0),
            (hover + 2.0 * pitch - 2.0 * roll).clamp(0.0, 1.0),
            (hover + 2.0 * pitch + 2.0 * roll).clamp(0.0, 1.0),
        ]);
        log.push(sample)
            .expect("the synthetic flight is valid by construction");
    }
    log
}

/// The log with every value rounded to 4 decimals (m, rad, fraction of full command).
fn rounded(log: &FlightLog) -> FlightLog {
    // `+ 0.0` turns -0 into 0.
    let r = |v: f64| (v * 1e4).round() / 1e4 + 0.0;
    FlightLog {
        name: log.name.clone(),
        samples: log
            .samples
            .iter()
            .map(|s| FlightSample {
                time_s: r(s.time_s),
                position_m: s.position_m.map(r),
                attitude_rad: s.attitude_rad.map(r),
                reference_m: s.reference_m.map(|v| v.map(r)),
                camera_fix_m: s.camera_fix_m.map(|v| v.map(r)),
                motor_commands: s.motor_commands.map(|v| v.map(r)),
            })
            .collect(),
    }
}

fn main() -> Result<(), Box<dyn core::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [flag, path] = &args[..]
        && flag == "--write-sample"
    {
        quad_sim::replay::write_csv_file(&rounded(&synthetic("sample", 0.0, 1)), path)?;
        println!("wrote {path}");
        return Ok(());
    }
    let flights: Vec<FlightLog> = if args.is_empty() {
        vec![
            synthetic("simulation", 0.0, 1),
            synthetic("lagging copy (0.3 s)", 0.3, 2),
        ]
    } else {
        args.iter().map(read_csv_file).collect::<Result<_, _>>()?
    };
    let refs: Vec<&FlightLog> = flights.iter().collect();
    let out = quad_sim::sim::example_target_dir().join("replay");
    let options = ReplayOptions {
        title: "quad flight replay".into(),
        ..ReplayOptions::default()
    };
    let html = out.join("replay.html");
    write_html(&html, &refs, &options)?;
    let gif = out.join("replay.gif");
    let frames = write_gif(
        &gif,
        &refs,
        &options,
        &GifOptions {
            playback_speed: 2.0,
            frames_per_second: 15.0,
            ..GifOptions::default()
        },
    )?;
    if args.is_empty() {
        quad_sim::replay::write_csv_file(&flights[0], out.join("synthetic.csv"))?;
    }
    println!("wrote {}", html.display());
    println!("wrote {} ({frames} frames)", gif.display());
    Ok(())
}
