//! What the daemon publishes besides the per-tick state: a full snapshot of
//! the controller once a second (so a recording that starts mid-run can be
//! re-executed exactly from it), a description of the daemon and its
//! configuration, and a log of the commands it answered.

use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::command::{CommandReply, CommandRequest};

/// Entries of the controller's input histories (max d + max m + 1 = 7, rounded up).
pub const HISTORY_CAPACITY: usize = 8;

/// Bytes of configuration JSON an [`InfoSample`] can carry.
pub const CONFIG_JSON_CAPACITY: usize = 8192;

/// The controller's whole state after tick `tick`: enough to continue the
/// computation bit for bit from the next tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
#[type_name("usm.v6.ControllerSnapshot")]
pub struct ControllerSnapshot {
    /// The snapshot is the state at the end of this tick.
    pub tick: u64,
    /// `seq` of that tick's state sample.
    pub seq: u64,
    pub theta: [f64; 8],
    /// P, column-major: `covariance[col][row]`; zero past θ's length.
    pub covariance: [[f64; 8]; 8],
    /// y(k), y(k−1), … as the next tick will see them (y(k−1) there).
    pub y_past: [f64; HISTORY_CAPACITY],
    /// u0(k), u0(k−1), … as remembered.
    pub u0_past: [f64; HISTORY_CAPACITY],
    /// w(k+d), w(k+d−1), … as fed to the law (its feed-forward's course).
    pub reference_past: [f64; HISTORY_CAPACITY],
    pub estimator_resets: u64,
    pub covariance_resets: u64,
    /// The dead-zone learner's φ̂ towards positive and towards negative.
    pub dead_zone_estimate_deg: f64,
    pub dead_zone_estimate_negative_deg: f64,
    pub dead_zone_last_position: f64,
    pub dead_zone_last_error_sign: f64,
    /// The gains in force (`usmctl set` changes them): Kp, λ, ρ, φ*, the
    /// phase limit.
    pub kp: f64,
    pub lambda: f64,
    pub rho: f64,
    pub phase_bias_deg: f64,
    pub phase_limit_deg: f64,
    /// The motor's speed lag as measured, ticks, and the run it is being
    /// measured on: where it began, where its line was taken from, its
    /// direction (±1), and its ticks so far (valid when `lag_run_active`).
    pub lag_ticks: f64,
    pub lag_run_start_counts: f64,
    pub lag_run_line_counts: f64,
    pub lag_run_direction: f64,
    /// The top speed measured on such runs, scaled to a phase of 90°,
    /// counts per tick: towards positive, towards negative (0 until
    /// measured; absent from recordings of schema 4).
    #[serde(default)]
    pub lag_full_speed_positive: f64,
    #[serde(default)]
    pub lag_full_speed_negative: f64,
    /// The short-move planner (absent from recordings of schema 5: none
    /// planned): the target it judged, the way it drives (±1, 0 when the
    /// law does), the top speed its grid is centred on, the strongest
    /// sin φ that left the rotor on its count, where the rotor lies, the
    /// burst in hand (sin φ, where it began), and the grid's motors still
    /// consistent, one bit each.
    #[serde(default)]
    pub short_move_target_counts: f64,
    #[serde(default)]
    pub short_move_direction: f64,
    #[serde(default)]
    pub short_move_measured_speed: f64,
    #[serde(default)]
    pub short_move_speed_span: f64,
    #[serde(default)]
    pub short_move_floor_sin: f64,
    #[serde(default)]
    pub short_move_position_low: f64,
    #[serde(default)]
    pub short_move_position_high: f64,
    #[serde(default)]
    pub short_move_burst_sin: f64,
    #[serde(default)]
    pub short_move_burst_start_counts: f64,
    #[serde(default)]
    pub short_move_feasible: [[u64; 32]; 2],
    /// 1 when `short_move_target_counts` holds a target; the burst's ticks
    /// and those left; 1 while its travel is yet to be read; the ticks the
    /// drive has been off and those to wait for rest.
    #[serde(default)]
    pub short_move_target_known: u32,
    #[serde(default)]
    pub short_move_burst_ticks: u32,
    #[serde(default)]
    pub short_move_burst_left: u32,
    #[serde(default)]
    pub short_move_pending: u32,
    #[serde(default)]
    pub short_move_off_ticks: u32,
    #[serde(default)]
    pub short_move_wait_ticks: u32,
    pub lag_run_ticks: u32,
    pub lag_run_active: u32,
    pub ticks_at_rest: u32,
    pub dead_zone_ticks_without_motion: u32,
    /// 1 once the first measurement has filled the histories.
    pub primed: u32,
    /// 1 when `dead_zone_last_position` holds a position.
    pub dead_zone_has_last_position: u32,
    /// The law in force: 0 eq. (3), 1 strict.
    pub law: u32,
    /// 1 when the dead-zone is learned, 1 when moving references are fed forward.
    pub dead_zone_learning: u32,
    pub feedforward: u32,
    pub schema_version: u32,
}

impl Default for ControllerSnapshot {
    fn default() -> Self {
        ControllerSnapshot {
            tick: 0,
            seq: 0,
            theta: [0.0; 8],
            covariance: [[0.0; 8]; 8],
            y_past: [0.0; HISTORY_CAPACITY],
            u0_past: [0.0; HISTORY_CAPACITY],
            reference_past: [0.0; HISTORY_CAPACITY],
            estimator_resets: 0,
            covariance_resets: 0,
            dead_zone_estimate_deg: 0.0,
            dead_zone_estimate_negative_deg: 0.0,
            dead_zone_last_position: 0.0,
            dead_zone_last_error_sign: 0.0,
            kp: 0.0,
            lambda: 0.0,
            rho: 0.0,
            phase_bias_deg: 0.0,
            phase_limit_deg: 0.0,
            lag_ticks: 0.0,
            lag_run_start_counts: 0.0,
            lag_run_line_counts: 0.0,
            lag_run_direction: 0.0,
            lag_full_speed_positive: 0.0,
            lag_full_speed_negative: 0.0,
            short_move_target_counts: 0.0,
            short_move_direction: 0.0,
            short_move_measured_speed: 0.0,
            short_move_speed_span: 0.0,
            short_move_floor_sin: 0.0,
            short_move_position_low: 0.0,
            short_move_position_high: 0.0,
            short_move_burst_sin: 0.0,
            short_move_burst_start_counts: 0.0,
            short_move_feasible: [[0; 32]; 2],
            short_move_target_known: 0,
            short_move_burst_ticks: 0,
            short_move_burst_left: 0,
            short_move_pending: 0,
            short_move_off_ticks: 0,
            short_move_wait_ticks: 0,
            lag_run_ticks: 0,
            lag_run_active: 0,
            ticks_at_rest: 0,
            dead_zone_ticks_without_motion: 0,
            primed: 0,
            dead_zone_has_last_position: 0,
            law: 0,
            dead_zone_learning: 0,
            feedforward: 0,
            schema_version: crate::SCHEMA_VERSION,
        }
    }
}

/// The daemon and its configuration, published once at start (kept as
/// history, so a subscriber that comes later still gets it).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("usm.v6.InfoSample")]
pub struct InfoSample {
    /// The daemon's version, UTF-8, NUL-padded.
    pub daemon_version: [u8; 32],
    /// The effective configuration as JSON, UTF-8, `config_json_len` bytes.
    pub config_json: [u8; CONFIG_JSON_CAPACITY],
    pub config_json_len: u32,
    pub schema_version: u32,
    /// CLOCK_MONOTONIC − CLOCK_REALTIME at start, ns (signed), to place ticks in wall time.
    pub monotonic_minus_realtime_ns: i64,
}

impl InfoSample {
    /// Builds one; `None` if the configuration does not fit.
    pub fn new(
        daemon_version: &str,
        config_json: &str,
        monotonic_minus_realtime_ns: i64,
    ) -> Option<InfoSample> {
        let mut info = InfoSample {
            daemon_version: [0; 32],
            config_json: [0; CONFIG_JSON_CAPACITY],
            config_json_len: 0,
            schema_version: crate::SCHEMA_VERSION,
            monotonic_minus_realtime_ns,
        };
        let version = daemon_version.as_bytes();
        let config = config_json.as_bytes();
        if version.len() > info.daemon_version.len() || config.len() > CONFIG_JSON_CAPACITY {
            return None;
        }
        info.daemon_version[..version.len()].copy_from_slice(version);
        info.config_json[..config.len()].copy_from_slice(config);
        info.config_json_len = config.len() as u32;
        Some(info)
    }

    pub fn daemon_version(&self) -> String {
        let end = self
            .daemon_version
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.daemon_version.len());
        String::from_utf8_lossy(&self.daemon_version[..end]).into_owned()
    }

    pub fn config_json(&self) -> String {
        let len = (self.config_json_len as usize).min(CONFIG_JSON_CAPACITY);
        String::from_utf8_lossy(&self.config_json[..len]).into_owned()
    }
}

/// One request the daemon answered, and its answer.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
#[type_name("usm.v6.CommandLogEntry")]
pub struct CommandLogEntry {
    /// CLOCK_MONOTONIC time the daemon answered, ns.
    pub answered_ns: u64,
    pub request: CommandRequest,
    pub reply: CommandReply,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn info_round_trips_and_refuses_what_does_not_fit() {
        let info = InfoSample::new("0.1.0", "{\"a\":1}", -5).unwrap();
        assert_eq!(info.daemon_version(), "0.1.0");
        assert_eq!(info.config_json(), "{\"a\":1}");
        assert!(InfoSample::new("0.1.0", &"x".repeat(CONFIG_JSON_CAPACITY + 1), 0).is_none());
    }
}
