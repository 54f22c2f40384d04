//! Publishes what the loop hands over, from the daemon's main thread: the
//! state sample of every tick (`usm/<instance>/state`), the controller
//! snapshot and the timing statistics of every second (`…/snapshot`,
//! `…/stats`), and once the daemon's description and real-time self-check
//! (`…/info`, `…/doctor`, kept as history). Publishing never blocks:
//! subscribers' buffers overwrite their oldest entry when full.

use iceoryx2::node::Node;
use iceoryx2::prelude::ipc;
use thiserror::Error;
use usm_shm_schema::{
    DoctorSample, FaultCode, InfoSample, InstanceName, ModeEvent, StateSample, StatsSample,
};

use usm_shm_schema::channel::{ChannelCreateError, NodeCreateError, PublishedChannels};

use super::command_server::CommandCounters;

use crate::runner::StateQueueReceiver;

#[derive(Debug, Error)]
pub enum TelemetryError {
    #[error(transparent)]
    Node(#[from] NodeCreateError),
    #[error(transparent)]
    Channel(#[from] ChannelCreateError),
}

pub struct TelemetryPublisher {
    channels: PublishedChannels,
    /// The newest statistics handed over by the loop.
    pub latest_stats: Option<StatsSample>,
    /// The newest state sample published: what clients can have seen.
    pub latest_state: Option<StateSample>,
    /// The command server's counters, written into each statistics sample.
    pub command_counts: CommandCounters,
    /// Mode and fault of the last sample, to log every transition once.
    last_mode_fault: Option<(u32, u32)>,
    /// The gains of the last snapshot, to see a `usmctl set` in the next.
    last_gains: Option<usm_control::LiveSettings>,
    /// Streams that had run dry at the last sample.
    /// Homing attempts finished, as the last sample said.
    last_homing_attempts: Option<u32>,
    last_dry_count: Option<u32>,
    /// Law of the last sample: a switch to the fallback is logged.
    last_law: Option<u32>,
    _node: Node<ipc::Service>,
    /// Samples that could not be loaned or sent.
    pub send_failures: u64,
    pub sent: u64,
}

impl TelemetryPublisher {
    /// Creates the services; fails if another daemon already has the instance.
    pub fn create(instance: &InstanceName) -> Result<TelemetryPublisher, TelemetryError> {
        let node = super::create_node(instance, "telemetry")?;
        Ok(TelemetryPublisher {
            channels: PublishedChannels::create(&node, instance)?,
            latest_stats: None,
            latest_state: None,
            command_counts: CommandCounters::default(),
            last_mode_fault: None,
            last_gains: None,
            last_dry_count: None,
            last_homing_attempts: None,
            last_law: None,
            _node: node,
            send_failures: 0,
            sent: 0,
        })
    }

    /// Publishes the daemon's description; later subscribers get it from history.
    pub fn publish_info(&mut self, info: InfoSample) {
        if !self.channels.info.send(info) {
            self.send_failures += 1;
        }
    }

    /// Logs and publishes a streamed trajectory running dry.
    fn log_dry_stream(&mut self, sample: &StateSample) {
        let before = self.last_dry_count.replace(sample.stream_dry_count);
        if before.is_none_or(|count| count >= sample.stream_dry_count) {
            return;
        }
        let event = ModeEvent::at(sample, sample.mode, usm_shm_schema::events::STREAM_RAN_DRY);
        tracing::warn!("{}", event.describe());
        if !self.channels.events.send(event) {
            self.send_failures += 1;
        }
    }

    /// Logs and publishes the end of a homing attempt: referenced, or the
    /// reason it failed.
    fn log_homing(&mut self, sample: &StateSample) {
        let before = self.last_homing_attempts.replace(sample.homing_attempts);
        if before.is_none_or(|attempts| attempts == sample.homing_attempts) {
            return;
        }
        use usm_shm_schema::events::{HOMED, HOMING_FAILED};
        let mut event;
        if sample.is_referenced() {
            event = ModeEvent::at(sample, sample.mode, HOMED);
            tracing::info!("{}", event.describe());
        } else {
            event = ModeEvent::at(sample, sample.mode, HOMING_FAILED);
            event.detail = sample.homing_failure;
            tracing::warn!("{}", event.describe());
        }
        if !self.channels.events.send(event) {
            self.send_failures += 1;
        }
    }

    /// Logs and publishes a change of mode or fault, with the fault's words.
    fn log_transition(&mut self, sample: &StateSample) {
        self.log_dry_stream(sample);
        self.log_homing(sample);
        if self
            .last_law
            .replace(sample.law)
            .is_some_and(|law| law != sample.law)
            && sample.law == usm_shm_schema::LawCode::Fallback.code()
        {
            tracing::error!(
                "the estimator failed (θ or P not finite) at tick {}: a fixed-gain law drives until the next `usmctl disable` / `enable`",
                sample.tick
            );
        }
        let now = (sample.mode, sample.fault_code);
        let Some(before) = self.last_mode_fault.replace(now) else {
            return;
        };
        if before == now {
            return;
        }
        let event = ModeEvent::at(sample, before.0, 0);
        if sample.fault() == Some(FaultCode::None) {
            tracing::info!("mode {}", event.describe());
        } else {
            tracing::error!(
                "FAULT, drive off until `usmctl reset`: {}",
                event.describe()
            );
        }
        if !self.channels.events.send(event) {
            self.send_failures += 1;
        }
    }

    /// Logs and publishes a change of the gains (`usmctl set`), which the
    /// loop shows by a snapshot after the tick that applied it.
    fn log_retune(&mut self, snapshot: &usm_shm_schema::ControllerSnapshot) {
        let gains = usm_recording::snapshot::live_settings(snapshot);
        let Some(before) = self.last_gains.replace(gains) else {
            return;
        };
        if before == gains {
            return;
        }
        let latest = self.latest_state.unwrap_or_default();
        let mut event = ModeEvent::at(
            &latest,
            latest.mode,
            usm_shm_schema::events::PARAMETERS_CHANGED,
        );
        event.tick = snapshot.tick;
        tracing::info!(
            "{}: kp {} λ {} ρ {} φ* {}° limit {}° law {} dead-zone learning {} feed-forward {}",
            event.describe(),
            gains.kp,
            gains.lambda,
            gains.forgetting,
            gains.phase_bias_deg,
            gains.phase_limit_deg,
            gains.law.name(),
            gains.dead_zone_learning,
            gains.feedforward
        );
        if !self.channels.events.send(event) {
            self.send_failures += 1;
        }
    }

    /// Publishes the start-up self-check; later subscribers get it from history.
    pub fn publish_doctor(&mut self, doctor: DoctorSample) {
        if !self.channels.doctor.send(doctor) {
            self.send_failures += 1;
        }
    }

    /// Publishes everything the loop has queued; returns how many samples.
    pub fn publish_pending(&mut self, queue: &mut StateQueueReceiver) -> usize {
        let mut count = 0;
        while let Ok(sample) = queue.samples.pop() {
            self.publish(&sample);
            count += 1;
        }
        while let Ok(snapshot) = queue.snapshots.pop() {
            self.log_retune(&snapshot);
            if !self.channels.snapshot.send(snapshot) {
                self.send_failures += 1;
            }
        }
        while let Ok(mut stats) = queue.stats.pop() {
            stats.commands_accepted = self.command_counts.accepted;
            stats.commands_rejected = self.command_counts.rejected;
            stats.commands_superseded = self.command_counts.superseded;
            stats.commands_abandoned = self.command_counts.abandoned;
            if !self.channels.stats.send(stats) {
                self.send_failures += 1;
            }
            self.latest_stats = Some(stats);
        }
        // Hands the kept samples to subscribers that joined since.
        self.channels.update_connections();
        count
    }

    pub fn publish(&mut self, sample: &StateSample) {
        self.log_transition(sample);
        self.latest_state = Some(*sample);
        if self.channels.state.send(*sample) {
            self.sent += 1;
        } else {
            self.send_failures += 1;
        }
    }
}
