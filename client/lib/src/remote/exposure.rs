//! Who can reach a gateway: the endpoints it listens on, whether they are
//! off this host, and whether a configuration that opens them also checks
//! who connects and limits what they do. The gateway warns at start, and
//! `usmctl doctor` on its host, from the same words.

use std::path::Path;

use zenoh::Config;

use super::zenoh_words;

/// Where a gateway listens when neither `--listen` nor its file says.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// Where a gateway started with `config` (and no `--listen`) listens: the
/// file's endpoints when it names any, else localhost alone (zenoh's own
/// default for a router would be every interface).
pub fn effective_listen(config: &Config) -> Vec<String> {
    match listen_endpoints(config) {
        endpoints if mentions(config, "listen/endpoints") && !endpoints.is_empty() => endpoints,
        _ => vec![DEFAULT_LISTEN.to_string()],
    }
}

/// Whether the configuration sets `key` (a key left out reads as zenoh's
/// default, so it is compared with one).
pub fn mentions(config: &Config, key: &str) -> bool {
    // A key the file left out reads as its default, so compare with one.
    let default = Config::default().get_json(key).ok();
    config.get_json(key).ok() != default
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
    // Access control that allows what no rule names lets anyone in.
    let access_control = set("access_control/enabled")
        && config
            .get_json("access_control/default_permission")
            .is_ok_and(|json| json == "\"deny\"");
    let mut missing = Vec::new();
    if !passwords && !certificates {
        missing.push("no authentication (transport/auth/usrpwd or TLS with enable_mtls)");
    }
    if !access_control {
        missing.push(
            "no access control that denies by default (access_control, roles watch and operate)",
        );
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

/// The warning for a gateway started with the configuration file at
/// `path` (as usm-gateway.service starts it), if it listens openly.
pub fn file_openness(path: &Path) -> Result<Option<String>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|error| format!("cannot read {}: {error}", path.display()))?;
    let mut config = Config::from_json5(&text).map_err(|error| {
        format!(
            "{} is not a zenoh configuration: {}",
            path.display(),
            zenoh_words(&error)
        )
    })?;
    let endpoints = serde_json::to_string(&effective_listen(&config)).unwrap_or_default();
    config
        .insert_json5("listen/endpoints", &endpoints)
        .map_err(|error| zenoh_words(&error))?;
    Ok(openness_warning(&config))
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
    fn a_file_is_judged_as_the_gateway_would_listen() {
        let path = std::env::temp_dir().join(format!("usm-exposure-{}.json5", std::process::id()));
        std::fs::write(&path, "{ }").unwrap();
        assert_eq!(file_openness(&path), Ok(None));
        std::fs::write(&path, r#"{ listen: { endpoints: ["tcp/0.0.0.0:7447"] } }"#).unwrap();
        let warning = file_openness(&path).unwrap().unwrap();
        assert!(warning.contains("no authentication"), "{warning}");
        for secure in [
            include_str!("../../../../dist/gateway/gateway-secure.json5"),
            include_str!("../../../../dist/gateway/gateway-tls.json5"),
        ] {
            std::fs::write(&path, secure).unwrap();
            assert_eq!(file_openness(&path), Ok(None));
        }
        std::fs::remove_file(&path).unwrap();
    }
}
