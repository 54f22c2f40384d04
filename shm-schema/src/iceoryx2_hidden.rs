//! The hidden iceoryx2 API usm calls (`testing::`, `__internal_*`), all of
//! it here: each call says why no public one of iceoryx2 0.10 does the job,
//! and the tests exercise each on a scratch instance, so an iceoryx2 upgrade
//! that changes or removes one fails here, loudly. Cargo.lock pins 0.10.0.

use iceoryx2::config::Config;
use iceoryx2::node::{DeadNodeView, NodeCleanupFailure, NodeDetails, NodeView};
use iceoryx2::prelude::ipc;

/// Removes the instance's node-counter segment (iceoryx2's "global
/// management segment", in /dev/shm under the instance's prefix), which
/// iceoryx2 creates with the first node of a domain and never removes.
/// It is POSIX shared memory, so removing the instance's directory does not
/// take it, and no public call or configuration option of 0.10 removes or
/// avoids it. Returns true if it removed it.
///
/// # Safety
///
/// No other process may use the instance's iceoryx2 domain meanwhile
/// (iceoryx2's own condition); [`crate::instance_dir::InstanceDir`] calls
/// it only when no other process holds the instance and no node is left.
pub unsafe fn remove_node_counter_segment(config: &Config) -> bool {
    unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(config) }
        .unwrap_or(false)
}

/// Removes what a dead node whose details are gone (one killed while it
/// was being cleaned) left, looked up with the instance's configuration.
/// The public [`DeadNodeView::try_remove_stale_resources`] cleans such a
/// node with `Config::global_config()`, whose root and prefix are not the
/// instance's: it finds nothing and the node stays listed forever. The
/// only public way to change that configuration,
/// `Config::setup_global_config_from_file`, works once per process and
/// from a file, and would change every other default of the process too.
pub fn try_remove_dead_node_without_details(
    view: &DeadNodeView<ipc::Service>,
    config: &Config,
) -> Result<(), NodeCleanupFailure> {
    let details = NodeDetails::__internal_new(&None, config);
    DeadNodeView::<ipc::Service>::__internal_try_remove_stale_resources(*view.id(), details)
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};
    use std::process::Command;

    use iceoryx2::node::{Node, NodeState};
    use iceoryx2::prelude::{CallbackProgression, NodeBuilder};

    use super::*;
    use crate::instance_dir::InstanceDir;
    use crate::services::InstanceName;

    /// Set in the child process of [`dying_node_process`]: the instance.
    const DYING_NODE_ENV: &str = "USM_TEST_DYING_NODE_INSTANCE";
    const DYING_NODE_TEST: &str = "iceoryx2_hidden::tests::dying_node_process";

    fn scratch(tag: &str) -> InstanceName {
        InstanceName::new(&format!("{tag}-{}", std::process::id())).unwrap()
    }

    fn shm_files(instance: &InstanceName) -> Vec<String> {
        std::fs::read_dir(crate::owner::SHM_DIR)
            .unwrap()
            .flatten()
            .map(|entry| entry.file_name().to_string_lossy().into_owned())
            .filter(|name| name.starts_with(&instance.file_prefix()))
            .collect()
    }

    fn dead_nodes(config: &Config) -> Vec<DeadNodeView<ipc::Service>> {
        let mut dead = Vec::new();
        Node::<ipc::Service>::list(config, |state| {
            if let NodeState::Dead(view) = state {
                dead.push(view);
            }
            CallbackProgression::Continue
        })
        .unwrap();
        dead
    }

    #[test]
    fn the_node_counter_segment_is_removed() {
        let instance = scratch("hidden-counter");
        let _dir = InstanceDir::open(&instance).unwrap();
        let config = instance.iceoryx2_config();
        drop(
            NodeBuilder::new()
                .config(&config)
                .create::<ipc::Service>()
                .unwrap(),
        );
        let segments = shm_files(&instance);
        assert!(
            segments.iter().any(|name| name.contains("global_mgmt")),
            "no node-counter segment among {segments:?}: iceoryx2 names or keeps it otherwise now"
        );
        assert!(unsafe { remove_node_counter_segment(&config) });
        assert_eq!(shm_files(&instance), Vec::<String>::new());
        assert!(!unsafe { remove_node_counter_segment(&config) });
    }

    /// Not a test of its own: the child process of the next test, which
    /// creates a node and exits without removing it (a process killed).
    #[test]
    fn dying_node_process() {
        let Some(name) = std::env::var_os(DYING_NODE_ENV) else {
            return;
        };
        let instance = InstanceName::new(&name.to_string_lossy()).unwrap();
        let dir = InstanceDir::open(&instance).unwrap();
        let node = NodeBuilder::new()
            .config(&instance.iceoryx2_config())
            .create::<ipc::Service>()
            .unwrap();
        eprintln!("node created");
        std::mem::forget(node);
        std::mem::forget(dir);
        std::process::exit(0);
    }

    #[test]
    fn a_dead_node_without_details_is_removed_with_the_instance_config() {
        let instance = scratch("hidden-dead");
        let dir = InstanceDir::open(&instance).unwrap();
        let child = Command::new(std::env::current_exe().unwrap())
            .args([DYING_NODE_TEST, "--exact", "--nocapture"])
            .env(DYING_NODE_ENV, instance.as_str())
            .output()
            .unwrap();
        let said = String::from_utf8_lossy(&child.stderr);
        assert!(said.contains("node created"), "child: {said}");
        let config = instance.iceoryx2_config();
        let dead = dead_nodes(&config);
        assert_eq!(dead.len(), 1, "{dead:?}");
        let node_id = dead[0].id().value();
        assert!(dead[0].details().is_some());

        // As if killed while being cleaned: the details are gone first.
        let node_dir = PathBuf::from(config.global.node_dir().as_str());
        let own_dir = node_dir.join(node_id.to_string());
        let details: Vec<PathBuf> = std::fs::read_dir(&own_dir)
            .unwrap()
            .flatten()
            .map(|entry| entry.path())
            .filter(|path| path.to_string_lossy().ends_with(".details"))
            .collect();
        assert_eq!(details.len(), 1, "node files: {own_dir:?}");
        std::fs::remove_file(&details[0]).unwrap();
        let dead = dead_nodes(&config);
        assert_eq!(dead.len(), 1);
        assert!(dead[0].details().is_none());

        // The public call cleans it with the global configuration and
        // finds nothing; if this fails, iceoryx2 does the job publicly now:
        // use it, and remove try_remove_dead_node_without_details.
        let _ = dead[0].clone().try_remove_stale_resources();
        assert_eq!(
            dead_nodes(&config).len(),
            1,
            "the public clean-up removed a dead node without details"
        );

        try_remove_dead_node_without_details(&dead[0], &config).unwrap();
        assert!(dead_nodes(&config).is_empty());
        assert!(!own_dir.exists(), "{} stayed", own_dir.display());
        let monitor = format!("{}{node_id}.", instance.file_prefix());
        let left: Vec<_> = std::fs::read_dir(&node_dir)
            .unwrap()
            .flatten()
            .filter(|entry| entry.file_name().to_string_lossy().starts_with(&monitor))
            .map(|entry| entry.path())
            .collect();
        assert_eq!(left, Vec::<PathBuf>::new());

        let root = dir.path().to_path_buf();
        drop(dir);
        assert!(!Path::new(&root).exists(), "{} stayed", root.display());
        assert_eq!(shm_files(&instance), Vec::<String>::new());
    }
}
