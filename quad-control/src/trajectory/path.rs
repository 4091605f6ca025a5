//! A path through timed waypoints, one minimum-jerk quintic per segment.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::wrap_angle;

use super::quintic::{EndState, Quintic};
use super::{Trajectory, TrajectoryError, TrajectorySample, finite_time};

/// A point the path passes through: where, facing which way, and when.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Waypoint {
    /// Earth-frame position (z up), m.
    pub position_m: [f32; 3],
    /// Yaw, rad (any value: the path turns the shorter way between waypoints).
    pub yaw_rad: f32,
    /// Time of passage from the path's start, s.
    pub time_s: f32,
}

/// Four coordinates (x, y, z, yaw) over one segment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Segment {
    start_s: f32,
    duration_s: f32,
    axes: [Quintic; 4],
}

/// A path through `N` timed waypoints (`N >= 2`): position, velocity, acceleration and jerk
/// for any time, continuous in position, velocity and acceleration.
///
/// Each segment is the quintic that minimises the integrated squared jerk between its end
/// states (Flash and Hogan 1985). The end states: the waypoint's position and yaw; at rest
/// (zero velocity and acceleration) at the first and last waypoint; at an interior waypoint
/// the velocity of the Catmull-Rom rule for uneven times,
/// `v_i = (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1})`, and zero acceleration. Both segments
/// meeting at a waypoint share its end state, so the path is C2 there by construction (the
/// tests check the joins to rounding). This is not the globally minimum-jerk path through the
/// waypoints (which would also choose the interior velocities and accelerations by solving one
/// linear system), but each piece is minimum-jerk and the velocities follow the waypoints'
/// spacing. Yaw takes the same form, unwrapped so that each segment turns by at most pi.
///
/// Before the first waypoint's time the path holds it at rest; after the last, the last.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{MinimumJerkPath, Trajectory, Waypoint};
/// // A 1 m square at 1 m height, each side in 1 s of average speed 1 m/s.
/// let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]];
/// let path = MinimumJerkPath::with_average_speed(corners.map(|[x, y]| [x, y, 1.0]), 0.0, 1.0)
///     .unwrap();
/// assert_relative_eq!(path.duration_s().unwrap(), 4.0);
/// let s = path.sample(1.0).unwrap(); // the first corner, passed moving diagonally
/// assert_relative_eq!(s.position_m[0], 1.0, epsilon = 1e-6);
/// assert_relative_eq!(s.velocity_m_s[0], 0.5, epsilon = 1e-6);
/// assert_relative_eq!(s.velocity_m_s[1], 0.5, epsilon = 1e-6);
/// let end = path.sample(10.0).unwrap(); // held at the end, at rest
/// assert_eq!(end.velocity_m_s, [0.0; 3]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumJerkPath<const N: usize> {
    /// Segment `i` runs from waypoint `i` to `i + 1`; the last entry holds the last waypoint.
    segments: [Segment; N],
}

impl<const N: usize> MinimumJerkPath<N> {
    /// The path through `waypoints` at their times.
    ///
    /// # Errors
    /// [`TrajectoryError::InvalidTiming`] for fewer than two waypoints or times that are not
    /// finite and strictly increasing; [`TrajectoryError::InvalidParameter`] (`position_m`,
    /// `yaw_rad`) for a non-finite value or a coordinate beyond 1e4 m.
    pub fn through(waypoints: [Waypoint; N]) -> Result<Self, TrajectoryError> {
        if N < 2 {
            return Err(TrajectoryError::InvalidTiming);
        }
        for (k, w) in waypoints.iter().enumerate() {
            if !w.time_s.is_finite() || (k > 0 && w.time_s <= waypoints[k - 1].time_s) {
                return Err(TrajectoryError::InvalidTiming);
            }
            if !w.position_m.iter().all(|c| c.is_finite() && c.abs() <= 1e4) {
                return Err(TrajectoryError::InvalidParameter { name: "position_m" });
            }
            if !w.yaw_rad.is_finite() {
                return Err(TrajectoryError::InvalidParameter { name: "yaw_rad" });
            }
        }
        // Yaw unwrapped along the path: each step the shorter way round.
        let mut yaw = [0.0f32; N];
        yaw[0] = waypoints[0].yaw_rad;
        for k in 1..N {
            yaw[k] = yaw[k - 1] + wrap_angle(waypoints[k].yaw_rad - yaw[k - 1]);
        }
        let coordinate = |k: usize, axis: usize| {
            if axis < 3 {
                waypoints[k].position_m[axis]
            } else {
                yaw[k]
            }
        };
        let state = |k: usize, axis: usize| {
            let v = if k == 0 || k == N - 1 {
                0.0
            } else {
                (coordinate(k + 1, axis) - coordinate(k - 1, axis))
                    / (waypoints[k + 1].time_s - waypoints[k - 1].time_s)
            };
            EndState {
                p: coordinate(k, axis),
                v,
                a: 0.0,
            }
        };
        let last = waypoints[N - 1];
        let hold = Segment {
            start_s: last.time_s,
            // Any positive duration: the hold is flat.
            duration_s: 1.0,
            axes: core::array::from_fn(|axis| {
                Quintic::between(state(N - 1, axis), state(N - 1, axis), 1.0)
            }),
        };
        let mut segments = [hold; N];
        for (k, seg) in segments.iter_mut().enumerate().take(N - 1) {
            let duration_s = waypoints[k + 1].time_s - waypoints[k].time_s;
            *seg = Segment {
                start_s: waypoints[k].time_s,
                duration_s,
                axes: core::array::from_fn(|axis| {
                    Quintic::between(state(k, axis), state(k + 1, axis), duration_s)
                }),
            };
        }
        Ok(Self { segments })
    }

    /// The path through `positions` with constant yaw `yaw_rad`, starting at time 0, each
    /// segment taking its length over `average_speed_m_s` (> 0; a zero-length segment 0.1 s).
    /// The speed within a segment varies around that average: a segment from or to rest peaks
    /// higher (rest to rest: 1.875 times the average).
    ///
    /// # Errors
    /// [`TrajectoryError::InvalidParameter`] (`average_speed_m_s`, `position_m`, `yaw_rad`);
    /// [`TrajectoryError::InvalidTiming`] for fewer than two positions.
    pub fn with_average_speed(
        positions: [[f32; 3]; N],
        yaw_rad: f32,
        average_speed_m_s: f32,
    ) -> Result<Self, TrajectoryError> {
        if !(average_speed_m_s.is_finite() && average_speed_m_s > 0.0) {
            return Err(TrajectoryError::InvalidParameter {
                name: "average_speed_m_s",
            });
        }
        let mut t = 0.0f32;
        let mut waypoints = [Waypoint::default(); N];
        for k in 0..N {
            if k > 0 {
                let [dx, dy, dz] =
                    core::array::from_fn::<f32, 3, _>(|i| positions[k][i] - positions[k - 1][i]);
                let length_m = (dx * dx + dy * dy + dz * dz).sqrt();
                t += if length_m > 0.0 {
                    length_m / average_speed_m_s
                } else {
                    0.1
                };
            }
            waypoints[k] = Waypoint {
                position_m: positions[k],
                yaw_rad,
                time_s: t,
            };
        }
        Self::through(waypoints)
    }

    /// The first waypoint's time, s.
    #[must_use]
    pub fn start_s(&self) -> f32 {
        self.segments[0].start_s
    }
}

impl<const N: usize> Trajectory for MinimumJerkPath<N> {
    fn sample(&self, t_s: f32) -> Result<TrajectorySample, TrajectoryError> {
        let t = finite_time(t_s)?;
        // The last segment starting at or before `t` (the first before the start), found by a
        // linear scan: N is a handful of waypoints.
        let mut seg = &self.segments[0];
        for s in &self.segments[1..] {
            if s.start_s <= t {
                seg = s;
            } else {
                break;
            }
        }
        let s = ((t - seg.start_s) / seg.duration_s).clamp(0.0, 1.0);
        let d = seg.axes.map(|q| q.at(s, seg.duration_s));
        // Held at rest before the start (the first quintic's jerk is not zero at its start).
        // After the end the hold segment is flat: every derivative is zero there already.
        let held = t < seg.start_s;
        let rate = |x: f32| if held { 0.0 } else { x };
        Ok(TrajectorySample {
            position_m: [d[0].p, d[1].p, d[2].p],
            velocity_m_s: [rate(d[0].v), rate(d[1].v), rate(d[2].v)],
            acceleration_m_s2: [rate(d[0].a), rate(d[1].a), rate(d[2].a)],
            jerk_m_s3: [rate(d[0].j), rate(d[1].j), rate(d[2].j)],
            yaw_rad: wrap_angle(d[3].p),
            yaw_rate_rad_s: rate(d[3].v),
        })
    }

    fn duration_s(&self) -> Option<f32> {
        Some(self.segments[N - 1].start_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn waypoints() -> impl Strategy<Value = [Waypoint; 5]> {
        (
            prop::array::uniform5((
                prop::array::uniform3(-5.0f32..5.0),
                -3.0f32..3.0,
                0.2f32..3.0,
            )),
            -1.0f32..1.0,
        )
            .prop_map(|(w, t0)| {
                let mut t = t0;
                w.map(|(position_m, yaw_rad, dt)| {
                    t += dt;
                    Waypoint {
                        position_m,
                        yaw_rad,
                        time_s: t,
                    }
                })
            })
    }

    proptest! {
        /// At every waypoint the path is there, and the segments meeting there agree in
        /// position, velocity and acceleration (C2). Tolerances: f32 rounding of each side's
        /// normalised coefficients (see the quintic's test), divided by the segment's
        /// duration once per derivative.
        #[test]
        fn passes_every_waypoint_and_joins_c2(w in waypoints()) {
            let path = MinimumJerkPath::through(w).unwrap();
            for (k, wp) in w.iter().enumerate() {
                let s = path.sample(wp.time_s).unwrap();
                for i in 0..3 {
                    prop_assert!((s.position_m[i] - wp.position_m[i]).abs() <= 1e-4);
                }
                prop_assert!(wrap_angle(s.yaw_rad - wp.yaw_rad).abs() <= 1e-4);
                if k > 0 && k < w.len() - 1 {
                    // Left limit: segment k-1 at its end; right: segment k at its start.
                    let left = path.segments[k - 1];
                    let right = path.segments[k];
                    for axis in 0..4 {
                        let l = left.axes[axis].at(1.0, left.duration_s);
                        let r = right.axes[axis].at(0.0, right.duration_s);
                        let tol = 1e-6 * (1.0 + left.axes[axis].coefficient_sum()
                            + right.axes[axis].coefficient_sum());
                        let t = left.duration_s.min(right.duration_s);
                        prop_assert!((l.p - r.p).abs() <= tol, "p {} {}", l.p, r.p);
                        prop_assert!((l.v - r.v).abs() <= 5.0 * tol / t, "v {} {}", l.v, r.v);
                        prop_assert!((l.a - r.a).abs() <= 20.0 * tol / (t * t), "a {} {}", l.a, r.a);
                    }
                }
            }
            // At rest at both ends and held after the end.
            let end = path.sample(w[4].time_s + 5.0).unwrap();
            prop_assert_eq!(end.velocity_m_s, [0.0; 3]);
            prop_assert_eq!(end.position_m, path.sample(w[4].time_s).unwrap().position_m);
            let before = path.sample(w[0].time_s - 1.0).unwrap();
            prop_assert_eq!(before.velocity_m_s, [0.0; 3]);
            prop_assert_eq!(before.jerk_m_s3, [0.0; 3]);
            prop_assert_eq!(before.position_m, path.sample(w[0].time_s).unwrap().position_m);
        }

        /// Sampling never fails or yields a non-finite value at any finite time.
        #[test]
        fn finite_everywhere(w in waypoints(), t in -1e6f32..1e6) {
            let s = MinimumJerkPath::through(w).unwrap().sample(t).unwrap();
            let all = s.position_m.iter().chain(&s.velocity_m_s).chain(&s.acceleration_m_s2)
                .chain(&s.jerk_m_s3).chain([&s.yaw_rad, &s.yaw_rate_rad_s]);
            for v in all {
                prop_assert!(v.is_finite());
            }
        }
    }

    #[test]
    fn refuses_bad_waypoints_and_times() {
        let w = |t: f32| Waypoint {
            time_s: t,
            ..Waypoint::default()
        };
        assert_eq!(
            MinimumJerkPath::through([w(0.0), w(0.0)]),
            Err(TrajectoryError::InvalidTiming)
        );
        assert_eq!(
            MinimumJerkPath::through([w(0.0), w(f32::NAN)]),
            Err(TrajectoryError::InvalidTiming)
        );
        assert_eq!(
            MinimumJerkPath::through([w(0.0)]),
            Err(TrajectoryError::InvalidTiming)
        );
        let far = Waypoint {
            position_m: [3.4e38, 0.0, 0.0],
            ..w(1.0)
        };
        assert_eq!(
            MinimumJerkPath::through([w(0.0), far]),
            Err(TrajectoryError::InvalidParameter { name: "position_m" })
        );
        let path = MinimumJerkPath::through([w(0.0), w(1.0)]).unwrap();
        assert_eq!(path.sample(f32::NAN), Err(TrajectoryError::NonFiniteTime));
        assert_eq!(
            MinimumJerkPath::with_average_speed([[0.0; 3]; 2], 0.0, 0.0),
            Err(TrajectoryError::InvalidParameter {
                name: "average_speed_m_s"
            })
        );
    }

    /// Yaw from 170 to -170 degrees turns 20 degrees through 180, not 340 back through 0.
    #[test]
    fn yaw_turns_the_short_way() {
        let path = MinimumJerkPath::through([
            Waypoint {
                yaw_rad: 170f32.to_radians(),
                ..Waypoint::default()
            },
            Waypoint {
                yaw_rad: -170f32.to_radians(),
                time_s: 2.0,
                ..Waypoint::default()
            },
        ])
        .unwrap();
        let mid = path.sample(1.0).unwrap();
        assert_relative_eq!(mid.yaw_rad.abs(), core::f32::consts::PI, epsilon = 1e-5);
        assert!(mid.yaw_rate_rad_s > 0.0);
    }
}
