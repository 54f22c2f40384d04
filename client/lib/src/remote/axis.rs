//! One axis through its gateway: the state as the gateway publishes it,
//! commands through its queryable, events, statistics and self-check, and
//! whether the axis (or the whole gateway) is still there, from the
//! gateway's liveliness tokens.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde_json::Value;
use usm_shm_schema::services::STATE_CLIENT_BUFFER;
use usm_shm_schema::{DoctorReport, InstanceName, ModeEvent, StateSample, StatsSample};
use zenoh::bytes::Encoding;
use zenoh::pubsub::Subscriber;
use zenoh::query::ConsolidationMode;
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

use super::feed::{Feed, event, from_json};
use super::{RemoteError, keys, zenoh_error};
use crate::command_queue::Refusal;
use crate::connection::{BUSY_RETRY, POLL_INTERVAL, RESPONSE_TIMEOUT};
use crate::json_command::Command;
use crate::report::stats_from_json;

/// How long a command's reply may take: the gateway's own wait for the
/// daemon, and the network.
pub const COMMAND_TIMEOUT: Duration = Duration::from_secs(4);

/// The longest a command may wait in a gateway's queue and still be sent:
/// sent then, the daemon's answer (within RESPONSE_TIMEOUT, after busy
/// retries for up to BUSY_RETRY) still reaches a client that waits
/// [`COMMAND_TIMEOUT`], with most of a second to spare for the network.
/// Later, the client has said the command failed, and it must not run.
pub const QUEUE_WAIT_LIMIT: Duration = Duration::from_secs(1);
const _: () = assert!(
    QUEUE_WAIT_LIMIT.as_millis() + RESPONSE_TIMEOUT.as_millis() + BUSY_RETRY.as_millis() + 500
        <= COMMAND_TIMEOUT.as_millis()
);

/// The gateway sends statistics once a second and the self-check every 2 s.
const PERIODIC_WAIT: Duration = Duration::from_secs(3);

/// States that may wait between two drains (as the local subscription's).
const STATE_QUEUE: usize = STATE_CLIENT_BUFFER * 4;

/// How long a presence check waits for the gateway's liveliness answer.
const PRESENCE_WAIT: Duration = Duration::from_millis(500);

/// Whether the gateway still serves the axis, from its liveliness tokens
/// (`usm/<host>` and `usm/<host>/<instance>`): both go when the gateway
/// or the link is lost, the second alone when the daemon stopped.
#[derive(Default)]
struct Presence {
    gateway_gone: AtomicBool,
    instance_gone: AtomicBool,
}

/// What the daemon accepted, as the gateway relays it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Accepted {
    pub command_id: u64,
    /// Where the axis goes (moves and stop); 0 for enable, disable, reset.
    pub target_counts: i64,
}

/// One axis on another host.
pub struct RemoteAxis {
    session: Session,
    host: String,
    instance: InstanceName,
    presence: Arc<Presence>,
    state: Option<Feed<StateSample>>,
    _presence_subscriber: Subscriber<()>,
}

impl RemoteAxis {
    pub(super) fn open(
        session: Session,
        host: String,
        instance: &InstanceName,
    ) -> Result<RemoteAxis, RemoteError> {
        let presence = Arc::new(Presence::default());
        let seen = Arc::clone(&presence);
        let gateway_token = keys::host_token(&host);
        let instance_token = keys::instance_token(&host, instance.as_str());
        let instance_key = instance_token.clone();
        let subscriber = session
            .liveliness()
            .declare_subscriber(format!("{gateway_token}/**"))
            .callback(move |sample: Sample| {
                if sample.kind() != SampleKind::Delete {
                    return;
                }
                let key = sample.key_expr().as_str();
                if key == gateway_token {
                    seen.gateway_gone.store(true, Ordering::Relaxed);
                } else if key == instance_key {
                    seen.instance_gone.store(true, Ordering::Relaxed);
                }
            })
            .wait()
            .map_err(|cause| zenoh_error("follow the gateway's liveliness", cause))?;
        Ok(RemoteAxis {
            session,
            host,
            instance: instance.clone(),
            presence,
            state: None,
            _presence_subscriber: subscriber,
        })
    }

    /// The same axis with subscriptions of its own (a state stream's).
    pub fn again(&self) -> Result<RemoteAxis, RemoteError> {
        RemoteAxis::open(self.session.clone(), self.host.clone(), &self.instance)
    }

    pub(super) fn session(&self) -> &Session {
        &self.session
    }

    pub fn host(&self) -> &str {
        &self.host
    }

    pub fn instance(&self) -> &InstanceName {
        &self.instance
    }

    pub(super) fn key(&self, topic: &str) -> String {
        keys::topic(&self.host, self.instance.as_str(), topic)
    }

    /// The error of an axis gone from the network, if its liveliness
    /// tokens said so and the network confirms it now.
    pub(super) fn gone(&self) -> Option<RemoteError> {
        let flagged = self.presence.gateway_gone.load(Ordering::Relaxed)
            || self.presence.instance_gone.load(Ordering::Relaxed);
        if !flagged {
            return None;
        }
        let gone = self.gone_now();
        if gone.is_none() {
            // Both tokens are back: the link or the gateway came back.
            self.presence.gateway_gone.store(false, Ordering::Relaxed);
            self.presence.instance_gone.store(false, Ordering::Relaxed);
        }
        gone
    }

    /// Asks the network whether the gateway and the axis are there: the
    /// tokens' Delete callbacks come in no particular order when a link
    /// closes, so they alone cannot tell a lost link from a stopped daemon.
    fn gone_now(&self) -> Option<RemoteError> {
        if !self.token_answers(&keys::host_token(&self.host)) {
            let why = if self.router_reachable() {
                "the gateway does not answer"
            } else {
                "the link to the gateway is down"
            };
            return Some(RemoteError::Lost {
                host: self.host.clone(),
                instance: self.instance.to_string(),
                why: why.to_string(),
            });
        }
        if !self.token_answers(&keys::instance_token(&self.host, self.instance.as_str())) {
            return Some(RemoteError::DaemonGone {
                host: self.host.clone(),
                instance: self.instance.to_string(),
            });
        }
        None
    }

    /// Whether a liveliness query for `token` gets it back within
    /// [`PRESENCE_WAIT`] (with no route it ends at once, empty).
    fn token_answers(&self, token: &str) -> bool {
        let Ok(replies) = self
            .session
            .liveliness()
            .get(token)
            .timeout(PRESENCE_WAIT)
            .wait()
        else {
            return false;
        };
        let mut found = false;
        while let Ok(reply) = replies.recv() {
            found |= reply.result().is_ok();
        }
        found
    }

    fn router_reachable(&self) -> bool {
        self.session.info().routers_zid().wait().next().is_some()
    }

    /// The words for a state stream that went silent for
    /// [`RESPONSE_TIMEOUT`]: the link lost, the daemon gone, or (gateway
    /// and axis both still there) a daemon that stopped sending.
    pub fn silence(&self) -> RemoteError {
        self.gone_now().unwrap_or_else(|| RemoteError::Silent {
            host: self.host.clone(),
            instance: self.instance.to_string(),
            secs: RESPONSE_TIMEOUT.as_secs_f64(),
        })
    }

    /// Subscribes to the state now, so that a later drain sees every
    /// sample from here on.
    pub fn follow_state(&mut self) -> Result<(), RemoteError> {
        if self.state.is_none() {
            self.state = Some(Feed::subscribe(
                &self.session,
                self.key(keys::STATE),
                STATE_QUEUE,
                "a state",
                from_json::<StateSample>,
            )?);
        }
        Ok(())
    }

    /// Every state sample waiting now, oldest first, into `out`.
    pub fn drain_state(&mut self, out: &mut Vec<StateSample>) -> Result<usize, RemoteError> {
        let Some(feed) = &self.state else {
            return Ok(0);
        };
        let drained = feed.drain(&self.host, out)?;
        if drained == 0
            && let Some(error) = self.gone()
        {
            return Err(error);
        }
        Ok(drained)
    }

    /// States let go for newer ones because the client took them too slowly.
    pub fn states_dropped(&self) -> u64 {
        self.state.as_ref().map_or(0, |feed| feed.dropped())
    }

    /// The newest state, waiting up to [`RESPONSE_TIMEOUT`] for one.
    pub fn latest_state(&mut self) -> Result<StateSample, RemoteError> {
        self.follow_state()?;
        let deadline = Instant::now() + RESPONSE_TIMEOUT;
        let mut samples = Vec::new();
        loop {
            self.drain_state(&mut samples)?;
            if let Some(newest) = samples.last() {
                return Ok(*newest);
            }
            if Instant::now() >= deadline {
                return Err(self.silence());
            }
            std::thread::sleep(POLL_INTERVAL);
        }
    }

    /// Sends `command` through the gateway: the daemon's acceptance, or
    /// the line the refusal prints (the gateway's words, which are usmctl's).
    pub fn command(&self, command: &Command) -> Result<Result<Accepted, Refusal>, RemoteError> {
        let sent = Instant::now();
        let replies = self
            .session
            .get(self.key(keys::COMMAND))
            .payload(command.to_json().to_string())
            .encoding(Encoding::APPLICATION_JSON)
            .timeout(COMMAND_TIMEOUT)
            .wait()
            .map_err(|cause| zenoh_error("send the command", cause))?;
        let Ok(reply) = replies.recv() else {
            let quick = sent.elapsed() < COMMAND_TIMEOUT / 2;
            if let Some(gone) = self.gone_now() {
                return Err(gone);
            }
            // No reply at once, from a gateway and an axis that are there:
            // the access control's interceptor ends such a query so.
            if quick {
                return Err(RemoteError::NotPermitted {
                    host: self.host.clone(),
                    instance: self.instance.to_string(),
                });
            }
            return Err(RemoteError::NoAnswer {
                host: self.host.clone(),
                instance: self.instance.to_string(),
                timeout: COMMAND_TIMEOUT,
            });
        };
        match reply.result() {
            Ok(sample) => {
                let unreadable = |words: String| RemoteError::Unreadable {
                    host: self.host.clone(),
                    what: "a command's reply",
                    words,
                };
                let value = serde_json::from_slice::<Value>(&sample.payload().to_bytes())
                    .map_err(|error| unreadable(error.to_string()))?;
                // Without its id a wait could take earlier states for its own.
                let command_id = value["command_id"]
                    .as_u64()
                    .ok_or_else(|| unreadable(format!("no command_id in {value}")))?;
                Ok(Ok(Accepted {
                    command_id,
                    target_counts: value["target_counts"].as_i64().unwrap_or(0),
                }))
            }
            Err(refusal) => Ok(Err(Refusal {
                words: refusal
                    .payload()
                    .try_to_string()
                    .map(|words| words.into_owned())
                    .unwrap_or_else(|_| "refused (the reply is not text)".to_string()),
                reason: keys::reason_of(&refusal.encoding().to_string()),
            })),
        }
    }

    /// The next message on `topic` within `wait`, as JSON.
    fn next_json(&self, topic: &str, wait: Duration) -> Result<Value, RemoteError> {
        let subscriber = self
            .session
            .declare_subscriber(self.key(topic))
            .wait()
            .map_err(|cause| zenoh_error("subscribe", cause))?;
        let received = subscriber
            .recv_timeout(wait)
            .map_err(|cause| zenoh_error("receive", cause))?;
        let Some(sample) = received else {
            return Err(self.gone().unwrap_or_else(|| RemoteError::NoAnswer {
                host: self.host.clone(),
                instance: self.instance.to_string(),
                timeout: wait,
            }));
        };
        serde_json::from_slice(&sample.payload().to_bytes()).map_err(|error| {
            RemoteError::Unreadable {
                host: self.host.clone(),
                what: "a message",
                words: error.to_string(),
            }
        })
    }

    /// The loop's timing statistics since start (the next the gateway sends).
    pub fn stats(&self) -> Result<StatsSample, RemoteError> {
        let value = self.next_json(keys::STATS, PERIODIC_WAIT)?;
        stats_from_json(&value).ok_or_else(|| RemoteError::Unreadable {
            host: self.host.clone(),
            what: "statistics",
            words: "fields are missing".to_string(),
        })
    }

    /// The daemon's self-check.
    pub fn doctor(&self) -> Result<DoctorReport, RemoteError> {
        let value = self.next_json(keys::DOCTOR, PERIODIC_WAIT)?;
        serde_json::from_value(value).map_err(|error| RemoteError::Unreadable {
            host: self.host.clone(),
            what: "a self-check",
            words: error.to_string(),
        })
    }

    /// The events the gateway kept (the daemon's last few), then those that
    /// come while `wait` lasts; with `each` for every one as it comes.
    pub fn events(&self, wait: Duration) -> Result<Vec<ModeEvent>, RemoteError> {
        let mut events = Vec::new();
        self.follow_events(Some(wait), &AtomicBool::new(false), |event| {
            events.push(event)
        })?;
        Ok(events)
    }

    /// [`RemoteAxis::events`], calling `each` for every event, until `wait`
    /// ends (None: never) or `stop` is set.
    pub fn follow_events(
        &self,
        wait: Option<Duration>,
        stop: &AtomicBool,
        mut each: impl FnMut(ModeEvent),
    ) -> Result<(), RemoteError> {
        let unreadable = || RemoteError::Unreadable {
            host: self.host.clone(),
            what: "an event",
            words: "fields are missing".to_string(),
        };
        let read = |sample: &Sample| event(&sample.payload().to_bytes()).ok();
        // Subscribed before asking for the kept ones: none falls between.
        let live = self
            .session
            .declare_subscriber(self.key(keys::EVENTS))
            .wait()
            .map_err(|cause| zenoh_error("subscribe to the events", cause))?;
        let kept = self
            .session
            .get(self.key(keys::EVENTS))
            // One reply per event, all on one key: zenoh's default would
            // keep the latest alone.
            .consolidation(ConsolidationMode::None)
            .timeout(RESPONSE_TIMEOUT)
            .wait()
            .map_err(|cause| zenoh_error("ask for the kept events", cause))?;
        let mut kept_events = Vec::new();
        while let Ok(reply) = kept.recv() {
            let Ok(sample) = reply.result() else { continue };
            let event = read(sample).ok_or_else(unreadable)?;
            kept_events.push(event);
            each(event);
        }
        let deadline = wait.map(|wait| Instant::now() + wait);
        while !stop.load(Ordering::Relaxed) && deadline.is_none_or(|end| Instant::now() < end) {
            let left = deadline.map_or(Duration::MAX, |end| {
                end.saturating_duration_since(Instant::now())
            });
            let received = live
                .recv_timeout(left.min(Duration::from_millis(100)))
                .map_err(|cause| zenoh_error("receive the events", cause))?;
            match received {
                Some(sample) => {
                    let event = read(&sample).ok_or_else(unreadable)?;
                    // A kept one may come live too.
                    if !kept_events.contains(&event) {
                        each(event);
                    }
                }
                None => {
                    if let Some(error) = self.gone() {
                        return Err(error);
                    }
                }
            }
        }
        Ok(())
    }
}
