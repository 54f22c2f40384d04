//! A recording through the axis's gateway: the same messages, read from
//! the gateway's JSON, so that the file is the one a local recorder writes
//! (re-executed from its first controller snapshot, which it asks for at
//! the start; the daemon sends one a second besides).

use anyhow::Result;
use usm_client::json_command::Command;
use usm_client::remote::{RecordingFeeds, Remote, RemoteAxis};
use usm_client::wall_clock::{WallClock, realtime_ns};
use usm_recording::{RecordingStart, RecordingWriter};
use usm_shm_schema::{CommandLogEntry, ControllerSnapshot, InstanceName, ModeEvent, StateSample};

struct RemoteSource {
    axis: RemoteAxis,
    feeds: RecordingFeeds,
    clock: WallClock,
    samples: Vec<StateSample>,
    snapshots: Vec<ControllerSnapshot>,
    commands: Vec<CommandLogEntry>,
    events: Vec<ModeEvent>,
    first_tick: Option<u64>,
}

/// Finds the axis, subscribes to everything a recording holds, and asks
/// the gateway for the daemon's description.
pub(super) fn open(
    remote: &Remote,
    host: Option<&str>,
    instance: &InstanceName,
) -> Result<(Box<dyn super::Source>, RecordingStart)> {
    let (mut axis, info) = remote.axis_with_info(host, instance)?;
    axis.follow_state()?;
    let feeds = axis.follow_recording()?;
    // Ask for a snapshot now rather than within the next second, as the
    // local recorder does, so the file re-executes from (nearly) its first
    // tick. A gateway or daemon that refuses still sends one a second,
    // which the warning says.
    match axis.command(&Command::Snapshot) {
        Ok(Ok(_)) => {}
        Ok(Err(refusal)) => super::warn_snapshot_not_taken(instance.as_str(), &refusal),
        Err(error) => super::warn_snapshot_not_taken(instance.as_str(), &error),
    }
    if info.config_json.is_none() {
        super::warn_no_description(instance.as_str());
    }
    let clock = match info.monotonic_minus_realtime_ns {
        Some(offset) => WallClock::from_offset(offset),
        None => WallClock::from_newest_tick(axis.latest_state()?.timestamp_ns),
    };
    let start = super::recording_start(
        instance.as_str(),
        Some(info.daemon_version),
        info.config_json,
    );
    let source = RemoteSource {
        axis,
        feeds,
        clock,
        samples: Vec::new(),
        snapshots: Vec::new(),
        commands: Vec::new(),
        events: Vec::new(),
        first_tick: None,
    };
    Ok((Box::new(source), start))
}

impl super::Source for RemoteSource {
    fn drain_into(&mut self, writer: &mut RecordingWriter) -> Result<usize> {
        self.samples.clear();
        self.snapshots.clear();
        self.commands.clear();
        self.events.clear();
        self.feeds.drain_snapshots(&mut self.snapshots)?;
        self.feeds.drain_commands(&mut self.commands)?;
        self.feeds.drain_events(&mut self.events)?;
        let received = self.axis.drain_state(&mut self.samples)?;
        let now = realtime_ns();
        let clock = self.clock;
        for sample in &self.samples {
            writer.write_state(sample, now, clock.unix_ns(sample.timestamp_ns))?;
        }
        for snapshot in &self.snapshots {
            writer.write_snapshot(snapshot, now, now)?;
        }
        for entry in &self.commands {
            writer.write_command(entry, now, clock.unix_ns(entry.answered_ns))?;
        }
        self.first_tick = self
            .first_tick
            .or(self.samples.first().map(|sample| sample.tick));
        for event in &self.events {
            // The gateway sends its last few again when it starts: those
            // from before the first recorded tick are not this recording's.
            if self.first_tick.is_some_and(|first| event.tick >= first) {
                writer.write_event(event, now, clock.unix_ns(event.timestamp_ns))?;
            }
        }
        Ok(received)
    }

    fn silence(&self) -> anyhow::Error {
        self.axis.silence().into()
    }

    fn dropped(&self) -> u64 {
        self.axis.states_dropped() + self.feeds.dropped()
    }
}
