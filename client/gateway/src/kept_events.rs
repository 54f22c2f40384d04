//! The daemon's last events, kept for remote clients that come later
//! (`usmctl --connect … events`): a query on `usm/<host>/<instance>/events`
//! gets them oldest first, as a local client gets the daemon's history.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use anyhow::Result;
use serde_json::Value;
use usm_shm_schema::events::EVENT_HISTORY;
use zenoh::bytes::Encoding;
use zenoh::query::Queryable;
use zenoh::{Session, Wait};

#[derive(Default)]
pub struct KeptEvents {
    events: Mutex<VecDeque<Value>>,
}

impl KeptEvents {
    /// Keeps `event`, forgetting the oldest beyond the daemon's history.
    pub fn keep(&self, event: Value) {
        if let Ok(mut events) = self.events.lock() {
            if events.len() == EVENT_HISTORY {
                events.pop_front();
            }
            events.push_back(event);
        }
    }

    /// The queryable that answers with them, one reply each.
    pub fn declare(
        self: &Arc<KeptEvents>,
        session: &Session,
        key: String,
    ) -> Result<Queryable<()>> {
        let kept = Arc::clone(self);
        let reply_key = key.clone();
        session
            .declare_queryable(&key)
            .callback(move |query| {
                let events: Vec<String> = match kept.events.lock() {
                    Ok(events) => events.iter().map(Value::to_string).collect(),
                    Err(_) => Vec::new(),
                };
                for event in events {
                    let _ = query
                        .reply(&reply_key, event)
                        .encoding(Encoding::APPLICATION_JSON)
                        .wait();
                }
            })
            .wait()
            .map_err(|error| anyhow::anyhow!("cannot declare the queryable {key}: {error}"))
    }
}
