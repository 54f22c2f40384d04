//! Commands from the network: a zenoh queryable on
//! `usm/<host>/<instance>/command`, read with the same parser and refused
//! in the same words as usmctl and the Foxglove view, then sent in order by
//! one worker ([`CommandQueue`]). Access control decides who may query.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use anyhow::{Context as _, Result};
use usm_client::command_queue::{CommandQueue, Outcome};
use usm_client::json_command;
use usm_client::remote::{self, keys};
use usm_shm_schema::InstanceName;
use usm_shm_schema::cli::error_line;
use zenoh::bytes::Encoding;
use zenoh::query::{Query, Queryable};
use zenoh::{Session, Wait};

use crate::bridge::Counters;

/// Commands waiting to be sent; more are refused as "busy", as they are
/// from a Foxglove viewer. One that waited past `QUEUE_WAIT_LIMIT` is not
/// sent: its answer could come after its client has stopped waiting.
const QUEUE: usize = 16;

pub struct CommandGate {
    instance: InstanceName,
    queue: CommandQueue,
    counters: Arc<Counters>,
}

impl CommandGate {
    /// Opens the worker's own connection to the instance.
    pub fn start(instance: &InstanceName, counters: Arc<Counters>) -> Result<Arc<CommandGate>> {
        let queue = CommandQueue::start(
            instance,
            QUEUE,
            Some(remote::QUEUE_WAIT_LIMIT),
            "usm-gateway",
            &format!("gw-cmd-{instance}"),
        )
        .with_context(|| format!("cannot take commands for instance '{instance}'"))?;
        Ok(Arc::new(CommandGate {
            instance: instance.clone(),
            queue,
            counters,
        }))
    }

    /// The queryable the commands come through.
    pub fn declare(
        self: &Arc<CommandGate>,
        session: &Session,
        key: String,
    ) -> Result<Queryable<()>> {
        let gate = Arc::clone(self);
        let exact = key.clone();
        session
            .declare_queryable(&key)
            .callback(move |query| gate.take(query, &exact))
            .wait()
            .map_err(|error| anyhow::anyhow!("cannot declare the queryable {key}: {error}"))
    }

    /// Sends nothing more; what is queued is answered "not sent".
    pub fn shut_down(&self) {
        self.queue.shut_down();
    }

    fn take(&self, query: Query, exact: &str) {
        // A query on a wildcard (usm/**) would reach every axis at once, and
        // slip past access-control rules written for the exact keys.
        if query.key_expr().as_str() != exact {
            self.refuse(
                query,
                &format!("a command must be sent to one axis, to the exact key {exact}"),
            );
            return;
        }
        let payload = query
            .payload()
            .map(|payload| payload.to_bytes().into_owned())
            .unwrap_or_default();
        let command = match json_command::parse_command(&payload) {
            Ok(command) => command,
            Err(error) => {
                let words = error_line(&error);
                self.refuse(query, &words);
                return;
            }
        };
        let name = command.name();
        let instance = self.instance.clone();
        let counters = Arc::clone(&self.counters);
        let reply_key = exact.to_string();
        self.queue.submit(
            command,
            Box::new(move |outcome: Outcome| {
                match &outcome {
                    Ok(accepted) => {
                        counters.commands_accepted.fetch_add(1, Ordering::Relaxed);
                        eprintln!("usm-gateway: {instance}: {name} accepted: {accepted}");
                    }
                    Err(refusal) => {
                        counters.commands_refused.fetch_add(1, Ordering::Relaxed);
                        eprintln!("usm-gateway: {instance}: {name} refused: {refusal}");
                    }
                }
                // A client that gave up waiting no longer hears it.
                let _ = match outcome {
                    Ok(accepted) => query
                        .reply(&reply_key, accepted.to_string())
                        .encoding(Encoding::APPLICATION_JSON)
                        .wait(),
                    Err(refusal) => query
                        .reply_err(refusal.words)
                        .encoding(keys::refusal_encoding(refusal.reason))
                        .wait(),
                };
            }),
        );
    }

    fn refuse(&self, query: Query, words: &str) {
        self.counters
            .commands_refused
            .fetch_add(1, Ordering::Relaxed);
        eprintln!("usm-gateway: {}: refused: {words}", self.instance);
        let _ = query
            .reply_err(words.to_string())
            .encoding(Encoding::TEXT_PLAIN)
            .wait();
    }
}
