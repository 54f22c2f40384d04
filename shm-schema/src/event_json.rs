//! The supervisor's events as JSON: the modes by name and the fault in
//! words, as recordings carry them on `/usm/events`, `usmctl events --json`
//! prints them and the live Foxglove view serves them.

use crate::{FaultCode, Mode, ModeEvent};
use serde_json::{Value, json};

/// The schema name of [`event_json`]'s objects.
pub const EVENT_SCHEMA: &str = "usm.v6.Event";

/// One event: the modes by name, the fault in words (null for none).
pub fn event_json(event: &ModeEvent) -> Value {
    let name = |code| Mode::from_code(code).map_or("unknown", Mode::name);
    let fault = match FaultCode::from_code(event.fault_code) {
        Some(FaultCode::None) => None,
        Some(fault) => Some(fault.describe().to_string()),
        None => Some(format!("unknown fault code {}", event.fault_code)),
    };
    json!({
        "tick": event.tick,
        "timestamp_ns": event.timestamp_ns,
        "from": name(event.from_mode),
        "to": name(event.to_mode),
        "fault_code": event.fault_code,
        "fault": fault,
        "position_counts": event.position_counts,
        "setpoint_counts": event.setpoint_counts,
        "last_command_id": event.last_command_id,
        "kind": event.kind,
        "detail": event.detail,
    })
}

/// An [`event_json`] object read back into its event (a remote client's
/// events); None when a field is missing or mistyped.
pub fn event_from_json(value: &Value) -> Option<ModeEvent> {
    let integer = |key: &str| value.get(key)?.as_u64();
    let small = |key: &str| u32::try_from(integer(key)?).ok();
    let signed = |key: &str| value.get(key)?.as_i64();
    let mode = |key: &str| {
        let name = value.get(key)?.as_str()?;
        (0..8).find(|&code| Mode::from_code(code).map(Mode::name) == Some(name))
    };
    Some(ModeEvent {
        tick: integer("tick")?,
        timestamp_ns: integer("timestamp_ns")?,
        from_mode: mode("from")?,
        to_mode: mode("to")?,
        fault_code: small("fault_code")?,
        position_counts: signed("position_counts")?,
        setpoint_counts: signed("setpoint_counts")?,
        last_command_id: integer("last_command_id")?,
        schema_version: crate::SCHEMA_VERSION,
        // Absent in recordings made before they were added: a change of mode.
        kind: small("kind").unwrap_or(0),
        detail: small("detail").unwrap_or(0),
    })
}

/// The JSON schema of [`event_json`]'s objects.
pub fn event_schema() -> Value {
    let mode = json!({"type": "string", "enum": ["disabled", "enabled", "fault", "unknown"]});
    json!({
        "title": EVENT_SCHEMA,
        "description": "A change of the supervisor's mode, with the fault that caused it",
        "type": "object",
        "properties": {
            "tick": {"type": "integer"},
            "timestamp_ns": {"type": "integer", "description": "CLOCK_MONOTONIC"},
            "from": mode,
            "to": mode,
            "fault_code": {"type": "integer"},
            "fault": {"type": ["string", "null"], "description": "in words; null for none"},
            "position_counts": {"type": "integer"},
            "setpoint_counts": {"type": "integer"},
            "last_command_id": {"type": "integer"},
            "kind": {"type": "integer", "description": "0 a change of mode, 1 parameters changed, 2 a streamed trajectory ran dry, 3 homed, 4 homing failed"},
            "detail": {"type": "integer", "description": "for kind 4, the homing failure's code"},
        },
        "required": ["tick", "timestamp_ns", "from", "to", "fault_code", "fault",
            "position_counts", "setpoint_counts", "last_command_id"],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_lists_what_an_event_carries() {
        let event = ModeEvent {
            tick: 5,
            timestamp_ns: 1,
            from_mode: 1,
            to_mode: 2,
            fault_code: 0,
            position_counts: 0,
            setpoint_counts: 0,
            last_command_id: 0,
            schema_version: 0,
            kind: 0,
            detail: 0,
        };
        let value = event_json(&event);
        let schema = event_schema();
        let keys: Vec<&String> = value.as_object().unwrap().keys().collect();
        let listed: Vec<&String> = schema["properties"].as_object().unwrap().keys().collect();
        assert_eq!(keys, listed);
        let names = schema["properties"]["to"]["enum"]
            .as_array()
            .unwrap()
            .clone();
        for code in 0..3 {
            let name = Mode::from_code(code).map(Mode::name).unwrap();
            assert!(names.contains(&json!(name)), "{name}");
        }
    }

    #[test]
    fn events_read_back_from_their_json_are_the_same() {
        let event = ModeEvent {
            tick: 77,
            timestamp_ns: 123_456_789,
            from_mode: Mode::Enabled.code(),
            to_mode: Mode::Fault.code(),
            fault_code: FaultCode::EncoderStalled.code(),
            position_counts: -40,
            setpoint_counts: 1000,
            last_command_id: 9,
            schema_version: crate::SCHEMA_VERSION,
            kind: crate::events::HOMING_FAILED,
            detail: 2,
        };
        let back = event_from_json(&event_json(&event)).unwrap();
        assert_eq!(back, event);
        assert_eq!(back.describe(), event.describe());
        assert_eq!(event_from_json(&json!({"tick": 1})), None);
    }
}
