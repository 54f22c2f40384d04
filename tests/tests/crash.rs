//! Crashes without hand cleaning: after `kill -9` of usmd in the middle of
//! a move, or of a recorder, the next usmd on the same instance removes what
//! the dead process left (and says whose it was) and starts: after a dead
//! usmd in safe mode, the drive off until `usmctl enable`; after a dead
//! client as usual. In the end the instance leaves no file behind.

use std::time::Duration;

use nix::sys::signal::Signal;
use usm_tests::{Background, Daemon, leftover_files, status_json, stderr, usmctl};

#[test]
fn kill_9_during_a_move_then_a_new_usmd_starts_cleanly() {
    let mut first = Daemon::start("crash", &[]);
    let instance = first.instance.clone();
    let pid = first.pid().unwrap();
    let moving = usmctl(&instance, &["setpoint", "3rev"]);
    assert!(moving.status.success(), "{}", stderr(&moving));
    std::thread::sleep(Duration::from_millis(200));
    first.check_leftovers = false;
    first.stop_with(Signal::SIGKILL);
    assert!(
        !leftover_files(&instance).is_empty(),
        "a killed usmd leaves files"
    );
    // What an operator runs first: it must not erase the evidence of the crash.
    let looked = usmctl(&instance, &["status"]);
    assert!(
        stderr(&looked).contains(&format!("(pid {pid}) died without stopping")),
        "{}",
        stderr(&looked)
    );

    let second = Daemon::start_on(&instance, &[]);
    let log = second.log();
    assert!(
        log.contains(&format!(
            "dead process left on instance '{instance}': usmd-telemetry (pid {pid})"
        )),
        "{log}"
    );
    assert!(
        log.contains(&format!("the previous usmd on instance '{instance}' (pid {pid}) died without stopping: starting with the drive off (safe mode)")),
        "{log}"
    );
    let status = status_json(&instance);
    assert_eq!(status["mode"], "disabled", "{status}");
    assert_eq!(status["phase_deg"], 0.0, "{status}");
    let refused = usmctl(&instance, &["setpoint", "10deg", "--wait"]);
    assert!(!refused.status.success(), "moved with the drive off");
    let enabled = usmctl(&instance, &["enable"]);
    assert!(enabled.status.success(), "{}", stderr(&enabled));
    let back = usmctl(&instance, &["setpoint", "10deg", "--wait"]);
    assert!(back.status.success(), "{}", stderr(&back));
    // Dropped: stopped with SIGTERM and checked that nothing is left.
}

#[test]
fn a_killed_recorder_is_cleaned_up_by_the_next_daemon() {
    let mut daemon = Daemon::start("crash-rec", &[]);
    let instance = daemon.instance.clone();
    let path = std::env::temp_dir().join(format!("{instance}.mcap"));
    let mut recorder = Background::start(&instance, &["record", path.to_str().unwrap()]);
    recorder.wait_for("recording");
    let recorder_pid = recorder.pid();
    recorder.finish(Some(Signal::SIGKILL));
    // The daemon notices the dead subscriber (iceoryx2 removes its port) or
    // leaves its node for the next one; either way it stops cleanly.
    daemon.check_leftovers = false;
    assert!(daemon.stop_with(Signal::SIGTERM).success());
    let left_by_recorder = !leftover_files(&instance).is_empty();
    drop(daemon);

    let next = Daemon::start_on(&instance, &[]);
    let log = next.log();
    assert!(!log.contains("safe mode"), "{log}");
    assert_eq!(status_json(&instance)["mode"], "enabled");
    if left_by_recorder {
        assert!(
            log.contains(&format!("usmctl (pid {recorder_pid})")),
            "{log}"
        );
    }
    assert!(usmctl(&instance, &["status"]).status.success());
    drop(next);
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
    let _ = std::fs::remove_file(path);
}

/// `usmctl events --follow` ends, in one line, once its daemon is gone: it
/// waited on, as events are rare, until Ctrl-C (a daemon killed with -9 or
/// stopped alike); the state it now also follows stops coming.
#[test]
fn an_events_follower_ends_when_its_daemon_stops() {
    let mut daemon = Daemon::start("evgone", &[]);
    let mut following = Background::start(&daemon.instance, &["events", "--follow"]);
    // It follows: the history (none) and then new events.
    std::thread::sleep(Duration::from_millis(500));
    let disabled = usmctl(&daemon.instance, &["disable"]);
    assert!(disabled.status.success(), "{}", stderr(&disabled));
    assert!(daemon.stop_with(Signal::SIGTERM).success());
    let exit = following.finish(None);
    assert!(!exit.success(), "{}", following.stderr());
    let words = following.stderr();
    assert!(
        words.contains("is not responding (nothing received for 2 s)"),
        "{words}"
    );
    assert_eq!(words.trim().lines().count(), 1, "{words}");
}
