//! What a recorder on another host needs besides the state: the daemon's
//! info (configuration and clock offset) at once, and the controller
//! snapshots, the command log and the events as they come, so that the
//! file it writes can be re-executed (`usmctl replay --verify`).

use serde_json::Value;
use usm_shm_schema::services::SIDE_CHANNEL_BUFFER;
use usm_shm_schema::{CommandLogEntry, ControllerSnapshot, ModeEvent};
use zenoh::Wait;

use super::feed::{Feed, event, from_json};
use super::{RemoteAxis, RemoteError, keys, zenoh_error};
use crate::connection::RESPONSE_TIMEOUT;

/// The daemon's description, as the gateway's `info` key has it.
#[derive(Debug, Clone, PartialEq)]
pub struct RemoteInfo {
    pub daemon_version: String,
    /// The daemon's configuration as JSON; None when the gateway had none.
    pub config_json: Option<String>,
    /// CLOCK_MONOTONIC minus CLOCK_REALTIME at the daemon's start, ns.
    pub monotonic_minus_realtime_ns: Option<i64>,
    /// The shared-memory schema the daemon (or, without one, the gateway)
    /// speaks; None when the gateway did not say.
    pub schema_version: Option<u64>,
}

/// The side channels of a recording, subscribed to.
pub struct RecordingFeeds {
    host: String,
    snapshots: Feed<ControllerSnapshot>,
    commands: Feed<CommandLogEntry>,
    events: Feed<ModeEvent>,
}

impl RemoteAxis {
    /// The daemon's info, asked of the gateway now.
    pub fn info(&self) -> Result<RemoteInfo, RemoteError> {
        let replies = self
            .session()
            .get(self.key(keys::INFO))
            .timeout(RESPONSE_TIMEOUT)
            .wait()
            .map_err(|cause| zenoh_error("ask for the info", cause))?;
        let unreadable = |words: String| RemoteError::Unreadable {
            host: self.host().to_string(),
            what: "the info",
            words,
        };
        let Some(sample) =
            std::iter::from_fn(|| replies.recv().ok()).find_map(|reply| reply.into_result().ok())
        else {
            return Err(self.gone().unwrap_or_else(|| RemoteError::NoAnswer {
                host: self.host().to_string(),
                instance: self.instance().to_string(),
                timeout: RESPONSE_TIMEOUT,
            }));
        };
        let value: Value = serde_json::from_slice(&sample.payload().to_bytes())
            .map_err(|error| unreadable(error.to_string()))?;
        Ok(RemoteInfo {
            daemon_version: value["daemon_version"].as_str().unwrap_or("").to_string(),
            config_json: (!value["config"].is_null()).then(|| value["config"].to_string()),
            monotonic_minus_realtime_ns: value["monotonic_minus_realtime_ns"].as_i64(),
            schema_version: value["schema_version"].as_u64(),
        })
    }

    /// Subscribes to the snapshots, the command log and the events.
    pub fn follow_recording(&self) -> Result<RecordingFeeds, RemoteError> {
        let session = self.session();
        Ok(RecordingFeeds {
            host: self.host().to_string(),
            snapshots: Feed::subscribe(
                session,
                self.key(keys::SNAPSHOT),
                SIDE_CHANNEL_BUFFER,
                "a controller snapshot",
                from_json::<ControllerSnapshot>,
            )?,
            commands: Feed::subscribe(
                session,
                self.key(keys::COMMAND_LOG),
                SIDE_CHANNEL_BUFFER,
                "a command-log entry",
                from_json::<CommandLogEntry>,
            )?,
            events: Feed::subscribe(
                session,
                self.key(keys::EVENTS),
                SIDE_CHANNEL_BUFFER,
                "an event",
                event,
            )?,
        })
    }
}

impl RecordingFeeds {
    pub fn drain_snapshots(&self, out: &mut Vec<ControllerSnapshot>) -> Result<usize, RemoteError> {
        self.snapshots.drain(&self.host, out)
    }

    pub fn drain_commands(&self, out: &mut Vec<CommandLogEntry>) -> Result<usize, RemoteError> {
        self.commands.drain(&self.host, out)
    }

    pub fn drain_events(&self, out: &mut Vec<ModeEvent>) -> Result<usize, RemoteError> {
        self.events.drain(&self.host, out)
    }

    /// Side-channel messages let go because the recorder fell behind.
    pub fn dropped(&self) -> u64 {
        self.snapshots.dropped() + self.commands.dropped() + self.events.dropped()
    }
}
