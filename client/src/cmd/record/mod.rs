//! `usmctl record FILE.mcap [--duration D]`: every tick of the daemon's
//! state, its controller snapshots and the commands it answered, into MCAP,
//! from this host's shared memory or, with `--connect`, through the axis's
//! gateway. Ctrl-C or the end of the duration finishes the file; chunks are
//! closed every 0.25 s, so a recorder that is killed loses at most the last
//! quarter of a second and what it had not yet drained (`usmctl recover`
//! rewrites the rest).

mod local;
mod remote;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::Result;
use usm_recording::{RecordingStart, RecordingWriter};
use usm_shm_schema::cli::parse_duration;

use super::Target;
use usm_client::connection::RESPONSE_TIMEOUT;

/// How often the recorder drains its buffers (a 4096-sample buffer is 4 s).
const DRAIN_EVERY: Duration = Duration::from_millis(10);
/// Chunks are closed and written at least this often: what a killed
/// recorder can lose.
const FLUSH_EVERY: Duration = Duration::from_millis(250);

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The MCAP file to write.
    #[arg(value_name = "FILE.mcap")]
    file: PathBuf,
    /// Stop after this long (e.g. 3s, 10min is 600s); until Ctrl-C without it.
    #[arg(long, value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    duration: Option<Duration>,
}

/// Where a recording's messages come from: this host's shared memory, or a
/// gateway.
trait Source {
    /// Writes what came since the last call into `writer`; how many states.
    fn drain_into(&mut self, writer: &mut RecordingWriter) -> Result<usize>;
    /// The error of a daemon that stopped sending.
    fn silence(&self) -> anyhow::Error;
    /// Messages the source let go before the recorder took them, beyond
    /// the gaps in the states that the file counts itself.
    fn dropped(&self) -> u64 {
        0
    }
}

pub fn run(target: &Target, args: Args) -> Result<ExitCode> {
    let stop = super::stop_flag()?;
    let (mut source, start): (Box<dyn Source>, RecordingStart) = match &target.remote {
        None => local::open(&target.instance)?,
        Some(remote) => remote::open(remote, target.host.as_deref(), &target.instance)?,
    };
    let mut writer = RecordingWriter::create(&args.file, &start)?;
    eprintln!(
        "recording instance '{}' to {}{}",
        target.instance,
        args.file.display(),
        if args.duration.is_some() {
            ""
        } else {
            " (Ctrl-C to stop)"
        }
    );
    let begun = Instant::now();
    let keep_going =
        || !stop.load(Ordering::Relaxed) && args.duration.is_none_or(|d| begun.elapsed() < d);
    // The file is finished whatever ended the recording: what came is kept.
    let ended = record_until(source.as_mut(), &mut writer, keep_going);
    let end = writer.finish()?;
    let dropped = source.dropped();
    eprintln!(
        "recorded {} state samples ({:.1} s), {} controller snapshots, {} commands, {} events to {}; samples lost: {}{}",
        end.state_samples,
        begun.elapsed().as_secs_f64(),
        end.snapshots,
        end.commands,
        end.events,
        args.file.display(),
        end.samples_lost,
        if dropped > 0 {
            format!(", and {dropped} others the recorder took too late")
        } else {
            String::new()
        }
    );
    match ended {
        Ok(false) => Ok(ExitCode::SUCCESS),
        Ok(true) => Err(source.silence()),
        Err(error) => Err(error),
    }
}

/// Drains the source into the file while `keep_going` says so, closing a
/// chunk every [`FLUSH_EVERY`]; true when the daemon stopped sending.
fn record_until(
    source: &mut dyn Source,
    writer: &mut RecordingWriter,
    keep_going: impl Fn() -> bool,
) -> Result<bool> {
    let mut last_flush = Instant::now();
    let mut last_received = Instant::now();
    while keep_going() {
        if source.drain_into(writer)? > 0 {
            last_received = Instant::now();
        } else if last_received.elapsed() > RESPONSE_TIMEOUT {
            return Ok(true);
        }
        if last_flush.elapsed() >= FLUSH_EVERY {
            writer.flush()?;
            last_flush = Instant::now();
        }
        std::thread::sleep(DRAIN_EVERY);
    }
    Ok(false)
}

/// The recording's start for `instance`, with what the daemon said of
/// itself.
fn recording_start(
    instance: &str,
    daemon_version: Option<String>,
    config_json: Option<String>,
) -> RecordingStart {
    RecordingStart {
        instance: instance.to_string(),
        source: "live".to_string(),
        daemon_version: daemon_version.unwrap_or_default(),
        config_json,
        recorder: format!("usmctl {}", env!("CARGO_PKG_VERSION")),
    }
}

/// The warning for a request for a snapshot at the start that was not
/// taken (`why`): the file re-executes only from the daemon's next
/// once-a-second snapshot.
fn warn_snapshot_not_taken(instance: &str, why: &dyn std::fmt::Display) {
    eprintln!(
        "usmctl: warning: usmd on instance '{instance}' did not take the request for a controller snapshot ({why}); the recording re-executes only from the daemon's next snapshot, up to a second in"
    );
}

/// The warning for a daemon that did not say how it is configured.
fn warn_no_description(instance: &str) {
    eprintln!(
        "usmctl: warning: usmd on instance '{instance}' sent no description; the recording will lack its configuration and cannot be re-executed"
    );
}
