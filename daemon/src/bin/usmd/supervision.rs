//! The daemon's side of systemd supervision: `READY=1` once the loop has
//! ticked, `WATCHDOG=1` only while the loop's tick counter moves (a stalled
//! loop stops the pings and systemd restarts the service), `STOPPING=1`.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::Result;
use usmd::notify::{Notifier, Progress, ProgressWatchdog};
use usmd::runner::LoopStatus;

/// Longest wait for the first tick before READY=1 is sent anyway: the
/// daemon is up, and the watchdog then tells whether the loop is not.
const FIRST_TICK_WAIT: Duration = Duration::from_secs(2);

pub struct Supervision {
    notifier: Notifier,
    watchdog: Option<ProgressWatchdog>,
}

impl Supervision {
    pub fn from_env() -> Result<Supervision> {
        let notifier = Notifier::from_env()?;
        Ok(Supervision {
            notifier,
            watchdog: None,
        })
    }

    /// Waits for the loop's first ticks, then tells the service manager.
    pub fn ready(&mut self, status: &LoopStatus, summary: &str) {
        let started = Instant::now();
        while status.ticks.load(Ordering::Relaxed) < 2 && started.elapsed() < FIRST_TICK_WAIT {
            std::thread::sleep(Duration::from_millis(1));
        }
        if !self.notifier.is_active() {
            return;
        }
        if let Err(error) = self.notifier.ready(summary) {
            tracing::warn!("cannot tell systemd the daemon is ready: {error}");
        }
        if let Some(timeout) = self.notifier.watchdog_timeout() {
            let watchdog = ProgressWatchdog::new(
                timeout,
                status.ticks.load(Ordering::Relaxed),
                Instant::now(),
            );
            tracing::info!(
                "systemd watchdog: {} ms, pinged every {} ms while the loop ticks",
                timeout.as_millis(),
                watchdog.interval().as_millis()
            );
            self.watchdog = Some(watchdog);
        }
    }

    /// Called every pass of the main thread; pings if due and the loop moved.
    pub fn poll(&mut self, status: &LoopStatus) {
        let Some(watchdog) = &mut self.watchdog else {
            return;
        };
        let ticks = status.ticks.load(Ordering::Relaxed);
        let was_stalled = watchdog.stalled_checks > 0;
        match watchdog.check(ticks, Instant::now()) {
            Progress::NotDue => {}
            Progress::Ticking => {
                if was_stalled {
                    tracing::warn!("the control loop ticks again; watchdog pings resumed");
                }
                if self.notifier.watchdog().is_err() {
                    tracing::warn!("cannot send the watchdog ping to systemd");
                }
            }
            Progress::Stalled => {
                if !was_stalled {
                    tracing::error!(
                        "the control loop has not ticked for {} ms: watchdog pings withheld",
                        watchdog.interval().as_millis()
                    );
                }
            }
        }
    }

    pub fn stopping(&self) {
        let _ = self.notifier.stopping();
    }
}
