//! Measurement, as a test: the loop thread of a running usmd makes no system
//! call but its sleep, while clients connect, read, command and leave. It
//! traces only the loop thread (`strace -p <tid>`) and needs strace, which
//! `.ci/run` installs; without strace it says so and skips.

use std::process::{Command, Stdio};
use std::time::Duration;

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use usm_tests::{Daemon, config_file, stderr, usmctl};

/// Every sleep of a traced thread is a stop that strace, an ordinary
/// process, must answer. On a loaded machine that stalls the loop for long:
/// past the overrun limit, and (the drive held at full through a stall)
/// into overshoot that the following-error check sees; and the emulator,
/// an ordinary process too, catches up after its own stalls in one step
/// that looks like an encoder jump. Faults this test is not about.
const NO_STALL_FAULTS: &str =
    "[supervisor]\nmax_missed_periods = 0\nfollowing_error_ms = 0\nmax_step_counts = 1000000\n";

fn strace_missing() -> bool {
    let missing = Command::new("strace").arg("-V").output().is_err();
    if missing {
        eprintln!("skipped: strace is not installed (apt-get install strace)");
    }
    missing
}

#[test]
fn the_loop_thread_only_sleeps() {
    if strace_missing() {
        return;
    }
    let config = config_file("strace", NO_STALL_FAULTS);
    let daemon = Daemon::start("strace", &["--config", config.to_str().unwrap()]);
    let _ = std::fs::remove_file(&config);
    assert_the_loop_only_sleeps(&daemon, &[]);
}

/// The FPGA backend too: its reads and writes are volatile accesses to
/// mapped memory, not system calls.
#[test]
fn the_loop_thread_only_sleeps_on_the_fpga_backend() {
    if strace_missing() {
        return;
    }
    let emulator = usm_tests::Emulator::start("strace-emu", &["--index-at", "500"]);
    // The emulator's watchdog too: it runs at normal priority.
    let config = format!("[mmap]\nwatchdog_timeout_us = 1000000\n{NO_STALL_FAULTS}");
    let daemon = Daemon::start_on_emulator_with("strace-hw", &emulator, &config);
    // Homing on the index first: its search, latch and return too.
    assert_the_loop_only_sleeps(
        &daemon,
        &[vec!["enable"], vec!["home", "--method", "index", "--wait"]],
    );
}

/// Traces the loop thread while `first` and then the usual clients run.
fn assert_the_loop_only_sleeps(daemon: &Daemon, first: &[Vec<&str>]) {
    let tid = daemon.loop_thread_id();
    let summary = std::env::temp_dir().join(format!("usm-strace-{tid}.txt"));
    let mut strace = Command::new("strace")
        .args(["-qq", "-c", "-o"])
        .arg(&summary)
        .arg("-p")
        .arg(tid.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start strace");
    // A streamed trajectory: half a second of a 2° sine, a point a millisecond.
    let points = std::env::temp_dir().join(format!("usm-strace-{tid}.csv"));
    let mut text = String::from("time_s,position\n");
    for i in 0..=500 {
        let t = f64::from(i) * 1e-3;
        text.push_str(&format!(
            "{t:.3},{:.5}deg\n",
            2.0 * (std::f64::consts::TAU * t).sin()
        ));
    }
    std::fs::write(&points, text).expect("write the points");
    let points_path = points.to_str().expect("temp paths are UTF-8");
    // Give strace time to attach before the clients come.
    std::thread::sleep(Duration::from_millis(300));
    for args in first.iter().cloned().chain([
        vec!["status"],
        vec!["status", "--json"],
        vec!["setpoint", "36deg", "--wait"],
        vec!["watch", "--count", "2", "--interval", "50ms"],
        vec!["setpoint", "--relative", "-10deg", "--wait"],
        vec!["move", "10deg", "--velocity", "80deg/s", "--wait"],
        vec!["move", "20deg"],
        vec!["stop"],
        vec![
            "track",
            "sine",
            "--amplitude",
            "5deg",
            "--frequency",
            "2Hz",
            "--cycles",
            "2",
            "--wait",
        ],
        vec![
            "track",
            "triangle",
            "--amplitude",
            "2deg",
            "--frequency",
            "5Hz",
        ],
        vec!["stop"],
        vec!["track", "file", points_path, "--wait"],
        vec!["set", "kp=4", "lambda=0.5", "velocity=80deg/s"],
        vec!["get"],
        vec!["move", "0deg", "--wait"],
    ]) {
        let output = usmctl(&daemon.instance, &args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    }
    kill(Pid::from_raw(strace.id() as i32), Signal::SIGINT).expect("stop strace");
    strace.wait().expect("strace exits");
    let table = std::fs::read_to_string(&summary).expect("strace summary");
    let _ = std::fs::remove_file(&summary);
    let _ = std::fs::remove_file(&points);

    // Rows of `strace -c`: "% time seconds usecs/call calls [errors] syscall".
    let calls: Vec<(String, u64)> = table
        .lines()
        .filter(|line| {
            line.trim_start()
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
        })
        .filter_map(|line| {
            let fields: Vec<&str> = line.split_whitespace().collect();
            let name = fields.last()?.to_string();
            let count = fields.get(3)?.parse().ok()?;
            (name != "total").then_some((name, count))
        })
        .collect();
    assert!(!calls.is_empty(), "no rows in:\n{table}");
    for (name, count) in &calls {
        assert_eq!(
            name, "clock_nanosleep",
            "the loop thread called {name} {count} times:\n{table}"
        );
    }
    assert!(calls[0].1 > 100, "too few sleeps traced:\n{table}");
}
