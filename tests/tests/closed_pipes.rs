//! Output that nobody reads any more: a usmd whose stderr (its log) is a
//! pipe closed by the reader goes on serving and stops cleanly, and the
//! command-line tools piped into `head` end quietly instead of panicking.

use std::io::{BufRead, BufReader};
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use usm_tests::{
    leftover_files, status_json, stderr, unique_instance, usmctl, usmctl_path, usmd_path,
};

#[test]
fn usmd_goes_on_when_its_log_pipe_is_closed() {
    let instance = unique_instance("closed-log");
    let mut daemon = Command::new(usmd_path())
        .args(["--instance", &instance])
        .env_remove("USM_INSTANCE")
        .env_remove("JOURNAL_STREAM")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read the first log line, then close the pipe: every later line fails.
    let mut log = BufReader::new(daemon.stderr.take().unwrap());
    let mut first = String::new();
    log.read_line(&mut first).unwrap();
    drop(log);
    let start = Instant::now();
    while !usmctl(&instance, &["status"]).status.success() {
        assert!(
            daemon.try_wait().unwrap().is_none(),
            "usmd died when its log pipe was closed"
        );
        assert!(start.elapsed() < Duration::from_secs(10), "never served");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Each of these logs a line that can no longer be written.
    for args in [
        &["disable"][..],
        &["enable"],
        &["setpoint", "10deg", "--wait"],
    ] {
        let output = usmctl(&instance, args);
        assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    }
    assert_eq!(status_json(&instance)["mode"], "enabled");
    assert!(daemon.try_wait().unwrap().is_none(), "usmd died");

    kill(Pid::from_raw(daemon.id() as i32), Signal::SIGTERM).unwrap();
    let status = daemon.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{status:?}");
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
}

/// Runs `program args` with stdout a pipe whose read end is closed before
/// it starts (as `| head` that has already exited), and returns its exit
/// status and stderr. Closed first, so no other process can hold it open.
fn into_closed_pipe(
    program: &std::path::Path,
    args: &[&str],
) -> (std::process::ExitStatus, String) {
    let (read_end, write_end) = nix::unistd::pipe2(nix::fcntl::OFlag::O_CLOEXEC).unwrap();
    drop(read_end);
    let output = Command::new(program)
        .args(args)
        .stdout(Stdio::from(write_end))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    (
        output.status,
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn tools_piped_into_a_closed_reader_end_quietly() {
    let (status, err) = into_closed_pipe(&usmd_path(), &["simulate"]);
    assert!(!err.contains("panicked"), "usmd simulate: {err}");
    assert_eq!(
        status.signal(),
        Some(Signal::SIGPIPE as i32),
        "{status:?} {err}"
    );

    let (status, err) = into_closed_pipe(&usmctl_path(), &["completions", "bash"]);
    assert!(!err.contains("panicked"), "usmctl completions: {err}");
    assert_eq!(
        status.signal(),
        Some(Signal::SIGPIPE as i32),
        "{status:?} {err}"
    );
}
