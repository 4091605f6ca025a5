//! A position controller that commands thrust and body torques directly: the geometric
//! tracking controller on SE(3) of Lee, Leok and McClamroch (CDC 2010), with the angular
//! velocity feed-forward from the reference's jerk of Mellinger and Kumar (ICRA 2011).
//!
//! The thesis' chapter 7 proposes it ("the global position tracking controller could have
//! directly commanded the motors, instead of an outer loop to command angle"): one law from
//! the position error to the torques, exact at any attitude, instead of small-angle tilt
//! references handed to separate attitude PIDs.

use core::fmt;

use nalgebra::{Matrix3, Vector3};
#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::{ArDrone, EulerAngles};

use crate::allocation::PhysicalAllocator;
use crate::design::Vehicle;
use crate::mixer::{ChannelCommand, MixError, MixOutput, MotorLimits};
use crate::trajectory::TrajectorySample;
use crate::util::all_finite;

/// Gains and vehicle numbers of the [`GeometricController`] (SI; earth z up, body z along the
/// thrust).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometricConfig {
    /// Mass, kg, > 0.
    pub mass_kg: f32,
    /// Principal moments of inertia about body x, y, z, kg m^2, each > 0.
    pub inertia_kg_m2: [f32; 3],
    /// Gravity, m/s^2, > 0.
    pub gravity_m_s2: f32,
    /// Position gain `k_x` per earth axis, N/m, >= 0.
    pub position_gain_n_m: [f32; 3],
    /// Velocity gain `k_v` per earth axis, N/(m/s), >= 0.
    pub velocity_gain_n_s_m: [f32; 3],
    /// Attitude gain `k_R` per body axis, N m (per unit of the attitude error), >= 0.
    pub attitude_gain_n_m: [f32; 3],
    /// Angular-rate gain `k_Omega` per body axis, N m/(rad/s), >= 0.
    pub rate_gain_n_m_s: [f32; 3],
    /// Largest angle between the desired thrust axis and the vertical, rad, in (0, 1.4]: a
    /// larger demand keeps its horizontal direction and is flown at this tilt.
    pub max_tilt_rad: f32,
}

impl GeometricConfig {
    /// Gains for the thesis AR.Drone ([`ArDrone::thesis`]) from second-order targets: the
    /// translational error dynamics `m e'' + k_v e' + k_x e = 0` at natural frequency
    /// 2 rad/s and damping 0.9 (`k_x = m wn^2`, `k_v = 2 zeta wn m`), and the attitude error
    /// dynamics, linearised near the reference (`J e_R'' + k_Omega e_R' + k_R e_R = 0`), at
    /// 16 rad/s and damping 0.8 per body axis: a factor of eight between the loops, so the
    /// attitude settles before the position moves. Tilt limit 60 degrees.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::GeometricConfig;
    /// let c = GeometricConfig::ardrone();
    /// assert_relative_eq!(c.position_gain_n_m[0], 0.4305 * 4.0, max_relative = 1e-6);
    /// assert!(c.validate().is_ok());
    /// ```
    #[must_use]
    pub fn ardrone() -> Self {
        Self::design(&ArDrone::thesis(), 2.0, 0.9, 16.0, 0.8)
    }

    /// Gains for `vehicle` from the translational natural frequency `position_wn_rad_s` and
    /// damping `position_zeta`, and the attitude's `attitude_wn_rad_s` and `attitude_zeta`
    /// (see [`GeometricConfig::ardrone`]). Parameters that do not validate give the thesis
    /// AR.Drone's numbers and gains that [`GeometricConfig::validate`] refuses when negative.
    #[must_use]
    pub fn design(
        vehicle: &ArDrone,
        position_wn_rad_s: f32,
        position_zeta: f32,
        attitude_wn_rad_s: f32,
        attitude_zeta: f32,
    ) -> Self {
        let v = Vehicle::of(vehicle).unwrap_or_else(|_| Vehicle::fallback());
        let (wn, z, wa, za) = (
            position_wn_rad_s,
            position_zeta,
            attitude_wn_rad_s,
            attitude_zeta,
        );
        Self {
            mass_kg: v.mass,
            inertia_kg_m2: v.inertia,
            gravity_m_s2: v.gravity,
            position_gain_n_m: [v.mass * wn * wn; 3],
            velocity_gain_n_s_m: [2.0 * z * wn * v.mass; 3],
            attitude_gain_n_m: v.inertia.map(|j| j * wa * wa),
            rate_gain_n_m_s: v.inertia.map(|j| 2.0 * za * wa * j),
            max_tilt_rad: 60f32.to_radians(),
        }
    }

    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`GeometricError::InvalidConfig`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), GeometricError> {
        let bad = |field: &'static str| Err(GeometricError::InvalidConfig { field });
        let positive = |x: f32| x.is_finite() && x > 0.0;
        let gain = |g: &[f32; 3]| g.iter().all(|&k| k.is_finite() && (0.0..=1e6).contains(&k));
        if !positive(self.mass_kg) {
            return bad("mass_kg");
        }
        if !self.inertia_kg_m2.iter().all(|&j| positive(j)) {
            return bad("inertia_kg_m2");
        }
        if !positive(self.gravity_m_s2) {
            return bad("gravity_m_s2");
        }
        if !gain(&self.position_gain_n_m) {
            return bad("position_gain_n_m");
        }
        if !gain(&self.velocity_gain_n_s_m) {
            return bad("velocity_gain_n_s_m");
        }
        if !gain(&self.attitude_gain_n_m) {
            return bad("attitude_gain_n_m");
        }
        if !gain(&self.rate_gain_n_m_s) {
            return bad("rate_gain_n_m_s");
        }
        if !(positive(self.max_tilt_rad) && self.max_tilt_rad <= 1.4) {
            return bad("max_tilt_rad");
        }
        Ok(())
    }
}

impl Default for GeometricConfig {
    fn default() -> Self {
        Self::ardrone()
    }
}

/// Why the [`GeometricController`] refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum GeometricError {
    /// A configuration field (named) is out of its documented range.
    InvalidConfig {
        /// The field's name.
        field: &'static str,
    },
    /// An input is NaN or infinite.
    NonFiniteInput,
    /// The allocation (motor geometry or limits) is unusable.
    Mix(MixError),
}

impl fmt::Display for GeometricError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeometricError::InvalidConfig { field } => {
                write!(f, "invalid geometric controller configuration: `{field}`")
            }
            GeometricError::NonFiniteInput => {
                f.write_str("geometric controller input is NaN or infinite")
            }
            GeometricError::Mix(e) => write!(f, "allocation: {e}"),
        }
    }
}

impl core::error::Error for GeometricError {}

/// The full state the controller feeds back (an estimate, or the simulator's truth).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RigidBodyState {
    /// Earth-frame position (z up), m.
    pub position_m: [f32; 3],
    /// Earth-frame velocity, m/s.
    pub velocity_m_s: [f32; 3],
    /// Roll, pitch, yaw (ZYX), rad.
    pub roll_pitch_yaw_rad: [f32; 3],
    /// Body rates p, q, r, rad/s.
    pub body_rate_rad_s: [f32; 3],
}

/// What one update commands, and the errors it acted on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeometricOutput {
    /// Thrust along body z, N (>= 0), and body torques, N m: the demand before allocation.
    pub demand: ChannelCommand,
    /// The rotor speeds, the achieved wrench and the channels at their limits.
    pub mix: MixOutput,
    /// The attitude error `e_R = vee(R_d^T R - R^T R_d) / 2`, body frame.
    pub attitude_error: [f32; 3],
    /// The angular-rate error `e_Omega = Omega - R^T R_d Omega_d`, rad/s, body frame.
    pub rate_error_rad_s: [f32; 3],
}

/// The geometric tracking controller (Lee, Leok, McClamroch 2010), z up, through the physical
/// allocation to four rotor speeds.
///
/// ```text
/// e_x = x - x_d,  e_v = v - v_d                                     (earth)
/// F_d = -k_x e_x - k_v e_v + m g e3 + m a_d                        (desired force)
/// b3_d = F_d / |F_d| (tilted at most max_tilt), f = F_d . R e3      (thrust)
/// b1_d from the yaw: b2_d = b3_d x (cos psi, sin psi, 0) / |.|, b1_d = b2_d x b3_d
/// e_R = vee(R_d^T R - R^T R_d) / 2,  e_Omega = Omega - R^T R_d Omega_d
/// M = -k_R e_R - k_Omega e_Omega + Omega x J Omega                  (body torques)
/// ```
///
/// `Omega_d` is the reference's angular velocity in the desired body frame from its jerk and
/// yaw rate (Mellinger, Kumar 2011): `h = m / f_d (j_d - (b3_d . j_d) b3_d)`,
/// `Omega_d = (-h . b2_d, h . b1_d, psi' b3_d . e3)`. The paper writes z down and the thrust
/// along `-b3`; here z is up, so gravity enters as `+m g e3` and the thrust acts along `+b3`.
/// The force is limited in tilt, not in size: the allocator's priorities (roll and pitch
/// torques first, then yaw, then thrust) decide what saturating motors give up.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{GeometricConfig, GeometricController, RigidBodyState, TrajectorySample};
/// let c = GeometricController::new(GeometricConfig::ardrone()).unwrap();
/// // Hovering on the reference: the weight as thrust, no torque.
/// let out = c.update(&TrajectorySample::default(), &RigidBodyState::default()).unwrap();
/// assert_relative_eq!(out.demand.thrust, 0.4305 * 9.81, max_relative = 1e-5);
/// assert_relative_eq!(out.demand.roll, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometricController {
    config: GeometricConfig,
    allocator: PhysicalAllocator,
}

impl GeometricController {
    /// The controller for `config`, allocating to the thesis AR.Drone's rotors within its
    /// motor limits (the same as [`crate::LocalConfig::ardrone`]'s).
    ///
    /// # Errors
    /// As [`GeometricConfig::validate`]; [`GeometricError::Mix`] if the allocation is unusable.
    pub fn new(config: GeometricConfig) -> Result<Self, GeometricError> {
        let v = Vehicle::of(&ArDrone::thesis()).unwrap_or_else(|_| Vehicle::fallback());
        let allocation = ArDrone::thesis()
            .allocation::<f32>()
            .map_err(|_| GeometricError::Mix(MixError::InvalidGeometry))?;
        let limits = MotorLimits {
            min: v.min_speed,
            max: v.max_speed,
        };
        Self::with_allocator(
            config,
            PhysicalAllocator::new(allocation, limits).map_err(GeometricError::Mix)?,
        )
    }

    /// The controller for `config` with the given allocator (another vehicle's rotors).
    ///
    /// # Errors
    /// As [`GeometricConfig::validate`].
    pub fn with_allocator(
        config: GeometricConfig,
        allocator: PhysicalAllocator,
    ) -> Result<Self, GeometricError> {
        config.validate()?;
        Ok(Self { config, allocator })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &GeometricConfig {
        &self.config
    }

    /// One update: the reference (position, velocity, acceleration, jerk, yaw, yaw rate) and
    /// the state to thrust and torques, allocated to rotor speeds. Stateless: no integrator,
    /// nothing to reset.
    ///
    /// # Errors
    /// [`GeometricError::NonFiniteInput`] for a NaN or infinite input.
    pub fn update(
        &self,
        reference: &TrajectorySample,
        state: &RigidBodyState,
    ) -> Result<GeometricOutput, GeometricError> {
        let r = reference;
        let s = state;
        let inputs_finite = [
            r.position_m,
            r.velocity_m_s,
            r.acceleration_m_s2,
            r.jerk_m_s3,
            s.position_m,
            s.velocity_m_s,
            s.roll_pitch_yaw_rad,
            s.body_rate_rad_s,
        ]
        .iter()
        .all(|v| all_finite(v))
            && all_finite(&[r.yaw_rad, r.yaw_rate_rad_s]);
        if !inputs_finite {
            return Err(GeometricError::NonFiniteInput);
        }
        let c = &self.config;
        let v3 = Vector3::from;
        let e3 = Vector3::z();
        let m = c.mass_kg;
        let [roll, pitch, yaw] = s.roll_pitch_yaw_rad;
        let rot: Matrix3<f32> = EulerAngles::new(roll, pitch, yaw).rotation_matrix();

        let e_x = v3(s.position_m) - v3(r.position_m);
        let e_v = v3(s.velocity_m_s) - v3(r.velocity_m_s);
        let force = -v3(c.position_gain_n_m).component_mul(&e_x)
            - v3(c.velocity_gain_n_s_m).component_mul(&e_v)
            + e3 * (m * c.gravity_m_s2)
            + v3(r.acceleration_m_s2) * m;
        let b3 = limit_tilt(force, c.max_tilt_rad);
        let thrust = force.dot(&(rot * e3)).max(0.0);

        let heading = Vector3::new(r.yaw_rad.cos(), r.yaw_rad.sin(), 0.0);
        // b3 is within 1.4 rad of vertical and the heading horizontal: never parallel.
        let b2 = b3.cross(&heading).normalize();
        let b1 = b2.cross(&b3);
        let rot_d = Matrix3::from_columns(&[b1, b2, b3]);

        // The reference's angular velocity in the desired body frame.
        let f_d = force.dot(&b3).max(1e-3 * m * c.gravity_m_s2);
        let j = v3(r.jerk_m_s3);
        let h = (j - b3 * b3.dot(&j)) * (m / f_d);
        let omega_d = Vector3::new(-h.dot(&b2), h.dot(&b1), r.yaw_rate_rad_s * b3.dot(&e3));

        let e_r = vee(&((rot_d.transpose() * rot - rot.transpose() * rot_d) * 0.5));
        let omega = v3(s.body_rate_rad_s);
        let e_w = omega - rot.transpose() * rot_d * omega_d;
        let inertia = v3(c.inertia_kg_m2);
        let torque = -v3(c.attitude_gain_n_m).component_mul(&e_r)
            - v3(c.rate_gain_n_m_s).component_mul(&e_w)
            + omega.cross(&inertia.component_mul(&omega));

        let demand = ChannelCommand {
            thrust,
            roll: torque.x,
            pitch: torque.y,
            yaw: torque.z,
        };
        // Finite inputs give a finite demand (bounded gains, unit vectors): the allocator's
        // own check cannot refuse it.
        let mix = self
            .allocator
            .allocate(&demand)
            .map_err(GeometricError::Mix)?;
        Ok(GeometricOutput {
            demand,
            mix,
            attitude_error: e_r.into(),
            rate_error_rad_s: e_w.into(),
        })
    }
}

/// The unit vector along `force`, tilted at most `max_tilt_rad` from +z; straight up for a
/// force with no upward component and no horizontal one.
fn limit_tilt(force: Vector3<f32>, max_tilt_rad: f32) -> Vector3<f32> {
    let horizontal = force.x.hypot(force.y);
    let tilt = horizontal.atan2(force.z);
    if tilt <= max_tilt_rad {
        return force / force.norm();
    }
    let (s, c) = max_tilt_rad.sin_cos();
    Vector3::new(force.x / horizontal * s, force.y / horizontal * s, c)
}

/// The vector of a skew-symmetric matrix: `vee([w]x) = w`.
fn vee(m: &Matrix3<f32>) -> Vector3<f32> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn angles() -> impl Strategy<Value = [f32; 3]> {
        prop::array::uniform3(-1.2f32..1.2)
    }

    proptest! {
        /// `e_R` vanishes on the reference attitude, changes sign when the two attitudes swap
        /// places (`R_d^T R` becomes its transpose), and for a small rotation `delta` about a
        /// body axis away from `R_d` equals `delta` to first order (`sin` of the angle).
        #[test]
        fn attitude_error_map(a in angles(), axis in 0usize..3, delta in -0.3f32..0.3) {
            let r_d = EulerAngles::new(a[0], a[1], a[2]).rotation_matrix();
            let e = |r: &Matrix3<f32>, r_d: &Matrix3<f32>| {
                vee(&((r_d.transpose() * r - r.transpose() * r_d) * 0.5))
            };
            prop_assert!(e(&r_d, &r_d).norm() <= 1e-6);
            let mut w = Vector3::zeros();
            w[axis] = delta;
            let r = r_d * nalgebra::Rotation3::new(w).into_inner();
            let err = e(&r, &r_d);
            // vee((R - R^T) / 2) of a rotation by angle d about unit u is sin(d) u exactly.
            let expected = w.normalize() * delta.abs().sin();
            if delta.abs() > 1e-3 {
                prop_assert!((err - expected).norm() <= 1e-5, "{err} vs {expected}");
            }
            prop_assert!((e(&r_d, &r) + err).norm() <= 1e-5);
        }

        /// The desired force is flown: for any attitude with the thrust axis within 60
        /// degrees of the force, the thrust is the force's component along it, and the
        /// desired thrust axis is within the tilt limit.
        #[test]
        fn tilt_limit_and_thrust_projection(f in prop::array::uniform3(-20.0f32..20.0),
                                            limit in 0.2f32..1.4) {
            let force = Vector3::from(f);
            prop_assume!(force.norm() > 1e-3);
            let b3 = limit_tilt(force, limit);
            prop_assert!((b3.norm() - 1.0).abs() <= 1e-5);
            prop_assert!(b3.z.acos() <= limit + 1e-4);
            let tilt = force.x.hypot(force.y).atan2(force.z);
            if tilt <= limit {
                prop_assert!((b3 - force.normalize()).norm() <= 1e-5);
            } else {
                // Same horizontal direction as the force.
                let h = Vector3::new(force.x, force.y, 0.0).normalize();
                prop_assert!((Vector3::new(b3.x, b3.y, 0.0).normalize() - h).norm() <= 1e-4);
            }
        }
    }

    /// The controller's torque on a pure attitude error has the sign that reduces it: rolled
    /// right (positive roll) at hover, the roll torque is negative.
    #[test]
    fn torques_oppose_attitude_errors() {
        let c = GeometricController::new(GeometricConfig::ardrone()).unwrap();
        for (axis, sign) in [(0, 1.0f32), (1, 1.0), (2, 1.0), (0, -1.0)] {
            let mut s = RigidBodyState::default();
            s.roll_pitch_yaw_rad[axis] = 0.1 * sign;
            let out = c.update(&TrajectorySample::default(), &s).unwrap();
            let t = [out.demand.roll, out.demand.pitch, out.demand.yaw];
            assert!(t[axis] * sign < 0.0, "axis {axis}: {t:?}");
            assert_relative_eq!(
                out.attitude_error[axis],
                0.1f32.sin() * sign,
                epsilon = 1e-5
            );
        }
    }

    #[test]
    fn refuses_bad_config_and_input() {
        let mut cfg = GeometricConfig::ardrone();
        cfg.max_tilt_rad = 2.0;
        assert_eq!(
            GeometricController::new(cfg),
            Err(GeometricError::InvalidConfig {
                field: "max_tilt_rad"
            })
        );
        let c = GeometricController::new(GeometricConfig::ardrone()).unwrap();
        let mut s = RigidBodyState::default();
        s.velocity_m_s[1] = f32::NAN;
        assert_eq!(
            c.update(&TrajectorySample::default(), &s),
            Err(GeometricError::NonFiniteInput)
        );
    }
}
