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
    /// Operator position − encoder counts: points come as the operator
    /// gives them, the reference takes encoder counts.
    offset_counts: f64,
}

impl PointQueue {
    pub fn new(from_server: rtrb::Consumer<QueuedPoint>) -> PointQueue {
        PointQueue {
            from_server: Some(from_server),
            active_stream: 0,
            offset_counts: 0.0,
        }
    }

    /// Follows `stream_id`, whose points are `offset_counts` off the encoder's counts.
    pub fn follow(&mut self, stream_id: u64, offset_counts: i64) {
        self.active_stream = stream_id;
        self.offset_counts = offset_counts as f64;
    }
}

impl PointSource for PointQueue {
    fn next_point(&mut self) -> Option<StreamPoint> {
        let queue = self.from_server.as_mut()?;
        for _ in 0..MAX_SKIPPED {
            let (stream, point) = queue.pop().ok()?;
            if stream == self.active_stream {
                return Some(StreamPoint {
                    position_counts: point.position_counts - self.offset_counts,
                    ..point
                });
            }
        }
        None
    }
}
