//! Commands that arrive from other threads (a viewer's, the network's),
//! sent to one instance in the order they came by a thread of its own that
//! owns the axis. A full queue refuses at once ("busy"), so a flooding
//! client cannot queue minutes of moves; at shutdown what is still queued
//! is answered "not sent". A queue may also refuse a command that waited so
//! long that its answer could come after its sender has stopped waiting
//! ("not sent: it waited"), so that a command its sender was told had
//! failed does not move the axis later. Used by `usmctl foxglove` and
//! `usm-gateway`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde_json::Value;
use thiserror::Error;
use usm_shm_schema::cli::error_line;
use usm_shm_schema::{InstanceName, RejectReason};

use crate::axis::Axis;
use crate::connection::ConnectError;
use crate::json_command::Command;

/// What became of a command: the daemon's acceptance as JSON, or its refusal.
pub type Outcome = Result<Value, Refusal>;

/// A refused command: the one line usmctl prints, and the daemon's reason
/// code when the daemon refused it (None for the client's own refusals:
/// bad input, busy, not sent).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal {
    pub words: String,
    pub reason: Option<RejectReason>,
}

impl Refusal {
    /// Refused by the client itself, in `words`.
    pub fn said(words: String) -> Refusal {
        Refusal {
            words,
            reason: None,
        }
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.words)
    }
}

/// Called once with the outcome, from the worker or at once.
pub type Respond = Box<dyn FnOnce(Outcome) + Send>;

struct Job {
    command: Command,
    respond: Respond,
    queued: Instant,
}

#[derive(Debug, Error)]
pub enum CommandQueueStartError {
    #[error("cannot start the command thread")]
    Spawn(#[source] std::io::Error),
    #[error(transparent)]
    Connect(#[from] ConnectError),
    #[error("the command thread ended before opening the instance")]
    Ended,
}

/// The queue and the worker that empties it.
pub struct CommandQueue {
    /// Who is stopping, for the "not sent" words: "usmctl foxglove".
    owner: &'static str,
    capacity: usize,
    queue: Mutex<Option<SyncSender<Job>>>,
    stopping: Arc<AtomicBool>,
    worker: Mutex<Option<JoinHandle<()>>>,
}

impl CommandQueue {
    /// Opens the worker's own connection to the instance first, so that a
    /// missing daemon is said here, not at the first command. A command
    /// that has waited longer than `max_wait` when its turn comes is not
    /// sent (None: every command is sent, however long it waited).
    pub fn start(
        instance: &InstanceName,
        capacity: usize,
        max_wait: Option<Duration>,
        owner: &'static str,
        thread_name: &str,
    ) -> Result<CommandQueue, CommandQueueStartError> {
        let stopping = Arc::new(AtomicBool::new(false));
        let (queue, jobs) = std::sync::mpsc::sync_channel::<Job>(capacity);
        let (opened, open_result) = std::sync::mpsc::channel();
        let name = instance.clone();
        let worker_stopping = Arc::clone(&stopping);
        let worker = std::thread::Builder::new()
            .name(thread_name.into())
            .spawn(move || match Axis::open_instance(&name) {
                Ok(axis) => {
                    let _ = opened.send(Ok(()));
                    run_worker(axis, jobs, &worker_stopping, max_wait, owner);
                }
                Err(error) => {
                    let _ = opened.send(Err(error));
                }
            })
            .map_err(CommandQueueStartError::Spawn)?;
        open_result
            .recv()
            .map_err(|_| CommandQueueStartError::Ended)??;
        Ok(CommandQueue {
            owner,
            capacity,
            queue: Mutex::new(Some(queue)),
            stopping,
            worker: Mutex::new(Some(worker)),
        })
    }

    /// Queues the command, or refuses it at once when the queue is full or
    /// stopping; `respond` gets the outcome either way.
    pub fn submit(&self, command: Command, respond: Respond) {
        let job = Job {
            command,
            respond,
            queued: Instant::now(),
        };
        let queued = match self.queue.lock() {
            Ok(queue) => match queue.as_ref() {
                Some(queue) => queue.try_send(job),
                None => Err(TrySendError::Disconnected(job)),
            },
            Err(_) => Err(TrySendError::Disconnected(job)),
        };
        match queued {
            Ok(()) => {}
            Err(TrySendError::Full(job)) => (job.respond)(Err(Refusal::said(format!(
                "busy: {} commands are waiting to be sent; send this one again",
                self.capacity
            )))),
            Err(TrySendError::Disconnected(job)) => {
                (job.respond)(Err(Refusal::said(not_sent(self.owner))))
            }
        }
    }

    /// Sends nothing more: what is queued is answered "not sent", the
    /// command under way finishes (within the reply timeout), then the
    /// worker ends.
    pub fn shut_down(&self) {
        self.stopping.store(true, Ordering::Relaxed);
        if let Ok(mut queue) = self.queue.lock() {
            queue.take();
        }
        let worker = self.worker.lock().ok().and_then(|mut worker| worker.take());
        if let Some(worker) = worker {
            let _ = worker.join();
        }
    }
}

impl Drop for CommandQueue {
    fn drop(&mut self) {
        self.shut_down();
    }
}

fn not_sent(owner: &str) -> String {
    format!("not sent: {owner} is stopping")
}

fn run_worker(
    mut axis: Axis,
    jobs: Receiver<Job>,
    stopping: &AtomicBool,
    max_wait: Option<Duration>,
    owner: &str,
) {
    for job in jobs {
        let waited = job.queued.elapsed();
        // The wait is judged first: a bridge that stops because its daemon
        // went silent stops while the command ahead is still waiting for
        // that daemon, and the words for what waited behind it must not
        // depend on which of the two timeouts ran out first.
        let outcome = if let Some(limit) = max_wait.filter(|&limit| waited > limit) {
            Err(Refusal::said(format!(
                "not sent: it waited {} ms in {owner}'s queue behind other commands, past the {} ms after which its answer could come too late for its sender; send it again",
                waited.as_millis(),
                limit.as_millis()
            )))
        } else if stopping.load(Ordering::Relaxed) {
            Err(Refusal::said(not_sent(owner)))
        } else {
            job.command.execute(&mut axis).map_err(|error| Refusal {
                reason: error.reason(),
                words: error_line(&error),
            })
        };
        (job.respond)(outcome);
    }
}
