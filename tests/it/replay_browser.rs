//! The replay page in a real browser: headless Chromium (Debian's `chromium` package) loads the
//! generated HTML from a file, and the tests read back its DOM, its console, its network log and
//! a screenshot.
//!
//! Without Chromium these tests print a message and pass, unless the environment variable `CI` is
//! set: then a missing browser is a failure (CI installs it with `.ci/chromium.sh`). Set
//! `CHROMIUM=/path/to/chrome` to use another binary.

use core::time::Duration;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use quad_sim::replay::{FlightLog, FlightSample, ReplayOptions, html_string, write_html};

/// Window size of every run, CSS px (device pixel ratio 1 in headless mode).
const W: usize = 800;
const H: usize = 600;

/// The camera of the tests, in the page's URL-hash syntax, and the same numbers for the test's
/// own projection below.
const CAMERA_HASH: &str = "target=2,0.5,0.8&az=-90&el=35&dist=4&fov=50";
const TARGET: [f64; 3] = [2.0, 0.5, 0.8];
const AZ_DEG: f64 = -90.0;
const EL_DEG: f64 = 35.0;
const DIST_M: f64 = 4.0;
const FOV_DEG: f64 = 50.0;

/// Body fill of flight 0 and flight 1 (quad_sim::replay::FLIGHT_COLORS, written out again here so a
/// change of palette is a deliberate edit in two places).
const BLUE: [u8; 3] = [0, 90, 230];
const ORANGE: [u8; 3] = [230, 100, 0];

/// The test's own pinhole projection of the documented orbit camera (written from the docs of
/// `quad_sim::replay::OrbitCamera`, not by calling it): eye on a sphere around the target, looking
/// at it, earth z up on screen.
fn expected_pixel(p: [f64; 3], w: f64, h: f64) -> [f64; 2] {
    let (az, el, fov) = (
        AZ_DEG.to_radians(),
        EL_DEG.to_radians(),
        FOV_DEG.to_radians(),
    );
    let eye = [
        TARGET[0] + DIST_M * el.cos() * az.cos(),
        TARGET[1] + DIST_M * el.cos() * az.sin(),
        TARGET[2] + DIST_M * el.sin(),
    ];
    // Forward is -(eye - target)/dist; right = forward x z (horizontal); up = right x forward.
    let f = [
        (TARGET[0] - eye[0]) / DIST_M,
        (TARGET[1] - eye[1]) / DIST_M,
        (TARGET[2] - eye[2]) / DIST_M,
    ];
    let rn = (f[0] * f[0] + f[1] * f[1]).sqrt();
    let r = [f[1] / rn, -f[0] / rn, 0.0];
    let u = [
        r[1] * f[2] - r[2] * f[1],
        r[2] * f[0] - r[0] * f[2],
        r[0] * f[1] - r[1] * f[0],
    ];
    let v = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
    let d = |a: [f64; 3]| a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
    let focal = 0.5 * h / (0.5 * fov).tan();
    [0.5 * w + focal * d(r) / d(f), 0.5 * h - focal * d(u) / d(f)]
}

/// Flight 0 flies along +x at 0.5 m/s, 1 m up, pitched and slowly yawing; flight 1 is the same
/// 1 m to the left (+y) and 0.5 m higher. 8 s at 20 Hz.
fn flights() -> (FlightLog, FlightLog) {
    let mut a = FlightLog::new("line");
    let mut b = FlightLog::new("line, offset");
    for k in 0..=160 {
        let t = f64::from(k) * 0.05;
        let mut s = FlightSample::new(t, [0.5 * t, 0.0, 1.0], [0.0, 0.1, 0.2 * t]);
        s.motor_commands = Some([0.2, 0.4, 0.6, 0.8]);
        s.reference_m = Some([0.5 * t + 0.1, 0.0, 1.0]);
        if k % 4 == 0 {
            s.camera_fix_m = Some([0.5 * t, 0.02, 1.0]);
        }
        a.push(s).unwrap();
        b.push(FlightSample::new(t, [0.5 * t, 1.0, 1.5], [0.05, 0.0, 0.0]))
            .unwrap();
    }
    (a, b)
}

/// Earth-frame tip of the drawn nose (body point [0.18, 0, 0] m) of flight 0 at time `t`:
/// `p + R x` with `R = Rz(yaw) Ry(pitch) Rx(roll)` (thesis eq. 2.6), whose first column is
/// `(cos yaw cos pitch, sin yaw cos pitch, -sin pitch)` (positive pitch: nose down).
fn nose(t: f64) -> [f64; 3] {
    let (pitch, yaw) = (0.1f64, 0.2 * t);
    let p = position(0, t);
    let l = 0.18;
    [
        p[0] + l * yaw.cos() * pitch.cos(),
        p[1] + l * yaw.sin() * pitch.cos(),
        p[2] - l * pitch.sin(),
    ]
}

/// Position of flight `0` or `1` at time `t` (the flights above are linear in t).
fn position(flight: usize, t: f64) -> [f64; 3] {
    if flight == 0 {
        [0.5 * t, 0.0, 1.0]
    } else {
        [0.5 * t, 1.0, 1.5]
    }
}

fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser", "google-chrome"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// The browser, or `None` (and a message) when the test must be skipped.
fn browser_or_skip(test: &str) -> Option<PathBuf> {
    match chromium() {
        Some(p) => Some(p),
        None if std::env::var_os("CI").is_some() => {
            panic!("{test}: chromium is not installed, and CI is set (run .ci/chromium.sh)")
        }
        None => {
            // Straight to stderr, past the test harness's output capture, so the skip is seen.
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "{test}: SKIPPED: chromium is not installed (apt-get install chromium)"
            );
            None
        }
    }
}

/// A fresh scratch directory for one browser run.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quad-replay-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

struct Run {
    stdout: String,
    stderr: String,
}

/// Runs headless Chromium on `page#hash` with the flags the issue asks for plus `extra`, in a
/// new profile directory, and waits (at most 90 s) for it to exit.
fn run_chromium(browser: &Path, dir: &Path, page: &Path, hash: &str, extra: &[String]) -> Run {
    let profile = dir.join("profile");
    let url = format!("file://{}#{hash}", page.display());
    let mut cmd = Command::new(browser);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        "--enable-logging=stderr",
        "--v=0",
        // Let the page load, run its scripts and draw before the DOM or picture is taken.
        "--virtual-time-budget=2000",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .arg(format!("--window-size={W},{H}"))
    .args(extra)
    .arg(&url)
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("chromium starts");
    // Read both pipes on threads so a chatty browser cannot block on a full pipe.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(90) {
            child.kill().ok();
            child.wait().ok();
            panic!("chromium did not finish within 90 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Run {
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
    }
}

/// The page's console messages, as Chromium logs them with `--enable-logging=stderr`.
fn console_lines(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.contains(":CONSOLE")).collect()
}

/// The value of attribute `name` on the `#state` element in a dumped DOM.
fn state_attr(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("id=\"state\"")?;
    let tag_end = start + dom[start..].find('>')?;
    let tag = &dom[start..tag_end];
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = i + tag[i..].find('"')?;
    Some(tag[i..j].to_owned())
}

fn body_attr(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("<body")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(tag[i..i + tag[i..].find('"')?].to_owned())
}

/// An RGB screenshot.
struct Shot {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

fn screenshot(browser: &Path, dir: &Path, page: &Path, hash: &str, name: &str) -> Shot {
    let png_path = dir.join(format!("{name}.png"));
    let run = run_chromium(
        browser,
        dir,
        page,
        hash,
        &[format!("--screenshot={}", png_path.display())],
    );
    let bytes = std::fs::read(&png_path).unwrap_or_else(|e| {
        panic!(
            "no screenshot at {} ({e}); stderr:\n{}",
            png_path.display(),
            run.stderr
        )
    });
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected screenshot colour type {other:?}"),
    };
    let (width, height) = (info.width as usize, info.height as usize);
    let rgb = buf[..width * height * channels]
        .chunks(channels)
        .flat_map(|px| [px[0], px[1], px[2]])
        .collect();
    Shot { width, height, rgb }
}

impl Shot {
    /// Pixels within `tol` of `color` in every channel, inside the square of half-size `half`
    /// around `centre`: (count, centroid). Pixel (i, j) covers [i, i+1) x [j, j+1): its centre
    /// is at +0.5.
    fn blob(&self, color: [u8; 3], centre: [f64; 2], half: f64, tol: u8) -> (usize, [f64; 2]) {
        let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
        for y in 0..self.height {
            for x in 0..self.width {
                let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
                if (fx - centre[0]).abs() > half || (fy - centre[1]).abs() > half {
                    continue;
                }
                let px = &self.rgb[3 * (y * self.width + x)..][..3];
                if (0..3).all(|i| px[i].abs_diff(color[i]) <= tol) {
                    n += 1;
                    sx += fx;
                    sy += fy;
                }
            }
        }
        let c = if n > 0 {
            [sx / n as f64, sy / n as f64]
        } else {
            [f64::NAN; 2]
        };
        (n, c)
    }
}

fn write_page(dir: &Path) -> PathBuf {
    let (a, b) = flights();
    let page = dir.join("replay.html");
    write_html(&page, &[&a, &b], &ReplayOptions::default()).unwrap();
    page
}

#[test]
fn page_loads_without_console_errors() {
    let Some(browser) = browser_or_skip("page_loads_without_console_errors") else {
        return;
    };
    let dir = scratch("console");
    let page = write_page(&dir);
    let run = run_chromium(
        &browser,
        &dir,
        &page,
        "t=3&paused=1",
        &["--dump-dom".into()],
    );
    let dom = &run.stdout;
    assert_eq!(
        state_attr(dom, "data-ready").as_deref(),
        Some("1"),
        "the player did not finish drawing; stderr:\n{}",
        run.stderr
    );
    assert_eq!(
        body_attr(dom, "data-errors").as_deref(),
        Some("0"),
        "errors recorded in the page"
    );
    let console = console_lines(&run.stderr);
    assert!(console.is_empty(), "console messages: {console:#?}");
    // The hash was applied: paused at t = 3 s.
    assert_eq!(state_attr(dom, "data-t").as_deref(), Some("3"));
    assert_eq!(state_attr(dom, "data-playing").as_deref(), Some("0"));

    // Opened without `paused`, the player plays. (Whether the clock then advances is not
    // asserted: headless Chromium produces animation frames on a real-time schedule that a
    // loaded machine can starve within the virtual-time budget, so such a check would be
    // flaky; scrubbing, below, renders synchronously and is checked.)
    let run = run_chromium(&browser, &dir, &page, "speed=2", &["--dump-dom".into()]);
    assert_eq!(
        state_attr(&run.stdout, "data-playing").as_deref(),
        Some("1")
    );

    // The same detectors do see errors: a page with a script error, a console.error and a load
    // blocked by the content security policy.
    let bad = dir.join("bad.html");
    std::fs::write(
        &bad,
        html_string(&[&flights().0], &ReplayOptions::default())
            .unwrap()
            .replace(
                "<pre id=\"errors\"",
                "<img src=\"http://127.0.0.1:9/x.png\"><pre id=\"errors\"",
            )
            .replace(
                "'use strict';\n  const D =",
                "'use strict';\n  console.error('boom'); noSuchFunction();\n  const D =",
            ),
    )
    .unwrap();
    let run = run_chromium(&browser, &dir, &bad, "", &["--dump-dom".into()]);
    let console = console_lines(&run.stderr);
    assert!(
        console.len() >= 3,
        "expected 3 console errors, saw {console:#?}"
    );
    let errors: usize = body_attr(&run.stdout, "data-errors")
        .unwrap()
        .parse()
        .unwrap();
    assert!(errors >= 3, "the page recorded {errors} errors");
    assert_eq!(state_attr(&run.stdout, "data-ready"), None);
    // Kept on failure (for a look at the files), removed on success.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn drone_is_drawn_where_the_trajectory_says() {
    let Some(browser) = browser_or_skip("drone_is_drawn_where_the_trajectory_says") else {
        return;
    };
    let dir = scratch("position");
    let page = write_page(&dir);
    let t = 2.5;
    let hash = format!("t={t}&paused=1&{CAMERA_HASH}");

    // The DOM reports the projected position the documented camera gives (to 0.01 px rounding
    // of the attribute plus float noise: 0.05 px).
    // (In --dump-dom mode Chromium's viewport is not the window size: the page reports the size
    // it drew at.)
    let run = run_chromium(&browser, &dir, &page, &hash, &["--dump-dom".into()]);
    let size = |k| -> f64 { state_attr(&run.stdout, k).unwrap().parse().unwrap() };
    let (w, h) = (size("data-width"), size("data-height"));
    assert!(w > 100.0 && h > 100.0, "viewport {w} x {h}");
    let points = [
        ("data-drone", position(0, t)),
        ("data-drone1", position(1, t)),
        // The nose shows the attitude: yaw 0.5 rad turns it toward +y, pitch 0.1 rad dips it.
        ("data-drone-nose", nose(t)),
    ];
    for (key, point) in points {
        let want = expected_pixel(point, w, h);
        let x: f64 = state_attr(&run.stdout, &format!("{key}-x"))
            .unwrap()
            .parse()
            .unwrap();
        let y: f64 = state_attr(&run.stdout, &format!("{key}-y"))
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (x - want[0]).abs() < 0.05 && (y - want[1]).abs() < 0.05,
            "{key}: DOM says ({x}, {y}), the trajectory and camera say {want:?}"
        );
    }

    // The picture: the body of each drone (its flight colour, a 0.12 m square, about 20 px
    // across at this distance) is centred on that point. Tolerance 1 px (measured: 0.1-0.2 px):
    // anti-aliased edges and the nose line at the front edge move the centroid a little, while
    // 0.05 s of flight (2.5 cm) already moves the drone 3 px.
    let shot = screenshot(&browser, &dir, &page, &hash, "at");
    assert_eq!((shot.width, shot.height), (W, H));
    for (flight, color) in [(0, BLUE), (1, ORANGE)] {
        let want = expected_pixel(position(flight, t), W as f64, H as f64);
        let (n, c) = shot.blob(color, want, 40.0, 8);
        assert!(
            n >= 30,
            "flight {flight}: only {n} body pixels near {want:?}"
        );
        let err = ((c[0] - want[0]).powi(2) + (c[1] - want[1]).powi(2)).sqrt();
        eprintln!("flight {flight}: {n} body pixels centred {err:.2} px from the expected point");
        assert!(
            err < 1.0,
            "flight {flight}: body centred at {c:?}, expected {want:?} ({err:.2} px off)"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scrubbing_changes_the_picture() {
    let Some(browser) = browser_or_skip("scrubbing_changes_the_picture") else {
        return;
    };
    let dir = scratch("scrub");
    let page = write_page(&dir);
    let early = screenshot(
        &browser,
        &dir,
        &page,
        &format!("t=1&paused=1&{CAMERA_HASH}"),
        "early",
    );
    let late = screenshot(
        &browser,
        &dir,
        &page,
        &format!("t=6&paused=1&{CAMERA_HASH}"),
        "late",
    );
    let changed = early
        .rgb
        .chunks(3)
        .zip(late.rgb.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    // Drone, trail, fixes, readout and slider all move: thousands of pixels, not a few.
    assert!(
        changed > 2000,
        "only {changed} pixels changed between t = 1 s and t = 6 s"
    );
    // And the drone itself moved: its body is at the new place and gone from the old one.
    let at = |t| expected_pixel(position(0, t), W as f64, H as f64);
    let (old, new) = (at(1.0), at(6.0));
    assert!(late.blob(BLUE, new, 20.0, 8).0 >= 30);
    assert_eq!(late.blob(BLUE, old, 20.0, 8).0, 0);
    assert!(early.blob(BLUE, old, 20.0, 8).0 >= 30);

    // Scrubbing with the time slider itself (the control a user drags), not the URL hash: the
    // page opens paused at t = 1 s, a script moves the slider to 6 s and fires its `input`
    // event, as a drag does. The picture must then be the t = 6 s one.
    let scrubbed = dir.join("scrubbed.html");
    std::fs::write(
        &scrubbed,
        std::fs::read_to_string(&page).unwrap().replace(
            "</body>",
            "<script>(function () { const s = document.getElementById('slider'); \
             s.value = '6'; s.dispatchEvent(new Event('input')); })();</script>\n</body>",
        ),
    )
    .unwrap();
    let hash = format!("t=1&paused=1&{CAMERA_HASH}");
    let run = run_chromium(&browser, &dir, &scrubbed, &hash, &["--dump-dom".into()]);
    assert_eq!(state_attr(&run.stdout, "data-t").as_deref(), Some("6"));
    assert_eq!(body_attr(&run.stdout, "data-errors").as_deref(), Some("0"));
    let shot = screenshot(&browser, &dir, &scrubbed, &hash, "scrubbed");
    assert!(
        shot.blob(BLUE, new, 20.0, 8).0 >= 30,
        "slider: drone not at t = 6 s"
    );
    assert_eq!(
        shot.blob(BLUE, old, 20.0, 8).0,
        0,
        "slider: drone still at t = 1 s"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Requests the page itself started, from a Chromium net log: URL requests whose initiator is a
/// page origin (a `file://` page has the opaque origin "null"); Chromium's own background
/// requests carry "not an origin".
fn page_requests(net_log: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(net_log).expect("net log written");
    let log: serde_json::Value = serde_json::from_str(&text).expect("net log is JSON");
    let start_job = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
        .as_i64()
        .expect("event type id");
    log["events"]
        .as_array()
        .expect("events")
        .iter()
        .filter(|e| e["type"].as_i64() == Some(start_job))
        .filter(|e| e["params"]["initiator"].as_str() != Some("not an origin"))
        .filter_map(|e| e["params"]["url"].as_str().map(str::to_owned))
        .collect()
}

#[test]
fn page_makes_no_network_request() {
    // Static: everything is inline, nothing names a remote resource, and the content security
    // policy forbids every load.
    let (a, b) = flights();
    let html = html_string(&[&a, &b], &ReplayOptions::default()).unwrap();
    assert!(
        html.contains("<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none';")
    );
    for needle in [
        "http:",
        "https:",
        "ws://",
        "wss://",
        "ftp:",
        "//cdn",
        "<link",
        "<img",
        "<iframe",
        " src=",
        " href=",
        "@import",
        "url(",
        "fetch(",
        "XMLHttpRequest",
        "WebSocket",
        "EventSource",
        "import(",
        "sendBeacon",
        "navigator.serviceWorker",
    ] {
        assert!(!html.contains(needle), "the page contains `{needle}`");
    }

    let Some(browser) = browser_or_skip("page_makes_no_network_request") else {
        return;
    };
    let dir = scratch("network");
    let page = dir.join("replay.html");
    std::fs::write(&page, &html).unwrap();
    let log = dir.join("net.json");
    let run = run_chromium(
        &browser,
        &dir,
        &page,
        "t=2",
        &[
            format!("--log-net-log={}", log.display()),
            "--dump-dom".into(),
        ],
    );
    assert_eq!(state_attr(&run.stdout, "data-ready").as_deref(), Some("1"));
    let requests = page_requests(&log);
    assert!(requests.is_empty(), "the page requested {requests:?}");

    // The detector works: the same page without its policy and with two remote loads added.
    let leaky = dir.join("leaky.html");
    std::fs::write(
        &leaky,
        html.replace("<meta http-equiv=\"Content-Security-Policy\"", "<meta name=\"x\"")
            .replace(
                "<pre id=\"errors\"",
                "<img src=\"http://127.0.0.1:9/x.png\"><pre id=\"errors\"",
            )
            .replace("'use strict';\n  const D =", "'use strict';\n  fetch('http://127.0.0.1:9/y.json').catch(function () {});\n  const D ="),
    )
    .unwrap();
    let log = dir.join("leaky.json");
    run_chromium(
        &browser,
        &dir,
        &leaky,
        "",
        &[
            format!("--log-net-log={}", log.display()),
            "--dump-dom".into(),
        ],
    );
    let requests = page_requests(&log);
    assert!(
        requests.iter().any(|u| u.ends_with("/x.png"))
            && requests.iter().any(|u| u.ends_with("/y.json")),
        "the net log check missed the leaky page's requests: {requests:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
