//! The self-contained HTML player.

use core::fmt::Write as _;
use std::path::Path;

use super::scene::{FLIGHT_COLORS, check, grid_extent};
use super::{FlightLog, ReplayError, ReplayOptions};

const PLAYER_JS: &str = include_str!("player.js");
const PLAYER_CSS: &str = include_str!("player.css");

/// Records script errors, failed loads and CSP violations into the page (`data-errors` on
/// `<body>` and the `#errors` box), so that a user sees them and a test can read them from the DOM.
const ERROR_JS: &str = r"(function () {
  'use strict';
  const errs = [];
  function rec(m) {
    errs.push(String(m));
    document.body.setAttribute('data-errors', String(errs.length));
    const p = document.getElementById('errors');
    p.hidden = false;
    p.textContent = errs.join('\n');
  }
  window.addEventListener('error', function (e) {
    rec('error: ' + (e.message || (e.target && (e.target.src || e.target.href)) || e.type));
  }, true);
  window.addEventListener('unhandledrejection', function (e) { rec('unhandled rejection: ' + e.reason); });
  document.addEventListener('securitypolicyviolation', function (e) {
    rec('blocked by the content security policy: ' + e.blockedURI + ' (' + e.violatedDirective + ')');
  });
  const original = console.error.bind(console);
  console.error = function () { rec(Array.prototype.join.call(arguments, ' ')); original.apply(null, arguments); };
})();";

/// The content security policy of the page: nothing may be loaded from anywhere; only the inline
/// script and style run.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'unsafe-inline'; \
     style-src 'unsafe-inline'; base-uri 'none'; form-action 'none'";

/// Rounds to `1e-6` and writes the shortest form (µm / µrad / µs resolution is far below what a
/// screen shows, and keeps the file small).
fn num(out: &mut String, v: f64) {
    let scaled = v * 1e6;
    // Beyond about 1e302 the scaling overflows: such a value is far above 1e-6 resolution
    // anyway, so it is written as it is (JSON has no `inf`).
    let r = if scaled.is_finite() {
        scaled.round() / 1e6
    } else {
        v
    };
    // Writing into a String cannot fail.
    let _ = write!(out, "{}", if r == 0.0 { 0.0 } else { r });
}

fn json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            // `<` and `>` escaped so the text can never close the <script> element it sits in.
            '<' | '>' | '&' => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c if (c as u32) < 0x20 || c == '\u{2028}' || c == '\u{2029}' => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn array<I: IntoIterator<Item = Option<f64>>>(out: &mut String, values: I) {
    out.push('[');
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        match v {
            Some(v) => num(out, v),
            None => out.push_str("null"),
        }
    }
    out.push(']');
}

fn flight_json(out: &mut String, log: &FlightLog) {
    let s = &log.samples;
    out.push_str("{\"name\":");
    json_string(out, &log.name);
    out.push_str(",\"t\":");
    array(out, s.iter().map(|x| Some(x.time_s)));
    out.push_str(",\"p\":");
    array(out, s.iter().flat_map(|x| x.position_m.map(Some)));
    out.push_str(",\"a\":");
    array(out, s.iter().flat_map(|x| x.attitude_rad.map(Some)));
    out.push_str(",\"ref\":");
    if s.iter().any(|x| x.reference_m.is_some()) {
        array(
            out,
            s.iter()
                .flat_map(|x| (0..3).map(move |i| x.reference_m.map(|r| r[i]))),
        );
    } else {
        out.push_str("null");
    }
    out.push_str(",\"m\":");
    if s.iter().any(|x| x.motor_commands.is_some()) {
        array(
            out,
            s.iter()
                .flat_map(|x| (0..4).map(move |i| x.motor_commands.map(|m| m[i]))),
        );
    } else {
        out.push_str("null");
    }
    out.push_str(",\"cam\":");
    array(
        out,
        s.iter()
            .filter_map(|x| x.camera_fix_m.map(|c| (x.time_s, c)))
            .flat_map(|(t, c)| [Some(t), Some(c[0]), Some(c[1]), Some(c[2])]),
    );
    out.push('}');
}

/// The replay page as a string: one self-contained HTML document (inline script and style, a
/// content security policy of `default-src 'none'`, no network access) that plays `flights`
/// overlaid in 3D. See [`write_html`] for what it shows and how to drive it.
///
/// # Errors
/// [`ReplayError::NoFlights`], [`ReplayError::TooManyFlights`], [`ReplayError::InvalidLog`]
/// (naming the flight and the sample), or [`ReplayError::InvalidOption`].
///
/// # Example
/// ```
/// use quad_sim::replay::{html_string, FlightLog, FlightSample, ReplayOptions};
/// let mut log = FlightLog::new("hover");
/// log.push(FlightSample::new(0.0, [0.0, 0.0, 1.0], [0.0; 3])).unwrap();
/// log.push(FlightSample::new(1.0, [0.0, 0.0, 1.0], [0.0; 3])).unwrap();
/// let html = html_string(&[&log], &ReplayOptions::default()).unwrap();
/// assert!(html.starts_with("<!DOCTYPE html>"));
/// assert!(html.contains("default-src 'none'"));
/// assert!(!html.contains("http://") && !html.contains("https://"));
/// ```
pub fn html_string(flights: &[&FlightLog], options: &ReplayOptions) -> Result<String, ReplayError> {
    let camera = check(flights, options)?;
    let mut data =
        String::with_capacity(64 + flights.iter().map(|f| f.samples.len() * 160).sum::<usize>());
    data.push_str("{\"title\":");
    json_string(&mut data, &options.title);
    data.push_str(",\"camera\":{\"target\":");
    array(&mut data, camera.target_m.map(Some));
    data.push_str(",\"az\":");
    num(&mut data, camera.azimuth_rad);
    data.push_str(",\"el\":");
    num(&mut data, camera.elevation_rad);
    data.push_str(",\"dist\":");
    num(&mut data, camera.distance_m);
    data.push_str(",\"fov\":");
    num(&mut data, camera.fov_y_rad);
    data.push_str("},\"arm\":");
    num(&mut data, options.arm_length_m);
    data.push_str(",\"rotor\":");
    num(&mut data, options.rotor_radius_m);
    let g = grid_extent(flights);
    let _ = write!(data, ",\"grid\":[{},{},{},{}]", g[0], g[1], g[2], g[3]);
    data.push_str(",\"colors\":[");
    for (i, c) in FLIGHT_COLORS.iter().enumerate() {
        if i > 0 {
            data.push(',');
        }
        let _ = write!(data, "[{},{},{}]", c[0], c[1], c[2]);
    }
    data.push_str("],\"flights\":[");
    for (i, f) in flights.iter().enumerate() {
        if i > 0 {
            data.push(',');
        }
        flight_json(&mut data, f);
    }
    data.push_str("]}");

    let title = html_escape(&options.title);
    let mut html = String::with_capacity(data.len() + PLAYER_JS.len() + 4096);
    let _ = write!(
        html,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="{CONTENT_SECURITY_POLICY}">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="quad_sim::replay {version}">
<title>{title}</title>
<style>
{PLAYER_CSS}</style>
</head>
<body data-errors="0">
<canvas id="view"></canvas>
<div id="hud"><div id="title">{title}</div><div id="legend"></div><div id="help">drag: orbit, wheel: zoom, double-click: reset view, space: play/pause, arrows: step</div></div>
<div id="controls"><button id="play" type="button">Pause</button><input id="slider" type="range" aria-label="time"><span id="time"></span><label>speed <select id="speed"><option value="0.25">0.25x</option><option value="0.5">0.5x</option><option value="1">1x</option><option value="2">2x</option><option value="4">4x</option></select></label><label><input id="loop" type="checkbox" checked> loop</label><button id="reset" type="button">reset view</button></div>
<pre id="errors" hidden></pre>
<div id="state" hidden></div>
<script>
{ERROR_JS}
</script>
<script type="application/json" id="flight-data">{data}</script>
<script>
{PLAYER_JS}</script>
</body>
</html>
"#,
        version = env!("CARGO_PKG_VERSION"),
    );
    Ok(html)
}

/// Writes the replay page of `flights` (see [`html_string`]) to `path`, creating parent
/// directories.
///
/// The page plays the flights overlaid in 3D, each in its own colour ([`FLIGHT_COLORS`]): the
/// drone body with its four rotors (front arms, front rotor rims and the nose in red; rotor fill
/// by motor command, steel blue at 0 through amber to red at 1, grey without commands), its
/// attitude, its trail up to now (the whole path faint), the reference path dashed with a ring
/// at the current reference, camera fixes up to now as dots, a shadow and drop line, and the
/// floor grid with metre labels and the earth axes (x red, y green, z blue). Controls:
/// play/pause, speed, a time slider, loop; drag to orbit, wheel to zoom, double-click to reset.
///
/// The URL hash sets the opening state: `#t=4.5&paused=1&speed=2&az=-120&el=30&dist=6&fov=45&target=0,0,1`
/// (time in s, angles in degrees, distances in m). The element `#state` carries the playback
/// state for scripts and tests: `data-ready="1"` once drawn, `data-t`, `data-playing`,
/// `data-width`/`data-height` (CSS px), and `data-drone-x`/`data-drone-y`, the projected screen
/// position (CSS px from the top-left) of flight 0's centre, and `data-drone-nose-x`/`-y`, of
/// the tip of its nose (body point `[0.18, 0, 0]` m); `data-drone1-x` ... for the other flights.
/// Script errors and blocked loads are counted in `<body data-errors>`.
///
/// # Errors
/// As [`html_string`], plus [`ReplayError::Io`].
pub fn write_html(
    path: impl AsRef<Path>,
    flights: &[&FlightLog],
    options: &ReplayOptions,
) -> Result<(), ReplayError> {
    let html = html_string(flights, options)?;
    let path = path.as_ref();
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, html)?;
    Ok(())
}
