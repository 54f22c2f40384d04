//! Streamed trajectories through the real binaries: `usmctl track file
//! --wait` follows a file's points to the end (waypoints a second apart
//! too), a stop fails the wait in words, a stream whose client dies runs
//! dry, holds its last point and says so in an event, and bad files are
//! refused in one line of words.

use std::path::PathBuf;
use std::time::Duration;

use nix::sys::signal::Signal;
use usm_tests::{
    Background, Daemon, interrupted_wait, status_json, stderr, stdout, usmctl, wait_for_status,
};

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("usm-e2e-{}-{name}", std::process::id()))
}

/// A sine of `amplitude_deg` at 1 Hz, one point a millisecond, for `seconds`.
fn sine_file(name: &str, amplitude_deg: f64, seconds: f64) -> PathBuf {
    let path = temp(name);
    let mut text = String::from("time_s,position\n");
    let points = (seconds * 1000.0) as usize;
    for i in 0..=points {
        let t = i as f64 * 1e-3;
        let degrees = amplitude_deg * (std::f64::consts::TAU * t).sin();
        text.push_str(&format!("{t:.3},{degrees:.5}deg\n"));
    }
    std::fs::write(&path, text).expect("write the points");
    path
}

#[test]
fn a_file_is_followed_to_its_last_point() {
    let daemon = Daemon::start("sfile", &[]);
    let file = sine_file("sfile.csv", 5.0, 1.25);
    let path = file.to_str().expect("temp paths are UTF-8");
    let output = usmctl(&daemon.instance, &["track", "file", path, "--wait"]);
    std::fs::remove_file(&file).ok();
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(text.starts_with("stream over: 1251 points"), "{text}");
    assert!(text.contains("tracking error rms"), "{text}");
    // The last point, 1.25 s into a 1 Hz sine of 5°, is the crest: 5° = 139 counts.
    let status = wait_for_status(&daemon.instance, |s| s["on_target"] == true);
    assert_eq!(status["motion"], "idle", "{status}");
    assert_eq!(status["setpoint_counts"], 139, "{status}");
    assert_eq!(status["stream_dry_count"], 0, "{status}");
}

/// Waypoints a second apart, from away from the first (an approach move
/// first): each point went 0.5 s before its own time, after the loop
/// needed it, and the stream ran dry at its second point.
#[test]
fn sparse_waypoints_are_followed_to_the_last_one() {
    let daemon = Daemon::start("ssparse", &[]);
    let moved = usmctl(&daemon.instance, &["setpoint", "-20deg", "--wait"]);
    assert!(moved.status.success(), "{}", stderr(&moved));
    let file = temp("ssparse.csv");
    std::fs::write(&file, "0,0deg\n1,5deg\n2,0deg\n3,5deg\n").expect("write the points");
    let path = file.to_str().expect("temp paths are UTF-8");
    let output = usmctl(&daemon.instance, &["track", "file", path, "--wait"]);
    std::fs::remove_file(&file).ok();
    assert!(output.status.success(), "{}", stderr(&output));
    let text = stdout(&output);
    assert!(
        text.starts_with("stream over: 4 points (3.000 s)"),
        "{text}"
    );
    let status = wait_for_status(&daemon.instance, |s| s["on_target"] == true);
    assert_eq!(status["setpoint_counts"], 139, "{status}");
    assert_eq!(status["stream_dry_count"], 0, "{status}");
}

/// `usmctl stop` ends a stream being waited for: the wait says where on
/// the stream it ended, and fails (it printed "stream over" and exited 0).
#[test]
fn a_stopped_stream_fails_its_wait_and_says_where_it_ended() {
    let daemon = Daemon::start("sstopped", &[]);
    let file = sine_file("sstopped.csv", 5.0, 10.0);
    let path = file.to_str().expect("temp paths are UTF-8");
    let words = interrupted_wait(
        &daemon.instance,
        &["track", "file", path, "--wait"],
        |s| s["motion"] == "tracking",
        &["stop"],
    );
    std::fs::remove_file(&file).ok();
    assert!(words.contains("the stream was ended at "), "{words}");
    assert!(
        words.contains("of its 10.000 s (a stop, or another command)"),
        "{words}"
    );
}

#[test]
fn a_stream_whose_client_dies_runs_dry_holds_and_says_so() {
    let daemon = Daemon::start("sdry", &[]);
    let file = sine_file("sdry.csv", 5.0, 10.0);
    let path = file.to_str().expect("temp paths are UTF-8");
    let mut streaming = Background::start(&daemon.instance, &["track", "file", path, "--wait"]);
    let tracking = wait_for_status(&daemon.instance, |s| s["motion"] == "tracking");
    assert_eq!(tracking["motion"], "tracking", "{tracking}");
    std::thread::sleep(Duration::from_millis(300));
    streaming.finish(Some(Signal::SIGKILL));
    let status = wait_for_status(&daemon.instance, |s| s["stream_dry_count"] == 1);
    std::fs::remove_file(&file).ok();
    assert_eq!(status["stream_dry_count"], 1, "{status}");
    assert_eq!(status["motion"], "idle", "{status}");
    assert_eq!(status["reference_velocity_counts_per_s"], 0.0, "{status}");
    let held = status["reference_counts"].as_f64().unwrap();
    assert!(held.abs() <= 140.0, "held within the sine: {status}");
    let later = wait_for_status(&daemon.instance, |s| s["on_target"] == true);
    assert_eq!(
        later["reference_counts"].as_f64().unwrap(),
        held,
        "it holds: {later}"
    );
    let events = usmctl(&daemon.instance, &["events"]);
    assert!(
        stdout(&events).contains("the streamed trajectory ran dry"),
        "{}",
        stdout(&events)
    );
}

#[test]
fn bad_point_files_are_refused_in_words() {
    let daemon = Daemon::start("sbad", &[]);
    for (name, text, words) in [
        (
            "later.csv",
            "0,0deg\n0,1deg\n",
            "is not later than the point before",
        ),
        ("unit.csv", "0,0deg\n0.1,1\n", "line 2"),
        ("few.csv", "0,0deg\n", "at least two points"),
        ("junk.csv", "0,0deg\nhello\n", "is not TIME,POSITION"),
        ("far.csv", "0,0deg\n0.001,10rev\n", "outside"),
    ] {
        let file = temp(name);
        std::fs::write(&file, text).unwrap();
        let output = usmctl(
            &daemon.instance,
            &[
                "track",
                "file",
                file.to_str().unwrap(),
                "--wait",
                "--timeout",
                "1s",
            ],
        );
        std::fs::remove_file(&file).ok();
        let error = stderr(&output);
        if name == "far.csv" {
            // The first point is fine; the daemon refuses the second (and
            // the loop holds the first): the stream runs dry.
            assert!(!output.status.success(), "{name}: {}", stdout(&output));
            assert!(
                stdout(&output).contains("ran dry"),
                "{name}: {}",
                stdout(&output)
            );
            continue;
        }
        assert!(!output.status.success(), "{name} was accepted");
        assert!(error.contains(words), "{name}: {error}");
        assert_eq!(error.trim().lines().count(), 1, "{name}: {error}");
    }
    let missing = usmctl(&daemon.instance, &["track", "file"]);
    assert!(
        stderr(&missing).contains("POINTS.csv"),
        "{}",
        stderr(&missing)
    );
    let status = status_json(&daemon.instance);
    assert_eq!(status["mode"], "enabled", "{status}");
}
