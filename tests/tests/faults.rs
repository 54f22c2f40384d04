//! Faults as an operator meets them: setpoints outside the soft limits are
//! refused naming the limit, a stalled loop trips the axis into Fault (drive
//! off, the words in status and in the log), `usmctl reset` shows the fault
//! and leaves it, and the axis moves again after `usmctl enable`.

use std::time::Duration;

use nix::sys::signal::Signal;
use usm_tests::{
    Daemon, assert_position_on_target, config_file, status_json, stderr, stdout, usmctl,
};

#[test]
fn setpoints_outside_the_soft_limits_are_refused_naming_the_limit() {
    let path = config_file(
        "limits",
        "[supervisor]\nmin_position_counts = -1000\nmax_position_counts = 1000\n",
    );
    let daemon = Daemon::start("limits", &["--config", path.to_str().unwrap()]);
    std::fs::remove_file(&path).unwrap();

    // Inside with a margin: the simulated motor advances by every period a
    // late tick missed, so on a loaded machine a move that ends exactly on
    // the limit can overshoot it by a count and trip.
    let inside = usmctl(&daemon.instance, &["setpoint", "900counts", "--wait"]);
    assert!(inside.status.success(), "{}", stderr(&inside));
    for (args, limit) in [
        (vec!["setpoint", "50deg"], "1000 counts"),
        (vec!["setpoint", "-0.2rev"], "-1000 counts"),
        (vec!["setpoint", "--relative", "101counts"], "1000 counts"),
    ] {
        let output = usmctl(&daemon.instance, &args);
        assert_eq!(output.status.code(), Some(1), "{args:?}");
        let error = stderr(&output);
        assert_eq!(error.trim().lines().count(), 1, "{error}");
        assert!(error.contains("soft position limits"), "{error}");
        assert!(error.contains(limit), "{args:?}: {error}");
    }
    assert_position_on_target(&daemon.instance, 900);
}

#[test]
fn a_stalled_loop_trips_reset_shows_why_and_enable_moves_again() {
    let mut daemon = Daemon::start("trip", &[]);
    let moved = usmctl(&daemon.instance, &["setpoint", "10deg", "--wait"]);
    assert!(moved.status.success(), "{}", stderr(&moved));

    // 300 ms without a tick: far past the 100 missed periods allowed.
    daemon.signal(Signal::SIGSTOP);
    std::thread::sleep(Duration::from_millis(300));
    daemon.signal(Signal::SIGCONT);
    std::thread::sleep(Duration::from_millis(100));

    let status = status_json(&daemon.instance);
    assert_eq!(status["mode"], "fault", "{status}");
    assert_eq!(status["phase_deg"], 0.0);
    let words = status["fault"].as_str().unwrap_or_default().to_string();
    assert!(
        words.contains("missed too many consecutive deadlines"),
        "{status}"
    );
    let refused = usmctl(&daemon.instance, &["setpoint", "0deg"]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(stderr(&refused).contains("in fault; reset it first"));

    let reset = usmctl(&daemon.instance, &["reset"]);
    assert!(reset.status.success(), "{}", stderr(&reset));
    let said = stdout(&reset);
    assert!(said.contains(&words), "{said}");
    assert!(said.contains("fault reset"), "{said}");
    assert_eq!(status_json(&daemon.instance)["mode"], "disabled");

    let again = usmctl(&daemon.instance, &["reset"]);
    assert_eq!(again.status.code(), Some(1));
    assert!(
        stderr(&again).contains("not in fault"),
        "{}",
        stderr(&again)
    );

    assert!(usmctl(&daemon.instance, &["enable"]).status.success());
    let back = usmctl(&daemon.instance, &["setpoint", "0deg", "--wait"]);
    assert!(back.status.success(), "{}", stderr(&back));
    let log = daemon.log();
    assert!(
        log.contains("FAULT, drive off until `usmctl reset`: tick"),
        "{log}"
    );
    assert!(log.contains("fault → disabled"), "{log}");

    // The same transitions, as events a late subscriber still gets.
    let events = usmctl(&daemon.instance, &["events", "--json"]);
    assert!(events.status.success(), "{}", stderr(&events));
    let lines: Vec<serde_json::Value> = stdout(&events)
        .lines()
        .map(|line| serde_json::from_str(line).unwrap())
        .collect();
    let modes: Vec<(&str, &str)> = lines
        .iter()
        .map(|e| (e["from"].as_str().unwrap(), e["to"].as_str().unwrap()))
        .collect();
    assert!(modes.contains(&("enabled", "fault")), "{modes:?}");
    assert!(modes.contains(&("fault", "disabled")), "{modes:?}");
    assert!(modes.contains(&("disabled", "enabled")), "{modes:?}");
    let trip = lines.iter().find(|e| e["to"] == "fault").unwrap();
    assert!(
        trip["fault"].as_str().unwrap().contains("deadlines"),
        "{trip}"
    );
    assert!(daemon.stop_with(Signal::SIGTERM).success());
}
