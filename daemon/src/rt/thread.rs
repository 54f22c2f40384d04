//! The loop thread: it creates its own iceoryx2 node and state publisher
//! (ports are not `Send`), makes itself real-time, reports how that went,
//! and then does nothing but tick until asked to stop.

use std::sync::Arc;
use std::sync::mpsc;
use std::thread::JoinHandle;

use thiserror::Error;
use usm_shm_schema::InstanceName;

use super::clock::MonotonicClock;
use super::setup::{RtOptions, RtReport, RtSetupError, prepare_current_thread};
use crate::backend::Backend;
use crate::ipc::{StatePublisher, StatePublisherError};
use crate::loop_body::{LoopBody, LoopCommand};
use crate::runner::{LoopStatus, Runner};

/// Stack of the loop thread; part of it is prefaulted by the setup.
const LOOP_STACK_BYTES: usize = 1024 * 1024;

#[derive(Debug, Error)]
pub enum LoopThreadError {
    #[error("cannot start the loop thread: {0}")]
    Spawn(std::io::Error),
    #[error(transparent)]
    Publisher(#[from] StatePublisherError),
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
    pub publish_failures: u64,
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
pub fn spawn_loop_thread<B: Backend + Send + 'static>(
    instance: InstanceName,
    body: LoopBody<B>,
    commands: rtrb::Consumer<LoopCommand>,
    status: Arc<LoopStatus>,
    rt: RtOptions,
    period_ns: u64,
) -> Result<LoopThread, LoopThreadError> {
    let (ready_tx, ready_rx) = mpsc::sync_channel::<Result<RtReport, LoopThreadError>>(1);
    let handle = std::thread::Builder::new()
        .name("usmd-loop".to_string())
        .stack_size(LOOP_STACK_BYTES)
        .spawn(move || {
            // Real-time first: with --require-rt a refusal creates no IPC at all.
            let report = match prepare_current_thread(&rt) {
                Ok(report) => report,
                Err(error) => {
                    let _ = ready_tx.send(Err(error.into()));
                    return LoopSummary::default();
                }
            };
            let publisher = match StatePublisher::create(&instance) {
                Ok(publisher) => publisher,
                Err(error) => {
                    let _ = ready_tx.send(Err(error.into()));
                    return LoopSummary::default();
                }
            };
            let mut runner = Runner::new(body, MonotonicClock::new(period_ns), commands, publisher);
            // The receiver waits for this; if it has gone, the daemon is exiting anyway.
            if ready_tx.send(Ok(report)).is_err() {
                return LoopSummary::default();
            }
            runner.run_until_stopped(&status);
            LoopSummary {
                ticks: status.ticks.load(core::sync::atomic::Ordering::Relaxed),
                overruns: runner.clock.overruns(),
                publish_failures: runner.sink.send_failures,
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
