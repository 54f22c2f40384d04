//! Where the daemon's log goes: the journal when systemd connected stderr
//! to it (JOURNAL_STREAM names stderr's device and inode), stderr otherwise.

use std::io::{IsTerminal, Write};

use tracing_subscriber::EnvFilter;
use tracing_subscriber::prelude::*;

pub fn init_logging() {
    let (filter, bad_filter) = match std::env::var("USMD_LOG") {
        Ok(text) => match EnvFilter::try_new(&text) {
            Ok(filter) => (filter, None),
            Err(error) => (EnvFilter::new("info"), Some((text, error))),
        },
        Err(_) => (EnvFilter::new("info"), None),
    };
    init_subscriber(filter);
    if let Some((text, error)) = bad_filter {
        tracing::warn!(
            "USMD_LOG={text:?} is not a log filter ({error}); logging at info — use a level (error, warn, info, debug, trace) or directives such as usmd=debug"
        );
    }
}

fn init_subscriber(filter: EnvFilter) {
    if stderr_is_journal() {
        match tracing_journald::layer() {
            Ok(journal) => {
                tracing_subscriber::registry()
                    .with(filter)
                    .with(journal.with_syslog_identifier("usmd".to_string()))
                    .init();
                return;
            }
            Err(error) => {
                let _ = writeln!(
                    std::io::stderr(),
                    "usmd: cannot reach the journal ({error}); logging to stderr"
                );
            }
        }
    }
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        // A log that can no longer be written (stderr a closed pipe) is lost,
        // not a reason to stop: tracing would otherwise eprintln! the write
        // error, and eprintln! panics on that same closed stderr.
        .log_internal_errors(false)
        .init();
}

/// True when stderr is the stream systemd said leads to the journal.
#[allow(clippy::unnecessary_cast)] // ino_t is u32 on armv7
fn stderr_is_journal() -> bool {
    let Ok(stream) = std::env::var("JOURNAL_STREAM") else {
        return false;
    };
    let Some((device, inode)) = stream.split_once(':') else {
        return false;
    };
    let (Ok(device), Ok(inode)) = (device.parse::<u64>(), inode.parse::<u64>()) else {
        return false;
    };
    // What stderr is now: it may have been redirected since systemd set the variable.
    nix::sys::stat::fstat(std::io::stderr())
        .is_ok_and(|meta| meta.st_dev as u64 == device && meta.st_ino as u64 == inode)
}
