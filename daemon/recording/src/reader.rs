//! Reads a recording back, refusing what it cannot trust in one line: a
//! file that is not MCAP, one that was never finished, one from a newer
//! schema or one that is not a usm recording.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::records::Record;
use thiserror::Error;
use usm_shm_schema::{CommandLogEntry, ControllerSnapshot, StateSample};

use super::records::{BoundedRecords, valid_prefix};
use super::{COMMAND_TOPIC, END_METADATA, SNAPSHOT_TOPIC, START_METADATA, STATE_TOPIC};

#[derive(Debug, Error)]
pub enum RecordingError {
    #[error("cannot read {path}: {cause}")]
    Read {
        path: String,
        #[source]
        cause: std::io::Error,
    },
    /// The words name the root cause (`No space left on device`), which
    /// mcap's own message hides behind a generic one.
    #[error("cannot write {path}: {}", crate::root_cause(cause))]
    Write {
        path: String,
        #[source]
        cause: WriteCause,
    },
    #[error("{0} is not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap(String),
    #[error(
        "{0} is incomplete (the recorder did not finish it); `usmctl recover {0} -o FIXED.mcap` rewrites what is readable"
    )]
    Truncated(String),
    #[error("{path} is not a usm recording: {why}")]
    NotUsm { path: String, why: String },
    #[error(
        "{path} was recorded with usm schema v{found}; this build reads schema v{supported} and older: use a newer usm"
    )]
    NewerSchema {
        path: String,
        found: u32,
        supported: u32,
    },
    #[error("{path}: message {sequence} on {topic} is damaged: {cause}")]
    Damaged {
        path: String,
        topic: String,
        sequence: u32,
        cause: String,
    },
}

/// What failed while writing a recording.
#[derive(Debug, Error)]
pub enum WriteCause {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Mcap(#[from] mcap::McapError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Everything a recording holds, in file order.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    pub path: String,
    pub start: BTreeMap<String, String>,
    /// None when the recorder never finished (a recovered file).
    pub end: Option<BTreeMap<String, String>>,
    /// (log time, publish time, sample).
    pub states: Vec<(u64, u64, StateSample)>,
    pub snapshots: Vec<(u64, u64, ControllerSnapshot)>,
    pub commands: Vec<(u64, u64, CommandLogEntry)>,
}

impl Recording {
    pub fn open(path: &Path) -> Result<Recording, RecordingError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| RecordingError::Read {
            path: shown.clone(),
            cause: e,
        })?;
        Recording::from_bytes(&bytes, &shown)
    }

    /// A whole recording from its bytes; `shown` names it in errors.
    pub fn from_bytes(bytes: &[u8], shown: &str) -> Result<Recording, RecordingError> {
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(RecordingError::NotMcap(shown.to_string()));
        }
        if !bytes.ends_with(mcap::MAGIC) || mcap::read::footer(bytes).is_err() {
            return Err(RecordingError::Truncated(shown.to_string()));
        }
        Recording::parse(bytes, shown, false)
    }

    /// What can be read of a recording that may be cut off (as `recover` reads it).
    pub fn from_bytes_lenient(bytes: &[u8], shown: &str) -> Result<Recording, RecordingError> {
        Recording::parse(bytes, shown, true)
    }

    /// Reads records until the file ends or a record is cut off; with
    /// `lenient`, a cut-off end is not an error (what `recover` needs).
    pub(crate) fn parse(
        bytes: &[u8],
        shown: &str,
        lenient: bool,
    ) -> Result<Recording, RecordingError> {
        let mut recording = Recording {
            path: shown.to_string(),
            ..Recording::default()
        };
        let truncated = || RecordingError::Truncated(shown.to_string());
        // Only the part whose every length was checked reaches mcap.
        let prefix = valid_prefix(bytes);
        if !prefix.complete && !lenient {
            return Err(truncated());
        }
        let bytes = &bytes[..prefix.len];
        // The metadata first: a file that is not a usm recording of a
        // schema this build reads is refused before any message is parsed.
        for record in BoundedRecords::new(bytes, lenient) {
            match record {
                Ok(Record::Metadata(metadata)) if metadata.name == START_METADATA => {
                    recording.start = metadata.metadata
                }
                Ok(Record::Metadata(metadata)) if metadata.name == END_METADATA => {
                    recording.end = Some(metadata.metadata)
                }
                Ok(_) => {}
                Err(_) if lenient => break,
                Err(_) => return Err(truncated()),
            }
        }
        check_start(&recording.start, shown)?;
        let mut topics: BTreeMap<u16, String> = BTreeMap::new();
        for record in BoundedRecords::new(bytes, lenient) {
            let (header, data) = match record {
                Ok(Record::Channel(channel)) => {
                    topics.insert(channel.id, channel.topic);
                    continue;
                }
                Ok(Record::Message { header, data }) => (header, data),
                Ok(_) => continue,
                Err(_) if lenient => break,
                Err(_) => return Err(truncated()),
            };
            let Some(topic) = topics.get(&header.channel_id) else {
                // A message before its channel: the file is not as written.
                if lenient {
                    break;
                }
                return Err(truncated());
            };
            let damaged = |cause: String| RecordingError::Damaged {
                path: shown.to_string(),
                topic: topic.clone(),
                sequence: header.sequence,
                cause,
            };
            let times = (header.log_time, header.publish_time);
            match topic.as_str() {
                STATE_TOPIC => {
                    let sample: StateSample =
                        serde_json::from_slice(&data).map_err(|e| damaged(e.to_string()))?;
                    recording.states.push((times.0, times.1, sample));
                }
                SNAPSHOT_TOPIC => {
                    let snapshot: ControllerSnapshot =
                        serde_json::from_slice(&data).map_err(|e| damaged(e.to_string()))?;
                    recording.snapshots.push((times.0, times.1, snapshot));
                }
                COMMAND_TOPIC => {
                    let entry: CommandLogEntry =
                        serde_json::from_slice(&data).map_err(|e| damaged(e.to_string()))?;
                    recording.commands.push((times.0, times.1, entry));
                }
                // Channels added by later versions are skipped, not refused.
                _ => {}
            }
        }
        Ok(recording)
    }

    /// The daemon's configuration as recorded, if it was.
    pub fn config_json(&self) -> Option<&str> {
        self.start.get("config").map(String::as_str)
    }

    /// Samples the recorder lost: from the end metadata, or counted from
    /// `seq` gaps when the recorder never finished.
    pub fn samples_lost(&self) -> u64 {
        match self.end.as_ref().and_then(|end| end.get("samples_lost")) {
            Some(lost) => lost.parse().unwrap_or(0),
            None => self
                .states
                .windows(2)
                .map(|pair| pair[1].2.seq.saturating_sub(pair[0].2.seq + 1))
                .sum(),
        }
    }
}

fn check_start(start: &BTreeMap<String, String>, shown: &str) -> Result<(), RecordingError> {
    let version = start
        .get("schema_version")
        .ok_or_else(|| RecordingError::NotUsm {
            path: shown.to_string(),
            why: format!("it has no '{START_METADATA}' metadata with a schema_version"),
        })?;
    let found: u32 = version.parse().map_err(|_| RecordingError::NotUsm {
        path: shown.to_string(),
        why: format!("its schema_version '{version}' is not a number"),
    })?;
    if found > usm_shm_schema::SCHEMA_VERSION {
        return Err(RecordingError::NewerSchema {
            path: shown.to_string(),
            found,
            supported: usm_shm_schema::SCHEMA_VERSION,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by `cargo fuzz run recording`: a chunk header claiming
    /// 0x7473757165722235 bytes made mcap reserve them and the process abort.
    /// And a metadata string claiming 2 GiB, which mcap's parser reserved,
    /// and an uncompressed chunk whose records overrun it (mcap panicked).
    #[test]
    fn absurd_lengths_inside_a_file_are_refused_in_words() {
        for bytes in [
            &include_bytes!("../../tests/data/fuzz-huge-chunk.bin")[..],
            &include_bytes!("../../tests/data/fuzz-huge-string.bin")[..],
            &include_bytes!("../../tests/data/fuzz-chunk-overrun.bin")[..],
        ] {
            let strict = Recording::from_bytes(bytes, "huge.mcap");
            let error = strict.err().map(|e| e.to_string()).unwrap_or_default();
            assert!(error.contains("huge.mcap"), "{error}");
            assert_eq!(error.lines().count(), 1);
            // Lenient reading keeps what comes before the damage, or says why not.
            if let Err(error) = Recording::from_bytes_lenient(bytes, "huge.mcap") {
                assert_eq!(error.to_string().lines().count(), 1);
            }
        }
    }
}
