//! The remote path between two network hosts: two network namespaces the
//! test makes (tests/src/netns.rs), joined by a veth pair. Host A has an
//! axis and its gateway on 10.77.0.1; host B has its own axis and gateway,
//! joined to A's, and the operator's usmctl, which reaches A only over the
//! link. Skipped, with the reason, where the machine cannot make the
//! namespaces (not root, no `ip`).

use std::process::Output;
use std::time::{Duration, Instant};

use usm_tests::gateway::{Gateway, LIMIT};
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
    let verified = usm_tests::usmctl(&far.instance, &["replay", "--verify", path]);
    let _ = std::fs::remove_file(&file);
    let _ = std::fs::remove_file(&joined);
    assert!(
        verified.status.success() && stdout(&verified).starts_with("reproduced:"),
        "{}{}",
        stdout(&verified),
        stderr(&verified)
    );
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
        &[
            "--connect",
            &endpoint,
            "move",
            "90deg",
            "--velocity",
            "30deg/s",
            "--wait",
            "--timeout",
            "20s",
        ],
    );
    let start = Instant::now();
    while usm_tests::status_json(&instance)["last_command_id"].as_u64() < Some(1) {
        assert!(
            start.elapsed() < LIMIT,
            "the move never reached the daemon: {}",
            mover.stderr()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    hosts.cut();
    let exit = mover.finish(None);
    assert!(!exit.success(), "the move's wait ended well without a link");
    let words = mover.stderr();
    assert!(words.contains("connection lost"), "{words}");
    assert_eq!(words.trim().lines().count(), 1, "{words}");

    // The link's silence did not stop the axis: it arrives.
    let start = Instant::now();
    let mut status = usm_tests::status_json(&instance);
    while (status["position_counts"].as_i64().unwrap_or(0) - 2500).abs()
        > usm_tests::on_target_counts()
    {
        assert!(start.elapsed() < LIMIT, "the axis never arrived: {status}");
        std::thread::sleep(Duration::from_millis(50));
        status = usm_tests::status_json(&instance);
    }
    assert_eq!(status["mode"], "enabled", "{status}");
}
