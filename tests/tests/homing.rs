//! Homing and limit switches end to end, as an operator runs them: the
//! emulated FPGA core with an index and switches, `usmd --backend mmap`,
//! and `usmctl home`, `move`, `status`, `events`, `reset`.

use nix::sys::signal::Signal;
use usm_tests::{
    Background, Daemon, Emulator, assert_refused, status_json, stderr, stdout, usmctl,
    wait_for_status,
};

fn position_counts(status: &serde_json::Value) -> i64 {
    status["position_counts"].as_i64().unwrap_or(i64::MAX)
}

fn ok(instance: &str, args: &[&str]) -> String {
    let output = usmctl(instance, args);
    assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    stdout(&output)
}

#[test]
fn an_absolute_move_waits_for_homing_on_the_index_then_reaches_its_target() {
    let emulator = Emulator::start("emu-home", &["--index-at", "12345"]);
    let daemon = Daemon::start_on_emulator("hw-home", &emulator);
    let instance = &daemon.instance;
    ok(instance, &["enable"]);
    assert_eq!(status_json(instance)["referenced"], false);
    assert_refused(instance, &["move", "36deg"], "usmctl home");
    // Relative moves are taken before homing: start a little off the mark's turn.
    ok(instance, &["move", "--relative", "10deg", "--wait"]);
    let homed = ok(instance, &["home", "--method", "index", "--wait"]);
    assert!(homed.contains("referenced"), "{homed}");
    let status = status_json(instance);
    assert_eq!(status["referenced"], true, "{status}");
    assert_eq!(status["homing"], "idle");
    // The mark (raw 12345, once a turn: 2345 here) is position 0 now.
    assert_eq!(status["position_offset_counts"], -2345, "{status}");
    let moved = ok(instance, &["move", "36deg", "--wait"]);
    assert!(moved.contains("on target"), "{moved}");
    let status = status_json(instance);
    assert!((position_counts(&status) - 1000).abs() <= 1, "{status}");
    let encoder = emulator.status()["encoder_count"]
        .as_i64()
        .unwrap_or_default();
    assert!((encoder - 3345).abs() <= 1, "encoder at {encoder}");
    let events = ok(instance, &["events"]);
    assert!(events.contains("homed"), "{events}");
}

#[test]
fn homing_across_the_32_bit_wrap_finds_the_mark_past_it() {
    // Raw count 2³² - 1000 at power-up; the index at raw 200, past the wrap.
    let emulator = Emulator::start(
        "emu-home-wrap",
        &["--initial-count", "4294966296", "--index-at", "200"],
    );
    let daemon = Daemon::start_on_emulator("hw-home-wrap", &emulator);
    let instance = &daemon.instance;
    ok(instance, &["enable"]);
    assert_eq!(position_counts(&status_json(instance)), -1000);
    ok(instance, &["home", "--method", "index", "--wait"]);
    let status = status_json(instance);
    assert_eq!(status["referenced"], true, "{status}");
    // A wrap mistake would put the mark about 2³² counts away.
    assert_eq!(status["position_offset_counts"], -200, "{status}");
    ok(instance, &["move", "36deg", "--wait"]);
    let encoder = emulator.status()["encoder_count"]
        .as_i64()
        .unwrap_or_default();
    assert!((encoder - 1200).abs() <= 1, "encoder at {encoder}");
}

#[test]
fn a_limit_switch_trips_by_name_and_only_a_move_away_is_taken_after_reset() {
    let emulator = Emulator::start("emu-limit", &["--limits", "-3000,3000"]);
    let daemon = Daemon::start_on_emulator("hw-limit", &emulator);
    let instance = &daemon.instance;
    ok(instance, &["enable"]);
    ok(instance, &["home", "--method", "here", "--wait"]);
    // 150° is 4167 counts: through the positive limit at 3000, at 50°/s.
    ok(instance, &["move", "150deg"]);
    let status = wait_for_status(instance, |s| s["mode"] == "fault");
    assert_eq!(status["mode"], "fault", "{status}");
    let fault = status["fault"].as_str().unwrap_or_default();
    assert!(
        fault.contains("limit switch") && fault.contains("positive"),
        "{status}"
    );
    assert_eq!(emulator.status()["drive_enabled"], false);
    ok(instance, &["reset"]);
    ok(instance, &["enable"]);
    assert_eq!(status_json(instance)["mode"], "enabled");
    assert_refused(instance, &["move", "200deg"], "limit switch");
    assert_refused(
        instance,
        &["setpoint", "--relative", "1deg"],
        "limit switch",
    );
    let back = ok(instance, &["move", "0deg", "--wait"]);
    assert!(back.contains("on target"), "{back}");
    // On target: within `[motion] on_target_window_counts` (1).
    let status = status_json(instance);
    assert!(position_counts(&status).abs() <= 1, "{status}");
    assert_eq!(status["switches"], "none", "{status}");
    let events = ok(instance, &["events"]);
    assert!(events.contains("positive limit switch"), "{events}");
}

#[test]
fn homing_interrupted_by_a_disable_says_so_and_leaves_the_axis_unreferenced() {
    // No index at all: the search would run its whole range.
    let emulator = Emulator::start("emu-nohome", &[]);
    let daemon = Daemon::start_on_emulator("hw-nohome", &emulator);
    let instance = &daemon.instance;
    ok(instance, &["enable"]);
    ok(instance, &["home", "--method", "here", "--wait"]);
    let mut homing = Background::start(instance, &["home", "--method", "index", "--wait"]);
    let status = wait_for_status(instance, |s| s["homing"] == "searching");
    assert_eq!(status["homing"], "searching", "{status}");
    assert_eq!(
        status["referenced"], false,
        "homing drops the old reference"
    );
    assert_refused(
        instance,
        &["move", "--relative", "1deg"],
        "homing is under way",
    );
    ok(instance, &["disable"]);
    let exit = homing.finish(None);
    assert!(!exit.success());
    let words = homing.stderr();
    assert!(
        words.contains("unreferenced") && words.contains("disabled"),
        "{words}"
    );
    let status = status_json(instance);
    assert_eq!(status["referenced"], false);
    let events = ok(instance, &["events"]);
    assert!(events.contains("homing failed"), "{events}");
}

#[test]
fn a_daemon_restarted_during_homing_comes_back_unreferenced() {
    let emulator = Emulator::start("emu-restart", &[]);
    let mut daemon = Daemon::start_on_emulator("hw-restart", &emulator);
    let instance = daemon.instance.clone();
    ok(&instance, &["enable"]);
    ok(&instance, &["home", "--method", "here", "--wait"]);
    let mut homing = Background::start(&instance, &["home", "--method", "index", "--wait"]);
    let status = wait_for_status(&instance, |s| s["homing"] == "searching");
    assert_eq!(status["homing"], "searching", "{status}");
    assert!(daemon.stop_with(Signal::SIGTERM).success());
    assert!(!homing.finish(None).success());
    let words = homing.stderr();
    assert!(words.contains("stopped answering during homing"), "{words}");
    assert_eq!(words.trim().lines().count(), 1, "{words}");
    // As systemd would restart it: the same instance, the same block.
    let again = Daemon::start_on_emulator_as(&instance, &emulator, usm_tests::EMULATOR_CONFIG);
    let status = status_json(&again.instance);
    assert_eq!(status["referenced"], false, "{status}");
    assert_eq!(status["homing"], "idle");
}

#[test]
fn bad_homing_input_is_refused_in_one_line() {
    let daemon = Daemon::start("home-bad", &[]);
    let instance = &daemon.instance;
    for (args, words) in [
        (vec!["home", "--method", "sideways"], "use one of index"),
        (vec!["home", "--velocity", "fast"], "velocity"),
        (vec!["home", "--velocity", "1000deg/s"], "max_velocity"),
    ] {
        assert_refused(instance, &args, words);
    }
}
