//! Axes on other hosts, through their `usm-gateway` over zenoh
//! (docs/remote.md): connect to a gateway, list every axis it makes
//! reachable, and open one as a [`crate::Axis`]. The wire carries the
//! gateway's documented JSON; a program gets the same types as over shared
//! memory. No local shared memory is touched on this path.

mod axis;
pub mod exposure;
mod feed;
pub mod keys;
mod recording;

use std::path::{Path, PathBuf};
use std::time::Duration;

use thiserror::Error;
use zenoh::{Config, Session, Wait};

pub use crate::remote_error::{RemoteError, ZenohCause, ZenohError, zenoh_words};
pub use axis::{Accepted, COMMAND_TIMEOUT, QUEUE_WAIT_LIMIT, RemoteAxis};
pub use recording::{RecordingFeeds, RemoteInfo};

/// How long `list` and a host lookup wait for the gateways' answers.
pub const DISCOVERY_WAIT: Duration = Duration::from_secs(1);

/// How long a client may be silent before the gateway drops it, ms; the
/// gateway's own lease (2 s) is how soon a client notices a cut.
const CLIENT_LEASE_MS: &str = "2000";

/// How long opening a session may take, ms.
const OPEN_TIMEOUT_MS: &str = "3000";

/// Where to reach the gateways: an endpoint (`tcp/HOST:PORT`), a zenoh
/// configuration file (json5: endpoints, TLS, user and password), or both
/// (the endpoint replaces the file's).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RemoteTarget {
    pub endpoint: Option<String>,
    pub config_file: Option<PathBuf>,
}

#[derive(Debug, Error)]
pub enum RemoteConnectError {
    #[error("cannot read the zenoh configuration {}", path.display())]
    ReadConfig {
        path: PathBuf,
        #[source]
        cause: std::io::Error,
    },
    #[error(
        "{} is not a zenoh configuration (json5, https://zenoh.io/docs/manual/configuration/): {words}",
        path.display()
    )]
    BadConfig { path: PathBuf, words: String },
    #[error(
        "'{0}' is not an endpoint to connect to: use tcp/HOST:PORT, such as tcp/192.0.2.10:7447, or tls/HOST:PORT with --zenoh-config naming the certificates (a usm-gateway listens on port 7447 unless told otherwise)"
    )]
    BadEndpoint(String),
    #[error("cannot set {key} in the zenoh configuration: {words}")]
    Setting { key: &'static str, words: String },
    #[error(
        "no endpoint to connect to: give --connect tcp/HOST:PORT, or a zenoh configuration file with connect/endpoints"
    )]
    NoEndpoint,
    #[error(
        "host unreachable: no usm-gateway answered at {endpoints} (nothing listens there, the network is down, or the gateway refused these credentials)"
    )]
    Unreachable {
        endpoints: String,
        #[source]
        cause: ZenohCause,
    },
}

/// Opening a remote axis failed.
#[derive(Debug, Error)]
pub enum RemoteOpenError {
    #[error(
        "no usm-gateway reachable through {via} serves instance '{instance}'{on} (`usmctl --connect … list` shows what is there)",
        on = host.as_ref().map(|host| format!(" on host '{host}'")).unwrap_or_default()
    )]
    NotFound {
        via: String,
        instance: String,
        host: Option<String>,
    },
    #[error(
        "instance '{instance}' runs on several hosts ({}): say which with --host",
        hosts.join(", ")
    )]
    Ambiguous {
        instance: String,
        hosts: Vec<String>,
    },
    #[error(
        "the usm-gateway of host '{host}' serves instance '{instance}' in usm schema {gateway}, and this client speaks schema {client}: use a client of the same usm release as the gateway and daemon there"
    )]
    Schema {
        host: String,
        instance: String,
        gateway: u64,
        client: u32,
    },
    #[error(transparent)]
    Remote(#[from] RemoteError),
}

/// One axis a gateway serves.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct RemoteAxisName {
    pub host: String,
    pub instance: String,
}

/// A client session to one or more gateways.
pub struct Remote {
    session: Session,
    /// The endpoints, for the operator's words.
    via: String,
}

impl Remote {
    /// Connects; fails at once when no gateway answers.
    pub fn connect(target: &RemoteTarget) -> Result<Remote, RemoteConnectError> {
        let config = client_config(target)?;
        let via = connect_endpoints(&config).join(", ");
        let session =
            zenoh::open(config)
                .wait()
                .map_err(|cause| RemoteConnectError::Unreachable {
                    endpoints: via.clone(),
                    cause: ZenohCause::new(cause),
                })?;
        Ok(Remote { session, via })
    }

    /// The endpoints this session reaches the gateways through.
    pub fn via(&self) -> &str {
        &self.via
    }

    /// Every axis of every reachable host, sorted.
    pub fn list(&self) -> Result<Vec<RemoteAxisName>, RemoteError> {
        self.axes(keys::EVERY_AXIS)
    }

    /// Opens `instance` on `host`, or on whichever host serves it.
    pub fn axis(
        &self,
        host: Option<&str>,
        instance: &usm_shm_schema::InstanceName,
    ) -> Result<RemoteAxis, RemoteOpenError> {
        Ok(self.axis_with_info(host, instance)?.0)
    }

    /// [`Self::axis`], with the daemon's info that opening it asked of the
    /// gateway (a recorder needs it at once).
    pub fn axis_with_info(
        &self,
        host: Option<&str>,
        instance: &usm_shm_schema::InstanceName,
    ) -> Result<(RemoteAxis, RemoteInfo), RemoteOpenError> {
        let pattern = keys::instance_token(host.unwrap_or("*"), instance.as_str());
        let found = self.axes(&pattern)?;
        let host = match found.as_slice() {
            [] => {
                return Err(RemoteOpenError::NotFound {
                    via: self.via.clone(),
                    instance: instance.to_string(),
                    host: host.map(str::to_string),
                });
            }
            [one] => one.host.clone(),
            several => {
                return Err(RemoteOpenError::Ambiguous {
                    instance: instance.to_string(),
                    hosts: several.iter().map(|axis| axis.host.clone()).collect(),
                });
            }
        };
        let axis = RemoteAxis::open(self.session.clone(), host, instance)?;
        // A gateway of another release sends states and snapshots whose
        // fields this client would misread: refuse it by name, once.
        let info = axis.info()?;
        match info.schema_version {
            Some(gateway) if gateway == u64::from(usm_shm_schema::SCHEMA_VERSION) => {
                Ok((axis, info))
            }
            Some(gateway) => Err(RemoteOpenError::Schema {
                host: axis.host().to_string(),
                instance: instance.to_string(),
                gateway,
                client: usm_shm_schema::SCHEMA_VERSION,
            }),
            None => Err(RemoteError::Unreadable {
                host: axis.host().to_string(),
                what: "the info",
                words: "it names no schema_version".to_string(),
            }
            .into()),
        }
    }

    fn axes(&self, pattern: &str) -> Result<Vec<RemoteAxisName>, RemoteError> {
        let replies = self
            .session
            .liveliness()
            .get(pattern)
            .timeout(DISCOVERY_WAIT)
            .wait()
            .map_err(|cause| zenoh_error("ask which axes are there", cause))?;
        let mut found = Vec::new();
        while let Ok(reply) = replies.recv() {
            let Ok(sample) = reply.result() else { continue };
            let mut chunks = sample.key_expr().as_str().split('/');
            if let (Some("usm"), Some(host), Some(instance), None) =
                (chunks.next(), chunks.next(), chunks.next(), chunks.next())
            {
                found.push(RemoteAxisName {
                    host: host.to_string(),
                    instance: instance.to_string(),
                });
            }
        }
        found.sort();
        found.dedup();
        Ok(found)
    }
}

/// The client's configuration: the file's (if any), client mode, no
/// scouting, the endpoint given.
fn client_config(target: &RemoteTarget) -> Result<Config, RemoteConnectError> {
    let mut config = match &target.config_file {
        Some(path) => read_config(path)?,
        None => Config::default(),
    };
    let mut set = |key: &'static str, value: &str| {
        config
            .insert_json5(key, value)
            .map_err(|error| RemoteConnectError::Setting {
                key,
                words: zenoh_words(&error),
            })
    };
    set("mode", "\"client\"")?;
    set("scouting/multicast/enabled", "false")?;
    set("scouting/gossip/enabled", "false")?;
    set("transport/link/tx/lease", CLIENT_LEASE_MS)?;
    // A host that drops the packets fails in this time, not zenoh's 10 s.
    set("transport/unicast/open_timeout", OPEN_TIMEOUT_MS)?;
    if let Some(endpoint) = &target.endpoint {
        let endpoint = parse_connect_endpoint(endpoint)?;
        let json = serde_json::to_string(&[endpoint]).unwrap_or_default();
        set("connect/endpoints", &json)?;
    }
    if connect_endpoints(&config).is_empty() {
        return Err(RemoteConnectError::NoEndpoint);
    }
    Ok(config)
}

fn read_config(path: &Path) -> Result<Config, RemoteConnectError> {
    let text = std::fs::read_to_string(path).map_err(|cause| RemoteConnectError::ReadConfig {
        path: path.to_path_buf(),
        cause,
    })?;
    Config::from_json5(&text).map_err(|error| RemoteConnectError::BadConfig {
        path: path.to_path_buf(),
        words: zenoh_words(&error),
    })
}

/// `tcp/HOST:PORT` or `tls/HOST:PORT`, the transports this build has, with
/// zenoh's `?metadata` or `#config` after it, if any.
pub fn parse_connect_endpoint(text: &str) -> Result<String, RemoteConnectError> {
    let refuse = || RemoteConnectError::BadEndpoint(text.to_string());
    let (protocol, address) = text.split_once('/').ok_or_else(refuse)?;
    if protocol != "tcp" && protocol != "tls" {
        return Err(refuse());
    }
    let address = address.split(['?', '#']).next().unwrap_or_default();
    let (host, port) = address.rsplit_once(':').ok_or_else(refuse)?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(refuse());
    }
    Ok(text.to_string())
}

/// The endpoints a configuration connects to (a plain list, or one per mode).
fn connect_endpoints(config: &Config) -> Vec<String> {
    let value = config
        .get_json("connect/endpoints")
        .ok()
        .and_then(|json| serde_json::from_str::<serde_json::Value>(&json).ok());
    let list = match &value {
        Some(serde_json::Value::Array(list)) => list.as_slice(),
        Some(serde_json::Value::Object(by_mode)) => by_mode
            .get("client")
            .and_then(|list| list.as_array())
            .map(Vec::as_slice)
            .unwrap_or_default(),
        _ => &[],
    };
    list.iter()
        .filter_map(|item| item.as_str().map(str::to_string))
        .collect()
}

pub(crate) fn zenoh_error(what: &str, cause: ZenohError) -> RemoteError {
    RemoteError::Zenoh {
        what: what.to_string(),
        cause: ZenohCause::new(cause),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_checked_before_zenoh_sees_them() {
        for good in [
            "tcp/127.0.0.1:7447",
            "tcp/[::1]:7447",
            "tcp/bench2.lab:7447",
            "tls/bench2.lab:7447",
        ] {
            assert_eq!(parse_connect_endpoint(good).ok().as_deref(), Some(good));
        }
        for bad in [
            "",
            "127.0.0.1:7447",
            "udp/h:7447",
            "tcp/h",
            "tcp/:7447",
            "tcp/h:99999",
        ] {
            let error = parse_connect_endpoint(bad).unwrap_err().to_string();
            assert!(error.contains("use tcp/HOST:PORT"), "{bad}: {error}");
        }
    }

    #[test]
    fn the_client_configuration_is_a_quiet_client_of_the_endpoint() {
        let target = RemoteTarget {
            endpoint: Some("tcp/127.0.0.1:7447".into()),
            config_file: None,
        };
        let config = client_config(&target).unwrap();
        assert_eq!(config.get_json("mode").unwrap(), "\"client\"");
        assert_eq!(connect_endpoints(&config), ["tcp/127.0.0.1:7447"]);
        assert_eq!(
            config.get_json("scouting/multicast/enabled").unwrap(),
            "false"
        );
        let none = client_config(&RemoteTarget::default()).unwrap_err();
        assert!(
            none.to_string().contains("--connect tcp/HOST:PORT"),
            "{none}"
        );
    }

    #[test]
    fn a_bad_file_is_named() {
        let path =
            std::env::temp_dir().join(format!("usm-remote-bad-{}.json5", std::process::id()));
        std::fs::write(&path, "{ mode: ").unwrap();
        let error = client_config(&RemoteTarget {
            endpoint: None,
            config_file: Some(path.clone()),
        })
        .unwrap_err()
        .to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(error.contains(&path.display().to_string()), "{error}");
        assert!(error.contains("not a zenoh configuration"), "{error}");
    }
}
