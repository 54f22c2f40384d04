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
mod verify;
mod writer;

pub use reader::{Recording, RecordingError};
pub use recover::{RecoverReport, recover};
pub use verify::{Difference, VerifyReport, WhatIf, verify, what_if};
pub use writer::{RecordingEnd, RecordingSink, RecordingStart, RecordingWriter};

pub const STATE_TOPIC: &str = "/usm/state";
pub const SNAPSHOT_TOPIC: &str = "/usm/controller_snapshot";
pub const COMMAND_TOPIC: &str = "/usm/command_log";
pub const START_METADATA: &str = "usm.recording";
pub const END_METADATA: &str = "usm.recording.end";
