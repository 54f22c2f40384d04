//! Standing in for a daemon: `usmctl replay` publishes a recording's state
//! and description on an instance of its own, through the same channels a
//! daemon creates, so every client can watch a replay like a live axis.

use iceoryx2::node::Node;
use iceoryx2::prelude::ipc;
use thiserror::Error;
use usm_shm_schema::channel::{
    ChannelCreateError, NodeCreateError, PublishedChannels, create_node,
};
use usm_shm_schema::instance_dir::{InstanceDir, InstanceDirError};
use usm_shm_schema::{InfoSample, InstanceName, StateSample};

#[derive(Debug, Error)]
pub enum ReplayPublisherError {
    #[error(transparent)]
    Node(#[from] NodeCreateError),
    #[error(transparent)]
    Channel(#[from] ChannelCreateError),
    #[error(transparent)]
    Directory(#[from] InstanceDirError),
}

/// An instance's services as a daemon makes them; a replay publishes its
/// state and info.
pub struct ReplayPublisher {
    channels: PublishedChannels,
    // Dropped last, in this order: ports, node, then the directory (the
    // last process of the instance to leave removes it).
    _node: Node<ipc::Service>,
    _directory: InstanceDir,
}

impl ReplayPublisher {
    /// Fails if a daemon (or another replay) already serves the instance.
    pub fn create(instance: &InstanceName) -> Result<ReplayPublisher, ReplayPublisherError> {
        let directory = InstanceDir::open(instance)?;
        let node = create_node(instance, "usmctl-replay")?;
        Ok(ReplayPublisher {
            channels: PublishedChannels::create(&node, instance)?,
            _node: node,
            _directory: directory,
        })
    }

    /// The recorded daemon's description; late subscribers get it too.
    pub fn publish_info(&self, info: InfoSample) {
        self.channels.info.send(info);
    }

    /// One sample; false if it could not be sent.
    pub fn publish(&self, sample: &StateSample) -> bool {
        self.channels.info.update_connections();
        self.channels.state.send(*sample)
    }
}
