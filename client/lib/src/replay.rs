//! Standing in for a daemon: `usmctl replay` publishes a recording's state
//! and description on an instance of its own, through the same channels a
//! daemon creates, so every client can watch a replay like a live axis.

use iceoryx2::node::Node;
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};
use thiserror::Error;
use usm_shm_schema::channel::{Channel, ChannelCreateError};
use usm_shm_schema::services::{STATE_HISTORY, STATE_SUBSCRIBER_BUFFER};
use usm_shm_schema::{InfoSample, InstanceName, StateSample};

#[derive(Debug, Error)]
pub enum ReplayPublisherError {
    #[error("cannot create the iceoryx2 node for instance '{instance}'")]
    Node {
        instance: String,
        #[source]
        cause: iceoryx2::node::NodeCreationFailure,
    },
    #[error(transparent)]
    Channel(#[from] ChannelCreateError),
}

/// The state and info services of an instance, published by a replay.
pub struct ReplayPublisher {
    state: Channel<StateSample>,
    info: Channel<InfoSample>,
    // Dropped last: ports first.
    _node: Node<ipc::Service>,
}

impl ReplayPublisher {
    /// Fails if a daemon (or another replay) already serves the instance.
    pub fn create(instance: &InstanceName) -> Result<ReplayPublisher, ReplayPublisherError> {
        let mut builder = NodeBuilder::new()
            .config(&instance.iceoryx2_config())
            .signal_handling_mode(SignalHandlingMode::Disabled);
        if let Ok(name) = NodeName::new("usmctl-replay") {
            builder = builder.name(&name);
        }
        let node =
            builder
                .create::<ipc::Service>()
                .map_err(|cause| ReplayPublisherError::Node {
                    instance: instance.to_string(),
                    cause,
                })?;
        let names = instance.services();
        let state = Channel::create(
            &node,
            instance,
            &names.state,
            STATE_SUBSCRIBER_BUFFER,
            STATE_HISTORY,
        )?;
        let info = Channel::create(&node, instance, &names.info, 1, 1)?;
        Ok(ReplayPublisher {
            state,
            info,
            _node: node,
        })
    }

    /// The recorded daemon's description; late subscribers get it too.
    pub fn publish_info(&self, info: InfoSample) {
        self.info.send(info);
    }

    /// One sample; false if it could not be sent.
    pub fn publish(&self, sample: &StateSample) -> bool {
        self.info.update_connections();
        self.state.send(*sample)
    }
}
