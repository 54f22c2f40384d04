//! A subscription whose messages zenoh's thread reads into values and
//! keeps, the newest first to stay, until the client drains them: the
//! state, and for a recorder the snapshots, the command log and the events.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use usm_shm_schema::ModeEvent;
use usm_shm_schema::event_json::event_from_json;
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

use super::{RemoteError, zenoh_error};

/// What a message's JSON reads into, or why it does not.
pub(super) type Parse<T> = fn(&[u8]) -> Result<T, String>;

/// An event from its JSON (`usmctl events --json`'s form).
pub(super) fn event(bytes: &[u8]) -> Result<ModeEvent, String> {
    let value: serde_json::Value =
        serde_json::from_slice(bytes).map_err(|error| error.to_string())?;
    event_from_json(&value).ok_or_else(|| format!("fields are missing in {value}"))
}

/// `T` from its JSON, as the gateway writes it.
pub(super) fn from_json<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    serde_json::from_slice(bytes).map_err(|error| error.to_string())
}

pub(super) struct Feed<T> {
    values: Arc<Mutex<VecDeque<T>>>,
    /// The oldest values let go for newer ones (a reader slower than the axis).
    dropped: Arc<AtomicU64>,
    /// The first message that did not read, in words.
    unreadable: Arc<Mutex<Option<String>>>,
    /// What the values are, for the words of an unreadable one.
    what: &'static str,
    _subscriber: Subscriber<()>,
}

impl<T: Send + 'static> Feed<T> {
    /// Subscribes to `key`, keeping the newest `capacity` values.
    pub(super) fn subscribe(
        session: &Session,
        key: String,
        capacity: usize,
        what: &'static str,
        parse: Parse<T>,
    ) -> Result<Feed<T>, RemoteError> {
        let values = Arc::new(Mutex::new(VecDeque::with_capacity(capacity)));
        let dropped = Arc::new(AtomicU64::new(0));
        let unreadable = Arc::new(Mutex::new(None));
        let (queue, count, first_bad) = (
            Arc::clone(&values),
            Arc::clone(&dropped),
            Arc::clone(&unreadable),
        );
        let subscriber = session
            .declare_subscriber(key)
            .callback(
                move |sample: Sample| match parse(&sample.payload().to_bytes()) {
                    Ok(value) => {
                        if let Ok(mut queue) = queue.lock() {
                            if queue.len() == capacity {
                                queue.pop_front();
                                count.fetch_add(1, Ordering::Relaxed);
                            }
                            queue.push_back(value);
                        }
                    }
                    Err(words) => {
                        if let Ok(mut slot) = first_bad.lock() {
                            slot.get_or_insert(words);
                        }
                    }
                },
            )
            .wait()
            .map_err(|cause| zenoh_error("subscribe", cause))?;
        Ok(Feed {
            values,
            dropped,
            unreadable,
            what,
            _subscriber: subscriber,
        })
    }

    /// Every value waiting now, oldest first, into `out`; how many. A
    /// message that did not read is an error from then on.
    pub(super) fn drain(&self, host: &str, out: &mut Vec<T>) -> Result<usize, RemoteError> {
        let before = out.len();
        if let Ok(mut values) = self.values.lock() {
            out.extend(values.drain(..));
        }
        if let Some(words) = self.unreadable.lock().ok().and_then(|slot| slot.clone()) {
            return Err(RemoteError::Unreadable {
                host: host.to_string(),
                what: self.what,
                words,
            });
        }
        Ok(out.len() - before)
    }

    pub(super) fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}
