//! One instance on zenoh. A reading thread takes what the daemon publishes
//! over iceoryx2 and hands it on without ever waiting: into a bounded
//! queue, whose overflow is counted as lost. A publishing thread turns it
//! into JSON (the recordings' schemas) and puts it on the instance's keys,
//! so a slow network can only fill the queue, never hold up the reading.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use serde_json::{Value, json};
use usm_client::connection::{Connection, RESPONSE_TIMEOUT};
use usm_client::report::{event_json, stats_json};
use usm_shm_schema::events::EVENT_HISTORY;
use usm_shm_schema::services::SIDE_CHANNEL_BUFFER;
use usm_shm_schema::{
    CommandLogEntry, ControllerSnapshot, DoctorReport, DoctorSample, InfoSample, InstanceName,
    ModeEvent, StateSample, StatsSample,
};
use zenoh::Wait;
use zenoh::bytes::Encoding;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::query::Queryable;
use zenoh::{Session, matching::MatchingListener};

use crate::commands::CommandGate;
use crate::kept_events::KeptEvents;
use usm_client::remote::keys;

/// Between two reads of the instance: a few ticks, well inside the state
/// subscriber's buffer of a second.
const READ_INTERVAL: Duration = Duration::from_millis(2);

/// What may wait for the network: about four seconds of states.
const QUEUE: usize = 4096;

/// The self-check and the info go out again this often, for subscribers
/// that came later (the daemon publishes them once).
const REPEAT_EVERY: Duration = Duration::from_secs(2);

/// The gateway's counters go out this often.
const COUNTERS_EVERY: Duration = Duration::from_secs(1);

/// One message on its way to the network. The statistics (12 KB of
/// histograms, once a second) and the snapshots are boxed: every slot of
/// the queue is the size of the largest message, and states are the many.
/// The states are not boxed: that would allocate a thousand times a second.
#[allow(clippy::large_enum_variant)]
enum Outgoing {
    State(StateSample),
    Event(ModeEvent),
    Stats(Box<StatsSample>),
    Snapshot(Box<ControllerSnapshot>),
    CommandLog(CommandLogEntry),
    Doctor(DoctorReport),
    Info,
    Counters,
}

/// What the bridge counts, shared by its threads.
#[derive(Default)]
pub struct Counters {
    pub states_read: AtomicU64,
    pub states_published: AtomicU64,
    /// States that found the queue full: the network fell behind.
    pub states_lost: AtomicU64,
    /// Other messages that found the queue full.
    pub others_lost: AtomicU64,
    /// Puts zenoh refused.
    pub put_errors: AtomicU64,
    pub commands_accepted: AtomicU64,
    pub commands_refused: AtomicU64,
}

/// The counters at one moment: the `…/gateway` message and the summary.
#[derive(serde::Serialize)]
struct CountersNow<'a> {
    instance: &'a str,
    states_read: u64,
    states_published: u64,
    states_lost: u64,
    others_lost: u64,
    put_errors: u64,
    commands_accepted: u64,
    commands_refused: u64,
}

impl Counters {
    fn now<'a>(&self, instance: &'a str) -> CountersNow<'a> {
        let load = |counter: &AtomicU64| counter.load(Ordering::Relaxed);
        CountersNow {
            instance,
            states_read: load(&self.states_read),
            states_published: load(&self.states_published),
            states_lost: load(&self.states_lost),
            others_lost: load(&self.others_lost),
            put_errors: load(&self.put_errors),
            commands_accepted: load(&self.commands_accepted),
            commands_refused: load(&self.commands_refused),
        }
    }
}

/// An instance served on zenoh until its daemon stops publishing or the
/// gateway stops.
pub struct Bridge {
    // Dropped first: remote clients see the axis go before its queryables.
    _token: LivelinessToken,
    instance: InstanceName,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
    reader: Option<JoinHandle<Result<()>>>,
    publisher: Option<JoinHandle<()>>,
    commands: Arc<CommandGate>,
    _command_queryable: Queryable<()>,
    _info_queryable: Queryable<()>,
    _events_queryable: Queryable<()>,
}

impl Bridge {
    /// Opens the instance (a usmd must be publishing there) and declares
    /// its keys.
    pub fn start(session: &Session, host: &str, instance: &InstanceName) -> Result<Bridge> {
        let counters = Arc::new(Counters::default());
        let publishers = Publishers::declare(session, host, instance.as_str())?;
        let state_wanted = Arc::clone(&publishers.state_wanted);
        let (queue, outgoing) = std::sync::mpsc::sync_channel::<Outgoing>(QUEUE);
        let stop = Arc::new(AtomicBool::new(false));
        // iceoryx2's ports stay on the thread that opened them.
        let (opened, open_result) = std::sync::mpsc::channel::<Result<Value>>();
        let reader = {
            let stop = Arc::clone(&stop);
            let counters = Arc::clone(&counters);
            let host = host.to_string();
            let instance = instance.clone();
            std::thread::Builder::new()
                .name(format!("gw-read-{instance}"))
                .spawn(move || {
                    let (connection, sources, info) = match open(&host, &instance) {
                        Ok(open) => open,
                        Err(error) => {
                            let words = usm_shm_schema::cli::error_line(error.as_ref());
                            let _ = opened.send(Err(error));
                            return Err(anyhow::anyhow!(words));
                        }
                    };
                    let _ = opened.send(Ok(info));
                    read(connection, sources, &queue, &stop, &counters, &state_wanted)
                })
                .context("cannot start a reading thread")?
        };
        let info = match open_result.recv() {
            Ok(Ok(info)) => info,
            Ok(Err(error)) => {
                let _ = reader.join();
                return Err(error);
            }
            Err(_) => {
                let _ = reader.join();
                anyhow::bail!("the reading thread of instance '{instance}' ended at start");
            }
        };
        let info_queryable = answer_with(
            session,
            keys::topic(host, instance.as_str(), keys::INFO),
            info.to_string(),
        )?;
        let kept_events = Arc::new(KeptEvents::default());
        let events_queryable =
            kept_events.declare(session, keys::topic(host, instance.as_str(), keys::EVENTS))?;
        let commands = CommandGate::start(instance, Arc::clone(&counters))?;
        let command_queryable =
            commands.declare(session, keys::topic(host, instance.as_str(), keys::COMMAND))?;
        let token = session
            .liveliness()
            .declare_token(keys::instance_token(host, instance.as_str()))
            .wait()
            .map_err(|error| anyhow::anyhow!("cannot declare the liveliness token: {error}"))?;
        let publisher = {
            let counters = Arc::clone(&counters);
            let instance = instance.clone();
            std::thread::Builder::new()
                .name(format!("gw-put-{instance}"))
                .spawn(move || {
                    let kept = Kept {
                        info: &info,
                        events: &kept_events,
                    };
                    publish(outgoing, publishers, &instance, &counters, kept)
                })
                .context("cannot start a publishing thread")?
        };
        Ok(Bridge {
            instance: instance.clone(),
            counters,
            stop,
            reader: Some(reader),
            publisher: Some(publisher),
            commands,
            _command_queryable: command_queryable,
            _info_queryable: info_queryable,
            _events_queryable: events_queryable,
            _token: token,
        })
    }

    pub fn instance(&self) -> &InstanceName {
        &self.instance
    }

    /// What it passed on and lost, in words.
    pub fn summary(&self) -> String {
        let now = self.counters.now(self.instance.as_str());
        format!(
            "{} states read, {} published, {} lost to a full queue; {} commands accepted, {} refused",
            now.states_read,
            now.states_published,
            now.states_lost,
            now.commands_accepted,
            now.commands_refused,
        )
    }

    /// The reading thread ended: the daemon stopped publishing.
    pub fn ended(&self) -> bool {
        self.reader.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Stops reading, answers queued commands "not sent", and says why the
    /// reading ended if it ended by itself.
    pub fn stop(mut self) -> Option<String> {
        self.stop.store(true, Ordering::Relaxed);
        self.commands.shut_down();
        let ended = self.reader.take().map(JoinHandle::join);
        // The reader's end closes the queue, which ends the publisher.
        if let Some(publisher) = self.publisher.take() {
            let _ = publisher.join();
        }
        match ended {
            Some(Ok(Err(error))) => Some(usm_shm_schema::cli::error_line(error.as_ref())),
            Some(Err(_)) => Some("its reading thread panicked".to_string()),
            _ => None,
        }
    }
}

/// The instance's events, statistics and self-check, and what a recorder
/// needs besides: the controller snapshots and the command log.
struct Sources {
    events: Subscriber<ipc::Service, ModeEvent, ()>,
    stats: Subscriber<ipc::Service, StatsSample, ()>,
    doctor: Subscriber<ipc::Service, DoctorSample, ()>,
    snapshots: Subscriber<ipc::Service, ControllerSnapshot, ()>,
    commands: Subscriber<ipc::Service, CommandLogEntry, ()>,
}

impl Sources {
    fn open(connection: &Connection) -> Result<Sources> {
        let services = connection.instance().services();
        Ok(Sources {
            events: connection.subscriber::<ModeEvent>(&services.events, EVENT_HISTORY)?,
            stats: connection.subscriber::<StatsSample>(&services.stats, 2)?,
            doctor: connection.subscriber::<DoctorSample>(&services.doctor, 1)?,
            snapshots: connection
                .subscriber::<ControllerSnapshot>(&services.snapshot, SIDE_CHANNEL_BUFFER)?,
            commands: connection
                .subscriber::<CommandLogEntry>(&services.command_log, SIDE_CHANNEL_BUFFER)?,
        })
    }
}

/// The instance, subscribed to, with a first state read (a usmd publishes
/// there), and its info.
fn open(host: &str, instance: &InstanceName) -> Result<(Connection, Sources, Value)> {
    let mut connection = Connection::open(instance)?;
    connection.subscribe_state()?;
    connection.latest_state()?;
    let sources = Sources::open(&connection)?;
    let info = info_json(host, instance, &mut connection);
    Ok((connection, sources, info))
}

/// The daemon's info as JSON: its version, schema, configuration and the
/// clock offset that places its tick times in wall-clock time.
fn info_json(host: &str, instance: &InstanceName, connection: &mut Connection) -> Value {
    let info = connection
        .subscriber::<InfoSample>(&instance.services().info, 1)
        .ok()
        .and_then(|subscriber| connection.newest(&subscriber, RESPONSE_TIMEOUT).ok());
    match info {
        Some(info) => json!({
            "host": host,
            "instance": instance.as_str(),
            "daemon_version": info.daemon_version(),
            "schema_version": info.schema_version,
            "monotonic_minus_realtime_ns": info.monotonic_minus_realtime_ns,
            "config": serde_json::from_str::<Value>(&info.config_json()).unwrap_or(Value::Null),
        }),
        None => json!({
            "host": host,
            "instance": instance.as_str(),
            "daemon_version": null,
            "schema_version": usm_shm_schema::SCHEMA_VERSION,
            "monotonic_minus_realtime_ns": null,
            "config": null,
        }),
    }
}

/// Answers queries on `key` with `text` (the info: a remote recorder needs
/// it at once, not at the next repeat).
fn answer_with(session: &Session, key: String, text: String) -> Result<Queryable<()>> {
    let reply_key = key.clone();
    session
        .declare_queryable(&key)
        .callback(move |query| {
            let _ = query
                .reply(&reply_key, text.as_str())
                .encoding(Encoding::APPLICATION_JSON)
                .wait();
        })
        .wait()
        .map_err(|error| anyhow::anyhow!("cannot declare the queryable {key}: {error}"))
}

/// Reads until stopped, or until the daemon has been silent for
/// [`RESPONSE_TIMEOUT`]; never waits on the queue.
fn read(
    mut connection: Connection,
    sources: Sources,
    queue: &SyncSender<Outgoing>,
    stop: &AtomicBool,
    counters: &Counters,
    state_wanted: &AtomicBool,
) -> Result<()> {
    let instance = connection.instance().clone();
    let lost = |what: &str| format!("lost the {what} of usmd on instance '{instance}'");
    let mut samples: Vec<StateSample> = Vec::with_capacity(4096);
    let mut last_received = Instant::now();
    let mut last_repeat = Instant::now();
    let mut last_counters = Instant::now();
    let mut report: Option<DoctorReport> = None;
    let offer = |message: Outgoing| match queue.try_send(message) {
        Ok(()) => {}
        Err(TrySendError::Full(Outgoing::State(_))) => {
            counters.states_lost.fetch_add(1, Ordering::Relaxed);
        }
        Err(_) => {
            counters.others_lost.fetch_add(1, Ordering::Relaxed);
        }
    };
    // The info first: subscribers that are there get it at once.
    offer(Outgoing::Info);
    while !stop.load(Ordering::Relaxed) {
        samples.clear();
        connection.drain_state_or_silence(&mut samples, &mut last_received)?;
        counters
            .states_read
            .fetch_add(samples.len() as u64, Ordering::Relaxed);
        if state_wanted.load(Ordering::Relaxed) {
            for sample in &samples {
                offer(Outgoing::State(*sample));
            }
        }
        while let Some(event) = sources.events.receive().with_context(|| lost("events"))? {
            offer(Outgoing::Event(*event.payload()));
        }
        while let Some(stats) = sources
            .stats
            .receive()
            .with_context(|| lost("statistics"))?
        {
            offer(Outgoing::Stats(Box::new(*stats.payload())));
        }
        while let Some(doctor) = sources
            .doctor
            .receive()
            .with_context(|| lost("self-check"))?
        {
            if let Some(new_report) = doctor.payload().report() {
                offer(Outgoing::Doctor(new_report.clone()));
                report = Some(new_report);
            }
        }
        while let Some(snapshot) = sources
            .snapshots
            .receive()
            .with_context(|| lost("controller snapshots"))?
        {
            offer(Outgoing::Snapshot(Box::new(*snapshot.payload())));
        }
        while let Some(entry) = sources
            .commands
            .receive()
            .with_context(|| lost("command log"))?
        {
            offer(Outgoing::CommandLog(*entry.payload()));
        }
        if last_repeat.elapsed() >= REPEAT_EVERY {
            last_repeat = Instant::now();
            offer(Outgoing::Info);
            if let Some(report) = &report {
                offer(Outgoing::Doctor(report.clone()));
            }
        }
        if last_counters.elapsed() >= COUNTERS_EVERY {
            last_counters = Instant::now();
            offer(Outgoing::Counters);
        }
        std::thread::sleep(READ_INTERVAL);
    }
    Ok(())
}

/// The instance's publishers, one per key.
struct Publishers {
    state: Publisher<'static>,
    events: Publisher<'static>,
    stats: Publisher<'static>,
    doctor: Publisher<'static>,
    info: Publisher<'static>,
    counters: Publisher<'static>,
    snapshot: Publisher<'static>,
    command_log: Publisher<'static>,
    /// Whether anyone subscribes to the states: without, none is queued
    /// or serialised.
    state_wanted: Arc<AtomicBool>,
    _state_matching: MatchingListener<()>,
}

impl Publishers {
    fn declare(session: &Session, host: &str, instance: &str) -> Result<Publishers> {
        let declare = |topic: &str, priority: Priority| {
            let key = keys::topic(host, instance, topic);
            session
                .declare_publisher(key.clone())
                .encoding(Encoding::APPLICATION_JSON)
                // A full link drops, it never blocks the publishing thread
                // for long (zenoh's default for put, said here on purpose).
                .congestion_control(CongestionControl::Drop)
                .priority(priority)
                // Batched: at a thousand states a second, one message each
                // (express) lost samples under load in the zenoh probe of
                // the research for this gateway.
                .express(false)
                .wait()
                .map_err(|error| anyhow::anyhow!("cannot declare the publisher {key}: {error}"))
        };
        let state = declare(keys::STATE, Priority::DataHigh)?;
        let matching =
            |error| anyhow::anyhow!("cannot follow the subscribers of the states: {error}");
        let state_wanted = Arc::new(AtomicBool::new(
            state.matching_status().wait().map_err(matching)?.matching(),
        ));
        let wanted = Arc::clone(&state_wanted);
        let state_matching = state
            .matching_listener()
            .callback(move |status| wanted.store(status.matching(), Ordering::Relaxed))
            .wait()
            .map_err(matching)?;
        Ok(Publishers {
            state,
            events: declare(keys::EVENTS, Priority::DataHigh)?,
            stats: declare(keys::STATS, Priority::Data)?,
            doctor: declare(keys::DOCTOR, Priority::Data)?,
            info: declare(keys::INFO, Priority::Data)?,
            counters: declare(keys::GATEWAY, Priority::DataLow)?,
            snapshot: declare(keys::SNAPSHOT, Priority::Data)?,
            command_log: declare(keys::COMMAND_LOG, Priority::DataHigh)?,
            state_wanted,
            _state_matching: state_matching,
        })
    }
}

/// What the publishing thread keeps for queries: the info, the last events.
struct Kept<'a> {
    info: &'a Value,
    events: &'a KeptEvents,
}

/// Puts what the reader queued until the queue closes.
fn publish(
    outgoing: Receiver<Outgoing>,
    publishers: Publishers,
    instance: &InstanceName,
    counters: &Counters,
    kept: Kept,
) {
    let mut json = Vec::with_capacity(4096);
    for message in outgoing {
        match message {
            Outgoing::State(sample) => {
                if put_json(&publishers.state, &mut json, &sample, counters) {
                    counters.states_published.fetch_add(1, Ordering::Relaxed);
                }
            }
            Outgoing::Event(event) => {
                // Kept first: a client that subscribes and then asks for
                // the kept ones cannot miss it between the two.
                let value = event_json(&event);
                kept.events.keep(value.clone());
                put_json(&publishers.events, &mut json, &value, counters);
            }
            Outgoing::Stats(stats) => {
                let value = stats_json(instance.as_str(), &stats, None);
                put_json(&publishers.stats, &mut json, &value, counters);
            }
            Outgoing::Snapshot(snapshot) => {
                put_json(&publishers.snapshot, &mut json, &*snapshot, counters);
            }
            Outgoing::CommandLog(entry) => {
                put_json(&publishers.command_log, &mut json, &entry, counters);
            }
            Outgoing::Doctor(report) => {
                put_json(&publishers.doctor, &mut json, &report, counters);
            }
            Outgoing::Info => {
                put_json(&publishers.info, &mut json, kept.info, counters);
            }
            Outgoing::Counters => {
                let now = counters.now(instance.as_str());
                put_json(&publishers.counters, &mut json, &now, counters);
            }
        }
    }
}

/// `value` as JSON through `json` onto `publisher`; a failure is counted.
fn put_json<T: serde::Serialize>(
    publisher: &Publisher<'static>,
    json: &mut Vec<u8>,
    value: &T,
    counters: &Counters,
) -> bool {
    json.clear();
    let put = serde_json::to_writer(&mut *json, value).is_ok()
        && publisher.put(json.as_slice()).wait().is_ok();
    if !put {
        counters.put_errors.fetch_add(1, Ordering::Relaxed);
    }
    put
}
