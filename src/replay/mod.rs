//! Flight replay: a self-contained 3D HTML animation of a simulated or logged flight (thesis chapter 6).
//!
//! The thesis animates its C++ simulation with the Irrlicht engine so that a reader can watch the
//! drone fly and compare it with experiment videos (chapter 6). This module does the same
//! without a game engine:
//!
//! - [`FlightLog`] / [`FlightSample`]: the data of one flight (time, position, ZYX attitude;
//!   optionally the reference, camera fixes and motor commands), in SI units, earth frame z up.
//! - [`read_csv`] / [`write_csv`]: the log as CSV, with errors that name row and column;
//!   [`read_csv`] also reads the AR.Drone driver's own `navlog.csv` as it is.
//! - [`read_navlog`] / [`write_navlog`]: the driver's navlog ([`Navlog`]), converted to SI at
//!   this edge (G, deg/s, cm, degrees, motor fractions in the file).
//! - [`write_html`]: one self-contained HTML file that plays up to [`MAX_FLIGHTS`] flights
//!   overlaid in 3D (canvas 2D with its own projection, no network, no GPU needed).
//! - [`write_gif`]: a short GIF animation of the same scene, rendered without a browser.
//!
//! Frames and angles follow the rest of the family: earth z up, x forward at zero yaw, ZYX Euler
//! angles `[roll, pitch, yaw]` (thesis eq. 2.6); motors 0..3 = front-left, front-right,
//! rear-right, rear-left.
//!
//! # Example
//! ```no_run
//! use quad_sim::replay::{read_csv_file, write_gif, write_html, GifOptions, ReplayOptions};
//! let log = read_csv_file("examples/data/sample_flight.csv")?;
//! let options = ReplayOptions { title: "sample flight".into(), ..ReplayOptions::default() };
//! write_html("target/replay/sample.html", &[&log], &options)?;
//! write_gif("target/replay/sample.gif", &[&log], &options, &GifOptions::default())?;
//! # Ok::<(), Box<dyn core::error::Error>>(())
//! ```

mod csv;
mod gif;
mod html;
mod log;
mod navlog;
mod raster;
mod scene;

pub use csv::{CsvError, read_csv, read_csv_file, write_csv, write_csv_file};
pub(crate) use csv::{
    check_time_increasing, finite_cells, group, read_header, row_fields, split_header,
};
pub use gif::{GifOptions, encode_gif, gif_frame_times, write_gif};
pub use html::{CONTENT_SECURITY_POLICY, html_string, write_html};
pub use log::{FlightLog, FlightSample, LogError};
pub use navlog::{
    NAVLOG_COLUMNS, Navlog, NavlogSample, mix, read_navlog, read_navlog_file, unmix, write_navlog,
};
pub(crate) use navlog::{is_navlog_header, read_navlog_rows};
pub use scene::{
    FLIGHT_COLORS, MAX_FLIGHTS, OptionError, OrbitCamera, Projection, ReplayError, ReplayOptions,
};
