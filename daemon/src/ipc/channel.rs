//! One publish-subscribe service of an instance and its only publisher,
//! created the same way for every channel the daemon publishes.

use core::fmt::Debug;

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::{ZeroCopySend, ipc};
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use usm_shm_schema::services::STATE_MAX_SUBSCRIBERS;
use usm_shm_schema::{InstanceName, ServiceNames};

use super::TelemetryError;

/// One publish-subscribe service and its only publisher.
pub(crate) struct Channel<T: Debug + ZeroCopySend + 'static> {
    // Field order is drop order: the port before its service.
    pub(crate) publisher: Publisher<ipc::Service, T, ()>,
    _service: PortFactory<ipc::Service, T, ()>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Channel<T> {
    pub(crate) fn create(
        node: &Node<ipc::Service>,
        instance: &InstanceName,
        service_name: &str,
        buffer: usize,
        history: usize,
    ) -> Result<Channel<T>, TelemetryError> {
        let name =
            ServiceNames::service_name(service_name).ok_or_else(|| TelemetryError::Service {
                service: service_name.to_string(),
                cause: "not a valid iceoryx2 service name".to_string(),
            })?;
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
                    TelemetryError::AlreadyRunning(instance.to_string())
                }
                other => TelemetryError::Service {
                    service: service_name.to_string(),
                    cause: format!("{other:?}"),
                },
            })?;
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|cause| TelemetryError::Publisher {
                service: service_name.to_string(),
                cause: format!("{cause:?}"),
            })?;
        Ok(Channel {
            publisher,
            _service: service,
        })
    }

    /// True when the value went out.
    pub(crate) fn send(&self, value: T) -> bool {
        matches!(
            self.publisher
                .loan_uninit()
                .map(|slot| slot.write_payload(value).send()),
            Ok(Ok(_))
        )
    }
}
