//! The real-time loop's lock-free hand-offs: commands in from the command
//! server, samples and snapshots out to the publishing thread.

use usm_shm_schema::{ControllerSnapshot, StateSample, StatsSample};

use super::{CommandSource, StateSink};
use crate::loop_body::LoopCommand;

/// Snapshots come once a second; a few of them cover any publisher stall
/// the sample ring covers.
const SNAPSHOT_QUEUE: usize = 8;

/// Statistics come once a second and each one holds all before it: the
/// newest is all that matters.
const STATS_QUEUE: usize = 4;

/// The lock-free queue from the command server: `pop` neither locks nor allocates.
impl CommandSource for rtrb::Consumer<LoopCommand> {
    fn next_command(&mut self) -> Option<LoopCommand> {
        self.pop().ok()
    }
}

/// The loop's end of the hand-off to the publishing thread: bounded
/// lock-free rings, filled without allocating. When the publisher falls
/// behind and the ring is full, the newest sample is dropped and counted
/// rather than the loop waiting.
pub struct StateQueue {
    producer: rtrb::Producer<StateSample>,
    snapshots: rtrb::Producer<ControllerSnapshot>,
    stats: rtrb::Producer<StatsSample>,
    dropped: u64,
}

/// The publisher's ends of a [`StateQueue`].
pub struct StateQueueReceiver {
    pub samples: rtrb::Consumer<StateSample>,
    pub snapshots: rtrb::Consumer<ControllerSnapshot>,
    pub stats: rtrb::Consumer<StatsSample>,
}

impl StateQueue {
    /// A ring of `capacity` samples (and a small one of snapshots) and the
    /// consumer ends for the publisher.
    pub fn new(capacity: usize) -> (StateQueue, StateQueueReceiver) {
        let (producer, samples) = rtrb::RingBuffer::new(capacity);
        let (snapshot_producer, snapshots) = rtrb::RingBuffer::new(SNAPSHOT_QUEUE);
        let (stats_producer, stats) = rtrb::RingBuffer::new(STATS_QUEUE);
        let queue = StateQueue {
            producer,
            snapshots: snapshot_producer,
            stats: stats_producer,
            dropped: 0,
        };
        let receiver = StateQueueReceiver {
            samples,
            snapshots,
            stats,
        };
        (queue, receiver)
    }
}

impl StateSink for StateQueue {
    fn publish(&mut self, sample: &StateSample) {
        if self.producer.push(*sample).is_err() {
            self.dropped += 1;
        }
    }

    fn publish_snapshot(&mut self, snapshot: &ControllerSnapshot) {
        // A full snapshot ring only means the publisher is far behind; the
        // next snapshot comes in a second.
        let _ = self.snapshots.push(*snapshot);
    }

    fn publish_stats(&mut self, stats: &StatsSample) {
        // Full only when the publisher stalls for seconds; the next one
        // carries everything this one would have.
        let _ = self.stats.push(*stats);
    }

    fn dropped(&self) -> u64 {
        self.dropped
    }
}
