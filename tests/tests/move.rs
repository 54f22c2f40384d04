//! Moving the simulated motor with usmctl, as an operator does.

use std::time::{Duration, Instant};

use usm_shm_schema::{CommandKind, CommandReply, CommandRequest, PositionUnit};
use usm_tests::{
    Daemon, RawCommandClient, assert_on_target, assert_position_on_target, final_error_counts,
    leftover_files, on_target_counts, status_json, stderr, stdout, usmctl,
};

/// Sends each batch of requests back to back, without waiting in between
/// (at most 4: what the daemon allows in flight per client), then waits for
/// all of its replies; returns them in order.
fn exchange_batches(instance: &str, batches: &[Vec<CommandRequest>]) -> Vec<Vec<CommandReply>> {
    let raw = RawCommandClient::open(instance);
    let client = &raw.client;
    batches
        .iter()
        .map(|batch| {
            assert!(batch.len() <= 4, "at most 4 requests in flight");
            let pending: Vec<_> = batch
                .iter()
                .map(|request| client.send_copy(*request).unwrap())
                .collect();
            pending
                .iter()
                .map(|pending| {
                    let deadline = Instant::now() + Duration::from_secs(5);
                    loop {
                        if let Some(reply) = pending.receive().unwrap() {
                            return *reply.payload();
                        }
                        assert!(Instant::now() < deadline, "no reply");
                        std::thread::sleep(Duration::from_micros(100));
                    }
                })
                .collect()
        })
        .collect()
}

fn counts(kind: CommandKind, value: i64) -> CommandRequest {
    CommandRequest::new(kind, value as f64, PositionUnit::Counts)
}

#[test]
fn setpoint_36deg_wait_reaches_1000_counts() {
    let daemon = Daemon::start("move", &[]);
    let output = usmctl(&daemon.instance, &["setpoint", "36deg", "--wait"]);
    assert!(
        output.status.success(),
        "setpoint failed: {}",
        stderr(&output)
    );
    let text = stdout(&output);
    assert!(
        text.starts_with("reached 1000 counts (36.000°) in "),
        "{text}"
    );
    let final_error = final_error_counts(&text).unwrap_or(i64::MAX);
    assert!(final_error.abs() <= on_target_counts(), "{text}");

    let status = status_json(&daemon.instance);
    assert_on_target(&status["position_counts"], 1000, &status.to_string());
    assert_eq!(status["setpoint_counts"], 1000);
    assert_eq!(status["position_deg"], 36.0);
    assert_eq!(status["mode"], "enabled");
    assert_eq!(status["theta"].as_array().map(Vec::len), Some(4));
    assert_eq!(status["last_command_id"], 1);
}

#[test]
fn relative_moves_and_units_add_up() {
    let daemon = Daemon::start("rel", &[]);
    for (args, expected) in [
        (vec!["setpoint", "0.1rev", "--wait"], 1000),
        (vec!["setpoint", "--relative", "-250counts", "--wait"], 750),
        (
            vec!["setpoint", "--relative", "-1.5707963267948966rad", "--wait"],
            -1750,
        ),
        (vec!["setpoint", "0cnt", "--wait"], 0),
    ] {
        let output = usmctl(&daemon.instance, &args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
        assert!(
            stdout(&output).starts_with(&format!("reached {expected} counts")),
            "{args:?}: {}",
            stdout(&output)
        );
        // `--wait` settles within ±1 count; on a loaded machine skipped
        // ticks can leave a move one count past its target.
        let position = status_json(&daemon.instance)["position_counts"]
            .as_i64()
            .unwrap_or(i64::MAX);
        assert!((position - expected).abs() <= 1, "{args:?}: at {position}");
    }
}

#[test]
fn replies_to_relative_moves_carry_the_target_they_lead_to() {
    let daemon = Daemon::start("reltarget", &[]);
    let to = |value| counts(CommandKind::SetpointAbsolute, value);
    let by = |value| counts(CommandKind::SetpointRelative, value);
    // Sent together (mostly merged in one pass), and then each relative move
    // right after an absolute one, before the loop has shown it applied.
    let mut batches = vec![vec![to(500), by(100), by(100), by(-50)]];
    let mut expected = vec![vec![500, 600, 700, 650]];
    for round in 0..10 {
        let start = 40 * round - 200;
        batches.push(vec![to(start)]);
        expected.push(vec![start]);
        batches.push(vec![by(7)]);
        expected.push(vec![start + 7]);
        batches.push(vec![by(-3), by(1)]);
        expected.push(vec![start + 4, start + 5]);
    }
    let replies = exchange_batches(&daemon.instance, &batches);
    let mut last_id = 0;
    for (replies, expected) in replies.iter().zip(&expected) {
        for (reply, target) in replies.iter().zip(expected) {
            assert!(reply.is_accepted(), "{}", reply.reason_words());
            assert_eq!(reply.target_counts, *target, "{replies:?}");
            assert!(reply.command_id > last_id, "{replies:?}");
            last_id = reply.command_id;
        }
    }
    // The last reply's target is where the loop goes.
    let final_target = 40 * 9 - 200 + 5;
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let status = status_json(&daemon.instance);
        if status["last_command_id"] == last_id {
            assert_eq!(status["setpoint_counts"], final_target, "{status}");
            break;
        }
        assert!(Instant::now() < deadline, "never applied: {status}");
        std::thread::sleep(Duration::from_millis(20));
    }
    // usmctl says the target too.
    let output = usmctl(&daemon.instance, &["setpoint", "--relative", "10counts"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(
        text.contains(&format!("target {} counts", final_target + 10)),
        "{text}"
    );
}

#[test]
fn disabled_drive_refuses_setpoints_in_words_and_enable_holds_position() {
    let daemon = Daemon::start("drive", &[]);
    let output = usmctl(&daemon.instance, &["disable"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let status = status_json(&daemon.instance);
    assert_eq!(status["mode"], "disabled");
    assert_eq!(status["phase_deg"], 0.0);

    let output = usmctl(&daemon.instance, &["setpoint", "10deg"]);
    assert_eq!(output.status.code(), Some(1));
    let error = stderr(&output);
    assert!(
        error.contains("the drive is disabled; run `usmctl enable` first"),
        "{error}"
    );
    assert_eq!(error.lines().count(), 1, "{error}");

    let output = usmctl(&daemon.instance, &["enable"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let output = usmctl(&daemon.instance, &["setpoint", "-3.6deg", "--wait"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert_position_on_target(&daemon.instance, -100);
}

#[test]
fn instances_do_not_meet() {
    let moved = Daemon::start("iso-a", &[]);
    let still = Daemon::start("iso-b", &[]);
    let output = usmctl(&moved.instance, &["setpoint", "18deg", "--wait"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert_position_on_target(&moved.instance, 500);
    assert_eq!(status_json(&still.instance)["position_counts"], 0);
    assert_eq!(status_json(&still.instance)["last_command_id"], 0);
}

#[test]
fn watch_shows_live_samples_without_gaps() {
    let daemon = Daemon::start("watch", &[]);
    let output = usmctl(
        &daemon.instance,
        &["watch", "--count", "3", "--interval", "100ms"],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    for line in &lines {
        assert!(
            line.contains("mode enabled") && line.contains("position 0"),
            "{line}"
        );
        assert!(line.ends_with("missed 0"), "{line}");
    }
    let seq = |line: &str| -> u64 {
        line.split_whitespace()
            .nth(1)
            .and_then(|v| v.parse().ok())
            .expect("seq")
    };
    assert!(
        seq(lines[0]) < seq(lines[1]) && seq(lines[1]) < seq(lines[2]),
        "{text}"
    );
}

#[test]
fn sigterm_turns_the_drive_off_exits_0_and_leaves_nothing() {
    let mut daemon = Daemon::start("term", &[]);
    let instance = daemon.instance.clone();
    // Stop it in the middle of a move.
    let output = usmctl(&instance, &["setpoint", "360deg"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let status = daemon.stop_with(nix::sys::signal::Signal::SIGTERM);
    assert_eq!(status.code(), Some(0), "log:\n{}", daemon.log());
    let log = daemon.log();
    assert!(log.contains("usmd stopped: drive off"), "{log}");
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
    let output = usmctl(&instance, &["status"]);
    assert!(
        stderr(&output).contains("no usmd is running"),
        "{}",
        stderr(&output)
    );
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
}

#[test]
fn sigint_exits_0_too() {
    let mut daemon = Daemon::start("int", &[]);
    let status = daemon.stop_with(nix::sys::signal::Signal::SIGINT);
    assert_eq!(status.code(), Some(0), "log:\n{}", daemon.log());
    assert_eq!(leftover_files(&daemon.instance), Vec::<String>::new());
}
