//! The identified Parrot AR.Drone parameters (thesis section 3.2) in SI units, validation, and
//! the hover point.

use core::fmt;

use nalgebra::{ComplexField, RealField, Vector3};

use crate::motor::{GearRatio, MotorMap, MotorMapError, rad_s_from_rpm, rpm_from_rad_s};
use crate::rotor::{Allocation, AllocationError};

/// Mass of AR.Drone 1 with hood, kg (thesis table 3.1: mean of five weighings, 430.5 g).
pub const MASS_DRONE_1_KG: f64 = 0.4305;
/// Mass of AR.Drone 2 with hood, kg (thesis table 3.1: mean of five weighings, 436.5 g).
pub const MASS_DRONE_2_KG: f64 = 0.4365;
/// Standard gravity used with the thesis parameters, m/s^2 (the driver's 1 G = 9.81 m/s^2).
pub const GRAVITY_M_S2: f64 = 9.81;
/// Kilograms per gram.
const KG_PER_G: f64 = 1e-3;
/// kg m^2 per g cm^2.
const KG_M2_PER_G_CM2: f64 = 1e-7;

/// Physical parameters of a quadrotor in SI units, with the identified AR.Drone values in
/// [`ArDrone::thesis`].
///
/// | field | value ([`ArDrone::thesis`]) | unit | thesis source |
/// |---|---|---|---|
/// | `mass_kg` | 0.4305 (drone 1; drone 2: 0.4365 in [`ArDrone::thesis_drone_2`]) | kg | 3.2.1, table 3.1 (430.5 g, 436.5 g) |
/// | `inertia_kg_m2` | (2.04016, 1.56771, 3.51779) x 1e-3 | kg m^2 | 3.2.2, eq. 3.3 (printed "x 1e4 g cm^3"; the unit must be g cm^2, see below) |
/// | `gravity_m_s2` | 9.81 | m/s^2 | not given; the driver's 1 G |
/// | `arm_length_m` | 0.20 (assumed) | m | 1.2: "each beam is about 40 cm long" |
/// | `propeller_thrust_coefficient` | 8.1763e-6 | N s^2/rad^2 (of propeller speed) | 3.2.3: 9.14e-6 g/RPM^2 |
/// | `propeller_drag_coefficient` | 2.1703e-7 | N m s^2/rad^2 (of propeller speed) | 3.2.3: 2.38e-9 N m/RPM^2 |
/// | `gear` | 8 : 68 (propeller speed = motor speed x 8/68) | teeth | 3.2.3 |
/// | `motor_map` | commands 56..511 -> 13527..40690 motor RPM, linear | count, RPM | 3.2.3, figure 3.3 |
/// | `motor_time_constant_s` | `None` (no motor lag, as in the thesis) | s | 5.1: "MotorDyn currently does nothing" (appendix C) |
/// | `linear_drag_n_s_m` | `None` (no air drag, as in the thesis) | N s/m | 5.4 names missing air resistance |
///
/// Derived, referred to the motor shaft (what the command map and the controller use):
/// thrust coefficient `b = 8.1763e-6 (8/68)^2 = 1.1317e-7 N s^2/rad^2` (thesis: 1.27e-7
/// g/RPM^2), drag coefficient `d = 3.0039e-9 N m s^2/rad^2` (thesis: 3.29e-11 N m/RPM^2).
///
/// Unit conversions: a coefficient in g/RPM^2 is the *mass* the rotors hold up per RPM^2 (the
/// thesis fits hovering mass against the sum of RPM^2), so `b [N s^2/rad^2] = b [g/RPM^2] *
/// 1e-3 kg/g * g / (2 pi/60)^2`, with the same `g` as `gravity_m_s2`, which makes the hover
/// speed independent of the value chosen for g. `N m/RPM^2` converts by `1 / (2 pi/60)^2`.
///
/// Inertia unit: `g cm^3` is not a unit of moment of inertia (mass x length^2). Read as
/// `g cm^2`, `I_xx = 2.04016e4 g cm^2 = 2.04e-3 kg m^2`, a radius of gyration
/// `sqrt(I_xx / m) = 6.9 cm` for a 43 cm drone, and `I_zz < I_xx + I_yy` as for any real body.
/// Read as `kg cm^2` it would be 2.04 kg m^2 (radius of gyration 2.2 m: impossible).
///
/// Arm length: the thesis gives only "each beam is about 40 cm long". The AR.Drone's cross is
/// two beams that each join two opposite motors through the centre, so the arm (centre of mass
/// to rotor axis, the `l` of 2.18) is taken as half a beam, 0.20 m. The thesis never states the
/// `l` it used.
///
/// All inertias are principal (the thesis' diagonal I, body axes along the principal axes).
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::ArDrone;
/// let p = ArDrone::thesis();
/// p.validate().unwrap();
/// let hover = p.hover().unwrap();
/// // Four rotors carry the weight: 0.4305 kg * 9.81 m/s^2 / 4.
/// assert_relative_eq!(hover.thrust_per_rotor_n, 1.0558, max_relative = 1e-4);
/// assert_relative_eq!(hover.motor_speed_rpm, 29167.7, max_relative = 1e-5);
/// assert_relative_eq!(hover.command, 318.0, epsilon = 0.01);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArDrone {
    /// Mass m, kg.
    pub mass_kg: f64,
    /// Principal moments of inertia `(I_xx, I_yy, I_zz)` about body x, y, z, kg m^2.
    pub inertia_kg_m2: Vector3<f64>,
    /// Gravitational acceleration g (magnitude, earth -z), m/s^2.
    pub gravity_m_s2: f64,
    /// Arm length l: distance from the centre of mass to each rotor axis, m. The rotors sit at
    /// 45 degrees to body x (X geometry).
    pub arm_length_m: f64,
    /// Thrust coefficient b of equation 2.16 referred to *propeller* speed, N s^2/rad^2.
    pub propeller_thrust_coefficient: f64,
    /// Drag-torque coefficient d of equation 2.17 referred to *propeller* speed,
    /// N m s^2/rad^2.
    pub propeller_drag_coefficient: f64,
    /// Gear between motor and propeller.
    pub gear: GearRatio<f64>,
    /// Motor command (PWM counts) to motor speed map.
    pub motor_map: MotorMap<f64>,
    /// Time constant tau of an optional first-order motor lag
    /// `d(omega)/dt = (omega_cmd - omega) / tau`, s. `None`: the motor speed follows the command
    /// at once (the thesis' model).
    pub motor_time_constant_s: Option<f64>,
    /// Optional linear aerodynamic drag on body velocity, per body axis:
    /// `f_drag = -diag(c) V^B`, N s/m. `None`: no drag (the thesis' model).
    pub linear_drag_n_s_m: Option<Vector3<f64>>,
}

/// What is wrong with a parameter set ([`ArDrone::validate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ParamsError {
    /// Mass not finite and positive.
    Mass,
    /// An inertia not finite and positive.
    Inertia,
    /// The inertias violate the triangle inequality (`I_xx + I_yy >= I_zz` and cyclic) that
    /// every real body satisfies.
    InertiaTriangle,
    /// Gravity not finite and non-negative.
    Gravity,
    /// Arm length not finite and positive.
    ArmLength,
    /// Thrust coefficient not finite and positive.
    ThrustCoefficient,
    /// Drag coefficient not finite and positive.
    DragCoefficient,
    /// Gear teeth not finite and positive.
    GearRatio,
    /// The motor map is invalid.
    MotorMap(MotorMapError),
    /// Motor time constant given but not finite and positive.
    MotorTimeConstant,
    /// A linear drag coefficient not finite and non-negative.
    LinearDrag,
    /// Hover needs a motor speed outside the motor map's range.
    HoverOutOfRange,
}

impl fmt::Display for ParamsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Mass => f.write_str("mass must be finite and > 0 kg"),
            Self::Inertia => f.write_str("each principal inertia must be finite and > 0 kg m^2"),
            Self::InertiaTriangle => f.write_str(
                "inertias violate the triangle inequality (I_xx + I_yy >= I_zz, and cyclic)",
            ),
            Self::Gravity => f.write_str("gravity must be finite and >= 0 m/s^2"),
            Self::ArmLength => f.write_str("arm length must be finite and > 0 m"),
            Self::ThrustCoefficient => f.write_str("thrust coefficient must be finite and > 0"),
            Self::DragCoefficient => f.write_str("drag coefficient must be finite and > 0"),
            Self::GearRatio => f.write_str("gear teeth must be finite and > 0"),
            Self::MotorMap(e) => write!(f, "invalid motor map: {e}"),
            Self::MotorTimeConstant => f.write_str("motor time constant must be finite and > 0 s"),
            Self::LinearDrag => {
                f.write_str("linear drag coefficients must be finite and >= 0 N s/m")
            }
            Self::HoverOutOfRange => {
                f.write_str("hover needs a motor speed outside the motor map's range")
            }
        }
    }
}

impl core::error::Error for ParamsError {}

impl From<MotorMapError> for ParamsError {
    fn from(e: MotorMapError) -> Self {
        Self::MotorMap(e)
    }
}

impl From<AllocationError> for ParamsError {
    fn from(e: AllocationError) -> Self {
        match e {
            AllocationError::ThrustCoefficient => Self::ThrustCoefficient,
            AllocationError::DragCoefficient => Self::DragCoefficient,
            AllocationError::ArmLength => Self::ArmLength,
        }
    }
}

/// The hover equilibrium of a parameter set: level, at rest, four equal rotor speeds whose
/// thrust carries the weight, `4 b Omega^2 = m g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoverPoint {
    /// Thrust of each rotor, `m g / 4`, N.
    pub thrust_per_rotor_n: f64,
    /// Motor shaft speed, rad/s.
    pub motor_speed_rad_s: f64,
    /// Motor shaft speed, RPM.
    pub motor_speed_rpm: f64,
    /// Propeller speed, rad/s.
    pub propeller_speed_rad_s: f64,
    /// Propeller speed, RPM.
    pub propeller_speed_rpm: f64,
    /// Motor command (fractional PWM counts) from the motor map.
    pub command: f64,
}

impl ArDrone {
    /// The AR.Drone 1 as identified in the thesis (see the table on [`ArDrone`]); no motor
    /// lag, no air drag.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::ArDrone;
    /// let p = ArDrone::thesis();
    /// assert_relative_eq!(p.inertia_kg_m2.z, 3.51779e-3);
    /// assert_relative_eq!(p.propeller_thrust_coefficient, 8.1763e-6, max_relative = 1e-4);
    /// ```
    pub fn thesis() -> Self {
        let rpm2_per_rad2_s2 = 1.0 / (rad_s_from_rpm(1.0_f64) * rad_s_from_rpm(1.0_f64));
        Self {
            mass_kg: MASS_DRONE_1_KG,
            inertia_kg_m2: Vector3::new(2.04016e4, 1.56771e4, 3.51779e4) * KG_M2_PER_G_CM2,
            gravity_m_s2: GRAVITY_M_S2,
            arm_length_m: 0.20,
            // 9.14e-6 g/RPM^2 (mass held up per propeller RPM^2), to N s^2/rad^2.
            propeller_thrust_coefficient: 9.14e-6 * KG_PER_G * GRAVITY_M_S2 * rpm2_per_rad2_s2,
            // 2.38e-9 N m/RPM^2 to N m s^2/rad^2.
            propeller_drag_coefficient: 2.38e-9 * rpm2_per_rad2_s2,
            gear: GearRatio::thesis(),
            motor_map: MotorMap::thesis(),
            motor_time_constant_s: None,
            linear_drag_n_s_m: None,
        }
    }

    /// As [`ArDrone::thesis`] with the mass of the second drone weighed (0.4365 kg).
    pub fn thesis_drone_2() -> Self {
        Self {
            mass_kg: MASS_DRONE_2_KG,
            ..Self::thesis()
        }
    }

    /// Checks every parameter (see [`ParamsError`]).
    ///
    /// # Errors
    /// The first [`ParamsError`] found.
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::{ArDrone, ParamsError};
    /// let mut p = ArDrone::thesis();
    /// p.mass_kg = -1.0;
    /// assert_eq!(p.validate(), Err(ParamsError::Mass));
    /// ```
    pub fn validate(&self) -> Result<(), ParamsError> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !pos(self.mass_kg) {
            return Err(ParamsError::Mass);
        }
        let i = &self.inertia_kg_m2;
        if !i.iter().all(|&x| pos(x)) {
            return Err(ParamsError::Inertia);
        }
        if i.x + i.y < i.z || i.y + i.z < i.x || i.z + i.x < i.y {
            return Err(ParamsError::InertiaTriangle);
        }
        if !(self.gravity_m_s2.is_finite() && self.gravity_m_s2 >= 0.0) {
            return Err(ParamsError::Gravity);
        }
        if !pos(self.arm_length_m) {
            return Err(ParamsError::ArmLength);
        }
        if !pos(self.propeller_thrust_coefficient) {
            return Err(ParamsError::ThrustCoefficient);
        }
        if !pos(self.propeller_drag_coefficient) {
            return Err(ParamsError::DragCoefficient);
        }
        if !(pos(self.gear.motor_teeth) && pos(self.gear.propeller_teeth)) {
            return Err(ParamsError::GearRatio);
        }
        self.motor_map.validate()?;
        if let Some(tau) = self.motor_time_constant_s
            && !pos(tau)
        {
            return Err(ParamsError::MotorTimeConstant);
        }
        if let Some(c) = self.linear_drag_n_s_m
            && !c.iter().all(|&x| x.is_finite() && x >= 0.0)
        {
            return Err(ParamsError::LinearDrag);
        }
        Ok(())
    }

    /// Thrust coefficient b referred to the *motor* shaft speed, N s^2/rad^2:
    /// `b_propeller (motor_teeth/propeller_teeth)^2`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::ArDrone;
    /// assert_relative_eq!(ArDrone::thesis().motor_thrust_coefficient(), 1.1317e-7, max_relative = 1e-4);
    /// ```
    pub fn motor_thrust_coefficient(&self) -> f64 {
        self.gear
            .coefficient_to_motor(self.propeller_thrust_coefficient)
    }

    /// Drag-torque coefficient d referred to the *motor* shaft speed, N m s^2/rad^2.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::ArDrone;
    /// assert_relative_eq!(ArDrone::thesis().motor_drag_coefficient(), 3.0039e-9, max_relative = 1e-4);
    /// ```
    pub fn motor_drag_coefficient(&self) -> f64 {
        self.gear
            .coefficient_to_motor(self.propeller_drag_coefficient)
    }

    /// The allocation matrix (2.18) from *motor* shaft speeds squared to thrust and torques,
    /// in any scalar type (f32 for firmware).
    ///
    /// # Errors
    /// [`ParamsError`] if the parameters do not validate.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::ArDrone;
    /// let p = ArDrone::thesis();
    /// let a = p.allocation::<f32>().unwrap();
    /// let w = p.hover().unwrap().motor_speed_rad_s as f32;
    /// let wrench = a.wrench_from_speed(&[w; 4]);
    /// assert_relative_eq!(wrench.thrust_n, 0.4305 * 9.81, max_relative = 1e-5);
    /// ```
    pub fn allocation<T: RealField + Copy>(&self) -> Result<Allocation<T>, ParamsError> {
        self.validate()?;
        Ok(Allocation::new(
            T::from_subset(&self.motor_thrust_coefficient()),
            T::from_subset(&self.motor_drag_coefficient()),
            T::from_subset(&self.arm_length_m),
        )?)
    }

    /// The hover point (see [`HoverPoint`]).
    ///
    /// # Errors
    /// [`ParamsError`] if the parameters do not validate, or
    /// [`ParamsError::HoverOutOfRange`] when the hover speed is outside the motor map.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::ArDrone;
    /// let h = ArDrone::thesis().hover().unwrap();
    /// assert_relative_eq!(h.propeller_speed_rpm, 3431.5, epsilon = 0.1);
    /// assert_relative_eq!(h.motor_speed_rad_s, 3054.4, epsilon = 0.1);
    /// ```
    pub fn hover(&self) -> Result<HoverPoint, ParamsError> {
        self.validate()?;
        let thrust_per_rotor_n = self.mass_kg * self.gravity_m_s2 / 4.0;
        let motor_speed_rad_s =
            ComplexField::sqrt(thrust_per_rotor_n / self.motor_thrust_coefficient());
        let propeller_speed_rad_s = self.gear.propeller_speed_from_motor(motor_speed_rad_s);
        let command = self
            .motor_map
            .command_from_motor_speed_rad_s(motor_speed_rad_s)
            .map_err(|_| ParamsError::HoverOutOfRange)?;
        Ok(HoverPoint {
            thrust_per_rotor_n,
            motor_speed_rad_s,
            motor_speed_rpm: rpm_from_rad_s(motor_speed_rad_s),
            propeller_speed_rad_s,
            propeller_speed_rpm: rpm_from_rad_s(propeller_speed_rad_s),
            command,
        })
    }
}

impl Default for ArDrone {
    /// [`ArDrone::thesis`].
    fn default() -> Self {
        Self::thesis()
    }
}
