//! The remote path between two network hosts: two network namespaces the
//! test makes (tests/src/netns.rs), joined by a veth pair. Host A has an
//! axis and its gateway on 10.77.0.1; host B has its own axis and gateway,
//! joined to A's, and the operator's usmctl, which reaches A only over the
//! link. Skipped, with the reason, where the machine cannot make the
//! namespaces (not root, no `ip`): the listing, move and recording of the
//! far axis, a link taken down mid-move, and the secure gateway's users,
//! roles and restart.

use std::process::Output;
use std::time::{Duration, Instant};

use usm_tests::gateway::{
    Gateway, LIMIT, SLOW_MOVE, assert_reexecutes, credentials, secure_config, wait_arrived,
    wait_for_command,
};
use usm_tests::netns::{A_IP, TwoHosts};
use usm_tests::{Background, Daemon, config_file, run_bounded, stderr, stdout, usmctl_path};

/// `usmctl --connect ENDPOINT --instance INSTANCE args…` run on host `netns`.
fn usmctl_on(netns: &str, endpoint: &str, instance: &str, args: &[&str]) -> Output {
    let mut command = TwoHosts::command_in(netns, &usmctl_path());
    command
        .args(["--connect", endpoint, "--instance", instance])
        .args(args)
        .env_remove("USM_INSTANCE")
        .env_remove("USM_CONNECT")
        .env_remove("USM_ZENOH_CONFIG");
    run_bounded(command)
}

fn ok(output: Output, what: &str) -> String {
    assert!(
        output.status.success(),
        "{what} failed: {}{}",
        stdout(&output),
        stderr(&output)
    );
    stdout(&output)
}

#[test]
fn an_axis_on_another_host_is_listed_moved_and_recorded_over_the_link() {
    let Some(hosts) = TwoHosts::make("list") else {
        return;
    };
    let near = Daemon::start("nsB", &[]);
    let far = Daemon::start("nsA", &[]);
    let gateway_a = Gateway::start_in(Some(&hosts.a), A_IP, &[&far.instance], &[]);
    gateway_a.wait_serving();
    // B's gateway listens on B's own loopback and joins A's over the link.
    let joined = config_file(
        "nsjoin",
        &format!(
            r#"{{ connect: {{ endpoints: ["{}"] }} }}"#,
            gateway_a.endpoint()
        ),
    );
    let joined_path = joined.display().to_string();
    let gateway_b = Gateway::start_in(
        Some(&hosts.b),
        "127.0.0.1",
        &[&near.instance],
        &["--config", &joined_path],
    );
    gateway_b.wait_serving();
    let on_b =
        |instance: &str, args: &[&str]| usmctl_on(&hosts.b, &gateway_b.endpoint(), instance, args);

    let start = Instant::now();
    let listed = loop {
        let listed = ok(on_b(&near.instance, &["list"]), "list");
        if listed.lines().count() == 2 || start.elapsed() > LIMIT {
            break listed;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let mut expected = [
        format!("{}/{}", gateway_a.host, far.instance),
        format!("{}/{}", gateway_b.host, near.instance),
    ];
    expected.sort();
    assert_eq!(listed.lines().collect::<Vec<_>>(), expected);

    // A's axis from B, through both gateways and the link, recorded on B.
    let file = std::env::temp_dir().join(format!("{}.mcap", far.instance));
    let path = file.to_str().expect("temp paths are UTF-8");
    let endpoint = gateway_b.endpoint();
    let mut recorder = Background::start_as(
        TwoHosts::command_in(&hosts.b, &usmctl_path()),
        &far.instance,
        &["--connect", &endpoint, "record", path, "--duration", "3s"],
    );
    recorder.wait_for("recording instance");
    let moved = ok(
        on_b(&far.instance, &["move", "36deg", "--wait"]),
        "move 36deg --wait",
    );
    assert!(moved.contains("on target at"), "{moved}");
    let status: serde_json::Value =
        serde_json::from_str(&ok(on_b(&far.instance, &["status", "--json"]), "status"))
            .expect("status --json is JSON");
    usm_tests::assert_on_target(&status["position_counts"], 1000, &status.to_string());
    let exit = recorder.finish(None);
    assert!(exit.success(), "{}", recorder.stderr());
    assert!(
        recorder.stderr().contains("samples lost: 0"),
        "{}",
        recorder.stderr()
    );
    let _ = std::fs::remove_file(&joined);
    assert_reexecutes(&far.instance, &file);
}

#[test]
fn a_link_taken_down_mid_move_is_a_lost_connection_and_the_axis_finishes() {
    let Some(hosts) = TwoHosts::make("cut") else {
        return;
    };
    let daemon = Daemon::start("nscut", &[]);
    let instance = daemon.instance.clone();
    let gateway = Gateway::start_in(Some(&hosts.a), A_IP, &[&instance], &[]);
    gateway.wait_serving();
    let endpoint = gateway.endpoint();

    // 2500 counts at 30 deg/s: three seconds of move; the link goes down
    // half a second in.
    let mut mover = Background::start_as(
        TwoHosts::command_in(&hosts.b, &usmctl_path()),
        &instance,
        &[&["--connect", endpoint.as_str()][..], &SLOW_MOVE[..]].concat(),
    );
    wait_for_command(&instance, 1);
    std::thread::sleep(Duration::from_millis(500));
    hosts.cut();
    let exit = mover.finish(None);
    assert!(!exit.success(), "the move's wait ended well without a link");
    let words = mover.stderr();
    assert!(words.contains("connection lost"), "{words}");
    assert_eq!(words.trim().lines().count(), 1, "{words}");

    // The link's silence did not stop the axis: it arrives.
    let status = wait_arrived(&instance, 2500);
    assert_eq!(status["mode"], "enabled", "{status}");
}

/// The one-line error of a refused command, without a panic.
fn refused(output: &Output, what: &str) -> String {
    assert!(!output.status.success(), "{what} was accepted");
    let words = stderr(output);
    assert_eq!(words.trim().lines().count(), 1, "{what}: {words}");
    assert!(!words.contains("panicked"), "{what}: {words}");
    words
}

#[test]
fn the_secure_gateway_of_another_host_lets_in_its_users_alone_and_comes_back_after_a_kill() {
    let Some(hosts) = TwoHosts::make("acl") else {
        return;
    };
    let daemon = Daemon::start("nsacl", &[]);
    let instance = daemon.instance.clone();
    let (secure, users) = secure_config();
    let secure_path = secure.display().to_string();
    let mut gateway = Gateway::start_in(
        Some(&hosts.a),
        A_IP,
        &[&instance],
        &["--config", &secure_path],
    );
    gateway.wait_serving();
    let endpoint = gateway.endpoint();
    let alice = credentials("nsalice", "alice", "alice-watches");
    let bob = credentials("nsbob", "bob", "bob-operates");
    let mallory = credentials("nsmallory", "bob", "guessed");
    let (watch, operate, wrong) = (
        alice.display().to_string(),
        bob.display().to_string(),
        mallory.display().to_string(),
    );
    let from_b = |args: &[&str]| usmctl_on(&hosts.b, &endpoint, &instance, args);

    // From host B: no credentials, or a wrong password, open no session.
    for (who, args) in [
        ("no credentials", vec!["list"]),
        ("a wrong password", vec!["--zenoh-config", &wrong, "list"]),
    ] {
        let output = from_b(&args);
        let words = refused(&output, who);
        assert!(words.contains("host unreachable"), "{who}: {words}");
        assert!(!stdout(&output).contains(&instance), "{who} saw the axis");
    }
    // The watcher reads and commands nothing; the operator moves the axis.
    ok(
        from_b(&["--zenoh-config", &watch, "status"]),
        "status as a watcher",
    );
    let words = refused(
        &from_b(&["--zenoh-config", &watch, "disable"]),
        "disable as a watcher",
    );
    assert!(words.contains("watch, not operate"), "{words}");
    assert_eq!(usm_tests::status_json(&instance)["mode"], "enabled");
    ok(
        from_b(&["--zenoh-config", &operate, "setpoint", "36deg", "--wait"]),
        "setpoint as an operator",
    );
    usm_tests::assert_position_on_target(&instance, 1000);

    // Host A's gateway killed: B is told the host is unreachable; started
    // again, B reaches the axis again, and the daemon never noticed.
    gateway.kill();
    let words = refused(
        &from_b(&["--zenoh-config", &operate, "status"]),
        "status with the gateway down",
    );
    assert!(words.contains("host unreachable"), "{words}");
    gateway.restart();
    gateway.wait_serving();
    ok(
        from_b(&["--zenoh-config", &operate, "setpoint", "0deg", "--wait"]),
        "setpoint after the restart",
    );
    let local = usm_tests::status_json(&instance);
    assert_eq!(local["mode"], "enabled", "{local}");
    assert_eq!(local["fault"], "none", "{local}");
    for path in [secure, users, alice, bob, mallory] {
        let _ = std::fs::remove_file(path);
    }
}
