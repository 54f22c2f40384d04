//! The zenoh key expressions of usm: `usm/<host>/<instance>/<topic>`, and
//! the host names that may stand in them.

use usm_shm_schema::RejectReason;
use zenoh::bytes::Encoding;

/// What the gateway publishes for each instance, and the queryable it
/// answers commands on.
pub const STATE: &str = "state";
pub const EVENTS: &str = "events";
pub const STATS: &str = "stats";
pub const DOCTOR: &str = "doctor";
pub const INFO: &str = "info";
pub const COMMAND: &str = "command";
/// For recorders: the controller snapshots (about once a second) and the
/// daemon's log of the commands it answered.
pub const SNAPSHOT: &str = "snapshot";
pub const COMMAND_LOG: &str = "command_log";
/// The gateway's own counters for the instance (states passed and lost,
/// commands), once a second.
pub const GATEWAY: &str = "gateway";

/// A refusal's encoding: `text/plain`, with the daemon's reason by name as
/// its schema when the daemon refused (`text/plain;reason=DriveDisabled`).
pub fn refusal_encoding(reason: Option<RejectReason>) -> Encoding {
    match reason {
        Some(reason) => Encoding::TEXT_PLAIN.with_schema(format!("reason={reason:?}")),
        None => Encoding::TEXT_PLAIN,
    }
}

/// The reason a refusal's encoding names (see [`refusal_encoding`]).
pub fn reason_of(encoding: &str) -> Option<RejectReason> {
    let name = encoding.split_once(";reason=")?.1;
    RejectReason::ALL
        .iter()
        .copied()
        .find(|reason| format!("{reason:?}") == name)
}

/// The liveliness key of every axis of every host: `usm/*/*`.
pub const EVERY_AXIS: &str = "usm/*/*";

/// `usm/<host>/<instance>/<topic>`.
pub fn topic(host: &str, instance: &str, topic: &str) -> String {
    format!("usm/{host}/{instance}/{topic}")
}

/// The liveliness token of an instance the gateway serves: `usm/<host>/<instance>`.
pub fn instance_token(host: &str, instance: &str) -> String {
    format!("usm/{host}/{instance}")
}

/// The liveliness token of the gateway itself: `usm/<host>`.
pub fn host_token(host: &str) -> String {
    format!("usm/{host}")
}

/// A host name as one chunk of a key expression: letters, digits, '-',
/// '_' and '.', as hostnames and instance names have them; none of zenoh's
/// '*', '$', '#', '?' or '/'.
pub fn parse_host(text: &str) -> Result<String, String> {
    let ok = !text.is_empty() && text.len() <= 64 && text.chars().all(fits_a_key);
    if ok {
        Ok(text.to_string())
    } else {
        Err(format!(
            "'{text}' cannot name a host in usm's keys: use 1 to 64 letters, digits, '-', '_' or '.'"
        ))
    }
}

/// A character a host name may have in a key.
fn fits_a_key(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')
}

/// This machine's host name (the kernel's), made fit for a key: other
/// characters become '-'.
pub fn this_host() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let name: String = name
        .trim()
        .chars()
        .take(64)
        .map(|c| if fits_a_key(c) { c } else { '-' })
        .collect();
    if name.is_empty() {
        "localhost".to_string()
    } else {
        name
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hosts_that_would_change_a_key_are_refused() {
        assert_eq!(parse_host("bench-2.lab").as_deref(), Ok("bench-2.lab"));
        for bad in ["", "a/b", "*", "a*", "$x", "a#b", "a?b", "two words"] {
            assert!(parse_host(bad).is_err(), "{bad}");
        }
        assert!(parse_host(&"h".repeat(65)).is_err());
        assert!(parse_host(&this_host()).is_ok());
    }

    #[test]
    fn keys_have_the_documented_shape() {
        assert_eq!(topic("h1", "x", STATE), "usm/h1/x/state");
        assert_eq!(instance_token("h1", "x"), "usm/h1/x");
        assert_eq!(host_token("h1"), "usm/h1");
    }

    #[test]
    fn a_refusals_reason_goes_in_its_encoding_and_comes_back() {
        for reason in RejectReason::ALL {
            let encoding = refusal_encoding(Some(*reason)).to_string();
            assert_eq!(reason_of(&encoding), Some(*reason), "{encoding}");
        }
        assert_eq!(
            refusal_encoding(Some(RejectReason::DriveDisabled)).to_string(),
            "text/plain;reason=DriveDisabled"
        );
        assert_eq!(reason_of(&refusal_encoding(None).to_string()), None);
        assert_eq!(reason_of("text/plain;reason=Nonsense"), None);
    }
}
