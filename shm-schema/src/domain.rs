//! Housekeeping of an instance's iceoryx2 domain (its file prefix).
//!
//! iceoryx2 keeps one persistent management segment per domain in
//! `/dev/shm` (a node counter) and never removes it. Because every instance
//! has its own domain, the last process of an instance to leave removes it,
//! so a stopped instance leaves no shared-memory files behind.

use iceoryx2::node::{Node, NodeState};
use iceoryx2::prelude::{CallbackProgression, ipc};

use crate::services::InstanceName;

/// Removes the domain's management segment if no node (live or dead) of
/// the instance remains. Call after dropping this process's own nodes.
/// Returns true if it removed something.
pub fn remove_if_unused(instance: &InstanceName) -> bool {
    let config = instance.iceoryx2_config();
    let mut nodes = 0usize;
    let listed = Node::<ipc::Service>::list(&config, |_: NodeState<ipc::Service>| {
        nodes += 1;
        CallbackProgression::Continue
    });
    if listed.is_err() || nodes > 0 {
        return false;
    }
    // SAFETY: the segment only holds the counter that seeds new node ids of
    // this instance, and no node of the instance exists. A process that
    // creates a node at this very moment re-creates the segment; its node id
    // stays unique because it also holds the process id and creation time.
    unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&config) }
        .unwrap_or(false)
}

/// Calls [`remove_if_unused`] when dropped: create it before any node of the
/// instance, so it runs after they are all gone, on every way out.
pub struct DomainGuard {
    instance: InstanceName,
}

impl DomainGuard {
    pub fn new(instance: &InstanceName) -> DomainGuard {
        DomainGuard {
            instance: instance.clone(),
        }
    }
}

impl Drop for DomainGuard {
    fn drop(&mut self) {
        remove_if_unused(&self.instance);
    }
}
