//! Reading and writing a scenario as JSON.

use super::Scenario;
use crate::sim::config::ConfigError;

impl Scenario {
    /// Parse a JSON scenario file and validate it.
    ///
    /// A missing or unknown field is reported by name with its line and column; a
    /// non-physical value by its path (see [`Scenario::validate`]).
    ///
    /// # Example
    /// ```
    /// use quad_sim::sim::{ConfigError, Scenario};
    /// let json = r#"{ "name": "hover", "duration_s": 5.0,
    ///                 "initial_position_m": [0.0, 0.0, 1.0],
    ///                 "reference": { "local": { "steps": [
    ///                     { "at_s": 0.0, "height_m": 1.0, "roll_rad": 0.0,
    ///                       "pitch_rad": 0.0, "yaw_rad": 0.0 } ] } } }"#;
    /// assert!(Scenario::from_json(json).is_ok());
    /// let missing = json.replace(r#""duration_s": 5.0,"#, "");
    /// let e = Scenario::from_json(&missing).unwrap_err();
    /// assert!(e.to_string().contains("duration_s"));
    /// ```
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let s: Self = serde_json::from_str(text).map_err(|e| ConfigError::Parse {
            message: e.to_string(),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario as pretty JSON (the format [`Scenario::from_json`] reads).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
