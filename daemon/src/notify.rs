//! The systemd notification protocol (sd_notify(3)): `READY=1` once the loop
//! ticks, `WATCHDOG=1` while it makes progress, `STOPPING=1` on the way out.
//! The `sd-notify` crate spells the messages; the address is resolved here,
//! as the crate knows no @abstract names. Without `NOTIFY_SOCKET` (not under
//! systemd) every call does nothing.

use std::io;
use std::os::linux::net::SocketAddrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::time::{Duration, Instant};

use sd_notify::NotifyState;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum NotifyError {
    #[error("NOTIFY_SOCKET='{0}' is not usable: use an absolute socket path or an @abstract name")]
    BadAddress(String),
    #[error("cannot create the notification socket")]
    Socket(#[source] io::Error),
}

/// The service manager's notification socket, if there is one.
pub struct Notifier {
    target: Option<(UnixDatagram, SocketAddr)>,
    watchdog_timeout: Option<Duration>,
}

impl Notifier {
    /// Reads `NOTIFY_SOCKET`, `WATCHDOG_USEC` and `WATCHDOG_PID` as systemd sets them.
    pub fn from_env() -> Result<Notifier, NotifyError> {
        let socket = std::env::var("NOTIFY_SOCKET").ok();
        let watchdog_usec = std::env::var("WATCHDOG_USEC").ok();
        let watchdog_pid = std::env::var("WATCHDOG_PID").ok();
        Notifier::new(
            socket.as_deref(),
            watchdog_usec.as_deref(),
            watchdog_pid.as_deref(),
            std::process::id(),
        )
    }

    /// Parsed here, not by the crate's `watchdog_enabled`: it reads only the
    /// process environment, and takes `WATCHDOG_USEC=0` or an unreadable
    /// `WATCHDOG_PID` as a watchdog that is on.
    pub fn new(
        socket: Option<&str>,
        watchdog_usec: Option<&str>,
        watchdog_pid: Option<&str>,
        own_pid: u32,
    ) -> Result<Notifier, NotifyError> {
        let target = match socket.filter(|path| !path.is_empty()) {
            None => None,
            Some(path) => {
                let address = notify_address(path)?;
                let socket = UnixDatagram::unbound().map_err(NotifyError::Socket)?;
                Some((socket, address))
            }
        };
        // WATCHDOG_PID names the process the watchdog is meant for; a child
        // that inherited the variables must not answer for its parent.
        let for_us = watchdog_pid.is_none_or(|pid| pid.trim().parse::<u32>() == Ok(own_pid));
        let watchdog_timeout = watchdog_usec
            .and_then(|usec| usec.trim().parse::<u64>().ok())
            .filter(|&usec| usec > 0 && for_us)
            .map(Duration::from_micros);
        Ok(Notifier {
            target,
            watchdog_timeout,
        })
    }

    /// True under a service manager that listens.
    pub fn is_active(&self) -> bool {
        self.target.is_some()
    }

    /// `WatchdogSec=` as the service manager passed it, if the watchdog is on.
    pub fn watchdog_timeout(&self) -> Option<Duration> {
        self.target.as_ref().and(self.watchdog_timeout)
    }

    pub fn ready(&self, status: &str) -> io::Result<()> {
        self.send(&[
            NotifyState::Ready,
            NotifyState::Status(status),
            NotifyState::MainPid(std::process::id()),
        ])
    }

    pub fn watchdog(&self) -> io::Result<()> {
        self.send(&[NotifyState::Watchdog])
    }

    pub fn stopping(&self) -> io::Result<()> {
        self.send(&[
            NotifyState::Stopping,
            NotifyState::Status("stopping: drive off"),
        ])
    }

    /// Sends one datagram of `KEY=value` lines; errors are returned, not logged.
    fn send(&self, states: &[NotifyState]) -> io::Result<()> {
        let Some((socket, address)) = &self.target else {
            return Ok(());
        };
        let lines: Vec<String> = states.iter().map(NotifyState::to_string).collect();
        socket
            .send_to_addr(lines.join("\n").as_bytes(), address)
            .map(drop)
    }
}

/// `NOTIFY_SOCKET` as sd_notify(3) reads it: a socket path, or `@name` in
/// the abstract namespace.
fn notify_address(path: &str) -> Result<SocketAddr, NotifyError> {
    match path.strip_prefix('@') {
        Some(name) => SocketAddr::from_abstract_name(name),
        None if path.starts_with('/') => SocketAddr::from_pathname(path),
        None => Err(io::ErrorKind::InvalidInput.into()),
    }
    .map_err(|_| NotifyError::BadAddress(path.to_string()))
}

/// Decides when to send `WATCHDOG=1`: at half the timeout, and only if the
/// loop's tick counter moved since the last ping. A stalled loop therefore
/// stops the pings, and systemd restarts the service.
#[derive(Debug)]
pub struct ProgressWatchdog {
    interval: Duration,
    last_check: Instant,
    last_ticks: u64,
    /// Consecutive checks that saw no progress.
    pub stalled_checks: u32,
}

/// What one look at the loop found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Not time to look yet.
    NotDue,
    /// The loop ticked since the last look: ping.
    Ticking,
    /// The loop did not tick since the last look: no ping.
    Stalled,
}

impl ProgressWatchdog {
    /// Pings at half of `timeout`, as sd_watchdog_enabled(3) recommends.
    pub fn new(timeout: Duration, ticks_now: u64, now: Instant) -> ProgressWatchdog {
        ProgressWatchdog {
            interval: timeout / 2,
            last_check: now,
            last_ticks: ticks_now,
            stalled_checks: 0,
        }
    }

    pub fn interval(&self) -> Duration {
        self.interval
    }

    pub fn check(&mut self, ticks_now: u64, now: Instant) -> Progress {
        if now.duration_since(self.last_check) < self.interval {
            return Progress::NotDue;
        }
        self.last_check = now;
        if ticks_now != self.last_ticks {
            self.last_ticks = ticks_now;
            self.stalled_checks = 0;
            Progress::Ticking
        } else {
            self.stalled_checks += 1;
            Progress::Stalled
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn watchdog_pings_only_on_progress() {
        let start = Instant::now();
        let mut watchdog = ProgressWatchdog::new(Duration::from_millis(200), 5, start);
        let at = |ms| start + Duration::from_millis(ms);
        assert_eq!(watchdog.check(6, at(50)), Progress::NotDue);
        assert_eq!(watchdog.check(90, at(100)), Progress::Ticking);
        assert_eq!(watchdog.check(90, at(150)), Progress::NotDue);
        assert_eq!(watchdog.check(90, at(200)), Progress::Stalled);
        assert_eq!(watchdog.check(90, at(300)), Progress::Stalled);
        assert_eq!(watchdog.stalled_checks, 2);
        assert_eq!(watchdog.check(91, at(400)), Progress::Ticking);
        assert_eq!(watchdog.stalled_checks, 0);
    }

    #[test]
    fn environment_is_read_as_systemd_writes_it() {
        let none = Notifier::new(None, Some("1000000"), None, 7).unwrap();
        assert!(!none.is_active());
        assert_eq!(none.watchdog_timeout(), None);
        assert!(none.ready("x").is_ok());

        let ours = Notifier::new(Some("@usm-test"), Some("2000000"), Some("7"), 7).unwrap();
        assert_eq!(ours.watchdog_timeout(), Some(Duration::from_secs(2)));
        let parents = Notifier::new(Some("@usm-test"), Some("2000000"), Some("8"), 7).unwrap();
        assert_eq!(parents.watchdog_timeout(), None);

        let error = Notifier::new(Some("relative/path"), None, None, 7)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(error.contains("absolute socket path"), "{error}");
    }

    #[test]
    fn messages_reach_a_bound_socket() {
        let dir = std::env::temp_dir().join(format!("usm-notify-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("notify.sock");
        let _ = std::fs::remove_file(&path);
        let listener = UnixDatagram::bind(&path).unwrap();
        let notifier = Notifier::new(path.to_str(), None, None, 7).unwrap();
        notifier.ready("ticking").unwrap();
        let mut buffer = [0u8; 256];
        let len = listener.recv(&mut buffer).unwrap();
        let text = String::from_utf8_lossy(&buffer[..len]);
        assert!(text.starts_with("READY=1\nSTATUS=ticking"), "{text}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
