//! Instance names and the iceoryx2 services that live under them.
//!
//! Every instance (one axis, or one test) gets its own service names
//! (`usm/<instance>/…`), its own iceoryx2 file prefix (`usm_<instance>_`, in
//! /dev/shm) and its own iceoryx2 directory (crate::instance_dir), so two
//! instances never meet and an instance's files can be told apart on disk.

use std::path::Path;

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, SemanticString, ServiceName};
use thiserror::Error;

/// Instance used when neither `--instance` nor `USM_INSTANCE` is given.
pub const DEFAULT_INSTANCE: &str = "default";

/// Environment variable that names the instance for `usmd` and `usmctl`.
pub const INSTANCE_ENV: &str = "USM_INSTANCE";

pub(crate) const MAX_INSTANCE_LEN: usize = 32;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum InstanceNameError {
    #[error(
        "instance name '{0}' is not valid: use 1 to 32 characters from A-Z, a-z, 0-9, '-' and '_'"
    )]
    Invalid(String),
}

/// A validated instance name: 1–32 characters of `[A-Za-z0-9_-]`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct InstanceName(String);

impl InstanceName {
    pub fn new(name: &str) -> Result<InstanceName, InstanceNameError> {
        let valid = !name.is_empty()
            && name.len() <= MAX_INSTANCE_LEN
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
        if valid {
            Ok(InstanceName(name.to_string()))
        } else {
            Err(InstanceNameError::Invalid(name.to_string()))
        }
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Prefix of every iceoryx2 file this instance creates.
    pub fn file_prefix(&self) -> String {
        format!("usm_{}_", self.0)
    }

    /// The iceoryx2 configuration of this instance, built in code so that no
    /// config file is looked up (and no warning about a missing one printed).
    /// Its root is the instance's directory, which every process of this
    /// user derives alike ([`crate::instance_dir::instance_root`]).
    pub fn iceoryx2_config(&self) -> Config {
        self.iceoryx2_config_at(&crate::instance_dir::instance_root(self))
    }

    /// The configuration with its root at `root`.
    pub(crate) fn iceoryx2_config_at(&self, root: &Path) -> Config {
        let mut config = Config::default();
        // An instance name is at most 32 safe characters, which FileName always accepts.
        if let Ok(prefix) = FileName::new(self.file_prefix().as_bytes()) {
            config.global.prefix = prefix;
        }
        // The roots instance_root() derives are short, absolute and UTF-8
        // (checked there), which iceoryx2's Path always accepts.
        if let Some(root) = crate::instance_dir::iceoryx2_path(root) {
            config.global.set_root_path(&root);
        }
        // Dead nodes are removed by usm's own code, not iceoryx2's: a dead
        // usmd's nodes are how the next usmd learns that it crashed, and
        // starts in safe mode, so only usmd removes those (its start-up
        // survey, its sweeps); every other node is removed by the next
        // process that creates one (`channel::create_node`).
        config.global.node.cleanup_dead_nodes_on_creation = false;
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        config.global.service.cleanup_dead_nodes_on_open = false;
        config
    }

    pub fn services(&self) -> ServiceNames {
        ServiceNames::new(self)
    }
}

impl core::fmt::Display for InstanceName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The service names of one instance.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// Publish-subscribe of [`crate::StateSample`], one per tick.
    pub state: String,
    /// Request-response of [`crate::CommandRequest`] → [`crate::CommandReply`].
    pub command: String,
    /// Publish-subscribe of [`crate::ControllerSnapshot`], once a second.
    pub snapshot: String,
    /// Publish-subscribe of [`crate::InfoSample`], once, kept as history.
    pub info: String,
    /// Publish-subscribe of [`crate::CommandLogEntry`], one per answered request.
    pub command_log: String,
    /// Publish-subscribe of [`crate::StatsSample`], once a second, kept as history.
    pub stats: String,
    /// Publish-subscribe of [`crate::DoctorSample`], once at start, kept as history.
    pub doctor: String,
    /// Publish-subscribe of [`crate::ModeEvent`], one per change of mode or fault.
    pub events: String,
    /// Request-response of [`crate::parameters::ParameterRequest`] →
    /// [`crate::parameters::ParameterReply`]: `usmctl set` and `get`.
    pub parameters: String,
    /// Publish-subscribe of [`crate::trajectory::TrajectoryPoint`]: `usmctl track file`.
    pub trajectory: String,
}

impl ServiceNames {
    fn new(instance: &InstanceName) -> ServiceNames {
        ServiceNames {
            state: format!("usm/{instance}/state"),
            command: format!("usm/{instance}/command"),
            snapshot: format!("usm/{instance}/snapshot"),
            info: format!("usm/{instance}/info"),
            command_log: format!("usm/{instance}/command-log"),
            stats: format!("usm/{instance}/stats"),
            doctor: format!("usm/{instance}/doctor"),
            events: format!("usm/{instance}/events"),
            parameters: format!("usm/{instance}/parameters"),
            trajectory: format!("usm/{instance}/trajectory"),
        }
    }

    /// iceoryx2's form of a name made by [`ServiceNames::new`]; those are
    /// always valid service names.
    pub fn service_name(name: &str) -> Option<ServiceName> {
        ServiceName::new(name).ok()
    }
}

/// Deepest state buffer a subscriber may ask for: four seconds of ticks, so
/// a recorder on a loaded machine loses nothing; the publisher overwrites a
/// subscriber's oldest sample rather than blocking.
pub const STATE_SUBSCRIBER_BUFFER: usize = 4096;

/// The buffer interactive clients (status, watch, setpoint --wait) use: one second.
pub const STATE_CLIENT_BUFFER: usize = 1024;

/// Samples a new subscriber receives at once, so `status` has an answer
/// without waiting for the next tick.
pub const STATE_HISTORY: usize = 1;

/// Subscribers the state service accepts (status, watch, recorders, …).
pub const STATE_MAX_SUBSCRIBERS: usize = 8;

/// Snapshots, command-log entries: buffer of each subscriber.
pub const SIDE_CHANNEL_BUFFER: usize = 64;

/// Clients the command service accepts at once.
pub const COMMAND_MAX_CLIENTS: usize = 16;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instance_names_are_checked() {
        for good in ["default", "axis-1", "X_2", "a", &"z".repeat(32)] {
            assert!(InstanceName::new(good).is_ok(), "{good}");
        }
        for bad in ["", "a/b", "a b", "ä", "../x", &"z".repeat(33)] {
            let error = InstanceName::new(bad).expect_err(bad).to_string();
            assert!(error.contains("1 to 32 characters"), "{error}");
        }
    }

    #[test]
    fn instances_have_separate_names_and_prefixes() {
        let a = InstanceName::new("a").unwrap();
        let b = InstanceName::new("b").unwrap();
        assert_ne!(a.services(), b.services());
        assert_eq!(a.services().state, "usm/a/state");
        assert!(ServiceNames::service_name(&a.services().command).is_some());
        assert_eq!(
            a.iceoryx2_config().global.prefix.to_string(),
            "usm_a_".to_string()
        );
        assert_ne!(a.iceoryx2_config(), b.iceoryx2_config());
    }
}
