//! `usm.read_recording`: a recording's ticks as the bytes of a structured
//! array, and its metadata and command log as Python values, read with the
//! same reader `usmctl replay` uses.

use std::path::PathBuf;

use pyo3::exceptions::PyFileNotFoundError;
use pyo3::prelude::*;
use serde_json::json;
use usm_recording::{Recording, RecordingError};

use crate::convert::{samples_to_bytes, to_py};
use crate::errors::{self, Kind};

#[pyfunction]
pub fn read_recording<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let recording = py
        .detach(|| Recording::open(&path))
        .map_err(|error| match &error {
            RecordingError::Read { cause, .. } if cause.kind() == std::io::ErrorKind::NotFound => {
                PyFileNotFoundError::new_err(errors::words(&error))
            }
            _ => Kind::BadRecording.new_err(errors::words(&error)),
        })?;
    let samples: Vec<_> = recording.states.iter().map(|(_, _, s)| *s).collect();
    let log_time_ns: Vec<u64> = recording.states.iter().map(|(t, _, _)| *t).collect();
    let commands: Vec<_> = recording
        .commands
        .iter()
        .map(|(log_ns, _, entry)| {
            json!({
                "log_time_ns": log_ns,
                "answered_ns": entry.answered_ns,
                "command_id": entry.reply.command_id,
                "accepted": entry.reply.is_accepted(),
                "reason": entry.reply.reason_words(),
                "target_counts": entry.reply.target_counts,
            })
        })
        .collect();
    let meta = json!({
        "path": recording.path,
        "start": recording.start,
        "end": recording.end,
        "samples_lost": recording.samples_lost(),
        "snapshots": recording.snapshots.len(),
        "config": recording.config_json().and_then(|text| serde_json::from_str::<serde_json::Value>(text).ok()),
        "commands": commands,
        "log_time_ns": log_time_ns,
    });
    let dict = to_py(py, &meta)?;
    dict.set_item("state", samples_to_bytes(py, &samples))?;
    Ok(dict)
}
