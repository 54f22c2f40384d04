//! Every state sample, in order, with the samples a slow reader missed
//! counted from the gaps in `seq`.

use std::time::Duration;

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use usm_shm_schema::services::STATE_CLIENT_BUFFER;
use usm_shm_schema::{InstanceName, StateSample};

use crate::connection::{ConnectError, Connection, ExchangeError, drain, poll};
#[cfg(feature = "remote")]
use crate::remote::RemoteAxis;

/// A subscription to every tick's sample (a second of buffer).
pub struct StateStream {
    instance: InstanceName,
    source: Source,
    last_seq: Option<u64>,
    missed: u64,
}

/// Where the samples come from: this host's shared memory, or a gateway
/// (a subscription of the stream's own).
enum Source {
    Local(Subscriber<ipc::Service, StateSample, ()>),
    #[cfg(feature = "remote")]
    Remote(Box<RemoteAxis>),
}

impl StateStream {
    pub(crate) fn open(connection: &Connection) -> Result<StateStream, ConnectError> {
        let instance = connection.instance();
        let subscriber = connection
            .subscriber::<StateSample>(&instance.services().state, STATE_CLIENT_BUFFER)?;
        Ok(StateStream::over(
            instance.clone(),
            Source::Local(subscriber),
        ))
    }

    #[cfg(feature = "remote")]
    pub(crate) fn open_remote(mut axis: RemoteAxis) -> Result<StateStream, ConnectError> {
        axis.follow_state()?;
        Ok(StateStream::over(
            axis.instance().clone(),
            Source::Remote(Box::new(axis)),
        ))
    }

    fn over(instance: InstanceName, source: Source) -> StateStream {
        StateStream {
            instance,
            source,
            last_seq: None,
            missed: 0,
        }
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
        let mut count_gaps = |sample: &StateSample| {
            if let Some(last) = *last_seq {
                *missed += sample.seq.saturating_sub(last + 1);
            }
            *last_seq = Some(sample.seq);
        };
        let (instance, source) = (&self.instance, &mut self.source);
        let received = poll(timeout, || {
            let count = match source {
                Source::Local(subscriber) => drain(subscriber, instance, |sample: StateSample| {
                    count_gaps(&sample);
                    out.push(sample);
                })?,
                #[cfg(feature = "remote")]
                Source::Remote(axis) => {
                    let before = out.len();
                    axis.drain_state(out)?;
                    out[before..].iter().for_each(&mut count_gaps);
                    out.len() - before
                }
            };
            Ok::<_, ExchangeError>((count > 0).then_some(count))
        })?;
        Ok(received.unwrap_or(0))
    }

    /// Samples skipped between the ones received (gaps in `seq`).
    pub fn missed(&self) -> u64 {
        self.missed
    }
}
