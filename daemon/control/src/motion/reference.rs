//! The reference the controller tracks, advanced one tick at a time: held
//! still, sampled from the profile of the move or stop in progress, from a
//! wave, or from a streamed trajectory. A new move, a wave, a stream or a
//! stop starts from the reference as it is, so its position never jumps
//! (nor its velocity, but for a triangle's turns and a stream's points).
//! During a step, whose held target is not where the rotor is, the loop
//! first gives the reference the rotor's measured state
//! ([`Reference::start_from`]).

use super::limits::MotionLimits;
use super::profile::{Kinematic, Profile};
use super::stream::{PointSource, StreamFollower, StreamPoint, StreamStatus};
use super::waveform::Waveform;

/// What a reference follows after its approach: a wave or a stream.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pattern {
    Wave(Waveform),
    Stream(StreamFollower),
}

/// What the reference is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// At rest (also after a step setpoint, which the reference takes at once).
    Idle,
    /// A profiled move (also the approach to a wave's first point).
    Moving,
    /// On a wave.
    Tracking,
    Stopping,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    profile: Profile,
    motion: Motion,
    period_s: f64,
    /// Periods since the profile started.
    elapsed_periods: u64,
    now: Kinematic,
    /// The wave or stream being approached (while `Moving`) or followed (`Tracking`).
    pattern: Option<Pattern>,
    /// How a wave is approached and how it is let go of when over.
    wave_limits: MotionLimits,
    /// Streams that ran dry so far.
    dry_count: u32,
}

impl Reference {
    pub fn new(period_s: f64) -> Reference {
        Reference {
            profile: Profile::at_rest(0.0),
            motion: Motion::Idle,
            period_s,
            elapsed_periods: 0,
            now: Kinematic::default(),
            pattern: None,
            wave_limits: MotionLimits {
                velocity_counts_per_s: 1.0,
                acceleration_counts_per_s2: 1.0,
                jerk_counts_per_s3: None,
            },
            dry_count: 0,
        }
    }

    /// Rest at `position_counts` from now on: a step.
    pub fn hold(&mut self, position_counts: f64) {
        self.start(Profile::at_rest(position_counts), Motion::Idle);
        self.now = Kinematic::at_rest(position_counts);
    }

    /// A held reference becomes the rotor as `measured` (where it is and
    /// how fast it goes): for a move, a stop or a wave that starts while
    /// the rotor is still on its way to a step's target, which is not
    /// where the rotor is. A reference that moves is left as it is.
    pub fn start_from(&mut self, measured: Kinematic) {
        if self.motion == Motion::Idle {
            self.start(Profile::at_rest(measured.position_counts), Motion::Idle);
            self.now = measured;
        }
    }

    pub fn move_to(&mut self, target_counts: f64, limits: &MotionLimits) {
        self.start(
            Profile::to_target(self.now, target_counts, limits),
            Motion::Moving,
        );
    }

    /// Follow `wave`: a profiled move within `limits` to its first point,
    /// the wave, and at its end a stop within `limits`.
    pub fn track(&mut self, wave: Waveform, limits: &MotionLimits) {
        self.move_to(wave.start_counts(), limits);
        self.pattern = Some(Pattern::Wave(wave));
        self.wave_limits = *limits;
    }

    /// Follow a stream from its `first` point: a profiled move within
    /// `limits` there, then the stream's clock starts.
    pub fn track_stream(&mut self, first: StreamPoint, limits: &MotionLimits) {
        self.move_to(first.position_counts, limits);
        self.pattern = Some(Pattern::Stream(StreamFollower::start(first)));
    }

    /// Streams that ran dry so far.
    pub fn dry_count(&self) -> u32 {
        self.dry_count
    }

    /// Slow to rest within `limits`; where it will rest is [`Reference::target_counts`].
    /// A held reference is at rest already, unless it was started from a
    /// moving rotor ([`Reference::start_from`]).
    pub fn stop(&mut self, limits: &MotionLimits) {
        if self.motion != Motion::Idle || self.now.velocity_counts_per_s != 0.0 {
            self.start(Profile::stop(self.now, limits), Motion::Stopping);
        }
    }

    fn start(&mut self, profile: Profile, motion: Motion) {
        self.profile = profile;
        self.motion = motion;
        self.elapsed_periods = 0;
        self.pattern = None;
    }

    /// The reference `periods` later; the profile ends at rest on its end.
    /// A stream takes its points from `source`.
    pub fn advance(&mut self, periods: u32, source: &mut impl PointSource) -> Kinematic {
        if self.motion == Motion::Idle {
            return self.now;
        }
        self.elapsed_periods += u64::from(periods);
        let time_s = self.elapsed_periods as f64 * self.period_s;
        // A stream is sampled in place: it takes points from `source`.
        if self.motion == Motion::Tracking
            && let Some(Pattern::Stream(stream)) = &mut self.pattern
        {
            let (now, status) = stream.sample(time_s, source);
            self.now = now;
            if status != StreamStatus::Following {
                self.dry_count += u32::from(status == StreamStatus::Dry);
                self.hold(now.position_counts);
            }
            return self.now;
        }
        match (self.motion, self.pattern) {
            (Motion::Tracking, Some(Pattern::Wave(wave))) => {
                self.now = wave.sample(time_s);
                if time_s >= wave.duration_s {
                    // Let go of the wave's acceleration (a sine's at its
                    // lowest point) at once, keep its velocity, and slow
                    // that to rest: after whole cycles the wave ends there.
                    self.now.acceleration_counts_per_s2 = 0.0;
                    let limits = self.wave_limits;
                    self.start(Profile::stop(self.now, &limits), Motion::Stopping);
                }
            }
            (_, pattern) => {
                self.now = self.profile.sample(time_s);
                if time_s >= self.profile.duration_s() {
                    self.motion = Motion::Idle;
                    if let Some(pattern) = pattern {
                        // On the pattern's first point at rest: it starts here.
                        self.motion = Motion::Tracking;
                        self.elapsed_periods = 0;
                        if let Pattern::Wave(wave) = pattern {
                            self.now = wave.sample(0.0);
                        }
                    }
                }
            }
        }
        self.now
    }

    /// The position the reference will have `periods` ahead, as planned now:
    /// the feed-forward w(k+d) of the law.
    pub fn ahead_counts(&self, periods: u32) -> f64 {
        let periods = self.elapsed_periods + u64::from(periods);
        let time_s = periods as f64 * self.period_s;
        let pattern_at = |pattern: &Pattern, time_s: f64| match pattern {
            Pattern::Wave(wave) => wave.sample(time_s).position_counts,
            Pattern::Stream(stream) => stream.position_at(time_s),
        };
        match (self.motion, &self.pattern) {
            (Motion::Idle, _) => self.now.position_counts,
            (Motion::Tracking, Some(pattern)) => pattern_at(pattern, time_s),
            (_, Some(pattern)) if time_s > self.profile.duration_s() => {
                pattern_at(pattern, time_s - self.profile.duration_s())
            }
            _ => self.profile.sample(time_s).position_counts,
        }
    }

    pub fn now(&self) -> Kinematic {
        self.now
    }

    pub fn motion(&self) -> Motion {
        self.motion
    }

    /// Where the reference comes to rest (a wave: its centre; a stream:
    /// where it is now).
    pub fn target_counts(&self) -> f64 {
        match self.pattern {
            Some(Pattern::Wave(wave)) => wave.center_counts,
            Some(Pattern::Stream(_)) => self.now.position_counts,
            None => self.profile.end().position_counts,
        }
    }

    /// The wave approached or followed, if any.
    pub fn wave(&self) -> Option<&Waveform> {
        match &self.pattern {
            Some(Pattern::Wave(wave)) => Some(wave),
            _ => None,
        }
    }
}
