//! What a replay frame shows, shared by the HTML player (which mirrors it in JavaScript) and the
//! GIF rasterizer: the orbiting camera, the drone's shape, the scene bounds and the colours.

use core::fmt;

use super::{FlightLog, LogError};

/// A pinhole camera orbiting a target point, in the earth frame (z up).
///
/// The eye sits at `target + distance * (cos el cos az, cos el sin az, sin el)`: azimuth `az`
/// counts from +x toward +y (counter-clockwise seen from above), elevation `el` above the floor.
/// The camera looks at the target with earth z up on screen. A point `p` projects to pixel
///
/// ```text
/// v = p - eye,  f = unit(target - eye),  r = unit(f x z),  u = r x f
/// F = (H / 2) / tan(fov_y / 2)
/// px = W / 2 + F (v . r) / (v . f),   py = H / 2 - F (v . u) / (v . f)
/// ```
///
/// with pixel (0, 0) at the top-left corner of a `W x H` image, y down. Points closer than
/// [`OrbitCamera::NEAR_M`] in depth `v . f` are not drawn.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_sim::replay::OrbitCamera;
/// let cam = OrbitCamera {
///     target_m: [0.0, 0.0, 1.0],
///     azimuth_rad: core::f64::consts::PI, // eye on the -x axis, looking toward +x
///     elevation_rad: 0.0,
///     distance_m: 5.0,
///     fov_y_rad: 90f64.to_radians(),
/// };
/// // The target lands in the middle of the image.
/// let [x, y] = cam.project([0.0, 0.0, 1.0], 800.0, 600.0).unwrap();
/// assert_relative_eq!(x, 400.0, epsilon = 1e-9);
/// assert_relative_eq!(y, 300.0, epsilon = 1e-9);
/// // 1 m to the left (+y) at 5 m depth: F = 300 px, so 60 px left of centre.
/// let [x, _] = cam.project([0.0, 1.0, 1.0], 800.0, 600.0).unwrap();
/// assert_relative_eq!(x, 340.0, epsilon = 1e-9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at, earth frame, m.
    pub target_m: [f64; 3],
    /// Azimuth of the eye around the target, from +x toward +y, rad.
    pub azimuth_rad: f64,
    /// Elevation of the eye above the target's horizontal plane, rad, within (-pi/2, pi/2).
    pub elevation_rad: f64,
    /// Distance from the eye to the target, m, > 0.
    pub distance_m: f64,
    /// Vertical field of view, rad, within (0, pi).
    pub fov_y_rad: f64,
}

/// A replay option out of its valid range.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum OptionError {
    /// The named option has a value outside its documented range.
    OutOfRange {
        /// Option (field) name.
        option: &'static str,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for OptionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OutOfRange { option, value } => {
                write!(
                    f,
                    "replay option `{option}` = {value} is out of its valid range"
                )
            }
        }
    }
}

impl core::error::Error for OptionError {}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

impl OrbitCamera {
    /// Points nearer than this depth (m) are not drawn.
    pub const NEAR_M: f64 = 0.05;

    /// The default view of a set of flights: azimuth -120 deg (behind the start heading and to
    /// the right), elevation 30 deg, 45 deg field of view, looking at the middle of the box that
    /// holds every position, reference and camera fix (and the floor below them), from far enough
    /// that a sphere around that box fits the view.
    ///
    /// # Example
    /// ```
    /// use quad_sim::replay::{FlightLog, FlightSample, OrbitCamera};
    /// let log = FlightLog {
    ///     name: "a".into(),
    ///     samples: vec![FlightSample::new(0.0, [2.0, 0.0, 1.0], [0.0; 3])],
    /// };
    /// let cam = OrbitCamera::fit(&[&log]);
    /// assert_eq!(cam.target_m, [2.0, 0.0, 0.5]);
    /// ```
    pub fn fit(flights: &[&FlightLog]) -> Self {
        let (lo, hi) = bounds(flights);
        let target = [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ];
        let d = sub(hi, lo);
        let radius = (0.5 * dot(d, d).sqrt()).max(1.0);
        let fov = 45f64.to_radians();
        Self {
            target_m: target,
            azimuth_rad: (-120f64).to_radians(),
            elevation_rad: 30f64.to_radians(),
            distance_m: radius / (0.5 * fov).sin(),
            fov_y_rad: fov,
        }
    }

    /// Checks the ranges given in the field docs.
    ///
    /// # Errors
    /// [`OptionError::OutOfRange`] naming the first bad field.
    pub fn validate(&self) -> Result<(), OptionError> {
        let half_pi = core::f64::consts::FRAC_PI_2;
        let bad = |option, value| Err(OptionError::OutOfRange { option, value });
        for (i, v) in self.target_m.iter().enumerate() {
            if !v.is_finite() {
                return bad(["target_m[0]", "target_m[1]", "target_m[2]"][i], *v);
            }
        }
        if !self.azimuth_rad.is_finite() {
            return bad("azimuth_rad", self.azimuth_rad);
        }
        if self.elevation_rad.is_nan() || self.elevation_rad.abs() >= half_pi {
            return bad("elevation_rad", self.elevation_rad);
        }
        if !(self.distance_m > 0.0 && self.distance_m.is_finite()) {
            return bad("distance_m", self.distance_m);
        }
        if !(self.fov_y_rad > 0.0 && self.fov_y_rad < core::f64::consts::PI) {
            return bad("fov_y_rad", self.fov_y_rad);
        }
        Ok(())
    }

    /// The eye position, earth frame, m.
    pub fn eye_m(&self) -> [f64; 3] {
        let (ce, se) = (self.elevation_rad.cos(), self.elevation_rad.sin());
        let (ca, sa) = (self.azimuth_rad.cos(), self.azimuth_rad.sin());
        let t = self.target_m;
        let d = self.distance_m;
        [t[0] + d * ce * ca, t[1] + d * ce * sa, t[2] + d * se]
    }

    /// The projection into a `width x height` pixel image, with everything that does not
    /// depend on the point (the eye, the camera's axes, the focal length) computed once: a
    /// frame projects thousands of points with the same camera.
    pub fn projection(&self, width: f64, height: f64) -> Projection {
        let eye = self.eye_m();
        let forward = unit(sub(self.target_m, eye));
        let right = unit(cross(forward, [0.0, 0.0, 1.0]));
        Projection {
            eye,
            forward,
            right,
            up: cross(right, forward),
            focal: 0.5 * height / (0.5 * self.fov_y_rad).tan(),
            centre: [0.5 * width, 0.5 * height],
        }
    }

    /// Projects an earth-frame point (m) into a `width x height` pixel image; see the type docs
    /// for the formula. Returns `[x, y, depth]` with depth in m, or `None` when the point is
    /// nearer than [`OrbitCamera::NEAR_M`] (or behind the eye). For many points, take the
    /// [`OrbitCamera::projection`] once.
    pub fn project_with_depth(&self, p: [f64; 3], width: f64, height: f64) -> Option<[f64; 3]> {
        self.projection(width, height).project_with_depth(p)
    }

    /// Projects an earth-frame point (m) to pixel `[x, y]`; `None` when it is too near or behind.
    pub fn project(&self, p: [f64; 3], width: f64, height: f64) -> Option<[f64; 2]> {
        self.project_with_depth(p, width, height)
            .map(|[x, y, _]| [x, y])
    }
}

/// An [`OrbitCamera`]'s projection for one image size ([`OrbitCamera::projection`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    eye: [f64; 3],
    forward: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    focal: f64,
    centre: [f64; 2],
}

impl Projection {
    /// As [`OrbitCamera::project_with_depth`], the same result bit for bit.
    pub fn project_with_depth(&self, p: [f64; 3]) -> Option<[f64; 3]> {
        let v = sub(p, self.eye);
        let depth = dot(v, self.forward);
        if depth.is_nan() || depth < OrbitCamera::NEAR_M {
            return None;
        }
        Some([
            self.centre[0] + self.focal * dot(v, self.right) / depth,
            self.centre[1] - self.focal * dot(v, self.up) / depth,
            depth,
        ])
    }

    /// As [`OrbitCamera::project`].
    pub fn project(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        self.project_with_depth(p).map(|[x, y, _]| [x, y])
    }
}

/// Body-to-earth rotation `R = Rz(psi) Ry(theta) Rx(phi)` of thesis eq. 2.6, applied to a
/// body-frame vector.
pub(crate) fn body_to_earth(att: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let (sf, cf) = att[0].sin_cos();
    let (st, ct) = att[1].sin_cos();
    let (sp, cp) = att[2].sin_cos();
    [
        cp * ct * v[0] + (cp * st * sf - sp * cf) * v[1] + (cp * st * cf + sp * sf) * v[2],
        sp * ct * v[0] + (sp * st * sf + cp * cf) * v[1] + (sp * st * cf - cp * sf) * v[2],
        -st * v[0] + ct * sf * v[1] + ct * cf * v[2],
    ]
}

/// Body-frame direction (unit, z = 0) from the centre to rotor `i`: 0 front-left, 1 front-right,
/// 2 rear-right, 3 rear-left (x forward, y left).
pub(crate) fn rotor_direction(i: usize) -> [f64; 3] {
    let s = core::f64::consts::FRAC_1_SQRT_2;
    [[s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0], [-s, s, 0.0]][i & 3]
}

/// Bounding box (lo, hi) of every position, reference and camera fix, including the floor (z = 0)
/// below them; `[-1, -1, 0]..[1, 1, 1]` when there is nothing.
pub(crate) fn bounds(flights: &[&FlightLog]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut add = |p: [f64; 3]| {
        for i in 0..3 {
            if p[i].is_finite() {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
    };
    for log in flights {
        for s in &log.samples {
            add(s.position_m);
            if let Some(r) = s.reference_m {
                add(r);
            }
            if let Some(c) = s.camera_fix_m {
                add(c);
            }
        }
    }
    if lo[0] > hi[0] {
        return ([-1.0, -1.0, 0.0], [1.0, 1.0, 1.0]);
    }
    lo[2] = lo[2].min(0.0);
    hi[2] = hi[2].max(0.0);
    (lo, hi)
}

/// The floor grid: integer metre lines covering the scene's box with at least 0.5 m to spare,
/// `(x_min, x_max, y_min, y_max)` in whole metres.
pub(crate) fn grid_extent(flights: &[&FlightLog]) -> [i64; 4] {
    let (lo, hi) = bounds(flights);
    // Bounded by the finite data; the cast saturates for absurd values, which only shrinks the grid.
    let clamp = |v: f64| v.clamp(-1000.0, 1000.0) as i64;
    [
        clamp((lo[0] - 0.5).floor()).min(-1),
        clamp((hi[0] + 0.5).ceil()).max(1),
        clamp((lo[1] - 0.5).floor()).min(-1),
        clamp((hi[1] + 0.5).ceil()).max(1),
    ]
}

/// Size of the drawn drone and the common checks of a set of flights.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayOptions {
    /// Title shown above the replay and in the page title.
    pub title: String,
    /// The initial view; `None` fits the view to the flights ([`OrbitCamera::fit`]).
    pub camera: Option<OrbitCamera>,
    /// Drawn distance from the centre to each rotor axis, m, within (0, 5]. Default 0.18 m.
    pub arm_length_m: f64,
    /// Drawn rotor disc radius, m, within (0, arm_length_m]. Default 0.08 m.
    pub rotor_radius_m: f64,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            title: "quad flight replay".to_owned(),
            camera: None,
            arm_length_m: 0.18,
            rotor_radius_m: 0.08,
        }
    }
}

/// Why a replay could not be written.
#[derive(Debug)]
#[non_exhaustive]
pub enum ReplayError {
    /// Writing failed.
    Io(std::io::Error),
    /// No flight was given.
    NoFlights,
    /// More flights than the player has colours for ([`MAX_FLIGHTS`]).
    TooManyFlights {
        /// How many were given.
        count: usize,
    },
    /// Flight number `flight` (0-based, in the order given) is not a valid log.
    InvalidLog {
        /// Index of the flight.
        flight: usize,
        /// What is wrong with it.
        error: LogError,
    },
    /// An option is out of range.
    InvalidOption(OptionError),
    /// The GIF encoder refused the image.
    Gif(String),
}

impl fmt::Display for ReplayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "replay I/O error: {e}"),
            Self::NoFlights => write!(f, "a replay needs at least one flight"),
            Self::TooManyFlights { count } => write!(
                f,
                "{count} flights given, the replay shows at most {MAX_FLIGHTS}"
            ),
            Self::InvalidLog { flight, error } => write!(f, "flight {flight}: {error}"),
            Self::InvalidOption(e) => write!(f, "{e}"),
            Self::Gif(e) => write!(f, "GIF encoding failed: {e}"),
        }
    }
}

impl core::error::Error for ReplayError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Io(e) => Some(e),
            Self::InvalidLog { error, .. } => Some(error),
            Self::InvalidOption(e) => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for ReplayError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

impl From<OptionError> for ReplayError {
    fn from(e: OptionError) -> Self {
        Self::InvalidOption(e)
    }
}

/// How many flights one replay overlays (one colour each).
pub const MAX_FLIGHTS: usize = 4;

/// Flight colours (sRGB): body fill and the base of trail, fixes and reference.
/// Flight 0 is blue, 1 orange, 2 green, 3 purple.
pub const FLIGHT_COLORS: [[u8; 3]; MAX_FLIGHTS] =
    [[0, 90, 230], [230, 100, 0], [0, 150, 60], [150, 40, 170]];

/// Rotor fill for a motor command `c` in `0..=1`: steel blue at 0, amber at 0.5, red at 1.
pub(crate) fn rotor_color(c: f64) -> [u8; 3] {
    let c = if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let stops = [
        [70.0, 130.0, 180.0],
        [255.0, 190.0, 0.0],
        [215.0, 30.0, 30.0],
    ];
    let (a, b, w) = if c <= 0.5 {
        (stops[0], stops[1], c / 0.5)
    } else {
        (stops[1], stops[2], (c - 0.5) / 0.5)
    };
    core::array::from_fn(|i| (a[i] + (b[i] - a[i]) * w).round() as u8)
}

/// Validates flights and options together; the common first step of every writer.
pub(crate) fn check(
    flights: &[&FlightLog],
    options: &ReplayOptions,
) -> Result<OrbitCamera, ReplayError> {
    if flights.is_empty() {
        return Err(ReplayError::NoFlights);
    }
    if flights.len() > MAX_FLIGHTS {
        return Err(ReplayError::TooManyFlights {
            count: flights.len(),
        });
    }
    for (i, log) in flights.iter().enumerate() {
        log.validate()
            .map_err(|error| ReplayError::InvalidLog { flight: i, error })?;
    }
    let bad = |option, value| Err(OptionError::OutOfRange { option, value }.into());
    if !(options.arm_length_m > 0.0 && options.arm_length_m <= 5.0) {
        return bad("arm_length_m", options.arm_length_m);
    }
    if !(options.rotor_radius_m > 0.0 && options.rotor_radius_m <= options.arm_length_m) {
        return bad("rotor_radius_m", options.rotor_radius_m);
    }
    let camera = options.camera.unwrap_or_else(|| OrbitCamera::fit(flights));
    camera.validate()?;
    Ok(camera)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn mat_vec(m: [[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
        core::array::from_fn(|i| dot(m[i], v))
    }

    #[test]
    fn frame_conventions() {
        // Positive pitch puts the nose (body +x) down.
        assert!(body_to_earth([0.0, 0.2, 0.0], [1.0, 0.0, 0.0])[2] < 0.0);
        // Positive roll lifts the left side (body +y), i.e. lowers the right side.
        assert!(body_to_earth([0.2, 0.0, 0.0], [0.0, 1.0, 0.0])[2] > 0.0);
        // Positive yaw turns the nose toward +y (counter-clockwise seen from above).
        assert!(body_to_earth([0.0, 0.0, 0.2], [1.0, 0.0, 0.0])[1] > 0.0);
        // Positive pitch tilts thrust (body +z) toward +x: it accelerates the drone forward.
        assert!(body_to_earth([0.0, 0.2, 0.0], [0.0, 0.0, 1.0])[0] > 0.0);
        // Rotor 0 is front-left, 2 rear-right.
        assert!(rotor_direction(0)[0] > 0.0 && rotor_direction(0)[1] > 0.0);
        assert!(rotor_direction(2)[0] < 0.0 && rotor_direction(2)[1] < 0.0);
    }

    proptest! {
        /// `body_to_earth` is `Rz(psi) Ry(theta) Rx(phi)` (thesis eq. 2.6), built here from the
        /// three elementary rotations.
        #[test]
        fn rotation_is_zyx(phi in -3.2f64..3.2, theta in -1.5f64..1.5, psi in -6.3f64..6.3,
                           v in prop::array::uniform3(-2.0f64..2.0)) {
            let (sf, cf) = phi.sin_cos();
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = psi.sin_cos();
            let rx = [[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]];
            let ry = [[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]];
            let rz = [[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]];
            let want = mat_vec(rz, mat_vec(ry, mat_vec(rx, v)));
            let got = body_to_earth([phi, theta, psi], v);
            for i in 0..3 {
                // 1e-12: a few roundings of values of size <= 2 * sqrt(3).
                prop_assert!((got[i] - want[i]).abs() < 1e-12);
            }
        }

        /// The target projects to the image centre, and a point above it projects above it.
        #[test]
        fn target_is_centred(az in -7.0f64..7.0, el in -1.5f64..1.5, dist in 0.5f64..50.0,
                             t in prop::array::uniform3(-10.0f64..10.0)) {
            let cam = OrbitCamera { target_m: t, azimuth_rad: az, elevation_rad: el,
                                    distance_m: dist, fov_y_rad: 0.8 };
            let [x, y] = cam.project(t, 640.0, 480.0).unwrap();
            prop_assert!((x - 320.0).abs() < 1e-6 && (y - 240.0).abs() < 1e-6);
            let [_, y_up] = cam.project([t[0], t[1], t[2] + 0.1], 640.0, 480.0).unwrap();
            prop_assert!(y_up < y);
        }
    }

    #[test]
    fn points_behind_the_eye_are_not_projected() {
        let cam = OrbitCamera {
            target_m: [0.0; 3],
            azimuth_rad: 0.0,
            elevation_rad: 0.0,
            distance_m: 2.0,
            fov_y_rad: 1.0,
        };
        // The eye is at +2 x looking toward -x: a point at +3 x is behind it.
        assert_eq!(cam.eye_m(), [2.0, 0.0, 0.0]);
        assert!(cam.project([3.0, 0.0, 0.0], 100.0, 100.0).is_none());
        let [x, _] = cam.project([0.0, 1.0, 0.0], 100.0, 100.0).unwrap();
        // +y is to the right when looking toward -x; F = 50 / tan(0.5) px at depth 2 m.
        assert_relative_eq!(x, 50.0 + 50.0 / 0.5f64.tan() / 2.0, epsilon = 1e-9);
    }
}
