//! The GIF animation: the replay scene rendered without a browser.

use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

use super::raster::{palette, render};
use super::scene::{OptionError, check};
use super::{FlightLog, ReplayError, ReplayOptions};

/// Size, rate and length of a GIF animation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GifOptions {
    /// Image width, px, within 16..=2048. Default 480.
    pub width_px: u16,
    /// Image height, px, within 16..=2048. Default 360.
    pub height_px: u16,
    /// Frames per second of the animation, within 1..=50. GIF stores frame delays in whole
    /// centiseconds, so the rate used is `100 / round(100 / fps)` (20 fps stays 20, 30 becomes
    /// 33.3). Default 20.
    pub frames_per_second: f64,
    /// Flight seconds per animation second (2 = twice as fast as real time), within
    /// (0, 1000]. Default 1.
    pub playback_speed: f64,
    /// Largest number of frames, >= 2; a longer flight is sampled more sparsely (each frame
    /// then steps further in flight time, the frame delay stays). Default 600.
    pub max_frames: usize,
}

impl Default for GifOptions {
    fn default() -> Self {
        Self {
            width_px: 480,
            height_px: 360,
            frames_per_second: 20.0,
            playback_speed: 1.0,
            max_frames: 600,
        }
    }
}

impl GifOptions {
    /// Checks the ranges in the field docs.
    ///
    /// # Errors
    /// [`OptionError::OutOfRange`] naming the first bad field.
    pub fn validate(&self) -> Result<(), OptionError> {
        let bad = |option, value| Err(OptionError::OutOfRange { option, value });
        if !(16..=2048).contains(&self.width_px) {
            return bad("width_px", f64::from(self.width_px));
        }
        if !(16..=2048).contains(&self.height_px) {
            return bad("height_px", f64::from(self.height_px));
        }
        if !(1.0..=50.0).contains(&self.frames_per_second) {
            return bad("frames_per_second", self.frames_per_second);
        }
        if !(self.playback_speed > 0.0 && self.playback_speed <= 1000.0) {
            return bad("playback_speed", self.playback_speed);
        }
        if self.max_frames < 2 {
            // Bounded by the check: exact as f64.
            return bad("max_frames", self.max_frames as f64);
        }
        Ok(())
    }

    /// Frame delay, centiseconds: `round(100 / frames_per_second)`, at least 2.
    pub fn delay_cs(&self) -> u16 {
        // frames_per_second is validated to 1..=50, so the result is 2..=100.
        (100.0 / self.frames_per_second).round().clamp(2.0, 100.0) as u16
    }
}

/// The flight times (s) of the frames: from the earliest start to the latest end of `flights`,
/// one frame every `playback_speed * delay_cs / 100` s, so `n = floor(span / step) + 1` frames
/// (when the span is not a whole number of steps the last frame falls short of the end);
/// when `n` exceeds `max_frames`, `max_frames` frames evenly spaced from start to end.
///
/// # Errors
/// As [`write_gif`] (no file is written).
///
/// # Example
/// ```
/// use quad_sim::replay::{gif_frame_times, FlightLog, FlightSample, GifOptions};
/// let log = FlightLog {
///     name: "a".into(),
///     samples: vec![
///         FlightSample::new(0.0, [0.0; 3], [0.0; 3]),
///         FlightSample::new(2.0, [1.0, 0.0, 0.0], [0.0; 3]),
///     ],
/// };
/// let opts = GifOptions { frames_per_second: 10.0, ..GifOptions::default() };
/// let times = gif_frame_times(&[&log], &opts).unwrap();
/// assert_eq!(times.len(), 21); // 2 s at 10 fps, both ends included
/// assert!((times[20] - 2.0).abs() < 1e-9);
/// ```
pub fn gif_frame_times(
    flights: &[&FlightLog],
    options: &GifOptions,
) -> Result<Vec<f64>, ReplayError> {
    check(flights, &ReplayOptions::default())?;
    options.validate()?;
    let t0 = flights
        .iter()
        .map(|f| f.start_s())
        .fold(f64::INFINITY, f64::min);
    let t1 = flights
        .iter()
        .map(|f| f.end_s())
        .fold(f64::NEG_INFINITY, f64::max);
    let span = t1 - t0;
    let step = options.playback_speed * f64::from(options.delay_cs()) / 100.0;
    // The small slack keeps a whole number of steps (2 s / 0.1 s) from losing its last frame to
    // rounding; the span is finite and the step >= 2e-4 s, the count is capped below.
    let wanted = (span / step + 1e-9).floor() + 1.0;
    let n = if wanted > options.max_frames as f64 {
        options.max_frames
    } else {
        wanted as usize
    };
    let step = if wanted > options.max_frames as f64 {
        span / (n - 1) as f64
    } else {
        step
    };
    Ok((0..n).map(|k| t0 + step * k as f64).collect())
}

/// Encodes the replay of `flights` as an endlessly looping GIF into `writer` and returns the
/// number of frames (see [`gif_frame_times`]). The picture is the HTML player's scene (see
/// [`crate::replay::write_html`]) drawn by a small software rasterizer with a fixed 256-colour
/// palette, plus the flight time at the top-left; the view is `options.camera`, or fitted.
///
/// # Errors
/// [`ReplayError::NoFlights`], [`ReplayError::TooManyFlights`], [`ReplayError::InvalidLog`],
/// [`ReplayError::InvalidOption`], [`ReplayError::Io`] or [`ReplayError::Gif`].
pub fn encode_gif<W: Write>(
    writer: W,
    flights: &[&FlightLog],
    options: &ReplayOptions,
    gif: &GifOptions,
) -> Result<usize, ReplayError> {
    let camera = check(flights, options)?;
    let times = gif_frame_times(flights, gif)?;
    let (w, h) = (gif.width_px, gif.height_px);
    let err = |e: ::gif::EncodingError| match e {
        ::gif::EncodingError::Io(e) => ReplayError::Io(e),
        other => ReplayError::Gif(other.to_string()),
    };
    let mut encoder = ::gif::Encoder::new(writer, w, h, &palette()).map_err(err)?;
    encoder.set_repeat(::gif::Repeat::Infinite).map_err(err)?;
    for &t in &times {
        let canvas = render(flights, &camera, options, t, usize::from(w), usize::from(h));
        let frame = ::gif::Frame {
            width: w,
            height: h,
            delay: gif.delay_cs(),
            buffer: Cow::Owned(canvas.pixels),
            ..::gif::Frame::default()
        };
        encoder.write_frame(&frame).map_err(err)?;
    }
    Ok(times.len())
}

/// Writes the GIF animation of `flights` (see [`encode_gif`]) to `path`, creating parent
/// directories, and returns the number of frames.
///
/// # Errors
/// As [`encode_gif`].
pub fn write_gif(
    path: impl AsRef<Path>,
    flights: &[&FlightLog],
    options: &ReplayOptions,
    gif: &GifOptions,
) -> Result<usize, ReplayError> {
    // Check before creating the file, so a bad call leaves nothing behind.
    check(flights, options)?;
    gif.validate()?;
    let path = path.as_ref();
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)?;
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    encode_gif(file, flights, options, gif)
}
