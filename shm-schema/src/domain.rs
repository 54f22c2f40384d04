//! Housekeeping of an instance's iceoryx2 domain (its directory and its
//! file prefix in /dev/shm): whether any node of it is left, and removing
//! by hand what a dead node left that iceoryx2 cannot remove. The removal
//! of the whole domain once unused is [`crate::instance_dir::InstanceDir`]'s.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeDetails, NodeState, NodeView};
use iceoryx2::prelude::{CallbackProgression, ipc};

use crate::owner::SHM_DIR;
use crate::services::InstanceName;

/// True if the domain of `config` holds no node, live or dead (public
/// iceoryx2 listing). False when the nodes cannot be listed.
pub(crate) fn has_no_nodes(config: &Config) -> bool {
    // No node directory: no node was ever created (e.g. a refused client).
    if !Path::new(config.global.node_dir().as_str()).exists() {
        return true;
    }
    let mut nodes = 0usize;
    let listed = Node::<ipc::Service>::list(config, |_: NodeState<ipc::Service>| {
        nodes += 1;
        CallbackProgression::Continue
    });
    listed.is_ok() && nodes == 0
}

/// Every usmd node's name starts so (`usmd-telemetry`, `usmd-commands`).
pub const DAEMON_NODE_PREFIX: &str = "usmd-";

/// Whether a node is one of usmd's (its details name it `usmd-…`).
pub fn is_daemon_node(details: &Option<NodeDetails>) -> bool {
    details
        .as_ref()
        .is_some_and(|details| details.name().as_str().starts_with(DAEMON_NODE_PREFIX))
}

/// In place of iceoryx2's own clean-up (switched off, see
/// `iceoryx2_config`), done before every node is created: removes what dead
/// clients left, so their ports give back the services' slots, but leaves a
/// dead usmd's nodes to the next usmd, which reads them and starts in safe
/// mode.
pub(crate) fn remove_dead_clients(instance: &InstanceName) {
    remove_unfinished_segments(Path::new(SHM_DIR), instance, UNFINISHED_AFTER);
    let _ = Node::<ipc::Service>::list(&instance.iceoryx2_config(), |state| {
        if let NodeState::Dead(view) = state
            && !is_daemon_node(view.details())
        {
            // Another process cleaning it at the same time is no failure.
            let _ = view.try_remove_stale_resources();
        }
        CallbackProgression::Continue
    });
}

/// The pid of a usmd that died on this instance while no usmd has taken
/// over yet (its dead nodes are still there, and no live usmd's).
pub fn dead_daemon(instance: &InstanceName) -> Option<u32> {
    let (mut dead, mut alive) = (None, false);
    let _ = Node::<ipc::Service>::list(&instance.iceoryx2_config(), |state| {
        match state {
            NodeState::Alive(view) => alive |= is_daemon_node(view.details()),
            NodeState::Dead(view) if is_daemon_node(view.details()) => {
                dead = view
                    .details()
                    .as_ref()
                    .map(|details| details.process_id().value().unsigned_abs());
            }
            _ => {}
        }
        CallbackProgression::Continue
    });
    dead.filter(|_| !alive)
}

/// A segment still empty this long after it was made has lost its maker:
/// iceoryx2 sizes a segment microseconds after creating it.
const UNFINISHED_AFTER: Duration = Duration::from_millis(250);

/// Removes the instance's shared-memory segments that a process died in
/// the middle of creating: still of length 0 once `after` has passed since
/// they were made (a younger one is waited for, once, at most `after`).
/// iceoryx2 0.10, cleaning a dead node's ports, opens each of its
/// connections and waits without end for one of length 0 to be sized (its
/// `MappingSizeIsZero` case has no timeout): a `usmctl` killed between
/// creating and sizing one hung every later client of the instance.
/// Returns how many were removed.
fn remove_unfinished_segments(dir: &Path, instance: &InstanceName, after: Duration) -> usize {
    let (removed, youngest) = remove_empty_segments_older_than(dir, instance, after);
    match youngest {
        Some(age) => {
            std::thread::sleep(after.saturating_sub(age));
            removed + remove_empty_segments_older_than(dir, instance, after).0
        }
        None => removed,
    }
}

/// One pass of [`remove_unfinished_segments`]: how many were removed, and
/// the age of the youngest empty segment left because it was too young.
fn remove_empty_segments_older_than(
    dir: &Path,
    instance: &InstanceName,
    after: Duration,
) -> (usize, Option<Duration>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (0, None);
    };
    let prefix = instance.file_prefix();
    let now = SystemTime::now();
    let (mut removed, mut youngest) = (0, None::<Duration>);
    for entry in entries.flatten() {
        if !entry.file_name().to_string_lossy().starts_with(&prefix) {
            continue;
        }
        let Ok(metadata) = entry.metadata() else {
            continue;
        };
        if !metadata.is_file() || metadata.len() != 0 {
            continue;
        }
        // A clock step backwards makes it look new: it waits one round.
        let age = metadata
            .modified()
            .ok()
            .and_then(|modified| now.duration_since(modified).ok())
            .unwrap_or(Duration::ZERO);
        if age < after {
            youngest = Some(youngest.map_or(age, |y| y.min(age)));
        } else if std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    (removed, youngest)
}

/// Where iceoryx2 keeps the instance's node files (monitors, and one
/// directory per node id).
fn node_dir(instance: &InstanceName) -> PathBuf {
    PathBuf::from(instance.iceoryx2_config().global.node_dir().as_str())
}

/// Removes the files in `dir` whose names `wanted` picks; true if any.
fn remove_files_in(dir: &Path, wanted: impl Fn(&OsStr) -> bool) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    let mut removed = false;
    for entry in entries.flatten() {
        if entry.path().is_file() && wanted(&entry.file_name()) {
            removed |= std::fs::remove_file(entry.path()).is_ok();
        }
    }
    removed
}

/// Removes the instance's connection segments from `dir` (/dev/shm): for
/// the last process of the instance, once no node of it is left, when
/// every connection is an orphan. iceoryx2 0.10 removes a connection when
/// both its ports let go of it; after clients were killed mid-exchange
/// (the sweeps found nodes without details: killed while being created or
/// cleaned) one outlived the daemon, in 1 of 40 runs of the killed-client
/// test under load. Matched exactly: the prefix, a 40-digit service hash
/// and `_` (an instance `a` does not take instance `a_b`'s). True if any
/// was removed.
pub(crate) fn remove_orphan_connections(dir: &Path, instance: &InstanceName) -> bool {
    let prefix = instance.file_prefix();
    remove_files_in(dir, |name| {
        let Some(rest) = name.to_str().and_then(|name| name.strip_prefix(&prefix)) else {
            return false;
        };
        let bytes = rest.as_bytes();
        bytes.len() > SERVICE_HASH_LEN
            && bytes[..SERVICE_HASH_LEN].iter().all(u8::is_ascii_hexdigit)
            && bytes[SERVICE_HASH_LEN] == b'_'
            && rest.ends_with(".connection")
    })
}

/// Hex digits of the service hash in iceoryx2's segment names.
const SERVICE_HASH_LEN: usize = 40;

/// Removes the files of one dead node of the instance by hand: its
/// directory (the instance's alone) and its monitor. For a node that
/// iceoryx2 lists as dead but cannot clean (one killed while it was being
/// cleaned has no details, and the clean-up then stops at its non-empty
/// directory). Returns true if a file was removed.
pub fn remove_dead_node_files(instance: &InstanceName, node_id: u128) -> bool {
    let node_dir = node_dir(instance);
    let own_dir = node_dir.join(node_id.to_string());
    let in_dir = own_dir.is_dir() && std::fs::remove_dir_all(&own_dir).is_ok();
    let monitor = format!("{}{node_id}.", instance.file_prefix());
    let monitors = remove_files_in(&node_dir, |name| {
        name.to_string_lossy().starts_with(&monitor)
    });
    in_dir || monitors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_instances_empty_segments_are_removed_once_old_enough() {
        let instance = InstanceName::new(&format!("unfinished-{}", std::process::id())).unwrap();
        let dir = std::env::temp_dir().join(format!("usm-unfinished-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let prefix = instance.file_prefix();
        let empty = dir.join(format!("{prefix}1_2.connection"));
        let sized = dir.join(format!("{prefix}3_4.connection"));
        let foreign = dir.join("usm_another_5_6.connection");
        std::fs::write(&empty, b"").unwrap();
        std::fs::write(&sized, b"data").unwrap();
        std::fs::write(&foreign, b"").unwrap();
        // Too young at first: waited for, then removed.
        let removed = remove_unfinished_segments(&dir, &instance, Duration::from_millis(50));
        assert_eq!(removed, 1);
        assert!(!empty.exists());
        assert!(sized.exists() && foreign.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_the_instances_connections_are_removed_once_it_is_left() {
        let instance = InstanceName::new(&format!("orphans-{}", std::process::id())).unwrap();
        let dir = std::env::temp_dir().join(format!("usm-orphans-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let hash = "b9fc73e5c1f646968758453273c6c65cb372831b";
        let prefix = instance.file_prefix();
        let own = dir.join(format!("{prefix}{hash}_1584_7922.connection"));
        let kept = [
            // Another instance whose name begins with this one's and `_`.
            format!("{prefix}x_{hash}_1_2.connection"),
            format!("{prefix}{hash}_1584.data"),
            format!("usm_another_{hash}_1_2.connection"),
        ]
        .map(|name| dir.join(name));
        for path in kept.iter().chain([&own]) {
            std::fs::write(path, b"segment").unwrap();
        }
        assert!(remove_orphan_connections(&dir, &instance));
        assert!(!own.exists());
        assert!(kept.iter().all(|path| path.exists()), "{kept:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_dead_nodes_files_are_removed_and_no_others() {
        let instance = InstanceName::new(&format!("dead-files-{}", std::process::id())).unwrap();
        let dir = crate::instance_dir::InstanceDir::open(&instance).unwrap();
        let nodes = node_dir(&instance);
        std::fs::create_dir_all(nodes.join("111")).unwrap();
        std::fs::create_dir_all(nodes.join("1112")).unwrap();
        let prefix = instance.file_prefix();
        let ours = [
            format!("{prefix}111.node_monitor"),
            format!("{prefix}111.node_monitor_context"),
            format!("111/{prefix}4bb7eb85.service_tag"),
        ];
        let theirs = [
            format!("{prefix}1112.node_monitor"),
            format!("1112/{prefix}node.details"),
        ];
        for name in ours.iter().chain(&theirs) {
            std::fs::write(nodes.join(name), b"").unwrap();
        }
        assert!(remove_dead_node_files(&instance, 111));
        for name in &ours {
            assert!(!nodes.join(name).exists(), "{name} was left");
        }
        assert!(!nodes.join("111").exists(), "the node's directory stays");
        for name in &theirs {
            assert!(nodes.join(name).exists(), "{name} was removed");
        }
        assert!(!remove_dead_node_files(&instance, 111));
        assert!(remove_dead_node_files(&instance, 1112));
        assert!(has_no_nodes(&instance.iceoryx2_config()));
        let root = dir.path().to_path_buf();
        drop(dir);
        assert!(!root.exists(), "{} stayed", root.display());
    }
}
