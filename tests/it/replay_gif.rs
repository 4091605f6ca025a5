//! The GIF animation: frame count, frames that differ, the drone drawn where the trajectory says,
//! and the errors of bad calls.

use std::io::Cursor;

use quad_sim::replay::{
    FLIGHT_COLORS, FlightLog, FlightSample, GifOptions, LogError, OrbitCamera, ReplayError,
    ReplayOptions, encode_gif, gif_frame_times, write_gif,
};

/// 4 s along +x at 0.5 m/s, 1 m up, 20 Hz samples.
fn line() -> FlightLog {
    let mut log = FlightLog::new("line");
    for k in 0..=80 {
        let t = f64::from(k) * 0.05;
        let mut s = FlightSample::new(t, [0.5 * t, 0.0, 1.0], [0.0, 0.05, 0.3 * t]);
        s.motor_commands = Some([0.5; 4]);
        log.push(s).unwrap();
    }
    log
}

fn camera() -> OrbitCamera {
    OrbitCamera {
        target_m: [1.0, 0.0, 0.8],
        azimuth_rad: (-90f64).to_radians(),
        elevation_rad: 35f64.to_radians(),
        distance_m: 3.5,
        fov_y_rad: 50f64.to_radians(),
    }
}

struct Decoded {
    width: usize,
    palette: Vec<u8>,
    frames: Vec<(u16, Vec<u8>)>,
}

fn decode(bytes: &[u8]) -> Decoded {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(Cursor::new(bytes)).unwrap();
    let palette = decoder.global_palette().expect("a global palette").to_vec();
    let width = usize::from(decoder.width());
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.left, frame.top), (0, 0));
        assert_eq!(usize::from(frame.width), width);
        frames.push((frame.delay, frame.buffer.to_vec()));
    }
    Decoded {
        width,
        palette,
        frames,
    }
}

fn options() -> (ReplayOptions, GifOptions) {
    (
        ReplayOptions {
            camera: Some(camera()),
            ..ReplayOptions::default()
        },
        GifOptions {
            width_px: 480,
            height_px: 360,
            frames_per_second: 10.0,
            playback_speed: 1.0,
            max_frames: 600,
        },
    )
}

#[test]
fn gif_has_the_expected_frames_and_they_differ() {
    let log = line();
    let (replay, gif) = options();
    let mut bytes = Vec::new();
    let n = encode_gif(&mut bytes, &[&log], &replay, &gif).unwrap();
    // 4 s at 10 frames per second of flight time, both ends included.
    assert_eq!(n, 41);
    let d = decode(&bytes);
    assert_eq!(d.frames.len(), 41);
    assert!(
        d.frames.iter().all(|(delay, _)| *delay == 10),
        "10 cs per frame at 10 fps"
    );
    // Consecutive frames differ below the time label (rows 0..40 hold the text): the drone moves
    // 5 cm per frame, several pixels at this distance.
    let below = 40 * d.width;
    for (k, pair) in d.frames.windows(2).enumerate() {
        let changed = pair[0].1[below..]
            .iter()
            .zip(&pair[1].1[below..])
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            changed > 20,
            "frames {k} and {} differ in only {changed} pixels",
            k + 1
        );
    }
}

#[test]
fn gif_draws_the_drone_where_the_trajectory_says() {
    let log = line();
    let (replay, gif) = options();
    let mut bytes = Vec::new();
    encode_gif(&mut bytes, &[&log], &replay, &gif).unwrap();
    let d = decode(&bytes);
    let body = FLIGHT_COLORS[0];
    let index = (0..256)
        .find(|&i| d.palette[3 * i..3 * i + 3] == body)
        .expect("body colour in the palette");
    let times = gif_frame_times(&[&log], &gif).unwrap();
    for k in [0, 10, 25, 40] {
        let t = times[k];
        let want = camera().project([0.5 * t, 0.0, 1.0], 480.0, 360.0).unwrap();
        let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
        for (i, px) in d.frames[k].1.iter().enumerate() {
            if usize::from(*px) == index {
                n += 1;
                sx += (i % d.width) as f64 + 0.5;
                sy += (i / d.width) as f64 + 0.5;
            }
        }
        assert!(n >= 20, "frame {k}: only {n} body pixels");
        let c = [sx / n as f64, sy / n as f64];
        // Tolerance 1 px: the body (about 25 px across) is filled at pixel centres without
        // anti-aliasing, so its centroid sits within a fraction of a pixel of the projected
        // centre; the nose line drawn over the front edge moves it by well under 1 px. A frame
        // one step (0.1 s, 5 cm) off would be ~4 px away.
        let err = ((c[0] - want[0]).powi(2) + (c[1] - want[1]).powi(2)).sqrt();
        assert!(
            err < 1.0,
            "frame {k} (t = {t} s): body at {c:?}, expected {want:?}"
        );
    }
}

#[test]
fn frame_times_follow_rate_speed_and_cap() {
    let log = line();
    let (_, gif) = options();
    // Twice as fast: every frame steps 0.2 s.
    let fast = gif_frame_times(
        &[&log],
        &GifOptions {
            playback_speed: 2.0,
            ..gif
        },
    )
    .unwrap();
    assert_eq!(fast.len(), 21);
    assert!((fast[1] - fast[0] - 0.2).abs() < 1e-12);
    // 30 fps is stored as 3 cs (33.3 fps): floor(4 / 0.03) + 1 frames.
    let g30 = GifOptions {
        frames_per_second: 30.0,
        ..gif
    };
    assert_eq!(g30.delay_cs(), 3);
    assert_eq!(gif_frame_times(&[&log], &g30).unwrap().len(), 134);
    // Capped: evenly spaced over the whole flight, first and last included.
    let capped = gif_frame_times(
        &[&log],
        &GifOptions {
            max_frames: 5,
            ..gif
        },
    )
    .unwrap();
    assert_eq!(capped, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn bad_calls_are_refused_and_write_nothing() {
    let log = line();
    let (replay, gif) = options();
    let dir = std::env::temp_dir().join(format!("quad-replay-gif-{}", std::process::id()));
    let path = dir.join("never.gif");
    assert!(matches!(
        write_gif(&path, &[], &replay, &gif),
        Err(ReplayError::NoFlights)
    ));
    assert!(matches!(
        write_gif(&path, &[&log; 5], &replay, &gif),
        Err(ReplayError::TooManyFlights { count: 5 })
    ));
    let mut broken = line();
    broken.samples[7].position_m[1] = f64::NAN;
    let err = write_gif(&path, &[&log, &broken], &replay, &gif).unwrap_err();
    match &err {
        ReplayError::InvalidLog {
            flight: 1,
            error:
                LogError::NonFinite {
                    sample: 7,
                    field: "y_m",
                    ..
                },
        } => {}
        other => panic!("unexpected {other:?}"),
    }
    assert_eq!(
        err.to_string(),
        "flight 1: sample 7, `y_m`: value NaN is not finite"
    );
    for bad in [
        GifOptions {
            frames_per_second: 0.0,
            ..gif
        },
        GifOptions { width_px: 8, ..gif },
        GifOptions {
            playback_speed: f64::NAN,
            ..gif
        },
        GifOptions {
            max_frames: 1,
            ..gif
        },
    ] {
        assert!(matches!(
            write_gif(&path, &[&log], &replay, &bad),
            Err(ReplayError::InvalidOption(_))
        ));
    }
    let bad_camera = ReplayOptions {
        camera: Some(OrbitCamera {
            elevation_rad: 2.0,
            ..camera()
        }),
        ..replay
    };
    assert!(matches!(
        write_gif(&path, &[&log], &bad_camera, &gif),
        Err(ReplayError::InvalidOption(_))
    ));
    assert!(!path.exists(), "a refused call left a file behind");
}

/// Rotor fill follows the motor command: steel blue (70, 130, 180) at 0 and red (215, 30, 30)
/// at 1 (documented ramp), drawn at 85 % over the background (247, 247, 244), so
/// (97, 148, 190) and (220, 63, 62) in the GIF's palette.
#[test]
fn rotor_colour_follows_the_command() {
    let (replay, gif) = options();
    let count = |command: f64, rgb: [u8; 3]| {
        let mut log = line();
        for s in &mut log.samples {
            s.motor_commands = Some([command; 4]);
        }
        let mut bytes = Vec::new();
        encode_gif(&mut bytes, &[&log], &replay, &gif).unwrap();
        let d = decode(&bytes);
        // Tolerance 2 per channel: rounding of the blend.
        let near = |i: usize| (0..3).all(|c| d.palette[3 * i + c].abs_diff(rgb[c]) <= 2);
        d.frames[20]
            .1
            .iter()
            .filter(|&&p| near(usize::from(p)))
            .count()
    };
    let (idle, full) = ([97, 148, 190], [220, 63, 62]);
    assert!(count(0.0, idle) > 100, "idle rotors are not steel blue");
    assert_eq!(count(0.0, full), 0);
    assert!(count(1.0, full) > 100, "full-command rotors are not red");
    assert_eq!(count(1.0, idle), 0);
}
