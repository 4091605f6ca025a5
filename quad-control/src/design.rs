//! Gain design for the [`LocalController`](crate::LocalController): pole placement on the
//! linearised hover dynamics of a vehicle.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::{Allocation, ArDrone};

use crate::local::{LocalConfig, LocalError, MIN_FLYING_COMMAND, Mixing};
use crate::mixer::MotorLimits;
use crate::pid::{AntiWindup, DerivativeMode, PidConfig};

/// Closed-loop specification of one channel for [`LocalConfig::design`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopDesign {
    /// Natural frequency of the closed loop, rad/s, > 0.
    pub natural_frequency_rad_s: f32,
    /// Damping ratio, > 0.
    pub damping_ratio: f32,
}

/// Closed-loop specifications of the four channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalDesign {
    /// Height channel.
    pub height: LoopDesign,
    /// Roll and pitch channels.
    pub roll_pitch: LoopDesign,
    /// Yaw channel.
    pub yaw: LoopDesign,
}

impl Default for LocalDesign {
    /// Height 3 rad/s, damping 0.9; roll and pitch 12 rad/s, 0.8; yaw 4 rad/s, 0.9.
    fn default() -> Self {
        Self {
            height: LoopDesign {
                natural_frequency_rad_s: 3.0,
                damping_ratio: 0.9,
            },
            roll_pitch: LoopDesign {
                natural_frequency_rad_s: 12.0,
                damping_ratio: 0.8,
            },
            yaw: LoopDesign {
                natural_frequency_rad_s: 4.0,
                damping_ratio: 0.9,
            },
        }
    }
}

impl LocalConfig {
    /// Gains designed for a vehicle by pole placement on the linearised hover dynamics, with the
    /// thesis' rotor-speed mixing.
    ///
    /// Plant gains at the hover rotor speed `W` (motor shaft, b and d of the motor shaft):
    /// height `z'' = (8 b W / m) u_t`, roll `p' = (4 b l W / I_xx) u_r`, pitch likewise with
    /// `I_yy`, yaw `r' = (8 d W / I_zz) u_y` (linearising `Omega^2` about W in eq. 2.18 with the
    /// mixing of 4.4). For a channel with plant gain G and design (wn, zeta):
    /// `kp = wn^2 / G`, `kd = 2 zeta wn / G`, `ki = 0.1 wn^3 / G`, the integrator active only
    /// within 0.05 m (height), 0.03 rad (roll, pitch), 0.05 rad (yaw) of the set point.
    /// Motor limits: commands 80 (0x50) to 511 through the vehicle's motor map.
    ///
    /// # Errors
    /// [`LocalError::InvalidConfig`] if the vehicle parameters are invalid.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::{LocalConfig, LocalDesign};
    /// let c = LocalConfig::design(&quad_dynamics::ArDrone::thesis(), &LocalDesign::default()).unwrap();
    /// // Hover feed-forward: 29168 RPM of the motor shaft.
    /// assert_relative_eq!(c.hover_feed_forward, 3054.4, max_relative = 1e-4);
    /// ```
    pub fn design(vehicle: &ArDrone, design: &LocalDesign) -> Result<Self, LocalError> {
        let v = Vehicle::of(vehicle)?;
        let mut c = Self::from_plant(&v, design, false);
        c.mixing = Mixing::RotorSpeed;
        c.validate()?;
        Ok(c)
    }

    /// As [`LocalConfig::design`], with attitude integrators that carry a rotor's torque
    /// deficit (a weak motor, issue 20): roll, pitch and yaw integrate at every error (no
    /// integral separation) up to half the channel's authority, and their gains place three
    /// poles, the designed pair and a real one at `-integral_pole * wn`:
    /// `(s^2 + 2 zeta wn s + wn^2)(s + a wn)` gives `kp = wn^2 (1 + 2 zeta a) / G`,
    /// `kd = wn (2 zeta + a) / G`, `ki = a wn^3 / G`. The height channel is
    /// [`LocalConfig::design`]'s.
    ///
    /// Why: a constant torque deficit needs a steady torque from the loop. The default's
    /// attitude integrators work only within 0.03 rad of the reference, and the torque of a
    /// motor 30 % weak needs a larger error from the proportional term alone; with the
    /// high-pass attitude estimate the thesis flies, a held estimate error is no steady state
    /// either: the estimate forgets at `1/tau`, so holding it the drone keeps turning, and flies
    /// off. The attitude error integrated until the integrator carries the deficit is
    /// `deficit / ki`, which the position loop has to fly out: the faster pole keeps it short.
    /// Not the default: the stiffer attitude loop turns further during a burst of lost samples
    /// (the held thrust), which the fault Monte Carlo's hover recovers from more slowly
    /// (docs/experiments.md, "Faults").
    ///
    /// # Errors
    /// [`LocalError::InvalidConfig`] if the vehicle parameters are invalid or `integral_pole`
    /// is not in `(0, 1]`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::{LocalConfig, LocalDesign};
    /// let v = quad_dynamics::ArDrone::thesis();
    /// let d = LocalDesign::default();
    /// let c = LocalConfig::design_with_attitude_integrators(&v, &d, 0.3).unwrap();
    /// let thesis = LocalConfig::design(&v, &d).unwrap();
    /// assert_eq!(c.roll.integral_band, f32::INFINITY);
    /// assert_relative_eq!(c.roll.kp, thesis.roll.kp * (1.0 + 2.0 * 0.8 * 0.3), max_relative = 1e-5);
    /// assert_relative_eq!(c.roll.ki, thesis.roll.ki * 3.0, max_relative = 1e-5);
    /// assert_eq!(c.height, thesis.height);
    /// ```
    pub fn design_with_attitude_integrators(
        vehicle: &ArDrone,
        design: &LocalDesign,
        integral_pole: f32,
    ) -> Result<Self, LocalError> {
        if !(integral_pole > 0.0 && integral_pole <= 1.0) {
            return Err(LocalError::InvalidConfig {
                field: "integral_pole",
            });
        }
        let mut c = Self::design(vehicle, design)?;
        // From the design's own gains (`kp = wn^2 / G`, `kd = 2 zeta wn / G`, `ki` and the
        // integral limit `0.2` of the channel's authority): out of `design`'s path, so that
        // the firmware, which never calls this, does not carry it.
        let a = integral_pole;
        let integrate = |p: &mut PidConfig, d: &LoopDesign| {
            let (wn, zeta, kp) = (d.natural_frequency_rad_s, d.damping_ratio, p.kp);
            p.kp = kp * (1.0 + 2.0 * zeta * a);
            p.kd += a * kp / wn;
            p.ki = a * wn * kp;
            p.integral_band = f32::INFINITY;
            p.integral_limit *= 2.5;
        };
        integrate(&mut c.roll, &design.roll_pitch);
        integrate(&mut c.pitch, &design.roll_pitch);
        integrate(&mut c.yaw, &design.yaw);
        c.validate()?;
        Ok(c)
    }

    /// As [`LocalConfig::design`], with physical allocation: the PIDs output thrust (N) and
    /// torques (N m); plant gains `1/m` and `1/I`, feed-forward the weight `m g`.
    ///
    /// # Errors
    /// [`LocalError::InvalidConfig`].
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_control::{LocalConfig, LocalDesign};
    /// let c = LocalConfig::design_physical(&quad_dynamics::ArDrone::thesis(), &LocalDesign::default())
    ///     .unwrap();
    /// assert_relative_eq!(c.hover_feed_forward, 0.4305 * 9.81, max_relative = 1e-5);
    /// ```
    pub fn design_physical(vehicle: &ArDrone, design: &LocalDesign) -> Result<Self, LocalError> {
        let v = Vehicle::of(vehicle)?;
        let c = Self::from_plant(&v, design, true);
        c.validate()?;
        Ok(c)
    }

    /// The AR.Drone 1 of the thesis with [`LocalDesign::default`] and rotor-speed mixing
    /// ([`LocalConfig::design`]), integrators included.
    ///
    /// The height integrator (`ki = 0.1 wn^3 / G`, active within 5 cm of the set point) takes
    /// over a constant thrust error: a drone 1.4 % heavier than the design (the thesis' drone
    /// 2) sags 13 mm at most and is back within 0.6 mm after 10 s, where the proportional term
    /// alone would leave `dm/m g / wn^2 = 15 mm` (test `closed_loop`). The band keeps it out
    /// of a height step: a 0.5 m step settles into 1 cm in 1.53 s with 0.8 % overshoot.
    ///
    /// # Example
    /// ```
    /// use quad_control::LocalConfig;
    /// let c = LocalConfig::ardrone();
    /// assert!(c.validate().is_ok());
    /// assert!(c.height.ki > 0.0 && c.roll.ki > 0.0);
    /// ```
    #[must_use]
    #[inline(never)]
    #[cold]
    pub fn ardrone() -> Self {
        match Self::design(&ArDrone::thesis(), &LocalDesign::default()) {
            Ok(c) => c,
            // The thesis parameters are valid (tested); keep a valid fallback rather than panic.
            Err(_) => Self::from_plant(&Vehicle::fallback(), &LocalDesign::default(), false),
        }
    }

    fn from_plant(v: &Vehicle, design: &LocalDesign, physical: bool) -> Self {
        let w = v.hover_speed;
        // Plant gains per unit of channel command.
        let (g_h, g_r, g_p, g_y) = if physical {
            (
                1.0 / v.mass,
                1.0 / v.inertia[0],
                1.0 / v.inertia[1],
                1.0 / v.inertia[2],
            )
        } else {
            (
                8.0 * v.b * w / v.mass,
                4.0 * v.b * v.arm * w / v.inertia[0],
                4.0 * v.b * v.arm * w / v.inertia[1],
                8.0 * v.d * w / v.inertia[2],
            )
        };
        let (lo, hi) = (v.min_speed, v.max_speed);
        // Channel authority, in channel units.
        let (thrust_lo, thrust_hi, torque_rp, torque_y, ff) = if physical {
            let t = |s: f32| 4.0 * v.b * s * s;
            let rp = 4.0 * v.b * v.arm / core::f32::consts::SQRT_2 * (hi * hi - lo * lo) / 2.0;
            let y = 4.0 * v.d * (hi * hi - lo * lo) / 2.0;
            (t(lo), t(hi), rp, y, v.mass * v.gravity)
        } else {
            (lo, hi, (hi - lo) / 2.0, (hi - lo) / 2.0, w)
        };
        let pid =
            |d: &LoopDesign, g: f32, err: f32, band: f32, lim: (f32, f32), int: f32, wrap: bool| {
                let wn = d.natural_frequency_rad_s;
                PidConfig {
                    kp: wn * wn / g,
                    ki: 0.1 * wn * wn * wn / g,
                    kd: 2.0 * d.damping_ratio * wn / g,
                    derivative: DerivativeMode::MeasuredRate,
                    derivative_lowpass_s: 0.0,
                    error_limit: err,
                    integral_limit: int,
                    integral_band: band,
                    output_min: lim.0,
                    output_max: lim.1,
                    anti_windup: AntiWindup::Clamp,
                    wrap_error: wrap,
                }
            };
        let allocation = Allocation::new(v.b, v.d, v.arm);
        Self {
            height: pid(
                &design.height,
                g_h,
                1.0,
                0.05,
                (thrust_lo, thrust_hi),
                0.3 * ff,
                false,
            ),
            roll: pid(
                &design.roll_pitch,
                g_r,
                0.6,
                0.03,
                (-torque_rp, torque_rp),
                0.2 * torque_rp,
                true,
            ),
            pitch: pid(
                &design.roll_pitch,
                g_p,
                0.6,
                0.03,
                (-torque_rp, torque_rp),
                0.2 * torque_rp,
                true,
            ),
            yaw: pid(
                &design.yaw,
                g_y,
                0.6,
                0.05,
                (-torque_y, torque_y),
                0.2 * torque_y,
                true,
            ),
            mixing: match (physical, allocation) {
                (true, Ok(a)) => Mixing::Physical(a),
                _ => Mixing::RotorSpeed,
            },
            hover_feed_forward: ff,
            tilt_limit_rad: 0.6,
            motor_limits: MotorLimits { min: lo, max: hi },
        }
    }
}

/// The vehicle numbers the design needs, in f32.
pub(crate) struct Vehicle {
    pub(crate) mass: f32,
    pub(crate) gravity: f32,
    pub(crate) inertia: [f32; 3],
    pub(crate) arm: f32,
    pub(crate) b: f32,
    pub(crate) d: f32,
    pub(crate) hover_speed: f32,
    pub(crate) min_speed: f32,
    pub(crate) max_speed: f32,
}

impl Vehicle {
    pub(crate) fn of(p: &ArDrone) -> Result<Self, LocalError> {
        let bad = LocalError::InvalidConfig { field: "vehicle" };
        p.validate().map_err(|_| bad)?;
        let hover = p.hover().map_err(|_| bad)?;
        let map = p.motor_map;
        let (min_speed, _) = map
            .saturating_motor_speed_rad_s_from_command(f64::from(MIN_FLYING_COMMAND))
            .map_err(|_| bad)?;
        let (max_speed, _) = map
            .saturating_motor_speed_rad_s_from_command(map.command_max)
            .map_err(|_| bad)?;
        Ok(Self {
            mass: p.mass_kg as f32,
            gravity: p.gravity_m_s2 as f32,
            inertia: [
                p.inertia_kg_m2.x as f32,
                p.inertia_kg_m2.y as f32,
                p.inertia_kg_m2.z as f32,
            ],
            arm: p.arm_length_m as f32,
            b: p.motor_thrust_coefficient() as f32,
            d: p.motor_drag_coefficient() as f32,
            hover_speed: hover.motor_speed_rad_s as f32,
            min_speed: min_speed as f32,
            max_speed: max_speed as f32,
        })
    }

    /// The thesis AR.Drone's numbers, written out (used only if the design could not run).
    pub(crate) fn fallback() -> Self {
        Self {
            mass: 0.4305,
            gravity: 9.81,
            inertia: [2.04016e-3, 1.56771e-3, 3.51779e-3],
            arm: 0.2,
            b: 1.1317e-7,
            d: 3.0039e-9,
            hover_speed: 3054.4,
            min_speed: 1566.6,
            max_speed: 4261.0,
        }
    }
}
