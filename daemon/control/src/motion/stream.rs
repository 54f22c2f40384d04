//! Following a streamed trajectory: time-stamped points interpolated
//! linearly, taken from a [`PointSource`] as the stream's clock passes
//! them. Three points are held (the segment the clock is in and one more),
//! so the reference d ticks ahead is known without the source. The
//! stream's clock starts when its second point has come (the client
//! publishes them once the stream is accepted), at most
//! [`START_WAIT_S`] after the first. When no point has come by the time the
//! clock passes the last one, the stream has run dry: the reference holds
//! that point and the stream is over.

use super::profile::Kinematic;

/// How long a stream waits at its first point for the second, seconds.
pub const START_WAIT_S: f64 = 0.5;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamPoint {
    /// Seconds since the stream's first point.
    pub time_s: f64,
    pub position_counts: f64,
    /// The stream's last point: holding it is its end, not running dry.
    pub last: bool,
}

/// Where the points come from: the loop's lock-free queue, or a test's list.
pub trait PointSource {
    /// The next point of the stream being followed, if one has come.
    fn next_point(&mut self) -> Option<StreamPoint>;
}

/// No points at all (offline runs without a stream).
pub struct NoPoints;

impl PointSource for NoPoints {
    fn next_point(&mut self) -> Option<StreamPoint> {
        None
    }
}

/// How a stream stands after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamStatus {
    Following,
    /// Its last point reached: over, holding it.
    Ended,
    /// No point came in time: over, holding the last one.
    Dry,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamFollower {
    from: StreamPoint,
    to: Option<StreamPoint>,
    after: Option<StreamPoint>,
    /// Once not `Following`, it stays so: a stream that ran dry never
    /// resumes (the clock has passed where its late points would put it).
    status: StreamStatus,
    /// The time given to [`StreamFollower::sample`] at which the stream's
    /// clock started (None: still waiting for the second point).
    clock_start_s: Option<f64>,
}

impl StreamFollower {
    /// From the stream's first point (at time 0).
    pub fn start(first: StreamPoint) -> StreamFollower {
        StreamFollower {
            from: first,
            to: None,
            after: None,
            status: StreamStatus::Following,
            clock_start_s: None,
        }
    }

    /// The reference at stream time `time_s` (not earlier than the last call's).
    pub fn sample(
        &mut self,
        time_s: f64,
        source: &mut impl PointSource,
    ) -> (Kinematic, StreamStatus) {
        let hold = Kinematic::at_rest(self.from.position_counts);
        if self.status != StreamStatus::Following {
            return (hold, self.status);
        }
        let clock_start_s = match self.clock_start_s {
            Some(start) => start,
            None => {
                self.to = self.to.or_else(|| source.next_point());
                if self.to.is_none() {
                    if time_s >= START_WAIT_S {
                        self.status = StreamStatus::Dry;
                    }
                    return (hold, self.status);
                }
                *self.clock_start_s.insert(time_s)
            }
        };
        let time_s = time_s - clock_start_s;
        loop {
            if self.to.is_none() {
                self.to = self.after.take().or_else(|| source.next_point());
            }
            if self.after.is_none() && self.to.is_some() {
                self.after = source.next_point();
            }
            match self.to {
                Some(to) if !self.from.last && time_s >= to.time_s => {
                    self.from = to;
                    self.to = self.after.take();
                }
                _ => break,
            }
        }
        let hold = Kinematic::at_rest(self.from.position_counts);
        if self.from.last {
            self.status = StreamStatus::Ended;
            return (hold, self.status);
        }
        match self.to {
            None => {
                self.status = StreamStatus::Dry;
                (hold, self.status)
            }
            Some(to) => {
                let span = to.time_s - self.from.time_s;
                let slope = (to.position_counts - self.from.position_counts) / span;
                let position = self.from.position_counts + slope * (time_s - self.from.time_s);
                let kinematic = Kinematic {
                    position_counts: position,
                    velocity_counts_per_s: slope,
                    acceleration_counts_per_s2: 0.0,
                };
                (kinematic, StreamStatus::Following)
            }
        }
    }

    /// The position at stream time `time_s` as far as the points held
    /// tell (the last one held beyond them).
    pub fn position_at(&self, time_s: f64) -> f64 {
        let Some(clock_start_s) = self.clock_start_s else {
            return self.from.position_counts;
        };
        let time_s = time_s - clock_start_s;
        let mut from = self.from;
        for next in [self.to, self.after].into_iter().flatten() {
            if time_s < next.time_s {
                let fraction = (time_s - from.time_s) / (next.time_s - from.time_s);
                return from.position_counts
                    + fraction.max(0.0) * (next.position_counts - from.position_counts);
            }
            from = next;
        }
        from.position_counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct List(Vec<StreamPoint>);

    impl PointSource for List {
        fn next_point(&mut self) -> Option<StreamPoint> {
            (!self.0.is_empty()).then(|| self.0.remove(0))
        }
    }

    fn point(time_s: f64, position_counts: f64) -> StreamPoint {
        StreamPoint {
            time_s,
            position_counts,
            last: false,
        }
    }

    #[test]
    fn points_are_interpolated_and_a_dry_stream_holds_its_last_point() {
        let mut source = List(vec![point(0.1, 10.0), point(0.2, 30.0)]);
        let mut stream = StreamFollower::start(point(0.0, 0.0));
        // The second point is there: the clock starts at once.
        stream.sample(0.0, &mut source);
        let (now, status) = stream.sample(0.05, &mut source);
        assert_eq!(status, StreamStatus::Following);
        assert!((now.position_counts - 5.0).abs() < 1e-9);
        assert!((now.velocity_counts_per_s - 100.0).abs() < 1e-9);
        assert!(
            (stream.position_at(0.15) - 20.0).abs() < 1e-9,
            "ahead, one segment on"
        );
        let (now, _) = stream.sample(0.15, &mut source);
        assert!((now.position_counts - 20.0).abs() < 1e-9);
        let (now, status) = stream.sample(0.25, &mut source);
        assert_eq!(status, StreamStatus::Dry);
        assert_eq!(now, Kinematic::at_rest(30.0));
        source.0.push(point(0.3, 1000.0));
        let (now, status) = stream.sample(0.35, &mut source);
        assert_eq!(status, StreamStatus::Dry, "a dry stream does not resume");
        assert_eq!(now, Kinematic::at_rest(30.0), "and never jumps");
    }

    #[test]
    fn the_clock_starts_with_the_second_point_and_waits_no_longer_than_it_may() {
        let mut late = List(vec![]);
        let mut stream = StreamFollower::start(point(0.0, 0.0));
        assert_eq!(stream.sample(0.1, &mut late).1, StreamStatus::Following);
        late.0.push(point(0.1, 10.0));
        // The clock starts at 0.2: 0.05 into the stream is half-way.
        let (now, status) = stream.sample(0.2, &mut late);
        assert_eq!(
            (now.position_counts, status),
            (0.0, StreamStatus::Following)
        );
        let (now, _) = stream.sample(0.25, &mut late);
        assert!((now.position_counts - 5.0).abs() < 1e-9);
        let mut never = StreamFollower::start(point(0.0, 7.0));
        assert_eq!(
            never.sample(0.4, &mut List(vec![])).1,
            StreamStatus::Following
        );
        let (now, status) = never.sample(START_WAIT_S, &mut List(vec![]));
        assert_eq!((now, status), (Kinematic::at_rest(7.0), StreamStatus::Dry));
    }

    #[test]
    fn a_last_point_ends_the_stream_without_running_dry() {
        let mut source = List(vec![StreamPoint {
            last: true,
            ..point(0.1, 10.0)
        }]);
        let mut stream = StreamFollower::start(point(0.0, 0.0));
        stream.sample(0.0, &mut source);
        assert_eq!(stream.sample(0.05, &mut source).1, StreamStatus::Following);
        let (now, status) = stream.sample(0.2, &mut source);
        assert_eq!(status, StreamStatus::Ended);
        assert_eq!(now, Kinematic::at_rest(10.0));
    }
}
