//! Supervisor events: one per change of mode or fault, with where the axis
//! was and which command it had last applied. Published on
//! `usm/<instance>/events` (the last [`EVENT_HISTORY`] kept for late
//! subscribers) and logged by the daemon.

use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::state::{FaultCode, Mode};

/// Events a new subscriber receives at once.
pub const EVENT_HISTORY: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
#[type_name("usm.v6.ModeEvent")]
pub struct ModeEvent {
    /// Tick of the first sample in the new mode.
    pub tick: u64,
    /// CLOCK_MONOTONIC time of that tick's deadline, ns.
    pub timestamp_ns: u64,
    pub position_counts: i64,
    pub setpoint_counts: i64,
    pub last_command_id: u64,
    /// [`Mode`] codes before and after.
    pub from_mode: u32,
    pub to_mode: u32,
    /// [`FaultCode`] after the change (`None` unless it entered Fault).
    pub fault_code: u32,
    pub schema_version: u32,
    /// 0: a change of mode or fault; 1: `usmctl set` changed the
    /// parameters at this tick (mode unchanged; `usmctl get` shows them);
    /// 2: a streamed trajectory ran dry and the reference holds its last
    /// point (`position_counts` is where the rotor was); 3: homing set the
    /// reference (`position_counts` counts from it); 4: homing failed and
    /// the axis is unreferenced (`detail`: the [`crate::HomingFailure`]).
    pub kind: u32,
    /// What `kind` needs besides the rest (0 but for kind 4).
    pub detail: u32,
}

/// [`ModeEvent::kind`] of a change of parameters.
pub const PARAMETERS_CHANGED: u32 = 1;

/// [`ModeEvent::kind`] of a streamed trajectory that ran dry.
pub const STREAM_RAN_DRY: u32 = 2;

/// [`ModeEvent::kind`] of a homing that set the reference.
pub const HOMED: u32 = 3;

/// [`ModeEvent::kind`] of a homing that failed.
pub const HOMING_FAILED: u32 = 4;

impl ModeEvent {
    /// An event of `kind` at `sample`'s tick, the mode going `from_mode` → the sample's.
    pub fn at(sample: &crate::StateSample, from_mode: u32, kind: u32) -> ModeEvent {
        ModeEvent {
            tick: sample.tick,
            timestamp_ns: sample.timestamp_ns,
            position_counts: sample.position_counts,
            setpoint_counts: sample.setpoint_counts,
            last_command_id: sample.last_command_id,
            from_mode,
            to_mode: sample.mode,
            fault_code: sample.fault_code,
            schema_version: crate::SCHEMA_VERSION,
            kind,
            detail: 0,
        }
    }

    /// What happened, in one line.
    pub fn describe(&self) -> String {
        if self.kind == HOMED {
            return format!(
                "tick {}: homed: the axis is referenced, position {} counts",
                self.tick, self.position_counts
            );
        }
        if self.kind == HOMING_FAILED {
            let reason = crate::HomingFailure::from_code(self.detail).map_or_else(
                || format!("unknown reason code {}", self.detail),
                |f| f.describe().to_string(),
            );
            return format!(
                "tick {}: homing failed, the axis is unreferenced: {reason}",
                self.tick
            );
        }
        if self.kind == STREAM_RAN_DRY {
            return format!(
                "tick {}: the streamed trajectory ran dry (no point came in time): holding its last point, setpoint {} counts, position {} counts",
                self.tick, self.setpoint_counts, self.position_counts
            );
        }
        if self.kind == PARAMETERS_CHANGED {
            return format!(
                "tick {}: parameters changed by command {} (usmctl get shows the values in force)",
                self.tick, self.last_command_id
            );
        }
        let name = |code| Mode::from_code(code).map_or("unknown", Mode::name);
        let mut text = format!(
            "tick {}: {} → {} at {} counts (setpoint {}, last command {})",
            self.tick,
            name(self.from_mode),
            name(self.to_mode),
            self.position_counts,
            self.setpoint_counts,
            self.last_command_id
        );
        match FaultCode::from_code(self.fault_code) {
            Some(FaultCode::None) => {}
            Some(fault) => {
                text.push_str(": ");
                text.push_str(fault.describe());
            }
            None => text.push_str(&format!(": unknown fault code {}", self.fault_code)),
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_says_what_happened() {
        let event = ModeEvent {
            tick: 7,
            timestamp_ns: 0,
            position_counts: 501,
            setpoint_counts: 500,
            last_command_id: 3,
            from_mode: Mode::Enabled.code(),
            to_mode: Mode::Fault.code(),
            fault_code: FaultCode::SoftLimit.code(),
            schema_version: crate::SCHEMA_VERSION,
            kind: 0,
            detail: 0,
        };
        let text = event.describe();
        assert!(
            text.starts_with("tick 7: enabled → fault at 501 counts"),
            "{text}"
        );
        assert!(text.contains("soft limits"), "{text}");
    }
}
