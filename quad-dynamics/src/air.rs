//! Air resistance: rotor drag (induced drag and blade flapping), the flapping moment and an
//! optional quadratic body drag, all acting on the velocity relative to the air.

use core::fmt;

use nalgebra::{ComplexField, Vector3};

/// Aerodynamic parameters of the airframe beyond thrust and rotor torque (thesis chapter 7,
/// "the air resistance force and torque", which the thesis' model leaves out).
///
/// With `v` the velocity of the centre of mass relative to the air, resolved in the body frame
/// (x forward, y left, z up), `v = R^T (v_earth - wind_earth)`, and `S = sum_i omega_i` the sum
/// of the four *motor shaft* speeds (rad/s, the speeds [`crate::State`] holds; the propellers
/// turn at 8/68 of them):
///
/// ```text
/// rotor drag      F_x = -mu_x S v_x,   F_y = -mu_y S v_y                 (body frame, N)
/// flapping moment M   = -k_m S (e_z x v) = k_m S (v_y, -v_x, 0)          (body frame, N m)
/// body drag       F   = -rho (C_d A) |v| v / 2                            (body frame, N)
/// ```
///
/// **Rotor drag.** A rotor moving edgewise through the air at speed `v` meets it faster on the
/// advancing blade than on the retreating one. Induced drag (the tilt of each blade element's
/// lift by the induced inflow) and blade flapping (the advancing blade climbs, tilting the
/// tip-path plane back, away from the relative wind) both give a horizontal force opposing `v`
/// that is linear in `v` and in the rotor speed: `F_i = -lambda omega_i v_h` per rotor (Martin
/// and Salaun, "The true role of accelerometer feedback in quadrotor control", ICRA 2010, eq. 9
/// to 12; Leishman, Macdonald, Beard and McLain, "Quadrotors and accelerometers", IEEE Control
/// Systems Magazine 34(1), 2014; Bristeau, Callou, Vissiere and Petit, IFAC 2011, the model
/// inside the AR.Drone's own velocity estimate). Summed over the four rotors that is
/// `-mu S v_h` with `mu = lambda`. The vertical component is left out: it is the thrust's own
/// dependence on climb rate, not a drag of this form.
///
/// **Flapping moment.** The rotor drag acts at the rotor hubs, a height `h` above the centre
/// of mass, so it has the moment `(0, 0, h) x (F_x, F_y, 0) = (-h F_y, h F_x, 0) =
/// h mu S (v_y, -v_x, 0)`; hub stiffness adds a moment of the same form from the flapped
/// tip-path plane. Together `M = k_m S (v_y, -v_x, 0)`, and with the force alone
/// `k_m = h mu`. Sign: forward velocity (`v_x > 0`) gives `M_y < 0`, nose up (positive pitch is
/// nose down), leftward velocity gives `M_x > 0`, which raises the left side: the moment
/// resists the tilt that makes the velocity. This is the "air resistance torque" the thesis
/// blames for its 3 to 4 degree roll and pitch deficit at speed (5.3.2).
///
/// **Body drag.** The hull's pressure drag, quadratic in `v`, in every direction.
///
/// Units in the names: `mu` in N per (m/s of air speed) per (rad/s of rotor speed), that is
/// N s^2/(m rad); `k_m` in N m per (m/s) per (rad/s), N m s^2/(m rad).
///
/// [`AirResistance::none`] (also the `Default`) is the thesis' drag-free model, and a
/// [`crate::Model`] with it computes exactly what it computed before this model existed.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use nalgebra::Vector3;
/// use quad_dynamics::AirResistance;
/// let air = AirResistance::ar_drone_estimate();
/// let s = 4.0 * 3054.4; // four rotors at the hover speed, rad/s
/// let w = air.wrench_body(&Vector3::new(1.0, 0.0, 0.0), s);
/// assert!(w.force_n.x < 0.0); // opposes the forward air speed
/// assert!(w.moment_n_m.y < 0.0); // nose up
/// assert_relative_eq!(w.force_n.x, -air.rotor_drag_x_n_s2_per_m_rad * s, max_relative = 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirResistance {
    /// Rotor drag `mu_x` along body x, N s^2/(m rad): N of force per m/s of air speed per
    /// rad/s of summed motor speed.
    pub rotor_drag_x_n_s2_per_m_rad: f64,
    /// Rotor drag `mu_y` along body y, N s^2/(m rad).
    pub rotor_drag_y_n_s2_per_m_rad: f64,
    /// Flapping moment `k_m`, N m s^2/(m rad): N m of moment per m/s of air speed per rad/s of
    /// summed motor speed.
    pub flapping_moment_n_m_s2_per_m_rad: f64,
    /// Quadratic body drag: drag coefficient times reference area `C_d A`, m^2 (0: none).
    pub body_drag_area_m2: f64,
    /// Air density `rho` for the body drag, kg/m^3.
    pub air_density_kg_m3: f64,
}

/// Sea-level air density of the standard atmosphere, kg/m^3.
pub const AIR_DENSITY_SEA_LEVEL_KG_M3: f64 = 1.225;

/// Height of the AR.Drone's rotor plane above its centre of mass assumed for
/// [`AirResistance::ar_drone_estimate`], m (not measured in the thesis).
pub const ROTOR_HEIGHT_ABOVE_CG_M: f64 = 0.02;

/// The lumped linear drag assumed for [`AirResistance::ar_drone_estimate`] at hover, N s/m:
/// the simulator's earlier body-drag estimate (a 15 degree tilt settling near 5.7 m/s).
pub const HOVER_LINEAR_DRAG_N_S_M: f64 = 0.2;

/// Why an [`AirResistance`] was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AirResistanceError {
    /// A rotor drag coefficient is not finite and non-negative.
    RotorDrag,
    /// The flapping moment coefficient is not finite and non-negative.
    FlappingMoment,
    /// The body drag area is not finite and non-negative.
    BodyDragArea,
    /// The air density is not finite and non-negative.
    AirDensity,
}

impl fmt::Display for AirResistanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::RotorDrag => "rotor drag coefficients must be finite and >= 0 N s^2/(m rad)",
            Self::FlappingMoment => {
                "flapping moment coefficient must be finite and >= 0 N m s^2/(m rad)"
            }
            Self::BodyDragArea => "body drag area must be finite and >= 0 m^2",
            Self::AirDensity => "air density must be finite and >= 0 kg/m^3",
        })
    }
}

impl core::error::Error for AirResistanceError {}

/// Aerodynamic force and moment in the body frame ([`AirResistance::wrench_body`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroWrench {
    /// Force on the centre of mass, body frame, N.
    pub force_n: Vector3<f64>,
    /// Moment about the centre of mass, body frame, N m.
    pub moment_n_m: Vector3<f64>,
}

impl AeroWrench {
    /// No force, no moment.
    pub fn zero() -> Self {
        Self {
            force_n: Vector3::zeros(),
            moment_n_m: Vector3::zeros(),
        }
    }
}

impl Default for AirResistance {
    /// [`AirResistance::none`].
    fn default() -> Self {
        Self::none()
    }
}

impl AirResistance {
    /// No air resistance: the thesis' drag-free model.
    pub const fn none() -> Self {
        Self {
            rotor_drag_x_n_s2_per_m_rad: 0.0,
            rotor_drag_y_n_s2_per_m_rad: 0.0,
            flapping_moment_n_m_s2_per_m_rad: 0.0,
            body_drag_area_m2: 0.0,
            air_density_kg_m3: AIR_DENSITY_SEA_LEVEL_KG_M3,
        }
    }

    /// An estimate for the AR.Drone 1 with its indoor hull, until the identification from
    /// flight logs replaces it.
    ///
    /// - `mu_x = mu_y = 0.2 N s/m / (4 x 3054.4 rad/s) = 1.637e-5 N s^2/(m rad)`: the lumped
    ///   linear drag `c = mu S` is 0.2 N s/m at the hover speed ([`HOVER_LINEAR_DRAG_N_S_M`]),
    ///   `c / m = 0.46 1/s`, the order the references above report for small quadrotors
    ///   (Martin and Salaun; Leishman et al.). The thesis identifies no drag and the sources
    ///   at hand give no AR.Drone value that could be checked, so this is an estimate, not an
    ///   identification.
    /// - `k_m = h mu` with the rotor plane `h = 0.02 m` above the centre of mass
    ///   ([`ROTOR_HEIGHT_ABOVE_CG_M`]): the moment of the rotor drag alone, no hub stiffness.
    /// - No quadratic body drag (`C_d A = 0`): the hull's is not identified, and at the
    ///   thesis' speeds (up to about 2 m/s) a bluff hull of `C_d A ~ 0.025 m^2` (a 52 cm ring
    ///   2 cm high and the fuselage) would add about 0.06 N to the rotor drag's 0.4 N. Set
    ///   `body_drag_area_m2` to fly it.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{AirResistance, ArDrone};
    /// let air = AirResistance::ar_drone_estimate();
    /// let hover = ArDrone::thesis().hover().unwrap().motor_speed_rad_s;
    /// // 0.2 N s/m of lumped drag at hover.
    /// assert_relative_eq!(air.rotor_drag_x_n_s2_per_m_rad * 4.0 * hover, 0.2, max_relative = 1e-3);
    /// ```
    pub fn ar_drone_estimate() -> Self {
        // The hover motor speed of ArDrone::thesis(), sqrt(m g / 4 b), rad/s: the estimate is
        // tied to the thesis' drone, not to whatever parameters the caller flies.
        let p = crate::ArDrone::thesis();
        let hover_rad_s =
            equal_rotor_speed_sum(p.mass_kg * p.gravity_m_s2, p.motor_thrust_coefficient()) / 4.0;
        let mu = HOVER_LINEAR_DRAG_N_S_M / (4.0 * hover_rad_s);
        Self {
            rotor_drag_x_n_s2_per_m_rad: mu,
            rotor_drag_y_n_s2_per_m_rad: mu,
            flapping_moment_n_m_s2_per_m_rad: ROTOR_HEIGHT_ABOVE_CG_M * mu,
            body_drag_area_m2: 0.0,
            air_density_kg_m3: AIR_DENSITY_SEA_LEVEL_KG_M3,
        }
    }

    /// Checks every coefficient (finite, non-negative).
    ///
    /// # Errors
    /// The first [`AirResistanceError`] found.
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::{AirResistance, AirResistanceError};
    /// let bad = AirResistance { rotor_drag_y_n_s2_per_m_rad: -1.0, ..AirResistance::none() };
    /// assert_eq!(bad.validate(), Err(AirResistanceError::RotorDrag));
    /// ```
    pub fn validate(&self) -> Result<(), AirResistanceError> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if !(ok(self.rotor_drag_x_n_s2_per_m_rad) && ok(self.rotor_drag_y_n_s2_per_m_rad)) {
            return Err(AirResistanceError::RotorDrag);
        }
        if !ok(self.flapping_moment_n_m_s2_per_m_rad) {
            return Err(AirResistanceError::FlappingMoment);
        }
        if !ok(self.body_drag_area_m2) {
            return Err(AirResistanceError::BodyDragArea);
        }
        if !ok(self.air_density_kg_m3) {
            return Err(AirResistanceError::AirDensity);
        }
        Ok(())
    }

    /// True when every term is zero (the drag-free model): the model then skips the terms
    /// altogether, so a drag-free run is bit for bit the run without this model.
    pub fn is_zero(&self) -> bool {
        self.rotor_drag_x_n_s2_per_m_rad == 0.0
            && self.rotor_drag_y_n_s2_per_m_rad == 0.0
            && self.flapping_moment_n_m_s2_per_m_rad == 0.0
            && (self.body_drag_area_m2 == 0.0 || self.air_density_kg_m3 == 0.0)
    }

    /// Force and moment (body frame) for the air-relative body velocity `v_air_body_m_s`
    /// (m/s) and the summed motor shaft speed `rotor_speed_sum_rad_s` (rad/s, >= 0); see the
    /// type's doc for the equations. Finite inputs give finite outputs.
    pub fn wrench_body(
        &self,
        v_air_body_m_s: &Vector3<f64>,
        rotor_speed_sum_rad_s: f64,
    ) -> AeroWrench {
        let (force, moment) = crate::kernel::aero(
            self,
            &crate::kernel::v3(v_air_body_m_s),
            rotor_speed_sum_rad_s,
        );
        AeroWrench {
            force_n: Vector3::from(force),
            moment_n_m: Vector3::from(moment),
        }
    }
}

/// Summed rotor speed of four equal rotors carrying `thrust_n` with thrust coefficient
/// `b` (N s^2/rad^2): `4 sqrt(F / (4 b))`, rad/s (0 for no or negative thrust). What the
/// rotor drag uses when the plant is driven by a wrench rather than by motor speeds.
pub(crate) fn equal_rotor_speed_sum(thrust_n: f64, thrust_coefficient: f64) -> f64 {
    if thrust_n > 0.0 {
        4.0 * ComplexField::sqrt(thrust_n / (4.0 * thrust_coefficient))
    } else {
        0.0
    }
}
