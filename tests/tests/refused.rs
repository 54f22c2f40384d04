//! Bad input is refused before anything is sent, in one line that lists
//! what is accepted, with a non-zero exit; and with no daemon every command
//! says so in one line instead of hanging.

use usm_tests::{Daemon, leftover_files, status_json, stderr, unique_instance, usmctl};

#[test]
fn bad_positions_are_refused_before_sending() {
    let daemon = Daemon::start("bad", &[]);
    for position in [
        "36",
        "36furlongs",
        "nan",
        "NaNdeg",
        "infdeg",
        "-inf°",
        "1e400deg",
        "deg",
        "1.5counts",
        "",
    ] {
        let output = usmctl(&daemon.instance, &["setpoint", position]);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{position:?} was not refused"
        );
        let error = stderr(&output);
        assert_eq!(error.lines().count(), 1, "{position:?}: {error}");
        if !position.is_empty() {
            assert!(
                error.contains("36deg") && error.contains("1000counts"),
                "{position:?}: {error}"
            );
        }
    }
    // Nothing reached the daemon.
    assert_eq!(status_json(&daemon.instance)["last_command_id"], 0);
}

#[test]
fn bad_flags_and_instance_names_are_one_line_errors() {
    for args in [
        vec!["--instance", "no/slash", "status"],
        vec!["frobnicate"],
        vec!["setpoint", "1deg", "--timeout", "soon"],
        vec!["watch", "--count", "-3"],
        vec!["foxglove", "--bind", "nonsense"],
        vec!["foxglove", "--bind", "127.0.0.1"],
        vec!["foxglove", "--rate", "0"],
        vec!["foxglove", "--rate", "fast"],
    ] {
        let output = usm_tests::run_bounded({
            let mut command = std::process::Command::new(usm_tests::usmctl_path());
            command.args(&args);
            command
        });
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        let error = stderr(&output);
        assert_eq!(error.lines().count(), 1, "{args:?}: {error}");
    }
    // A negative duration is a bad duration, in the duration's words (it
    // was taken for a flag: "unexpected argument '-1' found").
    for args in [
        vec!["setpoint", "1deg", "--wait", "--timeout", "-1s"],
        vec!["move", "1deg", "--wait", "--timeout", "-1s"],
        vec!["record", "out.mcap", "--duration", "-3s"],
        vec!["stats", "--window", "-2s"],
        vec!["watch", "--interval", "-200ms"],
    ] {
        let output = usmctl("refused-negative", &args);
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        let error = stderr(&output);
        assert_eq!(error.lines().count(), 1, "{args:?}: {error}");
        assert!(
            error.contains("is not a duration: use seconds or milliseconds"),
            "{args:?}: {error}"
        );
    }
    let simulated = usm_tests::usmd(&["simulate", "--duration", "-1s"]);
    assert_eq!(simulated.status.code(), Some(2));
    assert!(stderr(&simulated).contains("'-1s' is not a duration"));
    // Negative numbers elsewhere: the value is judged, in one line.
    for (args, words) in [
        (vec!["home", "--velocity", "-5deg/s"], "is not positive"),
        (
            vec![
                "track",
                "sine",
                "--amplitude",
                "1deg",
                "--frequency",
                "-1hz",
            ],
            "is not a wave frequency",
        ),
        (vec!["watch", "--count", "-3"], "invalid value '-3'"),
        (
            vec!["replay", "f.mcap", "--rate", "-2"],
            "use a speed factor from 0.001 to 1000",
        ),
    ] {
        let output = usmctl("refused-negative", &args);
        assert!(!output.status.success(), "{args:?}");
        let error = stderr(&output);
        assert_eq!(error.lines().count(), 1, "{args:?}: {error}");
        assert!(error.contains(words), "{args:?}: {error}");
    }
    for args in [
        vec!["reproduce", "family", "--seed", "-1"],
        vec!["--priority", "-5"],
        vec!["--cpu", "-1"],
    ] {
        let output = usm_tests::usmd(&args);
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        let error = stderr(&output);
        assert!(error.contains("invalid value '-"), "{args:?}: {error}");
    }
}

#[test]
fn every_command_says_no_daemon_in_one_line() {
    let instance = unique_instance("none");
    for args in [
        vec!["status"],
        vec!["status", "--json"],
        vec!["setpoint", "36deg"],
        vec!["setpoint", "36deg", "--wait"],
        vec!["watch", "--count", "1"],
        vec!["enable"],
        vec!["disable"],
        vec!["reset"],
        vec!["events"],
        vec!["stats"],
        vec!["stats", "--json", "--window", "1s"],
        vec!["foxglove", "--bind", "127.0.0.1:0"],
        vec!["foxglove", "--bind", "127.0.0.1:0", "--allow-commands"],
    ] {
        let output = usmctl(&instance, &args);
        assert_eq!(output.status.code(), Some(1), "{args:?}");
        let error = stderr(&output);
        assert_eq!(
            error.trim(),
            format!(
                "usmctl: no usmd is running on instance '{instance}' (start one with `usmd --instance {instance}`)"
            ),
            "{args:?}"
        );
    }
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
}
