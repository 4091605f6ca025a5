//! Wind: a deterministic part (constant, step, 1-cosine gust) and Dryden turbulence in the
//! MIL-F-8785C low-altitude form, driven by white noise the caller supplies (so this crate
//! needs no random number generator and a seeded caller gets a reproducible wind).

use core::f64::consts::PI;
use core::fmt;

use nalgebra::{ComplexField, Vector3};

/// Metres per foot (MIL-F-8785C writes its scale lengths in feet).
const M_PER_FT: f64 = 0.3048;

/// MIL-F-8785C's wind speed at 20 ft for light turbulence, m/s (15 knots).
pub const W20_LIGHT_M_S: f64 = 15.0 * 1852.0 / 3600.0;
/// MIL-F-8785C's wind speed at 20 ft for moderate turbulence, m/s (30 knots).
pub const W20_MODERATE_M_S: f64 = 30.0 * 1852.0 / 3600.0;
/// MIL-F-8785C's wind speed at 20 ft for severe turbulence, m/s (45 knots).
pub const W20_SEVERE_M_S: f64 = 45.0 * 1852.0 / 3600.0;

/// Why a wind description was refused; each variant names the field.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum WindError {
    /// A velocity is not finite.
    Velocity,
    /// A time is not finite, or a duration not finite and positive.
    Time,
    /// The Dryden altitude is not finite and non-negative.
    Altitude,
    /// The Dryden intensity (wind speed at 20 ft) is not finite and non-negative.
    Intensity,
    /// The Dryden advection speed is not finite and at least 0.1 m/s.
    Airspeed,
    /// The Dryden time step is not finite and positive.
    TimeStep,
}

impl fmt::Display for WindError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Velocity => "wind velocities must be finite",
            Self::Time => "wind times must be finite and durations > 0 s",
            Self::Altitude => "turbulence altitude must be finite and >= 0 m",
            Self::Intensity => "turbulence wind speed at 20 ft must be finite and >= 0 m/s",
            Self::Airspeed => "turbulence advection speed must be finite and >= 0.1 m/s",
            Self::TimeStep => "turbulence time step must be finite and > 0 s",
        })
    }
}

impl core::error::Error for WindError {}

fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A step change of the wind at `time_s` by `change_m_s` (earth frame, m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindStep {
    /// When the wind changes, s.
    pub time_s: f64,
    /// The change, earth frame, m/s.
    pub change_m_s: Vector3<f64>,
}

/// A 1-cosine gust: `v(t) = A (1 - cos(2 pi (t - t0) / T)) / 2` for `t0 <= t <= t0 + T`, else 0
/// (the discrete gust of MIL-F-8785C 3.7.4 ramps up with `(1 - cos(pi x / d_m)) / 2` over the
/// gust length `d_m`; this is that ramp followed by its mirror image, the full bump of length
/// `2 d_m` that the certification rules use).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CosineGust {
    /// Start `t0`, s.
    pub start_s: f64,
    /// Duration `T` (twice the gust length over the advection speed), s.
    pub duration_s: f64,
    /// Peak `A`, earth frame, m/s.
    pub peak_m_s: Vector3<f64>,
}

impl CosineGust {
    /// The gust velocity at time `t_s`, m/s.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use nalgebra::Vector3;
    /// use quad_dynamics::CosineGust;
    /// let g = CosineGust { start_s: 1.0, duration_s: 2.0, peak_m_s: Vector3::new(3.0, 0.0, 0.0) };
    /// assert_relative_eq!(g.at(2.0).x, 3.0, epsilon = 1e-12); // the peak, half-way
    /// assert_eq!(g.at(0.5), Vector3::zeros());
    /// ```
    pub fn at(&self, t_s: f64) -> Vector3<f64> {
        let x = (t_s - self.start_s) / self.duration_s;
        if (0.0..=1.0).contains(&x) {
            self.peak_m_s * (0.5 * (1.0 - ComplexField::cos(2.0 * PI * x)))
        } else {
            Vector3::zeros()
        }
    }
}

/// The deterministic wind, earth frame (x, y, z up), m/s: a constant, an optional step and an
/// optional 1-cosine gust, summed. Turbulence ([`DrydenTurbulence`]) adds on top.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use quad_dynamics::{Wind, WindStep};
/// let w = Wind {
///     step: Some(WindStep { time_s: 2.0, change_m_s: Vector3::new(0.0, 1.0, 0.0) }),
///     ..Wind::constant(Vector3::new(2.0, 0.0, 0.0))
/// };
/// assert_eq!(w.at(1.0), Vector3::new(2.0, 0.0, 0.0));
/// assert_eq!(w.at(2.0), Vector3::new(2.0, 1.0, 0.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wind {
    /// Constant part, m/s.
    pub constant_m_s: Vector3<f64>,
    /// Optional step (applies from its time on).
    pub step: Option<WindStep>,
    /// Optional 1-cosine gust.
    pub gust: Option<CosineGust>,
}

impl Wind {
    /// Still air.
    pub fn still() -> Self {
        Self::default()
    }

    /// A constant wind, m/s.
    pub fn constant(velocity_m_s: Vector3<f64>) -> Self {
        Self {
            constant_m_s: velocity_m_s,
            ..Self::default()
        }
    }

    /// Checks every value.
    ///
    /// # Errors
    /// [`WindError::Velocity`] or [`WindError::Time`].
    pub fn validate(&self) -> Result<(), WindError> {
        if !finite(&self.constant_m_s) {
            return Err(WindError::Velocity);
        }
        if let Some(s) = &self.step {
            if !finite(&s.change_m_s) {
                return Err(WindError::Velocity);
            }
            if !s.time_s.is_finite() {
                return Err(WindError::Time);
            }
        }
        if let Some(g) = &self.gust {
            if !finite(&g.peak_m_s) {
                return Err(WindError::Velocity);
            }
            if !(g.start_s.is_finite() && g.duration_s.is_finite() && g.duration_s > 0.0) {
                return Err(WindError::Time);
            }
        }
        Ok(())
    }

    /// True when the wind is still air at all times (no constant, no step, no gust).
    pub fn is_still(&self) -> bool {
        self.constant_m_s == Vector3::zeros() && self.step.is_none() && self.gust.is_none()
    }

    /// The wind at time `t_s`, m/s.
    pub fn at(&self, t_s: f64) -> Vector3<f64> {
        let mut w = self.constant_m_s;
        if let Some(s) = &self.step
            && t_s >= s.time_s
        {
            w += s.change_m_s;
        }
        if let Some(g) = &self.gust {
            w += g.at(t_s);
        }
        w
    }
}

/// Dryden turbulence inputs (MIL-F-8785C 3.7.2.3, low altitude, below 1000 ft).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenConfig {
    /// Height above the ground, m. The scale lengths are proportional to it near the ground;
    /// below 10 ft (3.05 m) the 10 ft values are used, above 1000 ft the 1000 ft values (the
    /// low-altitude model's range).
    pub altitude_m: f64,
    /// Intensity: the mean wind speed at 20 ft, `W20`, m/s ([`W20_LIGHT_M_S`] and its
    /// neighbours); `sigma_w = 0.1 W20`.
    pub wind_speed_20ft_m_s: f64,
    /// Speed at which the frozen turbulence field is carried past the drone (Taylor's
    /// hypothesis: the mean wind for a hovering drone, the air speed in flight), m/s, >= 0.1.
    pub airspeed_m_s: f64,
}

/// Intensities and scale lengths of the three components (u along the mean wind, v across it
/// horizontally, w vertical).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenScales {
    /// `(sigma_u, sigma_v, sigma_w)`, m/s.
    pub sigma_m_s: [f64; 3],
    /// `(L_u, L_v, L_w)`, m.
    pub length_m: [f64; 3],
}

impl DrydenConfig {
    /// Checks every value.
    ///
    /// # Errors
    /// The [`WindError`] naming the bad field.
    pub fn validate(&self) -> Result<(), WindError> {
        if !(self.altitude_m.is_finite() && self.altitude_m >= 0.0) {
            return Err(WindError::Altitude);
        }
        if !(self.wind_speed_20ft_m_s.is_finite() && self.wind_speed_20ft_m_s >= 0.0) {
            return Err(WindError::Intensity);
        }
        if !(self.airspeed_m_s.is_finite() && self.airspeed_m_s >= 0.1) {
            return Err(WindError::Airspeed);
        }
        Ok(())
    }

    /// MIL-F-8785C low altitude, `h` in ft clamped to 10..1000:
    /// `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2` (ft), `sigma_w = 0.1 W20`,
    /// `sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4`.
    ///
    /// # Example
    /// ```
    /// use approx::assert_relative_eq;
    /// use quad_dynamics::{DrydenConfig, W20_LIGHT_M_S};
    /// let c = DrydenConfig { altitude_m: 1000.0 * 0.3048, wind_speed_20ft_m_s: W20_LIGHT_M_S, airspeed_m_s: 5.0 };
    /// let s = c.scales();
    /// // At 1000 ft the three scale lengths meet at 1000 ft and the intensities at sigma_w.
    /// assert_relative_eq!(s.length_m[0], 1000.0 * 0.3048, max_relative = 1e-12);
    /// assert_relative_eq!(s.sigma_m_s[0], s.sigma_m_s[2], max_relative = 1e-12);
    /// ```
    pub fn scales(&self) -> DrydenScales {
        let h_ft = (self.altitude_m / M_PER_FT).clamp(10.0, 1000.0);
        let base = 0.177 + 0.000823 * h_ft;
        let l_uv = h_ft / ComplexField::powf(base, 1.2) * M_PER_FT;
        let sigma_w = 0.1 * self.wind_speed_20ft_m_s;
        let sigma_uv = sigma_w / ComplexField::powf(base, 0.4);
        DrydenScales {
            sigma_m_s: [sigma_uv, sigma_uv, sigma_w],
            length_m: [l_uv, l_uv, h_ft * M_PER_FT],
        }
    }

    /// The analytic one-sided power spectral densities of the three components at frequency
    /// `f_hz` (Hz), in (m/s)^2/Hz (the variance is their integral over 0..infinity Hz):
    ///
    /// ```text
    /// Phi_u(w) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u w / V)^2)                 per rad/s
    /// Phi_v(w) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v w / V)^2) / (1 + (L_v w / V)^2)^2
    /// ```
    /// and `Phi_w` as `Phi_v` with `L_w`, `sigma_w`; `w = 2 pi f`, per Hz = 2 pi per rad/s.
    pub fn psd_m2_s2_per_hz(&self, f_hz: f64) -> [f64; 3] {
        let s = self.scales();
        let v = self.airspeed_m_s;
        let w = 2.0 * PI * f_hz;
        let mut out = [0.0; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let l = s.length_m[i];
            let x2 = (l * w / v) * (l * w / v);
            let per_rad_s = if i == 0 {
                s.sigma_m_s[i] * s.sigma_m_s[i] * 2.0 * l / (PI * v) / (1.0 + x2)
            } else {
                s.sigma_m_s[i] * s.sigma_m_s[i] * l / (PI * v) * (1.0 + 3.0 * x2)
                    / ((1.0 + x2) * (1.0 + x2))
            };
            *o = 2.0 * PI * per_rad_s;
        }
        out
    }
}

/// Dryden turbulence: the MIL-F-8785C forming filters
///
/// ```text
/// H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s)
/// H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2,   T = L / V
/// ```
/// (and `H_w` as `H_v`), discretised exactly for a time step `h`: each filter is a linear
/// system driven by continuous white noise, so its state at the sample times is a discrete
/// Gauss-Markov process `x_{k+1} = e^{A h} x_k + n_k` with `n_k` Gaussian of covariance
/// `Q = integral_0^h e^{A t} B B^T e^{A^T t} q dt` (closed form below), which has exactly the
/// continuous process' covariance at the samples; the sampled PSD is the continuous one plus
/// its aliases beyond the Nyquist frequency. `H_v` as two first-order stages
/// `x1 = k/(1 + T s) n`, `x2 = x1/(1 + T s)`, output `sqrt(3) x1 + (1 - sqrt(3)) x2`.
///
/// The caller supplies five independent standard normal numbers per step (one for u, two for
/// each of v and w). The state starts from zero (calm air); the stationary variance is reached
/// after a few `T_u`.
///
/// # Example
/// ```
/// use quad_dynamics::{DrydenConfig, DrydenTurbulence, W20_LIGHT_M_S};
/// let c = DrydenConfig { altitude_m: 2.0, wind_speed_20ft_m_s: W20_LIGHT_M_S, airspeed_m_s: 3.0 };
/// let mut d = DrydenTurbulence::new(c, 0.01).unwrap();
/// let g = d.step(&[0.3, -1.2, 0.5, 0.9, -0.1]);
/// assert!(g.iter().all(|x| x.is_finite()) && g.x != 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenTurbulence {
    config: DrydenConfig,
    /// `e^{-h/T}` per component.
    decay: [f64; 3],
    /// u: noise standard deviation per step.
    u_noise: f64,
    /// v and w: lower Cholesky factor `[l11, l21, l22]` of the noise covariance.
    vw_noise: [[f64; 3]; 2],
    /// `h / T` for v and w (the coupling of the second stage to the first).
    vw_h_over_t: [f64; 2],
    u: f64,
    /// `[x1, x2]` of v and of w.
    vw: [[f64; 2]; 2],
}

impl DrydenTurbulence {
    /// The forming filters for `config` stepped every `dt_s` seconds.
    ///
    /// # Errors
    /// The [`WindError`] of [`DrydenConfig::validate`], or [`WindError::TimeStep`].
    pub fn new(config: DrydenConfig, dt_s: f64) -> Result<Self, WindError> {
        config.validate()?;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(WindError::TimeStep);
        }
        let s = config.scales();
        let mut decay = [0.0; 3];
        for (d, l) in decay.iter_mut().zip(s.length_m) {
            *d = ComplexField::exp(-dt_s * config.airspeed_m_s / l);
        }
        // u: stationary variance sigma_u^2 (q k^2 / (2 T) with q = pi, k = sigma sqrt(2 L/(pi V))),
        // so the one-step noise variance is sigma^2 (1 - e^{-2h/T}).
        let u_noise = s.sigma_m_s[0] * ComplexField::sqrt(1.0 - decay[0] * decay[0]);
        let mut vw_noise = [[0.0; 3]; 2];
        let mut vw_h_over_t = [0.0; 2];
        for j in 0..2 {
            let i = j + 1;
            let a = dt_s * config.airspeed_m_s / s.length_m[i]; // S = h / T
            let e = decay[i] * decay[i]; // e^{-2S}
            // Q = sigma^2 [[I0, I1], [I1, I2]] with I_n = integral_0^S s^n e^{-2s} ds (times
            // q k^2 / T = sigma^2 for q = pi, k = sigma sqrt(L / (pi V))).
            let i0 = 0.5 * (1.0 - e);
            let i1 = 0.25 * (1.0 - e * (1.0 + 2.0 * a));
            let i2 = 0.25 * (1.0 - e * (1.0 + 2.0 * a + 2.0 * a * a));
            let var = s.sigma_m_s[i] * s.sigma_m_s[i];
            let l11 = ComplexField::sqrt(var * i0);
            let l21 = if l11 > 0.0 { var * i1 / l11 } else { 0.0 };
            let l22 = ComplexField::sqrt((var * i2 - l21 * l21).max(0.0));
            vw_noise[j] = [l11, l21, l22];
            vw_h_over_t[j] = a;
        }
        Ok(Self {
            config,
            decay,
            u_noise,
            vw_noise,
            vw_h_over_t,
            u: 0.0,
            vw: [[0.0; 2]; 2],
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DrydenConfig {
        &self.config
    }

    /// Advance one step with five standard normal numbers; returns the new turbulence
    /// velocity `(u, v, w)` in wind axes (u along the mean wind, v to its left, w up), m/s.
    pub fn step(&mut self, white: &[f64; 5]) -> Vector3<f64> {
        self.u = self.decay[0] * self.u + self.u_noise * white[0];
        for j in 0..2 {
            let d = self.decay[j + 1];
            let [x1, x2] = self.vw[j];
            let [l11, l21, l22] = self.vw_noise[j];
            let (n1, n2) = (white[1 + 2 * j], white[2 + 2 * j]);
            // e^{A h} = e^{-h/T} [[1, 0], [h/T, 1]].
            self.vw[j] = [
                d * x1 + l11 * n1,
                d * (self.vw_h_over_t[j] * x1 + x2) + l21 * n1 + l22 * n2,
            ];
        }
        self.velocity()
    }

    /// The current turbulence velocity `(u, v, w)` in wind axes, m/s.
    pub fn velocity(&self) -> Vector3<f64> {
        let r3 = ComplexField::sqrt(3.0);
        let out = |x: [f64; 2]| r3 * x[0] + (1.0 - r3) * x[1];
        Vector3::new(self.u, out(self.vw[0]), out(self.vw[1]))
    }
}

/// Wind axes to earth: u along the horizontal heading `heading_rad` (from earth +x toward +y),
/// v 90 degrees to its left, w up.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use nalgebra::Vector3;
/// use quad_dynamics::wind_axes_to_earth;
/// let e = wind_axes_to_earth(&Vector3::new(1.0, 0.0, 0.5), core::f64::consts::FRAC_PI_2);
/// assert_relative_eq!(e, Vector3::new(0.0, 1.0, 0.5), epsilon = 1e-15);
/// ```
pub fn wind_axes_to_earth(uvw_m_s: &Vector3<f64>, heading_rad: f64) -> Vector3<f64> {
    let (s, c) = ComplexField::sin_cos(heading_rad);
    Vector3::new(
        c * uvw_m_s.x - s * uvw_m_s.y,
        s * uvw_m_s.x + c * uvw_m_s.y,
        uvw_m_s.z,
    )
}
