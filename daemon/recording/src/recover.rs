//! Rewrites the readable part of an unfinished recording (a recorder killed
//! with SIGKILL, a full disk) into a complete file. Everything up to the last
//! chunk that was closed survives: the recorder closes one at least once a
//! second.

use std::path::Path;

use super::reader::{Recording, RecordingError};
use super::writer::{RecordingStart, RecordingWriter};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecoverReport {
    pub state_samples: u64,
    pub snapshots: u64,
    pub commands: u64,
    /// Samples missing between the ones kept (seq gaps).
    pub samples_lost: u64,
    /// True if the input was in fact complete.
    pub was_complete: bool,
}

pub fn recover(input: &Path, output: &Path) -> Result<RecoverReport, RecordingError> {
    let shown = input.display().to_string();
    let bytes = std::fs::read(input).map_err(|e| RecordingError::Read {
        path: shown.clone(),
        cause: e,
    })?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(RecordingError::NotMcap(shown));
    }
    let was_complete = bytes.ends_with(mcap::MAGIC) && mcap::read::footer(&bytes).is_ok();
    let recording = Recording::parse(&bytes, &shown, true)?;
    let start = RecordingStart {
        instance: recording.start.get("instance").cloned().unwrap_or_default(),
        source: recording.start.get("source").cloned().unwrap_or_default(),
        daemon_version: recording
            .start
            .get("daemon_version")
            .cloned()
            .unwrap_or_default(),
        config_json: recording.config_json().map(str::to_string),
        recorder: format!(
            "{} (recovered by usm {})",
            recording.start.get("recorder").cloned().unwrap_or_default(),
            env!("CARGO_PKG_VERSION")
        ),
    };
    let mut writer = RecordingWriter::create(output, &start)?;
    // Messages go back in time order per channel, as recorded.
    for (log, publish, sample) in &recording.states {
        writer.write_state(sample, *log, *publish)?;
    }
    for (log, publish, snapshot) in &recording.snapshots {
        writer.write_snapshot(snapshot, *log, *publish)?;
    }
    for (log, publish, entry) in &recording.commands {
        writer.write_command(entry, *log, *publish)?;
    }
    let end = writer.finish()?;
    Ok(RecoverReport {
        state_samples: end.state_samples,
        snapshots: end.snapshots,
        commands: end.commands,
        samples_lost: end.samples_lost,
        was_complete,
    })
}
