//! The daemon's side of iceoryx2, all on its main thread: the telemetry
//! publisher (state, snapshots, info) and the command server that validates
//! requests and hands them to the loop.
//! Each operation has its own error enum; the binary turns them into words.

mod command_server;
mod takeover;
mod telemetry;

pub use command_server::{
    CommandCounters, CommandDispatcher, CommandServer, CommandServerError, LoopView,
};
pub use takeover::{
    DeadNodeSweep, DeadProcess, Takeover, TakeoverError, sweep_dead_nodes, take_over,
};
pub use telemetry::{TelemetryError, TelemetryPublisher};

use iceoryx2::node::Node;
use iceoryx2::prelude::ipc;
use usm_shm_schema::InstanceName;
use usm_shm_schema::channel::NodeCreateError;

/// Names of the daemon's own nodes begin with this (`usmd-telemetry`, …):
/// how a survey tells a daemon's node from a client's.
pub(crate) use usm_shm_schema::domain::DAEMON_NODE_PREFIX;

/// A node of the daemon on this instance, named for its role.
pub(crate) fn create_node(
    instance: &InstanceName,
    role: &str,
) -> Result<Node<ipc::Service>, NodeCreateError> {
    usm_shm_schema::channel::create_node(instance, &format!("{DAEMON_NODE_PREFIX}{role}"))
}
