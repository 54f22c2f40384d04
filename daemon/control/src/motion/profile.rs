//! One planned move: up to [`MAX_SEGMENTS`] pieces of constant jerk, from
//! any present state of the reference to rest at a target, planned once in
//! closed form and then sampled each tick.
//!
//! The plan: bring the acceleration to zero; then either brake to rest and
//! start again from there (when moving away from the target, or too fast
//! to stop before it), or ramp to a peak speed, cruise, and ramp down to
//! rest on the target. From rest that is the time-optimal S-curve; from
//! motion the peak is chosen so that the plan always fits (see
//! `approach`), which may leave a short cruise below the speed limit.

use super::limits::MotionLimits;
use super::ramp;

/// Position, velocity and acceleration of the reference, in counts and seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematic {
    pub position_counts: f64,
    pub velocity_counts_per_s: f64,
    pub acceleration_counts_per_s2: f64,
}

impl Kinematic {
    pub fn at_rest(position_counts: f64) -> Kinematic {
        Kinematic {
            position_counts,
            ..Kinematic::default()
        }
    }

    /// The state `time_s` later under constant `jerk`.
    fn after(self, jerk: f64, time_s: f64) -> Kinematic {
        let (t, a, v) = (
            time_s,
            self.acceleration_counts_per_s2,
            self.velocity_counts_per_s,
        );
        Kinematic {
            position_counts: self.position_counts + t * (v + t * (a / 2.0 + t * jerk / 6.0)),
            velocity_counts_per_s: v + t * (a + t * jerk / 2.0),
            acceleration_counts_per_s2: a + t * jerk,
        }
    }
}

/// Most pieces a plan needs: one to bring the acceleration to zero, three
/// to brake, seven for an S-curve from rest.
pub const MAX_SEGMENTS: usize = 11;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Segment {
    start_s: f64,
    start: Kinematic,
    jerk: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    segments: [Segment; MAX_SEGMENTS],
    len: usize,
    duration_s: f64,
    end: Kinematic,
}

impl Profile {
    /// A profile that is over before it starts: rest at `position_counts`.
    pub fn at_rest(position_counts: f64) -> Profile {
        Profile {
            segments: [Segment::default(); MAX_SEGMENTS],
            len: 0,
            duration_s: 0.0,
            end: Kinematic::at_rest(position_counts),
        }
    }

    /// From `from` to rest at `target_counts`, within `limits`.
    pub fn to_target(from: Kinematic, target_counts: f64, limits: &MotionLimits) -> Profile {
        let mut plan = Planner::new(from, limits);
        plan.settle_acceleration();
        let remaining = target_counts - plan.state.position_counts;
        let velocity = plan.state.velocity_counts_per_s;
        let direction = if remaining != 0.0 {
            remaining.signum()
        } else {
            -velocity.signum()
        };
        let speed = velocity * direction;
        let distance = remaining.abs();
        if speed < 0.0
            || ramp::distance(speed, 0.0, limits) > distance
            || !plan.approach(direction, speed, distance)
        {
            plan.ramp_to(0.0);
            let remaining = target_counts - plan.state.position_counts;
            plan.approach(remaining.signum(), 0.0, remaining.abs());
        }
        plan.finish(target_counts)
    }

    /// From `from` to rest as soon as the limits allow (where that is,
    /// to the fraction of a count, is the profile's end).
    pub fn stop(from: Kinematic, limits: &MotionLimits) -> Profile {
        let mut plan = Planner::new(from, limits);
        plan.settle_acceleration();
        plan.ramp_to(0.0);
        let rest = plan.state.position_counts;
        plan.finish(rest)
    }

    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Where the profile comes to rest.
    pub fn end(&self) -> Kinematic {
        self.end
    }

    /// The reference `time_s` after the profile started; its end after that.
    pub fn sample(&self, time_s: f64) -> Kinematic {
        if time_s >= self.duration_s {
            return self.end;
        }
        let segments = &self.segments[..self.len];
        let index = segments
            .iter()
            .rposition(|segment| segment.start_s <= time_s)
            .unwrap_or(0);
        let segment = segments[index];
        segment.start.after(segment.jerk, time_s - segment.start_s)
    }
}

/// Builds a profile piece by piece, integrating the state exactly.
struct Planner<'a> {
    profile: Profile,
    state: Kinematic,
    limits: &'a MotionLimits,
}

impl<'a> Planner<'a> {
    fn new(from: Kinematic, limits: &'a MotionLimits) -> Planner<'a> {
        Planner {
            profile: Profile::at_rest(from.position_counts),
            state: from,
            limits,
        }
    }

    /// A piece of constant `jerk` starting at `acceleration` (which may step
    /// only in a trapezoid).
    fn push(&mut self, acceleration: f64, jerk: f64, duration_s: f64) {
        if duration_s <= 0.0 || self.profile.len == MAX_SEGMENTS {
            return;
        }
        let start = Kinematic {
            acceleration_counts_per_s2: acceleration,
            ..self.state
        };
        self.profile.segments[self.profile.len] = Segment {
            start_s: self.profile.duration_s,
            start,
            jerk,
        };
        self.profile.len += 1;
        self.profile.duration_s += duration_s;
        self.state = start.after(jerk, duration_s);
    }

    /// Acceleration to zero at the jerk limit (a step without one).
    fn settle_acceleration(&mut self) {
        let acceleration = self.state.acceleration_counts_per_s2;
        if let Some(jerk) = self.limits.jerk_counts_per_s3 {
            self.push(
                acceleration,
                -acceleration.signum() * jerk,
                acceleration.abs() / jerk,
            );
        }
        self.state.acceleration_counts_per_s2 = 0.0;
    }

    /// From the present speed to `velocity`, acceleration zero at both ends.
    fn ramp_to(&mut self, velocity: f64) {
        let change = velocity - self.state.velocity_counts_per_s;
        let sign = change.signum();
        let limit = self.limits.acceleration_counts_per_s2;
        match self.limits.jerk_counts_per_s3 {
            None => self.push(sign * limit, 0.0, change.abs() / limit),
            Some(jerk) if change.abs() <= limit * limit / jerk => {
                let half = (change.abs() / jerk).sqrt();
                self.push(0.0, sign * jerk, half);
                self.push(self.state.acceleration_counts_per_s2, -sign * jerk, half);
            }
            Some(jerk) => {
                self.push(0.0, sign * jerk, limit / jerk);
                self.push(
                    sign * limit,
                    0.0,
                    (change.abs() - limit * limit / jerk) / limit,
                );
                self.push(sign * limit, -sign * jerk, limit / jerk);
            }
        }
        // What the closed forms say, without the rounding of the integration.
        self.state.velocity_counts_per_s = velocity;
        self.state.acceleration_counts_per_s2 = 0.0;
    }

    /// Up to a peak speed, cruise, down to rest `distance` further on, from
    /// `speed` (≥ 0) along `direction`. The peak is the fastest from which
    /// twice the ramp back to `speed` plus the stop from `speed` fits: a
    /// single ramp from the peak to rest is never longer than those two, so
    /// the cruise comes out ≥ 0, and from rest it is exactly 0. False when
    /// even that does not fit (only when faster than the speed limit).
    fn approach(&mut self, direction: f64, speed: f64, distance: f64) -> bool {
        let limits = self.limits;
        let top = limits.velocity_counts_per_s;
        let stop = ramp::distance(speed, 0.0, limits);
        let peak = if speed > top {
            top
        } else {
            ramp::max_start_speed(0.5 * (distance - stop), speed, limits).clamp(speed, top)
        };
        let cruise =
            distance - ramp::distance(speed, peak, limits) - ramp::distance(peak, 0.0, limits);
        if cruise < -1e-9 * distance.max(1.0) {
            return false;
        }
        self.ramp_to(direction * peak);
        if peak > 0.0 {
            self.push(0.0, 0.0, cruise.max(0.0) / peak);
        }
        self.ramp_to(0.0);
        true
    }

    fn finish(mut self, target_counts: f64) -> Profile {
        self.profile.end = Kinematic::at_rest(target_counts);
        self.profile
    }
}
