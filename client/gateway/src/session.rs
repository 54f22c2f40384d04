//! The gateway's zenoh configuration: a router that listens on localhost
//! unless told otherwise, finds no one by multicast, and notices a silent
//! peer within two seconds. A config file (zenoh's json5) adds what a site
//! needs: other endpoints, TLS, users and passwords, access control.

use std::path::Path;

use anyhow::{Context as _, Result, bail};
use usm_client::remote::zenoh_words;
use zenoh::Config;

/// Where the gateway listens when neither --listen nor the file says.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// What the gateway sets unless the file does (json5 key path, value).
const DEFAULTS: [(&str, &str); 6] = [
    ("mode", "\"router\""),
    // How long a silent peer lives, ms: a remote client sees the gateway
    // gone this long after a cut (zenoh's default is 10 s).
    ("transport/link/tx/lease", "2000"),
    ("scouting/multicast/enabled", "false"),
    ("scouting/gossip/enabled", "false"),
    // usm's own tick times and sequence numbers are in every sample.
    ("timestamping/enabled", "false"),
    ("adminspace/enabled", "false"),
];

/// The configuration from `file` (if any), the defaults where it says
/// nothing, and `listen` instead of its endpoints when given.
pub fn gateway_config(file: Option<&Path>, listen: &[String]) -> Result<Config> {
    let mut config = match file {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Config::from_json5(&text).map_err(|error| {
                anyhow::anyhow!(
                    "{} is not a zenoh configuration (json5, https://zenoh.io/docs/manual/configuration/): {}",
                    path.display(),
                    zenoh_words(&error)
                )
            })?
        }
        None => Config::default(),
    };
    // A key the file leaves out still has zenoh's default (as has every
    // key without a file), so the file's own choices stay.
    for (key, value) in DEFAULTS {
        if !mentions(&config, key) {
            insert(&mut config, key, value)?;
        }
    }
    let endpoints: Vec<String> = if listen.is_empty() {
        match listen_endpoints(&config) {
            endpoints if file.is_some() && !endpoints.is_empty() => endpoints,
            _ => vec![DEFAULT_LISTEN.to_string()],
        }
    } else {
        listen.to_vec()
    };
    let json = serde_json::to_string(&endpoints)?;
    insert(&mut config, "listen/endpoints", &json)?;
    Ok(config)
}

/// The endpoints the configuration listens on.
pub fn listen_endpoints(config: &Config) -> Vec<String> {
    config
        .get_json("listen/endpoints")
        .ok()
        .and_then(|json| serde_json::from_str::<serde_json::Value>(&json).ok())
        .map(|value| match value {
            // A plain list, or one per mode ({"router": [...], ...}).
            serde_json::Value::Array(list) => strings(&list),
            serde_json::Value::Object(by_mode) => by_mode
                .get("router")
                .and_then(|list| list.as_array())
                .map(|list| strings(list))
                .unwrap_or_default(),
            _ => Vec::new(),
        })
        .unwrap_or_default()
}

fn strings(list: &[serde_json::Value]) -> Vec<String> {
    list.iter()
        .filter_map(|item| item.as_str().map(str::to_string))
        .collect()
}

/// Whether an endpoint is reachable from this host alone.
pub fn is_local(endpoint: &str) -> bool {
    let Some((protocol, address)) = endpoint.split_once('/') else {
        return false;
    };
    if protocol == "unixsock-stream" {
        return true;
    }
    // tcp/127.0.0.1:7447, tcp/[::1]:7447, tcp/localhost:7447 (no '#…' metadata counts).
    let address = address.split(['#', '?']).next().unwrap_or(address);
    let host = match address.rsplit_once(':') {
        Some((host, _port)) => host.trim_start_matches('[').trim_end_matches(']'),
        None => address,
    };
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// What makes an endpoint off this host safe: who may connect is checked
/// (users and passwords, or TLS with client certificates) and what they may
/// do is limited (access control). The words of what is missing, if any.
pub fn openness_warning(config: &Config) -> Option<String> {
    let open: Vec<String> = listen_endpoints(config)
        .into_iter()
        .filter(|endpoint| !is_local(endpoint))
        .collect();
    if open.is_empty() {
        return None;
    }
    let set = |key: &str| {
        config
            .get_json(key)
            .is_ok_and(|json| json != "null" && json != "\"\"" && json != "false")
    };
    let passwords = set("transport/auth/usrpwd/dictionary_file");
    let certificates = set("transport/link/tls/enable_mtls");
    let access_control = set("access_control/enabled");
    let mut missing = Vec::new();
    if !passwords && !certificates {
        missing.push("no authentication (transport/auth/usrpwd or TLS with enable_mtls)");
    }
    if !access_control {
        missing.push("no access control (access_control, roles watch and operate)");
    }
    if missing.is_empty() {
        return None;
    }
    Some(format!(
        "listening openly on {}: {}; anyone who reaches it can watch and command every axis (docs/remote.md)",
        open.join(", "),
        missing.join(", ")
    ))
}

/// A `--listen` endpoint: `tcp/HOST:PORT`, the one transport this build
/// has (with zenoh's `?metadata` or `#config` after it, if any).
pub fn parse_endpoint(text: &str) -> Result<String, String> {
    let refuse = || {
        format!(
            "'{text}' is not an endpoint to listen on: use tcp/IP:PORT such as {DEFAULT_LISTEN} \
             (tcp/0.0.0.0:7447 for every interface)"
        )
    };
    let address = text.strip_prefix("tcp/").ok_or_else(refuse)?;
    let address = address.split(['?', '#']).next().unwrap_or_default();
    let (host, port) = address.rsplit_once(':').ok_or_else(refuse)?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(refuse());
    }
    Ok(text.to_string())
}

fn mentions(config: &Config, key: &str) -> bool {
    // A key the file left out reads as its default, so compare with one.
    let default = Config::default().get_json(key).ok();
    config.get_json(key).ok() != default
}

fn insert(config: &mut Config, key: &str, value: &str) -> Result<()> {
    if let Err(error) = config.insert_json5(key, value) {
        bail!(
            "cannot set {key} = {value} in the zenoh configuration: {}",
            zenoh_words(&error)
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_endpoints_are_told_from_open_ones() {
        for local in [
            "tcp/127.0.0.1:7447",
            "tcp/[::1]:7447",
            "tcp/localhost:7447",
            "unixsock-stream//run/usm/gateway.sock",
        ] {
            assert!(is_local(local), "{local}");
        }
        for open in [
            "tcp/0.0.0.0:7447",
            "tcp/[::]:7447",
            "tcp/192.0.2.10:7447",
            "nonsense",
        ] {
            assert!(!is_local(open), "{open}");
        }
    }

    #[test]
    fn endpoints_are_tcp_host_and_port() {
        for good in [
            "tcp/127.0.0.1:7447",
            "tcp/[::1]:7447",
            "tcp/bench2:7447",
            "tcp/0.0.0.0:0",
        ] {
            assert_eq!(parse_endpoint(good).as_deref(), Ok(good));
        }
        for bad in [
            "nonsense",
            "tcp/127.0.0.1",
            "udp/127.0.0.1:7447",
            "tcp/:7447",
            "tcp/h:70000",
        ] {
            let refused = parse_endpoint(bad).unwrap_err();
            assert!(refused.contains("use tcp/IP:PORT"), "{refused}");
        }
    }

    #[test]
    fn by_default_it_listens_on_localhost_and_warns_of_nothing() {
        let config = gateway_config(None, &[]).unwrap();
        assert_eq!(listen_endpoints(&config), [DEFAULT_LISTEN]);
        assert_eq!(openness_warning(&config), None);
        assert_eq!(config.get_json("mode").unwrap(), "\"router\"");
    }

    #[test]
    fn an_open_endpoint_without_authentication_or_access_control_is_warned_of() {
        let config = gateway_config(None, &["tcp/0.0.0.0:7447".to_string()]).unwrap();
        let warning = openness_warning(&config).unwrap();
        assert!(warning.contains("tcp/0.0.0.0:7447"), "{warning}");
        assert!(warning.contains("no authentication"), "{warning}");
        assert!(warning.contains("no access control"), "{warning}");
    }
}
