//! `usmctl set key=value …` on the daemon's side: which keys may change
//! while the loop runs, each checked off the loop with the config file's
//! own words, all of a request applied between the same two ticks.
//! `usmctl get` shows [`Tuning::to_json`].

use serde_json::json;
use thiserror::Error;
use usm_control::ControllerConfig;
use usm_shm_schema::assign::{AssignError, assign, split_assignment};
use usm_shm_schema::{Rate, RateKind};

use crate::motion_config::MotionConfig;

/// Keys of `[controller]` that may change while the loop runs.
const CONTROLLER_KEYS: [&str; 8] = [
    "kp",
    "lambda",
    "rho",
    "phase_bias_deg",
    "phase_limit_deg",
    "law",
    "dead_zone_learning",
    "feedforward",
];

/// Keys of `[motion]` that may change while the loop runs; `velocity`,
/// `acceleration` and `jerk` take a rate with its unit (`80deg/s`).
const MOTION_KEYS: [&str; 6] = [
    "velocity_deg_per_s",
    "acceleration_deg_per_s2",
    "jerk_deg_per_s3",
    "shape",
    "on_target_window_counts",
    "on_target_settle_ms",
];

#[derive(Debug, Clone, PartialEq, Error)]
pub enum TuningError {
    #[error("nothing to set: give KEY=VALUE pairs such as kp=4 lambda=0.5 velocity=80deg/s")]
    Empty,
    #[error(transparent)]
    Assignment(#[from] AssignError),
    #[error("{key} cannot change while usmd runs: {why}")]
    NotLive { key: String, why: &'static str },
    #[error("unknown key '{0}': use one of {keys}", keys = live_keys())]
    Unknown(String),
    #[error("{key}={value}: {why}")]
    BadRate {
        key: String,
        value: String,
        why: String,
    },
}

fn live_keys() -> String {
    let mut keys: Vec<&str> = CONTROLLER_KEYS.to_vec();
    keys.extend(["velocity", "acceleration", "jerk"]);
    keys.extend(MOTION_KEYS);
    keys.join(", ")
}

/// The settings in force that `usmctl set` may change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    pub controller: ControllerConfig,
    pub motion: MotionConfig,
}

impl Tuning {
    pub fn from_config(config: &crate::config::Config) -> Tuning {
        Tuning {
            controller: config.controller,
            motion: config.motion,
        }
    }

    /// These settings with `text` (`kp=4 velocity=80deg/s …`) applied, or
    /// the first thing wrong with it; nothing changes unless all is right.
    pub fn apply(&self, text: &str) -> Result<Tuning, TuningError> {
        let mut controller_pairs = Vec::new();
        let mut motion_pairs: Vec<(&str, String)> = Vec::new();
        for assignment in text.split_whitespace() {
            let (key, value) = split_assignment(assignment)?;
            match key {
                key if CONTROLLER_KEYS.contains(&key) => controller_pairs.push((key, value)),
                "velocity" | "acceleration" | "jerk" => {
                    motion_pairs.push(rate_in_degrees(key, value)?);
                }
                key if MOTION_KEYS.contains(&key) => motion_pairs.push((key, value.to_string())),
                "n" | "m" | "d" | "u0_history" | "p0" | "p_trace_max" | "theta0_pole"
                | "theta0_b0" | "b0_min" => {
                    return Err(TuningError::NotLive {
                        key: key.to_string(),
                        why: "the model and the estimator's start are fixed when the loop starts; change [controller] in the config file and restart usmd",
                    });
                }
                "braking" => {
                    return Err(TuningError::NotLive {
                        key: key.to_string(),
                        why: "braking is chosen as the loop starts; change [controller] braking in the config file and restart usmd",
                    });
                }
                "max_velocity_deg_per_s"
                | "max_acceleration_deg_per_s2"
                | "max_jerk_deg_per_s3" => {
                    return Err(TuningError::NotLive {
                        key: key.to_string(),
                        why: "the most a move may ask for is the motor's; change [motion] in the config file and restart usmd",
                    });
                }
                key => return Err(TuningError::Unknown(key.to_string())),
            }
        }
        if controller_pairs.is_empty() && motion_pairs.is_empty() {
            return Err(TuningError::Empty);
        }
        let controller = assign(&self.controller, &controller_pairs)
            .map_err(|error| in_section("controller", &controller_pairs, error))?;
        let motion_pairs: Vec<(&str, &str)> = motion_pairs
            .iter()
            .map(|(key, value)| (*key, value.as_str()))
            .collect();
        let motion: MotionConfig = assign(&self.motion, &motion_pairs)
            .map_err(|error| in_section("motion", &motion_pairs, error))?;
        motion
            .validate()
            .map_err(|error| AssignError::Rejected(error.to_string()))?;
        Ok(Tuning { controller, motion })
    }

    /// The values in force, as `usmctl get --json` prints them.
    pub fn to_json(&self) -> serde_json::Value {
        let c = &self.controller;
        let m = &self.motion;
        json!({
            "controller": {
                "kp": c.kp,
                "lambda": c.lambda,
                "rho": c.forgetting,
                "phase_bias_deg": c.phase_bias_deg,
                "phase_limit_deg": c.phase_limit_deg,
                "law": c.law.name(),
                "dead_zone_learning": c.dead_zone_learning,
                "feedforward": c.feedforward,
            },
            "motion": {
                "velocity_deg_per_s": m.velocity_deg_per_s,
                "acceleration_deg_per_s2": m.acceleration_deg_per_s2,
                "jerk_deg_per_s3": m.jerk_deg_per_s3,
                "shape": m.shape,
                "on_target_window_counts": m.on_target_window_counts,
                "on_target_settle_ms": m.on_target_settle_ms,
            },
        })
    }
}

/// A value the section refused, named as the config file names it (the
/// section's own checks already say "in [controller]: …").
fn in_section(section: &str, pairs: &[(&str, &str)], error: AssignError) -> TuningError {
    match error {
        AssignError::Rejected(words) if !words.starts_with("in [") => {
            let given: Vec<String> = pairs.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            AssignError::Rejected(format!("in [{section}]: {}: {words}", given.join(", "))).into()
        }
        error => error.into(),
    }
}

/// `velocity=80deg/s` as `velocity_deg_per_s=80` (and so on): the config
/// file's key, in degrees.
fn rate_in_degrees(key: &str, value: &str) -> Result<(&'static str, String), TuningError> {
    let (kind, config_key) = match key {
        "velocity" => (RateKind::Velocity, "velocity_deg_per_s"),
        "acceleration" => (RateKind::Acceleration, "acceleration_deg_per_s2"),
        _ => (RateKind::Jerk, "jerk_deg_per_s3"),
    };
    let bad = |why: String| TuningError::BadRate {
        key: key.to_string(),
        value: value.to_string(),
        why,
    };
    let rate = Rate::parse(kind, value).map_err(|error| bad(error.to_string()))?;
    // Degrees per turn over counts per turn cancel: any encoder will do.
    let degrees = rate.value * rate.unit.counts_per_unit(360);
    Ok((config_key, degrees.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn defaults() -> Tuning {
        Tuning {
            controller: ControllerConfig::default(),
            motion: MotionConfig::default(),
        }
    }

    #[test]
    fn live_keys_change_and_others_are_refused_in_the_config_words() {
        let tuned = defaults()
            .apply("kp=4 lambda=0.5 rho=0.995 velocity=80deg/s law=strict")
            .unwrap();
        assert_eq!(tuned.controller.kp, 4.0);
        assert_eq!(tuned.controller.lambda, 0.5);
        assert_eq!(tuned.controller.forgetting, 0.995);
        assert_eq!(tuned.controller.law, usm_control::Law::Strict);
        assert!((tuned.motion.velocity_deg_per_s - 80.0).abs() < 1e-9);
        let tuned = defaults().apply("velocity=1rev/s").err().unwrap();
        assert!(
            tuned.to_string().contains("above max_velocity_deg_per_s"),
            "{tuned}"
        );
        for (text, words) in [
            ("kp=-1", "in [controller]: kp = -1 is not accepted"),
            ("kp", "use KEY=VALUE"),
            ("", "nothing to set"),
            ("ki=1", "unknown key 'ki'"),
            ("n=3", "n cannot change while usmd runs"),
            ("max_velocity_deg_per_s=500", "is the motor's"),
            ("velocity=80", "velocity=80:"),
            (
                "on_target_settle_ms=-5",
                "in [motion]: on_target_settle_ms = -5",
            ),
            (
                "law=fast",
                "in [controller]: law = fast: unknown variant `fast`",
            ),
        ] {
            let error = defaults().apply(text).err().unwrap().to_string();
            assert!(error.contains(words), "{text}: {error}");
            assert_eq!(error.lines().count(), 1, "{text}: {error}");
        }
        let json = defaults().to_json();
        assert_eq!(json["controller"]["kp"], 5.0);
        assert_eq!(json["motion"]["shape"], "s-curve");
    }
}
