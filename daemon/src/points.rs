//! The loop's end of a streamed trajectory: points of the stream it
//! follows, taken from the lock-free queue the command thread fills, and
//! points of any other (an old stream's leftovers) dropped on the way.

use usm_control::motion::{PointSource, StreamPoint};

/// A point on its way to the loop, tagged with its stream.
pub type QueuedPoint = (u64, StreamPoint);

/// Most stale points one call drops, so a flood cannot stretch a tick.
const MAX_SKIPPED: usize = 256;

#[derive(Default)]
pub struct PointQueue {
    from_server: Option<rtrb::Consumer<QueuedPoint>>,
    /// The stream being followed (0: none).
    active_stream: u64,
}

impl PointQueue {
    pub fn new(from_server: rtrb::Consumer<QueuedPoint>) -> PointQueue {
        PointQueue {
            from_server: Some(from_server),
            active_stream: 0,
        }
    }

    pub fn follow(&mut self, stream_id: u64) {
        self.active_stream = stream_id;
    }
}

impl PointSource for PointQueue {
    fn next_point(&mut self) -> Option<StreamPoint> {
        let queue = self.from_server.as_mut()?;
        for _ in 0..MAX_SKIPPED {
            let (stream, point) = queue.pop().ok()?;
            if stream == self.active_stream {
                return Some(point);
            }
        }
        None
    }
}
