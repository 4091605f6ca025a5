//! Rotor forces (equations 2.16, 2.17), the X geometry and the allocation matrix of 2.18 with
//! its exact inverse. Generic over the scalar so that f32 firmware and the f64 plant share it.

use core::fmt;

use nalgebra::{Matrix4, RealField, Vector3, Vector4};

/// The four motors, numbered as in the thesis (equation 2.18, motors 1..4) and the driver
/// (m0..m3): index 0..3 = front-left, front-right, rear-right, rear-left.
///
/// # Example
/// ```
/// use quad_dynamics::{Motor, Spin};
/// assert_eq!(Motor::ALL[2], Motor::RearRight);
/// assert_eq!(Motor::RearRight.index(), 2);
/// assert_eq!(Motor::FrontLeft.spin(), Spin::Clockwise);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Motor {
    /// Motor 0 (thesis motor 1): front left, spins clockwise seen from above.
    FrontLeft = 0,
    /// Motor 1 (thesis motor 2): front right, counter-clockwise.
    FrontRight = 1,
    /// Motor 2 (thesis motor 3): rear right, clockwise.
    RearRight = 2,
    /// Motor 3 (thesis motor 4): rear left, counter-clockwise.
    RearLeft = 3,
}

/// Spin direction of a rotor seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Spin {
    /// Clockwise seen from above: the rotor's angular velocity points down (-z), its drag
    /// torque on the body points up (+z, yaw left).
    Clockwise,
    /// Counter-clockwise seen from above: drag torque on the body points down (-z).
    CounterClockwise,
}

impl Motor {
    /// All motors in index order.
    pub const ALL: [Motor; 4] = [
        Motor::FrontLeft,
        Motor::FrontRight,
        Motor::RearRight,
        Motor::RearLeft,
    ];

    /// Index 0..3 into motor arrays.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Spin direction: 0 and 2 clockwise, 1 and 3 counter-clockwise (seen from above).
    pub fn spin(self) -> Spin {
        match self {
            Motor::FrontLeft | Motor::RearRight => Spin::Clockwise,
            Motor::FrontRight | Motor::RearLeft => Spin::CounterClockwise,
        }
    }

    /// Signs `(sx, sy)` of the rotor position in the body frame (x forward, y left): the rotor
    /// sits at `(sx, sy, 0) * arm_length / sqrt(2)` (X geometry, arms at 45 degrees).
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::Motor;
    /// assert_eq!(Motor::FrontRight.position_signs(), (1, -1));
    /// ```
    pub fn position_signs(self) -> (i8, i8) {
        match self {
            Motor::FrontLeft => (1, 1),
            Motor::FrontRight => (1, -1),
            Motor::RearRight => (-1, -1),
            Motor::RearLeft => (-1, 1),
        }
    }

    /// Sign of this rotor's drag torque about body z: +1 for clockwise rotors (the reaction
    /// of a clockwise rotor turns the body counter-clockwise, i.e. yaw left, +z).
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::Motor;
    /// assert_eq!(Motor::RearRight.yaw_sign(), 1);
    /// assert_eq!(Motor::RearLeft.yaw_sign(), -1);
    /// ```
    pub fn yaw_sign(self) -> i8 {
        match self.spin() {
            Spin::Clockwise => 1,
            Spin::CounterClockwise => -1,
        }
    }
}

/// Net thrust and body torque of the rotors (equation 2.18), body frame.
///
/// `thrust_n` along body +z (N); `torque_n_m` = (roll, pitch, yaw) torque about body x, y, z
/// (N m). Positive roll torque lowers the right side, positive pitch torque lowers the nose,
/// positive yaw torque turns the nose left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench<T: nalgebra::Scalar> {
    /// Total thrust F along body +z, N.
    pub thrust_n: T,
    /// Torque (tau_r, tau_p, tau_y) about body x, y, z, N m.
    pub torque_n_m: Vector3<T>,
}

impl<T: RealField + Copy> Wrench<T> {
    /// A wrench from thrust (N) and the three body torques (N m).
    pub fn new(thrust_n: T, roll_n_m: T, pitch_n_m: T, yaw_n_m: T) -> Self {
        Self {
            thrust_n,
            torque_n_m: Vector3::new(roll_n_m, pitch_n_m, yaw_n_m),
        }
    }

    /// No thrust, no torque.
    pub fn zero() -> Self {
        Self {
            thrust_n: T::zero(),
            torque_n_m: Vector3::zeros(),
        }
    }

    /// As the vector `[F, tau_r, tau_p, tau_y]`.
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::Wrench;
    /// let w = Wrench::new(4.0_f32, 0.1, 0.2, 0.3);
    /// assert_eq!(Wrench::from_vector(&w.to_vector()), w);
    /// ```
    pub fn to_vector(&self) -> Vector4<T> {
        Vector4::new(
            self.thrust_n,
            self.torque_n_m.x,
            self.torque_n_m.y,
            self.torque_n_m.z,
        )
    }

    /// From the vector `[F, tau_r, tau_p, tau_y]`.
    pub fn from_vector(v: &Vector4<T>) -> Self {
        Self::new(v.x, v.y, v.z, v.w)
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.thrust_n.is_finite() && self.torque_n_m.iter().all(|x| x.is_finite())
    }
}

/// Error building an [`Allocation`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum AllocationError {
    /// The thrust coefficient b was not finite and positive.
    ThrustCoefficient,
    /// The drag coefficient d was not finite and positive.
    DragCoefficient,
    /// The arm length was not finite and positive.
    ArmLength,
}

impl fmt::Display for AllocationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::ThrustCoefficient => "thrust coefficient b must be finite and > 0",
            Self::DragCoefficient => "drag coefficient d must be finite and > 0",
            Self::ArmLength => "arm length must be finite and > 0",
        })
    }
}

impl core::error::Error for AllocationError {}

/// The allocation matrix M of equation 2.18 for the X geometry, from rotor speeds squared to
/// thrust and torques, and its exact inverse:
///
/// ```text
/// [F    ]   [  b    b    b    b ] [W0]     W_i = Omega_i^2 (rad^2/s^2)
/// [tau_r] = [  k   -k   -k    k ] [W1]     k   = b l / sqrt(2)
/// [tau_p]   [ -k   -k    k    k ] [W2]
/// [tau_y]   [  d   -d    d   -d ] [W3]
/// ```
///
/// with rotor thrust `F_i = b Omega_i^2` (2.16) and drag torque `tau_i = d Omega_i^2` (2.17),
/// motors 0..3 = front-left, front-right, rear-right, rear-left, 0 and 2 clockwise. The rows are
/// mutually orthogonal, so `M^-1 = M^T diag(1/(4b^2), 1/(4k^2), 1/(4k^2), 1/(4d^2))` exactly.
///
/// `Omega` is whichever shaft speed b and d refer to: [`crate::ArDrone::allocation`] uses the
/// motor shaft (as the motor command map and the controller do).
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::{Allocation, Wrench};
/// let a = Allocation::new(1e-7_f32, 3e-9, 0.2).unwrap();
/// let w = Wrench::new(4.0, 0.01, -0.02, 0.001);
/// let sq = a.speed_squared_from_wrench(&w);
/// let back = a.wrench_from_speed_squared(&sq);
/// assert_relative_eq!(back.thrust_n, 4.0, max_relative = 1e-5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation<T> {
    thrust_coefficient: T,
    drag_coefficient: T,
    arm_length_m: T,
}

impl<T: RealField + Copy> Allocation<T> {
    /// Allocation for thrust coefficient `b` (N s^2/rad^2), drag coefficient `d`
    /// (N m s^2/rad^2) and arm length `l` (m, rotor axis to centre of mass).
    ///
    /// # Errors
    /// An [`AllocationError`] naming the first argument that is not finite and positive.
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::{Allocation, AllocationError};
    /// assert!(Allocation::new(1e-7_f64, 3e-9, 0.2).is_ok());
    /// assert_eq!(Allocation::new(1e-7_f64, 3e-9, -0.2), Err(AllocationError::ArmLength));
    /// ```
    pub fn new(
        thrust_coefficient: T,
        drag_coefficient: T,
        arm_length_m: T,
    ) -> Result<Self, AllocationError> {
        let ok = |x: T| x.is_finite() && x > T::zero();
        if !ok(thrust_coefficient) {
            return Err(AllocationError::ThrustCoefficient);
        }
        if !ok(drag_coefficient) {
            return Err(AllocationError::DragCoefficient);
        }
        if !ok(arm_length_m) {
            return Err(AllocationError::ArmLength);
        }
        Ok(Self {
            thrust_coefficient,
            drag_coefficient,
            arm_length_m,
        })
    }

    /// Thrust coefficient b, N s^2/rad^2.
    pub fn thrust_coefficient(&self) -> T {
        self.thrust_coefficient
    }

    /// Drag coefficient d, N m s^2/rad^2.
    pub fn drag_coefficient(&self) -> T {
        self.drag_coefficient
    }

    /// Arm length l, m.
    pub fn arm_length_m(&self) -> T {
        self.arm_length_m
    }

    /// Roll/pitch lever coefficient `k = b l / sqrt(2)`, N m s^2/rad^2.
    fn lever(&self) -> T {
        self.thrust_coefficient
            * self.arm_length_m
            * T::from_subset(&core::f64::consts::FRAC_1_SQRT_2)
    }

    /// The matrix M (see the type's doc).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::Allocation;
    /// let a = Allocation::new(2.0_f64, 0.5, 1.0).unwrap();
    /// assert_relative_eq!(a.matrix() * a.inverse_matrix(), nalgebra::Matrix4::identity(), epsilon = 1e-14);
    /// ```
    pub fn matrix(&self) -> Matrix4<T> {
        let b = self.thrust_coefficient;
        let d = self.drag_coefficient;
        let k = self.lever();
        // Column j is motor j (built from arrays, not by indexing: no bounds-check panic path
        // in firmware).
        Matrix4::from(per_motor(|motor| {
            let (sx, sy) = motor.position_signs();
            // Torque of thrust b W e_z at r = (x, y, 0): r x F = (y F, -x F, 0).
            [b, k * sign(sy), -k * sign(sx), d * sign(motor.yaw_sign())]
        }))
    }

    /// The exact inverse `M^-1` (closed form, see the type's doc).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::Allocation;
    /// let a = Allocation::new(1e-7_f64, 3e-9, 0.2).unwrap();
    /// assert_relative_eq!(a.inverse_matrix(), a.matrix().try_inverse().unwrap(), max_relative = 1e-9);
    /// ```
    pub fn inverse_matrix(&self) -> Matrix4<T> {
        // M^T diag(1/(4b^2), 1/(4k^2), 1/(4k^2), 1/(4d^2)) entry by entry: +-1/(4b), +-1/(4k),
        // +-1/(4d). Written this way, not as M^T times the squared scales, so that no
        // intermediate b^2 or d^2 underflows (f32 coefficients below ~1e-19 would otherwise
        // give infinities and then NaN wrenches).
        let four = T::from_subset(&4.0);
        let inv_b = T::one() / (four * self.thrust_coefficient);
        let inv_k = T::one() / (four * self.lever());
        let inv_d = T::one() / (four * self.drag_coefficient);
        // Row j is motor j; the matrix is built column by column (column-major arrays).
        Matrix4::from([
            per_motor(|_| inv_b),
            per_motor(|motor| inv_k * sign(motor.position_signs().1)),
            per_motor(|motor| -inv_k * sign(motor.position_signs().0)),
            per_motor(|motor| inv_d * sign(motor.yaw_sign())),
        ])
    }

    /// Thrust and torques (2.18) from rotor speeds squared `Omega_i^2` (rad^2/s^2), motors
    /// 0..3. Any finite input is accepted (negative "squares" give the linear extension).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::Allocation;
    /// let a = Allocation::new(1.0_f64, 0.1, core::f64::consts::SQRT_2).unwrap();
    /// // Speed up the left motors (0 and 3): positive roll torque (right side down).
    /// let w = a.wrench_from_speed_squared(&[2.0, 1.0, 1.0, 2.0]);
    /// assert_relative_eq!(w.torque_n_m.x, 2.0, epsilon = 1e-15);
    /// ```
    pub fn wrench_from_speed_squared(&self, speed_squared: &[T; 4]) -> Wrench<T> {
        let v = self.matrix() * Vector4::from(*speed_squared);
        Wrench::from_vector(&v)
    }

    /// Thrust and torques from rotor speeds `Omega_i` (rad/s): squares them, then as
    /// [`Allocation::wrench_from_speed_squared`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::Allocation;
    /// let a = Allocation::new(1e-7_f64, 3e-9, 0.2).unwrap();
    /// let w = a.wrench_from_speed(&[3000.0; 4]);
    /// assert_relative_eq!(w.thrust_n, 4.0 * 1e-7 * 9e6, max_relative = 1e-14);
    /// assert_relative_eq!(w.torque_n_m.norm(), 0.0);
    /// ```
    pub fn wrench_from_speed(&self, speed_rad_s: &[T; 4]) -> Wrench<T> {
        let sq = speed_rad_s.map(|w| w * w);
        self.wrench_from_speed_squared(&sq)
    }

    /// Rotor speeds squared (rad^2/s^2) that produce the wrench exactly, `M^-1 [F, tau]`.
    /// Entries can be negative for a wrench the rotors cannot produce; the caller decides how
    /// to saturate (see [`Allocation::speed_from_wrench`]).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{Allocation, Wrench};
    /// let a = Allocation::new(1.0_f64, 0.1, 1.0).unwrap();
    /// // A pure yaw torque: clockwise motors 0 and 2 up, 1 and 3 down, by tau / (4 d).
    /// let sq = a.speed_squared_from_wrench(&Wrench::new(0.0, 0.0, 0.0, 0.4));
    /// assert_relative_eq!(sq[0], 1.0, epsilon = 1e-15);
    /// assert_relative_eq!(sq[1], -1.0, epsilon = 1e-15);
    /// ```
    pub fn speed_squared_from_wrench(&self, wrench: &Wrench<T>) -> [T; 4] {
        let v = self.inverse_matrix() * wrench.to_vector();
        [v.x, v.y, v.z, v.w]
    }

    /// Rotor speeds (rad/s) for a wrench: `sqrt(max(0, W_i))` of
    /// [`Allocation::speed_squared_from_wrench`]. Exact when every `W_i >= 0`; otherwise the
    /// unreachable part is clipped at zero speed. Returns also whether clipping happened.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{Allocation, Wrench};
    /// let a = Allocation::new(1e-7_f64, 3e-9, 0.2).unwrap();
    /// let (w, clipped) = a.speed_from_wrench(&Wrench::new(4.0, 0.0, 0.0, 0.0));
    /// assert!(!clipped);
    /// assert_relative_eq!(w[0], (1e7_f64).sqrt(), max_relative = 1e-12);
    /// ```
    pub fn speed_from_wrench(&self, wrench: &Wrench<T>) -> ([T; 4], bool) {
        let sq = self.speed_squared_from_wrench(wrench);
        let mut clipped = false;
        let speed = sq.map(|s| {
            if s < T::zero() {
                clipped = true;
                T::zero()
            } else {
                s.sqrt()
            }
        });
        (speed, clipped)
    }
}

/// `[f(FrontLeft), f(FrontRight), f(RearRight), f(RearLeft)]`: one value per motor in index
/// order.
fn per_motor<U>(f: impl Fn(Motor) -> U) -> [U; 4] {
    let [m0, m1, m2, m3] = Motor::ALL;
    [f(m0), f(m1), f(m2), f(m3)]
}

fn sign<T: RealField + Copy>(s: i8) -> T {
    if s >= 0 { T::one() } else { -T::one() }
}
