//! Answers command requests on an ordinary thread: validates each one, hands
//! the accepted ones to the loop through the lock-free queue, replies
//! accepted (with the command id) or rejected (with a reason code), and
//! logs each request with its reply on `usm/<instance>/command-log`.
//!
//! Setpoints that arrive together are merged before they reach the loop:
//! the newest absolute target wins and relative moves add up, so a client
//! that floods setpoints costs the loop one command per pass, never a full
//! queue; the superseded ones are counted. A command is accepted only when
//! the queue has room for it, so "accepted" means handed to the loop.

use iceoryx2::node::Node;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::ipc;
use iceoryx2::service::builder::request_response::RequestResponseCreateError;
use iceoryx2::service::port_factory::request_response::PortFactory;
use thiserror::Error;
use usm_shm_schema::services::{COMMAND_MAX_CLIENTS, SIDE_CHANNEL_BUFFER};
use usm_shm_schema::{
    CommandKind, CommandLogEntry, CommandReply, CommandRequest, InstanceName, Mode, RejectReason,
    ServiceNames, StateSample,
};

use crate::commands::{AxisView, CommandRules};
use crate::loop_body::LoopCommand;
use crate::points::QueuedPoint;
use crate::rt::MonotonicClock;
use crate::tuning::Tuning;
use iceoryx2::port::subscriber::Subscriber;
use usm_shm_schema::channel::{Channel, ChannelCreateError, NodeCreateError};
use usm_shm_schema::parameters::{ParameterReply, ParameterRequest};
use usm_shm_schema::trajectory::{TRAJECTORY_BUFFER, TrajectoryPoint};

mod stream;
mod tune;

#[derive(Debug, Error)]
pub enum CommandServerError {
    #[error(transparent)]
    Node(#[from] NodeCreateError),
    #[error("instance '{0}' is already served by another running usmd")]
    AlreadyRunning(String),
    #[error("'{0}' is not a valid iceoryx2 service name")]
    BadName(String),
    #[error("cannot create the command service '{service}'")]
    Service {
        service: String,
        #[source]
        cause: RequestResponseCreateError,
    },
    #[error("cannot create the command server")]
    Server(#[source] iceoryx2::service::port_factory::server::ServerCreateError),
    #[error(transparent)]
    Log(#[from] ChannelCreateError),
    #[error("cannot create the trajectory service '{service}'")]
    Stream {
        service: String,
        #[source]
        cause: iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError,
    },
    #[error("cannot subscribe to the trajectory service")]
    StreamSubscriber(#[source] iceoryx2::port::subscriber::SubscriberCreateError),
    #[error("the command server failed to receive")]
    Receive(#[source] iceoryx2::port::ReceiveError),
}

/// At most one line a second about abandoned requests.
const ABANDONED_LOG_INTERVAL: std::time::Duration = std::time::Duration::from_secs(1);

/// Counters of what the server did, for the shutdown log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandCounters {
    pub accepted: u64,
    pub rejected: u64,
    pub reply_failures: u64,
    /// Requests whose client had stopped waiting before the server read
    /// them (it was told "not responding"): not carried out.
    pub abandoned: u64,
    /// Accepted setpoints replaced by a newer one before the loop took them.
    pub superseded: u64,
}

/// The loop as one state sample shows it: mode, target and the newest
/// command applied all come from the same tick, so they agree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopView {
    pub mode: Mode,
    pub setpoint_counts: i64,
    pub last_command_id: u64,
    pub axis: AxisView,
}

impl LoopView {
    pub fn from_sample(sample: &StateSample) -> LoopView {
        LoopView {
            // A mode this build does not know is not one to move in.
            mode: sample.mode().unwrap_or(Mode::Fault),
            setpoint_counts: sample.setpoint_counts,
            last_command_id: sample.last_command_id,
            axis: AxisView::from_sample(sample),
        }
    }
}

/// A setpoint with the target it leads to once the loop has applied it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Setpoint {
    command: LoopCommand,
    target_counts: i64,
}

/// Decides each request and hands the accepted ones to the loop's queue;
/// no IPC, so that it can be driven directly in tests.
///
/// The target a relative move adds to is the one the loop will hold once
/// it has applied everything handed to it: the merged setpoint of this
/// pass, else the last setpoint handed over while no sample shows it
/// applied yet, else the loop's own setpoint in the newest sample.
pub struct CommandDispatcher {
    to_loop: rtrb::Producer<LoopCommand>,
    rules: CommandRules,
    next_id: u64,
    loop_view: LoopView,
    /// The merged setpoint of this pass, not yet handed to the loop. While
    /// there is one, one slot of the queue is kept for it: nothing else
    /// pushes before it does.
    pending_setpoint: Option<Setpoint>,
    /// The last setpoint handed to the loop.
    handed_setpoint: Option<Setpoint>,
    /// The id of the last enable, disable or reset handed to the loop
    /// (0: none yet). Until the loop has applied it, neither the mode nor
    /// the target a setpoint would start from is known here.
    handed_mode_change_id: u64,
    /// What `usmctl set` may change, as last handed to the loop.
    tuning: Tuning,
    /// The loop's period, for the on-target settling time.
    period_ns: u64,
    /// The streamed trajectory being relayed, and the loop's queue for its points.
    stream: Option<stream::ActiveStream>,
    to_points: Option<rtrb::Producer<QueuedPoint>>,
    pub counters: CommandCounters,
}

impl CommandDispatcher {
    /// `loop_view` is the loop as it starts (its first sample replaces it).
    pub fn new(
        to_loop: rtrb::Producer<LoopCommand>,
        rules: CommandRules,
        loop_view: LoopView,
    ) -> CommandDispatcher {
        CommandDispatcher {
            to_loop,
            rules,
            next_id: 1,
            loop_view,
            pending_setpoint: None,
            handed_setpoint: None,
            handed_mode_change_id: 0,
            tuning: Tuning {
                controller: usm_control::ControllerConfig::default(),
                motion: crate::motion_config::MotionConfig::default(),
            },
            period_ns: crate::config::DEFAULT_PERIOD_NS,
            stream: None,
            to_points: None,
            counters: CommandCounters::default(),
        }
    }

    /// The queue a streamed trajectory's points go to the loop in.
    pub fn with_points(self, to_points: rtrb::Producer<QueuedPoint>) -> CommandDispatcher {
        CommandDispatcher {
            to_points: Some(to_points),
            ..self
        }
    }

    /// The settings `usmctl set` starts from, at the loop's period.
    pub fn with_tuning(self, tuning: Tuning, period_ns: u64) -> CommandDispatcher {
        CommandDispatcher {
            tuning,
            period_ns,
            ..self
        }
    }

    /// Takes in the newest state sample the loop handed out.
    pub fn observe(&mut self, view: LoopView) {
        self.loop_view = view;
    }

    /// The target the loop will hold once it has applied all setpoints
    /// accepted so far.
    fn target_after_handed_counts(&self) -> i64 {
        if let Some(pending) = self.pending_setpoint {
            return pending.target_counts;
        }
        match self.handed_setpoint {
            Some(handed) if handed.command.id() > self.loop_view.last_command_id => {
                handed.target_counts
            }
            _ => self.loop_view.setpoint_counts,
        }
    }

    fn mode_change_in_flight(&self) -> bool {
        self.handed_mode_change_id > self.loop_view.last_command_id
    }

    /// Decides one request and counts the reply.
    pub fn answer(&mut self, request: &CommandRequest) -> CommandReply {
        let reply = self.decide(request);
        if reply.is_accepted() {
            self.counters.accepted += 1;
        } else {
            self.counters.rejected += 1;
        }
        reply
    }

    fn decide(&mut self, request: &CommandRequest) -> CommandReply {
        // The loop may be about to drop setpoints (disable) or to restart
        // its target from the rotor (enable): neither the mode a setpoint
        // is judged in nor where it starts is known until it has.
        let setpoint = matches!(
            CommandKind::from_code(request.kind),
            Some(
                CommandKind::SetpointAbsolute
                    | CommandKind::SetpointRelative
                    | CommandKind::MoveAbsolute
                    | CommandKind::MoveRelative
                    | CommandKind::Stop
                    | CommandKind::Track
                    | CommandKind::TrackStream
                    | CommandKind::Home
            )
        );
        if setpoint && self.mode_change_in_flight() {
            return CommandReply::rejected(RejectReason::Busy);
        }
        let id = self.next_id;
        let start_counts = self.target_after_handed_counts();
        let command = match self.rules.validate_on(
            request,
            self.loop_view.mode,
            start_counts,
            &self.loop_view.axis,
            id,
        ) {
            Ok(command) => command,
            Err(refusal) => return refusal.reply(),
        };
        match command {
            LoopCommand::SetpointAbsolute { .. } | LoopCommand::SetpointRelative { .. } => {
                // A pending setpoint has its slot kept; a new one needs a
                // free slot, which stays free: only this thread pushes.
                if self.pending_setpoint.is_none() && self.to_loop.is_full() {
                    return CommandReply::rejected(RejectReason::Busy);
                }
                // Clamped as the loop clamps (a no-op for a validated target).
                let target_counts = match command {
                    LoopCommand::SetpointRelative { delta_counts, .. } => self
                        .rules
                        .limit_counts(start_counts.saturating_add(delta_counts)),
                    LoopCommand::SetpointAbsolute { counts, .. } => self.rules.limit_counts(counts),
                    _ => start_counts,
                };
                self.merge_setpoint(command, target_counts);
                self.next_id += 1;
                CommandReply::accepted(id, target_counts)
            }
            command => {
                // Order matters across kinds: a setpoint before a disable goes first.
                self.flush_setpoint();
                if self.to_loop.push(command).is_err() {
                    return CommandReply::rejected(RejectReason::Busy);
                }
                self.next_id += 1;
                match command {
                    LoopCommand::Snapshot { .. } => CommandReply::accepted(id, 0),
                    // Not merged: each move is a profile of its own.
                    LoopCommand::Move { target_counts, .. } => {
                        self.handed_setpoint = Some(Setpoint {
                            command,
                            target_counts,
                        });
                        CommandReply::accepted(id, target_counts)
                    }
                    // A wave's centre is known, where it ends is the loop's
                    // to find (a stop, or the end of its last cycle).
                    LoopCommand::Track { wave, .. } => {
                        self.handed_mode_change_id = id;
                        CommandReply::accepted(id, wave.center_counts.round() as i64)
                    }
                    // Its points are checked as they come (`stream.rs`).
                    LoopCommand::TrackStream {
                        stream_id, first, ..
                    } => {
                        self.handed_mode_change_id = id;
                        self.stream = Some(stream::ActiveStream::start(
                            stream_id,
                            first.position_counts,
                        ));
                        CommandReply::accepted(id, first.position_counts.round() as i64)
                    }
                    // Where a stop rests, or the target after an enable or
                    // reset, is the loop's to find: until it has, what a
                    // relative move adds to is not known here.
                    _ => {
                        self.handed_mode_change_id = id;
                        CommandReply::accepted(id, 0)
                    }
                }
            }
        }
    }

    /// Merges a setpoint into the pending one: relative moves add up, and
    /// anything else becomes the absolute target they lead to. The id is
    /// the newest, which is what the loop then reports as applied.
    fn merge_setpoint(&mut self, command: LoopCommand, target_counts: i64) {
        let merged = match (self.pending_setpoint.map(|p| p.command), command) {
            (None, command) => command,
            (
                Some(LoopCommand::SetpointRelative {
                    delta_counts: before,
                    ..
                }),
                LoopCommand::SetpointRelative { id, delta_counts },
            ) => LoopCommand::SetpointRelative {
                id,
                delta_counts: before.saturating_add(delta_counts),
            },
            (Some(_), command) => LoopCommand::SetpointAbsolute {
                id: command.id(),
                counts: target_counts,
            },
        };
        if self.pending_setpoint.is_some() {
            self.counters.superseded += 1;
        }
        self.pending_setpoint = Some(Setpoint {
            command: merged,
            target_counts,
        });
    }

    /// Hands the merged setpoint to the loop, if there is one: the end of a pass.
    pub fn flush_setpoint(&mut self) {
        if let Some(setpoint) = self.pending_setpoint.take() {
            // Its slot was kept free when it was accepted.
            if self.to_loop.push(setpoint.command).is_err() {
                tracing::error!(
                    "the command queue to the loop refused setpoint {} although a slot was kept for it",
                    setpoint.command.id()
                );
                return;
            }
            self.handed_setpoint = Some(setpoint);
        }
    }
}

pub struct CommandServer {
    server: Server<ipc::Service, CommandRequest, (), CommandReply, ()>,
    _service: PortFactory<ipc::Service, CommandRequest, (), CommandReply, ()>,
    parameters: Server<ipc::Service, ParameterRequest, (), ParameterReply, ()>,
    _parameters_service: PortFactory<ipc::Service, ParameterRequest, (), ParameterReply, ()>,
    trajectory: Subscriber<ipc::Service, TrajectoryPoint, ()>,
    _trajectory_service: iceoryx2::service::port_factory::publish_subscribe::PortFactory<
        ipc::Service,
        TrajectoryPoint,
        (),
    >,
    _node: Node<ipc::Service>,
    log: Channel<CommandLogEntry>,
    dispatcher: CommandDispatcher,
    /// When abandoned requests were last logged, and the count then.
    abandoned_logged: Option<std::time::Instant>,
    abandoned_at_log: u64,
}

impl CommandServer {
    pub fn create(
        instance: &InstanceName,
        to_loop: rtrb::Producer<LoopCommand>,
        loop_view: LoopView,
        (rules, tuning, period_ns): (CommandRules, Tuning, u64),
        to_points: rtrb::Producer<QueuedPoint>,
    ) -> Result<CommandServer, CommandServerError> {
        let node = super::create_node(instance, "commands")?;
        let service_name = instance.services().command;
        let name = ServiceNames::service_name(&service_name)
            .ok_or_else(|| CommandServerError::BadName(service_name.clone()))?;
        let service = node
            .service_builder(&name)
            .request_response::<CommandRequest, CommandReply>()
            .max_servers(1)
            .max_clients(COMMAND_MAX_CLIENTS)
            .max_active_requests_per_client(4)
            .max_response_buffer_size(2)
            .enable_safe_overflow_for_requests(true)
            .enable_safe_overflow_for_responses(true)
            .create()
            .map_err(|cause| match cause {
                RequestResponseCreateError::AlreadyExists => {
                    CommandServerError::AlreadyRunning(instance.to_string())
                }
                cause => CommandServerError::Service {
                    service: service_name.clone(),
                    cause,
                },
            })?;
        let server = service
            .server_builder()
            .create()
            .map_err(CommandServerError::Server)?;
        let parameters_name = instance.services().parameters;
        let name = ServiceNames::service_name(&parameters_name)
            .ok_or_else(|| CommandServerError::BadName(parameters_name.clone()))?;
        let parameters_service = node
            .service_builder(&name)
            .request_response::<ParameterRequest, ParameterReply>()
            .max_servers(1)
            .max_clients(COMMAND_MAX_CLIENTS)
            .max_active_requests_per_client(2)
            .max_response_buffer_size(2)
            .enable_safe_overflow_for_requests(true)
            .enable_safe_overflow_for_responses(true)
            .create()
            .map_err(|cause| CommandServerError::Service {
                service: parameters_name.clone(),
                cause,
            })?;
        let parameters = parameters_service
            .server_builder()
            .create()
            .map_err(CommandServerError::Server)?;
        let trajectory_name = instance.services().trajectory;
        let name = ServiceNames::service_name(&trajectory_name)
            .ok_or_else(|| CommandServerError::BadName(trajectory_name.clone()))?;
        let trajectory_service = node
            .service_builder(&name)
            .publish_subscribe::<TrajectoryPoint>()
            .max_publishers(COMMAND_MAX_CLIENTS)
            .subscriber_max_buffer_size(TRAJECTORY_BUFFER)
            .history_size(0)
            .enable_safe_overflow(false)
            .create()
            .map_err(|cause| CommandServerError::Stream {
                service: trajectory_name.clone(),
                cause,
            })?;
        let trajectory = trajectory_service
            .subscriber_builder()
            .buffer_size(TRAJECTORY_BUFFER)
            .create()
            .map_err(CommandServerError::StreamSubscriber)?;
        let log = Channel::create(
            &node,
            instance,
            &instance.services().command_log,
            SIDE_CHANNEL_BUFFER,
            0,
        )?;
        Ok(CommandServer {
            log,
            server,
            _service: service,
            parameters,
            _parameters_service: parameters_service,
            trajectory,
            _trajectory_service: trajectory_service,
            _node: node,
            dispatcher: CommandDispatcher::new(to_loop, rules, loop_view)
                .with_tuning(tuning, period_ns)
                .with_points(to_points),
            abandoned_logged: None,
            abandoned_at_log: 0,
        })
    }

    pub fn counters(&self) -> CommandCounters {
        self.dispatcher.counters
    }

    /// Takes in the newest state sample the main thread has passed on, so
    /// that what a client has seen of the loop the server has seen too.
    pub fn observe_loop(&mut self, sample: &StateSample) {
        self.dispatcher.observe(LoopView::from_sample(sample));
    }

    /// Counts a request whose client stopped waiting; the first is logged,
    /// then at most one line a second says how many more. `describe` names
    /// the request (only when a line is due).
    fn abandoned(&mut self, describe: impl FnOnce() -> String) {
        let counters = &mut self.dispatcher.counters;
        counters.abandoned += 1;
        let due = self
            .abandoned_logged
            .is_none_or(|logged| logged.elapsed() >= ABANDONED_LOG_INTERVAL);
        if !due {
            return;
        }
        let since = counters.abandoned - self.abandoned_at_log;
        tracing::warn!(
            "{since} command(s) whose client had stopped waiting for the answer were not carried out (the last: {})",
            describe()
        );
        self.abandoned_logged = Some(std::time::Instant::now());
        self.abandoned_at_log = counters.abandoned;
    }

    /// Answers every request waiting now; returns how many there were.
    pub fn serve_pending(&mut self) -> Result<usize, CommandServerError> {
        let mut served = 0;
        while let Some(request) = self.server.receive().map_err(CommandServerError::Receive)? {
            served += 1;
            // The client timed out (this thread was held up past its
            // RESPONSE_TIMEOUT) and told its user the command failed: it
            // must not move the axis now, seconds later.
            if !request.is_connected() {
                let payload = *request.payload();
                self.abandoned(|| {
                    let kind = CommandKind::from_code(payload.kind).map_or_else(
                        || format!("kind {}", payload.kind),
                        |kind| format!("{kind:?}"),
                    );
                    format!("{kind} {}", payload.value)
                });
                continue;
            }
            let reply = self.dispatcher.answer(request.payload());
            // Recorders subscribe to this; nobody listening is not an error.
            let _ = self.log.send(CommandLogEntry {
                answered_ns: MonotonicClock::now(),
                request: *request.payload(),
                reply,
            });
            // A client that died mid-request cannot be answered; that is its loss, not ours.
            if request.send_copy(reply).is_err() {
                self.dispatcher.counters.reply_failures += 1;
            }
        }
        while let Some(request) = self
            .parameters
            .receive()
            .map_err(CommandServerError::Receive)?
        {
            served += 1;
            // A `usmctl set` that timed out is not applied later either.
            if !request.is_connected() {
                let payload = *request.payload();
                self.abandoned(|| format!("set {}", payload.text()));
                continue;
            }
            let reply = self.dispatcher.tune(request.payload());
            if !reply.is_accepted() {
                self.dispatcher.counters.rejected += 1;
            }
            if request.send_copy(reply).is_err() {
                self.dispatcher.counters.reply_failures += 1;
            }
        }
        while self.dispatcher.points_have_room() {
            let Some(point) = self
                .trajectory
                .receive()
                .map_err(CommandServerError::Receive)?
            else {
                break;
            };
            if let Err(problem) = self.dispatcher.relay_point(point.payload()) {
                tracing::warn!(
                    "streamed trajectory {}: {problem}; the loop holds the last good point",
                    point.payload().stream_id
                );
            }
        }
        self.dispatcher.flush_setpoint();
        Ok(served)
    }
}

#[cfg(test)]
mod tests {
    use usm_shm_schema::PositionUnit;

    use super::*;
    use crate::motion_config::MotionConfig;
    use crate::supervisor::SupervisorConfig;

    const LIMIT_COUNTS: i64 = 1000;

    /// A dispatcher on a queue of `capacity` that nobody empties, the loop
    /// enabled at `setpoint_counts` with no command applied yet.
    fn dispatcher(
        capacity: usize,
        setpoint_counts: i64,
    ) -> (CommandDispatcher, rtrb::Consumer<LoopCommand>) {
        let (to_loop, from_server) = rtrb::RingBuffer::new(capacity);
        let rules = CommandRules::new(
            10_000,
            &SupervisorConfig {
                min_position_counts: -LIMIT_COUNTS,
                max_position_counts: LIMIT_COUNTS,
                ..SupervisorConfig::default()
            },
            &MotionConfig::default(),
        );
        let view = LoopView {
            mode: Mode::Enabled,
            setpoint_counts,
            last_command_id: 0,
            axis: AxisView::default(),
        };
        (CommandDispatcher::new(to_loop, rules, view), from_server)
    }

    fn to(counts: i64) -> CommandRequest {
        CommandRequest::new(
            CommandKind::SetpointAbsolute,
            counts as f64,
            PositionUnit::Counts,
        )
    }

    fn by(counts: i64) -> CommandRequest {
        CommandRequest::new(
            CommandKind::SetpointRelative,
            counts as f64,
            PositionUnit::Counts,
        )
    }

    /// The accepted reply's target; panics, naming the reason, on a refusal.
    fn target_of(reply: CommandReply) -> i64 {
        assert!(reply.is_accepted(), "{}", reply.reason_words());
        reply.target_counts
    }

    fn drain(queue: &mut rtrb::Consumer<LoopCommand>) -> Vec<LoopCommand> {
        std::iter::from_fn(|| queue.pop().ok()).collect()
    }

    #[test]
    fn relative_moves_reply_the_target_they_lead_to() {
        let (mut server, mut queue) = dispatcher(64, 100);
        // Several in one pass add up, on top of the loop's setpoint.
        assert_eq!(target_of(server.answer(&by(10))), 110);
        assert_eq!(target_of(server.answer(&by(10))), 120);
        server.flush_setpoint();
        assert_eq!(
            drain(&mut queue),
            vec![LoopCommand::SetpointRelative {
                id: 2,
                delta_counts: 20
            }]
        );
        // The next pass, before any sample shows it applied: from 120, not 100.
        assert_eq!(target_of(server.answer(&by(5))), 125);
        server.flush_setpoint();
        // Right after an absolute move, before the loop has taken it.
        assert_eq!(target_of(server.answer(&to(500))), 500);
        server.flush_setpoint();
        assert_eq!(target_of(server.answer(&by(-50))), 450);
        server.flush_setpoint();
        assert_eq!(
            drain(&mut queue),
            vec![
                LoopCommand::SetpointRelative {
                    id: 3,
                    delta_counts: 5
                },
                LoopCommand::SetpointAbsolute { id: 4, counts: 500 },
                LoopCommand::SetpointRelative {
                    id: 5,
                    delta_counts: -50
                },
            ]
        );
        // A sample from before the last one was applied changes nothing ...
        server.observe(LoopView {
            mode: Mode::Enabled,
            setpoint_counts: 500,
            last_command_id: 4,
            axis: AxisView::default(),
        });
        assert_eq!(target_of(server.answer(&by(1))), 451);
        server.flush_setpoint();
        // ... one that shows everything applied is the loop's word.
        server.observe(LoopView {
            mode: Mode::Enabled,
            setpoint_counts: 300,
            last_command_id: 6,
            axis: AxisView::default(),
        });
        assert_eq!(target_of(server.answer(&by(1))), 301);
        assert_eq!(server.counters.superseded, 1);
        assert_eq!(server.counters.accepted, 7);
    }

    #[test]
    fn the_soft_limits_count_from_the_target_in_flight() {
        let (mut server, _queue) = dispatcher(64, 0);
        assert_eq!(target_of(server.answer(&to(900))), 900);
        server.flush_setpoint();
        // The loop still shows 0, but will be at 900: +200 crosses the limit.
        assert_eq!(
            server.answer(&by(200)),
            CommandReply::outside_limits(LIMIT_COUNTS)
        );
        assert_eq!(target_of(server.answer(&by(100))), LIMIT_COUNTS);
        assert_eq!(
            server.answer(&by(1)),
            CommandReply::outside_limits(LIMIT_COUNTS)
        );
    }

    #[test]
    fn a_full_queue_refuses_rather_than_accepts_and_drops() {
        let (mut server, mut queue) = dispatcher(2, 0);
        assert!(server.answer(&CommandRequest::snapshot()).is_accepted());
        assert!(server.answer(&CommandRequest::snapshot()).is_accepted());
        // No slot left for a setpoint: refused now, in words.
        let reply = server.answer(&to(10));
        assert_eq!(reply, CommandReply::rejected(RejectReason::Busy));
        assert!(reply.reason_words().contains("try again"), "{reply:?}");
        server.flush_setpoint();
        assert_eq!(server.counters.superseded, 0);
        assert_eq!(server.counters.rejected, 1);
        assert_eq!(drain(&mut queue).len(), 2);

        // One slot: the first setpoint takes it, the next ones merge into
        // it (superseded), and a snapshot behind them finds no room.
        assert!(server.answer(&CommandRequest::snapshot()).is_accepted());
        assert_eq!(target_of(server.answer(&to(10))), 10);
        assert_eq!(target_of(server.answer(&to(20))), 20);
        assert_eq!(
            server.answer(&CommandRequest::snapshot()),
            CommandReply::rejected(RejectReason::Busy)
        );
        server.flush_setpoint();
        assert_eq!(server.counters.superseded, 1);
        let handed = drain(&mut queue);
        assert_eq!(handed.len(), 2, "{handed:?}");
        assert_eq!(
            handed[1],
            LoopCommand::SetpointAbsolute { id: 5, counts: 20 }
        );
        // Every accepted command reached the queue.
        assert_eq!(server.counters.accepted, 5);
        assert_eq!(server.counters.rejected, 2);
    }

    #[test]
    fn setpoints_wait_for_a_mode_change_the_loop_has_not_applied() {
        let (mut server, _queue) = dispatcher(64, 0);
        assert!(server.answer(&CommandRequest::disable()).is_accepted());
        assert_eq!(
            server.answer(&by(10)),
            CommandReply::rejected(RejectReason::Busy)
        );
        server.observe(LoopView {
            mode: Mode::Disabled,
            setpoint_counts: 0,
            last_command_id: 1,
            axis: AxisView::default(),
        });
        assert_eq!(
            server.answer(&by(10)),
            CommandReply::rejected(RejectReason::DriveDisabled)
        );
        assert!(server.answer(&CommandRequest::enable()).is_accepted());
        // The view still says disabled, but the enable is on its way.
        assert_eq!(
            server.answer(&by(10)),
            CommandReply::rejected(RejectReason::Busy)
        );
        // Enabled again, holding where the rotor was: that is the start.
        server.observe(LoopView {
            mode: Mode::Enabled,
            setpoint_counts: -7,
            last_command_id: 2,
            axis: AxisView::default(),
        });
        assert_eq!(target_of(server.answer(&by(10))), 3);
    }
}
