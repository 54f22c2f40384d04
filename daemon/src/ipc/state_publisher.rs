//! Publishes the loop's state samples on `usm/<instance>/state`, from the
//! daemon's main thread: it drains the loop's lock-free queue and sends each
//! sample in order. The publisher never blocks: subscribers' buffers
//! overwrite their oldest sample when full.

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::ipc;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use thiserror::Error;
use usm_shm_schema::services::{STATE_HISTORY, STATE_MAX_SUBSCRIBERS, STATE_SUBSCRIBER_BUFFER};
use usm_shm_schema::{InstanceName, ServiceNames, StateSample};

#[derive(Debug, Error)]
pub enum StatePublisherError {
    #[error("cannot create the iceoryx2 node for instance '{instance}': {cause:?}")]
    Node {
        instance: String,
        cause: iceoryx2::node::NodeCreationFailure,
    },
    #[error("instance '{0}' is already served by another running usmd")]
    AlreadyRunning(String),
    #[error("cannot create the state service '{service}': {cause}")]
    Service { service: String, cause: String },
    #[error("cannot create the state publisher: {0}")]
    Publisher(String),
}

pub struct StatePublisher {
    // Field order is drop order: the port before its service before its node.
    publisher: Publisher<ipc::Service, StateSample, ()>,
    _service: PortFactory<ipc::Service, StateSample, ()>,
    _node: Node<ipc::Service>,
    /// Samples that could not be loaned or sent.
    pub send_failures: u64,
    pub sent: u64,
}

impl StatePublisher {
    /// Creates the state service; fails if another daemon already has it.
    pub fn create(instance: &InstanceName) -> Result<StatePublisher, StatePublisherError> {
        let node =
            super::create_node(instance, "state").map_err(|cause| StatePublisherError::Node {
                instance: instance.to_string(),
                cause,
            })?;
        let service_name = instance.services().state;
        let name = ServiceNames::service_name(&service_name).ok_or_else(|| {
            StatePublisherError::Service {
                service: service_name.clone(),
                cause: "not a valid iceoryx2 service name".to_string(),
            }
        })?;
        let service = node
            .service_builder(&name)
            .publish_subscribe::<StateSample>()
            .enable_safe_overflow(true)
            .history_size(STATE_HISTORY)
            .subscriber_max_buffer_size(STATE_SUBSCRIBER_BUFFER)
            .subscriber_max_borrowed_samples(4)
            .max_subscribers(STATE_MAX_SUBSCRIBERS)
            .max_publishers(1)
            .create()
            .map_err(|cause| match cause {
                PublishSubscribeCreateError::AlreadyExists => {
                    StatePublisherError::AlreadyRunning(instance.to_string())
                }
                other => StatePublisherError::Service {
                    service: service_name.clone(),
                    cause: format!("{other:?}"),
                },
            })?;
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|cause| StatePublisherError::Publisher(format!("{cause:?}")))?;
        Ok(StatePublisher {
            publisher,
            _service: service,
            _node: node,
            send_failures: 0,
            sent: 0,
        })
    }

    /// Publishes every sample the loop has queued; returns how many.
    pub fn publish_pending(&mut self, queue: &mut rtrb::Consumer<StateSample>) -> usize {
        let mut count = 0;
        while let Ok(sample) = queue.pop() {
            self.publish(&sample);
            count += 1;
        }
        count
    }

    pub fn publish(&mut self, sample: &StateSample) {
        let sent = self
            .publisher
            .loan_uninit()
            .map(|slot| slot.write_payload(*sample))
            .map(|ready| ready.send());
        if matches!(sent, Ok(Ok(_))) {
            self.sent += 1;
        } else {
            self.send_failures += 1;
        }
    }
}
