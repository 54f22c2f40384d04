//! Recordings of runs as MCAP files: JSON messages with JSON-Schema schemas
//! generated from the shm-schema types, zstd-compressed chunks, nanosecond
//! times, and metadata that says which daemon, configuration and schema made
//! them. Live recordings (`usmctl record`) and offline ones (`usmd simulate
//! --record`) are the same format and go through the same reader, replay,
//! verification and plots.
//!
//! Channels: `/usm/state` (every tick), `/usm/controller_snapshot` (about
//! once a second: what re-execution starts from), `/usm/command_log` (every
//! request the daemon answered). Metadata: `usm.recording` (at the start),
//! `usm.recording.end` (counts, lost samples; absent if the recorder was
//! killed). Times: publish time is the tick's time, log time when the
//! recorder received it, both ns since the Unix epoch for live recordings and
//! since the run's start for simulated ones.

mod reader;
mod records;
mod recover;
pub mod snapshot;
mod verify;
mod writer;

pub use reader::{Recording, RecordingError, WriteCause};
pub use recover::{RecoverReport, recover};
pub use verify::{Difference, VerifyError, VerifyReport, WhatIf, verify, what_if};
pub use writer::{RecordingEnd, RecordingSink, RecordingStart, RecordingWriter};

pub const STATE_TOPIC: &str = "/usm/state";
pub const SNAPSHOT_TOPIC: &str = "/usm/controller_snapshot";
pub const COMMAND_TOPIC: &str = "/usm/command_log";
pub const EVENTS_TOPIC: &str = "/usm/events";
pub const START_METADATA: &str = "usm.recording";
pub const END_METADATA: &str = "usm.recording.end";
/// The schema name of the state messages, recorded and live.
pub const STATE_SCHEMA: &str = "usm.v6.StateSample";

/// A type's JSON schema as a recording's channel (and the live Foxglove
/// view's) carries it.
pub fn json_schema<T: schemars::JsonSchema>() -> Vec<u8> {
    serde_json::to_vec(&schemars::schema_for!(T)).unwrap_or_default()
}

/// The innermost cause's words: what an operator needs (`No space left on
/// device`), where the layers above it say only which operation failed.
pub fn root_cause(error: &(dyn std::error::Error + 'static)) -> String {
    let mut innermost = error;
    while let Some(source) = innermost.source() {
        innermost = source;
    }
    innermost.to_string()
}
