//! The gateway over TLS with client certificates (mutual TLS), as
//! dist/gateway/gateway-tls.json5 ships it: certificates the test's CA
//! signed get in, in the role their common name has; no certificate, or
//! one another CA signed, gets nowhere (docs/remote.md). Skipped, with the
//! reason, without the `openssl` command.

use std::process::Output;

use serde_json::Value;
use usm_tests::certificates::Certificates;
use usm_tests::gateway::Gateway;
use usm_tests::{Daemon, config_file, stderr, stdout, usmctl};

fn as_client(gateway: &Gateway, instance: &str, config: &str, args: &[&str]) -> Output {
    let endpoint = gateway.endpoint();
    let mut all = vec!["--connect", endpoint.as_str(), "--zenoh-config", config];
    all.extend_from_slice(args);
    usmctl(instance, &all)
}

fn refused(output: &Output, what: &str) -> String {
    assert!(!output.status.success(), "{what} was accepted");
    let words = stderr(output);
    assert_eq!(words.trim().lines().count(), 1, "{what}: {words}");
    words
}

#[test]
fn client_certificates_the_ca_signed_get_in_in_their_roles_and_no_one_else() {
    let Some(certificates) = Certificates::make("tls") else {
        return;
    };
    certificates.sign("ca", "alice", "clientAuth");
    certificates.sign("ca", "bob", "clientAuth");
    certificates.authority("other-ca");
    certificates.sign("other-ca", "eve", "clientAuth");
    // Eve's client trusts the right CA for the gateway: only the gateway's
    // check of her certificate can keep her out.
    let daemon = Daemon::start("rmttls", &[]);
    let instance = daemon.instance.clone();
    let shipped = include_str!("../../dist/gateway/gateway-tls.json5")
        .replace("/etc/usm/tls/ca.pem", &certificates.path("ca.pem"))
        .replace(
            "/etc/usm/tls/gateway.pem",
            &certificates.path("gateway.pem"),
        )
        .replace(
            "/etc/usm/tls/gateway-key.pem",
            &certificates.path("gateway-key.pem"),
        );
    let config = config_file("gwtls", &shipped);
    let gateway = Gateway::start_tls(&[&instance], &["--config", &config.display().to_string()]);
    gateway.wait_serving();

    // The operator moves the axis, over TLS.
    let bob = certificates.client_config("ca", Some("bob"));
    let moved = as_client(&gateway, &instance, &bob, &["setpoint", "36deg", "--wait"]);
    assert!(
        moved.status.success(),
        "{:?}: {}{}\n{}",
        moved.status,
        stdout(&moved),
        stderr(&moved),
        gateway.stderr()
    );
    usm_tests::assert_position_on_target(&instance, 1000);

    // The watcher reads and commands nothing.
    let alice = certificates.client_config("ca", Some("alice"));
    let status = as_client(&gateway, &instance, &alice, &["status", "--json"]);
    assert!(status.status.success(), "{}", stderr(&status));
    let status: Value = serde_json::from_str(&stdout(&status)).expect("status --json is JSON");
    usm_tests::assert_on_target(&status["position_counts"], 1000, &status.to_string());
    let disable = refused(
        &as_client(&gateway, &instance, &alice, &["disable"]),
        "disable as a watcher",
    );
    assert!(disable.contains("watch, not operate"), "{disable}");
    assert_eq!(usm_tests::status_json(&instance)["mode"], "enabled");

    // No certificate, or one another CA signed: no session at all.
    let nobody = certificates.client_config("ca", None);
    let eve = certificates.client_config("ca", Some("eve"));
    for (config, who) in [
        (&nobody, "no certificate"),
        (&eve, "another CA's certificate"),
    ] {
        let words = refused(&as_client(&gateway, &instance, config, &["status"]), who);
        assert!(words.contains("host unreachable"), "{who}: {words}");
    }
    // Nor plain TCP to the TLS port.
    let plain = gateway.endpoint().replace("tls/", "tcp/");
    let words = refused(
        &usmctl(&instance, &["--connect", &plain, "status"]),
        "plain tcp",
    );
    assert!(words.contains("host unreachable"), "{words}");
    let _ = std::fs::remove_file(&config);
}
