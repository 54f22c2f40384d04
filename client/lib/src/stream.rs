//! Every state sample, in order, with the samples a slow reader missed
//! counted from the gaps in `seq`.

use std::time::{Duration, Instant};

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use usm_shm_schema::StateSample;
use usm_shm_schema::services::STATE_CLIENT_BUFFER;

use crate::connection::{ConnectError, Connection, ExchangeError, POLL_INTERVAL};

/// A subscription to every tick's sample (a second of buffer).
pub struct StateStream {
    instance: String,
    subscriber: Subscriber<ipc::Service, StateSample, ()>,
    last_seq: Option<u64>,
    missed: u64,
}

impl StateStream {
    pub(crate) fn open(connection: &Connection) -> Result<StateStream, ConnectError> {
        let instance = connection.instance();
        Ok(StateStream {
            instance: instance.to_string(),
            subscriber: connection
                .subscriber::<StateSample>(&instance.services().state, STATE_CLIENT_BUFFER)?,
            last_seq: None,
            missed: 0,
        })
    }

    /// Appends what arrived to `out`, oldest first, waiting up to `timeout`
    /// for at least one sample; returns how many were appended (0 when
    /// none came in time).
    pub fn next_batch(
        &mut self,
        out: &mut Vec<StateSample>,
        timeout: Duration,
    ) -> Result<usize, ExchangeError> {
        let deadline = Instant::now() + timeout;
        let before = out.len();
        loop {
            loop {
                match self.subscriber.receive() {
                    Ok(Some(sample)) => {
                        let sample = *sample.payload();
                        if let Some(last) = self.last_seq {
                            self.missed += sample.seq.saturating_sub(last + 1);
                        }
                        self.last_seq = Some(sample.seq);
                        out.push(sample);
                    }
                    Ok(None) => break,
                    Err(cause) => {
                        return Err(ExchangeError::Lost {
                            instance: self.instance.clone(),
                            cause: Box::new(cause),
                        });
                    }
                }
            }
            if out.len() > before || Instant::now() >= deadline {
                return Ok(out.len() - before);
            }
            std::thread::sleep(POLL_INTERVAL);
        }
    }

    /// Samples skipped between the ones received (gaps in `seq`).
    pub fn missed(&self) -> u64 {
        self.missed
    }
}
