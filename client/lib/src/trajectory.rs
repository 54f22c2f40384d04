//! Streamed trajectories: [`Axis::stream_trajectory`] starts a stream in
//! the daemon, publishes its time-stamped points a little ahead of the
//! stream's clock (which starts when the loop has reached the first point)
//! and, when asked, follows the state to the stream's end. [`parse_points`]
//! reads the CSV `usmctl track file` takes.

use std::time::{Duration, Instant};

use thiserror::Error;
use usm_shm_schema::trajectory::{TRAJECTORY_LOOKAHEAD_S, TrajectoryPoint};
use usm_shm_schema::{CommandRequest, Mode, MotionCode, Position, PositionError};

use crate::axis::{Axis, CommandError, TransportError};
use crate::connection::{ConnectError, ExchangeError, POLL_INTERVAL};
use crate::format;

/// One point as a file gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub time_s: f64,
    pub position: Position,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum PointsError {
    #[error(
        "line {line}: '{text}' is not TIME,POSITION: use seconds and a position with a unit, e.g. 0.010,1.5deg"
    )]
    NotAPoint { line: usize, text: String },
    #[error("line {line}: {cause}")]
    Position {
        line: usize,
        #[source]
        cause: PositionError,
    },
    #[error(
        "line {line}: time {time_s} s is not later than the point before ({before_s} s): times must rise"
    )]
    NotLater {
        line: usize,
        time_s: f64,
        before_s: f64,
    },
    #[error("a trajectory needs at least two points; this one has {0}")]
    TooFew(usize),
}

/// `TIME,POSITION` per line (`0.010,1.5deg`), a header and `#` comments
/// allowed, times rising; the first point's time becomes 0.
pub fn parse_points(text: &str) -> Result<Vec<Point>, PointsError> {
    let mut points: Vec<Point> = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let not_a_point = || PointsError::NotAPoint {
            line,
            text: trimmed.to_string(),
        };
        let (time, position) = trimmed.split_once(',').ok_or_else(not_a_point)?;
        let Ok(time_s) = time.trim().parse::<f64>() else {
            // A header line before the first point.
            if points.is_empty() && time.trim().chars().any(char::is_alphabetic) {
                continue;
            }
            return Err(not_a_point());
        };
        if !time_s.is_finite() {
            return Err(not_a_point());
        }
        let position = Position::parse(position.trim())
            .map_err(|cause| PointsError::Position { line, cause })?;
        if let Some(before) = points.last()
            && time_s <= before.time_s
        {
            return Err(PointsError::NotLater {
                line,
                time_s,
                before_s: before.time_s,
            });
        }
        points.push(Point { time_s, position });
    }
    if points.len() < 2 {
        return Err(PointsError::TooFew(points.len()));
    }
    let start = points[0].time_s;
    for point in &mut points {
        point.time_s -= start;
    }
    Ok(points)
}

#[derive(Debug, Error)]
pub enum StreamError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error(transparent)]
    Connect(#[from] ConnectError),
    #[error(transparent)]
    Exchange(#[from] ExchangeError),
    #[error(transparent)]
    Command(#[from] CommandError),
    #[error("cannot publish point {index} of the trajectory to usmd on instance '{instance}'")]
    Publish { instance: String, index: usize },
    #[error("the axis left closed-loop control during the stream: mode {mode}, fault: {fault}")]
    LeftClosedLoop { mode: String, fault: String },
    #[error("the stream did not end within {seconds} s of its last point")]
    NotOver { seconds: f64 },
    #[error(transparent)]
    Points(#[from] PointsError),
}

/// How a stream went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamReport {
    pub points_sent: usize,
    /// The stream ran dry (the loop holds the last point it had).
    pub ran_dry: bool,
    /// Where on the stream's clock it ended, seconds, when waited for: at
    /// its last point's time, or earlier where a stop or another command
    /// ended it.
    pub ended_at_s: Option<f64>,
    /// A stop or another command ended it before its last point, or before
    /// all its points were sent.
    pub cut_short: bool,
    /// reference − position over the ticks on the stream (waited for only).
    pub rms_counts: Option<f64>,
    pub max_counts: f64,
    pub final_position_counts: i64,
}

/// A stream that ends this much before its last point's time was ended by
/// something else, seconds (it ends on the tick past that time).
const CUT_SHORT_S: f64 = 0.01;

impl Axis {
    /// Streams `points` to the loop; with `wait`, follows the state until
    /// the stream is over (at most its length and `timeout`).
    pub fn stream_trajectory(
        &mut self,
        points: &[Point],
        wait: bool,
        timeout: Duration,
    ) -> Result<StreamReport, StreamError> {
        if points.len() < 2 {
            return Err(PointsError::TooFew(points.len()).into());
        }
        let instance = self.instance().to_string();
        let first_sample = self.state()?;
        let per_unit = |p: &Position| p.value * p.unit.counts_per_unit(first_sample.counts_per_rev);
        let counts: Vec<f64> = points.iter().map(|p| per_unit(&p.position)).collect();
        let service = self.instance().services().trajectory;
        let publisher = self
            .connection("a streamed trajectory")?
            .publisher::<TrajectoryPoint>(&service)?;
        let stream_id = (u64::from(std::process::id()) << 32)
            ^ std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(1, |d| d.as_nanos() as u64)
            | 1;
        let reply = self.accepted(CommandRequest::track_stream(stream_id, counts[0]))?;
        let mut clock_start_ns: Option<u64> = None;
        let mut newest_ns = first_sample.timestamp_ns;
        let mut next = 1;
        let (mut ran_dry, mut done) = (false, false);
        let mut ended_at_s = None;
        let dry_before = first_sample.stream_dry_count;
        let (mut sum_squares, mut max_abs, mut counted) = (0.0, 0.0f64, 0u64);
        let mut last_position = first_sample.position_counts;
        let end_s = points.last().map_or(0.0, |p| p.time_s);
        let deadline = Instant::now() + timeout + Duration::from_secs_f64(end_s);
        let mut samples = Vec::with_capacity(1024);
        while !done {
            samples.clear();
            self.drain_state(&mut samples)?;
            for sample in samples
                .iter()
                .filter(|s| s.last_command_id >= reply.command_id)
            {
                newest_ns = sample.timestamp_ns;
                last_position = sample.position_counts;
                if sample.mode() != Some(Mode::Enabled) {
                    return Err(StreamError::LeftClosedLoop {
                        mode: format::mode_name(sample),
                        fault: format::fault_words(sample),
                    });
                }
                let tracking = sample.motion() == Some(MotionCode::Tracking);
                if tracking {
                    clock_start_ns.get_or_insert(sample.timestamp_ns);
                    let error = sample.reference_counts - sample.position_counts as f64;
                    sum_squares += error * error;
                    max_abs = max_abs.max(error.abs());
                    counted += 1;
                }
                ran_dry |= sample.stream_dry_count > dry_before;
                if let Some(start_ns) = clock_start_ns.filter(|_| !tracking) {
                    done = true;
                    ended_at_s
                        .get_or_insert(sample.timestamp_ns.saturating_sub(start_ns) as f64 * 1e-9);
                }
            }
            let clock_s =
                clock_start_ns.map_or(0.0, |start| newest_ns.saturating_sub(start) as f64 * 1e-9);
            // The loop interpolates towards a point from the one before it,
            // so it needs point k + 1 when its clock reaches point k: a
            // point goes once the one before it is within the lookahead
            // (judged on its own time, points a lookahead or more apart
            // came as the clock needed them, and the stream ran dry).
            while next < points.len() && points[next - 1].time_s <= clock_s + TRAJECTORY_LOOKAHEAD_S
            {
                let point = TrajectoryPoint {
                    time_s: points[next].time_s,
                    position_counts: counts[next],
                    stream_id,
                    index: next as u32,
                    last: u32::from(next + 1 == points.len()),
                };
                publisher
                    .send_copy(point)
                    .map_err(|_| StreamError::Publish {
                        instance: instance.clone(),
                        index: next,
                    })?;
                next += 1;
            }
            if next == points.len() && !wait {
                break;
            }
            if Instant::now() >= deadline {
                return Err(StreamError::NotOver {
                    seconds: timeout.as_secs_f64(),
                });
            }
            std::thread::sleep(POLL_INTERVAL);
        }
        Ok(StreamReport {
            points_sent: next,
            ran_dry,
            ended_at_s,
            cut_short: next < points.len()
                || ended_at_s.is_some_and(|ended| ended + CUT_SHORT_S < end_s),
            rms_counts: (counted > 0).then(|| (sum_squares / counted as f64).sqrt()),
            max_counts: max_abs,
            final_position_counts: last_position,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_parse_with_a_header_and_refuse_what_is_not_a_trajectory() {
        let points =
            parse_points("time_s,position\n# a ramp\n1.0,0deg\n1.5,1deg\n2.0,2deg\n").unwrap();
        assert_eq!(points.len(), 3);
        assert_eq!(points[0].time_s, 0.0);
        assert_eq!(points[2].time_s, 1.0);
        for (text, words) in [
            ("0,0deg\n0,1deg\n", "not later"),
            ("0,0deg\n1,1\n", "line 2"),
            ("0,0deg\n", "at least two points"),
            ("0,0deg\nabc\n", "is not TIME,POSITION"),
            ("0,0deg\nnan,1deg\n", "is not TIME,POSITION"),
        ] {
            let error = parse_points(text).unwrap_err().to_string();
            assert!(error.contains(words), "{text}: {error}");
        }
    }
}
