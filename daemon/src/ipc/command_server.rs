//! Answers command requests on an ordinary thread: validates each one, hands
//! the accepted ones to the loop through the lock-free queue, replies
//! accepted (with the command id) or rejected (with a reason code), and
//! logs each request with its reply on `usm/<instance>/command-log`.
//!
//! Setpoints that arrive together are merged before they reach the loop:
//! the newest absolute target wins and relative moves add up, so a client
//! that floods setpoints costs the loop one command per pass, never a full
//! queue; the superseded ones are counted.

use core::sync::atomic::Ordering;
use std::sync::Arc;

use iceoryx2::node::Node;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::ipc;
use iceoryx2::service::builder::request_response::RequestResponseCreateError;
use iceoryx2::service::port_factory::request_response::PortFactory;
use thiserror::Error;
use usm_shm_schema::services::{COMMAND_MAX_CLIENTS, SIDE_CHANNEL_BUFFER};
use usm_shm_schema::{
    CommandLogEntry, CommandReply, CommandRequest, InstanceName, Mode, RejectReason, ServiceNames,
};

use crate::commands::CommandRules;
use crate::loop_body::LoopCommand;
use crate::rt::MonotonicClock;
use crate::runner::LoopStatus;
use usm_shm_schema::channel::Channel;

#[derive(Debug, Error)]
pub enum CommandServerError {
    #[error("cannot create the iceoryx2 node for instance '{instance}': {cause:?}")]
    Node {
        instance: String,
        cause: iceoryx2::node::NodeCreationFailure,
    },
    #[error("instance '{0}' is already served by another running usmd")]
    AlreadyRunning(String),
    #[error("cannot create the command service '{service}': {cause}")]
    Service { service: String, cause: String },
    #[error("cannot create the command server: {0}")]
    Server(String),
    #[error("the command server failed to receive: {0}")]
    Receive(String),
}

/// Counters of what the server did, for the shutdown log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandCounters {
    pub accepted: u64,
    pub rejected: u64,
    pub reply_failures: u64,
    /// Accepted setpoints replaced by a newer one before the loop took them.
    pub superseded: u64,
}

pub struct CommandServer {
    server: Server<ipc::Service, CommandRequest, (), CommandReply, ()>,
    _service: PortFactory<ipc::Service, CommandRequest, (), CommandReply, ()>,
    _node: Node<ipc::Service>,
    log: Channel<CommandLogEntry>,
    to_loop: rtrb::Producer<LoopCommand>,
    status: Arc<LoopStatus>,
    rules: CommandRules,
    next_id: u64,
    /// The merged setpoint of this pass, not yet handed to the loop.
    pending_setpoint: Option<LoopCommand>,
    pub counters: CommandCounters,
}

impl CommandServer {
    pub fn create(
        instance: &InstanceName,
        to_loop: rtrb::Producer<LoopCommand>,
        status: Arc<LoopStatus>,
        rules: CommandRules,
    ) -> Result<CommandServer, CommandServerError> {
        let node =
            super::create_node(instance, "commands").map_err(|cause| CommandServerError::Node {
                instance: instance.to_string(),
                cause,
            })?;
        let service_name = instance.services().command;
        let name = ServiceNames::service_name(&service_name).ok_or_else(|| {
            CommandServerError::Service {
                service: service_name.clone(),
                cause: "not a valid iceoryx2 service name".to_string(),
            }
        })?;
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
                other => CommandServerError::Service {
                    service: service_name.clone(),
                    cause: format!("{other:?}"),
                },
            })?;
        let server = service
            .server_builder()
            .create()
            .map_err(|cause| CommandServerError::Server(format!("{cause:?}")))?;
        let log = Channel::create(
            &node,
            instance,
            &instance.services().command_log,
            SIDE_CHANNEL_BUFFER,
            0,
        )
        .map_err(|cause| CommandServerError::Server(cause.to_string()))?;
        Ok(CommandServer {
            log,
            server,
            _service: service,
            _node: node,
            to_loop,
            status,
            rules,
            next_id: 1,
            pending_setpoint: None,
            counters: CommandCounters::default(),
        })
    }

    /// Answers every request waiting now; returns how many there were.
    pub fn serve_pending(&mut self) -> Result<usize, CommandServerError> {
        let mut served = 0;
        while let Some(request) = self
            .server
            .receive()
            .map_err(|cause| CommandServerError::Receive(format!("{cause:?}")))?
        {
            served += 1;
            let reply = self.decide(request.payload());
            // Recorders subscribe to this; nobody listening is not an error.
            let _ = self.log.send(CommandLogEntry {
                answered_ns: MonotonicClock::now(),
                request: *request.payload(),
                reply,
            });
            if reply.is_accepted() {
                self.counters.accepted += 1;
            } else {
                self.counters.rejected += 1;
            }
            // A client that died mid-request cannot be answered; that is its loss, not ours.
            if request.send_copy(reply).is_err() {
                self.counters.reply_failures += 1;
            }
        }
        self.flush_setpoint();
        Ok(served)
    }

    /// Merges a setpoint into the pending one: an absolute target replaces
    /// what was pending, a relative move adds to it. The id is the newest,
    /// which is what the loop then reports as applied.
    fn merge_setpoint(&mut self, command: LoopCommand) {
        let merged = match (self.pending_setpoint, command) {
            (None, command) => command,
            (Some(_), LoopCommand::SetpointAbsolute { id, counts }) => {
                LoopCommand::SetpointAbsolute { id, counts }
            }
            (
                Some(LoopCommand::SetpointAbsolute { counts, .. }),
                LoopCommand::SetpointRelative { id, delta_counts },
            ) => LoopCommand::SetpointAbsolute {
                id,
                counts: counts.saturating_add(delta_counts),
            },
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
            (Some(_), other) => other,
        };
        if self.pending_setpoint.is_some() {
            self.counters.superseded += 1;
        }
        self.pending_setpoint = Some(merged);
    }

    /// Hands the merged setpoint to the loop, if there is one.
    fn flush_setpoint(&mut self) {
        if let Some(command) = self.pending_setpoint.take() {
            // The queue holds 64 commands and the loop empties it every
            // tick; full means the loop has stopped, which the watchdog reports.
            if self.to_loop.push(command).is_err() {
                self.counters.superseded += 1;
            }
        }
    }

    fn decide(&mut self, request: &CommandRequest) -> CommandReply {
        let mode = Mode::from_code(self.status.mode.load(Ordering::Relaxed)).unwrap_or(Mode::Fault);
        let id = self.next_id;
        let setpoint = self.status.setpoint_counts.load(Ordering::Relaxed);
        let setpoint = match self.pending_setpoint {
            Some(LoopCommand::SetpointAbsolute { counts, .. }) => counts,
            Some(LoopCommand::SetpointRelative { delta_counts, .. }) => {
                setpoint.saturating_add(delta_counts)
            }
            _ => setpoint,
        };
        match self.rules.validate(request, mode, setpoint, id) {
            Ok(
                command @ (LoopCommand::SetpointAbsolute { .. }
                | LoopCommand::SetpointRelative { .. }),
            ) => {
                self.merge_setpoint(command);
                self.next_id += 1;
                let target = match command {
                    LoopCommand::SetpointAbsolute { counts, .. } => counts,
                    LoopCommand::SetpointRelative { delta_counts, .. } => delta_counts,
                    _ => 0,
                };
                CommandReply::accepted(id, target)
            }
            Ok(command) => {
                // Order matters across kinds: a setpoint before a disable goes first.
                self.flush_setpoint();
                if self.to_loop.push(command).is_err() {
                    return CommandReply::rejected(RejectReason::Busy);
                }
                self.next_id += 1;
                CommandReply::accepted(id, 0)
            }
            Err(refusal) => refusal.reply(),
        }
    }
}
