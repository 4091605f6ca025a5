//! The equations of motion and the RK4 stages on plain numbers: the inner loop of
//! [`crate::Model::step_in_wind`], which a simulator calls at every plant tick.
//!
//! Every operation is the one nalgebra performs for the vector form (cross products,
//! quaternion products and rotations, norms), in nalgebra's order, so the results are the same
//! bit for bit, signed zeros included (`model/tests.rs` compares them with the vector form). What
//! changes is the shape of the code: the four stages of a step are one function over local
//! numbers the optimiser keeps in registers, where the vector form went through memory at each
//! stage (partial vector loads of what was just stored, which the processor cannot forward).
//!
//! Quaternions are `[i, j, k, w]`, nalgebra's storage order.

use nalgebra::{ComplexField, Quaternion, UnitQuaternion, Vector3};

use crate::air::AirResistance;
use crate::state::{State, StateDerivative};

pub(crate) type V3 = [f64; 3];
pub(crate) type Q4 = [f64; 4];

/// `a x b` (nalgebra's `Matrix::cross`).
#[inline(always)]
pub(crate) fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `q v` for a unit quaternion `q` (nalgebra's `UnitQuaternion * Vector3`):
/// `t = 2 (q_v x v)`, `t q_w + q_v x t + v`.
#[inline(always)]
pub(crate) fn rotate(q: &Q4, v: &V3) -> V3 {
    let qv = [q[0], q[1], q[2]];
    let c = cross(&qv, v);
    let t = [c[0] * 2.0, c[1] * 2.0, c[2] * 2.0];
    let c2 = cross(&qv, &t);
    [
        t[0] * q[3] + c2[0] + v[0],
        t[1] * q[3] + c2[1] + v[1],
        t[2] * q[3] + c2[2] + v[2],
    ]
}

/// `q^-1 v` (nalgebra's `UnitQuaternion::inverse`, the conjugate, then the rotation).
#[inline(always)]
pub(crate) fn rotate_back(q: &Q4, v: &V3) -> V3 {
    rotate(&[-q[0], -q[1], -q[2], q[3]], v)
}

/// `a b` (nalgebra's `Quaternion * Quaternion`), `[i, j, k, w]`.
#[inline(always)]
fn quaternion_product(a: &Q4, b: &Q4) -> Q4 {
    let w = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
    let i = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
    let j = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
    let k = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
    [i, j, k, w]
}

/// True when one of `v` is NaN or infinite: its exponent bits are all ones. Or-ing the tests
/// is integer work with one branch at the end, without the dependency chain of a
/// floating-point sum of `x * 0`.
#[inline(always)]
pub(crate) fn bad(v: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    v.iter()
        .fold(false, |acc, x| acc | (x.to_bits() & EXPONENT == EXPONENT))
}

/// A [`State`] as plain numbers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flat {
    pub(crate) position: V3,
    pub(crate) velocity: V3,
    pub(crate) attitude: Q4,
    pub(crate) rate: V3,
    pub(crate) motor: Q4,
}

/// A [`StateDerivative`] as plain numbers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FlatDerivative {
    pub(crate) velocity_earth: V3,
    pub(crate) acceleration: V3,
    pub(crate) attitude_rate: Q4,
    pub(crate) angular_acceleration: V3,
    pub(crate) motor_acceleration: Q4,
}

#[inline(always)]
pub(crate) fn v3(v: &Vector3<f64>) -> V3 {
    [v.x, v.y, v.z]
}

#[inline(always)]
fn vector(v: &V3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

#[inline(always)]
fn q4(q: &Quaternion<f64>) -> Q4 {
    [q.coords.x, q.coords.y, q.coords.z, q.coords.w]
}

#[inline(always)]
fn quaternion(q: &Q4) -> Quaternion<f64> {
    Quaternion::new(q[3], q[0], q[1], q[2])
}

impl Flat {
    #[inline(always)]
    pub(crate) fn of(s: &State) -> Self {
        Self {
            position: v3(&s.position_m),
            velocity: v3(&s.velocity_body_m_s),
            attitude: q4(s.attitude.quaternion()),
            rate: v3(&s.angular_velocity_body_rad_s),
            motor: s.motor_speed_rad_s,
        }
    }

    #[inline(always)]
    pub(crate) fn state(&self) -> State {
        State {
            position_m: vector(&self.position),
            velocity_body_m_s: vector(&self.velocity),
            // Already unit: the quaternion a step produces was normalised by `advanced`, and
            // the one of `of` came from a State.
            attitude: UnitQuaternion::new_unchecked(quaternion(&self.attitude)),
            angular_velocity_body_rad_s: vector(&self.rate),
            motor_speed_rad_s: self.motor,
        }
    }

    /// Into `s`, field by field (no copy of a whole [`State`] through memory).
    #[inline(always)]
    pub(crate) fn write_to(&self, s: &mut State) {
        s.position_m = vector(&self.position);
        s.velocity_body_m_s = vector(&self.velocity);
        s.attitude = UnitQuaternion::new_unchecked(quaternion(&self.attitude));
        s.angular_velocity_body_rad_s = vector(&self.rate);
        s.motor_speed_rad_s = self.motor;
    }

    /// [`State::is_finite`] of [`Flat::state`].
    #[inline(always)]
    pub(crate) fn is_finite(&self) -> bool {
        !(bad(&self.position)
            | bad(&self.velocity)
            | bad(&self.attitude)
            | bad(&self.rate)
            | bad(&self.motor))
    }

    /// `x + h x_dot` with the quaternion renormalised ([`State::advanced`]): nalgebra's
    /// `new_normalize`, the norm `sqrt((i^2 + k^2) + (j^2 + w^2))` and each part divided by it.
    #[inline(always)]
    pub(crate) fn advanced(&self, d: &FlatDerivative, h: f64) -> Self {
        let mut motor = self.motor;
        for (m, dm) in motor.iter_mut().zip(d.motor_acceleration.iter()) {
            *m += h * dm;
        }
        let step3 = |x: &V3, dx: &V3| [x[0] + dx[0] * h, x[1] + dx[1] * h, x[2] + dx[2] * h];
        let q = &self.attitude;
        let dq = &d.attitude_rate;
        let q = [
            q[0] + dq[0] * h,
            q[1] + dq[1] * h,
            q[2] + dq[2] * h,
            q[3] + dq[3] * h,
        ];
        let n = ComplexField::sqrt((q[0] * q[0] + q[2] * q[2]) + (q[1] * q[1] + q[3] * q[3]));
        Self {
            position: step3(&self.position, &d.velocity_earth),
            velocity: step3(&self.velocity, &d.acceleration),
            attitude: [q[0] / n, q[1] / n, q[2] / n, q[3] / n],
            rate: step3(&self.rate, &d.angular_acceleration),
            motor,
        }
    }
}

impl FlatDerivative {
    #[inline(always)]
    pub(crate) fn of(d: &StateDerivative) -> Self {
        Self {
            velocity_earth: v3(&d.velocity_earth_m_s),
            acceleration: v3(&d.acceleration_body_m_s2),
            attitude_rate: q4(&d.attitude_rate),
            angular_acceleration: v3(&d.angular_acceleration_body_rad_s2),
            motor_acceleration: d.motor_acceleration_rad_s2,
        }
    }

    #[inline(always)]
    pub(crate) fn derivative(&self) -> StateDerivative {
        StateDerivative {
            velocity_earth_m_s: vector(&self.velocity_earth),
            acceleration_body_m_s2: vector(&self.acceleration),
            attitude_rate: quaternion(&self.attitude_rate),
            angular_acceleration_body_rad_s2: vector(&self.angular_acceleration),
            motor_acceleration_rad_s2: self.motor_acceleration,
        }
    }

    /// The RK4 slope `(k1 + 2 k2 + 2 k3 + k4) / 6`, in the orders of the vector form: the
    /// vectors and the quaternion as `(k1 + (k2 + k3) 2 + k4) / 6`, the motors as
    /// `(k1 + 2 k2 + 2 k3 + k4) / 6` left to right.
    #[inline(always)]
    pub(crate) fn rk4_weighted(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        fn vectors<const N: usize>(
            a: &[f64; N],
            b: &[f64; N],
            c: &[f64; N],
            d: &[f64; N],
        ) -> [f64; N] {
            let mut out = [0.0; N];
            for i in 0..N {
                out[i] = (a[i] + (b[i] + c[i]) * 2.0 + d[i]) / 6.0;
            }
            out
        }
        let mut motor = [0.0; 4];
        for (i, m) in motor.iter_mut().enumerate() {
            let (a, b, c, d) = (
                k1.motor_acceleration[i],
                k2.motor_acceleration[i],
                k3.motor_acceleration[i],
                k4.motor_acceleration[i],
            );
            *m = (a + 2.0 * b + 2.0 * c + d) / 6.0;
        }
        Self {
            velocity_earth: vectors(
                &k1.velocity_earth,
                &k2.velocity_earth,
                &k3.velocity_earth,
                &k4.velocity_earth,
            ),
            acceleration: vectors(
                &k1.acceleration,
                &k2.acceleration,
                &k3.acceleration,
                &k4.acceleration,
            ),
            attitude_rate: vectors(
                &k1.attitude_rate,
                &k2.attitude_rate,
                &k3.attitude_rate,
                &k4.attitude_rate,
            ),
            angular_acceleration: vectors(
                &k1.angular_acceleration,
                &k2.angular_acceleration,
                &k3.angular_acceleration,
                &k4.angular_acceleration,
            ),
            motor_acceleration: motor,
        }
    }
}

/// `q (0, omega) / 2` (quaternion kinematics), as nalgebra computes
/// `q * Quaternion::from_imag(omega) * 0.5`.
#[inline(always)]
pub(crate) fn attitude_rate(q: &Q4, omega: &V3) -> Q4 {
    let p = quaternion_product(q, &[omega[0], omega[1], omega[2], 0.0]);
    [p[0] * 0.5, p[1] * 0.5, p[2] * 0.5, p[3] * 0.5]
}

/// Force and moment of the air resistance, body frame (the equations of
/// [`AirResistance::wrench_body`], which calls this).
#[inline(always)]
pub(crate) fn aero(air: &AirResistance, v: &V3, rotor_speed_sum_rad_s: f64) -> (V3, V3) {
    let s = rotor_speed_sum_rad_s;
    let mut force = [
        -air.rotor_drag_x_n_s2_per_m_rad * s * v[0],
        -air.rotor_drag_y_n_s2_per_m_rad * s * v[1],
        0.0,
    ];
    if air.body_drag_area_m2 != 0.0 {
        let norm = ComplexField::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        let k = 0.5 * air.air_density_kg_m3 * air.body_drag_area_m2 * norm;
        for (f, vi) in force.iter_mut().zip(v) {
            *f -= vi * k;
        }
    }
    let k = air.flapping_moment_n_m_s2_per_m_rad * s;
    (force, [k * v[1], -k * v[0], 0.0])
}
