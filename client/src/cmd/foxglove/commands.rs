//! Commands from Foxglove viewers: client-publish on `/usm/command` and one
//! service per command, refused unless `--allow-commands`. One worker
//! thread owns the axis and sends them in the order they came.

use std::sync::Arc;

use anyhow::Result;
use foxglove::Schema;
use foxglove::websocket::service::{Handler, Request, Responder, Service, ServiceSchema};
use foxglove::websocket::{Client, ClientChannel, ServerListener, Status};
use usm_client::command_queue::{CommandQueue, Outcome, Refusal, Respond};
use usm_client::json_command::{self, COMMAND_NAMES, Command, ParseCommandError};
use usm_shm_schema::InstanceName;
use usm_shm_schema::cli::error_line;

/// The topic a viewer publishes commands on.
pub const COMMAND_TOPIC: &str = "/usm/command";

/// Commands waiting for the worker; more are refused as "busy", so a
/// flooding viewer cannot queue minutes of moves.
const QUEUE: usize = 16;

/// The gate every command from a viewer passes: refuses all of them
/// (without `--allow-commands`), or hands them to the queue.
pub struct Gate {
    queue: Option<CommandQueue>,
}

impl Gate {
    /// With `allow`, opens the queue's own connection to the instance first.
    pub fn start(instance: &InstanceName, allow: bool) -> Result<Arc<Gate>> {
        let queue = if allow {
            Some(CommandQueue::start(
                instance,
                QUEUE,
                // A viewer's call waits until it is answered.
                None,
                "usmctl foxglove",
                "foxglove-commands",
            )?)
        } else {
            None
        };
        Ok(Arc::new(Gate { queue }))
    }

    /// Refuses what `who` sent (unread when commands are off), or queues
    /// the command it reads to; `respond` gets the outcome.
    fn submit(
        &self,
        who: &str,
        read: impl FnOnce() -> Result<Command, ParseCommandError>,
        respond: Respond,
    ) {
        let Some(queue) = &self.queue else {
            eprintln!("usmctl foxglove: {who}: refused a command: commands are off");
            respond(Err(Refusal::said(format!(
                "commands are off: start usmctl foxglove with --allow-commands to accept {}",
                COMMAND_NAMES.join(", ")
            ))));
            return;
        };
        let command = match read() {
            Ok(command) => command,
            Err(error) => {
                let words = error_line(&error);
                eprintln!("usmctl foxglove: {who}: refused: {words}");
                respond(Err(Refusal::said(words)));
                return;
            }
        };
        let who = who.to_string();
        let name = command.name();
        queue.submit(
            command,
            Box::new(move |outcome: Outcome| {
                match &outcome {
                    Ok(accepted) => {
                        eprintln!("usmctl foxglove: {who}: {name} accepted: {accepted}")
                    }
                    Err(refusal) => {
                        eprintln!("usmctl foxglove: {who}: {name} refused: {refusal}")
                    }
                }
                respond(outcome);
            }),
        );
    }

    /// Sends nothing more: what is queued is answered "not sent", the
    /// command under way finishes, then the worker ends.
    pub fn shut_down(&self) {
        if let Some(queue) = &self.queue {
            queue.shut_down();
        }
    }

    /// The services a viewer calls, one per command.
    pub fn services(self: &Arc<Gate>) -> Vec<Service> {
        COMMAND_NAMES
            .iter()
            .map(|name| {
                let schema = ServiceSchema::new(format!("usm.v6.{name}"))
                    .with_request(
                        "json",
                        Schema::new(
                            format!("usm.v6.{name}.Request"),
                            "jsonschema",
                            json_command::arguments_schema(name),
                        ),
                    )
                    .with_response(
                        "json",
                        Schema::new(
                            format!("usm.v6.{name}.Response"),
                            "jsonschema",
                            json_command::acceptance_schema(),
                        ),
                    );
                Service::builder(format!("/usm/{name}"), schema).handler(ServiceCall {
                    gate: Arc::clone(self),
                    name,
                })
            })
            .collect()
    }
}

/// A call of service `/usm/<name>`.
struct ServiceCall {
    gate: Arc<Gate>,
    name: &'static str,
}

impl Handler for ServiceCall {
    fn call(&self, request: Request, responder: Responder) {
        let who = format!(
            "client {} (service {})",
            request.client_id(),
            request.service_name()
        );
        let name = self.name;
        self.gate.submit(
            &who,
            || json_command::parse_named_command(name, request.payload()),
            Box::new(move |outcome: Outcome| {
                responder.respond(
                    outcome
                        .map(|accepted| accepted.to_string())
                        .map_err(|refusal| refusal.words),
                )
            }),
        );
    }
}

/// Hears what viewers publish; only `/usm/command` is read.
pub struct Listener {
    pub gate: Arc<Gate>,
}

impl ServerListener for Listener {
    fn on_message_data(&self, client: Client, channel: &ClientChannel, payload: &[u8]) {
        let who = format!("client {}", client.id());
        if channel.topic != COMMAND_TOPIC {
            client.send_status(Status::error(format!(
                "{} is not read: publish commands on {COMMAND_TOPIC}",
                channel.topic
            )));
            return;
        }
        self.gate.submit(
            &who,
            || json_command::parse_command(payload),
            Box::new(move |outcome: Outcome| {
                client.send_status(match outcome {
                    Ok(accepted) => Status::info(format!("accepted: {accepted}")),
                    Err(refusal) => Status::error(refusal.words),
                })
            }),
        );
    }
}
