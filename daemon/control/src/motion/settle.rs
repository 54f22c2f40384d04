//! A profiled move's last counts, finished as a step is. Followed to its
//! end by the law alone, a profile's slow last counts had no brake: where
//! the rotor stalled a count or two behind, the dead-zone learner's ramp
//! broke it away and it ran on past the end (up to 4 counts where a load
//! helps the motion). So once the reference fed to the law is within
//! [`SETTLE_WITHIN_COUNTS`] of the end and the reading has not changed for
//! [`STILL_TICKS`], the end is the controller's held target for the rest
//! of the move: the brake, the last count's pulses and the on-target test
//! finish it. A rotor that keeps up with the profile is never handed over.

use super::reference::Reference;

/// How close to the move's end its reference must be, counts. Over the
/// family's seeds 0-9 anything from 3 to 100 did the same: the rotor
/// stalls only in the last counts, where the reference creeps.
pub const SETTLE_WITHIN_COUNTS: f64 = 5.0;
/// Ticks without a new reading that hand the move over: before the
/// dead-zone learner's stall (10 ticks) starts its ramp. With none, the
/// calibrated motor's last count went to the pulses and arrived 45 ms
/// after the profile, where the law had it there with the profile; with
/// 10, the ramp has begun (252 of the family's 330 motors over seeds 0-9
/// met every target, 255 with 5-8, 247 before).
pub const STILL_TICKS: u32 = 8;

/// Whether the move under way is settling on its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SettleOnEnd {
    ticks_still: u32,
    settling: bool,
}

impl SettleOnEnd {
    /// This tick's reading changed (`moved`) or not.
    pub fn observe(&mut self, moved: bool) {
        self.ticks_still = if moved {
            0
        } else {
            self.ticks_still.saturating_add(1)
        };
    }

    /// The target to hold this tick, given the reference and what it
    /// would feed the law (`ahead_counts`, w(k+d)): the move's end once it
    /// settles, to the end of the move; None otherwise.
    pub fn held_target(&mut self, reference: &Reference, ahead_counts: f64) -> Option<f64> {
        let near_end = reference
            .move_end_counts()
            .filter(|end| (end - ahead_counts).abs() <= SETTLE_WITHIN_COUNTS);
        self.settling = near_end.is_some() && (self.settling || self.ticks_still >= STILL_TICKS);
        near_end.filter(|_| self.settling)
    }

    /// Whether the last [`Self::held_target`] handed the move over.
    pub fn settling(&self) -> bool {
        self.settling
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{MotionLimits, NoPoints};

    fn move_to(target_counts: f64) -> Reference {
        let mut reference = Reference::new(1e-3);
        let limits = MotionLimits {
            velocity_counts_per_s: 1000.0,
            acceleration_counts_per_s2: 10_000.0,
            jerk_counts_per_s3: None,
        };
        reference.move_to(target_counts, &limits);
        reference
    }

    #[test]
    fn a_stalled_rotor_near_the_end_is_handed_the_end_until_the_move_is_over() {
        let mut reference = move_to(100.0);
        let mut settle = SettleOnEnd::default();
        // Still for long, but the reference far from the end: followed.
        for _ in 0..20 {
            settle.observe(false);
        }
        assert_eq!(settle.held_target(&reference, 50.0), None);
        // Near the end and still for STILL_TICKS: the end, held.
        assert_eq!(settle.held_target(&reference, 96.0), Some(100.0));
        assert!(settle.settling());
        // Moving again, it stays handed over.
        settle.observe(true);
        assert_eq!(settle.held_target(&reference, 99.0), Some(100.0));
        // Once the move is over the reference is held anyway.
        while reference.motion() != crate::motion::Motion::Idle {
            reference.advance(1, &mut NoPoints);
        }
        assert_eq!(settle.held_target(&reference, 100.0), None);
        assert!(!settle.settling());
    }

    #[test]
    fn a_rotor_that_keeps_up_near_the_end_is_not_handed_over() {
        let reference = move_to(100.0);
        let mut settle = SettleOnEnd::default();
        for tick in 0..40 {
            // A new count every few ticks, as a rotor following the
            // profile's last counts reads.
            settle.observe(tick % (STILL_TICKS as usize - 1) == 0);
            assert_eq!(settle.held_target(&reference, 97.0), None, "tick {tick}");
        }
    }
}
