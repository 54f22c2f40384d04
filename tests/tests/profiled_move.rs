//! Profiled moves through the real binaries: `usmctl move --wait` ends on
//! target, a recording of it shows the speed limit held and no overshoot,
//! `stop` brings a move, or a step under way, to rest short of its target
//! (and a wait for either fails, in words), and bad limits are refused in
//! words.

use std::path::PathBuf;

use usm_recording::Recording;
use usm_tests::{
    Background, Daemon, assert_on_target, final_error_counts, interrupted_wait, on_target_counts,
    status_json, stderr, stdout, usmctl, wait_for_status,
};

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("usm-e2e-{}-{name}", std::process::id()))
}

#[test]
fn a_36deg_move_at_50deg_per_s_ends_on_target_within_its_limits() {
    let daemon = Daemon::start("pmove", &[]);
    let file = temp("profiled.mcap");
    let path = file.to_str().expect("temp paths are UTF-8");
    let mut recorder = Background::start(&daemon.instance, &["record", path, "--duration", "3s"]);
    recorder.wait_for("recording instance");
    let moved = usmctl(
        &daemon.instance,
        &[
            "move",
            "36deg",
            "--velocity",
            "50deg/s",
            "--acceleration",
            "500deg/s2",
            "--wait",
        ],
    );
    assert!(moved.status.success(), "{}", stderr(&moved));
    let text = stdout(&moved);
    assert!(
        text.starts_with("on target at 1000 counts (36.000°) in "),
        "{text}"
    );
    let final_error = final_error_counts(&text).unwrap_or(i64::MAX);
    assert!(final_error.abs() <= on_target_counts(), "{text}");
    let status = status_json(&daemon.instance);
    assert_on_target(&status["position_counts"], 1000, &status.to_string());
    assert_eq!(status["on_target"], true, "{status}");
    assert_eq!(status["motion"], "idle", "{status}");
    assert!(recorder.finish(None).success(), "{}", recorder.stderr());

    // The law was fed the reference ahead, which the recording keeps: the
    // move re-executes bit for bit.
    let verified = usmctl(&daemon.instance, &["replay", "--verify", path]);
    assert!(
        verified.status.success() && stdout(&verified).starts_with("reproduced:"),
        "{}{}",
        stdout(&verified),
        stderr(&verified)
    );
    let recording = Recording::open(&file).unwrap();
    std::fs::remove_file(&file).ok();
    let states: Vec<_> = recording.states.iter().map(|(_, _, s)| *s).collect();
    let start = states
        .iter()
        .position(|s| s.motion == 1)
        .expect("the recording shows the move");
    let period_s = f64::from(states[start].period_ns) * 1e-9;
    let limit_counts_per_s = 50.0 * 10_000.0 / 360.0;
    // Over 10 ms windows (by tick, not by wall clock), the encoder's speed
    // stays within 2 % of the limit, one count of quantisation allowed.
    // Windows with a missed tick are left out: on a shared VM a stall of
    // milliseconds lets the simulated motor run on at a held phase, and
    // the catch-up after it is the controller's, not the profile's. Short
    // windows, because under the whole suite's load a gap came about every
    // tenth tick in one CI run: 19 of 2252 windows of 49 ticks were clean.
    let window = 11;
    let mut checked = 0;
    let mut windows = 0;
    for pair in states[start..].windows(window) {
        let (first, last) = (pair[0], pair[window - 1]);
        windows += 1;
        if last.tick - first.tick != window as u64 - 1 {
            continue;
        }
        checked += 1;
        let seconds = (last.tick - first.tick) as f64 * period_s;
        let counts = (last.position_counts - first.position_counts).abs() as f64;
        assert!(
            counts <= 1.02 * limit_counts_per_s * seconds + 1.0,
            "{counts} counts in {seconds} s from tick {}",
            first.tick
        );
        assert!(first.reference_velocity_counts_per_s <= limit_counts_per_s * (1.0 + 1e-9));
    }
    // A busy machine misses ticks in many windows (7 % were clean in one
    // full local test run); a hundred clean ones still check the speed.
    assert!(
        checked >= 100,
        "only {checked} of {windows} windows without a missed tick"
    );
    // No overshoot beyond the on-target window: a clean run stops at 1000
    // exactly, but a tick the loaded machine delays lets the simulated
    // rotor run on for it (one CI run ended at 1001).
    let highest = states.iter().map(|s| s.position_counts).max().unwrap();
    assert!(
        highest <= 1000 + usm_tests::on_target_counts(),
        "overshoot: {highest} counts"
    );
    // The reference never jumps: its speed changes by at most the
    // acceleration limit in a tick.
    let acceleration_counts_per_s2 = 500.0 * 10_000.0 / 360.0;
    for pair in states[start..].windows(2) {
        let change = (pair[1].reference_velocity_counts_per_s
            - pair[0].reference_velocity_counts_per_s)
            .abs();
        let seconds = (pair[1].tick - pair[0].tick) as f64 * period_s;
        assert!(change <= acceleration_counts_per_s2 * seconds * (1.0 + 1e-9) + 1e-6);
    }
}

#[test]
fn stop_ends_a_move_at_rest_short_of_its_target_and_holds() {
    let daemon = Daemon::start("pstop", &[]);
    let started = usmctl(&daemon.instance, &["move", "1rev", "--velocity", "20deg/s"]);
    assert!(started.status.success(), "{}", stderr(&started));
    std::thread::sleep(std::time::Duration::from_millis(300));
    let stopped = usmctl(&daemon.instance, &["stop"]);
    assert!(stopped.status.success(), "{}", stderr(&stopped));
    // The stop from 20°/s takes under 0.1 s of profile.
    assert_rests_and_holds_within(&daemon.instance, 1..10_000);
    // A move's wait ends the same way when another command replaces it.
    let words = interrupted_wait(
        &daemon.instance,
        &["move", "-1rev", "--wait"],
        |status| status["motion"] == "moving",
        &["setpoint", "10counts"],
    );
    assert!(
        words.contains(
            "the move to -10000 counts was stopped or superseded: the setpoint is now 10 counts"
        ),
        "{words}"
    );
}

/// Waits (5 s at most) for the axis to rest on target after a stop, and
/// asserts it is still enabled and holds a setpoint in `rest`.
fn assert_rests_and_holds_within(instance: &str, rest: std::ops::Range<i64>) {
    let status = wait_for_status(instance, |status| status["on_target"] == true);
    assert_eq!(status["on_target"], true, "{status}");
    assert_eq!(status["mode"], "enabled", "{status}");
    let setpoint = status["setpoint_counts"].as_i64().unwrap();
    assert!(
        rest.contains(&setpoint),
        "rested at {setpoint}, not in {rest:?}: {status}"
    );
    assert!(
        (status["position_counts"].as_i64().unwrap() - setpoint).abs() <= 1,
        "{status}"
    );
}

/// `stop` during a long step slows the rotor from where it is: it rests
/// a stop's length on (about 30° from the top speed within the default
/// limits), not on the step's target 2 turns away.
#[test]
fn stop_during_a_step_rests_the_rotor_short_of_the_steps_target() {
    let daemon = Daemon::start("sstop", &[]);
    // The step's own wait fails, in words, rather than report the stop's
    // rest as the step reached.
    let words = interrupted_wait(
        &daemon.instance,
        &["setpoint", "2rev", "--wait"],
        |status| status["position_counts"].as_i64().unwrap_or(0) > 1000,
        &["stop"],
    );
    assert!(
        words.contains("the move to 20000 counts was stopped or superseded"),
        "{words}"
    );
    let stopped_at = status_json(&daemon.instance)["position_counts"]
        .as_i64()
        .unwrap();
    // The stop from the top speed takes about 0.4 s of profile and goes
    // about 850 counts on.
    assert!(stopped_at < 18_000, "stopped at {stopped_at}");
    assert_rests_and_holds_within(&daemon.instance, stopped_at..stopped_at + 2000);
}

#[test]
fn bad_move_limits_are_refused_in_words() {
    let daemon = Daemon::start("pbad", &[]);
    for (args, words) in [
        (
            vec!["move", "36deg", "--velocity", "-5deg/s"],
            "is not positive",
        ),
        (
            vec!["move", "36deg", "--velocity", "nan"],
            "is not accepted",
        ),
        (
            vec!["move", "36deg", "--velocity", "nandeg/s"],
            "not a finite number",
        ),
        (vec!["move", "36deg", "--velocity", "50"], "is not accepted"),
        (
            vec!["move", "36deg", "--acceleration", "500deg/s"],
            "per second squared",
        ),
        (
            vec!["move", "36deg", "--velocity", "500deg/s"],
            "above [motion] max_velocity_deg_per_s",
        ),
    ] {
        let output = usmctl(&daemon.instance, &args);
        assert!(!output.status.success(), "{args:?} was accepted");
        let error = stderr(&output);
        assert!(error.contains(words), "{args:?}: {error}");
        assert_eq!(error.trim().lines().count(), 1, "{args:?}: {error}");
    }
    let status = status_json(&daemon.instance);
    assert_eq!(status["setpoint_counts"], 0, "nothing moved: {status}");
}
