//! Bad input to usm-gateway: one line that says what was wrong and what is
//! accepted, a non-zero exit, no panic. (Its running side is
//! tests/tests/gateway.rs, which needs this package's binary built, as
//! `cargo test --workspace` does for these tests.)

use std::process::Command;

fn refused(args: &[&str], code: i32, words: &str) {
    let output = Command::new(env!("CARGO_BIN_EXE_usm-gateway"))
        .args(args)
        .output()
        .expect("run usm-gateway");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(code), "{args:?}: {stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.contains(words), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
}

#[test]
fn bad_arguments_get_one_line_and_a_non_zero_exit() {
    refused(&["--host", "a/b"], 2, "cannot name a host in usm's keys");
    refused(&["--host", "*"], 2, "letters, digits");
    refused(&["--instance", "no such!"], 2, "instance");
    refused(&["--listen"], 2, "--listen");
    refused(
        &["--config", "/nonexistent/usm-gateway.json5"],
        1,
        "cannot read /nonexistent/usm-gateway.json5: No such file or directory",
    );
    refused(&["--listen", "nonsense"], 2, "use tcp/IP:PORT");
    refused(&["--listen", "tcp/127.0.0.1"], 2, "use tcp/IP:PORT");
}

#[test]
fn a_port_in_use_is_said_in_one_line() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("bind a port");
    let port = taken.local_addr().expect("address").port();
    refused(
        &["--listen", &format!("tcp/127.0.0.1:{port}")],
        1,
        &format!("cannot listen on tcp/127.0.0.1:{port}"),
    );
}

#[test]
fn a_config_that_is_not_json5_is_refused_in_one_line() {
    let path = std::env::temp_dir().join(format!("usm-gateway-bad-{}.json5", std::process::id()));
    std::fs::write(&path, "{ mode: \"router\", listen: [ }").expect("write the file");
    let shown = path.display().to_string();
    refused(
        &["--config", &shown],
        1,
        &format!("{shown} is not a zenoh configuration"),
    );
    let _ = std::fs::remove_file(&path);
}
