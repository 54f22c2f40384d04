//! The real-time loop's lock-free hand-offs: commands in from the command
//! server, samples out to the publishing thread.

use usm_shm_schema::StateSample;

use super::{CommandSource, StateSink};
use crate::loop_body::LoopCommand;

/// The lock-free queue from the command server: `pop` neither locks nor allocates.
impl CommandSource for rtrb::Consumer<LoopCommand> {
    fn next_command(&mut self) -> Option<LoopCommand> {
        self.pop().ok()
    }
}

/// The loop's end of the hand-off to the publishing thread: a bounded
/// lock-free ring, filled without allocating. When the publisher falls
/// behind and the ring is full, the newest sample is dropped and counted
/// rather than the loop waiting.
pub struct StateQueue {
    producer: rtrb::Producer<StateSample>,
    dropped: u64,
}

impl StateQueue {
    /// A ring of `capacity` samples and the consumer end for the publisher.
    pub fn new(capacity: usize) -> (StateQueue, rtrb::Consumer<StateSample>) {
        let (producer, consumer) = rtrb::RingBuffer::new(capacity);
        (
            StateQueue {
                producer,
                dropped: 0,
            },
            consumer,
        )
    }
}

impl StateSink for StateQueue {
    fn publish(&mut self, sample: &StateSample) {
        if self.producer.push(*sample).is_err() {
            self.dropped += 1;
        }
    }

    fn dropped(&self) -> u64 {
        self.dropped
    }
}
