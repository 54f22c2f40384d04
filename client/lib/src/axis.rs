//! One axis (one `usmd` instance) as a program sees it: open, command,
//! read, stream. Each operation has its own error enum; the ports it needs
//! are opened on first use and kept.

use std::time::Duration;

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use thiserror::Error;
use usm_shm_schema::events::EVENT_HISTORY;
use usm_shm_schema::{
    CommandKind, CommandReply, CommandRequest, DoctorReport, DoctorSample, InstanceName,
    InstanceNameError, ModeEvent, Position, Rate, RejectReason, StateSample, StatsSample,
    WaveformCode,
};

use crate::command_queue::Refusal;
use crate::connection::{ConnectError, Connection, ExchangeError, RESPONSE_TIMEOUT, drain, poll};
use crate::json_command::Command;
#[cfg(feature = "remote")]
use crate::remote::{Remote, RemoteAxis, RemoteOpenError};
use crate::stream::StateStream;

/// Opening an axis failed.
#[derive(Debug, Error)]
pub enum OpenError {
    #[error(transparent)]
    Name(#[from] InstanceNameError),
    #[error(transparent)]
    Connect(#[from] ConnectError),
}

/// Reaching the daemon failed: a port could not be opened, or the
/// exchange timed out or broke. Reading the state, the statistics, or
/// sending a request fail this way.
#[derive(Debug, Error)]
pub enum TransportError {
    #[error(transparent)]
    Connect(#[from] ConnectError),
    #[error(transparent)]
    Exchange(#[from] ExchangeError),
}

/// Enable, disable, reset or snapshot failed.
#[derive(Debug, Error)]
pub enum CommandError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("rejected by usmd on instance '{instance}': {words}")]
    Rejected {
        instance: String,
        /// None for a reason code this build does not know.
        reason: Option<RejectReason>,
        words: String,
    },
    /// Refused through a gateway: its words are the line usmctl prints,
    /// with the daemon's reason when the daemon refused it.
    #[error("{words}")]
    Refused {
        words: String,
        reason: Option<RejectReason>,
    },
}

/// A move was not accepted.
#[derive(Debug, Error)]
pub enum MoveError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("{what} {position} rejected by usmd on instance '{instance}': {words}")]
    Rejected {
        /// "setpoint", "move" or "track" (whose position is the amplitude).
        what: &'static str,
        instance: String,
        position: Position,
        reason: Option<RejectReason>,
        words: String,
    },
    /// Refused through a gateway: its words are the line usmctl prints,
    /// with the daemon's reason when the daemon refused it.
    #[error("{words}")]
    Refused {
        words: String,
        reason: Option<RejectReason>,
    },
}

/// The daemon's self-check could not be read.
#[derive(Debug, Error)]
pub enum DoctorError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("the self-check of usmd on instance '{0}' is not readable JSON")]
    Unreadable(String),
}

/// An accepted move: what [`Axis::wait_settled`] follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MoveTicket {
    pub command_id: u64,
    /// Where the axis goes, counts (for a relative move, the resulting target).
    pub target_counts: i64,
}

/// The limits of a profiled move; one left out takes the daemon's
/// `[motion]` default (and no jerk, its default shape).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MoveProfile {
    pub velocity: Option<Rate>,
    pub acceleration: Option<Rate>,
    pub jerk: Option<Rate>,
}

/// A wave for the loop's generator ([`Axis::track`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wave {
    pub shape: WaveformCode,
    /// Half the peak-to-peak swing, with a unit.
    pub amplitude: Position,
    pub frequency_hz: f64,
    /// The wave's centre; None: the present target.
    pub offset: Option<Position>,
    /// How long it runs; None: until [`Axis::stop`].
    pub duration_s: Option<f64>,
}

/// Asked between polls of a wait; `true` ends the wait with
/// [`crate::WaitError::Interrupted`] (a Python binding checks for Ctrl-C).
pub type Interrupt = Box<dyn FnMut() -> bool + Send>;

/// A command relayed by a gateway: the accepted (command id, target
/// counts), or the refusal's line.
type Relayed = Result<(u64, i64), Refusal>;

/// How the axis is reached.
enum Link {
    /// Over this host's shared memory.
    Local(Connection),
    /// Through the usm-gateway of its host (docs/remote.md).
    #[cfg(feature = "remote")]
    Remote(Box<RemoteAxis>),
}

/// One `usmd` instance, on this host or (feature `remote`) another.
pub struct Axis {
    link: Link,
    state_open: bool,
    commands_open: bool,
    interrupt: Option<Interrupt>,
}

impl Axis {
    /// Opens instance `name` (as `usmctl --instance` takes it).
    pub fn open(name: &str) -> Result<Axis, OpenError> {
        let instance = InstanceName::new(name)?;
        Ok(Axis::open_instance(&instance)?)
    }

    pub fn open_instance(instance: &InstanceName) -> Result<Axis, ConnectError> {
        Ok(Axis::over(Link::Local(Connection::open(instance)?)))
    }

    /// Opens `instance` through the gateways `remote` reaches, on `host`
    /// or on whichever host serves it. Touches no local shared memory.
    #[cfg(feature = "remote")]
    pub fn open_remote(
        remote: &Remote,
        host: Option<&str>,
        instance: &InstanceName,
    ) -> Result<Axis, RemoteOpenError> {
        let axis = remote.axis(host, instance)?;
        Ok(Axis::over(Link::Remote(Box::new(axis))))
    }

    fn over(link: Link) -> Axis {
        Axis {
            link,
            state_open: false,
            commands_open: false,
            interrupt: None,
        }
    }

    /// The host's name when the axis is reached through a gateway.
    pub fn remote_host(&self) -> Option<&str> {
        match &self.link {
            Link::Local(_) => None,
            #[cfg(feature = "remote")]
            Link::Remote(remote) => Some(remote.host()),
        }
    }

    /// The axis's gateway link, when it is reached through one: its info,
    /// the recording's side channels.
    #[cfg(feature = "remote")]
    pub fn as_remote(&self) -> Option<&RemoteAxis> {
        match &self.link {
            Link::Local(_) => None,
            Link::Remote(remote) => Some(remote),
        }
    }

    /// Sets what the waits ([`Axis::wait_settled`], [`Axis::wait_on_target`],
    /// [`Axis::wait_homed`], …) ask between polls, about once a
    /// millisecond; `true` ends the wait as interrupted.
    pub fn set_interrupt(&mut self, interrupt: Option<Interrupt>) {
        self.interrupt = interrupt;
    }

    /// Whether the interrupt asks the wait to end.
    pub(crate) fn interrupted(&mut self) -> bool {
        self.interrupt.as_mut().is_some_and(|check| check())
    }

    pub fn instance(&self) -> &InstanceName {
        match &self.link {
            Link::Local(connection) => connection.instance(),
            #[cfg(feature = "remote")]
            Link::Remote(remote) => remote.instance(),
        }
    }

    /// The shared-memory connection underneath, for services this handle
    /// does not wrap; `what` names the operation for the refusal of a
    /// remote axis.
    #[cfg_attr(not(feature = "remote"), allow(unused_variables))]
    pub fn connection(&mut self, what: &'static str) -> Result<&mut Connection, ConnectError> {
        match &mut self.link {
            Link::Local(connection) => Ok(connection),
            #[cfg(feature = "remote")]
            Link::Remote(_) => Err(ConnectError::LocalOnly(what)),
        }
    }

    /// Subscribes to the state now, so a later wait sees every tick from here.
    pub fn follow_state(&mut self) -> Result<(), ConnectError> {
        if !self.state_open {
            match &mut self.link {
                Link::Local(connection) => connection.subscribe_state()?,
                #[cfg(feature = "remote")]
                Link::Remote(remote) => remote.follow_state()?,
            }
            self.state_open = true;
        }
        Ok(())
    }

    /// The newest state sample (waits up to [`RESPONSE_TIMEOUT`] for one).
    pub fn state(&mut self) -> Result<StateSample, TransportError> {
        self.follow_state()?;
        Ok(match &mut self.link {
            Link::Local(connection) => connection.latest_state()?,
            #[cfg(feature = "remote")]
            Link::Remote(remote) => remote.latest_state().map_err(ExchangeError::from)?,
        })
    }

    /// Every state sample waiting now, oldest first, into `out` (follow
    /// the state first); returns how many.
    pub fn drain_state(&mut self, out: &mut Vec<StateSample>) -> Result<usize, ExchangeError> {
        match &mut self.link {
            Link::Local(connection) => connection.drain_state(out),
            #[cfg(feature = "remote")]
            Link::Remote(remote) => Ok(remote.drain_state(out)?),
        }
    }

    /// The error of a state that stopped coming for [`RESPONSE_TIMEOUT`]:
    /// a daemon not responding, or a connection lost.
    pub fn silence(&self) -> ExchangeError {
        match &self.link {
            Link::Local(_) => ExchangeError::Timeout(self.instance().to_string()),
            #[cfg(feature = "remote")]
            Link::Remote(remote) => remote.silence().into(),
        }
    }

    /// Every state sample from now on, in order, with gaps counted.
    pub fn stream(&mut self) -> Result<StateStream, ConnectError> {
        match &self.link {
            Link::Local(_) => StateStream::open(self.connection("a state stream")?),
            #[cfg(feature = "remote")]
            Link::Remote(remote) => StateStream::open_remote(remote.again()?),
        }
    }

    /// Sends one command and returns the daemon's reply, accepted or not.
    pub fn request(&mut self, request: CommandRequest) -> Result<CommandReply, TransportError> {
        const WHAT: &str =
            "a command other than setpoint, move, stop, enable, disable, reset and snapshot";
        if !self.commands_open {
            self.connection(WHAT)?.open_commands()?;
            self.commands_open = true;
        }
        Ok(self.connection(WHAT)?.command(request)?)
    }

    /// Sends `command` through the gateway of a remote axis: its acceptance
    /// as JSON, or the refusal's line; None for a local axis.
    #[cfg(feature = "remote")]
    fn through_gateway(&mut self, command: &Command) -> Option<Result<Relayed, TransportError>> {
        match &self.link {
            Link::Local(_) => None,
            Link::Remote(remote) => Some(
                remote
                    .command(command)
                    .map(|relayed| relayed.map(|ok| (ok.command_id, ok.target_counts)))
                    .map_err(|error| TransportError::Exchange(error.into())),
            ),
        }
    }

    #[cfg(not(feature = "remote"))]
    fn through_gateway(&mut self, _command: &Command) -> Option<Result<Relayed, TransportError>> {
        None
    }

    /// Enable, disable, reset, stop, snapshot: locally `request`, remotely
    /// `command`.
    fn simple(
        &mut self,
        command: Command,
        request: CommandRequest,
    ) -> Result<CommandReply, CommandError> {
        match self.through_gateway(&command) {
            None => self.accepted(request),
            Some(outcome) => match outcome? {
                Ok((command_id, target_counts)) => {
                    Ok(CommandReply::accepted(command_id, target_counts))
                }
                Err(Refusal { words, reason }) => Err(CommandError::Refused { words, reason }),
            },
        }
    }

    pub(crate) fn accepted(
        &mut self,
        request: CommandRequest,
    ) -> Result<CommandReply, CommandError> {
        let reply = self.request(request)?;
        if !reply.is_accepted() {
            return Err(CommandError::Rejected {
                instance: self.instance().to_string(),
                reason: RejectReason::from_code(reply.reason),
                words: reply.reason_words(),
            });
        }
        Ok(reply)
    }

    /// Drive on, holding the present position.
    pub fn enable(&mut self) -> Result<CommandReply, CommandError> {
        self.simple(Command::Enable, CommandRequest::enable())
    }

    /// Drive off, phase 0.
    pub fn disable(&mut self) -> Result<CommandReply, CommandError> {
        self.simple(Command::Disable, CommandRequest::disable())
    }

    /// Leave a latched fault for Disabled (the drive stays off).
    pub fn reset(&mut self) -> Result<CommandReply, CommandError> {
        self.simple(Command::Reset, CommandRequest::reset())
    }

    /// Asks for a controller snapshot after the next tick.
    pub fn snapshot(&mut self) -> Result<CommandReply, CommandError> {
        self.simple(Command::Snapshot, CommandRequest::snapshot())
    }

    /// The paper's step to `position`.
    pub fn move_to(&mut self, position: Position) -> Result<MoveTicket, MoveError> {
        self.setpoint(CommandKind::SetpointAbsolute, position, false)
    }

    /// A step by `delta` from the present setpoint.
    pub fn move_by(&mut self, delta: Position) -> Result<MoveTicket, MoveError> {
        self.setpoint(CommandKind::SetpointRelative, delta, true)
    }

    /// A profiled move to `position` (by it, `relative`): the loop plans a
    /// jerk-limited (or trapezoidal) reference from where its reference is
    /// and the controller tracks it. [`Axis::wait_on_target`] follows it.
    pub fn profiled_move(
        &mut self,
        position: Position,
        relative: bool,
        profile: &MoveProfile,
    ) -> Result<MoveTicket, MoveError> {
        let kind = if relative {
            CommandKind::MoveRelative
        } else {
            CommandKind::MoveAbsolute
        };
        let request = CommandRequest::profiled_move(
            kind,
            position,
            profile.velocity,
            profile.acceleration,
            profile.jerk,
        );
        let command = Command::Move {
            position,
            relative,
            profile: *profile,
        };
        self.send_move("move", request, position, Some(command))
    }

    /// Follow `wave`: the loop moves the reference to the wave's lowest
    /// point within the `[motion]` defaults, runs the wave, and at its end
    /// comes to rest. The ticket's target is the wave's centre.
    pub fn track(&mut self, wave: &Wave) -> Result<MoveTicket, MoveError> {
        let request = CommandRequest::track(
            wave.shape,
            wave.amplitude,
            wave.frequency_hz,
            wave.offset,
            wave.duration_s.unwrap_or(0.0),
        );
        self.send_move("track", request, wave.amplitude, None)
    }

    /// Slow to rest within the `[motion]` limits, then hold there.
    pub fn stop(&mut self) -> Result<CommandReply, CommandError> {
        self.simple(Command::Stop, CommandRequest::stop())
    }

    fn setpoint(
        &mut self,
        kind: CommandKind,
        position: Position,
        relative: bool,
    ) -> Result<MoveTicket, MoveError> {
        let request = CommandRequest::new(kind, position.value, position.unit);
        let command = Command::Setpoint { position, relative };
        self.send_move("setpoint", request, position, Some(command))
    }

    /// `command`: what a gateway takes for it (None: nothing, local only).
    fn send_move(
        &mut self,
        what: &'static str,
        request: CommandRequest,
        position: Position,
        command: Option<Command>,
    ) -> Result<MoveTicket, MoveError> {
        if let Some(outcome) = command.and_then(|command| self.through_gateway(&command)) {
            return match outcome? {
                Ok((command_id, target_counts)) => Ok(MoveTicket {
                    command_id,
                    target_counts,
                }),
                Err(Refusal { words, reason }) => Err(MoveError::Refused { words, reason }),
            };
        }
        let reply = self.request(request)?;
        if !reply.is_accepted() {
            return Err(MoveError::Rejected {
                what,
                instance: self.instance().to_string(),
                position,
                reason: RejectReason::from_code(reply.reason),
                words: reply.reason_words(),
            });
        }
        Ok(MoveTicket {
            command_id: reply.command_id,
            target_counts: reply.target_counts,
        })
    }

    /// The supervisor's changes of mode: the ones the daemon kept, and what
    /// comes within `wait`.
    pub fn events(&mut self, wait: Duration) -> Result<Vec<ModeEvent>, TransportError> {
        #[cfg(feature = "remote")]
        if let Link::Remote(remote) = &self.link {
            return Ok(remote.events(wait).map_err(ExchangeError::from)?);
        }
        let connection = self.connection("events")?;
        let instance = connection.instance();
        let subscriber =
            connection.subscriber::<ModeEvent>(&instance.services().events, EVENT_HISTORY)?;
        Ok(collect_for(&subscriber, instance, wait)?)
    }

    /// The loop's timing statistics since start (sent once a second).
    pub fn stats(&mut self) -> Result<StatsSample, TransportError> {
        #[cfg(feature = "remote")]
        if let Link::Remote(remote) = &self.link {
            return Ok(remote.stats().map_err(ExchangeError::from)?);
        }
        let connection = self.connection("statistics")?;
        let subscriber =
            connection.subscriber::<StatsSample>(&connection.instance().services().stats, 2)?;
        Ok(connection.newest(&subscriber, RESPONSE_TIMEOUT)?)
    }

    /// The real-time self-check the daemon ran at start, and its pid.
    pub fn doctor(&mut self) -> Result<(DoctorReport, u32), DoctorError> {
        let connection = self
            .connection("the self-check")
            .map_err(TransportError::from)?;
        let instance = connection.instance().clone();
        let subscriber = connection
            .subscriber::<DoctorSample>(&instance.services().doctor, 1)
            .map_err(TransportError::from)?;
        let sample = connection
            .newest(&subscriber, RESPONSE_TIMEOUT)
            .map_err(TransportError::from)?;
        let report = sample
            .report()
            .ok_or_else(|| DoctorError::Unreadable(instance.to_string()))?;
        Ok((report, sample.daemon_pid))
    }
}

/// What a subscriber receives within `wait` (history first).
fn collect_for<T: core::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend + 'static>(
    subscriber: &Subscriber<ipc::Service, T, ()>,
    instance: &InstanceName,
    wait: Duration,
) -> Result<Vec<T>, ExchangeError> {
    let mut received = Vec::new();
    poll(wait, || {
        drain(subscriber, instance, |sample| received.push(sample)).map(|_| None::<()>)
    })?;
    Ok(received)
}
