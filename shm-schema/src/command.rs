//! Command requests a client sends to `usmd`, and the daemon's replies.
//!
//! Requests are validated by the daemon off the control loop; every reply is
//! either "accepted" (with the id the loop will report once it applies the
//! command) or "rejected" with a [`RejectReason`] a person can read.

use crate::wire::wire_enum;
use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::position::{Position, PositionUnit};
use crate::rate::Rate;

wire_enum! {
    /// What a [`CommandRequest`] asks for.
    pub enum CommandKind {
        /// Move to `value` `unit`.
        SetpointAbsolute = 1,
        /// Move by `value` `unit` from the current setpoint.
        SetpointRelative = 2,
        /// Drive on, closed-loop control holding the present position.
        Enable = 3,
        /// Drive off, phase 0.
        Disable = 4,
        /// Publish a controller snapshot after the next tick (a recorder asks,
        /// so its recording can be re-executed from its first second).
        Snapshot = 5,
        /// Leave a latched fault for Disabled (the drive stays off).
        Reset = 6,
        /// A profiled move to `value` `unit`, within the request's rates.
        MoveAbsolute = 7,
        /// A profiled move by `value` `unit` from the present target.
        MoveRelative = 8,
        /// Slow to rest within the profile's limits, then hold.
        Stop = 9,
        /// Follow the loop's wave generator: amplitude `value` `unit`, the
        /// request's `waveform`, frequency, offset and duration.
        Track = 10,
        /// Follow the streamed trajectory `stream_id`, whose first point
        /// is at `value` counts; its points come on `…/trajectory`.
        TrackStream = 11,
        /// Find the reference mark by the request's `method`, searching at
        /// `velocity` (0: `[homing] search_velocity_deg_per_s`).
        Home = 12,
    }
}

wire_enum! {
    /// The wave of a [`CommandKind::Track`].
    pub enum WaveformCode {
        Sine = 1,
        Triangle = 2,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
#[type_name("usm.v6.CommandRequest")]
pub struct CommandRequest {
    pub value: f64,
    /// Limits of a profiled move, per second (squared, cubed) in their
    /// units; 0 takes the `[motion]` default.
    pub velocity: f64,
    pub acceleration: f64,
    pub jerk: f64,
    /// A wave's frequency, Hz.
    pub frequency_hz: f64,
    /// A wave's centre, in `offset_unit`, when `offset_given` is 1; else
    /// the present target.
    pub offset: f64,
    /// How long a wave runs, seconds; 0 until stopped.
    pub duration_s: f64,
    /// The stream a [`CommandKind::TrackStream`] follows.
    pub stream_id: u64,
    pub schema_version: u32,
    /// [`CommandKind`] code.
    pub kind: u32,
    /// [`PositionUnit`] code; ignored by commands that carry no position.
    pub unit: u32,
    /// [`PositionUnit`] codes of the rates' numerators.
    pub velocity_unit: u32,
    pub acceleration_unit: u32,
    pub jerk_unit: u32,
    /// [`WaveformCode`] of a wave.
    pub waveform: u32,
    pub offset_unit: u32,
    pub offset_given: u32,
    /// [`crate::HomingMethod`] code of a [`CommandKind::Home`] (0: `[homing] method`).
    pub method: u32,
}

impl CommandRequest {
    pub fn new(kind: CommandKind, value: f64, unit: PositionUnit) -> CommandRequest {
        CommandRequest {
            value,
            velocity: 0.0,
            acceleration: 0.0,
            jerk: 0.0,
            frequency_hz: 0.0,
            offset: 0.0,
            duration_s: 0.0,
            stream_id: 0,
            schema_version: crate::SCHEMA_VERSION,
            kind: kind.code(),
            unit: unit.code(),
            velocity_unit: 0,
            acceleration_unit: 0,
            jerk_unit: 0,
            waveform: 0,
            offset_unit: 0,
            offset_given: 0,
            method: 0,
        }
    }

    /// A profiled move; a rate left out takes the `[motion]` default.
    pub fn profiled_move(
        kind: CommandKind,
        position: Position,
        velocity: Option<Rate>,
        acceleration: Option<Rate>,
        jerk: Option<Rate>,
    ) -> CommandRequest {
        let code = |rate: Option<Rate>| rate.map_or((0.0, 0), |r| (r.value, r.unit.code()));
        let (velocity, velocity_unit) = code(velocity);
        let (acceleration, acceleration_unit) = code(acceleration);
        let (jerk, jerk_unit) = code(jerk);
        CommandRequest {
            velocity,
            acceleration,
            jerk,
            velocity_unit,
            acceleration_unit,
            jerk_unit,
            ..CommandRequest::new(kind, position.value, position.unit)
        }
    }

    /// A wave of `amplitude` at `frequency_hz` about `offset` (None: the
    /// present target) for `duration_s` seconds (0: until stopped).
    pub fn track(
        waveform: WaveformCode,
        amplitude: Position,
        frequency_hz: f64,
        offset: Option<Position>,
        duration_s: f64,
    ) -> CommandRequest {
        CommandRequest {
            frequency_hz,
            duration_s,
            waveform: waveform.code(),
            offset: offset.map_or(0.0, |o| o.value),
            offset_unit: offset.map_or(0, |o| o.unit.code()),
            offset_given: u32::from(offset.is_some()),
            ..CommandRequest::new(CommandKind::Track, amplitude.value, amplitude.unit)
        }
    }

    /// Follow stream `stream_id`, whose first point is at `first_counts`.
    pub fn track_stream(stream_id: u64, first_counts: f64) -> CommandRequest {
        CommandRequest {
            stream_id,
            ..CommandRequest::new(CommandKind::TrackStream, first_counts, PositionUnit::Counts)
        }
    }

    /// Homing by `method` (None: `[homing] method`) at `velocity` (None:
    /// `[homing] search_velocity_deg_per_s`).
    pub fn home(method: Option<crate::HomingMethod>, velocity: Option<Rate>) -> CommandRequest {
        CommandRequest {
            velocity: velocity.map_or(0.0, |r| r.value),
            velocity_unit: velocity.map_or(0, |r| r.unit.code()),
            method: method.map_or(0, |m| m.code()),
            ..CommandRequest::new(CommandKind::Home, 0.0, PositionUnit::Counts)
        }
    }

    pub fn stop() -> CommandRequest {
        CommandRequest::new(CommandKind::Stop, 0.0, PositionUnit::Counts)
    }

    pub fn enable() -> CommandRequest {
        CommandRequest::new(CommandKind::Enable, 0.0, PositionUnit::Counts)
    }

    pub fn disable() -> CommandRequest {
        CommandRequest::new(CommandKind::Disable, 0.0, PositionUnit::Counts)
    }

    pub fn snapshot() -> CommandRequest {
        CommandRequest::new(CommandKind::Snapshot, 0.0, PositionUnit::Counts)
    }

    pub fn reset() -> CommandRequest {
        CommandRequest::new(CommandKind::Reset, 0.0, PositionUnit::Counts)
    }
}

wire_enum! {
    pub enum ReplyStatus {
        Accepted = 0,
        Rejected = 1,
    }
}

wire_enum! {
    /// Why the daemon refused a request.
    pub enum RejectReason {
        None = 0,
        SchemaMismatch = 1,
        UnknownCommand = 2,
        UnknownUnit = 3,
        NotFinite = 4,
        OutOfRange = 5,
        NotWholeCounts = 6,
        DriveDisabled = 7,
        InFault = 8,
        /// The loop has not taken the previous commands yet.
        Busy = 9,
        /// The target lies outside the soft limits; the reply's
        /// `target_counts` is the limit it crosses.
        OutsideLimits = 10,
        /// A reset while no fault is latched.
        NoFault = 11,
        /// A move's rate is not a positive, finite number in a known unit.
        BadRate = 12,
        /// A move's rate is above what `[motion]` allows; the reply's
        /// `target_counts` is that limit, counts per second (squared, cubed).
        VelocityAboveLimit = 13,
        AccelerationAboveLimit = 14,
        JerkAboveLimit = 15,
        /// A wave's shape, amplitude, frequency or duration is not accepted.
        BadWave = 16,
        /// A wave's peak speed or acceleration is above what `[motion]`
        /// allows; `target_counts` is that limit.
        WaveVelocityAboveLimit = 17,
        WaveAccelerationAboveLimit = 18,
        /// A streamed trajectory without a stream id.
        BadStream = 19,
        /// An absolute target while `[homing] required` and the axis is not referenced.
        NotReferenced = 20,
        /// Homing is under way: only `stop` and `disable` are taken.
        Homing = 21,
        /// The target lies towards a limit switch the axis is on or escaping from.
        IntoLimitSwitch = 22,
        /// The backend has no index or switch inputs (a register block 1.0).
        HomingUnavailable = 23,
        /// A `home` method code this build does not know.
        UnknownHomingMethod = 24,
    }
}

impl RejectReason {
    /// The words an operator sees.
    pub fn describe(self) -> &'static str {
        use RejectReason::*;
        match self {
            None => "no reason given",
            SchemaMismatch => "the request was built for another usm schema version",
            UnknownCommand => "the daemon does not know this command",
            UnknownUnit => "the position unit is not one of counts, deg, rad, rev",
            NotFinite => "the position is not a finite number",
            OutOfRange => "the position is outside ±1e9 counts",
            NotWholeCounts => "a position in counts must be a whole number",
            DriveDisabled => "the drive is disabled; run `usmctl enable` first",
            InFault => "the axis is in fault; reset it first",
            Busy => "the control loop has not taken the previous commands yet; try again",
            OutsideLimits => "the target is outside the soft position limits",
            NoFault => "there is no fault to reset",
            BadRate => {
                "a velocity, acceleration or jerk is not a positive, finite number with a unit"
            }
            VelocityAboveLimit => "the velocity is above [motion] max_velocity_deg_per_s",
            AccelerationAboveLimit => {
                "the acceleration is above [motion] max_acceleration_deg_per_s2"
            }
            JerkAboveLimit => "the jerk is above [motion] max_jerk_deg_per_s3",
            BadWave => {
                "a wave needs the shape sine or triangle, an amplitude above 0, a frequency \
                 from 0.01 to 50 Hz and a duration of 0 (until stopped) or more seconds"
            }
            WaveVelocityAboveLimit => {
                "the wave's peak speed is above [motion] max_velocity_deg_per_s"
            }
            WaveAccelerationAboveLimit => {
                "the wave's peak acceleration is above [motion] max_acceleration_deg_per_s2"
            }
            BadStream => "a streamed trajectory needs a stream id other than 0",
            NotReferenced => {
                "the axis is not referenced, so an absolute position means nothing yet: run `usmctl home` first (relative moves and stop are taken)"
            }
            Homing => "homing is under way: wait for it, or `usmctl stop` it",
            IntoLimitSwitch => {
                "the target lies towards the limit switch the axis is on: only moves away from it are taken"
            }
            HomingUnavailable => {
                "this backend has no index or switch inputs (register block 1.0): only `usmctl home --method here` works"
            }
            UnknownHomingMethod => {
                "the homing method is not one of index, home-switch, limit-negative, limit-positive, here"
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[repr(C)]
#[type_name("usm.v6.CommandReply")]
pub struct CommandReply {
    /// Id the loop reports in `StateSample::last_command_id` once applied; 0 if rejected.
    pub command_id: u64,
    /// Setpoint the command leads to, counts (absolute and relative moves).
    pub target_counts: i64,
    pub schema_version: u32,
    /// [`ReplyStatus`] code.
    pub status: u32,
    /// [`RejectReason`] code; `None` when accepted.
    pub reason: u32,
    pub reserved: u32,
}

impl CommandReply {
    pub fn accepted(command_id: u64, target_counts: i64) -> CommandReply {
        CommandReply {
            command_id,
            target_counts,
            schema_version: crate::SCHEMA_VERSION,
            status: ReplyStatus::Accepted as u32,
            reason: RejectReason::None.code(),
            reserved: 0,
        }
    }

    /// Refused for crossing the soft limit `limit_counts`.
    pub fn outside_limits(limit_counts: i64) -> CommandReply {
        CommandReply {
            target_counts: limit_counts,
            ..CommandReply::rejected(RejectReason::OutsideLimits)
        }
    }

    /// Refused for a rate above `limit` (counts per second, squared, cubed).
    pub fn above_limit(reason: RejectReason, limit: f64) -> CommandReply {
        CommandReply {
            target_counts: limit.floor() as i64,
            ..CommandReply::rejected(reason)
        }
    }

    pub fn rejected(reason: RejectReason) -> CommandReply {
        CommandReply {
            command_id: 0,
            target_counts: 0,
            schema_version: crate::SCHEMA_VERSION,
            status: ReplyStatus::Rejected as u32,
            reason: reason.code(),
            reserved: 0,
        }
    }

    pub fn is_accepted(&self) -> bool {
        self.status == ReplyStatus::Accepted as u32
    }

    /// The reason in words, also for codes this build does not know.
    pub fn reason_words(&self) -> String {
        match RejectReason::from_code(self.reason) {
            Some(RejectReason::OutsideLimits) => format!(
                "the target is outside the soft position limits: it crosses the limit at {} counts",
                self.target_counts
            ),
            Some(
                reason @ (RejectReason::VelocityAboveLimit | RejectReason::WaveVelocityAboveLimit),
            ) => {
                format!(
                    "{}: at most {} counts/s here",
                    reason.describe(),
                    self.target_counts
                )
            }
            Some(
                reason @ (RejectReason::AccelerationAboveLimit
                | RejectReason::WaveAccelerationAboveLimit),
            ) => {
                format!(
                    "{}: at most {} counts/s² here",
                    reason.describe(),
                    self.target_counts
                )
            }
            Some(reason @ RejectReason::JerkAboveLimit) => {
                format!(
                    "{}: at most {} counts/s³ here",
                    reason.describe(),
                    self.target_counts
                )
            }
            Some(reason) => reason.describe().to_string(),
            None => format!("rejected with unknown reason code {}", self.reason),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reason_codes_round_trip_and_have_words() {
        for code in 0..25 {
            let reason = RejectReason::from_code(code).expect("codes 0..25 are defined");
            assert_eq!(reason.code(), code);
            assert!(!reason.describe().is_empty());
        }
        assert_eq!(RejectReason::from_code(25), None);
        let limited = CommandReply::outside_limits(-500);
        assert!(limited.reason_words().contains("-500 counts"));
        let reply = CommandReply {
            reason: 4242,
            ..CommandReply::rejected(RejectReason::Busy)
        };
        assert!(reply.reason_words().contains("4242"));
    }

    #[test]
    fn kind_codes_round_trip() {
        for &kind in CommandKind::ALL {
            assert_eq!(CommandKind::from_code(kind.code()), Some(kind));
        }
        assert_eq!(CommandKind::from_code(0), None);
    }
}
