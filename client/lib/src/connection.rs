//! The client's side of iceoryx2: open an instance's services, read the
//! newest sample, send a command and wait for its reply. Every failure is a
//! typed error whose words tell the operator what is wrong and which keeps
//! iceoryx2's own error as its source; nothing here waits without a timeout.

use std::time::{Duration, Instant};

use iceoryx2::node::Node;
use iceoryx2::port::client::Client;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::{ZeroCopySend, ipc};
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use iceoryx2::service::builder::request_response::RequestResponseOpenError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use thiserror::Error;
use usm_shm_schema::instance_dir::InstanceDir;
use usm_shm_schema::parameters::{ParameterReply, ParameterRequest};
use usm_shm_schema::services::STATE_CLIENT_BUFFER;
use usm_shm_schema::{
    CommandReply, CommandRequest, InstanceName, RejectReason, ServiceNames, StateSample,
};

use crate::remote_error::RemoteError;

/// How long a client waits for a first state sample or a reply.
pub const RESPONSE_TIMEOUT: Duration = Duration::from_secs(2);

/// How often a client polls its buffers.
pub const POLL_INTERVAL: Duration = Duration::from_millis(1);

/// How long a command the loop is too busy to take is sent again: a few
/// ticks, and the stalls of a loaded machine.
pub const BUSY_RETRY: Duration = Duration::from_millis(250);

#[derive(Debug, Error)]
pub enum ConnectError {
    #[error("no usmd is running on instance '{0}' (start one with `usmd --instance {0}`)")]
    NoDaemon(String),
    #[error(
        "usmd on instance '{instance}' (pid {pid}) died without stopping; start it again (`usmd --instance {instance}`): it starts with the drive off (safe mode)"
    )]
    DaemonDied { instance: String, pid: u32 },
    #[error(
        "usmd on instance '{0}' speaks another usm schema than this usmctl (schema v{v}); use matching versions",
        v = usm_shm_schema::SCHEMA_VERSION
    )]
    SchemaMismatch(String),
    #[error("permission denied for instance '{0}': its shared memory belongs to another user")]
    PermissionDenied(String),
    #[error("cannot open instance '{instance}': {what}")]
    Iceoryx2 {
        instance: String,
        /// What was being opened.
        what: String,
        #[source]
        cause: Cause,
    },
    #[error(
        "usmd on instance '{instance}' takes no more subscribers to {service}: every one is in use (each status, watch, record, wait and Python stream or wait holds one); end one and try again"
    )]
    TooManySubscribers { instance: String, service: String },
    #[error("'{0}' is not a valid iceoryx2 service name")]
    BadServiceName(String),
    #[error(transparent)]
    Directory(#[from] usm_shm_schema::instance_dir::InstanceDirError),
    #[error("{0} does not work over a remote connection yet: run it on the axis's own host")]
    LocalOnly(&'static str),
    #[error(transparent)]
    Remote(#[from] RemoteError),
}

/// iceoryx2's own error, kept for programs that look into it.
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

#[derive(Debug, Error)]
pub enum ExchangeError {
    #[error("usmd on instance '{0}' is not responding (nothing received for {secs} s)", secs = RESPONSE_TIMEOUT.as_secs())]
    Timeout(String),
    #[error("lost the connection to usmd on instance '{instance}'")]
    Lost {
        instance: String,
        #[source]
        cause: Cause,
    },
    #[error("the command service of instance '{0}' is not open (call open_commands first)")]
    CommandsNotOpen(String),
    #[error(transparent)]
    Remote(#[from] RemoteError),
}

/// The instances this user's base has a directory for (every instance
/// keeps its iceoryx2 files in one of its own, named after it), sorted;
/// whether a usmd runs in each is for [`Connection::open`] to find out.
pub fn local_instances() -> std::collections::BTreeSet<InstanceName> {
    let base = usm_shm_schema::instance_dir::this_users_base();
    let Ok(entries) = std::fs::read_dir(&base.path) else {
        return Default::default();
    };
    entries
        .filter_map(Result::ok)
        .filter(|entry| entry.file_type().is_ok_and(|kind| kind.is_dir()))
        .filter_map(|entry| InstanceName::new(entry.file_name().to_str()?).ok())
        .collect()
}

/// A node of the instance with whichever ports the command needs.
pub struct Connection {
    instance: InstanceName,
    state: Option<Subscriber<ipc::Service, StateSample, ()>>,
    commands: Option<Client<ipc::Service, CommandRequest, (), CommandReply, ()>>,
    parameters: Option<Client<ipc::Service, ParameterRequest, (), ParameterReply, ()>>,
    // Dropped after the ports.
    node: Node<ipc::Service>,
    // Dropped last: the last process of the instance to leave removes it.
    _directory: InstanceDir,
}

impl Connection {
    pub fn open(instance: &InstanceName) -> Result<Connection, ConnectError> {
        // Before iceoryx2 is touched: with another user's instance it fails
        // without saying why, or (as root) waits for answers that never
        // come; the directory refuses it in words, naming the owner.
        let directory = InstanceDir::open(instance)?;
        // A dead usmd's services outlive it until the next usmd takes over.
        if let Some(pid) = usm_shm_schema::domain::dead_daemon(instance) {
            return Err(ConnectError::DaemonDied {
                instance: instance.to_string(),
                pid,
            });
        }
        let node =
            usm_shm_schema::channel::create_node(instance, "usmctl").map_err(
                |error| match error.cause {
                    iceoryx2::node::NodeCreationFailure::InsufficientPermissions => {
                        ConnectError::PermissionDenied(error.instance)
                    }
                    _ => ConnectError::Iceoryx2 {
                        instance: instance.to_string(),
                        what: "node".to_string(),
                        cause: Box::new(error.cause),
                    },
                },
            )?;
        Ok(Connection {
            instance: instance.clone(),
            state: None,
            commands: None,
            parameters: None,
            node,
            _directory: directory,
        })
    }

    pub fn instance(&self) -> &InstanceName {
        &self.instance
    }

    /// Subscribes to the state with a one-second buffer, newest sample first.
    pub fn subscribe_state(&mut self) -> Result<(), ConnectError> {
        self.subscribe_state_buffered(STATE_CLIENT_BUFFER)
    }

    /// Subscribes to the state with a buffer of `buffer` samples.
    pub fn subscribe_state_buffered(&mut self, buffer: usize) -> Result<(), ConnectError> {
        let subscriber = self.subscriber::<StateSample>(&self.instance.services().state, buffer)?;
        self.state = Some(subscriber);
        Ok(())
    }

    /// A subscriber to one of the instance's publish-subscribe services.
    pub fn subscriber<T: core::fmt::Debug + ZeroCopySend + 'static>(
        &self,
        service: &str,
        buffer: usize,
    ) -> Result<Subscriber<ipc::Service, T, ()>, ConnectError> {
        let instance = self.instance.to_string();
        self.publish_subscribe::<T>(service)?
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|cause| match cause {
                SubscriberCreateError::ExceedsMaxSupportedSubscribers => {
                    ConnectError::TooManySubscribers {
                        instance,
                        service: service.to_string(),
                    }
                }
                cause => ConnectError::Iceoryx2 {
                    instance,
                    what: format!("subscriber of {service}"),
                    cause: Box::new(cause),
                },
            })
    }

    /// A publisher on one of the instance's publish-subscribe services
    /// (a streamed trajectory's points).
    pub fn publisher<T: core::fmt::Debug + ZeroCopySend + 'static>(
        &self,
        service: &str,
    ) -> Result<Publisher<ipc::Service, T, ()>, ConnectError> {
        let instance = self.instance.to_string();
        self.publish_subscribe::<T>(service)?
            .publisher_builder()
            .create()
            .map_err(|cause| ConnectError::Iceoryx2 {
                instance,
                what: format!("publisher of {service}"),
                cause: Box::new(cause),
            })
    }

    fn publish_subscribe<T: core::fmt::Debug + ZeroCopySend + 'static>(
        &self,
        service: &str,
    ) -> Result<PubSubFactory<ipc::Service, T, ()>, ConnectError> {
        let instance = self.instance.to_string();
        let name = service_name(service)?;
        self.node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .open()
            .map_err(|cause| match cause {
                PublishSubscribeOpenError::DoesNotExist => ConnectError::NoDaemon(instance.clone()),
                PublishSubscribeOpenError::IncompatibleTypes => {
                    ConnectError::SchemaMismatch(instance.clone())
                }
                PublishSubscribeOpenError::InsufficientPermissions => {
                    ConnectError::PermissionDenied(instance.clone())
                }
                other => ConnectError::Iceoryx2 {
                    instance: instance.clone(),
                    what: format!("service {service}"),
                    cause: Box::new(other),
                },
            })
    }

    pub fn open_commands(&mut self) -> Result<(), ConnectError> {
        let name = self.instance.services().command;
        self.commands = Some(self.client(&name, "command")?);
        Ok(())
    }

    /// A client of the request-response service `service` (`what` names
    /// it in errors).
    fn client<Request, Reply>(
        &self,
        service: &str,
        what: &str,
    ) -> Result<Client<ipc::Service, Request, (), Reply, ()>, ConnectError>
    where
        Request: std::fmt::Debug + ZeroCopySend + Copy + 'static,
        Reply: std::fmt::Debug + ZeroCopySend + Copy + 'static,
    {
        let instance = self.instance.to_string();
        let name = service_name(service)?;
        let service = self
            .node
            .service_builder(&name)
            .request_response::<Request, Reply>()
            .open()
            .map_err(|cause| match cause {
                RequestResponseOpenError::DoesNotExist => ConnectError::NoDaemon(instance.clone()),
                RequestResponseOpenError::IncompatibleRequestOrResponseType => {
                    ConnectError::SchemaMismatch(instance.clone())
                }
                RequestResponseOpenError::InsufficientPermissions => {
                    ConnectError::PermissionDenied(instance.clone())
                }
                other => ConnectError::Iceoryx2 {
                    instance: instance.clone(),
                    what: format!("{what} service"),
                    cause: Box::new(other),
                },
            })?;
        service
            .client_builder()
            .create()
            .map_err(|cause| ConnectError::Iceoryx2 {
                instance: instance.clone(),
                what: format!("{what} client"),
                cause: Box::new(cause),
            })
    }

    /// Every sample waiting now, oldest first, into `out`; returns how many.
    pub fn drain_state(&mut self, out: &mut Vec<StateSample>) -> Result<usize, ExchangeError> {
        match &self.state {
            Some(subscriber) => drain(subscriber, &self.instance, |sample| out.push(sample)),
            None => Ok(0),
        }
    }

    /// [`Connection::drain_state`] for a reader that polls: `last_received`
    /// is when a sample last came, and a daemon silent for longer than
    /// [`RESPONSE_TIMEOUT`] is a timeout.
    pub fn drain_state_or_silence(
        &mut self,
        out: &mut Vec<StateSample>,
        last_received: &mut Instant,
    ) -> Result<usize, ExchangeError> {
        let drained = self.drain_state(out)?;
        if drained > 0 {
            *last_received = Instant::now();
        } else if last_received.elapsed() > RESPONSE_TIMEOUT {
            return Err(ExchangeError::Timeout(self.instance.to_string()));
        }
        Ok(drained)
    }

    /// The newest state sample, waiting up to [`RESPONSE_TIMEOUT`] for one
    /// (subscribe first: without a subscription none comes).
    pub fn latest_state(&mut self) -> Result<StateSample, ExchangeError> {
        match &self.state {
            Some(subscriber) => self.newest(subscriber, RESPONSE_TIMEOUT),
            None => Err(ExchangeError::Timeout(self.instance.to_string())),
        }
    }

    /// The newest sample of `subscriber`, waiting up to `timeout` for one.
    pub fn newest<T: core::fmt::Debug + ZeroCopySend + Copy + 'static>(
        &self,
        subscriber: &Subscriber<ipc::Service, T, ()>,
        timeout: Duration,
    ) -> Result<T, ExchangeError> {
        let mut newest = None;
        poll(timeout, || {
            drain(subscriber, &self.instance, |sample| newest = Some(sample))?;
            Ok::<_, ExchangeError>(newest)
        })?
        .ok_or_else(|| ExchangeError::Timeout(self.instance.to_string()))
    }

    /// Sends one request and waits up to [`RESPONSE_TIMEOUT`] for the reply.
    /// A "busy" refusal (the loop has not yet taken the commands before,
    /// such as a `disable` sent a moment ago) is sent again for up to
    /// [`BUSY_RETRY`], as its words ask: otherwise a script's `disable`
    /// then `move` would hear "busy" instead of "disabled" whenever the
    /// loop's tick came late.
    pub fn command(&mut self, request: CommandRequest) -> Result<CommandReply, ExchangeError> {
        let Some(client) = &self.commands else {
            return Err(ExchangeError::CommandsNotOpen(self.instance.to_string()));
        };
        let deadline = Instant::now() + BUSY_RETRY;
        loop {
            let reply = exchange(client, &self.instance, request)?;
            let busy = RejectReason::from_code(reply.reason) == Some(RejectReason::Busy)
                && !reply.is_accepted();
            if !busy || Instant::now() >= deadline {
                return Ok(reply);
            }
            std::thread::sleep(POLL_INTERVAL);
        }
    }

    /// `usmctl set` (text) or `get` (none): opens the parameters service
    /// on first use.
    pub fn parameters(
        &mut self,
        request: ParameterRequest,
    ) -> Result<ParameterReply, ParametersError> {
        if self.parameters.is_none() {
            let name = self.instance.services().parameters;
            self.parameters = Some(self.client(&name, "parameters")?);
        }
        let Some(client) = &self.parameters else {
            return Err(ExchangeError::CommandsNotOpen(self.instance.to_string()).into());
        };
        Ok(exchange(client, &self.instance, request)?)
    }
}

/// Setting or reading the parameters failed.
#[derive(Debug, Error)]
pub enum ParametersError {
    #[error(transparent)]
    Connect(#[from] ConnectError),
    #[error(transparent)]
    Exchange(#[from] ExchangeError),
}

/// Sends `request` and waits for its reply, at most [`RESPONSE_TIMEOUT`].
fn exchange<Request, Reply>(
    client: &Client<ipc::Service, Request, (), Reply, ()>,
    instance: &InstanceName,
    request: Request,
) -> Result<Reply, ExchangeError>
where
    Request: std::fmt::Debug + ZeroCopySend + Copy + 'static,
    Reply: std::fmt::Debug + ZeroCopySend + Copy + 'static,
{
    let instance = instance.to_string();
    let lost = |cause: Box<dyn std::error::Error + Send + Sync>| ExchangeError::Lost {
        instance: instance.clone(),
        cause,
    };
    let pending = client
        .send_copy(request)
        .map_err(|cause| lost(Box::new(cause)))?;
    poll(RESPONSE_TIMEOUT, || {
        Ok::<_, ExchangeError>(
            pending
                .receive()
                .map_err(|cause| lost(Box::new(cause)))?
                .map(|reply| *reply.payload()),
        )
    })?
    .ok_or_else(|| ExchangeError::Timeout(instance.clone()))
}

/// Hands every sample `subscriber` holds now to `each`, oldest first;
/// returns how many there were.
pub(crate) fn drain<T: core::fmt::Debug + ZeroCopySend + Copy + 'static>(
    subscriber: &Subscriber<ipc::Service, T, ()>,
    instance: &InstanceName,
    mut each: impl FnMut(T),
) -> Result<usize, ExchangeError> {
    let mut count = 0;
    while let Some(sample) = subscriber.receive().map_err(|cause| ExchangeError::Lost {
        instance: instance.to_string(),
        cause: Box::new(cause),
    })? {
        each(*sample.payload());
        count += 1;
    }
    Ok(count)
}

/// Tries `attempt` every [`POLL_INTERVAL`] until it gives a value, or
/// `timeout` has passed (then `None`).
pub(crate) fn poll<R, E>(
    timeout: Duration,
    mut attempt: impl FnMut() -> Result<Option<R>, E>,
) -> Result<Option<R>, E> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(value) = attempt()? {
            return Ok(Some(value));
        }
        if Instant::now() >= deadline {
            return Ok(None);
        }
        std::thread::sleep(POLL_INTERVAL);
    }
}

fn service_name(name: &str) -> Result<iceoryx2::prelude::ServiceName, ConnectError> {
    ServiceNames::service_name(name).ok_or_else(|| ConnectError::BadServiceName(name.to_string()))
}
