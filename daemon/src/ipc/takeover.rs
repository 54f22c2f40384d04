//! Before a daemon takes an instance: is another one alive there (refuse,
//! naming its pid), or did dead processes leave their iceoryx2 resources
//! (remove them, say whose, go on)? Without this a crashed usmd's files
//! would block or confuse the next start.

use std::time::Duration;

use iceoryx2::node::{DeadNodeView, Node, NodeCleanupFailure, NodeState, NodeView};
use iceoryx2::prelude::{CallbackProgression, ipc};
use thiserror::Error;
use usm_shm_schema::InstanceName;
use usm_shm_schema::domain::is_daemon_node;
use usm_shm_schema::instance_dir::InstanceDir;

use super::DAEMON_NODE_PREFIX;

/// Longest wait for another process that is cleaning the same dead node.
const CLEANUP_WAIT: Duration = Duration::from_secs(2);

#[derive(Debug, Error)]
pub enum TakeoverError {
    #[error(
        "instance '{instance}' is already served by a running usmd (pid {pid}); stop it first, or use another --instance"
    )]
    AlreadyRunning { instance: String, pid: u32 },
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
    /// What dead processes left, removed or not.
    pub swept: DeadNodeSweep,
    /// Nodes this process may not inspect (another user's, most likely).
    pub inaccessible: usize,
}

impl Takeover {
    /// The pid of a usmd that died on this instance without stopping (its
    /// nodes were among the dead): the next one starts with the drive off.
    pub fn crashed_daemon(&self) -> Option<u32> {
        self.swept
            .removed
            .iter()
            .find(|dead| dead.role.starts_with(DAEMON_NODE_PREFIX))
            .map(|dead| dead.pid)
    }
}

/// Surveys the instance: refuses if a live usmd owns it, cleans the dead.
/// Its directory is open, which refused another user's instance in words.
pub fn take_over(dir: &InstanceDir) -> Result<Takeover, TakeoverError> {
    let instance = dir.instance();
    let own_pid = std::process::id();
    let mut takeover = Takeover::default();
    let mut live_daemon = None;
    let mut dead = Vec::new();
    list_nodes(instance, |state| match state {
        NodeState::Alive(view) if is_daemon_node(view.details()) => {
            let pid = view
                .details()
                .as_ref()
                .map(|d| d.process_id().value().unsigned_abs());
            live_daemon = pid.filter(|&pid| pid != own_pid).or(live_daemon);
        }
        NodeState::Alive(_) => {}
        NodeState::Dead(view) => dead.push(view),
        NodeState::Inaccessible(_) => takeover.inaccessible += 1,
        NodeState::Undefined(_) => {}
    })?;
    if let Some(pid) = live_daemon {
        return Err(TakeoverError::AlreadyRunning {
            instance: instance.to_string(),
            pid,
        });
    }
    takeover.swept = remove_dead(instance, dead, |view| {
        view.blocking_remove_stale_resources(CLEANUP_WAIT)
            .map(|()| true)
    });
    Ok(takeover)
}

/// What a sweep of the dead nodes of an instance removed, and what not.
#[derive(Debug, Default)]
pub struct DeadNodeSweep {
    pub removed: Vec<DeadProcess>,
    /// Dead nodes whose resources could not be removed (e.g. another user's).
    pub not_removed: Vec<String>,
}

/// Removes what processes that died while the daemon runs (a `kill -9`ed
/// usmctl) left on the instance, so their ports do not hold the services'
/// client and subscriber slots and no file outlives them. Does not wait
/// for a node another process is cleaning: the next sweep sees it again.
pub fn sweep_dead_nodes(instance: &InstanceName) -> Result<DeadNodeSweep, TakeoverError> {
    let mut dead = Vec::new();
    list_nodes(instance, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
    })?;
    Ok(remove_dead(instance, dead, |view| {
        match view.try_remove_stale_resources() {
            Ok(()) => Ok(true),
            Err(NodeCleanupFailure::AnotherInstanceIsCleaningUpTheNode) => Ok(false),
            Err(other) => Err(other),
        }
    }))
}

/// Every node of the instance, alive, dead or unreadable, to `visit`.
fn list_nodes(
    instance: &InstanceName,
    mut visit: impl FnMut(NodeState<ipc::Service>),
) -> Result<(), TakeoverError> {
    Node::<ipc::Service>::list(&instance.iceoryx2_config(), |state| {
        visit(state);
        CallbackProgression::Continue
    })
    .map_err(|cause| TakeoverError::List {
        instance: instance.to_string(),
        cause: format!("{cause:?}"),
    })
}

/// Removes each dead node's resources with `remove` (false: left for
/// another process that is removing them), saying whose they were.
fn remove_dead(
    instance: &InstanceName,
    dead: Vec<DeadNodeView<ipc::Service>>,
    remove: impl Fn(DeadNodeView<ipc::Service>) -> Result<bool, NodeCleanupFailure>,
) -> DeadNodeSweep {
    let mut sweep = DeadNodeSweep::default();
    for view in dead {
        let (role, pid) = match view.details() {
            Some(details) => (
                details.name().as_str().to_string(),
                details.process_id().value().unsigned_abs(),
            ),
            None => ("unknown".to_string(), 0),
        };
        // No details: killed while its node was created or cleaned.
        let result = if view.details().is_some() {
            remove(view)
        } else {
            remove_without_details(instance, &view)
        };
        match result {
            Ok(true) => sweep.removed.push(DeadProcess { role, pid }),
            Ok(false) => {}
            Err(cause) => sweep
                .not_removed
                .push(format!("{role} (pid {pid}): {cause:?}")),
        }
    }
    sweep
}

/// A node killed while it was being cleaned has a monitor but no details,
/// and iceoryx2 0.10 then cleans it with its global configuration, which
/// is not the instance's: it finds nothing and the files stay forever.
/// Cleaned with the instance's configuration (hidden iceoryx2 API, see
/// usm_shm_schema::iceoryx2_hidden), it loses its service and port entries
/// but may stop at its directory still holding files: those are then
/// removed by hand.
fn remove_without_details(
    instance: &InstanceName,
    view: &DeadNodeView<ipc::Service>,
) -> Result<bool, NodeCleanupFailure> {
    let config = instance.iceoryx2_config();
    match usm_shm_schema::iceoryx2_hidden::try_remove_dead_node_without_details(view, &config) {
        Ok(()) => Ok(true),
        Err(NodeCleanupFailure::AnotherInstanceIsCleaningUpTheNode) => Ok(false),
        Err(NodeCleanupFailure::InternalError | NodeCleanupFailure::ResourcesAlreadyCleanedUp) => {
            Ok(usm_shm_schema::domain::remove_dead_node_files(
                instance,
                view.id().value(),
            ))
        }
        Err(other) => Err(other),
    }
}
