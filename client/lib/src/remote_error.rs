//! How a remote axis fails (docs/remote.md): defined with or without the
//! `remote` feature, so that the client's error enums carry it either way
//! and a program's matches do not depend on the features of the build.

use std::time::Duration;

use thiserror::Error;

/// zenoh's own error.
pub type ZenohError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// zenoh's error as a cause: its words on one line, without the source
/// file and line zenoh appends to them; the error itself stays reachable.
#[derive(Debug)]
pub struct ZenohCause {
    words: String,
    error: ZenohError,
}

impl ZenohCause {
    pub fn new(error: ZenohError) -> ZenohCause {
        ZenohCause {
            words: zenoh_words(&error),
            error,
        }
    }

    /// zenoh's error as it came.
    pub fn error(&self) -> &ZenohError {
        &self.error
    }
}

impl std::fmt::Display for ZenohCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.words)
    }
}

// No source(): its Display already says what zenoh's error says.
impl std::error::Error for ZenohCause {}

/// zenoh's words for an error, on one line, without the source file and
/// line it adds.
pub fn zenoh_words(error: &dyn std::fmt::Display) -> String {
    let text = error.to_string();
    let words = match text.find(" at /") {
        Some(end) => &text[..end],
        None => text.as_str(),
    };
    words
        .trim_end_matches(['.', ' '])
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// Reading what the gateways offer failed.
#[derive(Debug, Error)]
pub enum RemoteError {
    #[error(
        "connection lost to the usm-gateway of host '{host}' (instance '{instance}'): {why}; the axis goes on as its supervisor decides"
    )]
    Lost {
        host: String,
        instance: String,
        why: String,
    },
    #[error(
        "the usm-gateway of host '{host}' did not answer for instance '{instance}' within {secs} s; a command may still be carried out (check with usmctl status)",
        secs = timeout.as_secs_f64()
    )]
    NoAnswer {
        host: String,
        instance: String,
        timeout: Duration,
    },
    #[error(
        "usmd on instance '{instance}' of host '{host}' stopped: its usm-gateway no longer serves it"
    )]
    DaemonGone { host: String, instance: String },
    #[error(
        "usmd on instance '{instance}' of host '{host}' sent nothing for {secs} s through its usm-gateway, which still answers (the daemon is stopping or stalled)"
    )]
    Silent {
        host: String,
        instance: String,
        secs: f64,
    },
    #[error(
        "the usm-gateway of host '{host}' took no command for instance '{instance}': its access control lets these credentials watch, not operate (docs/remote.md, \"Who may watch, who may operate\")"
    )]
    NotPermitted { host: String, instance: String },
    #[error("the usm-gateway of host '{host}' sent {what} that is not usm's JSON: {words}")]
    Unreadable {
        host: String,
        what: &'static str,
        words: String,
    },
    #[error("cannot {what} through zenoh")]
    Zenoh {
        what: String,
        #[source]
        cause: ZenohCause,
    },
}
