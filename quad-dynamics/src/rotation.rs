//! ZYX Euler angles, the rotation matrix R of equation 2.6, the Euler-rate map T of 2.8 and its
//! inverse (A.5), and angle wrapping.

use core::fmt;

use nalgebra::{Matrix3, RealField, Rotation3, UnitQuaternion, Vector3};

/// Roll, pitch and yaw of the body frame relative to the earth frame, ZYX order (equation 2.2).
///
/// The body frame is rotated from the earth frame by yaw `psi` about earth z, then pitch
/// `theta` about the new y, then roll `phi` about the new x, so that
/// `R = Rz(psi) Ry(theta) Rx(phi)` maps body-frame vectors into the earth frame (equation 2.5).
///
/// Frames: body x forward, y left, z up; earth z up. Signs: positive roll lowers the right
/// side, positive pitch lowers the nose (and tilts the thrust toward earth +x), positive yaw
/// turns the nose left (counter-clockwise seen from above). Units: rad. Any finite values are
/// accepted; pitch is meaningful in [-pi/2, pi/2] (see [`EulerAngles::from_rotation_matrix`]).
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::EulerAngles;
/// // Pitch 10 degrees nose down: the body z axis (thrust) leans toward earth +x.
/// let a = EulerAngles::new(0.0_f64, 10f64.to_radians(), 0.0);
/// let thrust_dir = a.rotation_matrix() * nalgebra::Vector3::z();
/// assert_relative_eq!(thrust_dir.x, 10f64.to_radians().sin(), epsilon = 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EulerAngles<T> {
    /// Roll `phi` about body x, rad.
    pub roll: T,
    /// Pitch `theta` about the intermediate y axis, rad (positive: nose down).
    pub pitch: T,
    /// Yaw `psi` about earth z, rad (positive: nose left).
    pub yaw: T,
}

/// Error of the Euler-angle maps.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum RotationError {
    /// The Euler-rate map T (equation 2.8) is singular: `|cos(pitch)|` is below the threshold
    /// (gimbal lock at pitch = +-pi/2, where roll and yaw rates are not defined).
    GimbalLock,
    /// An angle (or, for [`crate::RollPitchTrig::euler_rates`], a rate, sine or cosine) was NaN
    /// or infinite.
    NonFinite,
    /// Finite inputs gave Euler rates beyond the range of the float type.
    Overflow,
}

impl fmt::Display for RotationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::GimbalLock => f.write_str(
                "Euler-rate map singular: pitch is at +-90 degrees (gimbal lock), cos(pitch) ~ 0",
            ),
            Self::NonFinite => f.write_str("Euler angle or rate is NaN or infinite"),
            Self::Overflow => f.write_str("Euler rates overflow the float range"),
        }
    }
}

impl core::error::Error for RotationError {}

impl<T: RealField + Copy> EulerAngles<T> {
    /// Angles from roll `phi`, pitch `theta`, yaw `psi` in rad.
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::EulerAngles;
    /// let a = EulerAngles::new(0.1_f32, 0.2, 0.3);
    /// assert_eq!((a.roll, a.pitch, a.yaw), (0.1, 0.2, 0.3));
    /// ```
    pub fn new(roll: T, pitch: T, yaw: T) -> Self {
        Self { roll, pitch, yaw }
    }

    /// True when all three angles are finite.
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::EulerAngles;
    /// assert!(EulerAngles::new(0.0, 0.0, 1.0_f64).is_finite());
    /// assert!(!EulerAngles::new(f64::NAN, 0.0, 1.0).is_finite());
    /// ```
    pub fn is_finite(&self) -> bool {
        self.roll.is_finite() && self.pitch.is_finite() && self.yaw.is_finite()
    }

    /// The rotation matrix R of equation 2.6, from body frame to earth frame:
    /// `v_earth = R v_body` (equation 2.5); `R^T` maps earth to body.
    ///
    /// ```text
    ///     [ cψcθ   cψsθsφ - sψcφ   cψsθcφ + sψsφ ]
    /// R = [ sψcθ   sψsθsφ + cψcφ   sψsθcφ - cψsφ ]  = Rz(ψ) Ry(θ) Rx(φ)
    ///     [ -sθ    cθsφ            cθcφ          ]
    /// ```
    /// Orthonormal with determinant 1 for every finite angle.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// // Yaw 90 degrees: body x (forward) points along earth y.
    /// let r = EulerAngles::new(0.0, 0.0, core::f64::consts::FRAC_PI_2).rotation_matrix();
    /// let fwd = r * nalgebra::Vector3::x();
    /// assert_relative_eq!(fwd, nalgebra::Vector3::y(), epsilon = 1e-15);
    /// ```
    pub fn rotation_matrix(&self) -> Matrix3<T> {
        let (sf, cf) = self.roll.sin_cos();
        let (st, ct) = self.pitch.sin_cos();
        let (sp, cp) = self.yaw.sin_cos();
        Matrix3::new(
            cp * ct,
            cp * st * sf - sp * cf,
            cp * st * cf + sp * sf,
            sp * ct,
            sp * st * sf + cp * cf,
            sp * st * cf - cp * sf,
            -st,
            ct * sf,
            ct * cf,
        )
    }

    /// The same rotation as a unit quaternion (body to earth), as used inside the integrator.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// let a = EulerAngles::new(0.3_f64, -0.2, 1.0);
    /// let q = a.to_quaternion();
    /// assert_relative_eq!(q.to_rotation_matrix().into_inner(), a.rotation_matrix(), epsilon = 1e-14);
    /// ```
    pub fn to_quaternion(&self) -> UnitQuaternion<T> {
        UnitQuaternion::from_euler_angles(self.roll, self.pitch, self.yaw)
    }

    /// Angles of a body-to-earth rotation matrix: `roll = atan2(R32, R33)`,
    /// `pitch = -asin(R31)` in [-pi/2, pi/2], `yaw = atan2(R21, R11)`; roll and yaw in
    /// (-pi, pi]. At gimbal lock (`|R31| = 1`) only `roll - yaw` (or `roll + yaw`) is defined;
    /// the split returned there is arbitrary but still reproduces R.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// let a = EulerAngles::new(0.3_f64, -0.2, 1.0);
    /// let b = EulerAngles::from_rotation_matrix(&a.rotation_matrix());
    /// assert_relative_eq!(b.roll, 0.3, epsilon = 1e-14);
    /// assert_relative_eq!(b.pitch, -0.2, epsilon = 1e-14);
    /// assert_relative_eq!(b.yaw, 1.0, epsilon = 1e-14);
    /// ```
    pub fn from_rotation_matrix(r: &Matrix3<T>) -> Self {
        let one = T::one();
        let s = (-r[(2, 0)]).clamp(-one, one);
        Self {
            roll: r[(2, 1)].atan2(r[(2, 2)]),
            pitch: s.asin(),
            yaw: r[(1, 0)].atan2(r[(0, 0)]),
        }
    }

    /// Angles of a body-to-earth unit quaternion (see [`EulerAngles::from_rotation_matrix`]).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// let q = EulerAngles::new(0.1_f64, 0.2, -3.0).to_quaternion();
    /// assert_relative_eq!(EulerAngles::from_quaternion(&q).yaw, -3.0, epsilon = 1e-14);
    /// ```
    pub fn from_quaternion(q: &UnitQuaternion<T>) -> Self {
        Self::from_rotation_matrix(q.to_rotation_matrix().matrix())
    }

    /// The map T of equation 2.8 (A.6) from body rates to Euler-angle rates:
    /// `[phi_dot, theta_dot, psi_dot] = T [p, q, r]`.
    ///
    /// ```text
    ///     [ 1   sφ tθ    cφ tθ  ]
    /// T = [ 0   cφ       -sφ    ]
    ///     [ 0   sφ / cθ  cφ / cθ ]
    /// ```
    /// Singular at pitch = +-pi/2 (`cos(theta) = 0`): returns [`RotationError::GimbalLock`]
    /// when `|cos(theta)| <= sqrt(epsilon)` of `T` (1.5e-8 for f64, 3.5e-4 for f32). The
    /// integrator never uses T: it integrates a unit quaternion, which has no singularity.
    ///
    /// # Errors
    /// [`RotationError::GimbalLock`] near the singularity, [`RotationError::NonFinite`] for a
    /// NaN or infinite angle.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// let a = EulerAngles::new(0.4_f64, 0.3, 0.0);
    /// let t = a.euler_rate_matrix().unwrap();
    /// assert_relative_eq!(t * a.body_rate_matrix(), nalgebra::Matrix3::identity(), epsilon = 1e-14);
    /// assert!(EulerAngles::new(0.0, core::f64::consts::FRAC_PI_2, 0.0).euler_rate_matrix().is_err());
    /// ```
    pub fn euler_rate_matrix(&self) -> Result<Matrix3<T>, RotationError> {
        if !self.is_finite() {
            return Err(RotationError::NonFinite);
        }
        let (sf, cf) = self.roll.sin_cos();
        let (st, ct) = self.pitch.sin_cos();
        if ct.abs() <= T::default_epsilon().sqrt() {
            return Err(RotationError::GimbalLock);
        }
        let tt = st / ct;
        let z = T::zero();
        Ok(Matrix3::new(
            T::one(),
            sf * tt,
            cf * tt,
            z,
            cf,
            -sf,
            z,
            sf / ct,
            cf / ct,
        ))
    }

    /// The inverse map `T^-1` of equation A.5 from Euler-angle rates to body rates:
    /// `[p, q, r] = T^-1 [phi_dot, theta_dot, psi_dot]`. Defined for every angle (it loses
    /// rank at pitch = +-pi/2, where T does not exist).
    ///
    /// ```text
    ///        [ 1   0     -sθ   ]
    /// T^-1 = [ 0   cφ    sφ cθ ]
    ///        [ 0   -sφ   cφ cθ ]
    /// ```
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// // Level: a pure yaw rate is a pure body r.
    /// let w = EulerAngles::new(0.0_f64, 0.0, 0.0).body_rate_matrix() * nalgebra::Vector3::new(0.0, 0.0, 2.0);
    /// assert_relative_eq!(w, nalgebra::Vector3::new(0.0, 0.0, 2.0));
    /// ```
    pub fn body_rate_matrix(&self) -> Matrix3<T> {
        let (sf, cf) = self.roll.sin_cos();
        let (st, ct) = self.pitch.sin_cos();
        let z = T::zero();
        Matrix3::new(T::one(), z, -st, z, cf, sf * ct, z, -sf, cf * ct)
    }

    /// Euler-angle rates `[phi_dot, theta_dot, psi_dot]` (rad/s) from body rates
    /// `[p, q, r]` (rad/s): `T body_rate` (equation 2.7).
    ///
    /// # Errors
    /// As [`EulerAngles::euler_rate_matrix`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// let rates = EulerAngles::new(0.0_f64, 0.0, 0.0)
    ///     .euler_rates(&nalgebra::Vector3::new(0.1, 0.2, 0.3)).unwrap();
    /// assert_relative_eq!(rates, nalgebra::Vector3::new(0.1, 0.2, 0.3));
    /// ```
    pub fn euler_rates(&self, body_rate_rad_s: &Vector3<T>) -> Result<Vector3<T>, RotationError> {
        Ok(self.euler_rate_matrix()? * body_rate_rad_s)
    }

    /// Each angle wrapped into (-pi, pi] by [`wrap_angle`]. This changes the angles, not the
    /// rotation, except that a pitch outside [-pi/2, pi/2] stays as given (wrapped only).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::EulerAngles;
    /// let a = EulerAngles::new(7.0_f64, 0.1, -4.0).wrapped();
    /// assert_relative_eq!(a.roll, 7.0 - 2.0 * core::f64::consts::PI, epsilon = 1e-15);
    /// ```
    pub fn wrapped(&self) -> Self {
        Self::new(
            wrap_angle(self.roll),
            wrap_angle(self.pitch),
            wrap_angle(self.yaw),
        )
    }
}

/// An angle (rad) wrapped into (-pi, pi]: `x - 2 pi k` for the integer k that lands there.
///
/// The one definition of the angle wrap in the crate family, for f64 (the plant) and f32 (the
/// firmware path: yaw and the yaw error of the flight step).
///
/// The remainder of `x` by `2 pi` (as rounded to `T`) is computed exactly, as C's `fmod` does,
/// then folded into (-pi, pi] by one addition or subtraction of `2 pi`, which rounds once: the
/// result is within half an ulp of pi of the true wrap of `x`. The remainder uses only exact
/// doublings, halvings and Sterbenz subtractions (no `%`, which on the firmware target calls
/// a `fmodf` that drags in the panic machinery), and no libm.
///
/// Idempotent (`wrap_angle(wrap_angle(x)) == wrap_angle(x)` exactly: an angle already in range
/// is returned unchanged). NaN and infinities give NaN.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::wrap_angle;
/// use core::f64::consts::PI;
/// assert_relative_eq!(wrap_angle(3.0 * PI / 2.0), -PI / 2.0, epsilon = 1e-15);
/// assert_eq!(wrap_angle(-PI), PI); // -pi maps to +pi: the interval is (-pi, pi]
/// assert_eq!(wrap_angle(0.5_f32), 0.5);
/// ```
pub fn wrap_angle<T: RealField + Copy>(x: T) -> T {
    let pi = T::pi();
    if x > -pi && x <= pi {
        return x;
    }
    if !x.is_finite() {
        return x * T::zero(); // NaN for NaN and for +-inf
    }
    let two_pi = T::two_pi();
    let mut r = exact_remainder(x, two_pi);
    if r > pi {
        r -= two_pi;
    } else if r <= -pi {
        r += two_pi;
    }
    r
}

/// `x - y trunc(x / y)` exactly (C's `fmod`), for finite `x` and finite `y > 0`: the remainder
/// of a float by a float is representable, and each step below is exact. `y 2^k` (a doubling
/// or halving never rounds) is subtracted whenever it fits, and `r - s` with `s <= r < 2 s` is
/// exact (Sterbenz). At most one pass per binary exponent between `x` and `y`.
fn exact_remainder<T: RealField + Copy>(x: T, y: T) -> T {
    let two = T::one() + T::one();
    let mut r = x.abs();
    let mut s = y;
    // Largest y 2^k <= r (a doubling past the range gives inf, which is not <= r).
    while s * two <= r {
        s *= two;
    }
    while r >= y {
        if s <= r {
            r -= s;
        }
        s /= two;
    }
    if x < T::zero() { -r } else { r }
}

/// The elementary rotation matrices of Appendix A (A.1 to A.3) in the body-to-earth sense,
/// used to state the factorisation `R = Rz(psi) Ry(theta) Rx(phi)` in tests.
///
/// Returns `(Rz(yaw), Ry(pitch), Rx(roll))`, each a right-handed rotation by the angle.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::{elementary_rotations, EulerAngles};
/// let a = EulerAngles::new(0.2_f64, 0.5, -1.0);
/// let (rz, ry, rx) = elementary_rotations(&a);
/// assert_relative_eq!(rz * ry * rx, a.rotation_matrix(), epsilon = 1e-14);
/// ```
pub fn elementary_rotations<T: RealField + Copy>(
    angles: &EulerAngles<T>,
) -> (Matrix3<T>, Matrix3<T>, Matrix3<T>) {
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), angles.yaw).into_inner();
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), angles.pitch).into_inner();
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), angles.roll).into_inner();
    (rz, ry, rx)
}
