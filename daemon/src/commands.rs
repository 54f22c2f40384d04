//! Validation of command requests, off the loop: a request either becomes a
//! [`LoopCommand`] or is refused with a reason the client prints in words.

use usm_shm_schema::position::Position;
use usm_shm_schema::{
    CommandKind, CommandRequest, Mode, PositionError, PositionUnit, RejectReason,
};

use crate::loop_body::LoopCommand;

/// Checks one request against the schema, the units and the loop's mode.
/// `id` is what the loop will report once it has applied the command.
pub fn validate(
    request: &CommandRequest,
    mode: Mode,
    counts_per_rev: u32,
    id: u64,
) -> Result<LoopCommand, RejectReason> {
    if request.schema_version != usm_shm_schema::SCHEMA_VERSION {
        return Err(RejectReason::SchemaMismatch);
    }
    let kind = CommandKind::from_code(request.kind).ok_or(RejectReason::UnknownCommand)?;
    match kind {
        CommandKind::Enable => match mode {
            Mode::Fault => Err(RejectReason::InFault),
            _ => Ok(LoopCommand::Enable { id }),
        },
        CommandKind::Disable => Ok(LoopCommand::Disable { id }),
        CommandKind::Snapshot => Ok(LoopCommand::Snapshot { id }),
        CommandKind::SetpointAbsolute | CommandKind::SetpointRelative => {
            let unit = PositionUnit::from_code(request.unit).ok_or(RejectReason::UnknownUnit)?;
            let counts = Position {
                value: request.value,
                unit,
            }
            .to_counts(counts_per_rev)
            .map_err(|error| match error {
                PositionError::NotFinite(_) => RejectReason::NotFinite,
                PositionError::NotWholeCounts(_) => RejectReason::NotWholeCounts,
                _ => RejectReason::OutOfRange,
            })?;
            match mode {
                Mode::Enabled => {}
                Mode::Disabled => return Err(RejectReason::DriveDisabled),
                Mode::Fault => return Err(RejectReason::InFault),
            }
            Ok(if kind == CommandKind::SetpointAbsolute {
                LoopCommand::SetpointAbsolute { id, counts }
            } else {
                LoopCommand::SetpointRelative {
                    id,
                    delta_counts: counts,
                }
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setpoint(value: f64, unit: PositionUnit) -> CommandRequest {
        CommandRequest::new(CommandKind::SetpointAbsolute, value, unit)
    }

    #[test]
    fn good_requests_become_loop_commands() {
        assert_eq!(
            validate(
                &setpoint(36.0, PositionUnit::Degrees),
                Mode::Enabled,
                10_000,
                7
            ),
            Ok(LoopCommand::SetpointAbsolute {
                id: 7,
                counts: 1000
            })
        );
        let relative = CommandRequest::new(
            CommandKind::SetpointRelative,
            -0.5,
            PositionUnit::Revolutions,
        );
        assert_eq!(
            validate(&relative, Mode::Enabled, 10_000, 8),
            Ok(LoopCommand::SetpointRelative {
                id: 8,
                delta_counts: -5000
            })
        );
        assert_eq!(
            validate(&CommandRequest::enable(), Mode::Disabled, 10_000, 9),
            Ok(LoopCommand::Enable { id: 9 })
        );
    }

    #[test]
    fn bad_requests_are_refused_with_their_reason() {
        let cases = [
            (
                setpoint(f64::NAN, PositionUnit::Degrees),
                Mode::Enabled,
                RejectReason::NotFinite,
            ),
            (
                setpoint(f64::INFINITY, PositionUnit::Counts),
                Mode::Enabled,
                RejectReason::NotFinite,
            ),
            (
                setpoint(1.5, PositionUnit::Counts),
                Mode::Enabled,
                RejectReason::NotWholeCounts,
            ),
            (
                setpoint(1e12, PositionUnit::Counts),
                Mode::Enabled,
                RejectReason::OutOfRange,
            ),
            (
                setpoint(36.0, PositionUnit::Degrees),
                Mode::Disabled,
                RejectReason::DriveDisabled,
            ),
            (
                setpoint(36.0, PositionUnit::Degrees),
                Mode::Fault,
                RejectReason::InFault,
            ),
            (CommandRequest::enable(), Mode::Fault, RejectReason::InFault),
            (
                CommandRequest {
                    unit: 99,
                    ..setpoint(1.0, PositionUnit::Degrees)
                },
                Mode::Enabled,
                RejectReason::UnknownUnit,
            ),
            (
                CommandRequest {
                    kind: 0,
                    ..setpoint(1.0, PositionUnit::Degrees)
                },
                Mode::Enabled,
                RejectReason::UnknownCommand,
            ),
            (
                CommandRequest {
                    schema_version: 999,
                    ..setpoint(1.0, PositionUnit::Degrees)
                },
                Mode::Enabled,
                RejectReason::SchemaMismatch,
            ),
        ];
        for (request, mode, reason) in cases {
            assert_eq!(
                validate(&request, mode, 10_000, 1),
                Err(reason),
                "{request:?} in {mode:?}"
            );
        }
    }
}
