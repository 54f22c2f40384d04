//! Commands as JSON objects, for clients that are not a command line (the
//! Foxglove bridge, a network gateway): one parser and one executor, so
//! every way in validates with usmctl's parsers and words refusals as it does.

use serde::Deserialize;
use serde_json::{Value, json};
use thiserror::Error;
use usm_shm_schema::cli::{parse_acceleration, parse_jerk, parse_position, parse_velocity};
use usm_shm_schema::{CommandReply, Position, Rate, RejectReason};

use crate::axis::{Axis, CommandError, MoveError, MoveProfile};

/// The commands a JSON client may send, as the wire carries them: positions
/// and rates are text with a unit, exactly as usmctl takes them.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "command", rename_all = "lowercase", deny_unknown_fields)]
pub enum JsonCommand {
    /// An unprofiled step: `{"command":"setpoint","position":"36deg"}`.
    Setpoint {
        /// With a unit: 36deg, 0.1rev, 1000counts, 0.6rad.
        position: String,
        /// By `position` from the present setpoint instead of to it.
        #[serde(default)]
        relative: bool,
    },
    /// A profiled move; a limit left out takes the daemon's `[motion]` default.
    Move {
        position: String,
        #[serde(default)]
        relative: bool,
        /// e.g. 80deg/s.
        velocity: Option<String>,
        /// e.g. 500deg/s2.
        acceleration: Option<String>,
        /// e.g. 20000deg/s3.
        jerk: Option<String>,
    },
    // The rest are struct variants so that deny_unknown_fields refuses
    // extra fields (a unit variant of a tagged enum ignores them).
    /// Slow to rest within the `[motion]` limits, then hold.
    Stop {},
    /// Drive on, holding the present position.
    Enable {},
    /// Drive off.
    Disable {},
    /// Leave a latched fault.
    Reset {},
    /// Publish a controller snapshot after the next tick.
    Snapshot {},
}

/// A command whose values are checked and typed, ready to send.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    Setpoint {
        position: Position,
        relative: bool,
    },
    Move {
        position: Position,
        relative: bool,
        profile: MoveProfile,
    },
    Stop,
    Enable,
    Disable,
    Reset,
    /// A controller snapshot after the next tick (what a recorder asks for
    /// at its start, so that the file re-executes from its first ticks).
    Snapshot,
}

/// The command names, as the `command` field and a service name take them.
pub const COMMAND_NAMES: [&str; 7] = [
    "setpoint", "move", "stop", "enable", "disable", "reset", "snapshot",
];

fn accepted() -> String {
    format!(
        r#"a JSON object such as {{"command":"setpoint","position":"36deg"}}, with command one of {}"#,
        COMMAND_NAMES.join(", ")
    )
}

/// A JSON command could not be read.
#[derive(Debug, Error)]
pub enum ParseCommandError {
    #[error("not a command ({json}); send {}", accepted())]
    Json { json: String },
    #[error(
        "not the arguments of {name} ({json}); send a JSON object of them without a command field, such as {example}"
    )]
    Arguments {
        name: String,
        json: String,
        example: &'static str,
    },
    #[error("bad {field}: {words}")]
    Value { field: &'static str, words: String },
}

/// A command was read but not carried out: the daemon refused it or could
/// not be reached.
#[derive(Debug, Error)]
pub enum ExecuteError {
    #[error(transparent)]
    Move(#[from] MoveError),
    #[error(transparent)]
    Command(#[from] CommandError),
}

impl ExecuteError {
    /// The daemon's reason code, when the daemon (or, remotely, the daemon
    /// behind a gateway) refused it.
    pub fn reason(&self) -> Option<RejectReason> {
        match self {
            ExecuteError::Move(
                MoveError::Rejected { reason, .. } | MoveError::Refused { reason, .. },
            )
            | ExecuteError::Command(
                CommandError::Rejected { reason, .. } | CommandError::Refused { reason, .. },
            ) => *reason,
            _ => None,
        }
    }
}

/// serde's words without " at line 1 column 17": a command is one line.
fn json_words(error: &serde_json::Error) -> String {
    let words = error.to_string();
    match words.rfind(" at line ") {
        Some(at) if error.line() > 0 => words[..at].to_string(),
        _ => words,
    }
}

/// Reads a command from a JSON object with a `command` field.
pub fn parse_command(payload: &[u8]) -> Result<Command, ParseCommandError> {
    let json = serde_json::from_slice::<JsonCommand>(payload).map_err(|error| {
        ParseCommandError::Json {
            json: json_words(&error),
        }
    })?;
    checked(json)
}

/// Reads command `name` (a service's name) from its arguments, a JSON
/// object without the `command` field; empty for the commands without any.
pub fn parse_named_command(name: &str, payload: &[u8]) -> Result<Command, ParseCommandError> {
    let arguments_error = |json: String| ParseCommandError::Arguments {
        name: name.to_string(),
        json,
        example: match name {
            "setpoint" => r#"{"position":"36deg"}"#,
            "move" => r#"{"position":"90deg","velocity":"80deg/s"}"#,
            _ => "{} or nothing",
        },
    };
    let text = std::str::from_utf8(payload)
        .map_err(|_| arguments_error("the request is not UTF-8 text".to_string()))?;
    let mut arguments = if text.trim().is_empty() {
        serde_json::Map::new()
    } else {
        match serde_json::from_str::<Value>(text) {
            Ok(Value::Object(object)) => object,
            Ok(_) => {
                return Err(arguments_error(
                    "the request is not a JSON object".to_string(),
                ));
            }
            Err(error) => return Err(arguments_error(json_words(&error))),
        }
    };
    if arguments.contains_key("command") {
        return Err(ParseCommandError::Value {
            field: "command",
            words: format!("the service {name} names its command; leave the field out"),
        });
    }
    arguments.insert("command".to_string(), Value::String(name.to_string()));
    let json = serde_json::from_value::<JsonCommand>(Value::Object(arguments))
        .map_err(|error| arguments_error(json_words(&error)))?;
    checked(json)
}

fn value<T>(field: &'static str, result: Result<T, String>) -> Result<T, ParseCommandError> {
    result.map_err(|words| ParseCommandError::Value { field, words })
}

fn rate(
    field: &'static str,
    text: Option<String>,
    parse: fn(&str) -> Result<Rate, String>,
) -> Result<Option<Rate>, ParseCommandError> {
    text.map(|text| value(field, parse(&text))).transpose()
}

fn checked(json: JsonCommand) -> Result<Command, ParseCommandError> {
    Ok(match json {
        JsonCommand::Setpoint { position, relative } => Command::Setpoint {
            position: value("position", parse_position(&position))?,
            relative,
        },
        JsonCommand::Move {
            position,
            relative,
            velocity,
            acceleration,
            jerk,
        } => Command::Move {
            position: value("position", parse_position(&position))?,
            relative,
            profile: MoveProfile {
                velocity: rate("velocity", velocity, parse_velocity)?,
                acceleration: rate("acceleration", acceleration, parse_acceleration)?,
                jerk: rate("jerk", jerk, parse_jerk)?,
            },
        },
        JsonCommand::Stop {} => Command::Stop,
        JsonCommand::Enable {} => Command::Enable,
        JsonCommand::Disable {} => Command::Disable,
        JsonCommand::Reset {} => Command::Reset,
        JsonCommand::Snapshot {} => Command::Snapshot,
    })
}

impl Command {
    /// Its name, as `command` carries it.
    pub fn name(&self) -> &'static str {
        match self {
            Command::Setpoint { .. } => "setpoint",
            Command::Move { .. } => "move",
            Command::Stop => "stop",
            Command::Enable => "enable",
            Command::Disable => "disable",
            Command::Reset => "reset",
            Command::Snapshot => "snapshot",
        }
    }

    /// The JSON object [`parse_command`] reads back into it (what a remote
    /// client sends to a gateway).
    pub fn to_json(&self) -> Value {
        let mut object = json!({"command": self.name()});
        let (position, relative, profile) = match self {
            Command::Setpoint { position, relative } => (position, relative, None),
            Command::Move {
                position,
                relative,
                profile,
            } => (position, relative, Some(profile)),
            _ => return object,
        };
        object["position"] = json!(position.to_string());
        if *relative {
            object["relative"] = json!(true);
        }
        if let Some(profile) = profile {
            // A rate's text is its amount per unit; the field says per
            // which power of the second.
            for (field, rate, per) in [
                ("velocity", profile.velocity, "/s"),
                ("acceleration", profile.acceleration, "/s2"),
                ("jerk", profile.jerk, "/s3"),
            ] {
                if let Some(rate) = rate {
                    object[field] = json!(format!("{rate}{per}"));
                }
            }
        }
        object
    }

    /// Sends it and returns the daemon's acceptance:
    /// `{"command", "command_id", "target_counts"}` (no target for
    /// enable, disable, reset and snapshot).
    pub fn execute(&self, axis: &mut Axis) -> Result<Value, ExecuteError> {
        let reply =
            |reply: CommandReply| json!({"command": self.name(), "command_id": reply.command_id});
        let moved = |command_id: u64, target_counts: i64| json!({"command": self.name(), "command_id": command_id, "target_counts": target_counts});
        Ok(match *self {
            Command::Setpoint { position, relative } => {
                let ticket = if relative {
                    axis.move_by(position)?
                } else {
                    axis.move_to(position)?
                };
                moved(ticket.command_id, ticket.target_counts)
            }
            Command::Move {
                position,
                relative,
                profile,
            } => {
                let ticket = axis.profiled_move(position, relative, &profile)?;
                moved(ticket.command_id, ticket.target_counts)
            }
            Command::Stop => {
                let stopped = axis.stop()?;
                moved(stopped.command_id, stopped.target_counts)
            }
            Command::Enable => reply(axis.enable()?),
            Command::Disable => reply(axis.disable()?),
            Command::Reset => reply(axis.reset()?),
            Command::Snapshot => reply(axis.snapshot()?),
        })
    }
}

/// The JSON schema of command `name`'s arguments, as a service named for
/// it takes them (the fields of [`JsonCommand`] but `command`).
pub fn arguments_schema(name: &str) -> Vec<u8> {
    let text = |description: &str| json!({"type": "string", "description": description});
    let position = text("with a unit: 36deg, 0.1rev, 1000counts, 0.6rad");
    let relative = json!({"type": "boolean", "description": "by position, not to it"});
    let properties = match name {
        "setpoint" => json!({"position": position, "relative": relative}),
        "move" => json!({
            "position": position,
            "relative": relative,
            "velocity": text("e.g. 80deg/s; default [motion]"),
            "acceleration": text("e.g. 500deg/s2; default [motion]"),
            "jerk": text("e.g. 20000deg/s3; default [motion]"),
        }),
        _ => json!({}),
    };
    let required: &[&str] = if properties.get("position").is_some() {
        &["position"]
    } else {
        &[]
    };
    let schema = json!({
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    });
    serde_json::to_vec(&schema).unwrap_or_default()
}

/// The JSON schema of what [`Command::execute`] returns.
pub fn acceptance_schema() -> Vec<u8> {
    let schema = json!({
        "type": "object",
        "properties": {
            "command": {"type": "string", "enum": COMMAND_NAMES},
            "command_id": {"type": "integer", "description": "the loop shows it as last_command_id once applied"},
            "target_counts": {"type": "integer", "description": "where the axis goes (moves and stop)"},
        },
        "required": ["command", "command_id"],
    });
    serde_json::to_vec(&schema).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use usm_shm_schema::PositionUnit;

    #[test]
    fn a_setpoint_reads_with_its_unit() {
        let command = parse_command(br#"{"command":"setpoint","position":"36deg"}"#).unwrap();
        assert_eq!(
            command,
            Command::Setpoint {
                position: Position {
                    value: 36.0,
                    unit: PositionUnit::Degrees
                },
                relative: false
            }
        );
        assert_eq!(
            parse_named_command("setpoint", br#"{"position":"1000counts","relative":true}"#)
                .unwrap(),
            Command::Setpoint {
                position: Position {
                    value: 1000.0,
                    unit: PositionUnit::Counts
                },
                relative: true
            }
        );
    }

    #[test]
    fn a_move_reads_its_limits() {
        let Command::Move { profile, .. } = parse_named_command(
            "move",
            br#"{"position":"90deg","velocity":"80deg/s","jerk":"20000deg/s3"}"#,
        )
        .unwrap() else {
            panic!("not a move");
        };
        assert!(profile.velocity.is_some());
        assert!(profile.acceleration.is_none());
        assert!(profile.jerk.is_some());
    }

    #[test]
    fn a_command_reads_back_from_its_json() {
        let position = |text| parse_position(text).unwrap();
        for command in [
            Command::Setpoint {
                position: position("36deg"),
                relative: false,
            },
            Command::Setpoint {
                position: position("-0.125rev"),
                relative: true,
            },
            Command::Move {
                position: position("1000counts"),
                relative: false,
                profile: MoveProfile::default(),
            },
            Command::Move {
                position: position("0.3rad"),
                relative: true,
                profile: MoveProfile {
                    velocity: Some(parse_velocity("80.5deg/s").unwrap()),
                    acceleration: Some(parse_acceleration("500deg/s2").unwrap()),
                    jerk: Some(parse_jerk("20000deg/s3").unwrap()),
                },
            },
            Command::Stop,
            Command::Enable,
            Command::Disable,
            Command::Reset,
            Command::Snapshot,
        ] {
            let json = serde_json::to_vec(&command.to_json()).unwrap();
            assert_eq!(parse_command(&json).unwrap(), command);
        }
    }

    #[test]
    fn commands_without_arguments_take_an_empty_request() {
        for (name, command) in [
            ("stop", Command::Stop),
            ("enable", Command::Enable),
            ("disable", Command::Disable),
            ("reset", Command::Reset),
            ("snapshot", Command::Snapshot),
        ] {
            assert_eq!(parse_named_command(name, b"").unwrap(), command);
            assert_eq!(parse_named_command(name, b"{}").unwrap(), command);
            assert_eq!(command.name(), name);
            assert!(COMMAND_NAMES.contains(&name));
        }
    }

    #[test]
    fn bad_commands_say_what_is_accepted() {
        let words = |payload: &[u8]| parse_command(payload).unwrap_err().to_string();
        let bare_number = words(br#"{"command":"setpoint","position":"36"}"#);
        assert!(bare_number.starts_with("bad position:"), "{bare_number}");
        assert!(bare_number.contains("deg"), "{bare_number}");
        let unknown = words(br#"{"command":"fly"}"#);
        assert!(unknown.contains("setpoint, move, stop"), "{unknown}");
        assert!(!unknown.contains("column"), "{unknown}");
        let extra = words(br#"{"command":"stop","speed":3}"#);
        assert!(extra.contains("speed"), "{extra}");
        let rate = words(br#"{"command":"move","position":"1deg","velocity":"fast"}"#);
        assert!(rate.starts_with("bad velocity:"), "{rate}");
        assert!(words(b"[1,2]").starts_with("not a command"));
        assert!(words(b"\xff").starts_with("not a command"));
        let named = parse_named_command("stop", br#"{"command":"move"}"#)
            .unwrap_err()
            .to_string();
        assert!(named.contains("leave the field out"), "{named}");
        let not_object = parse_named_command("move", b"3").unwrap_err().to_string();
        assert!(not_object.contains("not a JSON object"), "{not_object}");
        assert!(
            not_object.contains("without a command field"),
            "{not_object}"
        );
        let wrong_type = parse_named_command("move", br#"{"position":5}"#)
            .unwrap_err()
            .to_string();
        assert!(
            wrong_type.contains(r#"{"position":"90deg""#),
            "{wrong_type}"
        );
    }
}
