//! The `[motion]` section: the limits a profiled move takes when the
//! client names none, the most any move may ask for, and what "on target"
//! means. In degrees and seconds, as an operator thinks of a stage.

use serde::Deserialize;
use thiserror::Error;
use usm_control::motion::MotionLimits;

/// Shape of a move that names no jerk limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileShape {
    /// Jerk-limited at `jerk_deg_per_s3`.
    SCurve,
    /// No jerk limit: the acceleration steps.
    Trapezoid,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionConfig {
    /// Defaults of `usmctl move`.
    pub velocity_deg_per_s: f64,
    pub acceleration_deg_per_s2: f64,
    pub jerk_deg_per_s3: f64,
    pub shape: ProfileShape,
    /// The most a move may ask for. Default 150°/s: below the simulated
    /// motor's 170°/s at full drive, so the controller has phase left to
    /// correct with.
    pub max_velocity_deg_per_s: f64,
    pub max_acceleration_deg_per_s2: f64,
    pub max_jerk_deg_per_s3: f64,
    /// On target: |target − position| within this, counts, ...
    pub on_target_window_counts: f64,
    /// ... for this long after the reference came to rest, milliseconds.
    pub on_target_settle_ms: f64,
}

impl Default for MotionConfig {
    fn default() -> Self {
        MotionConfig {
            velocity_deg_per_s: 50.0,
            acceleration_deg_per_s2: 500.0,
            jerk_deg_per_s3: 20_000.0,
            shape: ProfileShape::SCurve,
            max_velocity_deg_per_s: 150.0,
            max_acceleration_deg_per_s2: 10_000.0,
            max_jerk_deg_per_s3: 1_000_000.0,
            on_target_window_counts: 1.0,
            on_target_settle_ms: 20.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum MotionConfigError {
    #[error("in [motion]: {key} = {value} is not accepted: use {accepted}")]
    Value {
        key: &'static str,
        value: f64,
        accepted: &'static str,
    },
    #[error("in [motion]: {key} = {value} is above {max_key} = {max}: lower it or raise the limit")]
    AboveLimit {
        key: &'static str,
        value: f64,
        max_key: &'static str,
        max: f64,
    },
}

/// The limits of one move, in counts, and the most any may ask for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveRules {
    pub default: MotionLimits,
    pub velocity_max_counts_per_s: f64,
    pub acceleration_max_counts_per_s2: f64,
    pub jerk_max_counts_per_s3: f64,
}

impl MotionConfig {
    pub fn validate(&self) -> Result<(), MotionConfigError> {
        let positive = "a positive, finite number";
        let pairs = [
            (
                "velocity_deg_per_s",
                self.velocity_deg_per_s,
                "max_velocity_deg_per_s",
                self.max_velocity_deg_per_s,
            ),
            (
                "acceleration_deg_per_s2",
                self.acceleration_deg_per_s2,
                "max_acceleration_deg_per_s2",
                self.max_acceleration_deg_per_s2,
            ),
            (
                "jerk_deg_per_s3",
                self.jerk_deg_per_s3,
                "max_jerk_deg_per_s3",
                self.max_jerk_deg_per_s3,
            ),
        ];
        for (key, value, max_key, max) in pairs {
            for (key, value) in [(key, value), (max_key, max)] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(MotionConfigError::Value {
                        key,
                        value,
                        accepted: positive,
                    });
                }
            }
            if value > max {
                return Err(MotionConfigError::AboveLimit {
                    key,
                    value,
                    max_key,
                    max,
                });
            }
        }
        if !(self.on_target_window_counts.is_finite() && self.on_target_window_counts >= 0.0) {
            return Err(MotionConfigError::Value {
                key: "on_target_window_counts",
                value: self.on_target_window_counts,
                accepted: "0 or more counts",
            });
        }
        if !(self.on_target_settle_ms.is_finite()
            && (0.0..=10_000.0).contains(&self.on_target_settle_ms))
        {
            return Err(MotionConfigError::Value {
                key: "on_target_settle_ms",
                value: self.on_target_settle_ms,
                accepted: "0 to 10000 ms",
            });
        }
        Ok(())
    }

    /// The limits in counts for an encoder of `counts_per_rev` (the
    /// section is valid: `validate` has run).
    pub fn rules(&self, counts_per_rev: u32) -> MoveRules {
        let counts_per_deg = f64::from(counts_per_rev) / 360.0;
        let jerk = self.jerk_deg_per_s3 * counts_per_deg;
        MoveRules {
            default: MotionLimits {
                velocity_counts_per_s: self.velocity_deg_per_s * counts_per_deg,
                acceleration_counts_per_s2: self.acceleration_deg_per_s2 * counts_per_deg,
                jerk_counts_per_s3: (self.shape == ProfileShape::SCurve).then_some(jerk),
            },
            velocity_max_counts_per_s: self.max_velocity_deg_per_s * counts_per_deg,
            acceleration_max_counts_per_s2: self.max_acceleration_deg_per_s2 * counts_per_deg,
            jerk_max_counts_per_s3: self.max_jerk_deg_per_s3 * counts_per_deg,
        }
    }

    /// The settling time in whole control periods (at least one).
    pub fn settle_periods(&self, period_ns: u64) -> u32 {
        whole_periods(self.on_target_settle_ms, period_ns).max(1)
    }
}

/// Control periods that `ms` lasts, rounded up (saturating at `u32::MAX`).
pub fn whole_periods(ms: f64, period_ns: u64) -> u32 {
    let periods = (ms * 1e6 / period_ns.max(1) as f64).ceil();
    periods.clamp(0.0, f64::from(u32::MAX)) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert_eq!(MotionConfig::default().validate(), Ok(()));
        let error = MotionConfig {
            velocity_deg_per_s: -5.0,
            ..MotionConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            error.contains("velocity_deg_per_s = -5") && error.contains("positive"),
            "{error}"
        );
        let error = MotionConfig {
            velocity_deg_per_s: 200.0,
            ..MotionConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            error.contains("above max_velocity_deg_per_s = 150"),
            "{error}"
        );
    }

    #[test]
    fn twenty_milliseconds_are_twenty_periods_of_1024_us() {
        assert_eq!(MotionConfig::default().settle_periods(1_024_000), 20);
    }
}
