//! `usmctl record FILE.mcap [--duration D]`: every tick of the daemon's
//! state, its controller snapshots and the commands it answered, into MCAP.
//! Ctrl-C or the end of the duration finishes the file; chunks are closed
//! every second, so a recorder that is killed loses at most about a second
//! (`usmctl recover` rewrites the rest).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Result;
use usm_shm_schema::cli::parse_duration;
use usm_shm_schema::services::{SIDE_CHANNEL_BUFFER, STATE_SUBSCRIBER_BUFFER};
use usm_shm_schema::{
    CommandLogEntry, CommandRequest, ControllerSnapshot, InfoSample, InstanceName,
};
use usmd::recording::{RecordingStart, RecordingWriter};

use crate::connection::{Connection, ExchangeError, RESPONSE_TIMEOUT};

/// How often the recorder drains its buffers (a 4096-sample buffer is 4 s).
const DRAIN_EVERY: Duration = Duration::from_millis(10);
/// Chunks are closed and written at least this often.
const FLUSH_EVERY: Duration = Duration::from_secs(1);

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The MCAP file to write.
    #[arg(value_name = "FILE.mcap")]
    file: PathBuf,
    /// Stop after this long (e.g. 3s, 10min is 600s); until Ctrl-C without it.
    #[arg(long, value_parser = parse_duration, value_name = "TIME")]
    duration: Option<Duration>,
}

fn realtime_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let stop = super::stop_flag()?;
    let mut connection = Connection::open(instance)?;
    connection.subscribe_state_buffered(STATE_SUBSCRIBER_BUFFER)?;
    let names = instance.services();
    let snapshots =
        connection.subscriber::<ControllerSnapshot>(&names.snapshot, SIDE_CHANNEL_BUFFER)?;
    let commands =
        connection.subscriber::<CommandLogEntry>(&names.command_log, SIDE_CHANNEL_BUFFER)?;
    let info_subscriber = connection.subscriber::<InfoSample>(&names.info, 1)?;
    // Ask for a snapshot now rather than within the next second, so the
    // recording can be re-executed from (nearly) its first tick. A daemon
    // that refuses still sends one a second.
    connection.open_commands()?;
    let _ = connection.command(CommandRequest::snapshot());

    // The daemon's description comes from history: wait briefly for it.
    let deadline = Instant::now() + RESPONSE_TIMEOUT;
    let info = loop {
        if let Ok(Some(sample)) = info_subscriber.receive() {
            break Some(*sample.payload());
        }
        if Instant::now() >= deadline {
            break None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    if info.is_none() {
        eprintln!(
            "usmctl: warning: usmd on instance '{instance}' sent no description; the recording will lack its configuration and cannot be re-executed"
        );
    }
    // Tick times are CLOCK_MONOTONIC; MCAP wants wall time.
    let offset = info.map_or(0, |i| i.monotonic_minus_realtime_ns);
    let to_wall = |monotonic: u64| (monotonic as i64 - offset).max(0) as u64;
    let start = RecordingStart {
        instance: instance.to_string(),
        source: "live".to_string(),
        daemon_version: info.map(|i| i.daemon_version()).unwrap_or_default(),
        config_json: info.map(|i| i.config_json()),
        recorder: format!("usmctl {}", env!("CARGO_PKG_VERSION")),
    };
    let mut writer = RecordingWriter::create(&args.file, &start)?;
    eprintln!(
        "recording instance '{instance}' to {}{}",
        args.file.display(),
        if args.duration.is_some() {
            ""
        } else {
            " (Ctrl-C to stop)"
        }
    );

    let begun = Instant::now();
    let mut last_flush = Instant::now();
    let mut last_received = Instant::now();
    let mut samples = Vec::with_capacity(STATE_SUBSCRIBER_BUFFER);
    let mut daemon_gone = false;
    while !stop.load(Ordering::Relaxed) && args.duration.is_none_or(|d| begun.elapsed() < d) {
        samples.clear();
        let received = connection.drain_state(&mut samples)?;
        let now = realtime_ns();
        for sample in &samples {
            writer.write_state(sample, now, to_wall(sample.timestamp_ns))?;
        }
        while let Ok(Some(snapshot)) = snapshots.receive() {
            writer.write_snapshot(snapshot.payload(), now, now)?;
        }
        while let Ok(Some(entry)) = commands.receive() {
            writer.write_command(entry.payload(), now, to_wall(entry.payload().answered_ns))?;
        }
        if received > 0 {
            last_received = Instant::now();
        } else if last_received.elapsed() > RESPONSE_TIMEOUT {
            daemon_gone = true;
            break;
        }
        if last_flush.elapsed() >= FLUSH_EVERY {
            writer.flush()?;
            last_flush = Instant::now();
        }
        std::thread::sleep(DRAIN_EVERY);
    }
    let end = writer.finish()?;
    eprintln!(
        "recorded {} state samples ({:.1} s), {} controller snapshots, {} commands to {}; samples lost: {}",
        end.state_samples,
        begun.elapsed().as_secs_f64(),
        end.snapshots,
        end.commands,
        args.file.display(),
        end.samples_lost
    );
    if daemon_gone {
        return Err(ExchangeError::Timeout(instance.to_string()).into());
    }
    Ok(ExitCode::SUCCESS)
}
