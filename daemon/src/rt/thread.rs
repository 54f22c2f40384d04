//! The loop thread: it makes itself real-time, reports how that went, and
//! then does nothing but tick until asked to stop. It owns no IPC ports;
//! commands come in and samples go out through lock-free queues.

use std::sync::Arc;
use std::sync::mpsc;
use std::thread::JoinHandle;

use thiserror::Error;

use super::clock::MonotonicClock;
use super::setup::{RtOptions, RtReport, RtSetupError, prepare_current_thread};
use crate::backend::Backend;
use crate::loop_body::{LoopBody, LoopCommand};
use crate::runner::{LoopStatus, Runner, StateQueue, StateSink};
use usm_control::PositionController;

/// Stack of the loop thread; part of it is prefaulted by the setup.
const LOOP_STACK_BYTES: usize = 1024 * 1024;

#[derive(Debug, Error)]
pub enum LoopThreadError {
    #[error("cannot start the loop thread: {0}")]
    Spawn(std::io::Error),
    #[error(transparent)]
    RealTime(#[from] RtSetupError),
    #[error("the loop thread ended before it started ticking")]
    DiedAtStart,
    #[error("the loop thread panicked")]
    Panicked,
}

/// What the loop reports when it ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoopSummary {
    pub ticks: u64,
    pub overruns: u64,
    pub samples_dropped: u64,
}

pub struct LoopThread {
    handle: JoinHandle<LoopSummary>,
    pub report: RtReport,
}

impl LoopThread {
    pub fn is_finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// Waits for the loop to end (after `LoopStatus::request_stop`).
    pub fn join(self) -> Result<LoopSummary, LoopThreadError> {
        self.handle.join().map_err(|_| LoopThreadError::Panicked)
    }
}

/// Starts the loop; returns once it is set up and about to tick, or failed.
pub fn spawn_loop_thread<B: Backend + Send + 'static, K: PositionController + Send + 'static>(
    body: LoopBody<B, K>,
    commands: rtrb::Consumer<LoopCommand>,
    states: StateQueue,
    status: Arc<LoopStatus>,
    rt: RtOptions,
    period_ns: u64,
) -> Result<LoopThread, LoopThreadError> {
    let (ready_tx, ready_rx) = mpsc::sync_channel::<Result<RtReport, LoopThreadError>>(1);
    let handle = std::thread::Builder::new()
        .name("usmd-loop".to_string())
        .stack_size(LOOP_STACK_BYTES)
        .spawn(move || {
            let report = match prepare_current_thread(&rt) {
                Ok(report) => report,
                Err(error) => {
                    let _ = ready_tx.send(Err(error.into()));
                    return LoopSummary::default();
                }
            };
            let mut runner = Runner::new(body, MonotonicClock::new(period_ns), commands, states);
            // The receiver waits for this; if it has gone, the daemon is exiting anyway.
            if ready_tx.send(Ok(report)).is_err() {
                return LoopSummary::default();
            }
            let ticked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                runner.run_until_stopped(&status);
            }));
            if let Err(panic) = ticked {
                // Whatever went wrong, the drive goes off before the thread dies.
                runner.shutdown(&status);
                std::panic::resume_unwind(panic);
            }
            LoopSummary {
                ticks: status.ticks.load(core::sync::atomic::Ordering::Relaxed),
                overruns: runner.clock.overruns(),
                samples_dropped: runner.sink.dropped(),
            }
        })
        .map_err(LoopThreadError::Spawn)?;
    match ready_rx.recv() {
        Ok(Ok(report)) => Ok(LoopThread { handle, report }),
        Ok(Err(error)) => {
            let _ = handle.join();
            Err(error)
        }
        Err(_) => {
            let _ = handle.join();
            Err(LoopThreadError::DiedAtStart)
        }
    }
}
