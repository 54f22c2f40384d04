//! Live parameters through the real binaries: `usmctl set` is applied
//! between two ticks and shows in `get` and `events`, bad keys and values
//! are refused in the config file's words, and a recording with a change
//! in the middle re-executes bit for bit.

use std::path::PathBuf;

use usm_tests::{Background, Daemon, assert_refused, stderr, stdout, usmctl};

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("usm-e2e-{}-{name}", std::process::id()))
}

fn get_json(instance: &str) -> serde_json::Value {
    let output = usmctl(instance, &["get", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    serde_json::from_slice(&output.stdout).expect("get --json prints JSON")
}

#[test]
fn set_is_applied_and_shows_in_get_and_events() {
    let daemon = Daemon::start("setget", &[]);
    let before = get_json(&daemon.instance);
    assert_eq!(before["controller"]["kp"], 5.0, "{before}");
    let set = usmctl(
        &daemon.instance,
        &["set", "kp=4", "lambda=0.5", "rho=0.995", "velocity=80deg/s"],
    );
    assert!(set.status.success(), "{}", stderr(&set));
    assert!(
        stdout(&set).contains("applied at tick "),
        "{}",
        stdout(&set)
    );
    let after = get_json(&daemon.instance);
    assert_eq!(after["controller"]["kp"], 4.0, "{after}");
    assert_eq!(after["controller"]["lambda"], 0.5, "{after}");
    assert_eq!(after["controller"]["rho"], 0.995, "{after}");
    assert_eq!(after["motion"]["velocity_deg_per_s"], 80.0, "{after}");
    let text = usmctl(&daemon.instance, &["get"]);
    assert!(stdout(&text).contains("kp = 4.0"), "{}", stdout(&text));
    let events = usmctl(&daemon.instance, &["events"]);
    assert!(
        stdout(&events).contains("parameters changed by command"),
        "{}",
        stdout(&events)
    );
    // The new move default is the one a move takes.
    let moved = usmctl(&daemon.instance, &["move", "36deg", "--wait"]);
    assert!(moved.status.success(), "{}", stderr(&moved));
}

#[test]
fn bad_sets_are_refused_in_the_config_words_and_change_nothing() {
    let daemon = Daemon::start("setbad", &[]);
    for (args, words) in [
        (
            vec!["set", "kp=-1"],
            "in [controller]: kp = -1 is not accepted: use a finite number > 0",
        ),
        (
            vec!["set", "kp=4", "n=3"],
            "n cannot change while usmd runs",
        ),
        (vec!["set", "ki=1"], "unknown key 'ki'"),
        (vec!["set", "kp"], "use KEY=VALUE"),
        (
            vec!["set", "velocity=80"],
            "expected a positive number with a unit",
        ),
        (
            vec!["set", "velocity=1rev/s"],
            "above max_velocity_deg_per_s",
        ),
        (vec!["set", "law=fast"], "expected `eq3` or `strict`"),
        (vec!["set"], "required arguments were not provided"),
    ] {
        assert_refused(&daemon.instance, &args, words);
    }
    let values = get_json(&daemon.instance);
    assert_eq!(values["controller"]["kp"], 5.0, "nothing changed: {values}");
}

#[test]
fn a_recording_with_a_set_in_the_middle_re_executes_bit_for_bit() {
    let daemon = Daemon::start("setrec", &[]);
    let file = temp("set.mcap");
    let path = file.to_str().expect("temp paths are UTF-8");
    let mut recorder = Background::start(&daemon.instance, &["record", path, "--duration", "2s"]);
    recorder.wait_for("recording instance");
    for args in [
        vec!["move", "20deg", "--wait"],
        vec!["set", "kp=5", "lambda=0.7", "rho=0.995"],
        vec!["move", "0deg", "--wait"],
    ] {
        let output = usmctl(&daemon.instance, &args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    }
    assert!(recorder.finish(None).success(), "{}", recorder.stderr());
    let verified = usmctl(&daemon.instance, &["replay", "--verify", path]);
    std::fs::remove_file(&file).ok();
    assert!(
        verified.status.success() && stdout(&verified).starts_with("reproduced:"),
        "{}{}",
        stdout(&verified),
        stderr(&verified)
    );
}
