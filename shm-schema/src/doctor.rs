//! The daemon's real-time self-check, as it found it at start-up: one line
//! per check with a verdict (OK, WARN, FAIL) and what to change. Published
//! once, kept as history on `usm/<instance>/doctor`, read by `usmctl doctor`.

use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Bytes of report JSON a [`DoctorSample`] can carry.
pub const DOCTOR_JSON_CAPACITY: usize = 8192;

#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "UPPERCASE")]
pub enum Verdict {
    Ok,
    Warn,
    Fail,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Ok => "OK",
            Verdict::Warn => "WARN",
            Verdict::Fail => "FAIL",
        }
    }
}

/// One line of the self-check.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct Check {
    /// Short name: "kernel", "loop scheduling", …
    pub name: String,
    pub verdict: Verdict,
    /// What was found, in words.
    pub finding: String,
    /// What to change; empty when nothing needs to.
    pub advice: String,
}

/// The whole self-check.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
pub struct DoctorReport {
    pub checks: Vec<Check>,
}

impl DoctorReport {
    /// The worst verdict, OK when there are no checks.
    pub fn verdict(&self) -> Verdict {
        self.checks
            .iter()
            .map(|check| check.verdict)
            .max()
            .unwrap_or(Verdict::Ok)
    }

    /// The report as a block of aligned lines, as printed at start-up.
    pub fn to_text(&self) -> String {
        let width = self
            .checks
            .iter()
            .map(|check| check.name.len())
            .max()
            .unwrap_or(0);
        let mut text = String::new();
        for check in &self.checks {
            text.push_str(&format!(
                "{:<4}  {:<width$}  {}",
                check.verdict.word(),
                check.name,
                check.finding
            ));
            if !check.advice.is_empty() {
                text.push_str(" — ");
                text.push_str(&check.advice);
            }
            text.push('\n');
        }
        text
    }
}

/// A [`DoctorReport`] as JSON in fixed-size shared memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("usm.v6.DoctorSample")]
pub struct DoctorSample {
    pub json: [u8; DOCTOR_JSON_CAPACITY],
    pub json_len: u32,
    pub schema_version: u32,
    /// Process id of the daemon that checked.
    pub daemon_pid: u32,
    pub reserved: u32,
}

impl DoctorSample {
    /// `None` if the report does not fit (findings are short; it always does).
    pub fn new(report: &DoctorReport, daemon_pid: u32) -> Option<DoctorSample> {
        let json = serde_json::to_string(report).ok()?;
        let bytes = json.as_bytes();
        if bytes.len() > DOCTOR_JSON_CAPACITY {
            return None;
        }
        let mut sample = DoctorSample {
            json: [0; DOCTOR_JSON_CAPACITY],
            json_len: bytes.len() as u32,
            schema_version: crate::SCHEMA_VERSION,
            daemon_pid,
            reserved: 0,
        };
        sample.json[..bytes.len()].copy_from_slice(bytes);
        Some(sample)
    }

    /// The report; `None` if the bytes are not one.
    pub fn report(&self) -> Option<DoctorReport> {
        let len = (self.json_len as usize).min(DOCTOR_JSON_CAPACITY);
        serde_json::from_slice(&self.json[..len]).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_round_trips_and_prints_one_line_per_check() {
        let report = DoctorReport {
            checks: vec![
                Check {
                    name: "kernel".into(),
                    verdict: Verdict::Warn,
                    finding: "not PREEMPT_RT".into(),
                    advice: "install linux-image-rt-amd64".into(),
                },
                Check {
                    name: "memory".into(),
                    verdict: Verdict::Ok,
                    finding: "locked".into(),
                    advice: String::new(),
                },
            ],
        };
        let sample = DoctorSample::new(&report, 42).unwrap();
        assert_eq!(sample.report().unwrap(), report);
        assert_eq!(report.verdict(), Verdict::Warn);
        let text = report.to_text();
        assert_eq!(text.lines().count(), 2);
        assert!(
            text.starts_with("WARN  kernel  not PREEMPT_RT — install"),
            "{text}"
        );
    }
}
