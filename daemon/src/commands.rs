//! Validation of command requests, off the loop: a request either becomes a
//! [`LoopCommand`] or is refused with a reason the client prints in words.

use usm_control::motion::MotionLimits;
use usm_shm_schema::position::Position;
use usm_shm_schema::{
    CommandKind, CommandReply, CommandRequest, Mode, PositionError, PositionUnit, RejectReason,
};

use crate::loop_body::LoopCommand;
use crate::motion_config::{MotionConfig, MoveRules};
use crate::supervisor::SupervisorConfig;

mod home;
mod track;

pub use home::{AxisView, HomingRules};

/// Why a request was refused: a reason code, or the soft limit it crosses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refusal {
    Reason(RejectReason),
    OutsideLimits {
        limit_counts: i64,
    },
    /// A rate above the `[motion]` limit (counts per second, squared, cubed).
    AboveLimit {
        reason: RejectReason,
        limit: f64,
    },
}

impl Refusal {
    pub fn reply(self) -> CommandReply {
        match self {
            Refusal::Reason(reason) => CommandReply::rejected(reason),
            Refusal::OutsideLimits { limit_counts } => CommandReply::outside_limits(limit_counts),
            Refusal::AboveLimit { reason, limit } => CommandReply::above_limit(reason, limit),
        }
    }
}

impl From<RejectReason> for Refusal {
    fn from(reason: RejectReason) -> Refusal {
        Refusal::Reason(reason)
    }
}

/// What a request is checked against besides its own fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandRules {
    pub counts_per_rev: u32,
    pub min_position_counts: i64,
    pub max_position_counts: i64,
    pub moves: MoveRules,
    pub homing: HomingRules,
}

impl CommandRules {
    pub fn new(
        counts_per_rev: u32,
        supervisor: &SupervisorConfig,
        motion: &MotionConfig,
    ) -> CommandRules {
        CommandRules {
            counts_per_rev,
            min_position_counts: supervisor.min_position_counts,
            max_position_counts: supervisor.max_position_counts,
            moves: motion.rules(counts_per_rev),
            homing: HomingRules::default(),
        }
    }

    /// With `[homing]` as given.
    pub fn with_homing(self, homing: HomingRules) -> CommandRules {
        CommandRules { homing, ..self }
    }

    /// The soft limits applied to a target, as the loop applies them to
    /// every setpoint it takes (`LoopBody::apply`).
    pub fn limit_counts(&self, counts: i64) -> i64 {
        // max/min rather than clamp: never a panic, whatever the limits.
        counts
            .max(self.min_position_counts)
            .min(self.max_position_counts)
    }

    /// Checks one request against the schema, the units, the soft limits
    /// and the loop's mode. `setpoint_counts` is the target the loop will
    /// hold once it has applied what it was handed (what a relative move
    /// adds to); `id` is what the loop will report once it has applied the
    /// command.
    pub fn validate(
        &self,
        request: &CommandRequest,
        mode: Mode,
        setpoint_counts: i64,
        id: u64,
    ) -> Result<LoopCommand, Refusal> {
        self.validate_on(request, mode, setpoint_counts, &AxisView::default(), id)
    }

    /// [`validate`](Self::validate), on an axis whose referencing is `axis`.
    pub fn validate_on(
        &self,
        request: &CommandRequest,
        mode: Mode,
        setpoint_counts: i64,
        axis: &AxisView,
        id: u64,
    ) -> Result<LoopCommand, Refusal> {
        if request.schema_version != usm_shm_schema::SCHEMA_VERSION {
            return Err(RejectReason::SchemaMismatch.into());
        }
        let kind = CommandKind::from_code(request.kind).ok_or(RejectReason::UnknownCommand)?;
        // A disabled or faulted axis is refused for that first, in its words.
        if mode == Mode::Enabled {
            self.check_referencing(kind, request, axis)?;
        }
        match kind {
            CommandKind::Home => self.home(request, mode, id),
            CommandKind::Enable => match mode {
                Mode::Fault => Err(RejectReason::InFault.into()),
                _ => Ok(LoopCommand::Enable { id }),
            },
            CommandKind::Disable => Ok(LoopCommand::Disable { id }),
            CommandKind::Snapshot => Ok(LoopCommand::Snapshot { id }),
            CommandKind::Reset => match mode {
                Mode::Fault => Ok(LoopCommand::Reset { id }),
                _ => Err(RejectReason::NoFault.into()),
            },
            CommandKind::Track => {
                self.closed_loop(mode)?;
                self.track(request, setpoint_counts, id)
            }
            CommandKind::TrackStream => {
                self.closed_loop(mode)?;
                self.track_stream(request, id)
            }
            CommandKind::Stop => {
                self.closed_loop(mode)?;
                Ok(LoopCommand::Stop {
                    id,
                    limits: self.move_limits(request)?,
                })
            }
            CommandKind::SetpointAbsolute
            | CommandKind::SetpointRelative
            | CommandKind::MoveAbsolute
            | CommandKind::MoveRelative => {
                let unit =
                    PositionUnit::from_code(request.unit).ok_or(RejectReason::UnknownUnit)?;
                let counts = position_counts(
                    &Position {
                        value: request.value,
                        unit,
                    },
                    self.counts_per_rev,
                )?;
                self.closed_loop(mode)?;
                let absolute = matches!(
                    kind,
                    CommandKind::SetpointAbsolute | CommandKind::MoveAbsolute
                );
                let target = if absolute {
                    counts
                } else {
                    setpoint_counts.saturating_add(counts)
                };
                if target < self.min_position_counts {
                    return Err(Refusal::OutsideLimits {
                        limit_counts: self.min_position_counts,
                    });
                }
                if target > self.max_position_counts {
                    return Err(Refusal::OutsideLimits {
                        limit_counts: self.max_position_counts,
                    });
                }
                self.check_away_from_limit(target, axis)?;
                Ok(match kind {
                    CommandKind::MoveAbsolute | CommandKind::MoveRelative => LoopCommand::Move {
                        id,
                        target_counts: target,
                        limits: self.move_limits(request)?,
                    },
                    _ if absolute => LoopCommand::SetpointAbsolute { id, counts },
                    _ => LoopCommand::SetpointRelative {
                        id,
                        delta_counts: counts,
                    },
                })
            }
        }
    }

    /// Moves, waves and stops need the drive in closed loop.
    fn closed_loop(&self, mode: Mode) -> Result<(), Refusal> {
        match mode {
            Mode::Enabled => Ok(()),
            Mode::Disabled => Err(RejectReason::DriveDisabled.into()),
            Mode::Fault => Err(RejectReason::InFault.into()),
        }
    }

    /// A move's limits: each rate the request gives (0: the `[motion]`
    /// default), in counts, positive, finite and at most the maximum. A
    /// jerk given makes the move an S-curve whatever the default shape.
    fn move_limits(&self, request: &CommandRequest) -> Result<MotionLimits, Refusal> {
        let rules = &self.moves;
        let rate = |value, unit, max, above| self.rate_counts(value, unit, max, above);
        let velocity = rate(
            request.velocity,
            request.velocity_unit,
            rules.velocity_max_counts_per_s,
            RejectReason::VelocityAboveLimit,
        )?;
        let acceleration = rate(
            request.acceleration,
            request.acceleration_unit,
            rules.acceleration_max_counts_per_s2,
            RejectReason::AccelerationAboveLimit,
        )?;
        let jerk = rate(
            request.jerk,
            request.jerk_unit,
            rules.jerk_max_counts_per_s3,
            RejectReason::JerkAboveLimit,
        )?;
        Ok(MotionLimits {
            velocity_counts_per_s: velocity.unwrap_or(rules.default.velocity_counts_per_s),
            acceleration_counts_per_s2: acceleration
                .unwrap_or(rules.default.acceleration_counts_per_s2),
            jerk_counts_per_s3: jerk.or(rules.default.jerk_counts_per_s3),
        })
    }

    /// A rate a request gives, in counts (None: 0, the default is meant),
    /// positive, finite and at most `max`.
    fn rate_counts(
        &self,
        value: f64,
        unit: u32,
        max: f64,
        above: RejectReason,
    ) -> Result<Option<f64>, Refusal> {
        if value == 0.0 {
            return Ok(None);
        }
        let unit = PositionUnit::from_code(unit).ok_or(RejectReason::UnknownUnit)?;
        let counts = value * unit.counts_per_unit(self.counts_per_rev);
        if !(counts.is_finite() && counts > 0.0) {
            return Err(RejectReason::BadRate.into());
        }
        at_most(counts, max, above).map(Some)
    }
}

/// `counts`, or the refusal naming `max` when it is above it.
fn at_most(counts: f64, max: f64, above: RejectReason) -> Result<f64, Refusal> {
    if counts > max * (1.0 + 1e-12) {
        return Err(Refusal::AboveLimit {
            reason: above,
            limit: max,
        });
    }
    Ok(counts)
}

/// A position in whole counts, or the reason it is refused.
fn position_counts(position: &Position, counts_per_rev: u32) -> Result<i64, RejectReason> {
    position
        .to_counts(counts_per_rev)
        .map_err(|error| match error {
            PositionError::NotFinite(_) => RejectReason::NotFinite,
            PositionError::NotWholeCounts(_) => RejectReason::NotWholeCounts,
            _ => RejectReason::OutOfRange,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rules with default limits, a loop whose setpoint is 0.
    fn validate(
        request: &CommandRequest,
        mode: Mode,
        counts_per_rev: u32,
        id: u64,
    ) -> Result<LoopCommand, RejectReason> {
        let rules = CommandRules::new(
            counts_per_rev,
            &SupervisorConfig::default(),
            &MotionConfig::default(),
        );
        rules
            .validate(request, mode, 0, id)
            .map_err(|refusal| match refusal {
                Refusal::Reason(reason) => reason,
                Refusal::OutsideLimits { .. } => RejectReason::OutsideLimits,
                Refusal::AboveLimit { reason, .. } => reason,
            })
    }

    fn profiled(velocity: f64, acceleration: f64, jerk: f64) -> CommandRequest {
        CommandRequest {
            velocity,
            acceleration,
            jerk,
            velocity_unit: PositionUnit::Degrees.code(),
            acceleration_unit: PositionUnit::Degrees.code(),
            jerk_unit: PositionUnit::Degrees.code(),
            ..CommandRequest::new(CommandKind::MoveAbsolute, 36.0, PositionUnit::Degrees)
        }
    }

    #[test]
    fn moves_take_their_rates_or_the_defaults_within_the_limits() {
        let counts_per_deg = 10_000.0 / 360.0;
        let Ok(LoopCommand::Move {
            target_counts,
            limits,
            ..
        }) = validate(&profiled(0.0, 0.0, 0.0), Mode::Enabled, 10_000, 1)
        else {
            panic!("a move with the defaults is accepted");
        };
        assert_eq!(target_counts, 1000);
        assert_eq!(
            limits,
            MotionConfig::default().rules(10_000).default,
            "no rate given: the [motion] defaults"
        );
        let Ok(LoopCommand::Move { limits, .. }) =
            validate(&profiled(80.0, 0.0, 0.0), Mode::Enabled, 10_000, 1)
        else {
            panic!("80°/s is within the limit");
        };
        assert!((limits.velocity_counts_per_s - 80.0 * counts_per_deg).abs() < 1e-9);
        for (request, reason) in [
            (profiled(-5.0, 0.0, 0.0), RejectReason::BadRate),
            (profiled(f64::NAN, 0.0, 0.0), RejectReason::BadRate),
            (profiled(200.0, 0.0, 0.0), RejectReason::VelocityAboveLimit),
            (
                profiled(0.0, 1e6, 0.0),
                RejectReason::AccelerationAboveLimit,
            ),
            (profiled(0.0, 0.0, 1e9), RejectReason::JerkAboveLimit),
            (
                CommandRequest {
                    velocity_unit: 99,
                    ..profiled(50.0, 0.0, 0.0)
                },
                RejectReason::UnknownUnit,
            ),
        ] {
            assert_eq!(validate(&request, Mode::Enabled, 10_000, 1), Err(reason));
        }
        assert_eq!(
            validate(&profiled(0.0, 0.0, 0.0), Mode::Disabled, 10_000, 1),
            Err(RejectReason::DriveDisabled)
        );
        let above = Refusal::AboveLimit {
            reason: RejectReason::VelocityAboveLimit,
            limit: 150.0 * counts_per_deg,
        }
        .reply();
        assert!(
            above.reason_words().contains("at most 4166 counts/s"),
            "{}",
            above.reason_words()
        );
    }

    #[test]
    fn soft_limits_refuse_targets_and_name_the_limit() {
        let rules = CommandRules::new(
            10_000,
            &SupervisorConfig {
                min_position_counts: -1000,
                max_position_counts: 1000,
                ..SupervisorConfig::default()
            },
            &MotionConfig::default(),
        );
        let at = |value: f64| {
            CommandRequest::new(CommandKind::SetpointAbsolute, value, PositionUnit::Counts)
        };
        assert!(rules.validate(&at(1000.0), Mode::Enabled, 0, 1).is_ok());
        assert_eq!(
            rules.validate(&at(1001.0), Mode::Enabled, 0, 1),
            Err(Refusal::OutsideLimits { limit_counts: 1000 })
        );
        assert_eq!(
            rules.validate(&at(-2000.0), Mode::Enabled, 0, 1),
            Err(Refusal::OutsideLimits {
                limit_counts: -1000
            })
        );
        // A relative move counts from the loop's present setpoint.
        let by = CommandRequest::new(CommandKind::SetpointRelative, 300.0, PositionUnit::Counts);
        assert!(rules.validate(&by, Mode::Enabled, 700, 1).is_ok());
        assert_eq!(
            rules.validate(&by, Mode::Enabled, 701, 1),
            Err(Refusal::OutsideLimits { limit_counts: 1000 })
        );
        let reply = Refusal::OutsideLimits { limit_counts: 1000 }.reply();
        assert!(reply.reason_words().contains("1000 counts"));
    }

    #[test]
    fn reset_only_leaves_a_fault() {
        assert_eq!(
            validate(&CommandRequest::reset(), Mode::Fault, 10_000, 3),
            Ok(LoopCommand::Reset { id: 3 })
        );
        for mode in [Mode::Enabled, Mode::Disabled] {
            assert_eq!(
                validate(&CommandRequest::reset(), mode, 10_000, 3),
                Err(RejectReason::NoFault)
            );
        }
    }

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
