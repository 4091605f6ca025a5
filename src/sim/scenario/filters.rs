//! The local and global filters a scenario flies on.

use serde::{Deserialize, Serialize};

/// Local (attitude) estimator: the four ways of section 4.2 to get an angle from the gyro.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LocalFilter {
    /// Plain gyro integral (no correction; drifts with the bias).
    DirectIntegration,
    /// Gyro integral through a first-order high-pass filter (equation 4.9), the thesis' choice.
    HighPass,
    /// Complementary filter of gyro and accelerometer angle (equations 4.13 to 4.15).
    Complementary,
    /// Two-state angle/bias Kalman filter (equations 4.17 to 4.24).
    Kalman,
}

impl LocalFilter {
    /// All four, in the order of figure 5.9.
    pub const ALL: [Self; 4] = [
        Self::DirectIntegration,
        Self::HighPass,
        Self::Complementary,
        Self::Kalman,
    ];

    /// A short name for columns and legends.
    pub const fn name(self) -> &'static str {
        match self {
            Self::DirectIntegration => "direct",
            Self::HighPass => "high_pass",
            Self::Complementary => "complementary",
            Self::Kalman => "kalman",
        }
    }
}

/// Global (position) estimator of section 4.4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GlobalFilter {
    /// First-order low-pass position and velocity filters (equations 4.27 to 4.30), the
    /// thesis' choice.
    LowPass,
    /// Complementary filter of camera position and estimated acceleration (figure 4.11).
    Complementary,
    /// Position/velocity Kalman filter with acceleration input (equations 4.35 to 4.37).
    Kalman,
}

impl GlobalFilter {
    /// All three, in the order of figure 5.14.
    pub const ALL: [Self; 3] = [Self::LowPass, Self::Complementary, Self::Kalman];

    /// A short name for columns and legends.
    pub const fn name(self) -> &'static str {
        match self {
            Self::LowPass => "low_pass",
            Self::Complementary => "complementary",
            Self::Kalman => "kalman",
        }
    }
}
