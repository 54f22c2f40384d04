//! The reference the controller tracks, advanced one tick at a time: held
//! still, or sampled from the profile of the move or stop in progress.
//! A new move or a stop starts from the reference as it is, so its
//! velocity never jumps.

use super::limits::MotionLimits;
use super::profile::{Kinematic, Profile};

/// What the reference is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// At rest (also after a step setpoint, which the reference takes at once).
    Idle,
    Moving,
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
}

impl Reference {
    pub fn new(period_s: f64) -> Reference {
        Reference {
            profile: Profile::at_rest(0.0),
            motion: Motion::Idle,
            period_s,
            elapsed_periods: 0,
            now: Kinematic::default(),
        }
    }

    /// Rest at `position_counts` from now on: a step.
    pub fn hold(&mut self, position_counts: f64) {
        self.start(Profile::at_rest(position_counts), Motion::Idle);
        self.now = Kinematic::at_rest(position_counts);
    }

    pub fn move_to(&mut self, target_counts: f64, limits: &MotionLimits) {
        self.start(
            Profile::to_target(self.now, target_counts, limits),
            Motion::Moving,
        );
    }

    /// Slow to rest within `limits`; where it will rest is [`Reference::target_counts`].
    pub fn stop(&mut self, limits: &MotionLimits) {
        if self.motion != Motion::Idle {
            self.start(Profile::stop(self.now, limits), Motion::Stopping);
        }
    }

    fn start(&mut self, profile: Profile, motion: Motion) {
        self.profile = profile;
        self.motion = motion;
        self.elapsed_periods = 0;
    }

    /// The reference `periods` later; the profile ends at rest on its end.
    pub fn advance(&mut self, periods: u32) -> Kinematic {
        if self.motion != Motion::Idle {
            self.elapsed_periods += u64::from(periods);
            let time_s = self.elapsed_periods as f64 * self.period_s;
            self.now = self.profile.sample(time_s);
            if time_s >= self.profile.duration_s() {
                self.motion = Motion::Idle;
            }
        }
        self.now
    }

    /// The position the reference will have `periods` ahead, as planned now:
    /// the feed-forward w(k+d) of the law.
    pub fn ahead_counts(&self, periods: u32) -> f64 {
        if self.motion == Motion::Idle {
            return self.now.position_counts;
        }
        let periods = self.elapsed_periods + u64::from(periods);
        self.profile
            .sample(periods as f64 * self.period_s)
            .position_counts
    }

    pub fn now(&self) -> Kinematic {
        self.now
    }

    pub fn motion(&self) -> Motion {
        self.motion
    }

    /// Where the reference comes to rest.
    pub fn target_counts(&self) -> f64 {
        self.profile.end().position_counts
    }
}
