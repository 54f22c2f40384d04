//! The gateway's zenoh configuration: a router that listens on localhost
//! unless told otherwise, finds no one by multicast, and notices a silent
//! peer within two seconds. A config file (zenoh's json5) adds what a site
//! needs: other endpoints, TLS, users and passwords, access control.

use std::path::Path;

use anyhow::{Context as _, Result, bail};
use usm_client::remote::exposure::{DEFAULT_LISTEN, effective_listen, mentions};
use usm_client::remote::zenoh_words;
use zenoh::Config;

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
        effective_listen(&config)
    } else {
        listen.to_vec()
    };
    let json = serde_json::to_string(&endpoints)?;
    insert(&mut config, "listen/endpoints", &json)?;
    Ok(config)
}

/// A `--listen` endpoint: `tcp/HOST:PORT` or `tls/HOST:PORT`, the
/// transports this build has (with zenoh's `?metadata` or `#config` after
/// it, if any). TLS takes its certificates from the config file.
pub fn parse_endpoint(text: &str) -> Result<String, String> {
    let refuse = || {
        format!(
            "'{text}' is not an endpoint to listen on: use tcp/IP:PORT such as {DEFAULT_LISTEN} \
             (tcp/0.0.0.0:7447 for every interface), or tls/IP:PORT with a --config that names \
             the certificates"
        )
    };
    let address = text
        .strip_prefix("tcp/")
        .or_else(|| text.strip_prefix("tls/"))
        .ok_or_else(refuse)?;
    let address = address.split(['?', '#']).next().unwrap_or_default();
    let (host, port) = address.rsplit_once(':').ok_or_else(refuse)?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(refuse());
    }
    Ok(text.to_string())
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
    use usm_client::remote::exposure::{listen_endpoints, openness_warning};

    #[test]
    fn endpoints_are_tcp_host_and_port() {
        for good in [
            "tcp/127.0.0.1:7447",
            "tcp/[::1]:7447",
            "tcp/bench2:7447",
            "tcp/0.0.0.0:0",
            "tls/0.0.0.0:7447",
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
    fn a_file_that_names_no_endpoint_listens_on_localhost() {
        let path = std::env::temp_dir().join(format!("usm-gw-empty-{}.json5", std::process::id()));
        std::fs::write(&path, "{ }").unwrap();
        let config = gateway_config(Some(&path), &[]);
        std::fs::remove_file(&path).unwrap();
        assert_eq!(listen_endpoints(&config.unwrap()), [DEFAULT_LISTEN]);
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
