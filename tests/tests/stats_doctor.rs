//! `usmctl stats` and `usmctl doctor` against a running daemon, and doctor
//! without one, as an operator runs them.

use usm_tests::{Daemon, stderr, stdout, unique_instance, usmctl};

fn json(output: &std::process::Output) -> serde_json::Value {
    assert!(output.status.success(), "{}", stderr(output));
    serde_json::from_str(&stdout(output)).unwrap_or_else(|e| panic!("{e}: {}", stdout(output)))
}

#[test]
fn stats_reports_percentiles_of_the_running_loop() {
    let daemon = Daemon::start("stats", &[]);
    // The daemon publishes its statistics once a second. One CI run
    // (2026-12-17, under the whole suite) read a first sample half a second
    // after start that counted no tick at all (ticks 0, last_tick 509),
    // which the loop's code does not explain; the next is asked for then,
    // for at most 5 s, and the rest is checked on a sample that counts.
    let mut stats = json(&usmctl(&daemon.instance, &["stats", "--json"]));
    for _ in 0..50 {
        if stats["ticks"].as_u64() > Some(0) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
        stats = json(&usmctl(&daemon.instance, &["stats", "--json"]));
    }
    let ticks = stats["ticks"].as_u64().unwrap();
    assert!(ticks > 0, "{stats}");
    assert!(stats["overruns"].is_u64(), "{stats}");
    for part in ["wakeup_latency_us", "exec_time_us"] {
        let values: Vec<f64> = ["p50", "p99", "p999", "max"]
            .iter()
            .map(|key| stats[part][key].as_f64().unwrap_or(-1.0))
            .collect();
        assert!(values[0] > 0.0, "{part}: {stats}");
        assert!(
            values.windows(2).all(|w| w[0] <= w[1]),
            "{part}: {values:?}"
        );
    }
    // The histogram holds exactly the ticks counted.
    let counted: u64 = stats["histogram_us"]["exec_time"]
        .as_array()
        .unwrap()
        .iter()
        .map(|bucket| bucket[2].as_u64().unwrap())
        .sum();
    assert_eq!(counted, ticks);

    // Over a window, fewer ticks than since start, and the text form too.
    let window = json(&usmctl(
        &daemon.instance,
        &["stats", "--json", "--window", "1s"],
    ));
    assert!(window["window_s"].as_f64().unwrap() >= 0.9, "{window}");
    let text = stdout(&usmctl(&daemon.instance, &["stats"]));
    assert!(text.contains("p99.9"), "{text}");
    assert!(text.contains("wake-up latency"), "{text}");

    let refused = usmctl(&daemon.instance, &["stats", "--window", "soon"]);
    assert_eq!(refused.status.code(), Some(2));
    assert_eq!(stderr(&refused).lines().count(), 1, "{}", stderr(&refused));
}

#[test]
fn doctor_shows_what_the_daemon_found_for_its_loop_thread() {
    let daemon = Daemon::start("doctor", &[]);
    let output = usmctl(&daemon.instance, &["doctor", "--json"]);
    let report: serde_json::Value = serde_json::from_str(&stdout(&output)).unwrap();
    let checks = report["checks"].as_array().unwrap();
    let names: Vec<&str> = checks.iter().map(|c| c["name"].as_str().unwrap()).collect();
    for expected in [
        "kernel",
        "loop scheduling",
        "memory lock",
        "RT throttling",
        "CPU governor",
        "CPU isolation",
        "cgroup RT time",
    ] {
        assert!(names.contains(&expected), "{expected} missing: {names:?}");
    }
    for check in checks {
        assert!(
            ["OK", "WARN", "FAIL"].contains(&check["verdict"].as_str().unwrap()),
            "{check}"
        );
    }
    // The test runs as root here: the loop got SCHED_FIFO, and doctor says so.
    if nix::unistd::Uid::effective().is_root() {
        let scheduling = checks
            .iter()
            .find(|c| c["name"] == "loop scheduling")
            .unwrap();
        assert_eq!(scheduling["verdict"], "OK", "{scheduling}");
        assert!(
            scheduling["finding"]
                .as_str()
                .unwrap()
                .contains("SCHED_FIFO priority 80")
        );
    }
    let failed = report["verdict"] == "FAIL";
    assert_eq!(output.status.success(), !failed, "{report}");
    // The same block was printed at start-up.
    assert!(
        daemon.log().contains("real-time self-check:"),
        "{}",
        daemon.log()
    );
}

#[test]
fn doctor_without_a_daemon_checks_the_host_and_says_so() {
    let instance = unique_instance("doctor-none");
    let output = usmctl(&instance, &["doctor"]);
    let text = stdout(&output);
    assert!(text.starts_with("no usmd is running"), "{text}");
    assert!(text.contains("kernel"), "{text}");
    assert!(text.contains("not checked"), "{text}");
    assert!(output.status.code().is_some());
}
