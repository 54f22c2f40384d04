//! The contract between `usmd` and every process that talks to it: the
//! `#[repr(C)]` payloads that cross iceoryx2 shared memory, the per-instance
//! service names, and the position units an operator may type.
//!
//! Payloads hold plain fixed-size fields only (integers, floats, fixed
//! arrays) so that other languages' iceoryx2 bindings can read them; enums
//! travel as `u32` codes with `from_code` conversions here.

pub mod assign;
pub mod channel;
pub mod cli;
pub mod closed_pipe;
pub mod command;
pub mod doctor;
pub mod domain;
pub mod event_json;
pub mod events;
pub mod homing;
pub mod iceoryx2_hidden;
pub mod instance_dir;
pub mod owner;
pub mod parameters;
pub mod position;
pub mod rate;
pub mod services;
pub mod snapshot;
pub mod state;
pub mod stats;
pub mod tracking;
pub mod trajectory;
mod wire;

pub use command::{
    CommandKind, CommandReply, CommandRequest, RejectReason, ReplyStatus, WaveformCode,
};
pub use doctor::{Check, DoctorReport, DoctorSample, Verdict};
pub use events::ModeEvent;
pub use homing::{HomingFailure, HomingMethod, HomingPhase};
pub use position::{Position, PositionError, PositionUnit};
pub use rate::{Rate, RateError, RateKind};
pub use services::{InstanceName, InstanceNameError, ServiceNames};
pub use snapshot::{CommandLogEntry, ControllerSnapshot, InfoSample};
pub use state::{FaultCode, LawCode, Mode, MotionCode, StateSample, THETA_CAPACITY};
pub use stats::{LatencyHistogram, StatsSample};

/// Version of the payload layouts in this crate. It is stored in every
/// payload and is part of every iceoryx2 type name, so a client built against
/// another version is refused by iceoryx2 and can say so in words.
pub const SCHEMA_VERSION: u32 = 6;

/// Encoder counts per motor revolution unless configured otherwise:
/// 2500 pulses/rev, quadrature-decoded ×4 (0.036° per count).
pub const DEFAULT_COUNTS_PER_REV: u32 = 10_000;
