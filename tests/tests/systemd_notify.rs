//! systemd supervision as systemd would see it: the test binds the
//! notification socket, starts usmd with `NOTIFY_SOCKET` and `WATCHDOG_USEC`
//! as systemd sets them, and reads what arrives: `READY=1` once the loop
//! ticks, `WATCHDOG=1` while it does, none while the loop thread alone is
//! stopped (ptrace), pings again after, and `STOPPING=1` on SIGTERM.

use std::os::unix::net::UnixDatagram;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use nix::sys::ptrace;
use nix::sys::signal::Signal;
use nix::sys::wait::{WaitPidFlag, waitpid};
use nix::unistd::Pid;
use usm_tests::{Daemon, status_json, unique_instance, usmd_path};

/// What systemd would pass for `WatchdogSec=400ms`: pings every 200 ms.
const WATCHDOG_USEC: &str = "400000";

struct NotifySocket {
    socket: UnixDatagram,
    dir: PathBuf,
}

impl NotifySocket {
    fn bind(tag: &str) -> NotifySocket {
        let dir = std::env::temp_dir().join(unique_instance(tag));
        std::fs::create_dir_all(&dir).unwrap();
        let socket = UnixDatagram::bind(dir.join("notify")).unwrap();
        socket
            .set_read_timeout(Some(Duration::from_millis(50)))
            .unwrap();
        NotifySocket { socket, dir }
    }

    fn path(&self) -> PathBuf {
        self.dir.join("notify")
    }

    /// Every message that arrives within `span`.
    fn collect(&self, span: Duration) -> Vec<String> {
        let until = Instant::now() + span;
        let mut messages = Vec::new();
        let mut buffer = [0u8; 4096];
        while Instant::now() < until {
            if let Ok(len) = self.socket.recv(&mut buffer) {
                messages.push(String::from_utf8_lossy(&buffer[..len]).into_owned());
            }
        }
        messages
    }

    /// Waits (bounded) for a message that contains `text`.
    fn wait_for(&self, text: &str, limit: Duration) -> Option<String> {
        let until = Instant::now() + limit;
        let mut buffer = [0u8; 4096];
        while Instant::now() < until {
            if let Ok(len) = self.socket.recv(&mut buffer) {
                let message = String::from_utf8_lossy(&buffer[..len]).into_owned();
                if message.contains(text) {
                    return Some(message);
                }
            }
        }
        None
    }
}

impl Drop for NotifySocket {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn pings(messages: &[String]) -> usize {
    messages
        .iter()
        .filter(|message| message.lines().any(|line| line == "WATCHDOG=1"))
        .count()
}

/// Stops one thread of another process (ptrace) until dropped; the rest
/// of the process runs on.
struct StoppedThread(Pid);

impl StoppedThread {
    fn stop(tid: u32) -> StoppedThread {
        let tid = Pid::from_raw(tid as i32);
        ptrace::seize(tid, ptrace::Options::empty()).expect("ptrace seize the loop thread");
        ptrace::interrupt(tid).expect("ptrace interrupt");
        waitpid(tid, Some(WaitPidFlag::__WALL)).expect("wait for the thread to stop");
        StoppedThread(tid)
    }
}

impl Drop for StoppedThread {
    fn drop(&mut self) {
        let _ = ptrace::detach(self.0, None);
    }
}

#[test]
fn ready_then_pings_while_ticking_none_while_stalled_and_stopping() {
    let notify = NotifySocket::bind("notify");
    let mut command = Command::new(usmd_path());
    command
        .env("NOTIFY_SOCKET", notify.path())
        .env("WATCHDOG_USEC", WATCHDOG_USEC);
    let mut daemon = Daemon::start_command("notify", command, &[]);

    let ready = notify
        .wait_for("READY=1", Duration::from_secs(10))
        .unwrap_or_else(|| panic!("no READY=1; log:\n{}", daemon.log()));
    assert!(ready.contains("STATUS=instance"), "{ready}");
    assert!(status_json(&daemon.instance)["tick"].as_u64().unwrap_or(0) > 0);

    // While the loop ticks: pings at half the timeout.
    let ticking = notify.collect(Duration::from_millis(1500));
    assert!(pings(&ticking) >= 2, "{ticking:?}; log:\n{}", daemon.log());

    // The loop thread alone stopped: the main thread still runs, but the
    // tick counter stands still, so the pings stop.
    {
        let _stopped = StoppedThread::stop(daemon.loop_thread_id());
        // A ping for ticks made just before the stop may still be under way.
        let _ = notify.collect(Duration::from_millis(500));
        let stalled = notify.collect(Duration::from_millis(1500));
        assert_eq!(pings(&stalled), 0, "{stalled:?}");
    }
    let resumed = notify.wait_for("WATCHDOG=1", Duration::from_secs(10));
    assert!(resumed.is_some(), "no ping after the loop resumed");
    let log = daemon.log();
    assert!(log.contains("has not ticked"), "{log}");
    assert!(log.contains("ticks again"), "{log}");

    assert!(daemon.stop_with(Signal::SIGTERM).success());
    let rest = notify.collect(Duration::from_millis(200));
    assert!(
        rest.iter().any(|message| message.contains("STOPPING=1")),
        "{rest:?}"
    );
}

#[test]
fn without_notify_socket_nothing_is_sent_and_a_bad_one_is_refused() {
    let daemon = Daemon::start("no-notify", &[]);
    assert!(!daemon.log().contains("watchdog"));
    drop(daemon);

    let mut command = Command::new(usmd_path());
    command.env("NOTIFY_SOCKET", "relative/socket");
    let instance = unique_instance("bad-notify");
    let mut daemon = Daemon::spawn_command(&instance, command, &[]);
    assert_eq!(daemon.wait_exit().code(), Some(1));
    let log = daemon.log();
    assert!(log.contains("NOTIFY_SOCKET='relative/socket'"), "{log}");
    assert_eq!(log.lines().filter(|line| line.contains("ERROR")).count(), 1);
}
