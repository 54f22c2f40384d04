//! The wave generator through the real binaries: `usmctl track --wait`
//! runs its cycles and reports the tracking error (and fails, in words,
//! when a stop ends them early), `stop` ends a wave that runs until
//! stopped, and bad waves are refused in one line of words.

use usm_tests::{
    Daemon, assert_refused, interrupted_wait, status_json, stderr, stdout, usmctl, wait_for_status,
};

#[test]
fn a_sine_runs_its_cycles_reports_its_error_and_comes_to_rest() {
    let daemon = Daemon::start("tsine", &[]);
    let tracked = usmctl(
        &daemon.instance,
        &[
            "track",
            "sine",
            "--amplitude",
            "10deg",
            "--frequency",
            "1hz",
            "--cycles",
            "2",
            "--wait",
        ],
    );
    assert!(tracked.status.success(), "{}", stderr(&tracked));
    let text = stdout(&tracked);
    assert!(text.starts_with("wave over in "), "{text}");
    assert!(text.contains("tracking error rms "), "{text}");
    // Two whole cycles about 0 end at the wave's lowest point, -10°.
    let status = wait_for_status(&daemon.instance, |s| s["on_target"] == true);
    assert_eq!(status["motion"], "idle", "{status}");
    assert_eq!(status["mode"], "enabled", "{status}");
    assert_eq!(status["setpoint_counts"], -278, "{status}");
    assert!(
        (status["position_counts"].as_i64().unwrap() + 278).abs() <= 1,
        "{status}"
    );
}

#[test]
fn stop_ends_a_wave_that_runs_until_stopped() {
    let daemon = Daemon::start("tstop", &[]);
    let started = usmctl(
        &daemon.instance,
        &[
            "track",
            "triangle",
            "--amplitude",
            "5deg",
            "--frequency",
            "2Hz",
        ],
    );
    assert!(started.status.success(), "{}", stderr(&started));
    assert!(stdout(&started).contains("until `usmctl stop`"));
    let tracking = wait_for_status(&daemon.instance, |s| s["motion"] == "tracking");
    assert_eq!(tracking["motion"], "tracking", "{tracking}");
    let stopped = usmctl(&daemon.instance, &["stop"]);
    assert!(stopped.status.success(), "{}", stderr(&stopped));
    let status = wait_for_status(&daemon.instance, |s| s["on_target"] == true);
    assert_eq!(status["motion"], "idle", "{status}");
    assert_eq!(status["reference_velocity_counts_per_s"], 0.0, "{status}");
    let rest = status["setpoint_counts"].as_i64().unwrap();
    assert!(rest.abs() <= 140, "rests within the wave: {status}");
}

/// A wave of five cycles waited for and stopped after about one fails its
/// wait, in words (it printed "wave over" and exited 0).
#[test]
fn a_stopped_wave_fails_its_wait_and_says_where_it_ended() {
    let daemon = Daemon::start("tcut", &[]);
    let words = interrupted_wait(
        &daemon.instance,
        &[
            "track",
            "sine",
            "--amplitude",
            "5deg",
            "--frequency",
            "1hz",
            "--cycles",
            "5",
            "--wait",
        ],
        |s| s["motion"] == "tracking",
        &["stop"],
    );
    assert!(words.contains("the wave was ended at "), "{words}");
    assert!(
        words.contains("of its 5.000 s (a stop, or another command)"),
        "{words}"
    );
}

#[test]
fn bad_waves_are_refused_in_words() {
    let daemon = Daemon::start("tbad", &[]);
    let wave = |extra: &[&'static str]| {
        let mut args = vec![
            "track",
            "sine",
            "--amplitude",
            "10deg",
            "--frequency",
            "1Hz",
        ];
        args.extend_from_slice(extra);
        args
    };
    for (args, words) in [
        (
            vec![
                "track",
                "sine",
                "--amplitude",
                "-5deg",
                "--frequency",
                "1Hz",
            ],
            "an amplitude above 0",
        ),
        (
            vec!["track", "sine", "--amplitude", "10", "--frequency", "1Hz"],
            "has no unit",
        ),
        (
            vec!["track", "sine", "--amplitude", "10deg", "--frequency", "1"],
            "use a number and Hz",
        ),
        (
            vec![
                "track",
                "sine",
                "--amplitude",
                "10deg",
                "--frequency",
                "nanHz",
            ],
            "use a number and Hz",
        ),
        (
            vec![
                "track",
                "square",
                "--amplitude",
                "10deg",
                "--frequency",
                "1Hz",
            ],
            "possible values: sine, triangle",
        ),
        (
            vec![
                "track",
                "sine",
                "--amplitude",
                "30deg",
                "--frequency",
                "5Hz",
            ],
            "peak speed is above [motion] max_velocity_deg_per_s",
        ),
        (wave(&["--wait"]), "--wait needs --cycles or --duration"),
        (wave(&["--cycles", "0"]), "--cycles 0 is not accepted"),
        (
            wave(&["--cycles", "2", "--duration", "1s"]),
            "cannot be used with",
        ),
    ] {
        assert_refused(&daemon.instance, &args, words);
    }
    let status = status_json(&daemon.instance);
    assert_eq!(status["motion"], "idle", "nothing moved: {status}");
    assert_eq!(status["setpoint_counts"], 0, "nothing moved: {status}");
}
