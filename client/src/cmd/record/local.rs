//! A recording from this host's shared memory: the daemon's own ports.

use anyhow::Result;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use usm_recording::{RecordingStart, RecordingWriter};
use usm_shm_schema::events::EVENT_HISTORY;
use usm_shm_schema::services::{SIDE_CHANNEL_BUFFER, STATE_SUBSCRIBER_BUFFER};
use usm_shm_schema::{
    CommandLogEntry, CommandRequest, ControllerSnapshot, InfoSample, InstanceName, ModeEvent,
    StateSample,
};

use usm_client::connection::{Connection, ExchangeError, RESPONSE_TIMEOUT};
use usm_client::wall_clock::{WallClock, realtime_ns};

/// The recorder's ports on the instance.
struct Local {
    connection: Connection,
    snapshots: Subscriber<ipc::Service, ControllerSnapshot, ()>,
    commands: Subscriber<ipc::Service, CommandLogEntry, ()>,
    events: Subscriber<ipc::Service, ModeEvent, ()>,
    /// Tick times are CLOCK_MONOTONIC; MCAP wants wall time.
    clock: WallClock,
    samples: Vec<StateSample>,
    first_tick: Option<u64>,
}

/// Subscribes to everything a recording holds, asks for a snapshot now,
/// and waits briefly for the daemon's description.
pub(super) fn open(instance: &InstanceName) -> Result<(Box<dyn super::Source>, RecordingStart)> {
    let mut connection = Connection::open(instance)?;
    connection.subscribe_state_buffered(STATE_SUBSCRIBER_BUFFER)?;
    let names = instance.services();
    let snapshots =
        connection.subscriber::<ControllerSnapshot>(&names.snapshot, SIDE_CHANNEL_BUFFER)?;
    let commands =
        connection.subscriber::<CommandLogEntry>(&names.command_log, SIDE_CHANNEL_BUFFER)?;
    let events = connection.subscriber::<ModeEvent>(&names.events, EVENT_HISTORY)?;
    let info_subscriber = connection.subscriber::<InfoSample>(&names.info, 1)?;
    // Ask for a snapshot now rather than within the next second, so the
    // recording can be re-executed from (nearly) its first tick. A daemon
    // that refuses still sends one a second, which the warning says.
    connection.open_commands()?;
    match connection.command(CommandRequest::snapshot()) {
        Ok(reply) if reply.is_accepted() => {}
        Ok(reply) => super::warn_snapshot_not_taken(instance.as_str(), &reply.reason_words()),
        Err(error) => super::warn_snapshot_not_taken(instance.as_str(), &error),
    }
    // The daemon's description comes from history.
    let info = connection.newest(&info_subscriber, RESPONSE_TIMEOUT).ok();
    if info.is_none() {
        super::warn_no_description(instance.as_str());
    }
    let start = super::recording_start(
        instance.as_str(),
        info.map(|i| i.daemon_version()),
        info.map(|i| i.config_json()),
    );
    let source = Local {
        connection,
        snapshots,
        commands,
        events,
        clock: info.map_or(WallClock::from_offset(0), |info| {
            WallClock::of_daemon(&info)
        }),
        samples: Vec::with_capacity(STATE_SUBSCRIBER_BUFFER),
        first_tick: None,
    };
    Ok((Box::new(source), start))
}

impl super::Source for Local {
    fn drain_into(&mut self, writer: &mut RecordingWriter) -> Result<usize> {
        self.samples.clear();
        let received = self.connection.drain_state(&mut self.samples)?;
        let now = realtime_ns();
        let clock = self.clock;
        for sample in &self.samples {
            writer.write_state(sample, now, clock.unix_ns(sample.timestamp_ns))?;
        }
        while let Ok(Some(snapshot)) = self.snapshots.receive() {
            writer.write_snapshot(snapshot.payload(), now, now)?;
        }
        while let Ok(Some(entry)) = self.commands.receive() {
            writer.write_command(
                entry.payload(),
                now,
                clock.unix_ns(entry.payload().answered_ns),
            )?;
        }
        self.first_tick = self
            .first_tick
            .or(self.samples.first().map(|sample| sample.tick));
        while let Ok(Some(event)) = self.events.receive() {
            let event = event.payload();
            // The daemon keeps its last events for subscribers that come
            // later: those from before the first recorded tick are not this
            // recording's.
            if self.first_tick.is_some_and(|first| event.tick >= first) {
                writer.write_event(event, now, clock.unix_ns(event.timestamp_ns))?;
            }
        }
        Ok(received)
    }

    fn silence(&self) -> anyhow::Error {
        ExchangeError::Timeout(self.connection.instance().to_string()).into()
    }
}
