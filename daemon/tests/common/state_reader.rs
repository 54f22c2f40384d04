//! A reader of an instance's state samples, opened as a client opens one:
//! the steady-state allocation test and the publish bench both need one
//! beside the loop's publisher.

use iceoryx2::node::Node;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{NodeBuilder, ServiceName, ipc};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use usm_shm_schema::{InstanceName, StateSample};

/// Dropped in field order: the subscriber, then its service, then the node.
pub struct StateReader {
    pub subscriber: Subscriber<ipc::Service, StateSample, ()>,
    _service: PortFactory<ipc::Service, StateSample, ()>,
    _node: Node<ipc::Service>,
}

impl StateReader {
    /// Opens `instance`'s state service (its publisher must exist) with
    /// room for 1024 samples.
    pub fn open(instance: &InstanceName) -> StateReader {
        let node = NodeBuilder::new()
            .config(&instance.iceoryx2_config())
            .create::<ipc::Service>()
            .expect("a node");
        let name = ServiceName::new(&instance.services().state).expect("the state service's name");
        let service = node
            .service_builder(&name)
            .publish_subscribe::<StateSample>()
            .open()
            .expect("the state service");
        let subscriber = service
            .subscriber_builder()
            .buffer_size(1024)
            .create()
            .expect("a subscriber");
        StateReader {
            subscriber,
            _service: service,
            _node: node,
        }
    }
}
