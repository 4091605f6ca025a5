//! A small software rasterizer into an indexed (palette) image, and the replay scene drawn with
//! it: the same picture as the HTML player's, without anti-aliasing or transparency (blends
//! with the background are precomputed palette entries).

use super::scene::{
    FLIGHT_COLORS, OrbitCamera, Projection, ReplayOptions, body_to_earth, grid_extent, rotor_color,
    rotor_direction,
};
use super::{FlightLog, FlightSample};

/// Palette indices of the scene's colours.
pub(crate) mod ink {
    pub(crate) const BACKGROUND: u8 = 0;
    pub(crate) const GRID: u8 = 1;
    pub(crate) const GRID_AXIS: u8 = 2;
    pub(crate) const LABEL: u8 = 3;
    pub(crate) const AXIS: [u8; 3] = [4, 5, 6];
    pub(crate) const FRONT: u8 = 7;
    pub(crate) const REAR: u8 = 8;
    pub(crate) const SHADOW: u8 = 9;
    pub(crate) const DROP: u8 = 10;
    pub(crate) const ROTOR_NO_COMMAND: u8 = 11;
    pub(crate) const TEXT: u8 = 12;
    /// Per flight `i`: `FLIGHT + 5 i + k`, k = body, trail, faint path, fix, reference.
    pub(crate) const FLIGHT: u8 = 16;
    /// Rotor command ramp: `ROTOR + round(16 c)`.
    pub(crate) const ROTOR: u8 = 40;
    pub(crate) const ROTOR_LEVELS: u8 = 16;
}

const BG: [u8; 3] = [247, 247, 244];

fn blend(c: [u8; 3], over: [u8; 3], alpha: f64) -> [u8; 3] {
    core::array::from_fn(|i| {
        (f64::from(over[i]) + (f64::from(c[i]) - f64::from(over[i])) * alpha).round() as u8
    })
}

/// The 256-entry RGB palette (768 bytes) matching [`ink`].
pub(crate) fn palette() -> Vec<u8> {
    let mut p = vec![[0u8; 3]; 256];
    p[ink::BACKGROUND as usize] = BG;
    p[ink::GRID as usize] = [216, 216, 216];
    p[ink::GRID_AXIS as usize] = [160, 160, 160];
    p[ink::LABEL as usize] = [112, 112, 112];
    p[ink::AXIS[0] as usize] = [192, 48, 48];
    p[ink::AXIS[1] as usize] = [48, 160, 48];
    p[ink::AXIS[2] as usize] = [48, 80, 192];
    p[ink::FRONT as usize] = [214, 39, 40];
    p[ink::REAR as usize] = [64, 64, 64];
    p[ink::SHADOW as usize] = blend([0, 0, 0], BG, 0.10);
    p[ink::DROP as usize] = blend([80, 80, 80], BG, 0.5);
    p[ink::ROTOR_NO_COMMAND as usize] = blend([200, 200, 200], BG, 0.85);
    p[ink::TEXT as usize] = [34, 34, 34];
    for (i, c) in FLIGHT_COLORS.iter().enumerate() {
        let base = ink::FLIGHT as usize + 5 * i;
        p[base] = *c;
        p[base + 1] = blend(*c, BG, 0.6);
        p[base + 2] = blend(*c, BG, 0.15);
        p[base + 3] = blend(blend([255, 255, 255], *c, 0.35), BG, 0.85);
        p[base + 4] = blend(blend([90, 90, 90], *c, 0.6), BG, 0.9);
    }
    for k in 0..=ink::ROTOR_LEVELS {
        let c = rotor_color(f64::from(k) / f64::from(ink::ROTOR_LEVELS));
        p[(ink::ROTOR + k) as usize] = blend(c, BG, 0.85);
    }
    p.into_iter().flatten().collect()
}

/// An indexed image, row-major, pixel (0, 0) top-left.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Canvas {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) pixels: Vec<u8>,
}

impl Canvas {
    pub(crate) fn new(width: usize, height: usize, fill: u8) -> Self {
        Self {
            width,
            height,
            pixels: vec![fill; width * height],
        }
    }

    fn set(&mut self, x: i64, y: i64, ink: u8) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = ink;
        }
    }

    /// A filled disc of radius `r` px centred on `(cx, cy)` (pixel centres at +0.5).
    fn disc(&mut self, cx: f64, cy: f64, r: f64, ink: u8) {
        if !(cx.is_finite() && cy.is_finite()) {
            return;
        }
        let r = r.max(0.5);
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.set(x, y, ink);
                }
            }
        }
    }

    /// A line `width` px wide, solid or dashed (`dash = (on px, off px)`).
    fn line(&mut self, a: [f64; 2], b: [f64; 2], width: f64, ink: u8, dash: Option<(f64, f64)>) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        // Far off-screen segments (a point just past the near plane) are not worth stepping.
        if !len.is_finite() || len > 1e5 {
            return;
        }
        let steps = (len * 2.0).ceil().max(1.0) as usize;
        let r = 0.5 * width;
        for k in 0..=steps {
            let s = k as f64 / steps as f64;
            if let Some((on, off)) = dash
                && (s * len) % (on + off) > on
            {
                continue;
            }
            let (x, y) = (a[0] + dx * s, a[1] + dy * s);
            if r <= 0.75 {
                self.set(x.floor() as i64, y.floor() as i64, ink);
            } else {
                self.disc(x, y, r, ink);
            }
        }
    }

    /// A filled polygon (even-odd rule, sampled at pixel centres).
    fn polygon(&mut self, pts: &[[f64; 2]], ink: u8) {
        if pts.len() < 3 || pts.iter().any(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return;
        }
        let ymin = pts
            .iter()
            .map(|p| p[1])
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        let ymax = pts
            .iter()
            .map(|p| p[1])
            .fold(f64::NEG_INFINITY, f64::max)
            .min(self.height as f64);
        let mut xs = Vec::new();
        let mut y = ymin.floor() as i64;
        while (y as f64) < ymax {
            let yc = y as f64 + 0.5;
            xs.clear();
            for i in 0..pts.len() {
                let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
                if (p[1] <= yc) != (q[1] <= yc) {
                    xs.push(p[0] + (yc - p[1]) / (q[1] - p[1]) * (q[0] - p[0]));
                }
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks(2) {
                if let [x0, x1] = pair {
                    let start = (x0 - 0.5).ceil().max(0.0) as i64;
                    let end = (x1 - 0.5).floor().min(self.width as f64) as i64;
                    for x in start..=end {
                        self.set(x, y, ink);
                    }
                }
            }
            y += 1;
        }
    }

    /// Text in a 3x5 pixel font scaled by `scale`, top-left at `(x, y)`; characters other than
    /// digits, `.`, `-`, `=`, `m`, `s`, `t`, `x`, `y`, `z` and space are left blank.
    fn text(&mut self, x: f64, y: f64, text: &str, scale: i64, ink: u8) {
        let mut cx = x.round() as i64;
        let cy = y.round() as i64;
        for ch in text.chars() {
            let rows = glyph(ch);
            for (ry, bits) in rows.iter().enumerate() {
                for rx in 0..3 {
                    if bits >> (2 - rx) & 1 == 1 {
                        for sy in 0..scale {
                            for sx in 0..scale {
                                self.set(cx + rx * scale + sx, cy + ry as i64 * scale + sy, ink);
                            }
                        }
                    }
                }
            }
            cx += 4 * scale;
        }
    }
}

/// 3x5 glyphs, one row of 3 bits per entry (MSB = left).
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '=' => [0, 7, 0, 7, 0],
        'm' => [0, 0, 7, 7, 5],
        's' => [0, 3, 6, 1, 6],
        't' => [2, 7, 2, 2, 1],
        'x' => [0, 5, 2, 2, 5],
        'y' => [0, 5, 7, 1, 6],
        'z' => [0, 7, 1, 2, 7],
        _ => [0; 5],
    }
}

/// Projects with the frame's size.
struct View {
    projection: Projection,
}

impl View {
    fn p(&self, p: [f64; 3]) -> Option<[f64; 3]> {
        self.projection.project_with_depth(p)
    }
    fn p2(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        self.projection.project(p)
    }
}

fn path(
    c: &mut Canvas,
    v: &View,
    pts: &[Option<[f64; 3]>],
    width: f64,
    ink: u8,
    dash: Option<(f64, f64)>,
) {
    let mut prev: Option<[f64; 2]> = None;
    for p in pts {
        let q = p.and_then(|p| v.p2(p));
        if let (Some(a), Some(b)) = (prev, q) {
            c.line(a, b, width, ink, dash);
        }
        prev = q;
    }
}

fn polygon3(c: &mut Canvas, v: &View, pts: &[[f64; 3]], ink: u8) {
    let q: Option<Vec<[f64; 2]>> = pts.iter().map(|p| v.p2(*p)).collect();
    if let Some(q) = q {
        c.polygon(&q, ink);
    }
}

fn outline3(c: &mut Canvas, v: &View, pts: &[[f64; 3]], width: f64, ink: u8) {
    let mut closed: Vec<Option<[f64; 3]>> = pts.iter().copied().map(Some).collect();
    closed.push(pts.first().copied());
    path(c, v, &closed, width, ink, None);
}

fn circle(centre: [f64; 3], radius: f64, att: Option<[f64; 3]>, n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|k| {
            let a = core::f64::consts::TAU * k as f64 / n as f64;
            let b = [radius * a.cos(), radius * a.sin(), 0.0];
            let e = att.map_or(b, |att| body_to_earth(att, b));
            [centre[0] + e[0], centre[1] + e[1], centre[2] + e[2]]
        })
        .collect()
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Half the side of the drawn square body, m (the player's `BODY_HALF`).
pub(crate) const BODY_HALF_M: f64 = 0.06;

/// Draws the drone of flight `i` in state `s`; returns its centre's pixel position.
fn drone(
    c: &mut Canvas,
    v: &View,
    i: usize,
    s: &FlightSample,
    opt: &ReplayOptions,
) -> Option<[f64; 2]> {
    let centre = v.p(s.position_m)?;
    let to_earth = |b: [f64; 3]| add(s.position_m, body_to_earth(s.attitude_rad, b));
    let arm = opt.arm_length_m;
    let mut parts: Vec<(usize, f64)> = (0..4)
        .map(|k| {
            let d = rotor_direction(k);
            let hub = to_earth([arm * d[0], arm * d[1], 0.0]);
            (k, v.p(hub).map_or(centre[2], |q| q[2]))
        })
        .collect();
    parts.sort_by(|a, b| b.1.total_cmp(&a.1));
    let rotor = |c: &mut Canvas, k: usize| {
        let d = rotor_direction(k);
        let rim = if k < 2 { ink::FRONT } else { ink::REAR };
        let a0 = BODY_HALF_M * core::f64::consts::SQRT_2;
        let start = to_earth([a0 * d[0], a0 * d[1], 0.0]);
        path(
            c,
            v,
            &[Some(start), Some(to_earth([arm * d[0], arm * d[1], 0.0]))],
            3.0,
            rim,
            None,
        );
        let hub = to_earth([arm * d[0], arm * d[1], 0.015]);
        let disc = circle(hub, opt.rotor_radius_m, Some(s.attitude_rad), 20);
        let fill = match s.motor_commands {
            Some(m) => {
                let level = (m[k].clamp(0.0, 1.0) * f64::from(ink::ROTOR_LEVELS)).round() as u8;
                ink::ROTOR + level
            }
            None => ink::ROTOR_NO_COMMAND,
        };
        polygon3(c, v, &disc, fill);
        outline3(c, v, &disc, 1.5, rim);
    };
    for &(k, d) in &parts {
        if d > centre[2] {
            rotor(c, k);
        }
    }
    let h = BODY_HALF_M;
    let body: Vec<[f64; 3]> = [[h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0], [-h, h, 0.0]]
        .into_iter()
        .map(to_earth)
        .collect();
    polygon3(c, v, &body, ink::FLIGHT + 5 * i as u8);
    path(
        c,
        v,
        &[
            Some(to_earth([h, 0.0, 0.0])),
            Some(to_earth([h + 0.12, 0.0, 0.0])),
        ],
        3.0,
        ink::FRONT,
        None,
    );
    for &(k, d) in &parts {
        if d <= centre[2] {
            rotor(c, k);
        }
    }
    Some([centre[0], centre[1]])
}

/// Renders the scene at time `t_s` into a `width x height` indexed image (palette from
/// [`palette`]); the same layers in the same order as the HTML player.
pub(crate) fn render(
    flights: &[&FlightLog],
    camera: &OrbitCamera,
    opt: &ReplayOptions,
    t_s: f64,
    width: usize,
    height: usize,
) -> Canvas {
    let mut c = Canvas::new(width, height, ink::BACKGROUND);
    let v = View {
        projection: camera.projection(width as f64, height as f64),
    };
    let g = grid_extent(flights);
    let (gx0, gx1, gy0, gy1) = (g[0] as f64, g[1] as f64, g[2] as f64, g[3] as f64);
    for x in g[0]..=g[1] {
        let ink = if x == 0 { ink::GRID_AXIS } else { ink::GRID };
        path(
            &mut c,
            &v,
            &[Some([x as f64, gy0, 0.0]), Some([x as f64, gy1, 0.0])],
            1.0,
            ink,
            None,
        );
    }
    for y in g[2]..=g[3] {
        let ink = if y == 0 { ink::GRID_AXIS } else { ink::GRID };
        path(
            &mut c,
            &v,
            &[Some([gx0, y as f64, 0.0]), Some([gx1, y as f64, 0.0])],
            1.0,
            ink,
            None,
        );
    }
    let label = |c: &mut Canvas, p: [f64; 3], s: &str, ink: u8| {
        if let Some([x, y]) = v.p2(p) {
            let w = 4.0 * s.chars().count() as f64 - 1.0;
            c.text(x - 0.5 * w, y - 2.5, s, 1, ink);
        }
    };
    // Metre marks along the two zero lines, as in the player.
    for x in (g[0]..=g[1]).filter(|x| *x != 0) {
        label(&mut c, [x as f64, -0.2, 0.0], &format!("{x}m"), ink::LABEL);
    }
    for y in (g[2]..=g[3]).filter(|y| *y != 0) {
        label(&mut c, [-0.2, y as f64, 0.0], &format!("{y}m"), ink::LABEL);
    }
    label(&mut c, [-0.2, -0.2, 0.0], "0", ink::LABEL);
    for (k, (axis, name)) in [[0.6, 0.0, 0.0], [0.0, 0.6, 0.0], [0.0, 0.0, 0.6]]
        .into_iter()
        .zip(["x", "y", "z"])
        .enumerate()
    {
        path(
            &mut c,
            &v,
            &[Some([0.0; 3]), Some(axis)],
            2.0,
            ink::AXIS[k],
            None,
        );
        label(&mut c, axis.map(|a| a * 1.2), name, ink::AXIS[k]);
    }
    let states: Vec<FlightSample> = flights
        .iter()
        .map(|f| {
            f.state_at(t_s)
                .unwrap_or_else(|| FlightSample::new(t_s, [0.0; 3], [0.0; 3]))
        })
        .collect();
    for (i, (f, s)) in flights.iter().zip(&states).enumerate() {
        let base = ink::FLIGHT + 5 * i as u8;
        let p = s.position_m;
        polygon3(
            &mut c,
            &v,
            &circle(
                [p[0], p[1], 0.0],
                opt.arm_length_m + opt.rotor_radius_m,
                None,
                24,
            ),
            ink::SHADOW,
        );
        path(
            &mut c,
            &v,
            &[Some(p), Some([p[0], p[1], 0.0])],
            1.0,
            ink::DROP,
            Some((3.0, 3.0)),
        );
        let all: Vec<Option<[f64; 3]>> = f.samples.iter().map(|x| Some(x.position_m)).collect();
        path(&mut c, &v, &all, 1.0, base + 2, None);
        if f.samples.iter().any(|x| x.reference_m.is_some()) {
            let r: Vec<Option<[f64; 3]>> = f.samples.iter().map(|x| x.reference_m).collect();
            path(&mut c, &v, &r, 1.5, base + 4, Some((6.0, 4.0)));
            if let Some(q) = s.reference_m.and_then(|r| v.p2(r)) {
                for k in 0..24 {
                    let a = core::f64::consts::TAU * f64::from(k) / 24.0;
                    let b = core::f64::consts::TAU * f64::from(k + 1) / 24.0;
                    c.line(
                        [q[0] + 5.0 * a.cos(), q[1] + 5.0 * a.sin()],
                        [q[0] + 5.0 * b.cos(), q[1] + 5.0 * b.sin()],
                        1.5,
                        base + 4,
                        None,
                    );
                }
            }
        }
        let mut trail: Vec<Option<[f64; 3]>> = f
            .samples
            .iter()
            .take_while(|x| x.time_s <= t_s)
            .map(|x| Some(x.position_m))
            .collect();
        trail.push(Some(p));
        path(&mut c, &v, &trail, 2.0, base + 1, None);
        for x in f.samples.iter().take_while(|x| x.time_s <= t_s) {
            if let Some(q) = x.camera_fix_m.and_then(|p| v.p2(p)) {
                c.disc(q[0], q[1], 2.5, base + 3);
            }
        }
    }
    let mut order: Vec<(usize, f64)> = states
        .iter()
        .enumerate()
        .map(|(i, s)| (i, v.p(s.position_m).map_or(-1.0, |q| q[2])))
        .collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (i, _) in order {
        drone(&mut c, &v, i, &states[i], opt);
    }
    // Time label and flight swatches, top-left.
    c.text(6.0, 6.0, &format!("t = {t_s:.2} s"), 2, ink::TEXT);
    for i in 0..flights.len() {
        let y = 22.0 + 10.0 * i as f64;
        c.polygon(
            &[[6.0, y], [20.0, y], [20.0, y + 6.0], [6.0, y + 6.0]],
            ink::FLIGHT + 5 * i as u8 + 1,
        );
    }
    c
}
