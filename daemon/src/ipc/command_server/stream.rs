//! Streamed trajectories in the command thread: the points a client
//! publishes on `…/trajectory` are checked here one by one (the stream
//! the loop follows, in order, later in time, finite, inside the soft
//! limits, no faster than `[motion]` allows) and handed to the loop in
//! their own lock-free queue. The first bad point ends what the loop is
//! given: it then runs dry and holds its last good point.

use usm_shm_schema::trajectory::TrajectoryPoint;

use usm_control::motion::StreamPoint;

use super::CommandDispatcher;
use crate::points::QueuedPoint;

/// The stream being relayed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ActiveStream {
    pub id: u64,
    pub next_index: u32,
    pub last: StreamPoint,
    /// A bad point came (or the last one did): nothing more of it goes on.
    pub closed: bool,
}

impl ActiveStream {
    pub fn start(id: u64, first_counts: f64) -> ActiveStream {
        ActiveStream {
            id,
            next_index: 1,
            last: StreamPoint {
                time_s: 0.0,
                position_counts: first_counts,
                last: false,
            },
            closed: false,
        }
    }
}

impl CommandDispatcher {
    /// Whether the loop's point queue can take another point now.
    pub(super) fn points_have_room(&self) -> bool {
        self.to_points
            .as_ref()
            .is_some_and(|queue| queue.slots() > 0)
    }

    /// Checks one published point and hands it on; returns why not, if not
    /// (points of another stream are dropped without a word).
    pub(super) fn relay_point(&mut self, point: &TrajectoryPoint) -> Result<(), String> {
        let Some(active) = self.stream.as_mut().filter(|s| s.id == point.stream_id) else {
            return Ok(());
        };
        if active.closed {
            return Ok(());
        }
        let previous = active.last;
        let dt = point.time_s - previous.time_s;
        let speed = (point.position_counts - previous.position_counts).abs() / dt;
        let max_speed = self.rules.moves.velocity_max_counts_per_s;
        let problem = if point.index != active.next_index {
            Some(format!(
                "point {} came where point {} was due (lost points)",
                point.index, active.next_index
            ))
        } else if !(point.time_s.is_finite() && point.position_counts.is_finite()) {
            Some(format!("point {} is not finite", point.index))
        } else if dt <= 0.0 {
            Some(format!(
                "point {} at {} s is not later than the one before ({} s)",
                point.index, point.time_s, previous.time_s
            ))
        } else if self.rules.within_limits(point.position_counts).is_err() {
            Some(format!(
                "point {} at {} counts is outside the soft limits",
                point.index, point.position_counts
            ))
        } else if speed > max_speed * (1.0 + 1e-9) {
            Some(format!(
                "point {} asks for {speed:.0} counts/s, above [motion] max_velocity_deg_per_s ({max_speed:.0} counts/s)",
                point.index
            ))
        } else {
            None
        };
        if let Some(problem) = problem {
            active.closed = true;
            return Err(problem);
        }
        let next = StreamPoint {
            time_s: point.time_s,
            position_counts: point.position_counts,
            last: point.last != 0,
        };
        active.last = next;
        active.next_index += 1;
        active.closed = next.last;
        let queued: QueuedPoint = (point.stream_id, next);
        match self.to_points.as_mut().map(|queue| queue.push(queued)) {
            Some(Ok(())) => Ok(()),
            _ => {
                active.closed = true;
                Err("the loop's point queue was full".to_string())
            }
        }
    }
}
