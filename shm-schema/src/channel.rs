//! The publishing side of an instance: its nodes, and one publish-subscribe
//! service with its only publisher, created the same way for every channel
//! a daemon publishes (and for a replay that stands in for one): the buffer
//! sizes are part of the contract.

use core::fmt::Debug;

use iceoryx2::node::{Node, NodeBuilder, NodeCreationFailure};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::{NodeName, SignalHandlingMode, ZeroCopySend, ipc};
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use thiserror::Error;

use crate::events::EVENT_HISTORY;
use crate::services::{
    SIDE_CHANNEL_BUFFER, STATE_HISTORY, STATE_MAX_SUBSCRIBERS, STATE_SUBSCRIBER_BUFFER,
};
use crate::{
    ControllerSnapshot, DoctorSample, InfoSample, InstanceName, ModeEvent, ServiceNames,
    StateSample, StatsSample,
};

/// A node of this instance could not be created.
#[derive(Debug, Error)]
#[error("cannot create the iceoryx2 node for instance '{instance}'")]
pub struct NodeCreateError {
    pub instance: String,
    #[source]
    pub cause: NodeCreationFailure,
}

/// A node of this instance named `name` (what a survey of the instance
/// shows), after what dead clients left is removed. usm's processes handle
/// SIGINT/SIGTERM themselves, so iceoryx2 installs no handlers.
pub fn create_node(
    instance: &InstanceName,
    name: &str,
) -> Result<Node<ipc::Service>, NodeCreateError> {
    crate::domain::remove_dead_clients(instance);
    let mut builder = NodeBuilder::new()
        .config(&instance.iceoryx2_config())
        .signal_handling_mode(SignalHandlingMode::Disabled);
    if let Ok(name) = NodeName::new(name) {
        builder = builder.name(&name);
    }
    builder
        .create::<ipc::Service>()
        .map_err(|cause| NodeCreateError {
            instance: instance.to_string(),
            cause,
        })
}

#[derive(Debug, Error)]
pub enum ChannelCreateError {
    #[error("instance '{0}' is already served by another running usmd")]
    AlreadyRunning(String),
    #[error("'{0}' is not a valid iceoryx2 service name")]
    BadName(String),
    #[error("cannot create the service '{service}'")]
    Service {
        service: String,
        #[source]
        cause: PublishSubscribeCreateError,
    },
    #[error("cannot create a publisher on '{service}'")]
    Publisher {
        service: String,
        #[source]
        cause: iceoryx2::port::publisher::PublisherCreateError,
    },
}

/// One publish-subscribe service and its only publisher.
pub struct Channel<T: Debug + ZeroCopySend + 'static> {
    // Field order is drop order: the port before its service.
    publisher: Publisher<ipc::Service, T, ()>,
    _service: PortFactory<ipc::Service, T, ()>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Channel<T> {
    /// Creates the service (it must not exist yet) and its publisher.
    pub fn create(
        node: &Node<ipc::Service>,
        instance: &InstanceName,
        service_name: &str,
        buffer: usize,
        history: usize,
    ) -> Result<Channel<T>, ChannelCreateError> {
        let name = ServiceNames::service_name(service_name)
            .ok_or_else(|| ChannelCreateError::BadName(service_name.to_string()))?;
        let service = node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .enable_safe_overflow(true)
            .history_size(history)
            .subscriber_max_buffer_size(buffer)
            .subscriber_max_borrowed_samples(4)
            .max_subscribers(STATE_MAX_SUBSCRIBERS)
            .max_publishers(1)
            .create()
            .map_err(|cause| match cause {
                PublishSubscribeCreateError::AlreadyExists => {
                    ChannelCreateError::AlreadyRunning(instance.to_string())
                }
                cause => ChannelCreateError::Service {
                    service: service_name.to_string(),
                    cause,
                },
            })?;
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|cause| ChannelCreateError::Publisher {
                service: service_name.to_string(),
                cause,
            })?;
        Ok(Channel {
            publisher,
            _service: service,
        })
    }

    /// True when the value went out.
    pub fn send(&self, value: T) -> bool {
        matches!(
            self.publisher
                .loan_uninit()
                .map(|slot| slot.write_payload(value).send()),
            Ok(Ok(_))
        )
    }

    /// Connects subscribers that came since the last call (history for late
    /// subscribers is delivered here).
    pub fn update_connections(&self) {
        // A failed update only delays a late subscriber's history.
        let _ = self.publisher.update_connections();
    }
}

/// The services a daemon publishes, made one way for every publisher
/// (usmd, and a replay standing in for it), so clients open them alike.
pub struct PublishedChannels {
    /// Every tick. Created first: its existence says "a daemon runs here".
    pub state: Channel<StateSample>,
    pub snapshot: Channel<ControllerSnapshot>,
    /// The daemon's description, kept for late subscribers.
    pub info: Channel<InfoSample>,
    /// A reader wants the newest statistics only; each holds all before it.
    pub stats: Channel<StatsSample>,
    pub doctor: Channel<DoctorSample>,
    pub events: Channel<ModeEvent>,
}

impl PublishedChannels {
    pub fn create(
        node: &Node<ipc::Service>,
        instance: &InstanceName,
    ) -> Result<PublishedChannels, ChannelCreateError> {
        let names = instance.services();
        Ok(PublishedChannels {
            state: Channel::create(
                node,
                instance,
                &names.state,
                STATE_SUBSCRIBER_BUFFER,
                STATE_HISTORY,
            )?,
            snapshot: Channel::create(node, instance, &names.snapshot, SIDE_CHANNEL_BUFFER, 1)?,
            info: Channel::create(node, instance, &names.info, 1, 1)?,
            stats: Channel::create(node, instance, &names.stats, 2, 1)?,
            doctor: Channel::create(node, instance, &names.doctor, 1, 1)?,
            events: Channel::create(node, instance, &names.events, EVENT_HISTORY, EVENT_HISTORY)?,
        })
    }

    /// Connects late subscribers of the channels that keep history.
    pub fn update_connections(&self) {
        self.info.update_connections();
        self.snapshot.update_connections();
        self.stats.update_connections();
        self.doctor.update_connections();
        self.events.update_connections();
    }
}
