//! Every state sample, in order, with the samples a slow reader missed
//! counted from the gaps in `seq`.

use std::time::Duration;

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use usm_shm_schema::services::STATE_CLIENT_BUFFER;
use usm_shm_schema::{InstanceName, StateSample};

use crate::connection::{ConnectError, Connection, ExchangeError, drain, poll};

/// A subscription to every tick's sample (a second of buffer).
pub struct StateStream {
    instance: InstanceName,
    subscriber: Subscriber<ipc::Service, StateSample, ()>,
    last_seq: Option<u64>,
    missed: u64,
}

impl StateStream {
    pub(crate) fn open(connection: &Connection) -> Result<StateStream, ConnectError> {
        let instance = connection.instance();
        Ok(StateStream {
            instance: instance.clone(),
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
        let (last_seq, missed) = (&mut self.last_seq, &mut self.missed);
        let received = poll(timeout, || {
            let count = drain(&self.subscriber, &self.instance, |sample: StateSample| {
                if let Some(last) = *last_seq {
                    *missed += sample.seq.saturating_sub(last + 1);
                }
                *last_seq = Some(sample.seq);
                out.push(sample);
            })?;
            Ok::<_, ExchangeError>((count > 0).then_some(count))
        })?;
        Ok(received.unwrap_or(0))
    }

    /// Samples skipped between the ones received (gaps in `seq`).
    pub fn missed(&self) -> u64 {
        self.missed
    }
}
