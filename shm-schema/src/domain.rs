//! Housekeeping of an instance's iceoryx2 domain (its file prefix).
//!
//! iceoryx2 keeps one persistent management segment per domain in
//! `/dev/shm` (a node counter) and never removes it, and the files of a
//! node killed while it was being created are invisible to its clean-up.
//! Because every instance has its own domain, the last process of an
//! instance to leave removes both, so a stopped instance leaves no files.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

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
    remove_orphan_node_files(instance);
    // SAFETY: the segment only holds the counter that seeds new node ids of
    // this instance, and no node of the instance exists. A process that
    // creates a node at this very moment re-creates the segment; its node id
    // stays unique because it also holds the process id and creation time.
    unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&config) }
        .unwrap_or(false)
}

/// Removes the node files of the instance that belong to no listed node: a
/// monitor context without its monitor, a node directory holding only
/// `node.details`, left by a process killed halfway through creating its
/// node. Called only when no node of the instance exists.
fn remove_orphan_node_files(instance: &InstanceName) {
    remove_orphan_node_files_in(&node_dir(instance), &instance.file_prefix());
}

/// Where iceoryx2 keeps the instance's node files (monitors, and one
/// directory per node id).
fn node_dir(instance: &InstanceName) -> PathBuf {
    PathBuf::from(instance.iceoryx2_config().global.node_dir().to_string())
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

fn remove_orphan_node_files_in(node_dir: &Path, prefix: &str) {
    // Instance names may hold '_': "usm_x_" also begins the files of
    // instance "x_y" ("usm_x_y_…"). Ours continue with a stem (node id,
    // hash or "node") that has no '_' before its first '.'.
    let ours = |name: &OsStr| {
        name.to_str()
            .and_then(|name| name.strip_prefix(prefix))
            .and_then(|rest| rest.split_once('.'))
            .is_some_and(|(stem, _)| {
                !stem.is_empty() && stem.bytes().all(|b| b.is_ascii_alphanumeric())
            })
    };
    remove_files_in(node_dir, ours);
    let Ok(entries) = std::fs::read_dir(node_dir) else {
        return;
    };
    // One directory per node id; a node's files all carry its prefix. The
    // directory was our node's if it held ours; if another's, it is not empty.
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() && remove_files_in(&path, ours) {
            let _ = std::fs::remove_dir(&path);
        }
    }
}

/// Removes the files of one dead node of the instance by hand: its
/// directory's files and its monitor. For a node that iceoryx2 lists as
/// dead but cannot clean (one killed while it was being created or cleaned
/// has no details, and the clean-up then stops at its non-empty directory).
/// Returns true if a file was removed.
pub fn remove_dead_node_files(instance: &InstanceName, node_id: u128) -> bool {
    let node_dir = node_dir(instance);
    let prefix = instance.file_prefix();
    let own_dir = node_dir.join(node_id.to_string());
    let in_dir = remove_files_in(&own_dir, |name| name.to_string_lossy().starts_with(&prefix));
    let _ = std::fs::remove_dir(&own_dir);
    let monitor = format!("{prefix}{node_id}.");
    let monitors = remove_files_in(&node_dir, |name| {
        name.to_string_lossy().starts_with(&monitor)
    });
    in_dir || monitors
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orphans_of_one_instance_are_removed_and_not_those_of_a_longer_name() {
        let dir = std::env::temp_dir().join(format!("usm-orphans-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("111")).unwrap();
        std::fs::create_dir_all(dir.join("222")).unwrap();
        let ours = [
            "usm_x_333.node_monitor_context",
            "111/usm_x_node.details",
            "111/usm_x_4bb7eb85.service_tag",
        ];
        // Instance "x_y" shares the prefix "usm_x_"; its node 222 is alive.
        let theirs = [
            "usm_x_y_222.node_monitor",
            "usm_x_y_222.node_monitor_context",
            "222/usm_x_y_node.details",
            "usm_other_5.node_monitor",
        ];
        for name in ours.iter().chain(&theirs) {
            std::fs::write(dir.join(name), b"").unwrap();
        }
        remove_orphan_node_files_in(&dir, "usm_x_");
        for name in ours {
            assert!(!dir.join(name).exists(), "{name} was left");
        }
        assert!(
            !dir.join("111").exists(),
            "the emptied node directory stays"
        );
        for name in theirs {
            assert!(dir.join(name).exists(), "{name} was removed");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
