//! A command its sender was told had failed does not move the axis later.
//! Held up behind a daemon that stopped answering (SIGSTOP, the loop's
//! stall fault off so that the axis stays enabled), the gateway says so
//! for the command under way, sends none of those that waited past
//! `QUEUE_WAIT_LIMIT` behind it, and the daemon, running again, carries
//! out none of the requests whose client had stopped waiting; nor one
//! from a local usmctl that said "not responding".

use std::time::Duration;

use nix::sys::signal::Signal;
use serde_json::Value;
use usm_tests::gateway::{Gateway, LIMIT};
use usm_tests::{Daemon, status_json, stderr, usmctl, usmctl_path};
use zenoh::Wait;

#[test]
fn commands_given_up_on_behind_a_stopped_daemon_are_not_carried_out_later() {
    let daemon = Daemon::start_stoppable("abandon");
    let instance = daemon.instance.clone();
    let gateway = Gateway::start(&instance);
    gateway.wait_serving();
    let before = status_json(&instance);
    let session = gateway.client();
    let key = gateway.key(&instance, "command");

    daemon.signal(Signal::SIGSTOP);
    let replies: Vec<_> = [10, 20, 30]
        .iter()
        .map(|degrees| {
            session
                .get(&key)
                .payload(format!(
                    r#"{{"command":"setpoint","position":"{degrees}deg"}}"#
                ))
                .timeout(LIMIT)
                .wait()
                .expect("send a query")
        })
        .collect();
    let words: Vec<String> = replies
        .iter()
        .enumerate()
        .map(|(n, replies)| {
            let reply = replies
                .recv()
                .unwrap_or_else(|_| panic!("command {n} got no reply: {}", gateway.stderr()));
            match reply.result() {
                Ok(sample) => panic!(
                    "command {n} was accepted from a stopped daemon: {:?}",
                    sample.payload().try_to_string()
                ),
                Err(refusal) => refusal
                    .payload()
                    .try_to_string()
                    .unwrap_or_default()
                    .to_string(),
            }
        })
        .collect();
    daemon.signal(Signal::SIGCONT);

    assert!(words[0].contains("is not responding"), "{words:?}");
    for later in &words[1..] {
        assert!(
            later.starts_with("not sent: it waited") && later.contains("send it again"),
            "{words:?}"
        );
    }
    // The two behind it were refused by the queue's limit when their turn
    // came (the words say so), not sent to wait out a timeout of their own.

    // Running again, the daemon answers (status waits for it), and the
    // stale requests leave no trace on the axis.
    std::thread::sleep(Duration::from_millis(300));
    let after = status_json(&instance);
    for field in ["setpoint_counts", "last_command_id", "mode"] {
        assert_eq!(after[field], before[field], "{field}: {after}");
    }
    assert_eq!(after["mode"], Value::from("enabled"), "{after}");
    daemon.wait_for_log("were not carried out (the last: SetpointAbsolute 10)");
    // And counted where the operator looks.
    let abandoned = abandoned_in_stats(&instance);
    assert!(abandoned >= 1, "{abandoned}");
    let text = usmctl(&instance, &["stats"]);
    assert!(
        String::from_utf8_lossy(&text.stdout).contains(&format!("{abandoned} abandoned")),
        "{}",
        String::from_utf8_lossy(&text.stdout)
    );
}

/// `commands.abandoned` of `usmctl stats --json`, once a statistics
/// sample (published about once a second) counts any; 0 after 5 s.
fn abandoned_in_stats(instance: &str) -> u64 {
    let mut abandoned = 0;
    for _ in 0..50 {
        let out = usmctl(instance, &["stats", "--json"]);
        assert!(out.status.success(), "{}", stderr(&out));
        let stats: Value = serde_json::from_slice(&out.stdout).expect("stats --json prints JSON");
        abandoned = stats["commands"]["abandoned"]
            .as_u64()
            .expect("an abandoned count");
        if abandoned > 0 {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    abandoned
}

#[test]
fn a_local_command_that_timed_out_is_not_carried_out_later() {
    let daemon = Daemon::start_stoppable("abandonl");
    let before = status_json(&daemon.instance);

    daemon.signal(Signal::SIGSTOP);
    let timed_out = usmctl(&daemon.instance, &["setpoint", "10deg"]);
    daemon.signal(Signal::SIGCONT);
    assert_eq!(timed_out.status.code(), Some(1), "{}", stderr(&timed_out));
    assert!(
        stderr(&timed_out).contains("is not responding"),
        "{}",
        stderr(&timed_out)
    );

    std::thread::sleep(Duration::from_millis(300));
    let after = status_json(&daemon.instance);
    for field in ["setpoint_counts", "last_command_id", "mode"] {
        assert_eq!(after[field], before[field], "{field}: {after}");
    }
}

/// The daemon's own check, not the sweep of dead clients: a client that
/// gave up on a command and lives on (a script that caught the error, the
/// Python package) has its request still queued, and the daemon must see
/// that nobody waits for the answer any more. The usmctl of the test above
/// exits, and the dead-client sweep alone keeps that axis still.
#[test]
fn a_command_a_living_client_stopped_waiting_for_is_not_carried_out() {
    let daemon = Daemon::start_stoppable("abandonv");
    let before = status_json(&daemon.instance);
    let mut axis = usm_client::Axis::open(&daemon.instance).expect("open the instance");

    daemon.signal(Signal::SIGSTOP);
    let timed_out = axis.move_to(usm_client::Position::parse("10deg").expect("a position"));
    daemon.signal(Signal::SIGCONT);
    let words = match timed_out {
        Ok(ticket) => panic!("a stopped daemon accepted the move: {ticket:?}"),
        Err(error) => error.to_string(),
    };
    assert!(words.contains("is not responding"), "{words}");

    daemon.wait_for_log("were not carried out (the last: SetpointAbsolute 10)");
    let after = status_json(&daemon.instance);
    for field in ["setpoint_counts", "last_command_id", "mode"] {
        assert_eq!(after[field], before[field], "{field}: {after}");
    }
    // Still open, the client is answered again.
    let state = axis.state().expect("the state after the daemon runs again");
    assert_eq!(
        Some(state.setpoint_counts),
        before["setpoint_counts"].as_i64()
    );
}

/// Starts `usmctl args…` against a stopped daemon and kills it within its
/// 2 s wait for the answer: it has sent the request and dies without
/// taking it back (as under Ctrl-C or the OOM killer).
fn kill_while_it_waits(daemon: &Daemon, args: &[&str]) {
    daemon.signal(Signal::SIGSTOP);
    let mut client = std::process::Command::new(usmctl_path())
        .args(["--instance", &daemon.instance])
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start usmctl");
    std::thread::sleep(Duration::from_secs(1));
    client.kill().expect("kill usmctl");
    client.wait().expect("reap usmctl");
    daemon.signal(Signal::SIGCONT);
    std::thread::sleep(Duration::from_millis(300));
}

#[test]
fn a_command_from_a_client_killed_while_it_waited_is_not_carried_out() {
    let daemon = Daemon::start_stoppable("abandonk");
    let before = status_json(&daemon.instance);
    kill_while_it_waits(&daemon, &["setpoint", "20deg"]);
    // It found the client dead (and with it its request) before
    // answering: without that sweep the axis moved (to 556 counts).
    daemon.wait_for_log("removed what a dead process left");
    let after = status_json(&daemon.instance);
    for field in ["setpoint_counts", "last_command_id", "mode"] {
        assert_eq!(after[field], before[field], "{field}: {after}");
    }
}

#[test]
fn a_setting_from_a_client_killed_while_it_waited_is_not_applied() {
    let daemon = Daemon::start_stoppable("abandons");
    let settings = |daemon: &Daemon| {
        let out = usmctl(&daemon.instance, &["get", "--json"]);
        assert!(out.status.success(), "{}", stderr(&out));
        serde_json::from_slice::<Value>(&out.stdout).expect("get --json prints JSON")
    };
    let before = settings(&daemon);
    assert_ne!(before["controller"]["kp"], Value::from(7.0), "{before}");
    kill_while_it_waits(&daemon, &["set", "kp=7"]);
    // It found the client dead (and with it its request) before
    // answering.
    daemon.wait_for_log("removed what a dead process left");
    let after = settings(&daemon);
    assert_eq!(after, before);
    // The same request from a client that waits is applied: the check
    // above could not pass merely because `set` failed.
    let applied = usmctl(&daemon.instance, &["set", "kp=7"]);
    assert!(applied.status.success(), "{}", stderr(&applied));
    assert_eq!(settings(&daemon)["controller"]["kp"], Value::from(7.0));
}
