//! Streamed trajectories (`usmctl track file`): time-stamped points a
//! client publishes on `usm/<instance>/trajectory` ahead of time. The
//! daemon's command thread checks them and hands them to the loop through
//! a lock-free queue; the loop interpolates between them each tick.

use iceoryx2::prelude::ZeroCopySend;

/// Points the daemon's subscriber holds before its command thread takes
/// them: two seconds at one point a millisecond.
pub const TRAJECTORY_BUFFER: usize = 2048;

/// How far ahead of the stream's clock a client sends its points, seconds:
/// each once the point before it (from whose time on the loop needs it) is
/// within this of the clock.
pub const TRAJECTORY_LOOKAHEAD_S: f64 = 0.5;

#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("usm.v6.TrajectoryPoint")]
pub struct TrajectoryPoint {
    /// Seconds since the stream's first point (which is at 0).
    pub time_s: f64,
    pub position_counts: f64,
    /// Which stream the point belongs to: a new id starts a new stream.
    pub stream_id: u64,
    /// 0, 1, 2, … within the stream; a gap means a lost point.
    pub index: u32,
    /// 1 on the stream's last point: the reference holds it at the end
    /// (no "ran dry").
    pub last: u32,
}
