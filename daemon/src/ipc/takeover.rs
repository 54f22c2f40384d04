//! Before a daemon takes an instance: is another one alive there (refuse,
//! naming its pid), or did dead processes leave their iceoryx2 resources
//! (remove them, say whose, go on)? Without this a crashed usmd's files
//! would block or confuse the next start.

use std::time::Duration;

use iceoryx2::node::{Node, NodeState, NodeView};
use iceoryx2::prelude::{CallbackProgression, ipc};
use thiserror::Error;
use usm_shm_schema::InstanceName;

/// Longest wait for another process that is cleaning the same dead node.
const CLEANUP_WAIT: Duration = Duration::from_secs(2);

#[derive(Debug, Error)]
pub enum TakeoverError {
    #[error(
        "instance '{instance}' is already served by a running usmd (pid {pid}); stop it first, or use another --instance"
    )]
    AlreadyRunning { instance: String, pid: u32 },
    #[error(
        "permission denied for instance '{instance}' (owned by user '{owner}'): run usmd as that user, or use another --instance (docs/security.md)"
    )]
    OwnedByOther { instance: String, owner: String },
    #[error("cannot list the iceoryx2 nodes of instance '{instance}': {cause}")]
    List { instance: String, cause: String },
}

/// A process whose leftovers were removed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeadProcess {
    /// Node name: `usmd-telemetry`, `usmctl`, …
    pub role: String,
    pub pid: u32,
}

/// What the survey found and did.
#[derive(Debug, Default)]
pub struct Takeover {
    pub removed: Vec<DeadProcess>,
    /// Dead nodes whose resources could not be removed (e.g. another user's).
    pub not_removed: Vec<String>,
    /// Nodes this process may not inspect (another user's, most likely).
    pub inaccessible: usize,
}

/// Surveys the instance: refuses if a live usmd owns it, cleans the dead.
pub fn take_over(instance: &InstanceName) -> Result<Takeover, TakeoverError> {
    let own_uid = nix::unistd::Uid::effective().as_raw();
    if let Some(owner) = usm_shm_schema::owner::foreign_owner(instance, own_uid) {
        return Err(TakeoverError::OwnedByOther {
            instance: instance.to_string(),
            owner: owner.name,
        });
    }
    let config = instance.iceoryx2_config();
    let own_pid = std::process::id();
    let mut takeover = Takeover::default();
    let mut live_daemon = None;
    let mut dead = Vec::new();
    Node::<ipc::Service>::list(&config, |state| {
        match state {
            NodeState::Alive(view) => {
                if let Some(details) = view.details() {
                    let pid = details.process_id().value().unsigned_abs();
                    if details.name().as_str().starts_with("usmd-") && pid != own_pid {
                        live_daemon = Some(pid);
                    }
                }
            }
            NodeState::Dead(view) => dead.push(view),
            NodeState::Inaccessible(_) => takeover.inaccessible += 1,
            NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|cause| TakeoverError::List {
        instance: instance.to_string(),
        cause: format!("{cause:?}"),
    })?;
    if let Some(pid) = live_daemon {
        return Err(TakeoverError::AlreadyRunning {
            instance: instance.to_string(),
            pid,
        });
    }
    for view in dead {
        let (role, pid) = match view.details() {
            Some(details) => (
                details.name().as_str().to_string(),
                details.process_id().value().unsigned_abs(),
            ),
            None => ("unknown".to_string(), 0),
        };
        match view.blocking_remove_stale_resources(CLEANUP_WAIT) {
            Ok(()) => takeover.removed.push(DeadProcess { role, pid }),
            Err(cause) => takeover
                .not_removed
                .push(format!("{role} (pid {pid}): {cause:?}")),
        }
    }
    Ok(takeover)
}
