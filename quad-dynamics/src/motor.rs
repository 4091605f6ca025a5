//! The motor command map of thesis section 3.2.3 (commands 56..511 to motor RPM, linear), the
//! 8:68 gear between motor and propeller, and RPM <-> rad/s. Generic over the scalar.

use core::fmt;

use nalgebra::RealField;

/// Speed in rad/s from revolutions per minute: `rpm * 2 pi / 60`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::rad_s_from_rpm;
/// assert_relative_eq!(rad_s_from_rpm(60.0_f64), 2.0 * core::f64::consts::PI);
/// ```
pub fn rad_s_from_rpm<T: RealField + Copy>(rpm: T) -> T {
    rpm * T::two_pi() / T::from_subset(&60.0)
}

/// Speed in revolutions per minute from rad/s: `w * 60 / (2 pi)`.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::{rad_s_from_rpm, rpm_from_rad_s};
/// assert_relative_eq!(rpm_from_rad_s(rad_s_from_rpm(13527.0_f32)), 13527.0, max_relative = 1e-6);
/// ```
pub fn rpm_from_rad_s<T: RealField + Copy>(rad_s: T) -> T {
    rad_s * T::from_subset(&60.0) / T::two_pi()
}

/// The gear between motor and propeller: a pinion of `motor_teeth` on the motor drives a gear
/// of `propeller_teeth` on the propeller shaft (thesis 3.2.3: 8:68), so
/// `propeller speed = motor speed * motor_teeth / propeller_teeth`.
///
/// Since thrust `F = b_p Omega_p^2 = b_p (8/68)^2 Omega_m^2`, a coefficient referred to the
/// propeller converts to the motor shaft by the ratio squared ([`GearRatio::coefficient_to_motor`]).
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::GearRatio;
/// let g = GearRatio::<f64>::thesis();
/// assert_relative_eq!(g.propeller_speed_from_motor(40690.0), 40690.0 * 8.0 / 68.0);
/// assert_relative_eq!(g.motor_speed_from_propeller(g.propeller_speed_from_motor(1.0)), 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearRatio<T> {
    /// Teeth on the motor pinion (8 on the AR.Drone).
    pub motor_teeth: T,
    /// Teeth on the propeller gear (68 on the AR.Drone).
    pub propeller_teeth: T,
}

impl<T: RealField + Copy> GearRatio<T> {
    /// The AR.Drone's 8:68 gear (thesis 3.2.3).
    pub fn thesis() -> Self {
        Self {
            motor_teeth: T::from_subset(&8.0),
            propeller_teeth: T::from_subset(&68.0),
        }
    }

    /// `motor_teeth / propeller_teeth` (8/68 = 0.1176...): propeller speed per motor speed.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::GearRatio;
    /// assert_relative_eq!(GearRatio::<f64>::thesis().propeller_per_motor(), 8.0 / 68.0);
    /// ```
    pub fn propeller_per_motor(&self) -> T {
        self.motor_teeth / self.propeller_teeth
    }

    /// Propeller speed from motor speed (any unit, the same in and out).
    pub fn propeller_speed_from_motor(&self, motor_speed: T) -> T {
        motor_speed * self.propeller_per_motor()
    }

    /// Motor speed from propeller speed (any unit, the same in and out).
    pub fn motor_speed_from_propeller(&self, propeller_speed: T) -> T {
        propeller_speed * self.propeller_teeth / self.motor_teeth
    }

    /// A coefficient of `Omega_propeller^2` (thrust b or drag d) referred to the motor shaft:
    /// `c * (motor_teeth / propeller_teeth)^2`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::GearRatio;
    /// // Thesis 3.2.3: 9.14e-6 g/RPM^2 on the propeller is 1.27e-7 g/RPM^2 on the motor.
    /// let b_m = GearRatio::<f64>::thesis().coefficient_to_motor(9.14e-6);
    /// assert_relative_eq!(b_m, 1.27e-7, max_relative = 4e-3);
    /// ```
    pub fn coefficient_to_motor(&self, propeller_coefficient: T) -> T {
        let r = self.propeller_per_motor();
        propeller_coefficient * r * r
    }
}

/// Error of the motor command map.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum MotorMapError {
    /// Input was NaN or infinite.
    NonFinite,
    /// The command is outside the identified range (56..=511 on the AR.Drone).
    CommandOutOfRange,
    /// The motor speed is outside the speeds the identified commands produce.
    SpeedOutOfRange,
    /// The map itself is invalid: limits not finite, or not increasing.
    InvalidMap,
}

impl fmt::Display for MotorMapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "motor command or speed is NaN or infinite",
            Self::CommandOutOfRange => "motor command outside the identified range",
            Self::SpeedOutOfRange => "motor speed outside the range the identified commands reach",
            Self::InvalidMap => {
                "motor map limits must be finite with command_min < command_max and speed_min < speed_max"
            }
        })
    }
}

impl core::error::Error for MotorMapError {}

/// The linear map between motor command (PWM counts, 0..511 on the motor board) and motor
/// shaft speed, identified for commands 56..511 (thesis 3.2.3, figure 3.3):
///
/// ```text
/// rpm(c) = rpm_min + (c - c_min) (rpm_max - rpm_min) / (c_max - c_min)
/// ```
/// with `c_min = 56`, `c_max = 511`, `rpm_min = 13527`, `rpm_max = 40690` (motor RPM), i.e.
/// 59.70 RPM per count and 10184 RPM extrapolated at command 0 (the thesis prints 10340
/// there: see `docs/errata.md`). Outside `[c_min, c_max]` the map is not identified, and the
/// checked functions return an error; the `saturating_*` functions clamp.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_dynamics::MotorMap;
/// let m = MotorMap::<f32>::thesis();
/// assert_relative_eq!(m.motor_rpm_from_command(511.0).unwrap(), 40690.0);
/// let c = m.command_from_motor_rpm(29000.0).unwrap();
/// assert_relative_eq!(m.motor_rpm_from_command(c).unwrap(), 29000.0, max_relative = 1e-6);
/// assert!(m.motor_rpm_from_command(40.0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorMap<T> {
    /// Lowest identified command (56 = 0x38).
    pub command_min: T,
    /// Highest identified command (511 = 0x1ff).
    pub command_max: T,
    /// Motor speed at `command_min`, RPM (13527).
    pub motor_rpm_at_min: T,
    /// Motor speed at `command_max`, RPM (40690).
    pub motor_rpm_at_max: T,
}

impl<T: RealField + Copy> MotorMap<T> {
    /// The AR.Drone map of thesis 3.2.3: commands 56..511 to 13527..40690 motor RPM.
    pub fn thesis() -> Self {
        Self {
            command_min: T::from_subset(&56.0),
            command_max: T::from_subset(&511.0),
            motor_rpm_at_min: T::from_subset(&13527.0),
            motor_rpm_at_max: T::from_subset(&40690.0),
        }
    }

    /// Checks that the limits are finite and increasing.
    ///
    /// # Errors
    /// [`MotorMapError::InvalidMap`].
    pub fn validate(&self) -> Result<(), MotorMapError> {
        let all_finite = self.command_min.is_finite()
            && self.command_max.is_finite()
            && self.motor_rpm_at_min.is_finite()
            && self.motor_rpm_at_max.is_finite();
        if all_finite
            && self.command_min < self.command_max
            && self.motor_rpm_at_min < self.motor_rpm_at_max
            && self.motor_rpm_at_min >= T::zero()
        {
            Ok(())
        } else {
            Err(MotorMapError::InvalidMap)
        }
    }

    /// Slope of the map, motor RPM per command count (59.70 for the thesis map).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::MotorMap;
    /// assert_relative_eq!(MotorMap::<f64>::thesis().rpm_per_count(), 59.6989, epsilon = 1e-4);
    /// ```
    pub fn rpm_per_count(&self) -> T {
        (self.motor_rpm_at_max - self.motor_rpm_at_min) / (self.command_max - self.command_min)
    }

    /// The linear map extrapolated to command 0, motor RPM (10184 for the thesis map).
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::MotorMap;
    /// assert_relative_eq!(MotorMap::<f64>::thesis().motor_rpm_at_zero_command(), 10183.86, epsilon = 0.01);
    /// ```
    pub fn motor_rpm_at_zero_command(&self) -> T {
        self.motor_rpm_at_min - self.command_min * self.rpm_per_count()
    }

    /// Motor speed (RPM) for a command in `[command_min, command_max]`.
    ///
    /// # Errors
    /// [`MotorMapError::NonFinite`], [`MotorMapError::CommandOutOfRange`],
    /// [`MotorMapError::InvalidMap`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::MotorMap;
    /// let m = MotorMap::<f64>::thesis();
    /// assert_relative_eq!(m.motor_rpm_from_command(283.5).unwrap(), (13527.0 + 40690.0) / 2.0);
    /// ```
    pub fn motor_rpm_from_command(&self, command: T) -> Result<T, MotorMapError> {
        self.validate()?;
        if !command.is_finite() {
            return Err(MotorMapError::NonFinite);
        }
        if command < self.command_min || command > self.command_max {
            return Err(MotorMapError::CommandOutOfRange);
        }
        Ok(self.motor_rpm_at_min + (command - self.command_min) * self.rpm_per_count())
    }

    /// Motor speed (rad/s) for a command in `[command_min, command_max]`.
    ///
    /// # Errors
    /// As [`MotorMap::motor_rpm_from_command`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::MotorMap;
    /// let w = MotorMap::<f64>::thesis().motor_speed_rad_s_from_command(56.0).unwrap();
    /// assert_relative_eq!(w, 13527.0 * 2.0 * core::f64::consts::PI / 60.0);
    /// ```
    pub fn motor_speed_rad_s_from_command(&self, command: T) -> Result<T, MotorMapError> {
        self.motor_rpm_from_command(command).map(rad_s_from_rpm)
    }

    /// The command (fractional) that gives a motor speed (RPM) in
    /// `[motor_rpm_at_min, motor_rpm_at_max]`; round it to send it to the motor board.
    ///
    /// # Errors
    /// [`MotorMapError::NonFinite`], [`MotorMapError::SpeedOutOfRange`],
    /// [`MotorMapError::InvalidMap`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::MotorMap;
    /// let m = MotorMap::<f64>::thesis();
    /// assert_relative_eq!(m.command_from_motor_rpm(13527.0).unwrap(), 56.0);
    /// ```
    pub fn command_from_motor_rpm(&self, motor_rpm: T) -> Result<T, MotorMapError> {
        self.validate()?;
        if !motor_rpm.is_finite() {
            return Err(MotorMapError::NonFinite);
        }
        if motor_rpm < self.motor_rpm_at_min || motor_rpm > self.motor_rpm_at_max {
            return Err(MotorMapError::SpeedOutOfRange);
        }
        Ok(self.command_min + (motor_rpm - self.motor_rpm_at_min) / self.rpm_per_count())
    }

    /// The command for a motor speed in rad/s (see [`MotorMap::command_from_motor_rpm`]).
    ///
    /// # Errors
    /// As [`MotorMap::command_from_motor_rpm`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{MotorMap, rad_s_from_rpm};
    /// let m = MotorMap::<f32>::thesis();
    /// assert_relative_eq!(m.command_from_motor_speed_rad_s(rad_s_from_rpm(40690.0)).unwrap(), 511.0, max_relative = 1e-6);
    /// ```
    pub fn command_from_motor_speed_rad_s(&self, motor_speed_rad_s: T) -> Result<T, MotorMapError> {
        self.command_from_motor_rpm(rpm_from_rad_s(motor_speed_rad_s))
    }

    /// Like [`MotorMap::command_from_motor_speed_rad_s`], but a finite speed outside the range
    /// is clamped to `[command_min, command_max]` instead of rejected (for a mixer that must
    /// always send something). Returns the command and whether it was clamped.
    ///
    /// # Errors
    /// [`MotorMapError::NonFinite`] for a NaN/infinite speed, [`MotorMapError::InvalidMap`].
    ///
    /// # Example
    /// ```
    /// use quad_dynamics::MotorMap;
    /// let (c, clamped) = MotorMap::<f32>::thesis().saturating_command_from_motor_speed_rad_s(1e6).unwrap();
    /// assert_eq!((c, clamped), (511.0, true));
    /// ```
    pub fn saturating_command_from_motor_speed_rad_s(
        &self,
        motor_speed_rad_s: T,
    ) -> Result<(T, bool), MotorMapError> {
        self.validate()?;
        if !motor_speed_rad_s.is_finite() {
            return Err(MotorMapError::NonFinite);
        }
        let rpm = rpm_from_rad_s(motor_speed_rad_s);
        let clamped = rpm.clamp(self.motor_rpm_at_min, self.motor_rpm_at_max);
        let c = self.command_min + (clamped - self.motor_rpm_at_min) / self.rpm_per_count();
        Ok((c, clamped != rpm))
    }

    /// Like [`MotorMap::motor_speed_rad_s_from_command`], but a finite command outside the
    /// range is clamped into it first. Returns the speed and whether the command was clamped.
    ///
    /// # Errors
    /// [`MotorMapError::NonFinite`], [`MotorMapError::InvalidMap`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{MotorMap, rad_s_from_rpm};
    /// let (w, clamped) = MotorMap::<f64>::thesis().saturating_motor_speed_rad_s_from_command(20.0).unwrap();
    /// assert!(clamped);
    /// assert_relative_eq!(w, rad_s_from_rpm(13527.0));
    /// ```
    pub fn saturating_motor_speed_rad_s_from_command(
        &self,
        command: T,
    ) -> Result<(T, bool), MotorMapError> {
        self.validate()?;
        if !command.is_finite() {
            return Err(MotorMapError::NonFinite);
        }
        let c = command.clamp(self.command_min, self.command_max);
        let rpm = self.motor_rpm_at_min + (c - self.command_min) * self.rpm_per_count();
        Ok((rad_s_from_rpm(rpm), c != command))
    }
}
