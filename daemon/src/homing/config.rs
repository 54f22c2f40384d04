//! The `[homing]` section: how `usmctl home` searches for the reference
//! mark when the command names nothing, where the mark lands, and whether
//! absolute targets wait for it. In degrees and seconds, like `[motion]`.

use serde::{Deserialize, Serialize};
use thiserror::Error;
use usm_shm_schema::HomingMethod;

/// `method` as the file spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodSetting {
    Index,
    HomeSwitch,
    LimitNegative,
    LimitPositive,
    Here,
}

impl MethodSetting {
    pub fn method(self) -> HomingMethod {
        match self {
            MethodSetting::Index => HomingMethod::Index,
            MethodSetting::HomeSwitch => HomingMethod::HomeSwitch,
            MethodSetting::LimitNegative => HomingMethod::LimitNegative,
            MethodSetting::LimitPositive => HomingMethod::LimitPositive,
            MethodSetting::Here => HomingMethod::Here,
        }
    }
}

/// Which way the index search goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    Positive,
    Negative,
}

impl Direction {
    pub fn sign(self) -> f64 {
        match self {
            Direction::Positive => 1.0,
            Direction::Negative => -1.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct HomingConfig {
    /// Refuse absolute moves and setpoints until the axis is referenced.
    /// Unset: on with the mmap backend (hardware), off on the simulated motor.
    pub required: Option<bool>,
    /// The method `usmctl home` uses when it names none.
    pub method: MethodSetting,
    /// Which way the index search goes (the switch methods know their way).
    pub direction: Direction,
    /// The position the reference mark has once homed, counts.
    pub offset_counts: i64,
    /// Speed of the search for the mark.
    pub search_velocity_deg_per_s: f64,
    /// Speed of backing off a switch until it releases, where its edge is
    /// latched: slow, so the edge is found to a count.
    pub latch_velocity_deg_per_s: f64,
    /// The longest search (and back-off) before homing gives up.
    pub search_range_deg: f64,
    /// A switch level counts once it has held this long (bouncing
    /// contacts); a limit switch trips at its first contact all the same.
    pub debounce_ms: f64,
}

impl Default for HomingConfig {
    fn default() -> Self {
        HomingConfig {
            required: None,
            method: MethodSetting::Index,
            direction: Direction::Positive,
            offset_counts: 0,
            search_velocity_deg_per_s: 20.0,
            latch_velocity_deg_per_s: 2.0,
            // A turn and a little: an index is at most one turn away.
            search_range_deg: 400.0,
            debounce_ms: 5.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum HomingConfigError {
    #[error("in [homing]: {key} = {value} is not accepted: use {accepted}")]
    Value {
        key: &'static str,
        value: f64,
        accepted: &'static str,
    },
}

impl HomingConfig {
    pub fn validate(&self) -> Result<(), HomingConfigError> {
        let within = |key, value: f64, low: f64, high: f64, accepted| {
            if value.is_finite() && value >= low && value <= high {
                Ok(())
            } else {
                Err(HomingConfigError::Value {
                    key,
                    value,
                    accepted,
                })
            }
        };
        within(
            "search_velocity_deg_per_s",
            self.search_velocity_deg_per_s,
            0.01,
            1e6,
            "a speed above 0 (and at most [motion] max_velocity_deg_per_s)",
        )?;
        within(
            "latch_velocity_deg_per_s",
            self.latch_velocity_deg_per_s,
            0.01,
            1e6,
            "a speed above 0 (and at most [motion] max_velocity_deg_per_s)",
        )?;
        within(
            "search_range_deg",
            self.search_range_deg,
            1.0,
            1e7,
            "1 to 10000000 degrees",
        )?;
        within("debounce_ms", self.debounce_ms, 0.0, 1000.0, "0 to 1000 ms")?;
        let limit = usm_shm_schema::position::POSITION_LIMIT_COUNTS;
        if !(-limit..=limit).contains(&self.offset_counts) {
            return Err(HomingConfigError::Value {
                key: "offset_counts",
                value: self.offset_counts as f64,
                accepted: "a count within ±1000000000",
            });
        }
        Ok(())
    }

    /// Control periods a switch level must hold to count (0: at once).
    pub fn debounce_periods(&self, period_ns: u64) -> u32 {
        crate::motion_config::whole_periods(self.debounce_ms, period_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert!(HomingConfig::default().validate().is_ok());
        let error = HomingConfig {
            latch_velocity_deg_per_s: 0.0,
            ..HomingConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            error.contains("[homing]") && error.contains("latch_velocity_deg_per_s = 0"),
            "{error}"
        );
        assert_eq!(HomingConfig::default().debounce_periods(1_024_000), 5);
        let none = HomingConfig {
            debounce_ms: 0.0,
            ..HomingConfig::default()
        };
        assert_eq!(none.debounce_periods(1_024_000), 0);
    }
}
