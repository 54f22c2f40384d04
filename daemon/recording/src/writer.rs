//! Writes a recording. Chunks are closed and flushed at least once a second
//! (`flush`), so a recorder killed mid-run loses at most about a second, and
//! `recover` can rewrite the rest.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use usm_shm_schema::{CommandLogEntry, ControllerSnapshot, ModeEvent, StateSample};

use super::reader::{RecordingError, WriteCause};
use super::{
    COMMAND_TOPIC, END_METADATA, EVENTS_TOPIC, SNAPSHOT_TOPIC, START_METADATA, STATE_TOPIC,
};

/// What the start metadata says.
#[derive(Debug, Clone, Default)]
pub struct RecordingStart {
    pub instance: String,
    /// "live" or "simulation".
    pub source: String,
    pub daemon_version: String,
    /// The daemon's configuration as JSON (`Config::to_json`), if known.
    pub config_json: Option<String>,
    pub recorder: String,
}

impl RecordingStart {
    /// The start of an offline run's recording, with its whole
    /// configuration as JSON (the daemon's `Config::to_json`).
    pub fn simulation(config_json: String) -> RecordingStart {
        RecordingStart {
            instance: "simulation".to_string(),
            source: "simulation".to_string(),
            daemon_version: env!("CARGO_PKG_VERSION").to_string(),
            config_json: Some(config_json),
            recorder: format!("usmd simulate {}", env!("CARGO_PKG_VERSION")),
        }
    }
}

/// What the end metadata says.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecordingEnd {
    pub state_samples: u64,
    /// Places where `seq` jumped.
    pub sequence_gaps: u64,
    /// Samples the jumps skipped.
    pub samples_lost: u64,
    pub snapshots: u64,
    pub commands: u64,
    /// The supervisor's changes of mode (a live recording's; 0 offline).
    pub events: u64,
}

pub struct RecordingWriter {
    writer: Writer<BufWriter<File>>,
    state_channel: u16,
    snapshot_channel: u16,
    command_channel: u16,
    events_channel: u16,
    last_seq: Option<u64>,
    end: RecordingEnd,
    path: String,
}

fn io_error(path: &str, cause: impl Into<WriteCause>) -> RecordingError {
    RecordingError::Write {
        path: path.to_string(),
        cause: cause.into(),
    }
}

impl RecordingWriter {
    pub fn create(path: &Path, start: &RecordingStart) -> Result<RecordingWriter, RecordingError> {
        let shown = path.display().to_string();
        let file = File::create(path).map_err(|e| io_error(&shown, e))?;
        let options = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .profile("")
            .library(format!("usm {}", env!("CARGO_PKG_VERSION")))
            // Chunks also close on every flush, at least once a second.
            .chunk_size(Some(1024 * 1024));
        let mut writer = options
            .create(BufWriter::new(file))
            .map_err(|e| io_error(&shown, e))?;
        let mut channel =
            |name: &str, topic: &str, schema: Vec<u8>| -> Result<u16, RecordingError> {
                let schema_id = writer
                    .add_schema(name, "jsonschema", &schema)
                    .map_err(|e| io_error(&shown, e))?;
                writer
                    .add_channel(schema_id, topic, "json", &BTreeMap::new())
                    .map_err(|e| io_error(&shown, e))
            };
        let state_channel = channel(
            crate::STATE_SCHEMA,
            STATE_TOPIC,
            crate::json_schema::<StateSample>(),
        )?;
        let snapshot_channel = channel(
            "usm.v6.ControllerSnapshot",
            SNAPSHOT_TOPIC,
            crate::json_schema::<ControllerSnapshot>(),
        )?;
        let command_channel = channel(
            "usm.v6.CommandLogEntry",
            COMMAND_TOPIC,
            crate::json_schema::<CommandLogEntry>(),
        )?;
        let events_channel = channel(
            usm_shm_schema::event_json::EVENT_SCHEMA,
            EVENTS_TOPIC,
            serde_json::to_vec(&usm_shm_schema::event_json::event_schema()).unwrap_or_default(),
        )?;
        let mut metadata = BTreeMap::from([
            (
                "schema_version".to_string(),
                usm_shm_schema::SCHEMA_VERSION.to_string(),
            ),
            ("instance".to_string(), start.instance.clone()),
            ("source".to_string(), start.source.clone()),
            ("daemon_version".to_string(), start.daemon_version.clone()),
            ("recorder".to_string(), start.recorder.clone()),
        ]);
        if let Some(config) = &start.config_json {
            metadata.insert("config".to_string(), config.clone());
        }
        writer
            .write_metadata(&Metadata {
                name: START_METADATA.to_string(),
                metadata,
            })
            .map_err(|e| io_error(&shown, e))?;
        Ok(RecordingWriter {
            writer,
            state_channel,
            snapshot_channel,
            command_channel,
            events_channel,
            last_seq: None,
            end: RecordingEnd::default(),
            path: shown,
        })
    }

    /// Writes `message` as the `count`th on `channel` (its MCAP sequence
    /// number, which wraps at u32 as the format has it).
    fn write_json<T: serde::Serialize>(
        &mut self,
        channel: u16,
        count: u64,
        log_time: u64,
        publish_time: u64,
        message: &T,
    ) -> Result<(), RecordingError> {
        let data = serde_json::to_vec(message).map_err(|e| io_error(&self.path, e))?;
        let header = MessageHeader {
            channel_id: channel,
            sequence: count as u32,
            log_time,
            publish_time,
        };
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| io_error(&self.path, e))
    }

    /// One tick; counts sequence gaps as it goes.
    pub fn write_state(
        &mut self,
        sample: &StateSample,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordingError> {
        if let Some(last) = self.last_seq
            && sample.seq > last + 1
        {
            self.end.sequence_gaps += 1;
            self.end.samples_lost += sample.seq - last - 1;
        }
        self.last_seq = Some(sample.seq);
        self.end.state_samples += 1;
        let (channel, count) = (self.state_channel, self.end.state_samples);
        self.write_json(channel, count, log_time, publish_time, sample)
    }

    pub fn write_snapshot(
        &mut self,
        snapshot: &ControllerSnapshot,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordingError> {
        self.end.snapshots += 1;
        let (channel, count) = (self.snapshot_channel, self.end.snapshots);
        self.write_json(channel, count, log_time, publish_time, snapshot)
    }

    pub fn write_command(
        &mut self,
        entry: &CommandLogEntry,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordingError> {
        self.end.commands += 1;
        let (channel, count) = (self.command_channel, self.end.commands);
        self.write_json(channel, count, log_time, publish_time, entry)
    }

    /// A change of the supervisor's mode, in `usmctl events --json`'s form.
    pub fn write_event(
        &mut self,
        event: &ModeEvent,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordingError> {
        self.end.events += 1;
        let (channel, count) = (self.events_channel, self.end.events);
        let json = usm_shm_schema::event_json::event_json(event);
        self.write_json(channel, count, log_time, publish_time, &json)
    }

    /// Closes the open chunk and pushes everything to the file.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.writer.flush().map_err(|e| io_error(&self.path, e))
    }

    pub fn counts(&self) -> RecordingEnd {
        self.end
    }

    /// Writes the end metadata and the summary; the file is complete.
    pub fn finish(mut self) -> Result<RecordingEnd, RecordingError> {
        let end = self.end;
        let metadata = BTreeMap::from([
            ("state_samples".to_string(), end.state_samples.to_string()),
            ("sequence_gaps".to_string(), end.sequence_gaps.to_string()),
            ("samples_lost".to_string(), end.samples_lost.to_string()),
            ("snapshots".to_string(), end.snapshots.to_string()),
            ("commands".to_string(), end.commands.to_string()),
            ("events".to_string(), end.events.to_string()),
        ]);
        self.writer
            .write_metadata(&Metadata {
                name: END_METADATA.to_string(),
                metadata,
            })
            .map_err(|e| io_error(&self.path, e))?;
        self.writer.finish().map_err(|e| io_error(&self.path, e))?;
        Ok(end)
    }
}

/// A loop sink that records every sample and snapshot (offline runs, whose
/// tick times are their own clock). The first write error is kept and the
/// rest of the run is not recorded.
pub struct RecordingSink {
    writer: Option<RecordingWriter>,
    pub error: Option<RecordingError>,
}

impl RecordingSink {
    pub fn new(writer: RecordingWriter) -> RecordingSink {
        RecordingSink {
            writer: Some(writer),
            error: None,
        }
    }

    /// Completes the file.
    pub fn finish(self) -> Result<RecordingEnd, RecordingError> {
        if let Some(error) = self.error {
            return Err(error);
        }
        match self.writer {
            Some(writer) => writer.finish(),
            None => Ok(RecordingEnd::default()),
        }
    }

    /// Writes one sample, unless an earlier write failed.
    pub fn record_state(&mut self, sample: &StateSample) {
        self.attempt(|w| w.write_state(sample, sample.timestamp_ns, sample.timestamp_ns));
    }

    /// Writes one snapshot, unless an earlier write failed.
    pub fn record_snapshot(&mut self, snapshot: &ControllerSnapshot) {
        let time = snapshot.tick;
        self.attempt(|w| w.write_snapshot(snapshot, time, time));
    }

    fn attempt(&mut self, write: impl FnOnce(&mut RecordingWriter) -> Result<(), RecordingError>) {
        if let Some(writer) = &mut self.writer
            && let Err(error) = write(writer)
        {
            self.error = Some(error);
            self.writer = None;
        }
    }
}
